"""RL agents (agents/rl.py) and the training script (agents/train.py).

* the subgoal tracker (RL local planner): its path goes through the door of a hand-made wall, its carrot
  lies on the path ``lookahead`` ahead of the robot's projection and its distance/bearing match a
  brute-force reference (the path sampled every millimetre, nearest sample, hand atan2); the wrapper adds
  ``obs["subgoal"]`` without touching the rest, deterministically; the agent's own subgoal equals the
  wrapper's;
* the shipped PPO checkpoint loads through ``make_agent("ppo", env)`` with its ``policy_config.json`` and
  drives a lab episode with humans to its end; its action equals the SB3 policy applied to observations
  normalised by hand from the saved running statistics (an independent re-implementation of
  VecNormalize.normalize_obs);
* ``train.py`` runs end to end (PPO with a SubprocVecEnv, SAC in process) on a tiny budget and writes its
  files; what it writes loads back through ``make_agent``; the behaviour-cloning warm start fits the
  teacher's actions far better than the untrained policy or the mean action; a DAgger round labels
  every state with the action the teacher takes there -- with beta = 1 the episode is the teacher's own
  (replayed independently), with beta = 0 it is the policy's own (``run_episodes``);
* missing files, bad parameters and mismatched observation spaces give clear errors.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import astarlab  # noqa: E402,F401  (registers AStarLab-v0)
from astarlab.agents import rl, train  # noqa: E402
from astarlab.agents.registry import make_agent  # noqa: E402
from astarlab.planners.grid import OccupancyGrid  # noqa: E402

SHIPPED = rl.CHECKPOINT_DIR
TERMINAL = {"success", "collision_obstacle", "collision_human", "timeout"}


def run_episode(env, agent, seed, max_steps=10_000):
    obs, info = env.reset(seed=seed)
    agent.reset(obs, info)
    actions = []
    for _ in range(max_steps):
        a = agent.act(obs, info)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return info, np.array(actions)
    raise AssertionError(f"episode did not end within {max_steps} steps")


def manual_normalize(obs, vecnorm_pickle):
    """(obs - mean) / sqrt(var + eps), clipped, from the raw running statistics in the pickle."""
    import pickle

    with open(vecnorm_pickle, "rb") as f:
        vn = pickle.load(f)
    out = {}
    for key, value in obs.items():
        rms = vn.obs_rms[key]
        z = (np.asarray(value, np.float64) - rms.mean) / np.sqrt(rms.var + vn.epsilon)
        out[key] = np.clip(z, -vn.clip_obs, vn.clip_obs).astype(np.float32)
    return out


# --------------------------------------------------------------------------- subgoal tracker
RES = 0.05
DOOR = (1.8, 2.8)  # y range of the door in the wall x in [2.0, 2.1)


def door_map():
    """4 m x 3 m room, border walls, an interior wall at x = 2.0 m with a 1 m door at y in [1.8, 2.8)."""
    occ = np.zeros((60, 80), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    rows = np.arange(60)
    y = (rows + 0.5) * RES
    occ[(y < DOOR[0]) | (y > DOOR[1]), 40:42] = True
    return OccupancyGrid.from_array(occ, RES, (0.0, 0.0))


def dense(path, step=1e-3):
    """The polyline sampled every ``step`` metres of arc length: (points, arc lengths)."""
    seg = np.diff(path, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    s = np.arange(0.0, cum[-1], step)
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    t = (s - cum[k]) / lens[k]
    return path[k] + t[:, None] * seg[k], s


def reference_subgoal(path, pose, lookahead, step=1e-3, s_min=0.0):
    """Brute force: nearest dense sample to the pose; progress never below ``s_min`` (the tracker's
    progress is monotone); carrot ``lookahead`` further (clipped at the goal); hand atan2 bearing.
    Returns (carrot, distance, bearing, progress)."""
    pts, s = dense(path, step)
    j = int(np.argmin(np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])))
    prog = max(s[j], s_min)
    sc = min(prog + lookahead, s[-1])
    carrot = pts[min(int(round(sc / step)), len(pts) - 1)]
    dx, dy = carrot[0] - pose[0], carrot[1] - pose[1]
    bearing = np.arctan2(dy, dx) - pose[2]
    bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
    return carrot, np.hypot(dx, dy), bearing, prog


def test_tracker_path_goes_through_the_door_and_carrot_matches_brute_force():
    grid = door_map()
    start, goal = np.array([1.0, 0.8, 3.0]), np.array([3.0, 0.8])
    tr = rl.SubgoalTracker(lookahead=1.2, safety_margin=0.1)
    tr.reset(grid, 0.2, start, goal)
    path = tr.path
    np.testing.assert_allclose(path[0], start[:2])
    np.testing.assert_allclose(path[-1], goal)
    pts, s = dense(path, 1e-3)
    crossing = pts[np.abs(pts[:, 0] - 2.05) < 0.01]
    assert len(crossing) and np.all((crossing[:, 1] > DOOR[0] + 0.2) & (crossing[:, 1] < DOOR[1] - 0.2))
    # every dense path sample clears the walls by the robot radius (the path is planned at 0.3 m)
    cells = grid.world_to_cell(pts)
    dist = grid.distance_field()[cells[:, 0], cells[:, 1]]
    assert dist.min() >= 0.2
    # poses along the path, pushed sideways, headings that make the bearing wrap
    length = s[-1]
    for k, frac in enumerate(np.linspace(0.0, 1.0, 15)):
        j = min(int(frac * (len(pts) - 1)), len(pts) - 1)
        lateral = 0.08 * (-1) ** k
        d = pts[min(j + 1, len(pts) - 1)] - pts[max(j - 1, 0)]
        nrm = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-12)
        xy = pts[j] + lateral * nrm
        pose = np.array([xy[0], xy[1], -3.1 + 0.45 * k])
        got = tr(pose)
        assert got.dtype == np.float32 and got.shape == (2,)
        carrot, dist_ref, bearing_ref, _ = reference_subgoal(path, pose, 1.2)
        assert np.hypot(*(tr.carrot - carrot)) < 5e-3
        # the carrot lies on the path, ``lookahead`` past the projection (or at the goal)
        assert np.hypot(pts[:, 0] - tr.carrot[0], pts[:, 1] - tr.carrot[1]).min() < 2e-3
        s_proj, _ = tr.project(pose[:2])
        s_carrot = s[np.argmin(np.hypot(pts[:, 0] - tr.carrot[0], pts[:, 1] - tr.carrot[1]))]
        assert s_carrot - s_proj == pytest.approx(min(1.2, length - s_proj), abs=5e-3)
        assert got[0] == pytest.approx(dist_ref, abs=5e-3)
        assert abs((got[1] - bearing_ref + np.pi) % (2 * np.pi) - np.pi) < 5e-3 / max(dist_ref, 0.1) + 1e-4
        # bearing of the tracker's own carrot, by hand: atan2 in the world minus the heading, wrapped
        hand = np.arctan2(tr.carrot[1] - pose[1], tr.carrot[0] - pose[0]) - pose[2]
        hand = (hand + np.pi) % (2 * np.pi) - np.pi
        assert -np.pi <= got[1] <= np.pi
        assert abs((got[1] - hand + np.pi) % (2 * np.pi) - np.pi) < 1e-5
    np.testing.assert_allclose(tr.carrot, goal)
    assert tr.replans == 0


def test_tracker_replans_when_far_off_path_and_is_deterministic():
    grid = door_map()
    a = rl.SubgoalTracker(lookahead=1.0, max_deviation=0.5)
    a.reset(grid, 0.2, (1.0, 0.8, 0.0), (3.0, 0.8))
    b = pickle_roundtrip(a)
    first = a((1.0, 0.8, 0.0))
    np.testing.assert_array_equal(first, b((1.0, 0.8, 0.0)))
    far = (0.6, 2.6, 0.0)  # > 0.5 m from the path
    a(far)
    assert a.replans == 1
    np.testing.assert_allclose(a.path[0], far[:2])
    np.testing.assert_allclose(a.path[-1], (3.0, 0.8))
    # an unreachable goal: the "path" is the straight segment, the carrot lookahead towards the goal
    occ = np.array(door_map().occupied)
    occ[:, 40:42] = True
    c = rl.SubgoalTracker(lookahead=1.0)
    c.reset(OccupancyGrid.from_array(occ, RES, (0.0, 0.0)), 0.2, (1.0, 0.8, 0.0), (3.0, 0.8))
    np.testing.assert_allclose(c((1.0, 0.8, 0.0)), [1.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError, match="lookahead"):
        rl.SubgoalTracker(lookahead=0.0)


def pickle_roundtrip(obj):
    import pickle

    out = pickle.loads(pickle.dumps(obj))
    out.reset(door_map(), 0.2, (1.0, 0.8, 0.0), (3.0, 0.8))
    return out


def test_wrapper_adds_subgoal_keeps_the_rest_and_is_deterministic():
    plain = gym.make("AStarLab-v0", num_humans=2)
    env = rl.SubgoalObservation(gym.make("AStarLab-v0", num_humans=2), lookahead=1.25)
    assert set(env.observation_space.spaces) == set(plain.observation_space.spaces) | {"subgoal"}
    sg_space = env.observation_space["subgoal"]
    assert np.all(np.isfinite(sg_space.low)) and np.all(np.isfinite(sg_space.high))
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (40, 2)).astype(np.float32)
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=21)
        pobs, _ = plain.reset(seed=21)
        seq = [obs["subgoal"]]
        prog = 0.0
        for a in actions:
            assert env.observation_space.contains(obs)
            for key in pobs:
                np.testing.assert_array_equal(obs[key], pobs[key])
            carrot, dist, bearing, prog = reference_subgoal(env.tracker.path, info["pose"], 1.25, s_min=prog)
            if env.tracker.replans == 0:
                assert obs["subgoal"][0] == pytest.approx(dist, abs=5e-3)
                tol = 5e-3 / max(dist, 0.1) + 1e-4
                assert abs((obs["subgoal"][1] - bearing + np.pi) % (2 * np.pi) - np.pi) < tol
            obs, _, term, trunc, info = env.step(a)
            pobs, *_ = plain.step(a)
            seq.append(obs["subgoal"])
            if term or trunc:
                break
        runs.append(np.array(seq))
    np.testing.assert_array_equal(runs[0], runs[1])
    env.close()
    plain.close()


# --------------------------------------------------------------------------- the shipped checkpoint
def test_shipped_files_present_and_small():
    zip_path = SHIPPED / "ppo_lab.zip"
    assert zip_path.is_file(), f"missing shipped checkpoint {zip_path}"
    assert zip_path.stat().st_size < 5 * 1024 * 1024
    assert (SHIPPED / "vecnormalize.pkl").is_file()
    text = (SHIPPED / "TRAINING.txt").read_text()
    assert "command: python -m astarlab.agents.train" in text
    assert "timesteps:" in text and "seed:" in text
    assert "held-out success rate:" in text
    cfg = rl.load_policy_config(zip_path)
    assert (SHIPPED / rl.POLICY_CONFIG_NAME).is_file()
    assert ("subgoal: on" in text) == (cfg["subgoal"] is not None)


def policy_env(agent, **config):
    """An env giving the observation the agent's policy was trained on (wrapped if it uses a subgoal)."""
    env = gym.make("AStarLab-v0", **config)
    sg = agent.policy_config.get("subgoal") if agent is not None else None
    return rl.SubgoalObservation(env, **sg) if sg is not None else env


def plain(obs):
    return {k: v for k, v in obs.items() if k != "subgoal"}


def test_shipped_ppo_completes_lab_episode_with_humans():
    env = gym.make("AStarLab-v0", num_humans=5)
    agent = make_agent("ppo", env)
    assert agent.name == "ppo" and agent.replans == 0
    info, actions = run_episode(env, agent, seed=424242)
    if agent.policy_config["subgoal"] is not None:  # the agent's global path: pose -> goal
        np.testing.assert_allclose(agent.path[-1], info["goal"])
    else:
        assert agent.path is None
    assert info["outcome"] in TERMINAL
    assert actions.dtype == np.float32 and actions.shape[1] == 2
    assert np.all(np.abs(actions) <= 1.0)
    assert agent.planning_time > 0.0
    # deterministic by default: the same seed gives the same actions
    _, again = run_episode(env, agent, seed=424242)
    np.testing.assert_array_equal(actions, again)
    env.close()


def test_shipped_ppo_action_matches_hand_normalised_policy():
    # the agent sees the plain env observation and computes its subgoal itself; the reference gets the
    # training view from the SubgoalObservation wrapper around the same env
    probe = make_agent("ppo", gym.make("AStarLab-v0", num_humans=0))
    env = policy_env(probe, num_humans=3)
    agent = make_agent("ppo", env.unwrapped)
    obs, info = env.reset(seed=7)
    agent.reset(plain(obs), info)
    for _ in range(5):
        a = agent.act(plain(obs), info)
        ref, _ = agent.model.predict(manual_normalize(obs, SHIPPED / "vecnormalize.pkl"), deterministic=True)
        np.testing.assert_allclose(a, np.clip(ref, -1, 1), atol=1e-6)
        obs, _, terminated, truncated, info = env.step(a)
        assert not (terminated or truncated)
    obs = plain(obs)
    # SB3-style predict, single and batched
    single, state = agent.predict(obs)
    assert single.shape == (2,) and state is None
    batch = {k: np.stack([v, v, v]) for k, v in obs.items()}
    many, _ = agent.predict(batch)
    assert many.shape == (3, 2)
    np.testing.assert_allclose(many, np.tile(single, (3, 1)), atol=1e-6)
    env.close()


# --------------------------------------------------------------------------- errors
def test_missing_checkpoint_errors_name_the_path(tmp_path):
    env = gym.make("AStarLab-v0", num_humans=0)
    missing = tmp_path / "nope.zip"
    with pytest.raises(FileNotFoundError, match="nope.zip"):
        make_agent("ppo", env, path=missing)
    with pytest.raises(FileNotFoundError, match="no model.zip"):
        make_agent("ppo", env, path=tmp_path)
    with pytest.raises(FileNotFoundError, match="sac_lab.zip"):
        make_agent("sac", env)
    # a model without its normalisation statistics
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "model.zip").write_bytes((SHIPPED / "ppo_lab.zip").read_bytes())
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl"):
        make_agent("ppo", env, path=tmp_path / "m")
    with pytest.raises(FileNotFoundError, match="other.pkl"):
        make_agent("ppo", env, vecnormalize=tmp_path / "other.pkl")
    env.close()


def test_bad_parameter_and_mismatched_env():
    env = gym.make("AStarLab-v0", num_humans=0)
    with pytest.raises(ValueError, match="valid parameters.*path"):
        make_agent("ppo", env, checkpoint="x")
    env.close()
    env = gym.make("AStarLab-v0", num_humans=0, lidar_beams=90)
    with pytest.raises(ValueError, match="lidar"):
        make_agent("ppo", env)
    env.close()


def test_config_items_parse_and_reject():
    assert train.parse_config_items(["num_humans=3", "human_speed=[0.5, 1.0]", "crossing_variant=null"]) == {
        "num_humans": 3,
        "human_speed": (0.5, 1.0),
        "crossing_variant": None,
    }
    with pytest.raises(ValueError, match="key=value"):
        train.parse_config_items(["num_humans"])
    with pytest.raises(ValueError, match="net-arch"):
        train._net_arch("128,x")


# --------------------------------------------------------------------------- training end to end
def _read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_train_ppo_end_to_end_subprocess(tmp_path):
    out = tmp_path / "ppo"
    cmd = [sys.executable, "-m", "astarlab.agents.train", "--algo", "ppo", "--timesteps", "256",
           "--n-envs", "2", "--seed", "3", "--scenario", "lab", "--humans", "2", "--out", str(out),
           "--n-steps", "64", "--batch-size", "64", "--n-epochs", "2", "--eval-freq", "128",
           "--eval-episodes", "1", "--heldout-episodes", "2", "--checkpoint-freq", "128",
           "--config", "max_episode_seconds=4", "--tensorboard"]  # fmt: skip
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-4000:]
    for name in ("model.zip", "vecnormalize.pkl", "evaluations.csv", "TRAINING.txt", "heldout.csv"):
        assert (out / name).is_file(), name
    rows = _read_csv(out / "evaluations.csv")
    assert list(rows[0]) == ["timesteps", "mean_reward", "success_rate"]
    steps = [int(r["timesteps"]) for r in rows]
    assert steps == sorted(steps) and steps[-1] == 256 and len(steps) >= 2
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)
    held = _read_csv(out / "heldout.csv")
    assert [int(r["seed"]) for r in held] == [train.HELDOUT_SEED_BASE, train.HELDOUT_SEED_BASE + 1]
    assert all(r["outcome"] in TERMINAL for r in held)
    text = (out / "TRAINING.txt").read_text()
    assert "command: python -m astarlab.agents.train --algo ppo --timesteps 256" in text
    assert "timesteps: 256" in text and "seed: 3" in text
    n_succ = sum(r["is_success"] == "True" for r in held)
    assert f"held-out success rate: {n_succ / 2:.3f} ({n_succ}/2)" in text
    ckpts = sorted(p.name for p in (out / "checkpoints").glob("*.zip"))
    assert ckpts == ["ppo_128_steps.zip", "ppo_256_steps.zip"]
    try:
        import tensorboard  # noqa: F401

        assert any((out / "tb").rglob("events.out.tfevents*"))
    except ImportError:
        pass
    # --subgoal is the default: recorded next to the model and in TRAINING.txt
    sg = rl.load_policy_config(out / "model.zip")["subgoal"]
    assert sg is not None and sg["lookahead"] == 0.5 and sg["safety_margin"] == 0.1
    assert rl.load_policy_config(out / "best" / "model.zip") == {"subgoal": sg}
    assert "subgoal: on" in text
    # what train.py wrote loads back as an agent and drives an episode to its end
    env = gym.make("AStarLab-v0", num_humans=2, max_episode_seconds=4)
    agent = make_agent("ppo", env, path=out)
    assert agent.tracker is not None and agent.tracker.config() == sg
    info, _ = run_episode(env, agent, seed=11)
    assert info["outcome"] in TERMINAL
    env.close()
    # the agent's own subgoal (static map + info["pose"]) equals the training wrapper's, step by step
    env = policy_env(agent, num_humans=2, max_episode_seconds=4)
    obs, info = env.reset(seed=12)
    agent.reset(plain(obs), info)
    for _ in range(30):
        np.testing.assert_array_equal(agent.augment(plain(obs), info)["subgoal"], obs["subgoal"])
        obs, _, term, trunc, info = env.step(np.array([0.8, 0.3], np.float32))
        if term or trunc:
            break
    env.close()


def test_train_sac_few_steps_in_process(tmp_path):
    out = tmp_path / "sac"
    argv = ["--algo", "sac", "--timesteps", "150", "--n-envs", "1", "--seed", "0", "--humans", "1",
            "--out", str(out), "--learning-starts", "50", "--batch-size", "32", "--buffer-size", "500",
            "--eval-freq", "0", "--eval-episodes", "1", "--heldout-episodes", "1", "--checkpoint-freq", "0",
            "--no-progress", "--config", "max_episode_seconds=3", "--no-subgoal"]  # fmt: skip
    assert train.main(argv) == 0
    assert (out / "model.zip").is_file() and (out / "vecnormalize.pkl").is_file()
    assert "timesteps: 150" in (out / "TRAINING.txt").read_text()
    assert "subgoal: off" in (out / "TRAINING.txt").read_text()
    assert rl.load_policy_config(out / "model.zip") == {"subgoal": None}
    assert len(_read_csv(out / "evaluations.csv")) == 1  # the final evaluation
    env = gym.make("AStarLab-v0", num_humans=1, max_episode_seconds=3)
    agent = make_agent("sac", env, path=out / "model.zip")
    assert agent.tracker is None
    obs, info = env.reset(seed=5)
    agent.reset(obs, info)
    a = agent.act(obs, info)
    assert a.shape == (2,) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
    env.close()


def test_behaviour_cloning_warm_start_fits_the_teacher(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    sg = rl.SubgoalTracker().config()
    config = {"scenario": "lab", "num_humans": 0}
    obs, act, ret, rews, stats = train.collect_teacher(train.ENV_ID, config, sg, 400)
    assert stats["steps"] == len(act) >= 400 and stats["outcomes"].get("success", 0) >= 1
    assert set(obs) == {"lidar", "goal", "velocity", "subgoal"} and len(obs["lidar"]) == len(act)
    # the returns are the discounted sums of each kept episode's rewards (checked on the first episode)
    first = np.asarray(rews[0])
    g = sum(r * 0.99**i for i, r in enumerate(first))
    assert ret[0] == pytest.approx(g, rel=1e-9)
    venv = VecNormalize(DummyVecEnv([train._env_factory(train.ENV_ID, config, sg)]))
    model = PPO("MultiInputPolicy", venv, seed=0, device="cpu", n_steps=64, batch_size=64)

    def mse():
        nobs = venv.normalize_obs({k: v.copy() for k, v in obs.items()})
        pred, _ = model.predict(nobs, deterministic=True)
        return float(np.mean((np.clip(pred, -1, 1) - act) ** 2))

    before = mse()
    train.behaviour_clone(model, venv, obs, act, ret, rews, epochs=150, seed=0)
    after = mse()
    # better than the untrained policy and than always predicting the mean action
    assert after < 0.5 * before and after < 0.5 * float(np.mean(act.var(axis=0)))
    np.testing.assert_allclose(venv.obs_rms["lidar"].mean, obs["lidar"].mean(axis=0), rtol=1e-5, atol=1e-6)
    venv.close()
    # the CLI: the warm-started policy is evaluated at t=0 and recorded
    out = tmp_path / "bc"
    argv = ["--algo", "ppo", "--timesteps", "64", "--n-envs", "1", "--humans", "0", "--out", str(out),
            "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--eval-freq", "64",
            "--eval-episodes", "1", "--heldout-episodes", "0", "--checkpoint-freq", "0", "--no-progress",
            "--bc-steps", "150", "--bc-epochs", "2"]  # fmt: skip
    assert train.main(argv) == 0
    assert [int(r["timesteps"]) for r in _read_csv(out / "evaluations.csv")] == [0, 64]
    assert "behaviour-cloning warm start: {" in (out / "TRAINING.txt").read_text()


def test_dagger_labels_are_the_teachers_actions_and_beta_picks_who_drives(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    sg = rl.SubgoalTracker().config()
    config = {"scenario": "lab", "num_humans": 2, "max_episode_seconds": 6.0}
    venv = VecNormalize(DummyVecEnv([train._env_factory(train.ENV_ID, config, sg)]))
    model = PPO("MultiInputPolicy", venv, seed=0, device="cpu", n_steps=64, batch_size=64)
    base = 4_000_000

    # beta = 1: the teacher drives, so the episode is the teacher's own (same steps, same labels)
    obs, lab, ret, rews, out = train.dagger_rollouts(model, venv, train.ENV_ID, config, sg, 1, base, 1.0)
    env = train.make_env(train.ENV_ID, config, sg)
    teacher = make_agent("improved_astar", env.unwrapped)
    o, info = env.reset(seed=base)
    plain = {k: v for k, v in o.items() if k != "subgoal"}
    teacher.reset(plain, info)
    ref = []
    while True:
        a = teacher.act({k: v for k, v in o.items() if k != "subgoal"}, info)
        ref.append(np.clip(a, -1, 1))
        o, r, term, trunc, info = env.step(a)
        if term or trunc:
            break
    np.testing.assert_allclose(lab, np.asarray(ref, np.float32), atol=1e-6)
    assert len(rews[0]) == len(ref) and sum(out.values()) == 1
    g = sum(r * 0.99**i for i, r in enumerate(rews[0]))
    assert ret[0] == pytest.approx(g, rel=1e-9)

    # beta = 0: the policy drives (its states, its episode), the teacher only labels them
    obs0, lab0, _, rews0, _ = train.dagger_rollouts(model, venv, train.ENV_ID, config, sg, 1, base, 0.0)
    own = train.run_episodes(model, venv, env, [base])[0]
    assert len(lab0) == own["steps"] and sum(rews0[0]) == pytest.approx(own["return"], rel=1e-9)
    nobs = venv.normalize_obs({k: v.copy() for k, v in obs0.items()})
    pred, _ = model.predict(nobs, deterministic=True)
    assert float(np.mean((np.clip(pred, -1, 1) - lab0) ** 2)) > 1e-3  # labels are not the policy's actions
    env.close()
    venv.close()

    # the CLI: DAgger rounds need the BC data, run after it and are recorded per round
    with pytest.raises(SystemExit, match="--dagger-iters needs --bc-steps"):
        train.main(["--timesteps", "64", "--out", str(tmp_path / "x"), "--dagger-iters", "1"])
    bad = ["--out", str(tmp_path / "x"), "--bc-steps", "9", "--dagger-iters", "1"]
    with pytest.raises(SystemExit, match="--dagger-beta must be in"):
        train.main(bad + ["--dagger-beta", "2"])
    with pytest.raises(SystemExit, match="--dagger-episodes must be in"):
        train.main(bad + ["--dagger-episodes", "0"])
    outdir = tmp_path / "dagger"
    argv = ["--algo", "ppo", "--timesteps", "64", "--n-envs", "1", "--humans", "0", "--out", str(outdir),
            "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--eval-freq", "0",
            "--eval-episodes", "1", "--heldout-episodes", "0", "--checkpoint-freq", "0", "--no-progress",
            "--bc-steps", "150", "--bc-epochs", "1", "--dagger-iters", "2", "--dagger-episodes", "1",
            "--bc-teacher-param", "safety_margin=0.12"]  # fmt: skip
    assert train.main(argv) == 0
    text = (outdir / "TRAINING.txt").read_text()
    assert "DAgger: 2 rounds" in text and '"teacher_params": {"safety_margin": 0.12}' in text
    rows = text.split("DAgger: 2 rounds", 1)[1].splitlines()[2:4]
    assert [int(r.split()[0]) for r in rows] == [1, 2] and [float(r.split()[1]) for r in rows] == [0.5, 0.25]


def test_eval_only_measures_saved_model(tmp_path):
    out = tmp_path / "eval"
    argv = ["--algo", "ppo", "--eval-only", str(SHIPPED), "--out", str(out), "--heldout-episodes", "2",
            "--humans", "1", "--config", "max_episode_seconds=3"]  # fmt: skip
    # the shipped directory holds ppo_lab.zip (the only zip), found by --eval-only
    assert train.main(argv) == 0
    held = _read_csv(out / "heldout.csv")
    assert len(held) == 2 and all(r["outcome"] in TERMINAL for r in held)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(pytest.main([str(Path(__file__)), "-q"]))
