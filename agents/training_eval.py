"""Deterministic evaluation of a trained policy: episodes on fixed seeds, their summary, and the final
held-out run (``heldout.csv``)."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from .training_common import HELDOUT_SEED_BASE, make_env


def run_episodes(model, normalizer, env, seeds, deterministic: bool = True, max_steps: int = 100_000):
    """Run one episode per seed; ``normalizer`` is a VecNormalize (or None). Returns a list of dicts."""
    results = []
    for seed in seeds:
        obs, info = env.reset(seed=int(seed))
        total, steps = 0.0, 0
        while True:
            nobs = normalizer.normalize_obs(obs) if normalizer is not None else obs
            action, _ = model.predict(nobs, deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            steps += 1
            if terminated or truncated:
                break
            if steps >= max_steps:
                raise RuntimeError(f"episode with seed {seed} did not end within {max_steps} steps")
        results.append(
            {
                "seed": int(seed),
                "return": total,
                "steps": steps,
                "is_success": bool(info.get("is_success", False)),
                "outcome": str(info.get("outcome", "success" if info.get("is_success") else "unknown")),
            }
        )
    return results


def summarize(results) -> dict[str, Any]:
    n = len(results)
    succ = sum(r["is_success"] for r in results)
    return {
        "episodes": n,
        "successes": succ,
        "success_rate": succ / n if n else float("nan"),
        "mean_reward": float(np.mean([r["return"] for r in results])) if n else float("nan"),
        "mean_steps": float(np.mean([r["steps"] for r in results])) if n else float("nan"),
        "outcomes": dict(Counter(r["outcome"] for r in results)),
    }


def heldout_evaluation(model, normalizer, env_id, eval_config, episodes, out: Path,
                       subgoal: dict | None = None):
    """``episodes`` deterministic episodes on seeds ``HELDOUT_SEED_BASE + k``, one row each to
    ``out/heldout.csv``; returns their :func:`summarize`."""
    env = make_env(env_id, eval_config, subgoal)
    try:
        seeds = [HELDOUT_SEED_BASE + k for k in range(episodes)]
        results = run_episodes(model, normalizer, env, seeds)
    finally:
        env.close()
    with (out / "heldout.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["seed", "is_success", "outcome", "steps", "return"])
        w.writeheader()
        for r in results:
            w.writerow({k: r[k] for k in w.fieldnames})
    return summarize(results)

