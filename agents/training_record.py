"""``TRAINING.txt``: the human-readable record of a training run (command, settings, warm start, DAgger
rounds, versions, learning curve and held-out result)."""

from __future__ import annotations

import json
import platform
from pathlib import Path

from .training_common import BC_SEED_BASE, DAGGER_SEED_BASE, EVAL_SEED_BASE, HELDOUT_SEED_BASE, net_arch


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
    lines = run_lines(command, args, model, wall, train_config, eval_config, stopped_by_time)
    lines += [subgoal_line(subgoal), bc_line(bc), *dagger_lines(bc.get("dagger") if bc is not None else None),
              versions_line()]
    lines += ["", *learning_curve_lines(args, history), "", *heldout_lines(heldout, eval_config)]
    Path(path).write_text("\n".join(lines) + "\n")


def run_lines(command, args, model, wall, train_config, eval_config, stopped_by_time) -> list[str]:
    """The header: command, algorithm, timesteps done, seed, wall time, configs and policy settings."""
    return [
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
        f"policy: MultiInputPolicy net_arch={net_arch(args.net_arch)} lr={args.lr} gamma={args.gamma} "
        f"ent_coef={args.ent_coef} n_steps={args.n_steps} batch_size={args.batch_size} "
        f"n_epochs={args.n_epochs}",
        "observation normalisation: VecNormalize (vecnormalize.pkl; obs clipped to +-10)",
    ]


def subgoal_line(subgoal) -> str:
    return (
        f"subgoal: on (SubgoalObservation {json.dumps(subgoal, sort_keys=True)}; policy_config.json)"
        if subgoal is not None
        else "subgoal: off (plain env observation; policy_config.json)"
    )


def bc_line(bc) -> str:
    return (
        "behaviour-cloning warm start: "
        f"{json.dumps({k: v for k, v in bc.items() if k != 'dagger'}, default=str)} "
        f"(teacher's successful episodes, seeds {BC_SEED_BASE}+k)"
        if bc is not None
        else "behaviour-cloning warm start: none"
    )


def versions_line() -> str:
    import gymnasium
    import stable_baselines3
    import torch

    return (
        f"versions: python {platform.python_version()}, torch {torch.__version__}, "
        f"stable-baselines3 {stable_baselines3.__version__}, gymnasium {gymnasium.__version__}"
    )


def learning_curve_lines(args, history) -> list[str]:
    return [
        f"learning curve (evaluations.csv; {args.eval_episodes} deterministic episodes on seeds "
        f"{EVAL_SEED_BASE}..{EVAL_SEED_BASE + args.eval_episodes - 1}):",
    ] + [
        f"  t={h['timesteps']:>9d}  success_rate={h['success_rate']:.3f}  mean_reward={h['mean_reward']:.2f}"
        for h in history
    ]


def heldout_lines(heldout, eval_config) -> list[str]:
    if heldout is None:
        return ["held-out evaluation: not run (--heldout-episodes 0)"]
    return [
        f"held-out evaluation: {heldout['episodes']} deterministic episodes, reset seeds "
        f"{HELDOUT_SEED_BASE}..{HELDOUT_SEED_BASE + heldout['episodes'] - 1} (never used in training), "
        f"config {json.dumps(eval_config, default=str)}",
        f"held-out success rate: {heldout['success_rate']:.3f} "
        f"({heldout['successes']}/{heldout['episodes']})",
        f"held-out outcomes: {json.dumps(heldout['outcomes'])}",
        f"held-out mean return: {heldout['mean_reward']:.2f}, mean steps: {heldout['mean_steps']:.1f}",
    ]
