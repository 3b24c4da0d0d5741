"""Several training seeds in one command: ``train.py --seeds 0 1 2 [--backend local|ray] [--ray-address A]
--out DIR ...`` (every other option as for one run).

Each seed is one ordinary run of :func:`astarlab.agents.train.main` with ``--seed k --out DIR/seed<k>``
(its folder exactly as a single run writes it). ``--backend local`` (default) trains them one after the
other in this process; ``--backend ray`` makes each a Ray task asking for ``--torch-threads`` CPUs (its
own torch thread count), on ``--ray-address`` or on a local Ray instance started for the command.
Then ``DIR/learning_curve.csv`` (``timesteps, seeds, mean_success_rate, success_ci_low, success_ci_high,
mean_reward, reward_ci_low, reward_ci_high``: the mean over the seeds of each run's ``evaluations.csv``
at every evaluation step all runs reached, with a 95 % Student-t interval; a single seed has no
interval) and ``DIR/learning_curve.png`` are written. The exit status is the worst of the runs'.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import math
import os
from pathlib import Path

import numpy as np

CURVE_COLUMNS = ("timesteps", "seeds", "mean_success_rate", "success_ci_low", "success_ci_high",
                 "mean_reward", "reward_ci_low", "reward_ci_high")  # fmt: skip


def split_args(argv: list[str]):
    """``(seeds, backend, ray_address, out, torch_threads, rest)``: the multi-seed options and the argv
    left for every run (``--seed``/``--out`` removed). SystemExit naming a bad combination."""
    p = argparse.ArgumentParser(prog="astarlab-train --seeds", add_help=False)
    p.add_argument("--seeds", type=int, nargs="+", required=True)
    p.add_argument("--backend", choices=("local", "ray"), default="local")
    p.add_argument("--ray-address", default=None)
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--torch-threads", type=int, default=1)
    known, rest = p.parse_known_args(argv)
    if known.seed is not None:
        raise SystemExit("train.py: give either --seed or --seeds, not both")
    if len(set(known.seeds)) != len(known.seeds):
        raise SystemExit(f"train.py: --seeds must be distinct, got {known.seeds}")
    if known.ray_address is not None and known.backend != "ray":
        raise SystemExit("train.py: --ray-address needs --backend ray")
    if known.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise SystemExit("train.py: --backend ray needs Ray: pip install 'astarlab[ray]'")
    rest = [*rest, "--torch-threads", str(max(1, known.torch_threads))]
    return known.seeds, known.backend, known.ray_address, Path(known.out), max(1, known.torch_threads), rest


def train_one(rest: list[str], seed: int, out: str) -> int:
    """One run: ``train.main(rest + --seed seed --out out)``; its exit status."""
    from .train import main

    return int(main([*rest, "--seed", str(seed), "--out", str(out)]) or 0)


def _run_ray(rest, seeds, out: Path, address, threads: int) -> list[int]:
    import ray

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    started = not ray.is_initialized()
    if started:
        kw = {"address": address} if address else {"include_dashboard": False}
        ray.init(log_to_driver=False, **kw)
    try:
        task = ray.remote(train_one).options(num_cpus=threads, max_retries=1)
        refs = [task.remote(rest, s, str(out / f"seed{s}")) for s in seeds]
        return [int(c) for c in ray.get(refs)]
    finally:
        if started:
            ray.shutdown()


def _read_curve(path: Path) -> dict[int, tuple[float, float]]:
    with path.open() as f:
        return {
            int(r["timesteps"]): (float(r["success_rate"]), float(r["mean_reward"]))
            for r in csv.DictReader(f)
        }


def _mean_ci(values) -> tuple[float, float, float]:
    from scipy import stats

    v = np.asarray(values, dtype=float)
    mean = float(v.mean())
    if len(v) < 2:
        return mean, math.nan, math.nan
    half = float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return mean, mean - half, mean + half


def aggregate(out: Path, seeds) -> list[dict]:
    """Write ``learning_curve.csv`` / ``.png`` from ``out/seed<k>/evaluations.csv``; returns the rows."""
    curves = [_read_curve(out / f"seed{s}" / "evaluations.csv") for s in seeds
              if (out / f"seed{s}" / "evaluations.csv").exists()]  # fmt: skip
    steps = sorted(set.intersection(*(set(c) for c in curves))) if curves else []
    rows = []
    for t in steps:
        succ = _mean_ci([c[t][0] for c in curves])
        rew = _mean_ci([c[t][1] for c in curves])
        rows.append(dict(zip(CURVE_COLUMNS, (t, len(curves), *succ, *rew), strict=True)))
    with (out / "learning_curve.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_COLUMNS)
        w.writeheader()
        w.writerows(
            {k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()} for r in rows
        )
    _plot(out / "learning_curve.png", rows, len(curves))
    return rows


def _plot(path: Path, rows: list[dict], n: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    t = [r["timesteps"] for r in rows]
    for ax, key, title in ((axes[0], "success", "success rate"), (axes[1], "reward", "mean reward")):
        mean = "mean_success_rate" if key == "success" else "mean_reward"
        ax.plot(t, [r[mean] for r in rows], marker="o")
        ax.fill_between(
            t, [r[f"{key}_ci_low"] for r in rows], [r[f"{key}_ci_high"] for r in rows], alpha=0.25
        )
        ax.set_xlabel("timesteps")
        ax.set_title(f"{title}: mean of {n} seed(s), 95 % interval")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str]) -> int:
    seeds, backend, address, out, threads, rest = split_args(argv)
    out.mkdir(parents=True, exist_ok=True)
    if backend == "ray":
        codes = _run_ray(rest, seeds, out, address, threads)
    else:
        codes = [train_one(rest, s, str(out / f"seed{s}")) for s in seeds]
    rows = aggregate(out, seeds)
    print(f"wrote {out}/seed{{{','.join(map(str, seeds))}}}/ and learning_curve.csv/.png ({len(rows)} steps)")
    return max(codes)
