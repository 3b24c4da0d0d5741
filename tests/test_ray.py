"""The Ray backend (``--backend ray``, :mod:`astarlab.evaluation.ray_backend`).

* a local evaluation never imports Ray; bad backend arguments are exit 2 with a named error;
* the files a task names (a ``ros:`` map, a model path) are shipped as bytes and rewritten on the worker;
* a real two-node cluster on this machine (``ray start --head`` + ``ray start --address``, 1 CPU each;
  :mod:`astarlab.evaluation.ray_cluster`): the rows equal ``--workers 1``, episodes ran on both nodes, an
  actor killed mid-episode costs nothing (its episode is retried on a fresh actor), a ``ros:`` map whose
  folder is moved away on the driver after its bytes were collected still runs on the cluster, a
  cluster run resumes a local run's journal and sends ``--video`` mp4s back, and nothing of the cluster
  listens on anything but loopback.

The cluster runs in a loopback-only network namespace of its own where the machine permits one (Ray
binds its servers to every interface otherwise; the loopback test is then skipped with the reason), so
every driver is a subprocess entering that namespace. It is stopped by the fixture, also when a test
fails, by killing exactly its processes (:func:`~astarlab.evaluation.ray_cluster.stop_cluster`), never
with ``ray stop``, which would stop every Ray instance on the machine.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from astarlab import evaluate as ev
from astarlab.evaluation import ray_backend as rb
from astarlab.evaluation.episodes import episode_seed, parse_agent
from astarlab.evaluation.runner import Task

ROOT = Path(__file__).resolve().parents[1]
LAB_MAP = ROOT / "envs" / "maps" / "lab.yaml"
FAST = {"max_episode_seconds": 25.0}
needs_ray = pytest.mark.skipif(
    not rb.ray_available(), reason="Ray is not installed (pip install 'astarlab[ray]')"
)


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in ev.TIMING_COLUMNS} for r in rows]


def _same(a, b) -> bool:
    """Rows equal, NaN equal to NaN."""
    return len(a) == len(b) and not _differences(a, b)


def _differences(a, b) -> list:
    """``(row, key, a's value, b's value)`` where the rows differ (NaN equal to NaN)."""
    return [(i, k, x.get(k), y.get(k)) for i, (x, y) in enumerate(zip(a, b)) for k in sorted(set(x) | set(y))
            if not (x.get(k) == y.get(k) or (x.get(k) != x.get(k) and y.get(k) != y.get(k)))]  # fmt: skip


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


# ================================================================== the driver's faults, without Ray
class _Died(Exception):
    """Stands in for ``ray.exceptions.RayActorError``."""


class _Ref:
    pass


class _FakeRay:
    """Just enough of Ray for :class:`ray_backend._Driver`: actors run their calls in order, one call per
    ``wait``; an episode whose order is in ``die`` kills its actor (every call on it fails) as many times
    as the count says; one in ``hang`` never finishes (``wait`` moves the fake clock to its timeout)."""

    exceptions = SimpleNamespace(RayActorError=_Died)

    def __init__(self, die=None, hang=()):
        self.die, self.hang, self.now = dict(die or {}), set(hang), 0.0
        self.actors, self.ran = [], []

    def cluster_resources(self):
        return {"CPU": 2}

    def remote_actor(self, fn):
        actor = SimpleNamespace(alive=True, calls=[], fn=fn)
        actor.run = SimpleNamespace(remote=lambda task, *_: self._call(actor, task))
        self.actors.append(actor)
        return actor

    def _call(self, actor, task):
        ref = _Ref()  # hashable, as Ray's ObjectRefs
        ref.actor, ref.task, ref.done, ref.value, ref.error = actor, task, False, None, None
        actor.calls.append(ref)
        return ref

    def kill(self, actor, no_restart=True):
        actor.alive = False

    def wait(self, refs, num_returns=1, timeout=None):
        for ref in refs:  # a dead actor's calls fail at once
            if not ref.actor.alive:
                ref.done, ref.error = True, _Died("the actor died")
                return [ref], []
        heads = [r.actor.calls[0] for r in refs if r.actor.calls]
        heads = [r for r in heads if r.task.order not in self.hang]
        if not heads:
            self.now += timeout
            return [], refs
        ref = heads[0]
        ref.actor.calls.pop(0)
        self.ran.append(ref.task.order)
        if self.die.get(ref.task.order, 0) > 0:
            self.die[ref.task.order] -= 1
            ref.actor.alive = False
            ref.done, ref.error = True, _Died("killed")
        else:
            ref.done, ref.value = True, (ref.actor.fn(ref.task), "node", id(ref.actor), None)
        return [ref], []

    def get(self, ref):
        if ref.error is not None:
            raise ref.error
        return ref.value


def _drive(fake: _FakeRay, n: int, timeout=None, monkeypatch=None):
    monkeypatch.setattr(rb.time, "monotonic", lambda: fake.now)
    results, errors = {}, {}
    actor_cls = SimpleNamespace(remote=fake.remote_actor)
    driver = rb._Driver(fake, actor_cls, lambda task: task.order, ("key", []), timeout,
                        lambda t, r: results.__setitem__(t.order, r),
                        lambda t, m: errors.__setitem__(t.order, m))  # fmt: skip
    driver.run([_task(order=i) for i in range(n)], [])
    return results, errors


def test_a_dead_actor_costs_only_its_running_episode_which_is_retried_once(monkeypatch):
    fake = _FakeRay(die={2: 1})
    results, errors = _drive(fake, 6, monkeypatch=monkeypatch)
    assert results == {i: i for i in range(6)} and errors == {}
    assert sorted(fake.ran) == [0, 1, 2, 2, 3, 4, 5]  # the episode queued behind it ran once
    assert len(fake.actors) == 3  # two, and the one replacing the dead one

    fake = _FakeRay(die={2: 2, 4: 1})
    results, errors = _drive(fake, 6, monkeypatch=monkeypatch)
    assert set(results) == {0, 1, 3, 4, 5} and list(errors) == [2]
    assert errors[2].startswith("WorkerDied: the Ray worker died twice running this episode")
    assert sorted(fake.ran) == [0, 1, 2, 2, 3, 4, 4, 5] and len(fake.actors) == 5


@pytest.mark.parametrize("hang, at", [(0, 10.0), (1, 5.0)])
def test_an_episode_over_its_timeout_is_an_error_row_and_its_actor_replaced(monkeypatch, hang, at):
    fake = _FakeRay(hang={hang})
    results, errors = _drive(fake, 4, timeout=5.0, monkeypatch=monkeypatch)
    assert set(results) == {0, 1, 2, 3} - {hang} and list(errors) == [hang]
    assert errors[hang] == "Timeout: timeout after 5 s (the Ray actor was killed)"
    # episode 0 is its actor's first (twice the timeout: warm-up and episode); 1 runs after 0 on it
    assert fake.now == pytest.approx(at, abs=0.1)
    assert len(fake.actors) == 3 and sum(a.alive for a in fake.actors) == 2


# ============================================================================================ cluster
@pytest.fixture(scope="module")
def cluster():
    """A head and a second node, 1 CPU each (in a loopback-only namespace where permitted); stopped after
    the module's tests, whatever happened in them."""
    from astarlab.evaluation.ray_cluster import local_cluster

    with local_cluster(nodes=2, cpus_per_node=1, isolate=True) as c:
        yield c


DRIVER = """
import json, pathlib, sys
from astarlab.evaluate import run
from astarlab.evaluation import ray_backend
kw = json.loads(sys.argv[1])
move = kw.pop("move_map_after_collecting", None)
if move:  # the map's folder is gone from the driver's path before any episode runs
    collect = ray_backend.collect_files
    def collect_then_move(tasks):
        items = collect(tasks)
        pathlib.Path(move[0]).rename(move[1])
        return items
    ray_backend.collect_files = collect_then_move
run(**kw, progress=False, plots=False, backend="ray", ray_address=sys.argv[2])
print("PLACEMENT" + json.dumps(ray_backend.LAST_PLACEMENT))
"""


def _driver(cluster, **kw) -> subprocess.Popen:
    """``run(**kw)`` on the cluster from a driver process in the cluster's namespace."""
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    cmd = cluster.command([sys.executable, "-c", DRIVER, json.dumps(kw), cluster.address])
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _finish(driver: subprocess.Popen) -> tuple[dict, str]:
    """Wait for the driver; returns (LAST_PLACEMENT, its stderr); asserts it exited 0."""
    try:
        stdout, stderr = driver.communicate(timeout=600)
    finally:
        if driver.poll() is None:
            driver.kill()
    assert driver.returncode == 0, stderr[-3000:]
    return {int(k): v for k, v in json.loads(stdout.split("PLACEMENT", 1)[1]).items()}, stderr


def _rows(out: Path) -> list[dict]:
    rows = json.loads((out / "episodes.json").read_text())
    return rows["episodes"] if isinstance(rows, dict) else rows


def _episode_actors(cluster) -> list:
    """The cluster's episode actor processes (``ray::EpisodeRunner``, ``.run`` while in an episode)."""
    from astarlab.evaluation.ray_cluster import cluster_processes

    names = (["ray::EpisodeRunner"], ["ray::EpisodeRunner.run"])
    return [p for p in cluster_processes(cluster) if p.cmdline()[:1] in names]


def _running_episode_actors(cluster) -> list:
    return [p for p in _episode_actors(cluster) if p.cmdline()[:1] == ["ray::EpisodeRunner.run"]]


@needs_ray
@pytest.mark.slow
def test_cluster_rows_equal_workers_1_on_both_nodes_with_an_actor_killed(cluster, tmp_path):
    args = dict(agents=["improved_astar", "apf"], scenario="lab", episodes=4, humans=3, config=FAST)
    reference = ev.run(**args, out=False, progress=False, plots=False, workers=1)
    out = tmp_path / "out"
    driver = _driver(cluster, **args, out=str(out))
    killed, actors, deadline = None, set(), time.monotonic() + 300
    while killed is None and driver.poll() is None and time.monotonic() < deadline:
        journal = out / "episodes.jsonl"
        done = len(journal.read_text().splitlines()) - 1 if journal.exists() else 0
        running = _running_episode_actors(cluster) if done >= 1 else []
        if running:
            killed, actors = running[0].pid, {p.pid for p in _episode_actors(cluster)}
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    placement, stderr = _finish(driver)
    assert killed is not None, "the run ended before an actor could be killed mid-episode"
    rows = _rows(out)
    assert all(r["outcome"] != "error" for r in rows), [r["error"] for r in rows]
    diff = _differences(_strip(rows), _strip(reference.episodes))
    assert len(rows) == 8 and not diff, diff  # nothing lost, the killed episode retried
    assert sorted(placement) == list(range(8)) and len({node for node, _pid in placement.values()}) == 2
    fresh = {pid for _node, pid in placement.values()} - actors
    assert len(actors) == 2 and len(fresh) == 1  # the killed actor's episode ran on the one replacing it
    assert "on 2 node(s)" in stderr


@needs_ray
@pytest.mark.slow
def test_cluster_runs_a_ros_map_shipped_from_the_driver(cluster, tmp_path):
    maps = tmp_path / "maps"
    maps.mkdir()
    for name in ("lab.yaml", "lab.pgm"):
        shutil.copy(LAB_MAP.with_name(name), maps / name)
    scenario = f"ros:{maps / 'lab.yaml'}"
    args = dict(agents=["improved_astar"], scenario=scenario, episodes=2, humans=2, config=FAST)
    reference = ev.run(**args, out=False, progress=False, plots=False, workers=1)
    move = [str(maps), str(tmp_path / "moved")]
    _finish(_driver(cluster, **args, out=str(tmp_path / "out"), move_map_after_collecting=move))
    assert not maps.exists()
    rows = _rows(tmp_path / "out")
    assert [r["scenario"] for r in rows] == [scenario, scenario]
    assert all(r["outcome"] != "error" for r in rows), [r["error"] for r in rows]
    assert _same(_strip(rows), _strip(reference.episodes))
    assert [episode_seed(0, i) for i in range(2)] == [r["seed"] for r in rows]


@needs_ray
@pytest.mark.slow
def test_cluster_resumes_a_journal_and_sends_videos_back(cluster, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    args = dict(agents=["improved_astar"], scenario="lab", episodes=3, humans=2, config=FAST)
    reference = ev.run(**args, out=tmp_path / "full", workers=1, progress=False, plots=False)
    part = tmp_path / "part"
    ev.run(**args, out=part, workers=1, progress=False, plots=False)
    journal = part / "episodes.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join([lines[0], lines[3]]) + "\n")  # only episode 2 finished
    placement, _ = _finish(_driver(cluster, **args, out=str(part), resume=True, video=1))
    assert _same(_strip(_rows(part)), _strip(reference.episodes))
    assert sorted(placement) == [0, 1]  # the two missing episodes ran on the cluster
    video = part / "videos" / "improved_astar_ep0.mp4"
    assert video.is_file() and video.read_bytes()[4:8] == b"ftyp"  # an mp4, written back on the driver


@needs_ray
@pytest.mark.slow
def test_the_cluster_listens_on_loopback_only(cluster, tmp_path):
    from astarlab.evaluation.ray_cluster import listeners, namespace_prefix

    if not cluster.isolated:
        pytest.skip(f"no loopback-only namespace for the cluster: {namespace_prefix()[1]}")
    seen = set(listeners(cluster))
    driver = _driver(cluster, agents=["improved_astar", "apf"], scenario="lab", episodes=2, humans=2,
                     config=FAST, out=str(tmp_path / "out"))  # fmt: skip
    while driver.poll() is None:  # the driver's and the actors' servers too, while they exist
        seen.update(listeners(cluster))
        time.sleep(0.2)
    _finish(driver)
    port = int(cluster.address.rsplit(":", 1)[1])
    assert any(p == port and name == "gcs_server" for _ip, p, _pid, name in seen), sorted(seen)
    assert any(name.startswith("ray::EpisodeRunner") for *_, name in seen), sorted(seen)
    assert [s for s in seen if s[0] not in {"127.0.0.1", "::1", "::ffff:127.0.0.1"}] == []
