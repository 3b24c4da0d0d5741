"""Stable-Baselines3 callbacks of the training script: a tqdm progress bar, the periodic success-rate
evaluation (``evaluations.csv``, best model under ``best/``) and a wall-time limit. Imports
Stable-Baselines3, so the training script imports this module only when it trains."""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from .rl import save_policy_config
from .training_eval import run_episodes, summarize


class TqdmCallback(BaseCallback):
    """Progress bar on plain tqdm (SB3's own bar needs ``rich``, which AStarLab does not depend on)."""

    def __init__(self, total: int):
        super().__init__()
        self.total = total
        self.bar = None
        self.start = 0

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self.start = self.num_timesteps
        self.bar = tqdm(total=self.total, unit="step", mininterval=2.0, dynamic_ncols=True)

    def _on_step(self) -> bool:
        delta = min(self.num_timesteps - self.start, self.total) - self.bar.n
        if delta > 0:
            self.bar.update(delta)
        return True

    def set_postfix(self, **kw) -> None:
        if self.bar is not None:
            self.bar.set_postfix(**kw)

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


class SuccessEvalCallback(BaseCallback):
    """Every ``eval_freq`` timesteps: deterministic episodes on fixed seeds, success rate to a CSV."""

    def __init__(self, eval_env, seeds, eval_freq: int, csv_path: Path, progress=None, best_dir=None,
                 policy_config=None):
        super().__init__()
        self.policy_config = policy_config
        self.eval_env = eval_env
        self.seeds = list(seeds)
        self.eval_freq = int(eval_freq)
        self.csv_path = Path(csv_path)
        self.progress = progress
        self.best_dir = best_dir
        self.best = -1.0
        self.last_eval = 0
        self.history: list[dict[str, Any]] = []

    def _init_callback(self) -> None:
        if self.history:  # evaluated before learn() (BC warm start): keep those rows
            return
        with self.csv_path.open("w", newline="") as f:
            csv.writer(f).writerow(["timesteps", "mean_reward", "success_rate"])

    def evaluate(self) -> None:
        self.last_eval = self.num_timesteps
        summary = summarize(run_episodes(self.model, self.training_env, self.eval_env, self.seeds))
        row = {
            "timesteps": int(self.num_timesteps),
            "mean_reward": summary["mean_reward"],
            "success_rate": summary["success_rate"],
        }
        self.history.append({**row, "outcomes": summary["outcomes"]})
        with self.csv_path.open("a", newline="") as f:
            csv.writer(f).writerow(
                [row["timesteps"], f"{row['mean_reward']:.4f}", f"{row['success_rate']:.4f}"]
            )
        if getattr(self.model, "_logger", None) is not None:  # none before learn() (BC warm start)
            self.logger.record("eval/success_rate", row["success_rate"])
            self.logger.record("eval/mean_reward", row["mean_reward"])
        if self.progress is not None:
            self.progress.set_postfix(
                success=f"{row['success_rate']:.2f}", reward=f"{row['mean_reward']:.1f}"
            )
        from tqdm.auto import tqdm

        tqdm.write(
            f"[eval] t={row['timesteps']} success_rate={row['success_rate']:.3f} "
            f"mean_reward={row['mean_reward']:.2f} outcomes={summary['outcomes']}",
            file=sys.stderr,
        )
        if self.best_dir is not None and row["success_rate"] > self.best:
            self.best = row["success_rate"]
            self.best_dir.mkdir(parents=True, exist_ok=True)
            self.model.save(self.best_dir / "model.zip")
            self.training_env.save(str(self.best_dir / "vecnormalize.pkl"))
            if self.policy_config is not None:
                save_policy_config(self.best_dir, self.policy_config.get("subgoal"))

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.num_timesteps - self.last_eval >= self.eval_freq:
            self.evaluate()
        return True


class WallTimeLimit(BaseCallback):
    """Stops training (at the next step) once ``minutes`` of wall time have passed."""

    def __init__(self, minutes: float):
        super().__init__()
        self.seconds = 60.0 * float(minutes)
        self.t0 = 0.0
        self.hit = False

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        if time.perf_counter() - self.t0 > self.seconds:
            self.hit = True
            return False
        return True
