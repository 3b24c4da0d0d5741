"""Names shared by the whole harness: agents, scenarios, suites, outcomes, the per-episode columns,
:class:`EvaluationError` and two value helpers."""

from __future__ import annotations

import contextlib
import math
import signal
import threading

import numpy as np

DEFAULT_AGENTS = ("improved_astar", "astar", "theta_star", "apf", "ppo")
SCENARIOS = ("lab", "random", "crossing", "circle_crossing", "square_crossing")
SUITES = ("quick", "paper", "crowd", "crowdnav")
OUTCOMES = ("success", "collision_obstacle", "collision_human", "timeout")

EPISODE_COLUMNS = (
    "agent", "episode", "seed", "scenario", "outcome", "success", "steps", "sim_time_s", "time_to_goal_s",
    "path_length_m", "turns", "turning_deg", "min_obstacle_dist_m", "min_person_dist_m",
    "time_near_person_s", "optimal_length_m", "spl", "replans", "planning_time_s", "act_time_s",
    "step_wall_ms", "episode_wall_s", "start_x", "start_y", "start_theta", "goal_x", "goal_y", "humans",
    "error", "min_ttc_s", "intrusions", "intrusion_time_s", "discomfort_steps", "discomfort_freq",
    "path_irregularity", "jerk",
)  # fmt: skip
#: The social metrics of every episode (:mod:`~astarlab.evaluation.metrics`), the last columns of
#: :data:`EPISODE_COLUMNS` (added by issue 16; the columns before them are unchanged).
SOCIAL_COLUMNS = ("min_ttc_s", "intrusions", "intrusion_time_s", "discomfort_steps", "discomfort_freq",
                  "path_irregularity", "jerk")  # fmt: skip
TIMING_COLUMNS = ("planning_time_s", "act_time_s", "step_wall_ms", "episode_wall_s")


class EvaluationError(ValueError):
    """Bad input to the harness (unknown agent or scenario, unreadable map, bad count, unwritable output)."""


def nan_float(v) -> float:
    """``v`` as a float, ``None`` as NaN."""
    return math.nan if v is None else float(v)


def finite_or_none(v):
    """``v`` with NaN and inf as ``None`` and numpy scalars as Python ones (for CSV and JSON)."""
    if isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
        return None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v



class Interrupted(BaseException):
    """The run was stopped by a signal (SIGTERM; SIGINT arrives as ``KeyboardInterrupt``); ``code`` is
    the exit status the command line returns (128 + the signal number)."""

    def __init__(self, code: int, name: str):
        super().__init__(name)
        self.code = code
        self.name = name


#: The signals :func:`signals_deferred` holds back (the two that stop a run).
DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM back for the ``with`` body and deliver them (to the handlers that were in
    place) as it ends, so a few statements that must happen together -- an episode stored in memory *and*
    appended to the journal -- are never split by an interrupt. In a thread other than the main one (no
    Python signal handler runs there) the body simply runs.

    Python runs every signal handler in the main thread, so the handlers are swapped for one that only
    notes the signal (blocking the signal in the kernel would not do: another thread would take it).
    Each old handler is noted before its swap and every one is put back even if an interrupt arrives
    while that is being done."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous: dict = {}

    def note(signum, frame):
        pending.append(signum)

    try:
        for sig in DEFERRED_SIGNALS:
            previous[sig] = signal.getsignal(sig)
            signal.signal(sig, note)
    except BaseException:
        _restore_handlers(list(previous.items()))
        raise
    try:
        yield
    finally:
        _restore_handlers(list(previous.items()))
        for sig in dict.fromkeys(pending):
            signal.raise_signal(sig)


def _restore_handlers(items: list) -> None:
    """Put each ``(signal, handler)`` back; the later ones too if putting back an earlier one lets an
    interrupt through (``None``, a handler not set from Python, becomes the default)."""
    if not items:
        return
    (sig, handler), rest = items[0], items[1:]
    try:
        signal.signal(sig, signal.SIG_DFL if handler is None else handler)
    finally:
        _restore_handlers(rest)


class OutputError(RuntimeError):
    """The results of a finished run could not be written (the journal ``episodes.jsonl`` is kept)."""
