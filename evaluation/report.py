"""Result files (``episodes.csv``/``.json``, ``summary.md``/``.json``) and plots (``trajectories.png``,
``metrics.png``). Matplotlib is imported only when a figure is drawn."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .common import EPISODE_COLUMNS, OUTCOMES, finite_or_none, nan_float
from .stats import SUMMARY_HEADERS
from .table import Table


# ============================================================================================== writing
def jsonable(v):
    """``v`` with every container, array and number made JSON-safe (NaN and inf as ``None``)."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    return finite_or_none(v)


def write_episodes(out: Path, rows: Sequence[dict]) -> None:
    """Write the per-episode rows to ``episodes.csv`` and ``episodes.json`` in ``out``."""
    out = Path(out)
    with open(out / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(EPISODE_COLUMNS), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            cells = {k: finite_or_none(r.get(k)) for k in EPISODE_COLUMNS}
            w.writerow({k: "" if v is None else v for k, v in cells.items()})
    data = [jsonable({k: r.get(k) for k in EPISODE_COLUMNS}) for r in rows]
    (out / "episodes.json").write_text(json.dumps(data, indent=1))


def error_lines(rows: Sequence[dict]) -> list[str]:
    """One line per distinct error message (its first line): count, agents and episodes."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if r.get("outcome") == "error":
            msg = (str(r.get("error") or "unknown error").strip().splitlines() or ["unknown error"])[0]
            groups.setdefault(msg, []).append(r)
    lines = []
    for msg, rs in groups.items():
        where = ", ".join(f"{r['agent']} #{r['episode']}" for r in rs[:6]) + (", ..." if len(rs) > 6 else "")
        lines.append(f"{len(rs)} x {msg} ({where})")
    return lines


def errors_markdown(rows: Sequence[dict]) -> str:
    """The ``## Errors`` section of ``summary.md`` (empty when no episode errored)."""
    lines = error_lines(rows)
    if not lines:
        return ""
    return "\n## Errors\n\n" + "".join(f"- {line}\n" for line in lines)


def write_results(out: Path, rows: Sequence[dict], table: Table, meta: dict | None = None) -> None:
    """Write ``episodes.csv``, ``episodes.json``, ``summary.md`` and ``summary.json`` into ``out``."""
    out = Path(out)
    write_episodes(out, rows)
    head = ""
    if meta:
        head = (
            "# AStarLab evaluation\n\n"
            + "".join(f"- {k}: {v}\n" for k, v in meta.items() if v is not None)
            + "\n"
        )
    counts = "Outcome counts: " + "; ".join(
        f"{a}: " + ", ".join(f"{oc} {sum(r['outcome'] == oc for r in rows if r['agent'] == a)}"
                             for oc in (*OUTCOMES, "error"))
        for a in dict.fromkeys(r["agent"] for r in rows)
    )  # fmt: skip
    body = table.to_markdown() + "\n\n" + counts + "\n" + errors_markdown(rows)
    (out / "summary.md").write_text(head + body)
    summary = {"meta": jsonable(meta or {}), "rows": jsonable(table.rows)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))


# ================================================================================================ plots
_OUTCOME_COLOURS = {"success": "tab:green", "collision_obstacle": "tab:red", "collision_human": "tab:purple",
                    "timeout": "tab:orange", "error": "black"}  # fmt: skip


class Figures:
    """Matplotlib's object-oriented API only (``Figure`` + Agg canvas): no pyplot state and no
    backend switch, so plotting from a notebook leaves its inline backend alone."""

    @staticmethod
    def subplots(nrows=1, ncols=1, figsize=None, squeeze=True):
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, squeeze=squeeze)

    @staticmethod
    def Line2D(*args, **kwargs):  # noqa: N802 -- mirrors matplotlib's name
        from matplotlib.lines import Line2D

        return Line2D(*args, **kwargs)

    @staticmethod
    def colours(name: str, values):
        import matplotlib

        return matplotlib.colormaps[name](values)

    @staticmethod
    def close(fig) -> None:
        fig.clear()


def draw_map(ax, grid) -> None:
    """The occupancy grid ``grid`` (None: nothing) in grey on ``ax``."""
    if grid is None:
        return
    ax.imshow(grid.occupied, origin="lower", extent=grid.extent, cmap="Greys", vmin=0, vmax=1.4,
              interpolation="nearest")  # fmt: skip
    ax.set_xlim(grid.extent[0], grid.extent[1])
    ax.set_ylim(grid.extent[2], grid.extent[3])


def plot_trajectories(path, rows, trajs, grid, agents) -> None:
    """The map and every driven path (colour = outcome), starts (o) and goals (*).

    ``grid`` is one map (one panel per agent) or ``{episode: map}`` when each episode has its own
    map (the ``random`` scenario): then one panel per agent and shown episode.
    """
    plt = Figures
    if isinstance(grid, dict):
        eps = sorted(grid)
        panels = [(a, [e], grid[e], f"{a} · episode {e}") for a in agents for e in eps]
        cols = max(1, len(eps))
    else:
        panels = [(a, None, grid, a) for a in agents]
        cols = min(len(panels), 5)
    nrows = int(math.ceil(len(panels) / cols))
    g0 = next((p[2] for p in panels if p[2] is not None), None)
    aspect = 1.0 if g0 is None else g0.height * g0.resolution / (g0.width * g0.resolution)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.2 * aspect * nrows + 0.6), squeeze=False)
    for ax, (a, only, g, title) in zip(axes.flat, panels):
        draw_map(ax, g)
        for r in (r for r in rows if r["agent"] == a and (only is None or r["episode"] in only)):
            t = trajs.get((a, r["episode"]))
            if t is None or len(t["x"]) == 0:
                continue
            ax.plot(t["x"], t["y"], "-", lw=0.8, color=_OUTCOME_COLOURS.get(r["outcome"], "grey"), alpha=0.8)
            ax.plot(t["x"][0], t["y"][0], "o", ms=3, color="tab:blue")
            if r.get("goal_x") is not None:
                ax.plot(r["goal_x"], r["goal_y"], "*", ms=6, color="gold", mec="k", mew=0.3)
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    handles = [plt.Line2D([], [], color=c, label=k) for k, c in _OUTCOME_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_metrics(path, table: Table) -> None:
    """Bar charts (with 95 % intervals) of the main summary metrics."""
    plt = Figures
    keys = ["success", "collision_obstacle", "collision_human", "spl", "time_to_goal_s", "path_length_m",
            "turns", "min_person_dist_m", "time_near_person_s"]  # fmt: skip
    fig, axes = plt.subplots(3, 3, figsize=(12, 8.5))
    labels = [r["agent"] for r in table.rows]
    x = np.arange(len(labels))
    for ax, k in zip(axes.flat, keys):
        m = np.array([nan_float(r.get(k)) for r in table.rows])
        lo = np.array([nan_float(r.get(k + "_lo")) for r in table.rows])
        hi = np.array([nan_float(r.get(k + "_hi")) for r in table.rows])
        err = np.vstack([np.where(np.isfinite(lo), m - lo, 0), np.where(np.isfinite(hi), hi - m, 0)])
        ax.bar(x, np.nan_to_num(m), yerr=np.clip(np.nan_to_num(err), 0, None), capsize=3, color="tab:blue",
               alpha=0.8)  # fmt: skip
        ax.set_title(SUMMARY_HEADERS.get(k, k), fontsize=9)
        ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


