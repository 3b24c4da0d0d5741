"""Evaluation throughput: episodes/s of the same lab episodes with ``--workers 1``, ``--workers 2`` and
``--backend ray`` on a two-node Ray cluster started on this machine (1 CPU per node), in one run.

Each configuration runs :func:`astarlab.evaluate.run` (``--agent``, default ``improved_astar``, on
``--episodes`` lab episodes, default 200, 5 people, no files written) and is timed wall-clock around the
whole call -- worker start-up, warm-up, the driver's connection to the cluster included (this process
is warmed by one untimed episode first, so ``--workers 1`` does not pay the imports); the cluster
itself is started before (``ray start --head`` + ``ray start --address``, both told 127.0.0.1) and its
processes are killed after (by its own temp dir, never ``ray stop``, which would stop every Ray on the
machine). It prints episodes/s, the ratios Ray / ``--workers 1`` (goal >= 1.7 on two cores) and Ray /
``--workers 2`` (goal >= 0.9), and the per-episode overhead of each parallel run:
``(CPUs x wall) / episodes - mean episode_wall_s`` (the CPU time per episode not spent inside an
episode; goal <= 10 ms for Ray). It also checks that the three runs' non-timing columns are equal.

Usage: ``python benchmarks/evaluate.py [--episodes 200] [--agent improved_astar] [--skip-ray]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from astarlab.evaluate import TIMING_COLUMNS, run

VENV_BIN = Path(sys.executable).parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray_start(*args: str) -> None:
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    res = subprocess.run([str(VENV_BIN / "ray"), "start", *args], capture_output=True, text=True, env=env)
    if res.returncode:
        raise SystemExit(f"ray start {' '.join(args)} failed:\n{res.stderr[-2000:]}")


def start_cluster() -> tuple[str, str]:
    """A head and a second node on this machine, 1 CPU each; returns (address, temp dir)."""
    temp_dir = tempfile.mkdtemp(prefix="rb", dir="/tmp")
    port = _free_port()
    common = ["--num-cpus=1", "--disable-usage-stats", "--node-ip-address=127.0.0.1"]
    _ray_start("--head", f"--port={port}", "--include-dashboard=false", f"--temp-dir={temp_dir}",
               f"--ray-client-server-port={_free_port()}", f"--dashboard-agent-listen-port={_free_port()}",
               *common)  # fmt: skip
    _ray_start(f"--address=127.0.0.1:{port}", f"--dashboard-agent-listen-port={_free_port()}", *common)
    return f"127.0.0.1:{port}", temp_dir


def stop_cluster(temp_dir: str) -> None:
    """Kill exactly the processes of the cluster started with ``temp_dir`` (and their children)."""
    import psutil

    roots = [p for p in psutil.process_iter(["cmdline"])
             if p.pid != os.getpid() and any(temp_dir in a for a in (p.info["cmdline"] or []))]  # fmt: skip
    procs = set(roots)
    for p in roots:
        try:
            procs.update(p.children(recursive=True))
        except psutil.NoSuchProcess:
            pass
    for p in procs:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(list(procs), timeout=15)
    shutil.rmtree(temp_dir, ignore_errors=True)


def timed(label: str, cpus: int, episodes: int, agent: str, **kw) -> dict:
    t0 = time.perf_counter()
    table = run(agents=[agent], scenario="lab", episodes=episodes, humans=5, out=False, progress=False,
                plots=False, **kw)  # fmt: skip
    wall = time.perf_counter() - t0
    inside = sum(r["episode_wall_s"] or 0.0 for r in table.episodes) / episodes
    overhead_ms = 1000 * (cpus * wall / episodes - inside)
    print(f"{label:<22} {episodes / wall:7.2f} episodes/s   wall {wall:7.1f} s   mean episode "
          f"{inside * 1000:7.1f} ms   overhead/episode {overhead_ms:7.1f} ms", flush=True)  # fmt: skip
    rows = [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in table.episodes]
    return {"rate": episodes / wall, "overhead_ms": overhead_ms, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--agent", default="improved_astar")
    ap.add_argument("--skip-ray", action="store_true", help="only the local runs")
    args = ap.parse_args()
    print(f"{args.episodes} lab episodes of {args.agent}, 5 people; {os.cpu_count()} cores", flush=True)
    # this process imports, compiles / loads the kernels and validates once before anything is timed
    run(agents=[args.agent], scenario="lab", episodes=1, humans=5, out=False, progress=False, plots=False)
    res = {"w1": timed("--workers 1", 1, args.episodes, args.agent, workers=1)}
    res["w2"] = timed("--workers 2", 2, args.episodes, args.agent, workers=2)
    if not args.skip_ray:
        address, temp_dir = start_cluster()
        try:
            res["ray"] = timed("ray, 2-node cluster", 2, args.episodes, args.agent, backend="ray",
                               ray_address=address)  # fmt: skip
        finally:
            stop_cluster(temp_dir)
        print(f"ray / --workers 1: {res['ray']['rate'] / res['w1']['rate']:.2f}x (goal >= 1.7)   "
              f"ray / --workers 2: {res['ray']['rate'] / res['w2']['rate']:.2f}x (goal >= 0.9)   "
              f"ray overhead/episode: {res['ray']['overhead_ms']:.1f} ms (goal <= 10)")  # fmt: skip
    print(f"--workers 2 / --workers 1: {res['w2']['rate'] / res['w1']['rate']:.2f}x")
    nan_safe = [[{k: (None if v != v else v) for k, v in r.items()} for r in res[k]["rows"]] for k in res]
    print("non-timing columns identical across the runs:", all(x == nan_safe[0] for x in nan_safe))


if __name__ == "__main__":
    main()
