"""The harness's small table (rows of dicts, markdown output; no pandas)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


class Table:
    """A small table: ``rows`` (list of dicts) and ``columns`` (keys, in order), no pandas.

    A column ``k`` whose rows also have ``k_lo`` and ``k_hi`` prints as ``mean [lo, hi]``.
    ``headers`` optionally maps keys to display names. ``episodes`` (summaries only) holds the
    per-episode rows, ``out`` the folder the run wrote.
    """

    def __init__(self, rows, columns=None, headers=None, title=None, episodes=None, out=None, formats=None):
        self.rows: list[dict] = [dict(r) for r in rows]
        self.formats: dict[str, str] = dict(formats or {})  # key -> format spec of its numbers, e.g. ".3f"
        if columns is None:
            columns = []
            for r in self.rows:
                columns.extend(k for k in r if k not in columns and not k.endswith(("_lo", "_hi")))
        self.columns: list[str] = list(columns)
        self.headers: dict[str, str] = dict(headers or {})
        self.title = title
        self.episodes: list[dict] = list(episodes or [])
        self.out: Path | None = None if out is None else Path(out)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, key):
        if isinstance(key, str):
            return [r.get(key) for r in self.rows]
        return self.rows[key]

    def row(self, **match) -> dict:
        """The first row whose items equal ``match`` (KeyError if none)."""
        for r in self.rows:
            if all(r.get(k) == v for k, v in match.items()):
                return r
        raise KeyError(f"no row with {match}")

    @staticmethod
    def _fmt(v) -> str:
        if v is None:
            return ""
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if math.isnan(v):
                return "–"
            if math.isinf(v):
                return "inf"
            if v != 0 and (abs(v) >= 1e4 or abs(v) < 1e-3):
                return f"{v:.3g}"
            return f"{v:.3f}" if abs(v) < 10 else f"{v:.2f}" if abs(v) < 100 else f"{v:.1f}"
        return str(v)

    def cell(self, row: dict, key: str) -> str:
        spec = self.formats.get(key)

        def fmt(x):
            if spec and isinstance(x, (float, np.floating)) and math.isfinite(float(x)):
                return format(float(x) + 0.0, spec)
            return self._fmt(x)

        v = row.get(key)
        lo, hi = row.get(key + "_lo"), row.get(key + "_hi")
        s = fmt(v)
        if lo is not None and hi is not None and isinstance(v, (int, float, np.number)):
            if not (isinstance(lo, float) and math.isnan(lo)):
                s += f" [{fmt(lo)}, {fmt(hi)}]"
        return s

    def to_markdown(self) -> str:
        heads = [self.headers.get(c, c) for c in self.columns]
        lines = ["| " + " | ".join(heads) + " |", "|" + "|".join("---" for _ in heads) + "|"]
        for r in self.rows:
            lines.append("| " + " | ".join(self.cell(r, c).replace("|", "\\|") for c in self.columns) + " |")
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        return (f"**{self.title}**\n\n" if self.title else "") + self.to_markdown()

    def __repr__(self) -> str:
        return self.to_markdown()

    __str__ = __repr__

