"""Result files (``episodes.csv``/``.json``, ``summary.md``/``.json``) and plots (``trajectories.png``,
``metrics.png``). Matplotlib is imported only when a figure is drawn.

``summary.md`` holds the per-agent summary, then the social metrics (:func:`social_summary`: mean and
95 % bootstrap interval of each :data:`~astarlab.evaluation.common.SOCIAL_COLUMNS` column) and, for the
CrowdNav scenarios, a ``## CrowdNav`` section in CrowdNav's terms (:func:`crowdnav_summary`);
``summary.json`` has them under ``"social"`` and ``"crowdnav"``."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .common import EPISODE_COLUMNS, OUTCOMES, finite_or_none, nan_float
from .stats import SUMMARY_HEADERS, bootstrap_ci, wilson_ci
from .table import Table

#: The social columns of the summary (:func:`social_summary`) and their headers.
SOCIAL_HEADERS = {
    "agent": "agent",
    "min_ttc_s": "min TTC [s]",
    "intrusions": "intrusions",
    "intrusion_time_s": "intrusion [s]",
    "discomfort_freq": "discomfort",
    "path_irregularity": "path irreg. [rad/m]",
    "jerk": "jerk [m/s³]",
}
SOCIAL_FORMATS = {"min_ttc_s": ".2f", "intrusions": ".2f", "intrusion_time_s": ".1f",
                  "discomfort_freq": ".3f", "path_irregularity": ".3f", "jerk": ".2f"}  # fmt: skip
#: The scenarios whose summary also gets the ``## CrowdNav`` section.
CROWDNAV_SCENARIOS = ("circle_crossing", "square_crossing")
CROWDNAV_HEADERS = {
    "agent": "agent",
    "episodes": "n",
    "success": "success",
    "collision": "collision",
    "timeout": "timeout",
    "nav_time_s": "nav. time [s]",
    "discomfort": "discomfort freq.",
}
CROWDNAV_FORMATS = {"success": ".2f", "collision": ".2f", "timeout": ".2f", "nav_time_s": ".2f",
                    "discomfort": ".3f"}  # fmt: skip


def _agents(rows, agents):
    return list(agents) if agents is not None else list(dict.fromkeys(r["agent"] for r in rows))


def social_summary(rows: Sequence[dict], agents: Sequence[str] | None = None) -> Table:
    """Per agent, the mean and 95 % bootstrap interval of each social metric over its episodes that did
    not error. ``min_ttc_s`` averages the episodes with a finite minimum (an episode never on a
    collision course has ``inf``, dropped like every non-finite value); ``min_ttc_n`` counts them."""
    out = []
    for a in _agents(rows, agents):
        ok = [r for r in rows if r["agent"] == a and r["outcome"] != "error"]
        row = {"agent": a}
        for key in SOCIAL_FORMATS:
            vals = [nan_float(r.get(key)) for r in ok]
            row[key], row[key + "_lo"], row[key + "_hi"] = bootstrap_ci(vals)
        row["min_ttc_n"] = sum(math.isfinite(nan_float(r.get("min_ttc_s"))) for r in ok)
        out.append(row)
    return Table(out, list(SOCIAL_HEADERS), SOCIAL_HEADERS, title="social metrics (mean [95 % CI])",
                 formats=SOCIAL_FORMATS)  # fmt: skip


def crowdnav_summary(rows: Sequence[dict], agents: Sequence[str] | None = None) -> Table:
    """Per agent, CrowdNav's test report (its ``explorer.run_k_episodes``): success, collision (with a
    person or a wall) and timeout rates with Wilson intervals, the mean navigation time over the
    successes (bootstrap interval) and the discomfort frequency -- the run's too-close steps over its
    steps, both summed over the episodes (:func:`~astarlab.evaluation.metrics.discomfort_steps`)."""
    out = []
    for a in _agents(rows, agents):
        eps = [r for r in rows if r["agent"] == a]
        n = len(eps)
        row = {"agent": a, "episodes": n}
        counts = {"success": ("success",), "collision": ("collision_human", "collision_obstacle"),
                  "timeout": ("timeout",)}  # fmt: skip
        for key, outcomes in counts.items():
            p, lo, hi = wilson_ci(sum(r["outcome"] in outcomes for r in eps), n)
            row[key], row[key + "_lo"], row[key + "_hi"] = p, lo, hi
        succ = [nan_float(r.get("time_to_goal_s")) for r in eps if r["outcome"] == "success"]
        row["nav_time_s"], row["nav_time_s_lo"], row["nav_time_s_hi"] = bootstrap_ci(succ)
        ok = [r for r in eps if r["outcome"] != "error"]
        steps = sum(int(r.get("steps") or 0) for r in ok)
        close = sum(int(r.get("discomfort_steps") or 0) for r in ok)
        row["discomfort"] = close / steps if steps else math.nan
        out.append(row)
    return Table(out, list(CROWDNAV_HEADERS), CROWDNAV_HEADERS, formats=CROWDNAV_FORMATS,
                 title="CrowdNav's terms: rates [95 % Wilson], navigation time over successes, discomfort "
                       "frequency = too-close steps / steps")  # fmt: skip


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
    agents = [r["agent"] for r in table.rows]
    social = social_summary(rows, agents)
    body = table.to_markdown() + "\n\n" + counts + "\n" + _social_markdown(social)
    summary = {"meta": jsonable(meta or {}), "rows": jsonable(table.rows), "social": jsonable(social.rows)}
    if (meta or {}).get("scenario") in CROWDNAV_SCENARIOS:
        crowdnav = crowdnav_summary(rows, agents)
        body += _crowdnav_markdown(crowdnav, meta)
        summary["crowdnav"] = jsonable(crowdnav.rows)
    body += errors_markdown(rows)
    (out / "summary.md").write_text(head + body)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))


def _social_markdown(social: Table) -> str:
    return (
        "\n## Social metrics\n\nMinimum time to collision (constant velocities; mean over the episodes with "
        "one), personal-space intrusions (entries and person-seconds within 0.45 m), discomfort "
        "frequency (share of steps within 0.2 m), path irregularity and jerk; definitions in "
        "`astarlab.evaluation.metrics`.\n\n" + social.to_markdown() + "\n"
    )


def _crowdnav_markdown(crowdnav: Table, meta: dict) -> str:
    cfg = meta.get("config") or {}
    robot = ", ".join(f"{k} {cfg[k]}" for k in ("v_max", "robot_radius", "goal_tolerance") if k in cfg)
    return (
        f"\n## CrowdNav\n\n{crowdnav.title} ({meta.get('scenario')}"
        + (f"; robot: {robot}" if robot else "") + ").\n\n" + crowdnav.to_markdown() + "\n"
    )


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
    """Bar charts (with 95 % intervals) of the main summary metrics and, in the last two rows, of the
    social metrics of the table's episodes (:func:`social_summary`)."""
    plt = Figures
    keys = ["success", "collision_obstacle", "collision_human", "spl", "time_to_goal_s", "path_length_m",
            "turns", "min_person_dist_m", "time_near_person_s"]  # fmt: skip
    social = social_summary(table.episodes, [r["agent"] for r in table.rows]).rows if table.episodes else []
    fig, axes = plt.subplots(5, 3, figsize=(12, 14))
    labels = [r["agent"] for r in table.rows]
    x = np.arange(len(labels))
    panels = [(k, table.rows, SUMMARY_HEADERS.get(k, k)) for k in keys]
    panels += [(k, social, SOCIAL_HEADERS[k]) for k in SOCIAL_FORMATS] if social else []
    for ax, (k, src, title) in zip(axes.flat, panels):
        m = np.array([nan_float(r.get(k)) for r in src])
        lo = np.array([nan_float(r.get(k + "_lo")) for r in src])
        hi = np.array([nan_float(r.get(k + "_hi")) for r in src])
        err = np.vstack([np.where(np.isfinite(lo), m - lo, 0), np.where(np.isfinite(hi), hi - m, 0)])
        ax.bar(x, np.nan_to_num(m), yerr=np.clip(np.nan_to_num(err), 0, None), capsize=3, color="tab:blue",
               alpha=0.8)  # fmt: skip
        ax.set_title(title, fontsize=9)
        ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


