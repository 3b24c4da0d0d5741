"""Giving way (agents/give_way.py): the yield spot against a brute-force reference, and a planner agent
held at a pocket's mouth by a person standing inside stepping out of the mouth and back."""

from __future__ import annotations

import math
from collections import deque

import gymnasium as gym
import numpy as np
import pytest
from grid_reference import STEPS, walking_distance

from astarlab.agents import make_agent
from astarlab.agents.give_way import cut_off, yield_spot
from astarlab.envs.scenarios import HumanSpec


def _cut_off_reference(person_free: np.ndarray, pcell, rcell, block_cells: float) -> int:
    """Breadth-first search over the person's free cells (8-connected) with the robot's disc closed: the
    open cells it does not reach."""
    h, w = person_free.shape

    def open_(r, c):
        return person_free[r, c] and (r - rcell[0]) ** 2 + (c - rcell[1]) ** 2 > block_cells**2

    total = sum(open_(r, c) for r in range(h) for c in range(w))
    if not open_(*pcell):
        return total
    seen = {tuple(pcell)}
    queue = deque([tuple(pcell)])
    while queue:
        r, c = queue.popleft()
        for dr, dc in STEPS:
            n = (r + dr, c + dc)
            if 0 <= n[0] < h and 0 <= n[1] < w and n not in seen and open_(*n):
                seen.add(n)
                queue.append(n)
    return total - len(seen)


def _spot_reference(free, start, person_free, pcell, res, *, block_radius, keep_off, reach, step, window,
                    min_gain, tie):  # fmt: skip
    """The rule of yield_spot written out cell by cell: the acceptable spots and their walks."""
    walk = walking_distance(free, start) * res
    k = max(1, round(step / res))
    w = math.ceil(window / res)
    r0, c0 = max(0, pcell[0] - w), max(0, pcell[1] - w)
    win = person_free[r0 : pcell[0] + w + 1, c0 : pcell[1] + w + 1]
    p = (pcell[0] - r0, pcell[1] - c0)
    cells = block_radius / res
    here = _cut_off_reference(win, p, (start[0] - r0, start[1] - c0), cells) * res * res
    cand = {}
    for r in range(free.shape[0]):
        for c in range(free.shape[1]):
            if (walk[r, c] <= reach + 1e-9 and r % k == 0 and c % k == 0
                    and math.hypot(r - start[0], c - start[1]) * res >= keep_off):
                cand[(r, c)] = _cut_off_reference(win, p, (r - r0, c - c0), cells) * res * res
    if not cand or min(cand.values()) > here - min_gain:
        return None, walk
    best = min(cand.values())
    return {rc: walk[rc] for rc, s in cand.items() if s <= best + tie}, walk


def _random_case(rng):
    h, w = rng.integers(14, 24, size=2)
    free = np.ones((h, w), dtype=bool)
    for _ in range(rng.integers(2, 6)):
        r, c = rng.integers(0, h), rng.integers(0, w)
        free[r : r + rng.integers(1, 8), c : c + rng.integers(1, 3)] = False
        free[r : r + rng.integers(1, 3), c : c + rng.integers(1, 8)] = False
    cells = np.argwhere(free)
    start = tuple(int(v) for v in cells[rng.integers(len(cells))])
    near = cells[np.hypot(*(cells - start).T) <= 6]
    pcell = tuple(int(v) for v in near[rng.integers(len(near))])
    person_free = free & (rng.random(free.shape) < 0.97)
    person_free[pcell] = True
    return free, start, person_free, pcell


def test_cut_off_is_a_breadth_first_search():
    rng = np.random.default_rng(3)
    for _ in range(200):
        free, start, person_free, pcell = _random_case(rng)
        block = float(rng.uniform(0.5, 3.0))
        want = _cut_off_reference(person_free, pcell, start, block)
        assert cut_off(person_free, pcell, start, block) == want


def test_yield_spot_matches_the_brute_force_rule():
    """200 random grids: None exactly when the reference finds no spot that frees enough room; else a spot
    among the reference's best (within the tie) with the shortest walk."""
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(200):
        free, start, person_free, pcell = _random_case(rng)
        kw = dict(block_radius=float(rng.uniform(0.15, 0.35)), keep_off=float(rng.uniform(0.1, 0.6)),
                  reach=float(rng.uniform(0.5, 1.5)), step=float(rng.choice([0.1, 0.2])),
                  window=float(rng.uniform(0.6, 1.5)), min_gain=0.055, tie=0.105)  # fmt: skip
        got = yield_spot(free, start, person_free, pcell, 0.1, **kw)
        ok, walk = _spot_reference(free, start, person_free, pcell, 0.1, **kw)
        if ok is None:
            assert got is None
            continue
        found += 1
        assert got in ok
        assert walk[got] <= min(ok.values()) + 1e-9
    assert found >= 40  # the rule does pick spots on most of these grids


def test_no_spot_in_open_space():
    """A person facing the robot in an open room: the robot cuts nothing off wherever it stands, so giving
    way would not help."""
    free = np.ones((60, 60), dtype=bool)
    assert yield_spot(free, (30, 30), free, (30, 18), 0.05, block_radius=0.45, keep_off=0.65, reach=2.0,
                      step=0.2, window=1.2, min_gain=0.5, tie=0.1) is None  # fmt: skip


def test_spot_leaves_a_pocket_open():
    """The robot stands in the mouth of a pocket (a dead end 3 cells wide) with the person inside: the
    spot is outside the mouth, and with the robot there the person can walk out."""
    free = np.zeros((30, 30), dtype=bool)
    free[0:12, :] = True  # a corridor along the bottom
    free[12:24, 12:15] = True  # the pocket, its mouth at row 12
    start, pcell = (12, 13), (20, 13)
    spot = yield_spot(free, start, free, pcell, 0.1, block_radius=0.2, keep_off=0.3, reach=1.5, step=0.1,
                      window=3.0, min_gain=0.1, tie=0.05)  # fmt: skip
    assert spot is not None and spot[0] < 12  # out of the pocket
    assert cut_off(free, pcell, start, 2.0) > 300  # the corridor cut off from the person
    assert cut_off(free, pcell, spot, 2.0) == 0  # and open to it


def _pocket_episode(give_way: bool, seconds: float = 24.0):
    """The lab: the goal in a pocket at the end of a desk, a person standing inside it; the robot comes to
    the pocket's mouth and holds. Returns the poses, the outcome and the agent."""
    import astarlab  # noqa: F401  (registers AStarLab-v0)

    env = gym.make("AStarLab-v0", scenario="lab", num_humans=0, max_episode_seconds=seconds)
    person = [HumanSpec(np.array([[-1.74, -2.75]]), 0.0, "static", loop=False)]
    obs, info = env.reset(seed=0, options={"start": (-1.1, -1.85, math.pi), "goal": (-2.0, -2.7),
                                           "humans": person})  # fmt: skip
    agent = make_agent("improved_astar", env, give_way=give_way)
    agent.reset(obs, info)
    poses = []
    while True:
        obs, _, term, trunc, info = env.step(agent.act(obs, info))
        poses.append(info["pose"][:2])
        if term or trunc:
            env.close()
            return np.array(poses), info["outcome"], agent


@pytest.mark.parametrize("give_way", [False, True])
def test_robot_steps_out_of_the_pocket_mouth_and_back(give_way):
    poses, outcome, agent = _pocket_episode(give_way)
    assert outcome == "timeout"  # the person never leaves the goal
    hold = poses[50]  # 5 s in: held at the mouth
    off = np.hypot(*(poses - hold).T)
    if not give_way:
        assert agent.give_ways == 0 and off[50:].max() < 0.1
        return
    assert agent.give_ways >= 1
    assert off[50:].max() > 0.65  # it left the mouth after holding there
    away = 50 + int(np.argmax(off[50:] > 0.65))
    assert off[away:].min() < 0.3  # and came back to it
