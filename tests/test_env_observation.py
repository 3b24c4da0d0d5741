"""AStarLab-v0's ``observation="flat"`` option (issue 14 item 6).

* the flat Box's bounds are the dict parts' bounds concatenated (reference: gymnasium's own
  ``flatten_space`` of the dict space), in ``FLAT_ORDER``;
* for the same seed and actions a flat env's vector equals the dict env's observation
  concatenated (and ``gymnasium.spaces.flatten`` of it), rewards and infos equal; the helpers
  ``flatten_observation`` / ``unflatten_observation`` map between the two, one observation or
  a vector env's batch;
* same seed, same flat episode; another seed, another;
* gymnasium's env checker and SB3's ``check_env`` pass; ``NormalizeObservation`` runs on it
  (checked against the running statistics by hand); SB3 PPO with ``MlpPolicy`` trains on it;
* ``observation`` is validated like every key, and fixed at make time (a different value at
  reset is refused naming it).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import astarlab
from astarlab.envs import (
    FLAT_ORDER,
    OBSERVATION_MODES,
    AStarLabEnv,
    default_config,
    flatten_observation,
    observation_slices,
    unflatten_observation,
)

CFG = dict(num_humans=3, lidar_beams=36, lidar_noise=0.05, max_episode_seconds=3.0)


def _actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 2)).astype(np.float32)


def _concat(obs: dict) -> np.ndarray:
    """The independent reference: the dict's parts in the documented order, by hand."""
    return np.concatenate([obs["goal"], obs["lidar"], obs["velocity"]])


def test_default_is_dict_and_flat_order_is_documented():
    assert default_config()["observation"] == "dict"
    assert OBSERVATION_MODES == ("dict", "flat")
    assert FLAT_ORDER == ("goal", "lidar", "velocity")
    assert isinstance(AStarLabEnv(num_humans=0).observation_space, gym.spaces.Dict)
    assert observation_slices(36) == {"goal": slice(0, 2), "lidar": slice(2, 38), "velocity": slice(38, 40)}


@pytest.mark.parametrize("beams, v_max, w_max", [(36, 0.5, 1.0), (1, 2.0, 0.3)])
def test_flat_space_bounds_are_the_dict_bounds_concatenated(beams, v_max, w_max):
    kw = dict(num_humans=0, lidar_beams=beams, v_max=v_max, w_max=w_max, substeps=20)
    flat_env = AStarLabEnv(**kw, observation="flat")
    dict_space = AStarLabEnv(**kw).observation_space
    box = flat_env.observation_space
    ref = gym.spaces.flatten_space(dict_space)
    assert box.shape == (beams + 4,) and box.dtype == np.float32
    np.testing.assert_array_equal(box.low, ref.low)
    np.testing.assert_array_equal(box.high, ref.high)
    np.testing.assert_array_equal(box.low[:2], [0.0, np.float32(-np.pi)])
    np.testing.assert_array_equal(box.high[-2:], np.float32([v_max, w_max]))
    assert flat_env.dict_observation_space == dict_space


def test_flat_equals_the_dict_observation_concatenated_same_seed_same_actions():
    d_env, f_env = AStarLabEnv(**CFG), AStarLabEnv(**CFG, observation="flat")
    episodes = 0
    for seed in (0, 7):
        d, d_info = d_env.reset(seed=seed)
        f, f_info = f_env.reset(seed=seed)
        for a in _actions(80, seed):
            assert f.dtype == np.float32 and f.shape == (40,)
            np.testing.assert_array_equal(f, _concat(d))
            np.testing.assert_array_equal(f, gym.spaces.flatten(d_env.observation_space, d))
            np.testing.assert_array_equal(flatten_observation(d), f)
            back = unflatten_observation(f)
            assert set(back) == set(d) and all(np.array_equal(back[k], d[k]) for k in d)
            assert f_info == d_info
            d, d_r, d_term, d_trunc, d_info = d_env.step(a)
            f, f_r, f_term, f_trunc, f_info = f_env.step(a)
            assert (f_r, f_term, f_trunc) == (d_r, d_term, d_trunc)
            if d_term or d_trunc:
                episodes += 1
                d, d_info = d_env.reset()
                f, f_info = f_env.reset()
    assert episodes >= 2  # the comparison crossed episode ends (3 s episodes)


def test_flat_episodes_are_deterministic():
    def run(seed):
        env = AStarLabEnv(**CFG, observation="flat")
        obs = [env.reset(seed=seed)[0]]
        for a in _actions(30):
            o, _, term, trunc, _ = env.step(a)
            obs.append(o)
            if term or trunc:
                obs.append(env.reset()[0])
        return np.stack(obs)

    first = run(3)
    np.testing.assert_array_equal(first, run(3))
    assert not np.array_equal(first, run(4))


def test_helpers_work_on_a_vector_envs_batch():
    fns = [lambda: gym.make(astarlab.QUALIFIED_ENV_ID, **CFG) for _ in range(2)]
    flat_fns = [lambda: gym.make(astarlab.QUALIFIED_ENV_ID, **CFG, observation="flat") for _ in range(2)]
    dv, fv = gym.vector.SyncVectorEnv(fns), gym.vector.SyncVectorEnv(flat_fns)
    try:
        d, _ = dv.reset(seed=5)
        f, _ = fv.reset(seed=5)
        for a in _actions(5):
            assert f.shape == (2, 40)
            np.testing.assert_array_equal(flatten_observation(d), f)
            back = unflatten_observation(f)
            assert all(np.array_equal(back[k], d[k]) for k in FLAT_ORDER)
            d = dv.step(np.stack([a, -a]))[0]
            f = fv.step(np.stack([a, -a]))[0]
    finally:
        dv.close()
        fv.close()


@pytest.mark.parametrize(
    "obs, match",
    [
        ([1, 2, 3], "expects a dict observation with keys"),
        ({"goal": [0, 0], "lidar": [1.0]}, r"missing \['velocity'\], extra \[\]"),
        ({"goal": [0, 0], "lidar": [1.0], "velocity": [0, 0], "subgoal": [0, 0]}, r"extra \['subgoal'\]"),
        ({"goal": [0, 0, 0], "lidar": [1.0], "velocity": [0, 0]}, "'goal' and 'velocity' of 2 values"),
        ({"goal": [[0, 0]], "lidar": [1.0], "velocity": [0, 0]}, "same leading axes"),
    ],
)
def test_flatten_observation_rejects_other_layouts(obs, match):
    with pytest.raises(ValueError, match=match):
        flatten_observation(obs)


@pytest.mark.parametrize("flat", [np.zeros(4), 3.0, np.zeros((2, 3))])
def test_unflatten_observation_needs_beams_plus_four_values(flat):
    with pytest.raises(ValueError, match=r"lidar_beams \+ 4 >= 5 values .* got shape"):
        unflatten_observation(flat)


def test_gymnasium_and_sb3_env_checkers_pass():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    envs = [AStarLabEnv(num_humans=2, lidar_beams=36, observation="flat") for _ in range(2)]
    for env in envs:
        env.reset(seed=0)  # the checkers' first reset() takes no seed: the same episodes on every run
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # neither checker may even warn
        gym_check(envs[0], skip_render_check=True)
        sb3_check(envs[1], warn=True)
    gym.make(astarlab.QUALIFIED_ENV_ID, num_humans=0, observation="flat").reset(seed=0)  # the passive checker


def test_normalize_observation_runs_on_flat():
    raw_env = AStarLabEnv(**CFG, observation="flat")
    env = gym.wrappers.NormalizeObservation(AStarLabEnv(**CFG, observation="flat"))
    raws = [raw_env.reset(seed=1)[0]]
    out = [env.reset(seed=1)[0]]
    for a in _actions(10):
        raws.append(raw_env.step(a)[0])
        out.append(env.step(a)[0])
    raws = np.stack(raws).astype(np.float64)
    # the last output is normalised by the statistics of all raw observations so far, pooled with
    # the wrapper's prior (mean 0, variance 1, weight 1e-4)
    n, c = len(raws), 1e-4
    mean = raws.sum(axis=0) / (n + c)
    var = (c * 1.0 + n * raws.var(axis=0) + raws.mean(axis=0) ** 2 * c * n / (n + c)) / (n + c)
    np.testing.assert_allclose(env.obs_rms.mean, mean, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(env.obs_rms.var, var, rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(out[-1], (raws[-1] - mean) / np.sqrt(var + 1e-8), rtol=1e-4, atol=1e-4)
    assert out[-1].shape == (40,) and np.all(np.isfinite(np.stack(out)))
    with pytest.raises(ValueError, match="requires the observation space to have a shape"):  # the Dict
        gym.wrappers.NormalizeObservation(AStarLabEnv(**CFG))


def test_sb3_ppo_mlp_policy_trains_on_flat():
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = AStarLabEnv(num_humans=2, lidar_beams=36, max_episode_seconds=5.0, observation="flat")
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=2, seed=0, device="cpu", verbose=0)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters()))  # it learned
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and env.action_space.contains(action.astype(np.float32))


@pytest.mark.parametrize("value", ["flt", "Dict", None, 1, ["flat"]])
def test_bad_observation_values_name_the_key_and_the_choices(value):
    with pytest.raises(ValueError, match=r"config 'observation' must be one of \['dict', 'flat'\], got "):
        AStarLabEnv(num_humans=0, observation=value)


def test_observation_is_fixed_at_make_time():
    flat = AStarLabEnv(num_humans=0, observation="flat")
    assert flat.reset(seed=0, options={"observation": "flat"})[0].shape == (364,)  # same value: fine
    with pytest.raises(
        ValueError,
        match=r"\['observation'\] define the observation/action spaces.* at make time: got "
        r"observation='dict' \(made with 'flat'\); make a new env",
    ):
        flat.reset(seed=0, options={"observation": "dict"})
    plain = AStarLabEnv(num_humans=0)
    with pytest.raises(ValueError, match=r"observation='flat' \(made with 'dict'\)"):
        plain.reset(seed=0, options={"observation": "flat"})
    assert isinstance(plain.reset(seed=0)[0], dict)  # still usable, still a dict
