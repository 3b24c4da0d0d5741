"""The Ray backend (``--backend ray``, :mod:`astarlab.evaluation.ray_backend`).

* a local evaluation never imports Ray; bad backend arguments are exit 2 with a named error;
* the files a task names (a ``ros:`` map, a model path) are shipped as bytes and rewritten on the worker;
* a real two-node cluster on this machine (``ray start --head`` + ``ray start --address``, 1 CPU each):
  the rows equal ``--workers 1``, tasks ran on both nodes, a worker killed mid-run costs nothing (the
  task is retried), and a ``ros:`` map whose folder is moved away on the driver after its bytes were
  collected still runs on the cluster.

The cluster is stopped by killing exactly the processes it started (found by its own temp dir), not with
``ray stop``, which would stop every Ray instance on the machine.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from astarlab import evaluate as ev
from astarlab.evaluation import ray_backend as rb
from astarlab.evaluation.episodes import episode_seed, parse_agent
from astarlab.evaluation.runner import Task

ROOT = Path(__file__).resolve().parents[1]
LAB_MAP = ROOT / "envs" / "maps" / "lab.yaml"
VENV_BIN = Path(sys.executable).parent
FAST = {"max_episode_seconds": 25.0}
needs_ray = pytest.mark.skipif(
    not rb.ray_available(), reason="Ray is not installed (pip install 'astarlab[ray]')"
)


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in ev.TIMING_COLUMNS} for r in rows]


def _same(a, b) -> bool:
    """Rows equal, NaN equal to NaN."""
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(x[k] == y[k] or (x[k] != x[k] and y[k] != y[k]) for k in x)
        for x, y in zip(a, b, strict=True)
    )


# ========================================================================================= no cluster
def test_a_local_evaluation_does_not_import_ray():
    code = (
        "import sys; from astarlab.evaluate import run; "
        "run(agents=['astar'], episodes=1, humans=0, out=False, progress=False, plots=False, workers=1); "
        "print('RAY_LOADED' if 'ray' in sys.modules else 'RAY_NOT_LOADED')"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "RAY_NOT_LOADED" in res.stdout


def test_bad_backend_arguments_are_named(tmp_path, capsys):
    with pytest.raises(ev.EvaluationError, match=r"backend must be one of \['local', 'ray'\], got 'dask'"):
        ev.run(agents=["astar"], episodes=1, out=False, backend="dask")
    with pytest.raises(ev.EvaluationError, match="ray_address .* needs backend 'ray'"):
        ev.run(agents=["astar"], episodes=1, out=False, ray_address="127.0.0.1:1")
    assert ev.main(["--ray-address", "127.0.0.1:1", "--episodes", "1", "--out", str(tmp_path / "o")]) == 2
    assert "needs backend 'ray'" in capsys.readouterr().err
    assert ev.main(["--suite", "paper", "--backend", "ray"]) == 2
    assert "--backend/--ray-address" in capsys.readouterr().err


def test_backend_ray_without_ray_is_a_named_error(monkeypatch):
    monkeypatch.setattr(rb, "ray_available", lambda: False)
    missing = r"needs Ray, which is not installed: pip install 'astarlab\[ray\]'"
    with pytest.raises(ev.EvaluationError, match=missing):
        ev.run(agents=["astar"], episodes=1, out=False, backend="ray")


def _task(scenario="lab", spec="astar", order=0):
    spec = parse_agent(spec)
    return Task(order=order, spec=spec, scenario=scenario, episode=0, seed=1, humans=0, config=None)


def test_files_are_shipped_and_paths_rewritten(tmp_path):
    from astarlab.planners import OccupancyGrid

    # a ROS map whose image is an absolute path elsewhere, and a model zip with its statistics beside it
    maps, img = tmp_path / "maps", tmp_path / "images"
    maps.mkdir()
    img.mkdir()
    shutil.copy(LAB_MAP.with_name("lab.pgm"), img / "lab.pgm")
    text = LAB_MAP.read_text().replace("image: lab.pgm", f"image: {img / 'lab.pgm'}")
    (maps / "m.yaml").write_text(text)
    model = tmp_path / "run" / "model.zip"
    model.parent.mkdir()
    model.write_bytes(b"zip-bytes")
    (model.parent / "vecnormalize.pkl").write_bytes(b"stats")
    (model.parent / "policy_config.json").write_text('{"subgoal": null}')
    folder = tmp_path / "zoo"
    (folder / "AStarLab-v0").mkdir(parents=True)
    (folder / "AStarLab-v0.zip").write_bytes(b"z")
    (folder / "AStarLab-v0" / "vecnormalize.pkl").write_bytes(b"s")
    tasks = [_task(f"ros:{maps / 'm.yaml'}", f"ppo:path={model}"), _task("lab", f"sb3:path={folder}", 1)]

    items = rb.collect_files(tasks)
    assert set(items) == {f"ros:{maps / 'm.yaml'}", str(model), str(folder)}
    key = rb.bundle_key(items)
    assert key == rb.bundle_key(rb.collect_files(tasks)) and len(key) == 20
    shutil.rmtree(maps)  # the worker needs nothing on the driver's disk
    shutil.rmtree(img)
    mapping = rb.materialise(key, items, root=tmp_path / "worker")
    t0, t1 = (rb.rewrite_task(t, mapping) for t in tasks)

    local_map = Path(t0.scenario[4:])
    assert t0.scenario.startswith("ros:") and local_map.is_relative_to(tmp_path / "worker" / key)
    expected = OccupancyGrid.from_ros_yaml(LAB_MAP)
    got = OccupancyGrid.from_ros_yaml(local_map)
    assert (got.occupied == expected.occupied).all() and got.resolution == expected.resolution
    new_model = Path(t0.spec.kwargs["path"])
    assert new_model.read_bytes() == b"zip-bytes" and new_model.name == "model.zip"
    assert (new_model.parent / "vecnormalize.pkl").read_bytes() == b"stats"
    assert (new_model.parent / "policy_config.json").read_text() == '{"subgoal": null}'
    new_folder = Path(t1.spec.kwargs["path"])
    assert (new_folder / "AStarLab-v0.zip").read_bytes() == b"z"
    assert (new_folder / "AStarLab-v0" / "vecnormalize.pkl").read_bytes() == b"s"
    assert t1.scenario == "lab" and t0.spec.label == tasks[0].spec.label


def test_nothing_to_ship_for_builtin_scenarios_and_params():
    assert rb.collect_files([_task("lab", "improved_astar:tracker=pure_pursuit"), _task("crossing")]) == {}
    assert rb.collect_files([_task("lab", "ppo:path=/no/such/model.zip")]) == {}  # the episode reports it


# ============================================================================================ cluster
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cluster_processes(temp_dir: str):
    import psutil

    roots = [p for p in psutil.process_iter(["cmdline"])
             if p.pid != os.getpid() and any(temp_dir in a for a in (p.info["cmdline"] or []))]  # fmt: skip
    procs = set(roots)
    for p in roots:
        try:
            procs.update(p.children(recursive=True))
        except psutil.NoSuchProcess:
            pass
    return procs


def _stop_cluster(temp_dir: str) -> None:
    import psutil

    procs = _cluster_processes(temp_dir)
    for p in procs:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(list(procs), timeout=15)


def _ray_start(*args: str) -> None:
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    res = subprocess.run([str(VENV_BIN / "ray"), "start", *args], capture_output=True, text=True, env=env,
                         timeout=240)  # fmt: skip
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]


@pytest.fixture(scope="module")
def cluster():
    """A head and a second node, 1 CPU each; yields (address, temp dir); every process killed after."""
    temp_dir = tempfile.mkdtemp(prefix="r15", dir="/tmp")  # short: unix socket paths are limited to 107
    port = _free_port()
    address = f"127.0.0.1:{port}"
    common = ["--num-cpus=1", "--disable-usage-stats", "--node-ip-address=127.0.0.1"]
    try:
        _ray_start("--head", f"--port={port}", "--include-dashboard=false", f"--temp-dir={temp_dir}",
                   f"--ray-client-server-port={_free_port()}",
                   f"--dashboard-agent-listen-port={_free_port()}", *common)  # fmt: skip
        _ray_start(f"--address={address}", f"--dashboard-agent-listen-port={_free_port()}", *common)
        yield address, temp_dir
    finally:
        _stop_cluster(temp_dir)
        shutil.rmtree(temp_dir, ignore_errors=True)


DRIVER = f"""
import json, sys
from astarlab.evaluate import run
from astarlab.evaluation import ray_backend
run(agents=["improved_astar", "apf"], scenario="lab", episodes=4, humans=3, out=sys.argv[1], config={FAST!r},
    progress=False, plots=False, backend="ray", ray_address=sys.argv[2])
print("PLACEMENT" + json.dumps(ray_backend.LAST_PLACEMENT))
"""


def _running_episode_workers(temp_dir: str) -> list:
    raylets = {p.pid for p in _cluster_processes(temp_dir) if "raylet" in " ".join(p.cmdline()[:1])}
    return [p for p in _cluster_processes(temp_dir)
            if p.ppid() in raylets and p.cmdline()[:1] == ["ray::remote_episode"]]  # fmt: skip


@needs_ray
@pytest.mark.slow
def test_cluster_rows_equal_workers_1_on_both_nodes_with_a_worker_killed(cluster, tmp_path):
    address, temp_dir = cluster
    reference = ev.run(agents=["improved_astar", "apf"], scenario="lab", episodes=4, humans=3, out=False,
                       config=FAST, progress=False, plots=False, workers=1)  # fmt: skip
    out = tmp_path / "out"
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(out), address], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip
    killed = None
    deadline = time.monotonic() + 300
    try:
        while killed is None and driver.poll() is None and time.monotonic() < deadline:
            journal = out / "episodes.jsonl"
            done = len(journal.read_text().splitlines()) - 1 if journal.exists() else 0
            running = _running_episode_workers(temp_dir) if done >= 1 else []
            if running:
                killed = running[0].pid
                os.kill(killed, signal.SIGKILL)
            time.sleep(0.1)
        stdout, stderr = driver.communicate(timeout=300)
    finally:
        if driver.poll() is None:
            driver.kill()
    assert driver.returncode == 0, stderr[-3000:]
    assert killed is not None, "the run ended before a worker could be killed mid-episode"
    rows = json.loads((out / "episodes.json").read_text())
    rows = rows["episodes"] if isinstance(rows, dict) else rows
    assert all(r["outcome"] != "error" for r in rows), [r["error"] for r in rows]
    assert _same(_strip(rows), _strip(reference.episodes))  # nothing lost, the killed episode retried
    placement = json.loads(stdout.split("PLACEMENT", 1)[1])
    assert len(placement) == 8 and len({node for node, _pid in placement.values()}) == 2
    assert "on 2 node(s)" in stderr


@needs_ray
@pytest.mark.slow
def test_cluster_runs_a_ros_map_shipped_from_the_driver(cluster, tmp_path, monkeypatch):
    address, _ = cluster
    maps = tmp_path / "maps"
    maps.mkdir()
    for name in ("lab.yaml", "lab.pgm"):
        shutil.copy(LAB_MAP.with_name(name), maps / name)
    scenario = f"ros:{maps / 'lab.yaml'}"
    args = dict(agents=["improved_astar"], scenario=scenario, episodes=2, humans=2, out=False, config=FAST,
                progress=False, plots=False)  # fmt: skip
    reference = ev.run(**args, workers=1)
    collect = rb.collect_files

    def collect_then_move(tasks):
        items = collect(tasks)
        maps.rename(tmp_path / "moved")  # the map is gone from the driver's path before any task runs
        return items

    monkeypatch.setattr(rb, "collect_files", collect_then_move)
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    table = ev.run(**args, backend="ray", ray_address=address)
    assert not maps.exists()
    assert [r["scenario"] for r in table.episodes] == [scenario, scenario]
    assert all(r["outcome"] != "error" for r in table.episodes), [r["error"] for r in table.episodes]
    assert _same(_strip(table.episodes), _strip(reference.episodes))
    assert [episode_seed(0, i) for i in range(2)] == [r["seed"] for r in table.episodes]


@needs_ray
@pytest.mark.slow
def test_cluster_resumes_a_journal_and_sends_videos_back(cluster, tmp_path, monkeypatch):
    pytest.importorskip("imageio_ffmpeg")
    address, _ = cluster
    args = dict(agents=["improved_astar"], scenario="lab", episodes=3, humans=2, config=FAST, progress=False,
                plots=False)  # fmt: skip
    reference = ev.run(**args, out=tmp_path / "full", workers=1)
    part = tmp_path / "part"
    ev.run(**args, out=part, workers=1)
    journal = part / "episodes.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join([lines[0], lines[3]]) + "\n")  # only episode 2 finished
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    table = ev.run(**args, out=part, resume=True, video=1, backend="ray", ray_address=address)
    assert _same(_strip(table.episodes), _strip(reference.episodes))
    assert sorted(rb.LAST_PLACEMENT) == [0, 1]  # the two missing episodes ran on the cluster
    video = part / "videos" / "improved_astar_ep0.mp4"
    assert video.is_file() and video.read_bytes()[4:8] == b"ftyp"  # an mp4, written back on the driver
