"""Any SB3 algorithm as an agent (issue 14, item 3): ``make_agent("sb3", env, path=model.zip)`` and the
harness's ``sb3:path=...``.

Tiny PPO, A2C, SAC, TD3, DDPG and RecurrentPPO models are trained here (a few dozen steps, ``net_arch
[16]``, 16 lidar beams) on VecNormalize'd envs and saved in train.py's layout (``model.zip`` +
``vecnormalize.pkl``) or RL Zoo's (``<run>/AStarLab-v0.zip`` + ``<run>/AStarLab-v0/vecnormalize.pkl``).
Each is loaded with no ``algo`` given, and its actions must equal the algorithm's own class loading the
zip (``TD3.load``, ...) and predicting deterministically on observations normalised by hand from the
pickled running statistics (an independent re-implementation of ``VecNormalize.normalize_obs``), and on
the raw observations when the statistics are absent; sb3_contrib's TQC, TRPO, CrossQ and ARS the same
way (raw observations; CrossQ and ARS have no Dict policy, so they train on ``observation="flat"``). A
flat-trained model runs on a dict env and a dict-trained one on a flat env. A harness episode
(``evaluate.run``) must be the episode the model drives by hand. Errors: unknown / discrete algorithms,
a zip that does not say its algorithm, a TD3 zip given to ``sac`` / ``ppo`` (the old ``unexpected keyword
argument 'use_sde'``), mismatched observations.
"""

from __future__ import annotations

import json
import pickle
import shutil
import zipfile

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from astarlab.agents.registry import AGENT_NAMES, agent_params, make_agent  # noqa: E402

CONFIG = {"lidar_beams": 16, "num_humans": 2, "max_episode_seconds": 3.0}
NET = {"net_arch": [16]}
OFF_POLICY = {"learning_starts": 48, "batch_size": 16, "buffer_size": 200, "train_freq": 8,
              "gradient_steps": 2}  # fmt: skip
TRAIN = {  # algo -> (constructor kwargs, timesteps)
    "ppo": ({"n_steps": 32, "batch_size": 32, "n_epochs": 1}, 64),
    "a2c": ({"n_steps": 8}, 64),
    "sac": (OFF_POLICY, 64),
    "td3": (OFF_POLICY, 64),
    "ddpg": (OFF_POLICY, 64),
}
# ~30 s on a quiet machine (six tiny models trained in a module fixture, then loaded), more under load
pytestmark = pytest.mark.slow
TERMINAL = {"success", "collision_obstacle", "collision_human", "timeout"}


def make_env(**over):
    return gym.make("astarlab:AStarLab-v0", **{**CONFIG, **over})


def algo_cls(algo):
    if algo == "recurrent_ppo":
        return pytest.importorskip("sb3_contrib").RecurrentPPO
    return getattr(sb3, algo.upper())


def train(algo, kwargs, steps, policy="MultiInputPolicy", policy_kwargs=NET):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([make_env]), norm_obs=True, norm_reward=False)
    # a copy: SB3 adds keys (use_sde) to the dict it is given, which TD3 would then receive
    model = algo_cls(algo)(policy, venv, policy_kwargs=dict(policy_kwargs), seed=0, device="cpu", **kwargs)
    model.learn(steps)
    return model, venv


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """algo -> model zip; PPO/A2C/SAC/DDPG in train.py's layout, TD3 in RL Zoo's."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("sb3")
    out = {}
    try:
        for algo, (kwargs, steps) in TRAIN.items():
            model, venv = train(algo, kwargs, steps)
            if algo == "td3":  # <log>/td3/AStarLab-v0_1/AStarLab-v0.zip, .../AStarLab-v0/vecnormalize.pkl
                run = root / "logs" / "td3" / "AStarLab-v0_1"
                (run / "AStarLab-v0").mkdir(parents=True)
                zip_path, vn_path = run / "AStarLab-v0.zip", run / "AStarLab-v0" / "vecnormalize.pkl"
            else:
                (root / algo).mkdir()
                zip_path, vn_path = root / algo / "model.zip", root / algo / "vecnormalize.pkl"
            model.save(zip_path)
            venv.save(vn_path)
            assert venv.obs_rms["lidar"].count > steps  # the statistics moved: normalising is not a no-op
            out[algo] = zip_path
    finally:
        torch.set_num_threads(threads)
    return out


def hand_normalize(obs, pkl):
    with open(pkl, "rb") as f:
        vn = pickle.load(f)
    out = {}
    for key, value in obs.items():
        rms = vn.obs_rms[key]
        z = (np.asarray(value, np.float64) - rms.mean) / np.sqrt(rms.var + vn.epsilon)
        out[key] = np.clip(z, -vn.clip_obs, vn.clip_obs).astype(np.float32)
    return out


def rollout(env, n, seed):
    """``n`` (obs, info) pairs from random actions (episodes restarted as they end)."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    pairs = [(obs, info)]
    while len(pairs) < n:
        obs, _, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if term or trunc:
            obs, info = env.reset()
        pairs.append((obs, info))
    return pairs


def vecnormalize_of(zip_path):
    for cand in (zip_path.parent / "vecnormalize.pkl", zip_path.parent / "AStarLab-v0" / "vecnormalize.pkl"):
        if cand.is_file():
            return cand
    return None


@pytest.mark.parametrize("algo", list(TRAIN))
def test_sb3_agent_reads_the_algorithm_and_acts_as_the_model(models, tmp_path, algo):
    zip_path = models[algo]
    pkl = vecnormalize_of(zip_path)
    env = make_env()
    reference = algo_cls(algo).load(zip_path, device="cpu")  # the algorithm's own class, told by the test
    agent = make_agent("sb3", env, path=str(zip_path))
    assert agent.name == "sb3" and agent.algo == algo and type(agent.model) is type(reference)
    assert agent.vecnormalize_path == pkl
    # the statistics found: train.py's next-to-the-zip, or RL Zoo's <run>/AStarLab-v0/ for TD3
    assert pkl.parent.name == ("AStarLab-v0" if algo == "td3" else algo)
    bare = tmp_path / "bare.zip"  # the same weights without any statistics: raw observations
    shutil.copy(zip_path, bare)
    raw_agent = make_agent("sb3", env, path=str(bare))
    assert raw_agent.vecnormalize_path is None and raw_agent.normalizer is None
    differ = 0
    for obs, info in rollout(env, 8, seed=3):
        a = agent.act(obs, info)
        ref, _ = reference.predict(hand_normalize(obs, pkl), deterministic=True)
        np.testing.assert_allclose(a, ref, atol=1e-6)
        b = raw_agent.act(obs, info)
        ref_raw, _ = reference.predict(obs, deterministic=True)
        np.testing.assert_allclose(b, ref_raw, atol=1e-6)
        differ += not np.allclose(a, b, atol=1e-4)
    assert differ > 0  # the normalisation mattered on these observations
    env.close()


def test_folders_explicit_algo_and_required_statistics(models, tmp_path):
    env = make_env()
    # a folder: train.py's model.zip, RL Zoo's run folder (<name without _N>.zip)
    assert make_agent("sb3", env, path=models["sac"].parent).checkpoint == models["sac"]
    zoo = make_agent("sb3", env, path=models["td3"].parent)
    assert zoo.checkpoint == models["td3"] and zoo.algo == "td3"
    # DDPG is TD3 with policy_delay 1: algo=td3 loads it too, an explicit path wins, False ignores them
    ddpg = make_agent("sb3", env, path=models["ddpg"], algo="TD3", vecnormalize=False)
    assert ddpg.algo == "td3" and ddpg.normalizer is None
    other = make_agent("sb3", env, path=models["ppo"], vecnormalize=str(vecnormalize_of(models["a2c"])))
    assert other.vecnormalize_path == vecnormalize_of(models["a2c"])
    bare = tmp_path / "bare.zip"
    shutil.copy(models["ppo"], bare)
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl.*vecnormalize=False"):
        make_agent("sb3", env, path=bare, vecnormalize=True)
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl"):  # ppo keeps requiring them
        make_agent("ppo", env, path=bare)
    env.close()


def test_harness_runs_sb3_spec_and_its_episode_is_the_models(models):
    from astarlab.evaluate import run
    from astarlab.evaluation.episodes import make_env as harness_env

    zip_path = models["td3"]
    spec = f"sb3:path={zip_path.parent}"  # the RL Zoo run folder
    table = run(agents=[spec], scenario="lab", episodes=1, seed=0, humans=1, workers=1, out=False,
                config={"lidar_beams": 16, "max_episode_seconds": 3.0}, progress=False, plots=False)
    (row,) = table.episodes
    assert row["agent"] == spec and row["outcome"] in TERMINAL and not row.get("error")
    # the same episode driven by hand with TD3.load's model on hand-normalised observations
    model = sb3.TD3.load(zip_path, device="cpu")
    env = harness_env({"scenario": "lab", "num_humans": 1, "lidar_beams": 16, "max_episode_seconds": 3.0})
    obs, info = env.reset(seed=int(row["seed"]))
    steps, length, pose = 0, 0.0, np.asarray(info["pose"], float)
    while True:
        a, _ = model.predict(hand_normalize(obs, vecnormalize_of(zip_path)), deterministic=True)
        obs, _, term, trunc, info = env.step(np.asarray(a, np.float32))
        steps += 1
        new = np.asarray(info["pose"], float)
        length += float(np.hypot(*(new[:2] - pose[:2])))
        pose = new
        if term or trunc:
            break
    env.close()
    assert row["steps"] == steps and row["outcome"] == info["outcome"]
    assert row["path_length_m"] == pytest.approx(length, rel=1e-6, abs=1e-9)


def test_recurrent_ppo_keeps_its_lstm_state_through_the_episode(tmp_path):
    pytest.importorskip("sb3_contrib")
    model, venv = train("recurrent_ppo", {"n_steps": 32, "batch_size": 32, "n_epochs": 1}, 32,
                        policy="MultiInputLstmPolicy", policy_kwargs={**NET, "lstm_hidden_size": 8})
    model.save(tmp_path / "model.zip")
    venv.save(tmp_path / "vecnormalize.pkl")
    env = make_env()
    agent = make_agent("sb3", env, path=tmp_path)
    assert agent.algo == "recurrent_ppo" and agent.recurrent
    reference = algo_cls("recurrent_ppo").load(tmp_path / "model.zip", device="cpu")
    pairs = rollout(env, 10, seed=5)
    for _ in range(2):  # reset clears the LSTM state: the second pass repeats the first
        agent.reset(*pairs[0])
        state = None
        for k, (obs, info) in enumerate(pairs):
            ref, state = reference.predict(hand_normalize(obs, tmp_path / "vecnormalize.pkl"), state=state,
                                           episode_start=np.array([k == 0]), deterministic=True)
            np.testing.assert_allclose(agent.act(obs, info), ref, atol=1e-6)
    # the state matters: the last observation with a fresh state gives another action
    fresh, _ = reference.predict(hand_normalize(pairs[-1][0], tmp_path / "vecnormalize.pkl"),
                                 episode_start=np.array([True]), deterministic=True)
    assert not np.allclose(fresh, ref, atol=1e-5)
    # SB3-style predict hands the LSTM state back
    a, st = agent.predict(pairs[1][0], state=None, episode_start=np.array([True]))
    assert a.shape == (2,) and st is not None
    env.close()


def _rewrite_policy_module(src, dst, module):
    """A copy of the zip whose JSON names the policy's module ``module`` (``None``: names none)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "data":
                d = json.loads(data)
                d["policy_class"].pop("__module__")
                if module is not None:
                    d["policy_class"]["__module__"] = module
                data = json.dumps(d).encode()
            zout.writestr(item, data)


def test_errors_name_the_problem(models, tmp_path):
    env = make_env()
    td3 = models["td3"]
    assert "sb3" in AGENT_NAMES
    assert set(agent_params("sb3")) == {"path", "vecnormalize", "deterministic", "algo"}
    from astarlab.agents.rl import AnySB3Agent

    assert set(AnySB3Agent.RULES) == set(AnySB3Agent.PARAMS)  # every parameter checked at construction
    with pytest.raises(ValueError, match=r"agent 'sb3' needs path="):
        make_agent("sb3", env)
    valid = r"valid algorithms: \['a2c', 'ddpg', 'dqn', 'ppo', 'sac', 'td3', 'ars', .*'trpo'\].*got 'td4'"
    with pytest.raises(ValueError, match=valid):
        make_agent("sb3", env, path=td3, algo="td4")
    with pytest.raises(ValueError, match="parameter algo must be None or an algorithm name"):
        make_agent("sb3", env, path=td3, algo=3)
    for algo in ("dqn", "qrdqn", "ppo_mask"):
        with pytest.raises(ValueError, match=r"needs a discrete action space.*AStarLab's action is contin"):
            make_agent("sb3", env, path=td3, algo=algo)
    # the bug this item fixes: a TD3 zip loaded with the PPO / SAC class
    for name in ("ppo", "sac"):
        with pytest.raises(ValueError, match=rf"holds a TD3 model, not {name.upper()}.*sb3:path="):
            make_agent(name, env, path=td3)
    with pytest.raises(ValueError, match="holds a TD3 model, not SAC"):
        make_agent("sb3", env, path=td3, algo="sac")
    shutil.copy(td3, tmp_path / "td3.zip")  # without its statistics: the algorithm is still what is named
    with pytest.raises(ValueError, match="holds a TD3 model, not PPO"):
        make_agent("ppo", env, path=tmp_path / "td3.zip")
    # a zip that does not say which algorithm saved it: the message asks for algo=, which then works
    unknown = tmp_path / "unknown.zip"
    _rewrite_policy_module(td3, unknown, "my_package.policies")
    with pytest.raises(ValueError, match="cannot tell which algorithm saved .*unknown.zip.*pass algo="):
        make_agent("sb3", env, path=unknown, vecnormalize=False)
    agent = make_agent("sb3", env, path=unknown, algo="td3", vecnormalize=False)
    obs, info = env.reset(seed=1)
    ref, _ = sb3.TD3.load(td3, device="cpu").predict(obs, deterministic=True)
    np.testing.assert_allclose(agent.act(obs, info), ref, atol=1e-6)
    # a JSON without the module: the class pickled beside it tells
    _rewrite_policy_module(td3, tmp_path / "nomodule.zip", None)
    assert make_agent("sb3", env, path=tmp_path / "nomodule.zip", vecnormalize=False).algo == "td3"
    (tmp_path / "not.zip").write_text("hello")
    with pytest.raises(ValueError, match="not.zip is not a Stable-Baselines3 model: not a zip file"):
        make_agent("sb3", env, path=tmp_path / "not.zip")
    with zipfile.ZipFile(tmp_path / "empty.zip", "w") as zf:
        zf.writestr("x", "y")
    with pytest.raises(ValueError, match="empty.zip is not a Stable-Baselines3 model: the zip has no 'data'"):
        make_agent("sb3", env, path=tmp_path / "empty.zip")
    (tmp_path / "logs").mkdir()
    with pytest.raises(FileNotFoundError, match="no model.zip in checkpoint directory"):
        make_agent("sb3", env, path=tmp_path / "logs")
    env.close()
    wide = make_env(lidar_beams=20)
    with pytest.raises(ValueError, match="expects observations .*lidar_beams"):
        make_agent("sb3", wide, path=td3)
    wide.close()


def test_flat_and_dict_models_run_on_either_observation_layout(models, tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    # a flat-trained PPO (MlpPolicy on observation="flat"), saved with its statistics
    venv = VecNormalize(DummyVecEnv([lambda: make_env(observation="flat")]), norm_obs=True, norm_reward=False)
    model = sb3.PPO("MlpPolicy", venv, policy_kwargs=dict(NET), seed=0, device="cpu", n_steps=32,
                    batch_size=32, n_epochs=1)  # fmt: skip
    model.learn(32)
    model.save(tmp_path / "model.zip")
    venv.save(tmp_path / "vecnormalize.pkl")
    reference = sb3.PPO.load(tmp_path / "model.zip", device="cpu")
    with open(tmp_path / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)

    def normalize(x):
        z = (np.asarray(x, np.float64) - vn.obs_rms.mean) / np.sqrt(vn.obs_rms.var + vn.epsilon)
        return np.clip(z, -vn.clip_obs, vn.clip_obs).astype(np.float32)

    dict_env, flat_env = make_env(), make_env(observation="flat")
    on_dict = make_agent("sb3", dict_env, path=tmp_path)
    on_flat = make_agent("sb3", flat_env, path=tmp_path)
    assert on_dict.obs_layout == on_flat.obs_layout == "flatten"  # the agent sees dicts, the model a vector
    for (obs, info), (fobs, finfo) in zip(rollout(dict_env, 6, seed=4), rollout(flat_env, 6, seed=4)):
        by_hand = np.concatenate([obs["goal"], obs["lidar"], obs["velocity"]])  # the flat layout
        np.testing.assert_array_equal(fobs, by_hand)
        want, _ = reference.predict(normalize(by_hand), deterministic=True)
        np.testing.assert_allclose(on_dict.act(obs, info), want, atol=1e-6)
        np.testing.assert_allclose(on_flat.act(fobs, finfo), want, atol=1e-6)
    batch, _ = on_flat.predict(np.stack([fobs, fobs]))  # SB3-style, a batch of flat vectors
    np.testing.assert_allclose(batch, np.tile(want, (2, 1)), atol=1e-6)
    # a dict-trained model (the SAC above) on a flat env: the vector is split back
    sac = make_agent("sb3", flat_env, path=models["sac"])
    assert sac.obs_layout is None
    sac_ref = sb3.SAC.load(models["sac"], device="cpu")
    for fobs, finfo in rollout(flat_env, 4, seed=6):
        parts = {"goal": fobs[:2], "lidar": fobs[2:-2], "velocity": fobs[-2:]}
        want, _ = sac_ref.predict(hand_normalize(parts, vecnormalize_of(models["sac"])), deterministic=True)
        np.testing.assert_allclose(sac.act(fobs, finfo), want, atol=1e-6)
    dict_env.close()
    flat_env.close()
    # the harness (a dict env) runs the flat model
    from astarlab.evaluate import run

    table = run(agents=[f"sb3:path={tmp_path}"], episodes=1, humans=1, workers=1, out=False, progress=False,
                plots=False, config={"lidar_beams": 16, "max_episode_seconds": 2.0})  # fmt: skip
    (row,) = table.episodes
    assert row["outcome"] in TERMINAL and not row.get("error")


CONTRIB = {  # sb3_contrib algo -> (policy, observation layout, constructor kwargs, timesteps)
    "tqc": ("MultiInputPolicy", "dict", {"learning_starts": 20, "batch_size": 8, "buffer_size": 100,
                                          "top_quantiles_to_drop_per_net": 1}, 24),
    "trpo": ("MultiInputPolicy", "dict", {"n_steps": 16, "batch_size": 16}, 16),
    "crossq": ("MlpPolicy", "flat", {"learning_starts": 20, "batch_size": 8, "buffer_size": 100}, 30),
    "ars": ("MlpPolicy", "flat", {"n_delta": 2, "n_top": 1}, 100),
}


@pytest.mark.parametrize("algo", list(CONTRIB))
def test_sb3_contrib_algorithms_are_read_from_the_zip(tmp_path, algo):
    contrib = pytest.importorskip("sb3_contrib")
    cls = {"tqc": contrib.TQC, "trpo": contrib.TRPO, "crossq": contrib.CrossQ, "ars": contrib.ARS}[algo]
    policy, layout, kwargs, steps = CONTRIB[algo]
    env = make_env(observation=layout)
    small = {"n_quantiles": 5, "n_critics": 1} if algo == "tqc" else {}
    model = cls(policy, env, policy_kwargs={**NET, **small}, seed=0, device="cpu", **kwargs)
    model.learn(steps)
    model.save(tmp_path / "m.zip")
    reference = cls.load(tmp_path / "m.zip", device="cpu")
    agent = make_agent("sb3", env, path=tmp_path / "m.zip")  # no statistics: raw observations
    assert agent.algo == algo and agent.normalizer is None
    for obs, info in rollout(env, 4, seed=8):
        want, _ = reference.predict(obs, deterministic=True)
        np.testing.assert_allclose(agent.act(obs, info), want, atol=1e-6)
    env.close()
