"""Train a PPO or SAC policy on ``astarlab:AStarLab-v0`` with Stable-Baselines3.

Usage::

    python -m astarlab.agents.train --algo ppo --timesteps 1500000 --n-envs 2 --seed 0 \\
        --scenario lab --humans 5 --out runs/ppo_lab [--tensorboard] [--eval-freq 50000] \\
        [--eval-episodes 20] [--subgoal | --no-subgoal] [--lookahead 0.5] [--subgoal-margin 0.1] \\
        [--observation dict|flat] [--suite-file my_suite.yaml [--run NAME]]

What it does:

* builds ``--n-envs`` copies of ``astarlab:AStarLab-v0`` (the qualified id: the workers import astarlab
  through ``gym.make``) with :func:`stable_baselines3.common.env_util.make_vec_env`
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
  ``--observation flat`` (or ``--config observation=flat``) trains an ``MlpPolicy`` on the env's flat
  observation instead (one Box: goal, lidar, velocity; see :mod:`astarlab.envs.observation`), for a
  model any flat-observation tool can run; it has no sub-goal (the sub-goal is an extra key of the dict
  observation) and no behaviour cloning (the teachers read the dict observation), and its config
  (``train_config`` in ``TRAINING.txt``) records ``observation: flat``; ``--eval-only`` of a flat model
  evaluates it on the flat observation;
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
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from .imitation import behaviour_clone, collect_teacher, dagger_rollouts, run_dagger
from .training_common import (
    ALGOS,
    BC_SEED_BASE,
    DAGGER_SEED_BASE,
    ENV_ID,
    EVAL_SEED_BASE,
    HELDOUT_SEED_BASE,
    apply_suite_file,
    env_factory,
    make_env,
    model_files,
    net_arch,
    parse_config_items,
)
from .training_eval import heldout_evaluation, run_episodes, summarize
from .training_record import dagger_lines, write_training_txt

# The names this module had before it was split (issue 12); tests and notebooks use them.
_env_factory = env_factory
_net_arch = net_arch
_model_files = model_files
_heldout = heldout_evaluation

__all__ = [
    "ALGOS",
    "BC_SEED_BASE",
    "DAGGER_SEED_BASE",
    "ENV_ID",
    "EVAL_SEED_BASE",
    "HELDOUT_SEED_BASE",
    "behaviour_clone",
    "build_parser",
    "collect_teacher",
    "dagger_lines",
    "dagger_rollouts",
    "env_factory",
    "heldout_evaluation",
    "main",
    "make_env",
    "model_files",
    "net_arch",
    "parse_config_items",
    "run_dagger",
    "run_episodes",
    "summarize",
    "write_training_txt",
]


# --------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m astarlab.agents.train", description=__doc__.split("\n\n")[0])
    _add_run_args(p)
    _add_evaluation_args(p)
    _add_algo_args(p)
    _add_imitation_args(p)
    _add_control_args(p)
    return p


def _add_run_args(p: argparse.ArgumentParser) -> None:
    """Algorithm, budget, seed, environments, output directory and the sub-goal observation."""
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--timesteps", type=int, default=1_000_000)
    p.add_argument("--n-envs", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario", default="lab")
    p.add_argument("--humans", type=int, default=5, help="config num_humans for training")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--suite-file", default=None, help="scenario, people, config, seed from this suite file")
    p.add_argument("--run", default=None, help="--suite-file: the run to train on (if it has several)")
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
        default=None,
        help="add obs['subgoal'] (carrot on an improved-A* path on the static map; on unless flat)",
    )
    p.add_argument(
        "--observation",
        choices=("dict", "flat"),
        default=None,
        help="env observation layout; flat = one Box and an MlpPolicy, no subgoal (default: dict)",
    )
    p.add_argument("--lookahead", type=float, default=0.5, help="subgoal lookahead along the path (m)")
    p.add_argument(
        "--subgoal-margin", type=float, default=0.1, help="subgoal path inflation beyond the robot radius (m)"
    )


def _add_evaluation_args(p: argparse.ArgumentParser) -> None:
    """Periodic and held-out evaluation, checkpoints, logging."""
    p.add_argument("--eval-freq", type=int, default=50_000, help="timesteps between evaluations (0 = off)")
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--heldout-episodes", type=int, default=50, help="final held-out episodes (0 = skip)")
    p.add_argument(
        "--checkpoint-freq", type=int, default=100_000, help="timesteps between checkpoints (0 = off)"
    )
    p.add_argument("--tensorboard", action="store_true", help="write tensorboard logs to OUT/tb")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_algo_args(p: argparse.ArgumentParser) -> None:
    """Network and PPO / SAC hyperparameters."""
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


def _add_imitation_args(p: argparse.ArgumentParser) -> None:
    """Behaviour-cloning warm start and DAgger (PPO)."""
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


def _add_control_args(p: argparse.ArgumentParser) -> None:
    """Wall-time limit, continuing a run, evaluation only, and hidden test switches."""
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


def check_args(args: argparse.Namespace) -> None:
    """The option combinations :func:`main` refuses (``SystemExit`` with the reason)."""
    apply_suite_file(args)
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
    check_observation_args(args)


def check_observation_args(args: argparse.Namespace) -> None:
    """Resolve ``args.observation`` (``--observation``, else ``--config observation=``, else ``"dict"``)
    and ``args.subgoal`` (default: on for dict, off for flat); refuse what a flat observation cannot do."""
    given = parse_config_items(args.config).get("observation")
    if args.observation is not None and given is not None and given != args.observation:
        raise SystemExit(f"--observation {args.observation} contradicts --config observation={given}")
    args.observation = args.observation or given or "dict"
    if args.subgoal is None:
        args.subgoal = args.observation == "dict"
    if args.observation == "flat":
        if args.subgoal:
            raise SystemExit(
                "--observation flat has no --subgoal (the sub-goal is an extra key of the dict observation)"
            )
        if args.bc_steps > 0:
            raise SystemExit("--observation flat cannot use --bc-steps (teachers read the dict observation)")


def env_configs(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """(training config, evaluation config): ``--scenario``/``--humans`` then ``--config``; evaluation
    adds ``--eval-scenario``/``--eval-humans`` then ``--eval-config``."""
    train_config: dict[str, Any] = {"scenario": args.scenario, "num_humans": args.humans}
    if getattr(args, "observation", None) == "flat":
        train_config["observation"] = "flat"
    train_config.update(getattr(args, "file_config", None) or {})
    train_config.update(parse_config_items(args.config))
    eval_config = dict(train_config)
    if args.eval_scenario is not None:
        eval_config["scenario"] = args.eval_scenario
    if args.eval_humans is not None:
        eval_config["num_humans"] = args.eval_humans
    eval_config.update(parse_config_items(args.eval_config))
    if eval_config.get("observation", "dict") != train_config.get("observation", "dict"):
        raise SystemExit("--eval-config observation must be the training one (the policy's input)")
    return train_config, eval_config


# --------------------------------------------------------------------------- main
def _train_seeds(argv: list[str]) -> int:
    """``--seeds``: several seeds, locally or as Ray tasks (:mod:`astarlab.agents.train_seeds`)."""
    from .train_seeds import main as train_seeds

    return train_seeds(argv)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--seeds" in argv:
        return _train_seeds(argv)
    args = build_parser().parse_args(argv)
    check_args(args)

    import torch
    from stable_baselines3 import PPO, SAC

    torch.set_num_threads(max(1, args.torch_threads))
    algo_cls = {"ppo": PPO, "sac": SAC}[args.algo]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "python -m astarlab.agents.train " + shlex.join(argv)
    train_config, eval_config = env_configs(args)

    from .rl import save_policy_config

    if args.eval_only is not None:
        return _eval_only(args, algo_cls, eval_config, out, command)

    subgoal = _subgoal_config(args)
    save_policy_config(out, subgoal)
    venv_n = _training_env(args, train_config, subgoal)
    model = _make_model(args, algo_cls, venv_n, _tensorboard_dir(args, out))
    bc_record = _warm_start(args, model, venv_n, train_config, eval_config, subgoal)

    eval_env, eval_cb, callbacks, limit = _callbacks(args, out, eval_config, subgoal)
    train_wall = _learn(args, model, eval_cb, callbacks, warm_started=bc_record is not None)
    model.save(out / "model.zip")
    venv_n.save(str(out / "vecnormalize.pkl"))
    venv_n.close()
    eval_env.close()

    normalizer = venv_n
    normalizer.training = False
    heldout = None
    if args.heldout_episodes > 0:
        heldout = heldout_evaluation(
            model, normalizer, args.env_id, eval_config, args.heldout_episodes, out, subgoal
        )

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
    _report(out, heldout)
    return 0


def _eval_only(args, algo_cls, eval_config, out: Path, command: str) -> int:
    """``--eval-only DIR``: the held-out success rate of the model saved in DIR, printed as JSON."""
    import pickle

    from gymnasium import spaces

    from .rl import load_policy_config

    model_path, vn_path = model_files(args.eval_only)
    model = algo_cls.load(model_path, device="cpu")
    eval_config.pop("observation", None)
    if isinstance(model.observation_space, spaces.Box):  # a flat-observation model
        eval_config["observation"] = "flat"
    with vn_path.open("rb") as f:
        normalizer = pickle.load(f)
    normalizer.training = False
    subgoal = load_policy_config(model_path).get("subgoal")
    summary = heldout_evaluation(
        model, normalizer, args.env_id, eval_config, args.heldout_episodes, out, subgoal
    )
    print(
        json.dumps(
            {"command": command, "eval_config": eval_config, "subgoal": subgoal, **summary},
            default=str,
            indent=2,
        )
    )
    return 0


def _subgoal_config(args) -> dict | None:
    """The SubgoalObservation keyword arguments of this run (None with ``--no-subgoal``); with
    ``--init-from`` the saved model must have been trained with the same choice."""
    from .rl import SubgoalTracker, load_policy_config

    subgoal = None
    if args.subgoal:
        subgoal = SubgoalTracker(lookahead=args.lookahead, safety_margin=args.subgoal_margin).config()
    if args.init_from:
        init_sub = load_policy_config(model_files(args.init_from)[0]).get("subgoal")
        if (init_sub is None) != (subgoal is None):
            raise SystemExit(
                f"--init-from {args.init_from} was trained with subgoal={init_sub}, this run has "
                f"subgoal={subgoal} (pass --subgoal/--no-subgoal to match)"
            )
    return subgoal


def _training_env(args, train_config, subgoal):
    """``--n-envs`` training environments in a VecNormalize (the saved statistics with ``--init-from``)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    vec_cls = {
        "auto": SubprocVecEnv if args.n_envs > 1 else DummyVecEnv,
        "dummy": DummyVecEnv,
        "subproc": SubprocVecEnv,
    }[args.vec_env]
    venv = make_vec_env(
        env_factory(args.env_id, train_config, subgoal),
        n_envs=args.n_envs,
        seed=args.seed,
        vec_env_cls=vec_cls,
    )
    if args.init_from:
        import pickle

        _, init_vn = model_files(args.init_from)
        with init_vn.open("rb") as f:
            venv_n = pickle.load(f)
        venv_n.set_venv(venv)
        venv_n.training, venv_n.norm_reward = True, True
    else:
        venv_n = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=args.gamma)
    return venv_n


def _tensorboard_dir(args, out: Path) -> str | None:
    if args.tensorboard:
        try:
            import tensorboard  # noqa: F401

            return str(out / "tb")
        except ImportError:
            print("tensorboard is not installed; --tensorboard ignored", file=sys.stderr)
    return None


def _make_model(args, algo_cls, venv_n, tb_dir):
    """A new PPO / SAC ``MultiInputPolicy`` model, or the ``--init-from`` one on these environments."""
    from stable_baselines3 import PPO, SAC

    arch = net_arch(args.net_arch)
    common = dict(
        learning_rate=args.lr,
        gamma=args.gamma,
        seed=args.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tb_dir,
    )
    if args.init_from:
        return algo_cls.load(model_files(args.init_from)[0], env=venv_n, device="cpu", tensorboard_log=tb_dir)
    policy = "MlpPolicy" if args.observation == "flat" else "MultiInputPolicy"
    if args.algo == "ppo":
        return PPO(
            policy,
            venv_n,
            n_steps=args.n_steps,
            batch_size=args.batch_size,
            n_epochs=args.n_epochs,
            ent_coef=args.ent_coef,
            policy_kwargs=dict(net_arch=dict(pi=arch, vf=arch)),
            **common,
        )
    return SAC(
        policy,
        venv_n,
        buffer_size=args.buffer_size,
        batch_size=args.batch_size,
        learning_starts=args.learning_starts,
        ent_coef="auto" if args.ent_coef == 0 else args.ent_coef,
        policy_kwargs=dict(net_arch=dict(pi=arch, qf=arch)),
        **common,
    )


def _warm_start(args, model, venv_n, train_config, eval_config, subgoal) -> dict | None:
    """``--bc-steps``: behaviour cloning, then ``--dagger-iters`` DAgger rounds; returns the record for
    TRAINING.txt (None without ``--bc-steps``)."""
    if args.bc_steps <= 0:
        return None
    if args.algo != "ppo" or args.init_from:
        raise SystemExit("--bc-steps needs --algo ppo and no --init-from")
    import torch

    t_bc = time.perf_counter()
    teacher_params = parse_config_items(args.bc_teacher_param)
    bobs, bact, bret, brews, bstats = collect_teacher(
        args.env_id, train_config, subgoal, args.bc_steps, args.bc_teacher, args.gamma, teacher_params
    )
    loss_pi, loss_v = behaviour_clone(model, venv_n, bobs, bact, bret, brews, args.bc_epochs, args.seed)
    with torch.no_grad():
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
        with torch.no_grad():
            model.policy.log_std.fill_(float(args.bc_log_std))
    return bc_record


def _callbacks(args, out: Path, eval_config, subgoal):
    """(evaluation env, periodic-evaluation callback, all callbacks, wall-time limit or None)."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    from .rl import save_policy_config
    from .training_callbacks import SuccessEvalCallback, TqdmCallback, WallTimeLimit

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
    return eval_env, eval_cb, callbacks, limit


def _learn(args, model, eval_cb, callbacks, warm_started: bool) -> float:
    """``model.learn`` with the callbacks (a warm-started policy is evaluated first, at t=0, and the final
    policy last); returns the training wall time in seconds."""
    from stable_baselines3.common.callbacks import CallbackList

    if warm_started and args.eval_episodes > 0 and args.eval_freq > 0:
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
    return train_wall


def _report(out: Path, heldout) -> None:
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


if __name__ == "__main__":
    raise SystemExit(main())
