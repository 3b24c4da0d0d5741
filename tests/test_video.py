"""Videos (issue 14 item 4): gymnasium's RecordVideo on the env (the ``video`` extra), and
``evaluate.py --video N`` -- one mp4 per agent and episode, decoded here frame by frame and compared with
frames rendered independently; the episodes' rows are the same as without videos."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

imageio = pytest.importorskip("imageio", reason="the video extra (pip install astarlab[video])")
pytest.importorskip("imageio_ffmpeg", reason="the video extra (pip install astarlab[video])")
pytest.importorskip("moviepy", reason="the video extra (pip install astarlab[video])")

from astarlab import evaluate  # noqa: E402
from astarlab.envs.env import AStarLabEnv  # noqa: E402
from astarlab.evaluation.common import TIMING_COLUMNS, EvaluationError  # noqa: E402
from astarlab.evaluation.episodes import AgentSpec, episode_seed, make_env, scenario_config  # noqa: E402
from astarlab.evaluation.output import Staging  # noqa: E402
from astarlab.evaluation.runner import Task  # noqa: E402
from astarlab.evaluation.video import assign_videos, check_video, video_name  # noqa: E402


def _decode(path) -> list[np.ndarray]:
    with imageio.get_reader(str(path), format="FFMPEG") as reader:
        return [np.asarray(f) for f in reader]


def test_record_video_wrapper_writes_a_decodable_mp4(tmp_path):
    env = gym.make("astarlab:AStarLab-v0", render_mode="rgb_array", render_size=160, num_humans=2)
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "v"), episode_trigger=lambda e: e == 0, disable_logger=True
    )
    env.reset(seed=3)
    env.action_space.seed(3)
    first = env.render()
    steps = 0
    for _ in range(25):
        _obs, _r, terminated, truncated, _info = env.step(env.action_space.sample())
        steps += 1
        if terminated or truncated:
            break
    env.close()  # RecordVideo writes the file when the recording stops
    files = sorted((tmp_path / "v").glob("*.mp4"))
    assert len(files) == 1, files
    frames = _decode(files[0])
    assert len(frames) == steps + 1  # the reset frame and one per step
    assert frames[0].shape == first.shape == (160, 112, 3)
    assert np.abs(frames[0].astype(float) - first).mean() < 4.0  # lossy, but the same picture


def _rows(out):
    rows = json.loads((out / "episodes.json").read_text())
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def _expected_first_frame(seed: int) -> np.ndarray:
    """The reset frame of the episode with the agent's first plan drawn, rendered here."""
    env = make_env({**scenario_config("lab", 2, None), "render_mode": "rgb_array"})
    obs, info = env.reset(seed=seed)
    agent = AgentSpec("improved_astar", "improved_astar").make(env, seed=seed)
    agent.reset(obs, info)
    assert agent.path is not None and len(agent.path) >= 2
    env.set_path_overlay(np.asarray(agent.path)[:, :2])
    frame = env.render()
    env.set_path_overlay(None)
    bare = env.render()
    env.close()
    return frame, bare


def test_evaluate_video_writes_one_mp4_per_agent_and_keeps_the_rows(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["--agents", "improved_astar", "--episodes", "2", "--humans", "2", "--workers", "1",
            "--no-plots", "--no-progress", "--out", str(out)]  # fmt: skip
    assert evaluate.main([*args, "--video", "1"]) == 0
    wrote = capsys.readouterr().out.splitlines()[-1]
    assert "videos/improved_astar_ep0.mp4" in wrote
    assert sorted(p.name for p in (out / "videos").iterdir()) == ["improved_astar_ep0.mp4"]
    assert not (out / ".videos-pending").exists()
    with_video = _rows(out)
    steps = with_video[0]["steps"]
    frames = _decode(out / "videos" / "improved_astar_ep0.mp4")
    with imageio.get_reader(str(out / "videos" / "improved_astar_ep0.mp4"), format="FFMPEG") as reader:
        assert reader.get_meta_data()["fps"] == AStarLabEnv.metadata["render_fps"] == 10
    assert len(frames) == steps + 1  # after the reset (and first plan), then after every step
    expected, bare = _expected_first_frame(episode_seed(0, 0))
    assert frames[0].shape == expected.shape
    err = np.abs(frames[0].astype(float) - expected).mean()
    assert err < 3.0 < 100 * np.abs(frames[-1].astype(float) - expected).mean()
    # the planned path is in the video: the first frame is closer to the frame with it than without it
    assert err < np.abs(frames[0].astype(float) - bare).mean()
    # the same episodes without --video: identical rows, and the old videos are removed
    assert evaluate.main(args) == 0
    assert "videos/" not in capsys.readouterr().out.splitlines()[-1]
    assert not (out / "videos").exists()
    assert _rows(out) == with_video


@pytest.mark.parametrize(
    "value, message",
    [(-1, "video must be an integer >= 0, got -1"), (1.5, "video must be an integer >= 0, got 1.5"),
     (True, "video must be an integer >= 0, got True")],
)  # fmt: skip
def test_check_video_rejects_bad_counts(value, message):
    with pytest.raises(EvaluationError) as exc:
        check_video(value, "out")
    assert str(exc.value) == message


def test_video_needs_an_output_folder_and_the_paper_suite_refuses_it(capsys):
    with pytest.raises(EvaluationError, match="output folder"):
        check_video(1, False)
    assert check_video(0, False) == 0
    assert evaluate.main(["--suite", "paper", "--video", "1"]) == 2
    assert "--video" in capsys.readouterr().err


def test_video_names_are_file_safe_and_distinct(tmp_path):
    assert video_name("sb3:path=runs/a.zip,algo=td3", 2) == "sb3_path_runs_a.zip_algo_td3_ep2.mp4"
    specs = [AgentSpec("a:x=1", "a"), AgentSpec("a:x_1", "a")]
    tasks = [Task(order=i * 2 + j, spec=s, scenario="lab", episode=i, seed=0, humans=0, config=None)
             for i in range(3) for j, s in enumerate(specs)]  # fmt: skip
    names = assign_videos(tasks, 2, tmp_path)
    assert names == ["a_x_1_ep0.mp4", "a_x_1_1_ep0.mp4", "a_x_1_ep1.mp4", "a_x_1_1_ep1.mp4"]
    assert [t.video for t in tasks[4:]] == [None, None]
    assert tasks[1].video == str(tmp_path / "a_x_1_1_ep0.mp4")


def test_staging_publishes_and_removes_files_in_a_subfolder(tmp_path):
    out = tmp_path / "out"
    other = out / "videos" / "mine.txt"
    for files in (["a.csv", "videos/x_ep0.mp4"], ["a.csv"]):
        stage = Staging(out)
        for name in files:
            (stage.dir / name).parent.mkdir(parents=True, exist_ok=True)
            (stage.dir / name).write_text(name)
        assert stage.publish() == files
        assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()
                      and p.name != ".astarlab-files" and p != other) == files  # fmt: skip
        if not other.exists():
            other.write_text("a file of the user's, left alone")
    assert other.exists() and not (out / "videos" / "x_ep0.mp4").exists()
