"""Speed of AStarLab-v0: steps/s next to a naive loop in the same run, reset time, rgb_array fps.

Set-up (the issue's): the lab scenario, 360 beams, 10 people, random actions, no
rendering, one process. The naive peer steps the *same* world (pymunk) and casts the
lidar through pymunk's ``segment_query_first``, one query per ray
(:meth:`World.lidar_reference`), building the same observation. Goals: >= 5,000
steps/s, >= 5x the naive loop, reset <= 30 ms, rgb_array >= 50 frames/s.

    python benchmarks/env.py [--steps 5000] [--naive-steps 500] [--resets 50]

Figures are medians of ``--repeats`` runs (the machine is shared; the median resists
other processes' bursts).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import gymnasium as gym
import numpy as np

import astarlab  # noqa: F401  (registers AStarLab-v0)

KW = dict(scenario="lab", lidar_beams=360, num_humans=10)


def _actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 2)).astype(np.float32)


def bench_env(env, steps: int) -> tuple[float, float, int]:
    """(steps/s including auto-resets, steps/s of step() alone, episodes)."""
    acts = _actions(steps)
    env.reset(seed=0)
    step = env.step
    reset = env.reset
    t_step = 0.0
    episodes = 0
    t0 = time.perf_counter()
    for a in acts:
        t = time.perf_counter()
        _, _, term, trunc, _ = step(a)
        t_step += time.perf_counter() - t
        if term or trunc:
            reset()
            episodes += 1
    total = time.perf_counter() - t0
    return steps / total, steps / t_step, episodes


def bench_naive(env, steps: int) -> float:
    """The same world and episode logic with the per-ray pymunk lidar; steps/s."""
    u = env.unwrapped
    u.reset(seed=0)
    world = u.world
    angles = u.lidar_angles
    rmin, rmax = u.config["lidar_min_range"], u.config["lidar_range"]
    vm, wm = u.config["v_max"], u.config["w_max"]
    goal = np.array(u.goal)
    acts = _actions(steps)
    t0 = time.perf_counter()
    for a in acts:
        world.step(float(a[0]) * vm, float(a[1]) * wm)
        ranges = world.lidar_reference(angles, rmin, rmax)
        x, y, th = world.robot_pose
        d = goal - (x, y)
        _ = {
            "lidar": (ranges / rmax).astype(np.float32),
            "goal": np.array(
                [min(np.hypot(*d), 30.0), math.remainder(math.atan2(d[1], d[0]) - th, 2 * math.pi)],
                dtype=np.float32,
            ),
            "velocity": np.array(world.robot_velocity, dtype=np.float32),
        }
        if world.collided_obstacle or world.collided_human:
            u.reset()
            world = u.world
            goal = np.array(u.goal)
    return steps / (time.perf_counter() - t0)


def bench_parts(env, n: int = 400, repeats: int = 7) -> dict:
    """Microseconds per call of the pieces of a step (best of ``repeats`` interleaved blocks,
    so that the env and its world are timed under the same machine load)."""
    u = env.unwrapped
    # standing still for 2 * repeats * n steps: no time limit (step() after an end raises);
    # the people (seeded, deterministic) never reach the robot there
    u.reset(seed=1, options={"start": (1.17, 0.34, 0.0), "goal": (0.05, -2.88), "max_episode_seconds": 1e6})
    w = u.world
    ang = u.lidar_angles
    rmin, rmax = u.config["lidar_min_range"], u.config["lidar_range"]
    a = np.array([0.0, 0.0], np.float32)
    best = {"world.step": math.inf, "world.lidar": math.inf, "env.step (unwrapped)": math.inf,
            "env.step (gym.make)": math.inf}  # fmt: skip
    for _ in range(repeats):
        for key, f in (
            ("world.step", lambda: w.step(0.0, 0.0)),
            ("world.lidar", lambda: w.lidar(ang, rmin, rmax)),
            ("env.step (unwrapped)", lambda: u.step(a)),
            ("env.step (gym.make)", lambda: env.step(a)),
        ):
            t = time.perf_counter()
            for _ in range(n):
                f()
            best[key] = min(best[key], (time.perf_counter() - t) / n * 1e6)
    best["env's own overhead"] = best["env.step (unwrapped)"] - best["world.step"] - best["world.lidar"]
    return best


def bench_reset(env, n: int) -> tuple[float, float]:
    env.reset(seed=0)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        env.reset()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e3, max(ts) * 1e3


def bench_render(n: int) -> tuple[float, tuple]:
    env = gym.make("AStarLab-v0", render_mode="rgb_array", **KW)
    env.reset(seed=0)
    acts = _actions(n, 1)
    frame = env.render()
    t_render = 0.0
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
        t = time.perf_counter()
        frame = env.render()
        t_render += time.perf_counter() - t
    env.close()
    return n / t_render, frame.shape


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--naive-steps", type=int, default=400)
    p.add_argument("--resets", type=int, default=40)
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)

    env = gym.make("AStarLab-v0", **KW)
    env.reset(seed=0)  # compile / warm caches
    bench_env(env, 200)
    bench_naive(env, 20)

    runs = [bench_env(env, args.steps) for _ in range(args.repeats)]
    sps = statistics.median(r[0] for r in runs)
    sps_step = statistics.median(r[1] for r in runs)
    episodes = runs[0][2]
    naive = statistics.median(bench_naive(env, args.naive_steps) for _ in range(args.repeats))
    parts = bench_parts(env)
    reset_med, reset_max = bench_reset(env, args.resets)
    fps, shape = bench_render(args.frames)

    print("AStarLab-v0  scenario=lab  lidar_beams=360  num_humans=10  random actions  no rendering")
    print(f"  env step()          : {sps_step:8.0f} steps/s  ({1e6 / sps_step:.0f} us/step, via gym.make)")
    print(f"  env incl. resets    : {sps:8.0f} steps/s  ({episodes} episodes ended in {args.steps} steps)")
    print(f"  naive step          : {naive:8.0f} steps/s  (same world, segment_query_first/ray)")
    print(f"  ratio env / naive   : {sps_step / naive:8.1f}x  (incl. resets: {sps / naive:.1f}x)")
    print("  per call (us)       : " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
    print(f"  reset               : {reset_med:8.1f} ms median, {reset_max:.1f} ms max over {args.resets}")
    print(f"  rgb_array render    : {fps:8.0f} frames/s at {shape[1]}x{shape[0]}")
    goals = [
        ("step >= 5000 steps/s", sps_step >= 5000),
        ("incl. resets >= 5000 steps/s", sps >= 5000),
        ("env >= 5x naive", sps_step / naive >= 5),
        ("reset <= 30 ms", reset_med <= 30),
        ("rgb_array >= 50 fps", fps >= 50),
    ]
    print("  goals               : " + ", ".join(f"{g}: {'met' if ok else 'NOT met'}" for g, ok in goals))
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
