"""The paper suite (:func:`suite_paper`): every run of Tables 2 and 3 and the dynamic person, the
figures, the goals table and ``TABLES.md``."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from astarlab.agents.registry import agent_defaults
from astarlab.envs.scenarios import STANDING_ROUTES, TABLE2_PAIRS, standing_person

from .common import EvaluationError, Interrupted, OutputError, nan_float
from .episodes import env_human_radius, env_robot_radius, episode_seed, make_env, parse_agent, scenario_config
from .journal import JOURNAL_NAME
from .output import Staging
from .paper import (
    PAPER_DEFINITIONS,
    PAPER_EPISODE_SECONDS,
    SAFETY_MARGINS,
    TRACKER_NAMES,
    TRACKERS,
    lab_grid,
    paper_dynamic,
    paper_erosion_kernels,
    paper_margin_sweep,
    paper_optimum_ratios,
    paper_table1,
    paper_table2,
    paper_table3,
    pct,
    reduction,
    run_label,
)
from .ray_backend import check_backend
from .report import Figures, draw_map, errors_markdown, write_episodes
from .runner import Task, check_out, execute, open_journal, record_finished, validate_inputs
from .table import Table


# ================================================================================================ runs
def _agent_default(name: str, key: str, fallback):
    try:
        return agent_defaults(name).get(key, fallback)
    except Exception:  # noqa: BLE001
        return fallback


def _start_pose(start, goal) -> tuple[float, float, float]:
    return (float(start[0]), float(start[1]), math.atan2(goal[1] - start[1], goal[0] - start[0]))


def _paper_tasks(seed: int, pairs, routes, variants, margins, default_margin: float,
                 person_reacts: bool = True) -> list[Task]:  # fmt: skip
    tasks: list[Task] = []

    def add(label, scenario, ep, s, config, opts):
        tasks.append(Task(len(tasks), parse_agent(label), scenario, ep, s, None, config, opts))

    long_run = {"max_episode_seconds": PAPER_EPISODE_SECONDS}
    for p in pairs:  # Table 2: the lab, no people
        start, goal = TABLE2_PAIRS[p]
        opts = {"start": _start_pose(start, goal), "goal": tuple(map(float, goal)), "humans": []}
        for tracker in TRACKERS:
            for name in ("astar", "improved_astar"):
                lab_cfg = {**long_run, "num_humans": 0}
                add(run_label(name, tracker), "lab", p, episode_seed(seed, p), lab_cfg, opts)
    for r in routes:  # Table 3: a person standing on the route
        start, goal, humans = standing_person(r)
        opts = {"start": start, "goal": goal, "humans": humans}
        add("apf", "crossing", 100 + r, episode_seed(seed, 2000 + r), long_run, opts)
        for tracker in TRACKERS:
            for m in margins:
                add(run_label("improved_astar", tracker, m, default_margin), "crossing", 100 + r,
                    episode_seed(seed, 2000 + r), long_run, opts)  # fmt: skip
    for v in variants:  # the dynamic person: the crossing variants
        cfg = {"crossing_variant": v, "humans_react_to_robot": bool(person_reacts)}
        for label in ("apf", *(run_label("improved_astar", t) for t in TRACKERS)):
            add(label, "crossing", v, episode_seed(seed, 1000 + v), cfg, None)
    return tasks


# ============================================================================================= figures
def _plot_table1(path, t1info) -> None:
    plt = Figures
    grid = t1info["grid"]
    fig, ax = plt.subplots(figsize=(5.5, 7.5))
    draw_map(ax, grid.inflate(t1info["robot_radius"]))
    draw_map(ax, grid)
    paths = {k: v for k, v in t1info["paths"].items()}
    colours = plt.colours("viridis", np.linspace(0, 0.9, len(paths)))
    for (name, pts), col in zip(paths.items(), colours):
        style = dict(color="tab:red", lw=1.0) if name.startswith("traditional") else dict(color=col, lw=1.6)
        ax.plot(pts[:, 0], pts[:, 1], "-", label=name, **style)
        if not name.startswith("traditional"):
            ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color=style["color"])
    ax.plot(*t1info["start"], "o", color="tab:blue", ms=7, label="start")
    ax.plot(*t1info["goal"], "*", color="gold", mec="k", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Figure 7/8 analogue: A* path and loop-optimization layers", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


_RUN_COLOURS = ("tab:red", "tab:green", "tab:orange", "tab:blue", "tab:purple", "tab:brown")


def _plot_runs(path, results, grid, keys, panels, title, people=False) -> None:
    plt = Figures
    n = len(panels)
    cols = min(n, 5)
    nrows = int(math.ceil(n / cols))
    aspect = 1.0 if grid is None else grid.height / grid.width
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.2 * aspect * nrows + 0.8), squeeze=False)
    idx = {(r["scenario"], r["agent"], r["episode"]): (r, t) for r, t in results}
    for ax, (scenario, ep, label) in zip(axes.flat, panels):
        draw_map(ax, grid)
        for agent, colour in zip(keys, _RUN_COLOURS):
            hit = idx.get((scenario, agent, ep))
            if hit is None or not len(hit[1]["x"]):
                continue
            r, t = hit
            ax.plot(t["x"], t["y"], "-", lw=1.2, color=colour, label=f"{agent} ({r['outcome']})")
            ax.plot(t["x"][0], t["y"][0], "o", ms=4, color="k")
            ax.plot(r["goal_x"], r["goal_y"], "*", ms=9, color="gold", mec="k", mew=0.4)
            if people and t["humans"].shape[1]:
                for j in range(t["humans"].shape[1]):
                    hx, hy = t["humans"][:, j, 0], t["humans"][:, j, 1]
                    ax.plot(hx, hy, ":", lw=1.0, color="tab:purple")
                    ax.plot(hx[0], hy[0], "o", ms=6, mfc="none", color="tab:purple")
        ax.set_title(label, fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=5, loc="lower left")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# =============================================================================================== goals
def _goal(text: str, measured: str, ok: bool | None) -> dict:
    return {"goal": text, "measured": measured, "met": "–" if ok is None else ("yes" if ok else "**no**")}


def _t3_goals(t3: Table, sweep_info: dict, who: str) -> list[dict]:
    m3 = t3.rows[-1]
    byp = reduction(m3["bypass_apf"], m3["bypass_improved"])
    tim = reduction(m3["time_apf"], m3["time_improved"])
    succ = [o.split(" / ") for o in (r["outcomes"] for r in t3.rows[:-1])]
    n_apf, n_imp, n = sum(a == "success" for a, _ in succ), sum(b == "success" for _, b in succ), len(succ)
    goals = [
        _goal(f"Table 3 standing person, {who}: mean bypass >= 30 % shorter than APF", pct(byp), byp >= 30),
        _goal(f"Table 3 standing person, {who}: mean avoidance time >= 40 % shorter than APF", pct(tim),
              tim >= 40),
        _goal(f"Table 3 standing person, {who}: {n}/{n} successes each",
              f"APF {n_apf}/{n}, improved {n_imp}/{n}", n_apf == n and n_imp == n),
    ]  # fmt: skip
    match = sweep_info["match"]
    text = f"Table 3 standing person, {who}: a margin with clearance >= APF's keeps >= 25 % shorter bypass"
    if match is None:
        goals.append(_goal(text, "no swept margin reaches APF's clearance", False))
    else:
        measured = f"margin {match['margin']:.2f} m: bypass {match['bypass_red']}, time {match['time_red']}"
        goals.append(_goal(text, measured, nan_float(match["bypass_red_v"]) >= 25))
    return goals


def paper_goals(t1_ratios: Table, t2: Table, t3s: dict, wall_s: float | None, complete: bool = True) -> Table:
    """The issue's goals for the paper suite, each with what this run measured and whether it holds.

    ``t2`` is the stop-and-turn Table 2; ``t3s`` maps each tracker to its ``(Table 3, sweep info)``.
    """
    goals = []
    pairs, mean = t2.rows[:-1], t2.rows[-1]
    fewer = [r["turns_improved"] < r["turns_astar"] for r in pairs]
    never_longer = [r["length_improved"] <= r["length_astar"] + 1e-9 for r in pairs]
    turn_red = reduction(mean["turns_astar"], mean["turns_improved"])
    time_red = reduction(mean["time_astar"], mean["time_improved"])
    goals.append(_goal("Table 2 stop-and-turn: improved has fewer turns than A* on every pair",
                       f"{sum(fewer)}/{len(fewer)} pairs", all(fewer)))  # fmt: skip
    goals.append(_goal("Table 2 stop-and-turn: mean turn reduction >= 50 %", pct(turn_red), turn_red >= 50))
    goals.append(_goal("Table 2 stop-and-turn: mean time reduction >= 15 %", pct(time_red), time_red >= 15))
    goals.append(_goal("Table 2 stop-and-turn: improved never drives longer than A*",
                       f"{sum(never_longer)}/{len(never_longer)} pairs", all(never_longer)))  # fmt: skip
    for tracker, (t3, sweep_info) in t3s.items():
        goals += _t3_goals(t3, sweep_info, TRACKER_NAMES[tracker])
    worst = max(r["improved"] for r in t1_ratios.rows)
    goals.append(_goal("Table 1: improved ÷ any-angle optimum <= 1.02 on every Table 2 pair",
                       f"max {worst:.4f}", worst <= 1.02))  # fmt: skip
    goals.append(_goal("any-angle optimum exact on >= 1,000 random small grids against brute force",
                       "checked by tests/test_anyangle.py (make test), not by this run", None))  # fmt: skip
    if wall_s is not None:
        ok = wall_s <= 120 if complete else None
        goals.append(_goal("make paper <= 2 min", f"{wall_s:.0f} s (this run)", ok))
    headers = {"goal": "goal", "measured": "measured", "met": "met"}
    table = Table(goals, list(headers), headers, title="goals")
    if not complete:
        for g in table.rows:
            g["met"] = "– (reduced run)"
    return table


# ============================================================================================ TABLES.md
def _md_intro(p: dict) -> list[str]:
    return [
        "# Reproducing the paper's Tables 1-3",
        "",
        f"Produced by `astarlab-evaluate --suite paper{' --paper-quick' if p['quick'] else ''} "
        f"--seed {p['seed']}` in {p['wall_s']:.0f} s. Per-run rows: `episodes.csv` / `episodes.json`.",
        "",
        "The \"paper\" columns are the paper's published numbers (`paper_published.json`, transcribed",
        "with its provenance). Our lab is a generated 10 m x 7 m room, not the paper's laboratory, so",
        "absolute values cannot match; the protocol (pairs, routes, person, metrics) was fixed before any",
        "run and is not tuned toward the published numbers.",
        "",
        "## Goals",
        "",
        p["goals"].to_markdown(),
        "",
        PAPER_DEFINITIONS,
    ]


def _md_table1(p: dict) -> list[str]:
    t1info = p["t1info"]
    lo, hi = t1info["inflection_range"]
    astar_infl = p["table1"].rows[0]["inflection_points"]
    return [
        f"## Table 1 -- loop iterative optimization, lab map, {t1info['start']} -> {t1info['goal']}",
        "",
        f"Planned on the lab map inflated by the robot radius ({t1info['robot_radius']} m). The paper's",
        "three published columns (traditional A*, improved after 1 and 2 iterations) stand beside the",
        "rows of the same name. Figure: `fig7_8_table1_layers.png`.",
        "",
        p["table1"].to_markdown(),
        "",
        f"The any-angle optimum of this pair is {t1info['optimum_m']:.3f} m. **Why our length gain is",
        "small:** our A* is exact 8-connected (straight 1, diagonal sqrt 2), so its path is a shortest",
        "8-connected path. A straight leg at angle theta to the grid costs |dx| + (sqrt 2 - 1)|dy| cells on",
        "the grid against its Euclidean length; the ratio cos(theta) + (sqrt 2 - 1) sin(theta) is largest at",
        "theta = 22.5 deg, 1/cos(22.5 deg) = 1.0824, i.e. at most 8.2 % per leg (a whole path can exceed",
        "that by a little more, because the optimum bends *at* obstacle corners and cell-centre paths pass",
        "them half a cell away). Whatever post-processing does, it can remove at most 1 - 1/(A* ÷ opt.) of",
        "the A* length: 3-6 % on the pairs below. The paper's 17.302 -> 14.895 m (-13.9 %) implies a",
        "non-optimal A* (the extra rows show weighted and 4-connected baselines that leave more to",
        "remove). **Tie-breaking:** the optimal 8-connected paths of this pair",
        f"all have the same length but between {lo} and {hi} inflection points (ours: {astar_infl}); an A*",
        "inflection count depends on its tie-break and means little without it.",
        "",
        p["ratios"].to_markdown(),
        "",
        "**The erosion kernel** (Table 1's last two rows and the table below): the paper erodes its map",
        "before planning (obstacles grown) but does not say with which kernel. Ours is the exact",
        "Euclidean disc of the robot's radius, the configuration-space obstacle of a round robot, and it",
        "rounds every convex corner into a polygon of cell-sized facets: the any-angle optimum round such",
        "a corner bends at several of them, so the optimum itself has many inflection points. Erosion",
        "with a square kernel (OpenCV's `erode` default is a 3 x 3 square; `OccupancyGrid.inflate(...,",
        "kernel=\"square\")`, Chebyshev distance) keeps corners square, at the price of growing them",
        "diagonally by up to sqrt 2 times the radius.",
        "Table 1's square-eroded rows are measured against that map's own A* and any-angle optimum. The",
        "tables and the agents keep the disc; the kernel only shows how much an inflection count owes to it.",
        "",
        p["kernels"].to_markdown(),
        "",
    ]


def _md_table2(p: dict, tracker: str) -> list[str]:
    return [
        f"## Table 2 -- the Table 2 pairs driven in the env (no people), {TRACKER_NAMES[tracker]}",
        "",
        f"Agents `{run_label('astar', tracker)}` and `{run_label('improved_astar', tracker)}` (safety margin "
        f"{p['default_margin']} m), start heading towards the goal. Planned columns: the paths on the",
        "agents' planning map (lab inflated by robot radius + margin).",
        "Figure: `fig9_10_table2_trajectories.png`.",
        "",
        p["table2"][tracker].to_markdown(),
        "",
    ]


def _sweep_verdict(info: dict) -> str:
    match = info["match"]
    if match is None:
        return "No swept margin reaches APF's mean clearance; see the rows above for the trend."
    return (
        "The smallest margin whose mean clearance reaches APF's "
        f"({nan_float(info['apf']['min_person_dist_m']):.3f} m) is **{match['margin']:.2f} m** (mean "
        f"{nan_float(match['min_dist']):.3f} m); against APF its bypass is {match['bypass_red']} and its "
        f"avoidance time {match['time_red']} (positive = shorter)."
    )


def _md_table3(p: dict, tracker: str) -> list[str]:
    sweep, info = p["sweep"][tracker]
    return [
        f"## Table 3 -- a person standing in the way: APF vs improved A*, {TRACKER_NAMES[tracker]}",
        "",
        "Five straight routes through the crossing room (`astarlab.envs.scenarios.STANDING_ROUTES`),",
        "a person standing still at each route's midpoint. Figure: `fig_table3_standing.png`.",
        "",
        p["table3"][tracker].to_markdown(),
        "",
        f"### Safety margin sweep (standing person, {TRACKER_NAMES[tracker]})",
        "",
        sweep.to_markdown(),
        "",
        _sweep_verdict(info),
        "",
    ]


def _md_dynamic(p: dict) -> list[str]:
    return [
        "## Dynamic person (not in the paper): the five `crossing` variants",
        "",
        p["person_note"],
        "Figure: `fig_table3_crossing.png`.",
        "",
        p["dynamic"].to_markdown(),
        "",
    ]


def _paper_markdown(parts: dict) -> str:
    """``TABLES.md`` from the suite's tables and notes (see :func:`suite_paper`)."""
    sections = _md_intro(parts) + _md_table1(parts)
    for tracker in TRACKERS:
        sections += _md_table2(parts, tracker)
    for tracker in TRACKERS:
        sections += _md_table3(parts, tracker)
    sections += _md_dynamic(parts)
    return "\n".join(sections)


# ================================================================================================ suite
def _crossing_radii() -> tuple[float, float, object]:
    env = make_env(scenario_config("crossing", None, {"crossing_variant": 0}))
    try:
        env.reset(seed=0)
        return env_human_radius(env), env_robot_radius(env), env.unwrapped.static_map
    finally:
        env.close()


def _person_note(person_reacts: bool) -> str:
    if person_reacts:
        return ("The person follows the env's social-force model and also steers clear of the robot\n"
                "(`humans_react_to_robot=True`, as a real pedestrian would), so part of the avoidance "
                "is theirs.")  # fmt: skip
    return ("The person ignores the robot (`humans_react_to_robot=False`): the robot does all the "
            "avoiding.")  # fmt: skip


def _paper_plan(quick: bool, margins: Sequence[float]) -> dict:
    """The suite's pairs, routes, variants and margins (two of each with ``quick``) and default margin."""
    n = 2 if quick else None
    plan = {"pairs": list(range(len(TABLE2_PAIRS)))[:n], "routes": list(range(len(STANDING_ROUTES)))[:n],
            "variants": list(range(5))[:n]}  # fmt: skip
    margins = tuple(float(m) for m in margins)[:n]
    default_margin = float(_agent_default("improved_astar", "safety_margin", 0.1))
    if default_margin not in margins:
        margins = (default_margin, *margins)
    plan.update(margins=margins, default_margin=default_margin)
    return plan


def _check_paper_agents(workers) -> None:
    if not isinstance(workers, (int, np.integer)) or workers <= 0:
        raise EvaluationError(f"workers must be a positive integer, got {workers!r}")
    labels = dict.fromkeys(run_label(a, t) for a in ("astar", "improved_astar", "apf") for t in TRACKERS)
    specs = [parse_agent(lab) for lab in labels]
    validate_inputs(specs, "lab", 1, 0, 1, scenario_config("lab", 0, None))


def _paper_tables(results, plan: dict, grid, rr: float, hr: float) -> dict:
    """Tables 2 and 3 (each tracker), the margin sweeps and the dynamic-person table of the runs."""
    pairs, routes, margins, dm = plan["pairs"], plan["routes"], plan["margins"], plan["default_margin"]
    t2 = {t: paper_table2(results, grid, pairs, rr + dm, t) for t in TRACKERS}
    t3, sweep = {}, {}
    for t in TRACKERS:
        t3[t], per = paper_table3(results, routes, t, rr, hr, dm)
        sweep[t] = paper_margin_sweep(per, routes, margins, t, dm)
    dynamic = paper_dynamic(results, plan["variants"], rr, hr)
    return {"table2": t2, "table3": t3, "sweep": sweep, "dynamic": dynamic}


def _paper_figures(out: Path, results, t1info, grid, cross_grid, plan: dict) -> None:
    _plot_table1(out / "fig7_8_table1_layers.png", t1info)
    keys = [run_label(a, t) for t in TRACKERS for a in ("astar", "improved_astar")]
    _plot_runs(out / "fig9_10_table2_trajectories.png", results, grid, keys,
               [("lab", p, f"pair {p + 1}") for p in plan["pairs"]],
               "Figure 9/10 analogue: driven paths, A* vs improved A*, both trackers")  # fmt: skip
    keys3 = ["apf", *(run_label("improved_astar", t) for t in TRACKERS)]
    _plot_runs(out / "fig_table3_standing.png", results, cross_grid, keys3,
               [("crossing", 100 + r, f"route {r + 1}") for r in plan["routes"]],
               "Table 3: APF vs improved A* passing a standing person (circle)", people=True)  # fmt: skip
    _plot_runs(out / "fig_table3_crossing.png", results, cross_grid, keys3,
               [("crossing", v, f"crossing variant {v}") for v in plan["variants"]],
               "Dynamic person: APF vs improved A* meeting a walking person", people=True)  # fmt: skip


#: The journal meta a resumed paper run must share with the run it continues.
PAPER_RESUME_KEYS = ("suite", "seed", "paper_quick", "margins", "person_reacts", "episodes", "agents")


def _paper_meta(seed: int, quick: bool, plan: dict, person_reacts: bool, tasks: list[Task]) -> dict:
    labels = list(dict.fromkeys(t.spec.label for t in tasks))
    return dict(suite="paper", scenario="paper", seed=int(seed), paper_quick=bool(quick),
                margins=list(plan["margins"]), person_reacts=bool(person_reacts), episodes=len(tasks),
                agents=labels, humans=None, config=None)  # fmt: skip


def _paper_execute(out: Path, tasks: list[Task], meta: dict, opts: dict) -> list:
    """The suite's runs, each journalled in ``<out>/episodes.jsonl`` as it ends (with ``opts["resume"]``
    the runs already there are kept and only the others run); on an interrupt the finished ones are
    written (``episodes.csv``/``.json`` and a ``TABLES.md`` that says the run is partial and holds no
    tables) before it propagates. Returns every run's ``(row, trajectory)`` in task order."""
    journal, results = open_journal(out, meta, opts["resume"], PAPER_RESUME_KEYS)

    record = functools.partial(record_finished, results, journal)  # each finished episode, as it ends
    try:
        execute([t for t in tasks if t.order not in results], opts["workers"], opts["progress"], desc="paper",
                timeout=opts["timeout"], on_result=record, backend=opts["backend"],
                ray_address=opts["ray_address"])  # fmt: skip
    except (KeyboardInterrupt, Interrupted) as exc:
        rows = [results[k][0] for k in sorted(results)]
        name = exc.name if isinstance(exc, Interrupted) else "SIGINT"
        md = (f"# Paper suite: partial\n\nstatus: partial: {len(rows)} of {len(tasks)} runs (interrupted by "
              f"{name}); the tables need every run: `--resume` (same arguments) runs the missing ones.\n")
        _paper_write(out, md + errors_markdown(rows), rows, lambda d: None)
        exc.table = Table([], title="partial", episodes=rows, out=out)
        raise
    finally:
        journal.close()
    return [results[t.order] for t in tasks]


def _paper_write(out: Path, md: str, rows, figures) -> None:
    """``episodes.csv``/``.json``, the figures (``figures(folder)``) and ``TABLES.md``, all or none."""
    stage = Staging(out)
    try:
        write_episodes(stage.dir, rows)
        figures(stage.dir)
        (stage.dir / "TABLES.md").write_text(md)
        stage.publish(also=(JOURNAL_NAME,))
    except Exception as exc:
        stage.discard()
        raise OutputError(
            f"cannot write the paper suite's results into {out}: {type(exc).__name__}: {exc}"
        ) from exc


def suite_paper(
    seed: int = 0, workers: int = 2, out=None, quick: bool = False, progress: bool = True,
    margins: Sequence[float] = SAFETY_MARGINS, person_reacts: bool = True,
    episode_timeout: float | None = None, resume: bool = False, backend: str = "local",
    ray_address: str | None = None,
) -> dict:  # fmt: skip
    """Reproduce the paper's Tables 1-3 and write ``TABLES.md`` plus figures into ``out``.

    Table 1 on the lab map; Table 2 on the lab with both trackers (:data:`TRACKERS`); Table 3 with a
    person standing on each of the five :data:`~astarlab.envs.scenarios.STANDING_ROUTES` (APF vs the
    improved agent with each tracker, and the safety-margin sweep); the walking person of the
    ``crossing`` variants as a labelled extra table. ``quick=True`` (the CLI's ``--paper-quick``)
    drives two pairs, two routes, two variants and two margins, for tests. ``person_reacts=False``
    makes the walking person ignore the robot. ``episode_timeout`` (seconds) ends a longer episode as
    an error (see :func:`~astarlab.evaluation.runner.execute`). Every finished run is appended to
    ``<out>/episodes.jsonl`` (row and trajectory, :mod:`~astarlab.evaluation.journal`); ``resume=True``
    keeps the runs already there (seed, quick, margins and ``person_reacts`` must match, else
    :class:`EvaluationError`) and runs the others, giving the same rows and tables as an uninterrupted
    run. ``backend="ray"`` (``ray_address``: a cluster, None: a local instance) runs them as Ray tasks,
    as :func:`~astarlab.evaluation.runner.run` does. The files are written through a
    staging folder (:class:`~astarlab.evaluation.output.Staging`): all or none. Returns ``{"out",
    "markdown", "table1", "ratios",
    "table2", "table3", "margins", "dynamic", "goals", "episodes", "wall_s"}`` (``table2``,
    ``table3`` and ``margins`` map each tracker to its table).
    """
    out = check_out(Path("results") / "paper" if out is None else out)
    t_start = time.perf_counter()
    plan = _paper_plan(quick, margins)
    check_backend(backend, ray_address)
    _check_paper_agents(workers)
    grid = lab_grid()
    hr, rr, cross_grid = _crossing_radii()
    tasks = _paper_tasks(seed, plan["pairs"], plan["routes"], plan["variants"], plan["margins"],
                         plan["default_margin"], person_reacts)  # fmt: skip
    opts = dict(workers=int(workers), progress=progress, timeout=episode_timeout, resume=bool(resume),
                backend=backend, ray_address=ray_address)  # fmt: skip
    # the runs first: a --resume that does not match the journal fails before anything is computed
    results = _paper_execute(out, tasks, _paper_meta(seed, quick, plan, person_reacts, tasks), opts)
    t1, t1info = paper_table1(grid, robot_radius=rr)
    ratios = paper_optimum_ratios(grid, rr)
    kernels = paper_erosion_kernels(grid, rr)
    parts = _paper_tables(results, plan, grid, rr, hr)
    rows = [r for r, _ in results]
    wall = time.perf_counter() - t_start
    t3, sweep = parts["table3"], parts["sweep"]
    goals = paper_goals(ratios, parts["table2"]["stop_and_turn"], {t: (t3[t], sweep[t][1]) for t in TRACKERS},
                        wall, complete=not quick)  # fmt: skip
    md = _paper_markdown({**parts, "table1": t1, "t1info": t1info, "ratios": ratios, "kernels": kernels,
                          "goals": goals, "quick": quick, "seed": seed, "wall_s": wall,
                          "default_margin": plan["default_margin"],
                          "person_note": _person_note(person_reacts)})  # fmt: skip
    md += errors_markdown(rows)
    _paper_write(out, md, rows, lambda d: _paper_figures(d, results, t1info, grid, cross_grid, plan))
    return {"out": out, "markdown": md, "table1": t1, "ratios": ratios, "kernels": kernels,
            "table2": parts["table2"], "table3": t3, "margins": {t: s for t, (s, _) in sweep.items()},
            "dynamic": parts["dynamic"], "goals": goals, "episodes": rows, "wall_s": wall}  # fmt: skip
