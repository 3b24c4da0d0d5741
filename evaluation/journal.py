"""The run journal ``<out>/episodes.jsonl``: every finished episode is appended (row and trajectory) the
moment it ends, flushed and fsync'd, so nothing finished is lost when a run is interrupted, a worker
dies or the final write fails; ``--resume`` (:func:`read_journal`) reads it back.

Format: JSON lines. The first line is ``{"meta": {...}}`` (agents, scenario, seed, episodes, humans,
config, suite); every further line is ``{"order": i, "row": {...}, "traj": {...}}`` with ``order`` the
episode's place in the run (:class:`~astarlab.evaluation.runner.Task`), ``row`` its
:data:`~astarlab.evaluation.common.EPISODE_COLUMNS` and ``traj`` each trajectory array as
``{"shape": [...], "data": [...]}``. Floats are written with Python's shortest round-trip repr (NaN and
inf as ``NaN`` / ``Infinity``), so a resumed run reproduces the rows bit for bit. A last line cut off
mid-write (a killed run) is ignored and dropped on resume.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .common import EvaluationError

JOURNAL_NAME = "episodes.jsonl"
#: The meta keys a resumed run must share with the journal.
RESUME_KEYS = ("agents", "scenario", "seed", "episodes", "humans", "config")


def plain(v):
    """``v`` as plain JSON types, keeping NaN and inf (numpy scalars and arrays as Python ones)."""
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return plain(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    return v


def _pack(traj: dict) -> dict:
    return {k: {"shape": list(np.shape(a)), "data": np.asarray(a, dtype=float).ravel().tolist()}
            for k, a in traj.items()}  # fmt: skip


def _unpack(traj: dict) -> dict:
    return {k: np.asarray(v["data"], dtype=float).reshape(v["shape"]) for k, v in traj.items()}


class Journal:
    """An open ``episodes.jsonl`` to append finished episodes to (see the module doc)."""

    def __init__(self, path: Path, meta: dict, fresh: bool):
        self.path = Path(path)
        if fresh:
            self._f = open(self.path, "w", encoding="utf-8")
            self._write({"meta": plain(meta)})
        else:
            self._f = open(self.path, "a", encoding="utf-8")

    def _write(self, obj: dict) -> None:
        self._f.write(json.dumps(obj) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def append(self, order: int, row: dict, traj: dict) -> None:
        """Append one finished episode (flushed and fsync'd before returning)."""
        self._write({"order": int(order), "row": plain(row), "traj": _pack(traj)})

    def close(self) -> None:
        if not self._f.closed:
            self._f.close()


def _lines(path: Path) -> tuple[list[dict], int]:
    """The parsed lines and the byte length of the complete ones (a torn last line is left out)."""
    objs, good = [], 0
    with open(path, "rb") as f:
        for raw in f:
            try:
                objs.append(json.loads(raw))
            except ValueError:
                break  # a line cut off mid-write: the run was killed while appending it
            if not raw.endswith(b"\n"):
                objs.pop()
                break
            good += len(raw)
    return objs, good


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def read_journal(path: Path, meta: dict, keys: tuple[str, ...] = RESUME_KEYS) -> dict[int, tuple[dict, dict]]:
    """The finished episodes of the journal at ``path`` as ``{order: (row, traj)}``; the journal is
    truncated after its last complete line. Raises :class:`EvaluationError` naming the first meta key
    of ``keys`` (default :data:`RESUME_KEYS`; the paper suite passes its own) that differs from
    ``meta`` (a resume must repeat the run it continues)."""
    path = Path(path)
    try:
        objs, good = _lines(path)
    except OSError as exc:
        raise EvaluationError(f"--resume: cannot read {path} ({exc.strerror or exc})") from None
    if not objs or "meta" not in objs[0]:
        raise EvaluationError(f"--resume: {path} does not start with the run's meta line")
    old, new = objs[0]["meta"], plain(meta)
    for key in keys:
        if not _same(old.get(key), new.get(key)):
            raise EvaluationError(
                f"--resume: {key} differs from the journal {path} (journal {old.get(key)!r}, "
                f"this run {new.get(key)!r}); rerun with the same arguments or without --resume"
            )
    with open(path, "r+b") as f:
        f.truncate(good)
    done = {}
    for obj in objs[1:]:
        done[int(obj["order"])] = (obj["row"], _unpack(obj["traj"]))
    return done
