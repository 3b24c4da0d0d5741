"""Train a PPO or SAC policy on ``AStarLab-v0`` with Stable-Baselines3.

Usage::

    python -m astarlab.agents.train --algo ppo --timesteps 1500000 --n-envs 2 --seed 0 \\
        --scenario lab --humans 5 --out runs/ppo_lab [--tensorboard] [--eval-freq 50000] \\
        [--eval-episodes 20] [--subgoal | --no-subgoal] [--lookahead 0.5] [--subgoal-margin 0.1]

What it does:

* builds ``--n-envs`` copies of ``AStarLab-v0`` with :func:`stable_baselines3.common.env_util.make_vec_env`
  (``SubprocVecEnv`` when ``--n-envs > 1``, else ``DummyVecEnv``), environment ``i`` seeded with ``seed + i``
  at its first reset (later resets continue that RNG stream);
* with ``--subgoal`` (the default) wraps every environment (training, evaluation, held-out) in
  :class:`astarlab.agents.rl.SubgoalObservation`: the policy also sees ``obs["subgoal"]``, the
  distance/bearing of the point ``--lookahead`` metres ahead along an improved-A* path planned at reset
  on the static map inflated by robot radius + ``--subgoal-margin`` (an RL local planner; the lab's
  doors cannot be found from the straight-line goal bearing alone). The choice is saved as
  ``policy_config.json`` next to the model, which the PPO/SAC agents and ``--eval-only`` read;
* wraps them in :class:`~stable_baselines3.common.vec_env.VecNormalize` (observations normalised, training
  rewards scaled); the statistics are saved next to the model as ``vecnormalize.pkl``, needed to run it;
* trains a ``MultiInputPolicy`` (one MLP per head, ``--net-arch``, default 128-128) with a tqdm progress bar;
* every ``--eval-freq`` timesteps runs ``--eval-episodes`` deterministic episodes on the fixed seeds
  ``EVAL_SEED_BASE + k`` and appends ``timesteps, mean_reward, success_rate`` (``info["is_success"]``) to
  ``evaluations.csv``; saves periodic checkpoints under ``checkpoints/``; writes tensorboard logs to
  ``tb/`` with ``--tensorboard`` (only when tensorboard is importable);
* at the end writes ``model.zip``, ``vecnormalize.pkl``, ``policy_config.json``, ``heldout.csv`` (one row
  per held-out episode) and
  ``TRAINING.txt`` (the exact command, timesteps, seed, wall time and the success rate measured on
  ``--heldout-episodes`` seeds ``HELDOUT_SEED_BASE + k``, which no training or periodic-evaluation reset
  uses).

``--bc-steps N`` (PPO) warm-starts the policy by behaviour cloning before PPO: a teacher agent from the
registry (``--bc-teacher``, default ``improved_astar``, which sees what the policy's robot sees: static map,
pose, lidar) drives episodes seeded ``BC_SEED_BASE + k`` until ``N`` steps of its *successful* episodes are
collected; the observation statistics are initialised from them, the policy mean is fitted to the
teacher's actions (MSE) and the value head to the normalised discounted returns, for ``--bc-epochs``.

``--dagger-iters K`` (with ``--bc-steps``) then runs K rounds of DAgger (Ross, Gordon & Bagnell 2011)
before PPO: round ``i`` drives ``--dagger-episodes`` episodes (seeds ``DAGGER_SEED_BASE + 1000 i + k``)
with the teacher's action executed with probability ``--dagger-beta ** (i + 1)`` and the current
policy's mean action otherwise, labels every visited state with the action the teacher would take there
(the teacher runs alongside, tracking and replanning from wherever the robot actually is), adds these
states to the data set and refits the policy on all of it. Plain behaviour cloning only sees the
teacher's own states, so the cloned policy drifts into states it never saw (door jambs) and hits walls;
DAgger trains exactly on those. The success rate of the policy alone is measured on the
periodic-evaluation seeds after every round and written to ``TRAINING.txt``.

``--eval-only DIR`` skips training and only measures the held-out success rate of the model saved in ``DIR``
(with the subgoal setting of its ``policy_config.json``; none = plain observations).
Environment config keys can be set with ``--config key=value`` (values parsed as YAML; repeatable) for
training and ``--eval-config key=value`` for evaluation only (held-out and periodic evaluation use the
training config, then ``--eval-scenario``/``--eval-humans``, then ``--eval-config``).
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import shlex
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

ENV_ID = "AStarLab-v0"
EVAL_SEED_BASE = 500_000
HELDOUT_SEED_BASE = 1_000_000
BC_SEED_BASE = 2_000_000
DAGGER_SEED_BASE = 3_000_000
ALGOS = ("ppo", "sac")


# --------------------------------------------------------------------------- environments
def make_env(env_id: str = ENV_ID, config: dict | None = None, subgoal: dict | None = None):
    """Make one environment, wrapped in :class:`~astarlab.agents.rl.SubgoalObservation` (``subgoal`` =
    its keyword arguments) unless ``subgoal`` is None; a module-level function so SubprocVecEnv workers
    can unpickle it."""
    import gymnasium as gym

    import astarlab  # noqa: F401  (registers AStarLab-v0 in worker processes)

    env = gym.make(env_id, config=dict(config or {}))
    if subgoal is not None:
        from .rl import SubgoalObservation

        env = SubgoalObservation(env, **subgoal)
    return env


def _env_factory(env_id: str, config: dict, subgoal: dict | None = None):
    from functools import partial

    return partial(make_env, env_id, dict(config), None if subgoal is None else dict(subgoal))


def parse_config_items(items: list[str] | None) -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, values parsed as YAML (``3`` -> int, ``[1, 2]`` -> list, ``null``)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--config/--eval-config expects key=value, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ValueError(f"--config/--eval-config expects key=value, got {item!r}")
        parsed = yaml.safe_load(value)
        if isinstance(parsed, list):
            parsed = tuple(parsed)
        out[key] = parsed
    return out


# --------------------------------------------------------------------------- evaluation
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


def _callbacks_module():
    from stable_baselines3.common.callbacks import BaseCallback

    from .rl import save_policy_config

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

    return TqdmCallback, SuccessEvalCallback, WallTimeLimit


# --------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m astarlab.agents.train", description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--n-envs", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario", default="lab")
    p.add_argument("--humans", type=int, default=5, help="config num_humans for training")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--config", action="append", metavar="KEY=VALUE", help="env config override (training+eval)"
    )
    p.add_argument(
        "--eval-config", action="append", metavar="KEY=VALUE", help="env config override (eval only)"
    )
    p.add_argument("--eval-scenario", default=None, help="scenario for evaluation (default: --scenario)")
    p.add_argument(
        "--eval-humans", type=int, default=None, help="num_humans for evaluation (default: --humans)"
    )
    p.add_argument(
        "--subgoal",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="add obs['subgoal'] (carrot on an improved-A* path on the static map; default on)",
    )
    p.add_argument("--lookahead", type=float, default=0.5, help="subgoal lookahead along the path (m)")
    p.add_argument(
        "--subgoal-margin", type=float, default=0.1, help="subgoal path inflation beyond the robot radius (m)"
    )
    p.add_argument("--eval-freq", type=int, default=50_000, help="timesteps between evaluations (0 = off)")
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--heldout-episodes", type=int, default=50, help="final held-out episodes (0 = skip)")
    p.add_argument(
        "--checkpoint-freq", type=int, default=100_000, help="timesteps between checkpoints (0 = off)"
    )
    p.add_argument("--tensorboard", action="store_true", help="write tensorboard logs to OUT/tb")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--net-arch", default="128,128", help="hidden sizes of each MLP head")
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--n-steps", type=int, default=1024, help="PPO rollout length per env")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--n-epochs", type=int, default=10, help="PPO epochs per update")
    p.add_argument("--buffer-size", type=int, default=100_000, help="SAC replay buffer size")
    p.add_argument("--learning-starts", type=int, default=1_000, help="SAC steps before learning")
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--bc-steps", type=int, default=0, help="PPO: behaviour-cloning warm-start steps (0=off)")
    p.add_argument("--bc-teacher", default="improved_astar", help="registry agent used as BC teacher")
    p.add_argument(
        "--bc-teacher-param", action="append", metavar="KEY=VALUE",
        help="a parameter of the teacher agent (YAML value; repeatable), e.g. safety_margin=0.15",
    )
    p.add_argument("--bc-epochs", type=int, default=10)
    p.add_argument("--bc-log-std", type=float, default=-1.0, help="policy log std after the BC warm start")
    p.add_argument("--dagger-iters", type=int, default=0, help="PPO: DAgger rounds after the BC warm start")
    p.add_argument("--dagger-episodes", type=int, default=40, help="episodes per DAgger round")
    p.add_argument(
        "--dagger-beta", type=float, default=0.5, help="teacher-executes probability base (beta ** (round+1))"
    )
    p.add_argument(
        "--max-train-minutes",
        type=float,
        default=None,
        help="stop learning after this wall time (the timesteps actually done are recorded)",
    )
    p.add_argument(
        "--init-from", default=None, help="continue training from a saved model dir/zip (same algo)"
    )
    p.add_argument(
        "--eval-only", default=None, metavar="DIR", help="only measure the model in DIR on held-out seeds"
    )
    p.add_argument("--env-id", default=ENV_ID, help=argparse.SUPPRESS)
    p.add_argument("--vec-env", choices=("auto", "dummy", "subproc"), default="auto", help=argparse.SUPPRESS)
    return p


def _discounted_returns(rewards, gamma: float) -> list[float]:
    """``G_t = r_t + gamma * G_{t+1}`` for every step of one episode."""
    g, rets = 0.0, []
    for r in reversed(rewards):
        g = r + gamma * g
        rets.append(g)
    return rets[::-1]


def _teacher_view(obs) -> dict:
    """What the teacher agent sees: the env observation without the policy's sub-goal."""
    return {k: v for k, v in obs.items() if k != "subgoal"}


def _labelled_episode(env, agent, seed: int, execute):
    """One episode seeded ``seed`` in which the teacher ``agent`` labels every state with its action.
    ``execute(obs, action, label)`` returns the action stepped (``action`` is the teacher's own, ``label``
    the same clipped to [-1, 1]). Returns (observations, labels, rewards, last info)."""
    obs, info = env.reset(seed=seed)
    agent.reset(_teacher_view(obs), info)
    ep_obs, labels, rewards = [], [], []
    while True:
        a = agent.act(_teacher_view(obs), info)
        label = np.clip(a, -1.0, 1.0)
        ep_obs.append(obs)
        labels.append(label)
        obs, r, terminated, truncated, info = env.step(execute(ep_obs[-1], a, label))
        rewards.append(float(r))
        if terminated or truncated:
            return ep_obs, labels, rewards, info


def _append_obs(keep_obs: dict, ep_obs) -> None:
    for o in ep_obs:
        for key, v in o.items():
            keep_obs.setdefault(key, []).append(np.asarray(v, np.float32))


def collect_teacher(env_id, config, subgoal, steps: int, teacher: str = "improved_astar", gamma=0.99,
                    teacher_params: dict | None = None):
    """Observations (the policy's view), teacher actions and discounted returns of the teacher's successful
    episodes, seeds ``BC_SEED_BASE + k``, until ``steps`` transitions. Returns (obs dict, actions, returns,
    rewards-per-episode list, stats)."""
    from .registry import make_agent

    env = make_env(env_id, config, subgoal)
    agent = make_agent(teacher, env.unwrapped, **dict(teacher_params or {}))
    keep_obs: dict[str, list] = {}
    keep_act, keep_ret, ep_rewards = [], [], []
    outcomes: Counter = Counter()
    n, k = 0, 0
    try:
        while n < steps:
            if k >= max(20, steps // 10):
                break
            ep_obs, ep_act, ep_rew, info = _labelled_episode(env, agent, BC_SEED_BASE + k,
                                                             lambda o, a, label: a)
            k += 1
            outcomes[str(info.get("outcome"))] += 1
            if not info.get("is_success", False):
                continue
            keep_ret.extend(_discounted_returns(ep_rew, gamma))
            keep_act.extend(ep_act)
            ep_rewards.append(ep_rew)
            _append_obs(keep_obs, ep_obs)
            n += len(ep_act)
    finally:
        env.close()
    if n == 0:
        raise RuntimeError(f"BC teacher {teacher!r} succeeded in none of {k} episodes {dict(outcomes)}")
    obs_arr = {key: np.stack(v) for key, v in keep_obs.items()}
    stats = {"teacher": teacher, "episodes": k, "outcomes": dict(outcomes), "steps": n}
    return obs_arr, np.asarray(keep_act, np.float32), np.asarray(keep_ret, np.float64), ep_rewards, stats


def dagger_rollouts(model, venv_n, env_id, config, subgoal, episodes: int, seed_base: int, beta: float,
                    teacher: str = "improved_astar", gamma: float = 0.99, rng=None,
                    teacher_params: dict | None = None):
    """One DAgger round: ``episodes`` episodes seeded ``seed_base + k``; at every step the teacher (a
    registry agent that sees the static map, pose, lidar) labels the state with its action, and the
    executed action is the teacher's with probability ``beta``, else the policy's deterministic action.
    Returns (obs dict, labels, discounted returns, rewards-per-episode list, outcome counts)."""
    from .registry import make_agent

    rng = np.random.default_rng(seed_base) if rng is None else rng

    def execute(o, a, label):
        if rng.random() < beta:
            return label
        return model.predict(venv_n.normalize_obs(o), deterministic=True)[0]

    env = make_env(env_id, config, subgoal)
    agent = make_agent(teacher, env.unwrapped, **dict(teacher_params or {}))
    keep_obs: dict[str, list] = {}
    keep_act, keep_ret, ep_rewards = [], [], []
    outcomes: Counter = Counter()
    try:
        for k in range(int(episodes)):
            ep_obs, labels, ep_rew, info = _labelled_episode(env, agent, seed_base + k, execute)
            _append_obs(keep_obs, ep_obs)
            keep_act.extend(labels)
            outcomes[str(info.get("outcome"))] += 1
            keep_ret.extend(_discounted_returns(ep_rew, gamma))
            ep_rewards.append(ep_rew)
    finally:
        env.close()
    obs_arr = {key: np.stack(v) for key, v in keep_obs.items()}
    return obs_arr, np.asarray(keep_act, np.float32), np.asarray(keep_ret, np.float64), ep_rewards, outcomes


def _reset_normalizer(venv_n) -> None:
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    venv_n.ret_rms = RunningMeanStd(shape=())


def behaviour_clone(model, venv_n, obs, actions, returns, ep_rewards, epochs: int, seed: int, lr=1e-3):
    """Fit ``model.policy`` (SB3 ActorCritic) to teacher data: VecNormalize statistics from the data, MSE
    of the Gaussian mean to the actions, MSE of the value to the returns scaled as VecNormalize would scale
    rewards. Returns the final losses."""
    import torch

    for key, rms in venv_n.obs_rms.items():
        rms.mean = obs[key].mean(axis=0).astype(np.float64)
        rms.var = obs[key].var(axis=0).astype(np.float64)
        rms.count = float(len(obs[key]))
    for ep in ep_rewards:  # VecNormalize's running discounted return, per episode
        ret = 0.0
        run = []
        for r in ep:
            ret = ret * venv_n.gamma + r
            run.append(ret)
        venv_n.ret_rms.update(np.asarray(run))
    scale = float(np.sqrt(venv_n.ret_rms.var + venv_n.epsilon))
    nobs = venv_n.normalize_obs({k: v.copy() for k, v in obs.items()})
    target_v = np.clip(returns / scale, -venv_n.clip_reward, venv_n.clip_reward).astype(np.float32)
    policy = model.policy
    policy.set_training_mode(True)
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    n = len(actions)
    act_t = torch.as_tensor(actions)
    val_t = torch.as_tensor(target_v)
    losses = (float("nan"), float("nan"))
    for _ in range(int(epochs)):
        perm = rng.permutation(n)
        for i in range(0, n, 256):
            idx = perm[i : i + 256]
            batch = {k: torch.as_tensor(v[idx]) for k, v in nobs.items()}
            features = policy.extract_features(batch)
            if policy.share_features_extractor:
                latent_pi, latent_vf = policy.mlp_extractor(features)
            else:
                latent_pi = policy.mlp_extractor.forward_actor(features[0])
                latent_vf = policy.mlp_extractor.forward_critic(features[1])
            mean = policy.action_net(latent_pi)
            value = policy.value_net(latent_vf).squeeze(-1)
            loss_pi = torch.nn.functional.mse_loss(mean, act_t[idx])
            loss_v = torch.nn.functional.mse_loss(value, val_t[idx])
            opt.zero_grad()
            (loss_pi + 0.5 * loss_v).backward()
            opt.step()
            losses = (loss_pi.item(), loss_v.item())
    policy.set_training_mode(False)
    return losses


def run_dagger(model, venv_n, args, train_config, eval_config, subgoal, obs, act, ret, ep_rewards,
               teacher_params=None):
    """``--dagger-iters`` rounds of :func:`dagger_rollouts`, each refitting on the aggregate; returns a
    per-round record."""
    rounds = []
    eval_env = make_env(args.env_id, eval_config, subgoal)
    seeds = [EVAL_SEED_BASE + k for k in range(args.eval_episodes)]
    rng = np.random.default_rng(args.seed + DAGGER_SEED_BASE)
    try:
        for i in range(int(args.dagger_iters)):
            t0 = time.perf_counter()
            beta = float(args.dagger_beta) ** (i + 1)
            o, a, r, er, outcomes = dagger_rollouts(
                model, venv_n, args.env_id, train_config, subgoal, args.dagger_episodes,
                DAGGER_SEED_BASE + 1000 * i, beta, args.bc_teacher, args.gamma, rng, teacher_params,
            )
            obs = {k: np.concatenate([obs[k], o[k]]) for k in obs}
            act = np.concatenate([act, a])
            ret = np.concatenate([ret, r])
            ep_rewards = list(ep_rewards) + list(er)
            _reset_normalizer(venv_n)
            loss_pi, loss_v = behaviour_clone(model, venv_n, obs, act, ret, ep_rewards, args.bc_epochs,
                                              args.seed + i + 1)
            summary = summarize(run_episodes(model, venv_n, eval_env, seeds)) if seeds else None
            rec = {
                "round": i + 1,
                "beta": round(beta, 4),
                "rollout_outcomes": dict(outcomes),
                "dataset_steps": int(len(act)),
                "loss_pi": loss_pi,
                "eval_success_rate": None if summary is None else summary["success_rate"],
                "eval_outcomes": None if summary is None else summary["outcomes"],
                "wall_s": round(time.perf_counter() - t0, 1),
            }
            rounds.append(rec)
            print(f"[dagger] {json.dumps(rec)}", file=sys.stderr)
    finally:
        eval_env.close()
    return rounds


def _net_arch(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        sizes = []
    if not sizes or min(sizes) <= 0:
        raise ValueError(f"--net-arch must be comma-separated positive ints, got {text!r}")
    return sizes


def _model_files(path: str | Path) -> tuple[Path, Path]:
    path = Path(path)
    if path.is_dir():
        zips = [path / "model.zip"] if (path / "model.zip").exists() else sorted(path.glob("*.zip"))
        if len(zips) != 1:
            raise FileNotFoundError(
                f"expected one model .zip (model.zip) in {path}, found {[str(z) for z in zips]}"
            )
        path = zips[0]
    if not path.exists():
        raise FileNotFoundError(f"model file not found: {path}")
    vn = path.parent / "vecnormalize.pkl"
    if not vn.exists():
        raise FileNotFoundError(
            f"VecNormalize statistics not found: {vn} (saved by train.py next to the model)"
        )
    return path, vn


def _heldout(model, normalizer, env_id, eval_config, episodes, out: Path, subgoal: dict | None = None):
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


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.timesteps <= 0 and args.eval_only is None:
        raise SystemExit("--timesteps must be positive")
    if args.n_envs <= 0:
        raise SystemExit("--n-envs must be positive")
    if args.dagger_iters > 0 and args.bc_steps <= 0:
        raise SystemExit("--dagger-iters needs --bc-steps (the first round's data)")
    if args.dagger_iters > 0 and not 0 < args.dagger_episodes <= 1000:
        raise SystemExit(
            f"--dagger-episodes must be in 1..1000 (1000 seeds per round), got {args.dagger_episodes}"
        )
    if not 0.0 <= args.dagger_beta <= 1.0:
        raise SystemExit(f"--dagger-beta must be in [0, 1], got {args.dagger_beta}")

    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    torch.set_num_threads(max(1, args.torch_threads))
    algo_cls = {"ppo": PPO, "sac": SAC}[args.algo]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "python -m astarlab.agents.train " + shlex.join(argv)

    train_config: dict[str, Any] = {"scenario": args.scenario, "num_humans": args.humans}
    train_config.update(parse_config_items(args.config))
    eval_config = dict(train_config)
    if args.eval_scenario is not None:
        eval_config["scenario"] = args.eval_scenario
    if args.eval_humans is not None:
        eval_config["num_humans"] = args.eval_humans
    eval_config.update(parse_config_items(args.eval_config))

    from .rl import SubgoalTracker, load_policy_config, save_policy_config

    if args.eval_only is not None:
        import pickle

        model_path, vn_path = _model_files(args.eval_only)
        model = algo_cls.load(model_path, device="cpu")
        with vn_path.open("rb") as f:
            normalizer = pickle.load(f)
        normalizer.training = False
        subgoal = load_policy_config(model_path).get("subgoal")
        summary = _heldout(model, normalizer, args.env_id, eval_config, args.heldout_episodes, out, subgoal)
        print(
            json.dumps(
                {"command": command, "eval_config": eval_config, "subgoal": subgoal, **summary},
                default=str,
                indent=2,
            )
        )
        return 0

    subgoal = None
    if args.subgoal:
        subgoal = SubgoalTracker(lookahead=args.lookahead, safety_margin=args.subgoal_margin).config()
    if args.init_from:
        init_sub = load_policy_config(_model_files(args.init_from)[0]).get("subgoal")
        if (init_sub is None) != (subgoal is None):
            raise SystemExit(
                f"--init-from {args.init_from} was trained with subgoal={init_sub}, this run has "
                f"subgoal={subgoal} (pass --subgoal/--no-subgoal to match)"
            )
    save_policy_config(out, subgoal)

    vec_cls = {
        "auto": SubprocVecEnv if args.n_envs > 1 else DummyVecEnv,
        "dummy": DummyVecEnv,
        "subproc": SubprocVecEnv,
    }[args.vec_env]
    venv = make_vec_env(
        _env_factory(args.env_id, train_config, subgoal),
        n_envs=args.n_envs,
        seed=args.seed,
        vec_env_cls=vec_cls,
    )
    if args.init_from:
        import pickle

        init_model, init_vn = _model_files(args.init_from)
        with init_vn.open("rb") as f:
            venv_n = pickle.load(f)
        venv_n.set_venv(venv)
        venv_n.training, venv_n.norm_reward = True, True
    else:
        venv_n = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=args.gamma)
    tb_dir = None
    if args.tensorboard:
        try:
            import tensorboard  # noqa: F401

            tb_dir = str(out / "tb")
        except ImportError:
            print("tensorboard is not installed; --tensorboard ignored", file=sys.stderr)

    arch = _net_arch(args.net_arch)
    common = dict(
        learning_rate=args.lr,
        gamma=args.gamma,
        seed=args.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tb_dir,
    )
    if args.init_from:
        model = algo_cls.load(init_model, env=venv_n, device="cpu", tensorboard_log=tb_dir)
    elif args.algo == "ppo":
        model = PPO(
            "MultiInputPolicy",
            venv_n,
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            n_epochs=args.n_epochs,
            ent_coef=args.ent_coef,
            policy_kwargs=dict(net_arch=dict(pi=arch, vf=arch)),
            **common,
        )
    else:
        model = SAC(
            "MultiInputPolicy",
            venv_n,
            buffer_size=args.buffer_size,
            batch_size=args.batch_size,
            learning_starts=args.learning_starts,
            ent_coef="auto" if args.ent_coef == 0 else args.ent_coef,
            policy_kwargs=dict(net_arch=dict(pi=arch, qf=arch)),
            **common,
        )

    bc_record = None
    if args.bc_steps > 0:
        if args.algo != "ppo" or args.init_from:
            raise SystemExit("--bc-steps needs --algo ppo and no --init-from")
        t_bc = time.perf_counter()
        teacher_params = parse_config_items(args.bc_teacher_param)
        bobs, bact, bret, brews, bstats = collect_teacher(
            args.env_id, train_config, subgoal, args.bc_steps, args.bc_teacher, args.gamma, teacher_params
        )
        loss_pi, loss_v = behaviour_clone(model, venv_n, bobs, bact, bret, brews, args.bc_epochs, args.seed)
        import torch as _torch

        with _torch.no_grad():
            model.policy.log_std.fill_(float(args.bc_log_std))
        bc_record = {**bstats, "teacher_params": teacher_params,
                     "epochs": args.bc_epochs, "loss_pi": loss_pi, "loss_v": loss_v,
                     "log_std": args.bc_log_std, "wall_s": round(time.perf_counter() - t_bc, 1)}
        print(f"[bc] {json.dumps(bc_record)}", file=sys.stderr)
        if args.dagger_iters > 0:
            bc_record["dagger"] = run_dagger(
                model, venv_n, args, train_config, eval_config, subgoal, bobs, bact, bret, brews,
                teacher_params,
            )
            with _torch.no_grad():
                model.policy.log_std.fill_(float(args.bc_log_std))

    TqdmCallback, SuccessEvalCallback, WallTimeLimit = _callbacks_module()
    progress = None if args.no_progress else TqdmCallback(args.timesteps)
    eval_env = make_env(args.env_id, eval_config, subgoal)
    eval_cb = SuccessEvalCallback(
        eval_env,
        [EVAL_SEED_BASE + k for k in range(args.eval_episodes)],
        args.eval_freq,
        out / "evaluations.csv",
        progress=progress,
        best_dir=out / "best",
        policy_config={"subgoal": subgoal},
    )
    callbacks = [eval_cb] + ([progress] if progress is not None else [])
    if args.checkpoint_freq > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(args.checkpoint_freq // args.n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix=args.algo,
                save_vecnormalize=True,
            )
        )
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
        save_policy_config(out / "checkpoints", subgoal)

    limit = None
    if args.max_train_minutes is not None:
        limit = WallTimeLimit(args.max_train_minutes)
        callbacks.append(limit)

    if bc_record is not None and args.eval_episodes > 0 and args.eval_freq > 0:
        eval_cb.init_callback(model)
        eval_cb.evaluate()  # the warm-started policy, at t=0
    t0 = time.perf_counter()
    model.learn(
        total_timesteps=args.timesteps,
        callback=CallbackList(callbacks),
        reset_num_timesteps=not args.init_from,
        tb_log_name=args.algo,
    )
    train_wall = time.perf_counter() - t0
    if args.eval_episodes > 0 and eval_cb.last_eval != model.num_timesteps:
        eval_cb.evaluate()
    model.save(out / "model.zip")
    venv_n.save(str(out / "vecnormalize.pkl"))
    venv_n.close()
    eval_env.close()

    normalizer = venv_n
    normalizer.training = False
    heldout = None
    if args.heldout_episodes > 0:
        heldout = _heldout(model, normalizer, args.env_id, eval_config, args.heldout_episodes, out, subgoal)

    write_training_txt(
        out / "TRAINING.txt",
        command,
        args,
        model,
        train_wall,
        train_config,
        eval_config,
        eval_cb.history,
        heldout,
        stopped_by_time=limit is not None and limit.hit,
        subgoal=subgoal,
        bc=bc_record,
    )
    print(
        f"wrote {out}/model.zip, vecnormalize.pkl, policy_config.json, evaluations.csv, TRAINING.txt",
        file=sys.stderr,
    )
    if heldout is not None:
        print(
            f"held-out success rate {heldout['success_rate']:.3f} on {heldout['episodes']} episodes "
            f"{heldout['outcomes']}",
            file=sys.stderr,
        )
    return 0


def dagger_lines(rounds) -> list[str]:
    """The DAgger rounds of a training record as text lines (none when DAgger was off)."""
    if not rounds:
        return []
    lines = [
        f"DAgger: {len(rounds)} rounds (seeds {DAGGER_SEED_BASE}+1000*(round-1)+k); after each, the policy "
        f"alone on the periodic-evaluation seeds:",
        "  round    beta  dataset steps  eval success  rollout outcomes",
    ]
    for r in rounds:
        ev = "-" if r.get("eval_success_rate") is None else f"{r['eval_success_rate']:.3f}"
        lines.append(
            f"  {r['round']:>5d}  {r['beta']:>6.4f}  {r['dataset_steps']:>13d}  {ev:>12}  "
            f"{json.dumps(r['rollout_outcomes'], sort_keys=True)}"
        )
    return lines


def write_training_txt(
    path, command, args, model, wall, train_config, eval_config, history, heldout, stopped_by_time=False,
    subgoal=None,
    bc=None,
) -> None:
    import gymnasium
    import stable_baselines3
    import torch

    lines = [
        f"AStarLab {args.algo.upper()} training record (written by astarlab.agents.train)",
        "",
        f"command: {command}",
        f"algo: {args.algo}",
        f"timesteps: {int(model.num_timesteps)}"
        + (
            f" env steps (stopped by --max-train-minutes {args.max_train_minutes} before the requested "
            f"{args.timesteps}; a final partial PPO rollout is not trained on)"
            if stopped_by_time
            else ""
        ),
        f"seed: {args.seed} (training env i: first reset seeded {args.seed}+i, then its RNG continues)",
        f"n_envs: {args.n_envs}",
        f"train_wall_time_s: {wall:.0f}",
        f"train_config: {json.dumps(train_config, default=str)}",
        f"eval_config: {json.dumps(eval_config, default=str)}",
        f"policy: MultiInputPolicy net_arch={_net_arch(args.net_arch)} lr={args.lr} gamma={args.gamma} "
        f"ent_coef={args.ent_coef} n_steps={args.n_steps} batch_size={args.batch_size} "
        f"n_epochs={args.n_epochs}",
        "observation normalisation: VecNormalize (vecnormalize.pkl; obs clipped to +-10)",
        (
            f"subgoal: on (SubgoalObservation {json.dumps(subgoal, sort_keys=True)}; policy_config.json)"
            if subgoal is not None
            else "subgoal: off (plain env observation; policy_config.json)"
        ),
        (
            "behaviour-cloning warm start: "
            f"{json.dumps({k: v for k, v in bc.items() if k != 'dagger'}, default=str)} "
            f"(teacher's successful episodes, seeds {BC_SEED_BASE}+k)"
            if bc is not None
            else "behaviour-cloning warm start: none"
        ),
        *dagger_lines(bc.get("dagger") if bc is not None else None),
        f"versions: python {platform.python_version()}, torch {torch.__version__}, "
        f"stable-baselines3 {stable_baselines3.__version__}, gymnasium {gymnasium.__version__}",
        "",
        f"learning curve (evaluations.csv; {args.eval_episodes} deterministic episodes on seeds "
        f"{EVAL_SEED_BASE}..{EVAL_SEED_BASE + args.eval_episodes - 1}):",
    ]
    lines += [
        f"  t={h['timesteps']:>9d}  success_rate={h['success_rate']:.3f}  mean_reward={h['mean_reward']:.2f}"
        for h in history
    ]
    lines.append("")
    if heldout is None:
        lines.append("held-out evaluation: not run (--heldout-episodes 0)")
    else:
        lines += [
            f"held-out evaluation: {heldout['episodes']} deterministic episodes, reset seeds "
            f"{HELDOUT_SEED_BASE}..{HELDOUT_SEED_BASE + heldout['episodes'] - 1} (never used in training), "
            f"config {json.dumps(eval_config, default=str)}",
            f"held-out success rate: {heldout['success_rate']:.3f} "
            f"({heldout['successes']}/{heldout['episodes']})",
            f"held-out outcomes: {json.dumps(heldout['outcomes'])}",
            f"held-out mean return: {heldout['mean_reward']:.2f}, mean steps: {heldout['mean_steps']:.1f}",
        ]
    Path(path).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
