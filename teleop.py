"""Drive the robot yourself: keyboard control of ``AStarLab-v0`` in a matplotlib window.

Usage::

    python -m astarlab.teleop [--scenario lab] [--num-humans 5] [--seed 0] [--fps 10] [key=value ...]

Keys (held): ``w``/``Up`` forward, ``s``/``Down`` back, ``a``/``Left`` turn left, ``d``/``Right`` turn right
(hold two to drive an arc); ``space`` stop; ``r`` new episode; ``q``/``Esc`` quit (closing the window quits
too). The env steps at ``--fps`` control steps per second of wall time (10 = real time), each with the
action of the keys held then: ``v = ±v_max``, ``ω = ±w_max`` (the env limits the acceleration). An episode
ends as the env says (goal reached, a collision, the time limit); its outcome and metrics are printed --
outcome, steps, time, driven length, turns, cumulative turning, minimum distance to obstacles and to people,
time within 0.45 m of a person, return -- the harness's definitions (:mod:`astarlab.evaluation.metrics`).
Press ``r`` for the next episode (``--seed`` seeds the first; the next ones continue its RNG stream).

Any env config key can be given as ``key=value`` (YAML values: ``lidar_beams=90``, ``human_speed=0.8``).

``--keys "a*5,w*20,wa*8,space*3,r,q"`` drives without a window (scripted, e.g. headless tests): each
comma-separated token holds the keys it names (``w``, ``a``, ``s``, ``d``, ``space`` = none) for ``*N``
control steps (default 1), or is ``r`` / ``q``. A script that does not end with ``q`` quits after it.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field

import numpy as np

KEYS = {"w": (1.0, 0.0), "up": (1.0, 0.0), "s": (-1.0, 0.0), "down": (-1.0, 0.0),
        "a": (0.0, 1.0), "left": (0.0, 1.0), "d": (0.0, -1.0), "right": (0.0, -1.0)}
QUIT_KEYS = ("q", "escape")
RELEASE_GRACE_S = 0.12  # a release followed by a press within this time is key auto-repeat, not a release


def action_for(keys) -> np.ndarray:
    """The env action for a set of held keys: the sum of their ``(v, ω)`` commands, clipped to [-1, 1]."""
    a = np.zeros(2)
    for k in keys:
        if k in KEYS:
            a += KEYS[k]
    return np.clip(a, -1.0, 1.0).astype(np.float32)


@dataclass
class EpisodeRecord:
    """What an episode's summary needs: poses, times, distances and the reward, one entry per state."""

    xy: list = field(default_factory=list)
    theta: list = field(default_factory=list)
    times: list = field(default_factory=list)
    obstacle: list = field(default_factory=list)
    person: list = field(default_factory=list)
    ret: float = 0.0
    outcome: str = "running"

    def add(self, info, reward: float = 0.0) -> None:
        x, y, th = info["pose"]
        self.xy.append((x, y))
        self.theta.append(th)
        self.times.append(float(info["time"]))
        self.obstacle.append(float(info["min_obstacle_distance"]))
        self.person.append(float(info["min_human_distance"]))
        self.ret += float(reward)
        self.outcome = str(info["outcome"])


def summarize(rec: EpisodeRecord) -> dict:
    """The episode's outcome and metrics (the harness's definitions)."""
    from astarlab.evaluation import metrics

    person = np.asarray(rec.person, dtype=float)
    return {
        "outcome": rec.outcome,
        "steps": len(rec.xy) - 1,
        "time_s": rec.times[-1],
        "path_length_m": metrics.path_length(rec.xy),
        "turns": metrics.count_turns(rec.theta, rec.times),
        "turning_deg": float(np.degrees(metrics.cumulative_turning(rec.theta))),
        "min_obstacle_dist_m": float(np.min(rec.obstacle)),
        "min_person_dist_m": float(np.min(person)) if np.isfinite(person).any() else float("inf"),
        "time_near_person_s": metrics.time_within(np.nan_to_num(person, posinf=1e9), rec.times),
        "collision": rec.outcome.startswith("collision"),
        "return": rec.ret,
    }


def format_summary(s: dict, episode: int) -> str:
    return (f"episode {episode}: {s['outcome']}  steps {s['steps']}  time {s['time_s']:.1f} s  "
            f"path {s['path_length_m']:.2f} m  turns {s['turns']}  turning {s['turning_deg']:.0f} deg  "
            f"min obstacle {s['min_obstacle_dist_m']:.3f} m  min person {s['min_person_dist_m']:.3f} m  "
            f"near person {s['time_near_person_s']:.1f} s  collision {'yes' if s['collision'] else 'no'}  "
            f"return {s['return']:.2f}")


class Teleop:
    """The driving session: one env, the held keys, the current episode's record and the summaries."""

    def __init__(self, env, seed: int | None = 0, out=print):
        self.env, self.out = env, out
        self.summaries: list[dict] = []
        self.quit = False
        self.episode = 0
        self._reset(seed)

    def _reset(self, seed=None) -> None:
        self.obs, self.info = self.env.reset(seed=seed)
        self.rec = EpisodeRecord()
        self.rec.add(self.info)
        self.done = False
        self.reported = False

    @property
    def pose(self) -> tuple:
        return tuple(self.info["pose"])

    def step(self, keys) -> bool:
        """One control step with the held ``keys``; False (and nothing happens) once the episode ended."""
        if self.done or self.quit:
            return False
        self.obs, reward, term, trunc, self.info = self.env.step(action_for(keys))
        self.rec.add(self.info, reward)
        if term or trunc:
            self.done = True
            self.report()
        return True

    def report(self) -> dict | None:
        """Print (once) and keep the current episode's summary; None for an episode with no step."""
        if self.reported or len(self.rec.xy) < 2:
            return None
        self.reported = True
        s = summarize(self.rec)
        self.summaries.append(s)
        self.out(format_summary(s, self.episode))
        return s

    def command(self, key: str) -> None:
        """``r``: end this episode (printing it) and start the next; ``q``/``escape``: end and quit."""
        if key == "r":
            self.report()
            self.episode += 1
            self._reset()
        elif key in QUIT_KEYS:
            self.report()
            self.quit = True


def parse_script(text: str) -> list[tuple[str, frozenset, int]]:
    """``"a*5,wa*8,space,r,q"`` -> ``[("hold", {"a"}, 5), ("hold", {"w", "a"}, 8), ("hold", {}, 1),
    ("r", {}, 1), ("q", {}, 1)]``; a bad token raises ValueError naming it."""
    out = []
    for token in (t.strip() for t in text.split(",")):
        keys, _, count = token.partition("*")
        try:
            n = int(count) if count else 1
        except ValueError:
            n = -1
        if n < 1:
            raise ValueError(f"--keys: the count in {token!r} must be an integer >= 1")
        if keys in ("r", "q", "escape"):
            out.append(("q" if keys == "escape" else keys, frozenset(), 1))
        elif keys == "space":
            out.append(("hold", frozenset(), n))
        elif keys and set(keys) <= set("wasd"):
            out.append(("hold", frozenset(keys), n))
        else:
            raise ValueError(f"--keys: token {token!r} must be letters of 'wasd', 'space', 'r' or 'q' "
                             f"with an optional *N, e.g. 'w*20'")
    return out


def run_script(tele: Teleop, script, view=None) -> None:
    for what, keys, n in script:
        if what != "hold":
            tele.command(what)
        else:
            for _ in range(n):
                if tele.step(keys) and view is not None:
                    view.draw(tele)
        if tele.quit:
            return
    tele.command("q")


class Window:
    """The matplotlib window: the env's ``rgb_array`` frame, a status line, the key handlers and a timer."""

    def __init__(self, fps: float):
        import matplotlib.pyplot as plt

        for name in [k for k in plt.rcParams if k.startswith("keymap.")]:
            plt.rcParams[name] = []  # matplotlib's own keys (s = save, q = quit, arrows = pan) are ours here
        self.plt, self.fps = plt, fps
        self.fig, self.ax = plt.subplots(figsize=(6, 8))
        self.ax.set_axis_off()
        self.image = None
        self.held: dict[str, float | None] = {}  # key -> None (held) or the time it was released

    def draw(self, tele: Teleop) -> None:
        frame = tele.env.render()
        if self.image is None:
            self.image = self.ax.imshow(frame, interpolation="nearest")
        else:
            self.image.set_data(frame)
        v, w = tele.info["velocity"]
        state = tele.rec.outcome + ("  (r: next episode, q: quit)" if tele.done else "")
        self.ax.set_title(f"episode {tele.episode}  t = {tele.info['time']:.1f} s  v = {v:.2f}  w = {w:.2f}  "
                          f"{state}\nw/a/s/d or arrows drive, space stop, r reset, q quit", fontsize=9)
        self.fig.canvas.draw_idle()

    def keys_held(self, now: float) -> set:
        for k, released in list(self.held.items()):
            if released is not None and now - released > RELEASE_GRACE_S:
                del self.held[k]
        return set(self.held)

    def press(self, tele: Teleop, key: str) -> None:
        key = (key or "").lower()
        if key in KEYS:
            self.held[key] = None
        elif key in (" ", "space"):
            self.held.clear()
        elif key in ("r", *QUIT_KEYS):
            tele.command(key)
            if tele.quit:
                self.plt.close(self.fig)

    def release(self, key: str, now: float | None = None) -> None:
        key = (key or "").lower()
        if key in self.held:
            self.held[key] = time.monotonic() if now is None else now

    def tick(self, tele: Teleop, now: float | None = None) -> None:
        if not tele.quit:
            tele.step(self.keys_held(time.monotonic() if now is None else now))
            self.draw(tele)

    def run(self, tele: Teleop) -> None:
        """Connect the handlers, step on a timer every 1/fps s, block until the window closes or q."""
        backend = str(self.plt.get_backend()).lower()
        if backend in ("agg", "pdf", "svg", "ps", "cairo", "template") or backend.startswith("module://"):
            print(f"astarlab.teleop: matplotlib backend {backend!r} opens no window; set an interactive one "
                  f"(e.g. MPLBACKEND=TkAgg or QtAgg) or drive with --keys", file=sys.stderr)
        canvas = self.fig.canvas
        canvas.mpl_connect("key_press_event", lambda e: self.press(tele, e.key))
        canvas.mpl_connect("key_release_event", lambda e: self.release(e.key))
        canvas.mpl_connect("close_event", lambda _e: tele.command("q"))
        self.draw(tele)
        timer = canvas.new_timer(interval=max(1, int(1000 / self.fps)))
        timer.add_callback(self.tick, tele)
        timer.start()
        self.plt.show()
        timer.stop()
        tele.command("q")


def parse_config(items) -> dict:
    import yaml

    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ValueError(f"env config items must be key=value (e.g. lidar_beams=90), got {item!r}")
        parsed = yaml.safe_load(value)
        out[key.strip()] = tuple(parsed) if isinstance(parsed, list) else parsed
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m astarlab.teleop", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="lab", help="lab | random | crossing | ros:<map.yaml> (default lab)")
    p.add_argument("--num-humans", type=int, default=3, help="people walking (default 3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    p.add_argument("--fps", type=float, default=10.0, help="control steps per second (default 10: real time)")
    p.add_argument("--keys", default=None, help='scripted keys, no window: e.g. "a*5,w*20,q"')
    p.add_argument("config", nargs="*", metavar="key=value", help="env config keys (YAML values)")
    return p


def main(argv: list[str] | None = None) -> int:
    import gymnasium as gym

    args = build_parser().parse_args(argv)
    try:
        from astarlab.planners.checks import check_number

        check_number("--fps", args.fps, minimum=0, strict=True)
        script = parse_script(args.keys) if args.keys is not None else None
        config = {"scenario": args.scenario, "num_humans": args.num_humans, **parse_config(args.config)}
        env = gym.make("astarlab:AStarLab-v0", render_mode="rgb_array", **config)
    except (ValueError, TypeError) as exc:
        print(f"astarlab.teleop: {exc}", file=sys.stderr)
        return 2
    try:
        tele = Teleop(env, seed=args.seed)
        if script is not None:
            run_script(tele, script)
        else:
            Window(args.fps).run(tele)
    finally:
        env.close()
    print(f"{len(tele.summaries)} episode(s); outcomes: {[s['outcome'] for s in tele.summaries]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
