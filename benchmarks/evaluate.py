"""Evaluation throughput: episodes/s of the same lab episodes with ``--workers 1``, ``--workers 2`` and
``--backend ray`` on a two-node Ray cluster started on this machine (1 CPU per node), in one run.

Each configuration runs :func:`astarlab.evaluate.run` (``--agent``, default ``improved_astar``, on
``--episodes`` lab episodes, default 200, 5 people, no files written), timed wall-clock around the call.

* **Local runs.** This process is warmed by one untimed episode first (imports, kernels), so
  ``--workers 1`` pays none of that; ``--workers 2``'s time includes its pool's start-up (two spawned
  processes importing and warming up: a few seconds, which :func:`run` gives no way to exclude).
* **Ray.** The cluster (:func:`astarlab.evaluation.ray_cluster.local_cluster`: ``ray start --head`` +
  ``ray start --address``, in a loopback-only network namespace where the machine permits one) is
  started before and stopped after; nothing of that is timed. A driver process in the cluster's
  namespace connects (``ray.init``), warms itself with one local episode and the actors with an
  untimed :data:`WARM_EPISODES`-episode run (:func:`~astarlab.evaluation.ray_backend.keep_actors`
  keeps them), and then times the run: everything per episode is inside (submission, the episode on
  an actor, the row and trajectory back through the object store, the journal callback), the
  cluster's and the actors' start-up are not. It also prints the CPU time per episode that each kind
  of process spent during the timed run -- the actors (``ray::EpisodeRunner``), the driver, and Ray's
  daemons (raylets, GCS, dashboard / runtime-env agents), which on this machine share the two cores
  with the actors.
* **Overhead per episode** of a parallel run with ``C`` CPUs: ``(C x wall - sum of the run's own
  episode_wall_s) / episodes`` -- the CPU time per episode not spent inside an episode (goal <= 10 ms
  for Ray). Episodes slowed by CPU contention (Ray's daemons, the driver) hide part of it, so the
  same with ``--workers 1``'s mean episode time in place of the run's own is printed too
  ("vs w1").

It prints episodes/s, the ratios Ray / ``--workers 1`` (goal >= 1.7 on two cores) and Ray /
``--workers 2`` (goal >= 0.9), both overheads, and whether the three runs' non-timing columns are equal.

Usage: ``python benchmarks/evaluate.py [--episodes 200] [--agent improved_astar] [--skip-ray]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from astarlab.evaluate import TIMING_COLUMNS, run

#: Episodes of the untimed run that starts and warms the Ray actors.
WARM_EPISODES = 4
RAY_DRIVER = """
import json, sys, time
import ray
from astarlab.evaluate import TIMING_COLUMNS, run
from astarlab.evaluation import ray_backend
agent, episodes, address, warm = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
kw = dict(agents=[agent], scenario="lab", humans=5, out=False, progress=False, plots=False)
run(episodes=1, **kw)  # this process: imports, kernels
ray.init(address=address, log_to_driver=False)
with ray_backend.keep_actors():
    run(episodes=warm, backend="ray", ray_address=address, **kw)  # the actors: start-up, warm-up
    print("READY", flush=True)  # the benchmark reads the cluster's CPU times, then answers
    sys.stdin.readline()
    c0, t0 = time.process_time(), time.perf_counter()
    table = run(episodes=episodes, backend="ray", ray_address=address, **kw)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print("DONE", flush=True)
    sys.stdin.readline()
rows = [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in table.episodes]
inside = sum(r["episode_wall_s"] or 0.0 for r in table.episodes)
print("RESULT" + json.dumps({"wall": wall, "inside": inside, "driver_cpu": cpu, "rows": rows}))
"""


def _report(label: str, cpus: int, episodes: int, wall: float, inside: float, w1_episode) -> dict:
    overhead_ms = 1000 * (cpus * wall - inside) / episodes
    vs_w1 = "" if w1_episode is None else f"   vs w1 {1000 * (cpus * wall / episodes - w1_episode):7.1f} ms"
    print(f"{label:<22} {episodes / wall:7.2f} episodes/s   wall {wall:7.1f} s   mean episode "
          f"{inside / episodes * 1000:7.1f} ms   overhead/episode {overhead_ms:7.1f} ms{vs_w1}",
          flush=True)  # fmt: skip
    return {"rate": episodes / wall, "overhead_ms": overhead_ms, "episode_s": inside / episodes}


def timed(label: str, cpus: int, episodes: int, agent: str, w1_episode=None, **kw) -> dict:
    t0 = time.perf_counter()
    table = run(agents=[agent], scenario="lab", episodes=episodes, humans=5, out=False, progress=False,
                plots=False, **kw)  # fmt: skip
    wall = time.perf_counter() - t0
    inside = sum(r["episode_wall_s"] or 0.0 for r in table.episodes)
    res = _report(label, cpus, episodes, wall, inside, w1_episode)
    res["rows"] = [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in table.episodes]
    return res


def _cpu_times(procs) -> dict:
    """``pid -> (group, CPU seconds)`` of psutil processes (group: the ``ray::`` title or the name)."""
    import psutil

    out = {}
    for p in procs:
        try:
            t = p.cpu_times()
            title = (p.cmdline() or [""])[0]
            out[p.pid] = (title if title.startswith("ray::") else p.name(), t.user + t.system)
        except psutil.Error:
            pass
    return out


def _until(driver, word: str, err) -> None:
    """Read the driver's stdout up to the line ``word``; its stderr (the file ``err``) if it ends first."""
    for line in driver.stdout:
        if line.strip() == word:
            return
    driver.wait()
    err.seek(0)
    tail = err.read()[-3000:]
    raise SystemExit(f"the Ray driver ended (exit {driver.returncode}) before printing {word}:\n{tail}")


def timed_ray(episodes: int, agent: str, w1_episode: float) -> dict:
    """The Ray run on a fresh two-node cluster, from a driver in the cluster's namespace; also the CPU
    time each kind of cluster process spent during the timed run (read from /proc via psutil)."""
    from astarlab.evaluation.ray_cluster import (
        cluster_processes,
        local_cluster,
        namespace_prefix,
        wildcard_listeners,
    )

    with local_cluster(nodes=2, cpus_per_node=1, isolate=True) as cluster:
        where = "a loopback-only network namespace" if cluster.isolated else (
            f"this machine's network (no namespace: {namespace_prefix()[1]})")  # fmt: skip
        print(f"ray cluster {cluster.address} in {where}; non-loopback listeners: "
              f"{wildcard_listeners(cluster)}", flush=True)  # fmt: skip
        env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
        argv = [sys.executable, "-c", RAY_DRIVER, agent, str(episodes), cluster.address, str(WARM_EPISODES)]
        err = tempfile.TemporaryFile("w+")  # not a pipe: nobody reads it until the driver ends
        with err, subprocess.Popen(cluster.command(argv), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                   stderr=err, text=True, env=env) as driver:  # fmt: skip
            _until(driver, "READY", err)
            before = _cpu_times(cluster_processes(cluster))
            driver.stdin.write("\n")
            driver.stdin.flush()
            _until(driver, "DONE", err)
            after = _cpu_times(cluster_processes(cluster))
            driver.stdin.write("\n")
            driver.stdin.flush()
            stdout, _ = driver.communicate()
            err.seek(0)
            stderr = err.read()
    if driver.returncode or "RESULT" not in stdout:
        raise SystemExit(f"the Ray driver failed (exit {driver.returncode}):\n{stderr[-3000:]}")
    out = json.loads(stdout.split("RESULT", 1)[1])
    rep = _report("ray, 2-node cluster", 2, episodes, out["wall"], out["inside"], w1_episode)
    groups: dict[str, float] = {"driver": out["driver_cpu"]}
    for pid, (group, t) in after.items():
        groups[group] = groups.get(group, 0.0) + t - before.get(pid, (group, 0.0))[1]
    print("  CPU per episode during the timed run: " + ", ".join(
        f"{g} {1000 * t / episodes:.1f} ms" for g, t in sorted(groups.items(), key=lambda kv: -kv[1])))
    rep["rows"] = out["rows"]
    return rep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--agent", default="improved_astar")
    ap.add_argument("--skip-ray", action="store_true", help="only the local runs")
    args = ap.parse_args()
    print(f"{args.episodes} lab episodes of {args.agent}, 5 people; {os.cpu_count()} cores; "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)  # fmt: skip
    # this process imports, compiles / loads the kernels and validates once before anything is timed
    run(agents=[args.agent], scenario="lab", episodes=1, humans=5, out=False, progress=False, plots=False)
    res = {"w1": timed("--workers 1", 1, args.episodes, args.agent, workers=1)}
    w1_episode = res["w1"]["episode_s"]
    res["w2"] = timed("--workers 2", 2, args.episodes, args.agent, w1_episode, workers=2)
    if not args.skip_ray:
        res["ray"] = timed_ray(args.episodes, args.agent, w1_episode)
        print(f"ray / --workers 1: {res['ray']['rate'] / res['w1']['rate']:.2f}x (goal >= 1.7)   "
              f"ray / --workers 2: {res['ray']['rate'] / res['w2']['rate']:.2f}x (goal >= 0.9)   "
              f"ray overhead/episode: {res['ray']['overhead_ms']:.1f} ms (goal <= 10)")  # fmt: skip
    print(f"--workers 2 / --workers 1: {res['w2']['rate'] / res['w1']['rate']:.2f}x; "
          f"load average now {os.getloadavg()[0]:.2f}")  # fmt: skip
    nan_safe = [[{k: (None if v != v else v) for k, v in r.items()} for r in res[k]["rows"]] for k in res]
    print("non-timing columns identical across the runs:", all(x == nan_safe[0] for x in nan_safe))


if __name__ == "__main__":
    main()
