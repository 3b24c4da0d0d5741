"""``python -m astarlab.agents.train --observation flat`` (issue 14 item 6): an ``MlpPolicy`` on the env's
flat observation, no sub-goal, ``--eval-only`` of the result on the flat observation; and the option
combinations it refuses, each named."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

from astarlab.agents import train

FAST = ["--timesteps", "256", "--n-envs", "1", "--vec-env", "dummy", "--seed", "0", "--humans", "1",
        "--n-steps", "128", "--batch-size", "64", "--n-epochs", "1", "--eval-freq", "0",
        "--eval-episodes", "1", "--heldout-episodes", "2", "--checkpoint-freq", "0", "--no-progress",
        "--config", "max_episode_seconds=3", "--config", "lidar_beams=36"]  # fmt: skip


def test_train_flat_trains_an_mlp_policy_and_eval_only_runs_it(tmp_path, capsys):
    from stable_baselines3 import PPO
    from stable_baselines3.common.policies import ActorCriticPolicy

    out = tmp_path / "flat"
    assert train.main(["--algo", "ppo", "--observation", "flat", "--out", str(out), *FAST]) == 0
    model = PPO.load(out / "model.zip", device="cpu")
    assert type(model.policy) is ActorCriticPolicy  # MlpPolicy, not MultiInputActorCriticPolicy
    assert isinstance(model.observation_space, gym.spaces.Box) and model.observation_space.shape == (40,)
    text = (out / "TRAINING.txt").read_text()
    assert "subgoal: off" in text and '"observation": "flat"' in text
    assert json.loads((out / "policy_config.json").read_text())["subgoal"] is None
    held = (out / "heldout.csv").read_text().splitlines()
    assert len(held) == 3  # header + 2 episodes, run on the flat env
    capsys.readouterr()
    # --eval-only reads the layout from the model (no --observation needed)
    assert train.main(["--eval-only", str(out), "--out", str(tmp_path / "ev"), *FAST]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["eval_config"]["observation"] == "flat" and report["episodes"] == 2
    assert report["subgoal"] is None


def _args(*extra):
    args = train.build_parser().parse_args(["--out", "x", *extra])
    train.check_args(args)
    return args


def test_observation_and_subgoal_defaults():
    a = _args()
    assert (a.observation, a.subgoal) == ("dict", True)
    assert train.env_configs(a)[0] == {"scenario": "lab", "num_humans": 5}  # a dict run's config unchanged
    a = _args("--config", "observation=flat")
    assert (a.observation, a.subgoal) == ("flat", False)
    a = _args("--observation", "flat")
    assert train.env_configs(a)[0]["observation"] == "flat" == train.env_configs(a)[1]["observation"]
    assert _args("--no-subgoal").subgoal is False


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--observation", "flat", "--subgoal"], "--observation flat has no --subgoal"),
        (["--observation", "flat", "--bc-steps", "10"], "--observation flat cannot use --bc-steps"),
        (["--observation", "flat", "--config", "observation=dict"], "contradicts --config observation=dict"),
    ],
)
def test_refused_flat_combinations_name_the_options(extra, match):
    with pytest.raises(SystemExit, match=match):
        _args(*extra)


def test_eval_config_must_keep_the_training_observation():
    a = _args("--observation", "flat", "--eval-config", "observation=dict")
    with pytest.raises(SystemExit, match="--eval-config observation must be the training one"):
        train.env_configs(a)


def test_bad_observation_choice_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit):
        train.build_parser().parse_args(["--out", "x", "--observation", "flt"])
    assert "invalid choice: 'flt'" in capsys.readouterr().err
