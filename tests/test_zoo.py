"""RL Baselines3 Zoo on AStarLab (issue 14, item 2): the shipped hyperparameter files, the documented
``rl_zoo3.train`` one-liner, ``python -m astarlab.zoo`` (train / record_video / agent) and the harness
loading what Zoo trained. The training runs are a few hundred to two thousand steps (marked slow)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from astarlab import ENV_ID, zoo

rl_zoo3 = pytest.importorskip("rl_zoo3")


def _zoo_run(args: list[str], cwd: Path, module: str = "astarlab.zoo") -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, (out.stdout[-2000:], out.stderr[-4000:])
    return out


FAST = ["--eval-freq", "-1", "--save-freq", "-1", "--seed", "0", "--device", "cpu", "--num-threads", "1",
        "--verbose", "0", "-f", "logs", "--env-kwargs", "num_humans:1"]


@pytest.mark.parametrize("algo", zoo.SHIPPED)
def test_shipped_hyperparameters_are_keyed_by_the_id_zoo_looks_up(algo):
    from rl_zoo3.utils import EnvironmentName

    path = zoo.hyperparams_path(algo)
    assert path.is_file() and path.parent.name == "hyperparams"
    conf = yaml.safe_load(path.read_text())
    # Zoo reads hyperparams_dict[EnvironmentName(--env).gym_id] and accepts only a registered --env id
    assert list(conf) == [EnvironmentName(ENV_ID).gym_id] == ["AStarLab-v0"]
    hp = conf["AStarLab-v0"]
    assert hp["policy"] == "MultiInputPolicy"  # the observation is a Dict
    assert eval(hp["normalize"])["norm_obs"] is True  # Zoo evaluates this string the same way
    assert hp["n_timesteps"] >= 1e5


def test_train_argv_fills_only_what_is_missing():
    args = zoo.train_argv(["--algo", "sac", "-n", "10"])
    assert args[:4] == ["--algo", "sac", "-n", "10"]
    assert args[args.index("--env") + 1] == "AStarLab-v0"
    assert args[args.index("--gym-packages") + 1] == "astarlab"
    assert args[args.index("--conf-file") + 1] == str(zoo.hyperparams_path("sac"))
    mine = zoo.train_argv(["--algo=td3", "--env", "X-v0", "--conf-file", "my.yml", "--gym-packages", "p"])
    assert mine == ["--algo=td3", "--env", "X-v0", "--conf-file", "my.yml", "--gym-packages", "p"]
    assert zoo.train_argv(["--algo=td3"])[-1] == str(zoo.hyperparams_path("td3"))
    with pytest.raises(ValueError, match="algo must be one of ppo, sac, td3.*got 'a2c'.*--conf-file"):
        zoo.train_argv(["--algo", "a2c"])
    assert zoo.record_video_argv(["--algo", "ppo"]) == ["--algo", "ppo", "--env", "AStarLab-v0"]


@pytest.mark.parametrize("algo, name", [("ppo", "ppo"), ("sac", "sac"), ("td3", "sb3"), ("a2c", "sb3")])
def test_agent_spec_names_an_agent_the_harness_knows(tmp_path, algo, name):
    from astarlab.agents import AGENT_NAMES
    from astarlab.evaluation.episodes import parse_agent

    run = tmp_path / algo / f"{ENV_ID}_1"
    (run / ENV_ID).mkdir(parents=True)
    (run / f"{ENV_ID}.zip").write_bytes(b"")
    (run / ENV_ID / "vecnormalize.pkl").write_bytes(b"")
    spec = parse_agent(zoo.agent_spec(run))
    assert spec.name == name and spec.name in AGENT_NAMES
    assert Path(spec.kwargs["path"]) == run / f"{ENV_ID}.zip"
    assert Path(spec.kwargs["vecnormalize"]) == run / ENV_ID / "vecnormalize.pkl"
    if name == "sb3":
        assert spec.kwargs["algo"] == algo


def test_cli_errors_name_the_problem(tmp_path, capsys):
    assert zoo.main(["hyperparams", "dqn"]) == 2
    assert "got 'dqn'" in capsys.readouterr().err
    assert zoo.main(["agent", str(tmp_path)]) == 2
    assert f"no Zoo model {tmp_path / 'AStarLab-v0.zip'}" in capsys.readouterr().err
    assert zoo.main(["nonsense"]) == 2
    assert "must be one of train, record_video, hyperparams, agent, got 'nonsense'" in capsys.readouterr().err
    assert zoo.main(["hyperparams", "ppo"]) == 0
    assert capsys.readouterr().out.strip() == str(zoo.hyperparams_path("ppo"))


@pytest.mark.slow
def test_documented_rl_zoo3_one_liner_trains_ppo_and_the_harness_runs_it(tmp_path):
    # README: python -m rl_zoo3.train --algo ppo --env AStarLab-v0 --gym-packages astarlab \
    #           --conf-file $(python -m astarlab.zoo hyperparams ppo)
    conf = _zoo_run(["hyperparams", "ppo"], tmp_path).stdout.strip()
    _zoo_run(["--algo", "ppo", "--env", "AStarLab-v0", "--gym-packages", "astarlab", "--conf-file", conf,
              "-n", "2048", "--hyperparams", "n_envs:1", "n_steps:512", "batch_size:128", "n_epochs:2",
              *FAST],
             tmp_path, module="rl_zoo3.train")
    run = tmp_path / "logs" / "ppo" / "AStarLab-v0_1"
    assert (run / "AStarLab-v0.zip").is_file() and (run / "AStarLab-v0" / "vecnormalize.pkl").is_file()
    spec = _zoo_run(["agent", str(run)], tmp_path).stdout.strip()
    assert spec == (f"ppo:path={run / 'AStarLab-v0.zip'},"
                    f"vecnormalize={run / 'AStarLab-v0' / 'vecnormalize.pkl'}")
    _zoo_run(["--agents", spec, "--episodes", "1", "--workers", "1", "--humans", "1", "--no-plots",
              "--no-progress", "--out", "ev"], tmp_path, module="astarlab.evaluate")
    import csv

    rows = list(csv.DictReader((tmp_path / "ev" / "episodes.csv").open()))
    assert len(rows) == 1 and rows[0]["agent"] == spec
    assert rows[0]["outcome"] in ("success", "collision_obstacle", "collision_human", "timeout")


@pytest.mark.slow
def test_wrapper_trains_td3_and_records_a_video_that_decodes(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    _zoo_run(["train", "--algo", "td3", "-n", "300", "--hyperparams", "learning_starts:100", "batch_size:32",
              *FAST], tmp_path)
    assert (tmp_path / "logs" / "td3" / "AStarLab-v0_1" / "AStarLab-v0.zip").is_file()
    _zoo_run(["record_video", "--algo", "td3", "-f", "logs", "--exp-id", "1", "-n", "40", "-o", "videos",
              "--deterministic"], tmp_path)
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames = imageio_ffmpeg.read_frames(str(video))
    meta = next(frames)
    w, h = meta["size"]
    n = sum(1 for f in frames if len(f) == w * h * 3)
    assert n >= 40 and w >= 64 and h >= 64, (n, meta)


@pytest.mark.slow
def test_wrapper_trains_sac_with_the_shipped_file(tmp_path):
    _zoo_run(["train", "--algo", "sac", "-n", "200", "--hyperparams", "learning_starts:100", "batch_size:32",
              *FAST], tmp_path)
    run = tmp_path / "logs" / "sac" / "AStarLab-v0_1"
    assert (run / "AStarLab-v0.zip").is_file() and (run / "AStarLab-v0" / "vecnormalize.pkl").is_file()
    from stable_baselines3 import SAC

    model = SAC.load(run / "AStarLab-v0.zip", device="cpu")
    assert model.policy.__class__.__name__ == "MultiInputPolicy"
    assert model.batch_size == 32 and model.learning_starts == 100  # the overrides on top of sac.yml
    assert model.buffer_size == yaml.safe_load(zoo.hyperparams_path("sac").read_text())["AStarLab-v0"][
        "buffer_size"]
