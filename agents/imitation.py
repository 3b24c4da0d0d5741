"""Imitation learning from a teacher agent of the registry (default ``improved_astar``, which sees what the
policy's robot sees: static map, pose, lidar): behaviour cloning on the teacher's successful episodes
(seeds ``BC_SEED_BASE + k``) and DAgger rounds (Ross, Gordon & Bagnell 2011; seeds
``DAGGER_SEED_BASE + 1000 i + k``) in which the teacher labels the states the mixed teacher/policy
rollouts visit. See :mod:`astarlab.agents.train` for the command-line options."""

from __future__ import annotations

import json
import sys
import time
from collections import Counter

import numpy as np

from .training_common import BC_SEED_BASE, DAGGER_SEED_BASE, EVAL_SEED_BASE, make_env
from .training_eval import run_episodes, summarize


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
