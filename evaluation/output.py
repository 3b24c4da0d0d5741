"""Writing a run's files safely (:class:`Staging`): every file is produced in a temporary folder next to
``--out`` and renamed into place only once all of them are complete, so a failure midway leaves the
previous results untouched, never a mix of old and new. Files an earlier run wrote (listed in its
manifest ``.astarlab-files``, or the harness's usual names) that this run does not write -- e.g. the
PNGs of a re-run with ``--no-plots`` -- are removed; any other file in ``--out`` is left alone. Files in a
subfolder of the staging folder (``videos/<agent>_ep<k>.mp4``) are published, listed and removed by
their relative path (``videos/...``); a subfolder left empty is removed."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

MANIFEST = ".astarlab-files"
#: The names the harness writes, treated as owned when an old folder has no manifest.
USUAL_NAMES = ("episodes.csv", "episodes.json", "summary.md", "summary.json", "trajectories.png",
               "metrics.png", "TABLES.md")  # fmt: skip


class Staging:
    """A temporary folder (``.<out>.tmp-<pid>`` beside ``out``) to write a run's files into;
    :meth:`publish` renames them into ``out``, :meth:`discard` drops them."""

    def __init__(self, out: Path):
        self.out = Path(out).absolute()
        self.dir = self.out.parent / f".{self.out.name}.tmp-{os.getpid()}"
        shutil.rmtree(self.dir, ignore_errors=True)
        self.dir.mkdir(parents=True)

    def _old_owned(self) -> set[str]:
        man = self.out / MANIFEST
        if man.exists():
            return set(filter(None, man.read_text().splitlines()))
        owned = set(USUAL_NAMES)
        if (self.out / "TABLES.md").exists():  # a paper-suite folder: its figures too
            owned |= {p.name for p in self.out.glob("fig*.png")}
        return owned

    def publish(self, also: tuple[str, ...] = ()) -> list[str]:
        """Rename every staged file into ``out``, remove the stale ones, write the manifest; returns the
        names this run wrote (the staged files plus ``also``, files already written into ``out``)."""
        self.out.mkdir(parents=True, exist_ok=True)
        new = sorted(p.relative_to(self.dir).as_posix() for p in self.dir.rglob("*") if p.is_file())
        written = sorted(set(new) | {n for n in also if (self.out / n).exists()})
        stale = self._old_owned() - set(written) - {MANIFEST}
        for name in new:
            (self.out / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(self.dir / name, self.out / name)
        for name in stale:
            p = self.out / name
            if ".." in Path(name).parts or not p.is_file():
                continue
            p.unlink()
            if p.parent != self.out and not any(p.parent.iterdir()):
                p.parent.rmdir()  # e.g. videos/ of a run with --video, re-run without
        tmp = self.out / (MANIFEST + ".tmp")
        tmp.write_text("\n".join(written) + "\n")
        os.replace(tmp, self.out / MANIFEST)
        self.discard()
        return written

    def discard(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
