"""Behaviour reference for refactors: the quick suite's episodes and the paper suite's tables.

    python scripts/behaviour_reference.py record   # write tests/reference/ from the current code
    python scripts/behaviour_reference.py check    # run again, compare, exit 1 on any difference

What is compared:

* the quick suite (``make demo``'s job: 5 agents x 20 lab episodes, 5 people, seed 0) -- every column
  of ``episodes.csv`` except the wall-clock ones (``astarlab.evaluate.TIMING_COLUMNS``) and the social
  metrics added by issue 16 (``astarlab.evaluation.common.SOCIAL_COLUMNS``, which the reference predates);
* the paper suite (``make paper``) -- the per-run rows the same way, and ``TABLES.md`` with its two
  wall-clock statements (the run time in the header and the "make paper <= 2 min" goal) blanked.

Numbers are compared as floats with a relative tolerance of 1e-9 (the CSV's text is the repr of a
float64, so identical code gives identical text; the tolerance only absorbs a different printing).
The reference was recorded on this project's 2-core machine with the package versions written into
``tests/reference/VERSIONS.txt``; another numpy / numba / pymunk can move the last digits, so record
a fresh reference before a refactor rather than trusting an old one from another machine.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
import tempfile
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REF = ROOT / "tests" / "reference"
PACKAGES = ("numpy", "scipy", "numba", "pymunk", "gymnasium", "torch", "stable-baselines3")


def _tables_text(md: str) -> str:
    md = re.sub(r"in \d+ s\. Per-run rows", "in <t> s. Per-run rows", md)
    return re.sub(r"\| make paper <= 2 min \|[^\n]*", "| make paper <= 2 min | <t> |", md)


def _rows(path: Path) -> tuple[list[str], list[dict]]:
    from astarlab.evaluate import TIMING_COLUMNS
    from astarlab.evaluation.common import SOCIAL_COLUMNS

    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        skip = set(TIMING_COLUMNS) | set(SOCIAL_COLUMNS)
        keep = [c for c in reader.fieldnames or [] if c not in skip]
        return keep, [{k: r[k] for k in keep} for r in reader]


def _write_rows(path: Path, keep: list[str], rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keep)
        w.writeheader()
        w.writerows(rows)


def _same(a: str, b: str) -> bool:
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12) or (math.isnan(x) and math.isnan(y))


def _run(out: Path) -> dict[str, Path]:
    from astarlab import evaluate as ev

    ev.suite_quick(seed=0, workers=2, out=out / "quick", progress=False, plots=False)
    ev.suite_paper(seed=0, workers=2, out=out / "paper", progress=False)
    return {"quick": out / "quick" / "episodes.csv", "paper": out / "paper" / "episodes.csv",
            "tables": out / "paper" / "TABLES.md"}  # fmt: skip


def record() -> int:
    REF.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        files = _run(Path(tmp))
        for name in ("quick", "paper"):
            keep, rows = _rows(files[name])
            _write_rows(REF / f"{name}_episodes.csv", keep, rows)
        (REF / "paper_TABLES.md").write_text(_tables_text(files["tables"].read_text()))
    versions = [f"{p}=={metadata.version(p)}" for p in PACKAGES if _installed(p)]
    (REF / "VERSIONS.txt").write_text("\n".join([f"python=={sys.version.split()[0]}", *versions]) + "\n")
    print(f"recorded {REF}")
    return 0


def _installed(name: str) -> bool:
    try:
        metadata.version(name)
    except metadata.PackageNotFoundError:
        return False
    return True


def check() -> int:
    problems: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        files = _run(Path(tmp))
        for name in ("quick", "paper"):
            ref_keep, ref_rows = _rows(REF / f"{name}_episodes.csv")
            keep, rows = _rows(files[name])
            if keep != ref_keep:
                problems.append(f"{name}: columns differ: {keep} vs reference {ref_keep}")
                continue
            if len(rows) != len(ref_rows):
                problems.append(f"{name}: {len(rows)} rows vs {len(ref_rows)} in the reference")
                continue
            for i, (r, q) in enumerate(zip(rows, ref_rows)):
                bad = [k for k in keep if not _same(r[k], q[k])]
                if bad:
                    problems.append(f"{name} row {i} ({r['agent']}, episode {r['episode']}): "
                                    + ", ".join(f"{k}={r[k]!r} (ref {q[k]!r})" for k in bad[:6]))  # fmt: skip
        new = _tables_text(files["tables"].read_text()).splitlines()
        old = (REF / "paper_TABLES.md").read_text().splitlines()
        diff = [f"TABLES.md line {i + 1}: {a!r} vs reference {b!r}" for i, (a, b) in enumerate(zip(new, old))
                if a != b]  # fmt: skip
        if len(new) != len(old):
            diff.append(f"TABLES.md has {len(new)} lines, the reference {len(old)}")
        problems += diff
    for p in problems[:40]:
        print(p)
    if problems:
        print(f"{len(problems)} difference(s) from {REF}")
        return 1
    print(f"identical to {REF} (quick and paper episodes, non-timing columns; TABLES.md)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("record", "check"))
    args = ap.parse_args(argv)
    return record() if args.action == "record" else check()


if __name__ == "__main__":
    sys.exit(main())
