"""Manual control, ``python -m astarlab.teleop`` (issue 14, item 5), headless (Agg): scripted keys drive the
robot as the keys say -- the same poses as stepping the env with the keys' actions directly -- and the
summary printed at the end holds the outcome and the harness's metrics."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from astarlab import teleop  # noqa: E402
from astarlab.evaluation import metrics  # noqa: E402

# crossing: a fixed start (-4, 0, heading 0) in an open hall, so the drive below hits nothing
KW = {"scenario": "crossing", "num_humans": 0, "render_mode": "rgb_array"}


@pytest.fixture()
def env():
    e = gym.make("astarlab:AStarLab-v0", **KW)
    yield e
    e.close()


def test_keys_give_their_actions():
    assert teleop.action_for(set()).tolist() == [0, 0]
    assert teleop.action_for({"w"}).tolist() == [1, 0] == teleop.action_for({"up"}).tolist()
    assert teleop.action_for({"s"}).tolist() == [-1, 0] == teleop.action_for({"down"}).tolist()
    assert teleop.action_for({"a"}).tolist() == [0, 1] == teleop.action_for({"left"}).tolist()
    assert teleop.action_for({"d"}).tolist() == [0, -1] == teleop.action_for({"right"}).tolist()
    assert teleop.action_for({"w", "a"}).tolist() == [1, 1]
    assert teleop.action_for({"w", "s", "a", "d"}).tolist() == [0, 0]
    assert teleop.action_for({"w", "up"}).tolist() == [1, 0]  # clipped to the action space
    assert teleop.parse_script("a*5,wa*2, space*3,r,q") == [
        ("hold", frozenset("a"), 5), ("hold", frozenset("wa"), 2), ("hold", frozenset(), 3),
        ("r", frozenset(), 1), ("q", frozenset(), 1)]
    for bad, msg in (("x*2", "token 'x\\*2'"), ("w*0", "count in 'w\\*0'"), ("w*two", "count in 'w\\*two'")):
        with pytest.raises(ValueError, match=msg):
            teleop.parse_script(bad)


def test_scripted_keys_drive_as_they_say(env):
    lines = []
    tele = teleop.Teleop(env, seed=0, out=lines.append)
    teleop.run_script(tele, teleop.parse_script("a*5,w*20,s*10,q"))
    rec = tele.rec
    xy, th = np.asarray(rec.xy), np.asarray(rec.theta)
    assert len(xy) == 36 and rec.outcome == "running"
    # a*5 turns left on the spot: heading up (CCW), position still
    assert th[5] - th[0] > 0.2 and np.hypot(*(xy[5] - xy[0])) < 0.02
    # w*20 drives forward along the heading
    d = xy[25] - xy[5]
    assert np.hypot(*d) > 0.5
    assert d @ np.array([math.cos(th[5]), math.sin(th[5])]) > 0.98 * np.hypot(*d)
    # s*10 brakes, then backs up: the last steps move against the heading
    back = xy[35] - xy[31]
    assert back @ np.array([math.cos(th[31]), math.sin(th[31])]) < -0.02
    # the independent reference: the env stepped with the keys' actions gives the same poses
    ref = gym.make("astarlab:AStarLab-v0", **KW)
    _, info = ref.reset(seed=0)
    poses = [info["pose"]]
    for a in [(0, 1)] * 5 + [(1, 0)] * 20 + [(-1, 0)] * 10:
        poses.append(ref.step(np.array(a, dtype=np.float32))[4]["pose"])
    ref.close()
    np.testing.assert_array_equal(np.column_stack([xy, th]), np.asarray(poses))
    # q printed the summary: the harness's metrics of that trajectory
    (line,) = lines
    s = tele.summaries[0]
    assert s["steps"] == 35 and s["outcome"] == "running" and not s["collision"]
    assert s["path_length_m"] == pytest.approx(metrics.path_length(np.asarray(poses)[:, :2]))
    assert s["time_s"] == pytest.approx(3.5)
    assert f"path {s['path_length_m']:.2f} m" in line and line.startswith("episode 0: running  steps 35")


def test_a_collision_ends_the_episode_and_r_starts_the_next():
    e = gym.make("astarlab:AStarLab-v0", scenario="lab", num_humans=0, render_mode="rgb_array")
    lines = []
    tele = teleop.Teleop(e, seed=0, out=lines.append)
    teleop.run_script(tele, teleop.parse_script("a*5,w*40,r,w*3"))  # lab seed 0: a wall within 10 steps
    e.close()
    assert [s["outcome"] for s in tele.summaries] == ["collision_obstacle", "running"]
    first, second = tele.summaries
    assert first["collision"] and first["steps"] < 45 and first["min_obstacle_dist_m"] <= 0.0
    assert second["steps"] == 3  # the steps after the collision were ignored; 'r' started episode 1
    assert "collision yes" in lines[0] and lines[1].startswith("episode 1: running  steps 3")


def test_window_key_handlers_headless(env):
    tele = teleop.Teleop(env, seed=0, out=lambda _s: None)
    win = teleop.Window(fps=10)
    win.draw(tele)
    assert win.image.get_array().shape == env.render().shape
    win.press(tele, "up")
    for k in range(8):
        win.tick(tele, now=float(k))
    win.release("up", now=7.95)
    win.tick(tele, now=8.0)  # within the auto-repeat grace: still held
    assert win.keys_held(8.0) == {"up"} and win.keys_held(8.2) == set()
    x0, x9 = tele.rec.xy[0][0], tele.rec.xy[9][0]
    assert x9 - x0 > 0.1  # heading 0: forward is +x
    win.press(tele, "a")
    win.press(tele, " ")  # space: stop
    assert win.held == {}
    win.press(tele, "q")
    assert tele.quit and len(tele.summaries) == 1 and tele.summaries[0]["steps"] == 9
    assert "t = 0.9 s" in win.ax.get_title()


def test_cli_prints_outcome_and_metrics_and_rejects_bad_input(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    run = [sys.executable, "-m", "astarlab.teleop", "--scenario", "crossing", "--num-humans", "0"]
    out = subprocess.run([*run, "--keys", "w*10,r,d*4", "lidar_beams=90"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert re.match(r"episode 0: running  steps 10  time 1\.0 s  path 0\.\d\d m  turns 0 .*collision no",
                    lines[0]), lines
    assert lines[1].startswith("episode 1: running  steps 4  time 0.4 s  path 0.00 m")
    assert lines[2] == "2 episode(s); outcomes: ['running', 'running']"
    for args, msg in ((["--keys", "w*x"], "--keys: the count in 'w*x'"),
                      (["--fps", "0", "--keys", "q"], "--fps must be"),
                      (["--keys", "q", "lidar_beam=90"], "lidar_beam"),
                      (["--keys", "q", "lidar_beams"], "key=value")):
        bad = subprocess.run([*run, *args], cwd=tmp_path, env=env, capture_output=True, text=True,
                             timeout=300)
        assert bad.returncode == 2 and msg in bad.stderr, (args, bad.stderr)
