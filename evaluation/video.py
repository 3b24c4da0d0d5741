"""Episode videos (``evaluate.py --video N``): an mp4 of each of the first N episodes per agent, drawn by
the env's ``rgb_array`` renderer -- map, goal, lidar hits, people, robot -- with the agent's planned path
(``agent.path``, when it has one) as the overlay (:meth:`AStarLabEnv.set_path_overlay`).

The worker that runs an episode writes its frames straight to an mp4 (ffmpeg through ``imageio-ffmpeg``:
``pip install astarlab[video]``) in the run's video folder (:func:`video_dir`, inside ``--out``); the
harness moves the files into ``<out>/videos/`` with the run's other files through
:class:`~astarlab.evaluation.output.Staging`. Rendering only reads the env's state, so an episode's row
is the same with and without a video (the time spent rendering and encoding is left out of
``step_wall_ms``). The frame rate is the env's ``metadata["render_fps"]``; one frame after the reset
(and the agent's first plan), one after every step.
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import numpy as np

from .common import EvaluationError

#: The subfolder of ``--out`` that holds the videos.
VIDEOS = "videos"
#: Where the workers write a run's videos until the harness publishes them (inside ``--out``, so that
#: a ``--resume`` keeps the videos of the episodes already finished).
PENDING = ".videos-pending"


def require_video() -> None:
    """Raise :class:`EvaluationError` unless an mp4 can be written (``imageio-ffmpeg`` and its ffmpeg)."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise EvaluationError(
            f"--video needs imageio-ffmpeg and an ffmpeg binary ({exc}); pip install 'astarlab[video]'"
        ) from None


def video_name(label: str, episode: int) -> str:
    """The file name of the video of ``episode`` of agent ``label``: ``<label>_ep<k>.mp4``, the label's
    characters other than letters, digits, ``.``, ``-`` and ``_`` replaced by ``_``."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", str(label)).strip("._") or "agent"
    return f"{safe}_ep{int(episode)}.mp4"


def video_dir(out: Path, fresh: bool) -> Path:
    """The folder the workers write the run's videos into (emptied first when ``fresh``)."""
    d = Path(out) / PENDING
    if fresh:
        shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True, exist_ok=True)
    return d


def stage_videos(pending: Path, names: list[str], stage_dir: Path) -> None:
    """Move the finished videos ``names`` from ``pending`` into ``<stage_dir>/videos/`` (those that were
    written); the pending folder is removed."""
    found = [n for n in names if (Path(pending) / n).is_file()]
    if found:
        (Path(stage_dir) / VIDEOS).mkdir(exist_ok=True)
    for n in found:
        shutil.move(str(Path(pending) / n), str(Path(stage_dir) / VIDEOS / n))
    shutil.rmtree(pending, ignore_errors=True)


class EpisodeVideo:
    """Frames of one episode streamed to ``path`` (an mp4, H.264, ``fps`` frames per second).

    The file is written to ``<path>.part`` and renamed on :meth:`close`, so a crashed episode leaves no
    half video under the final name. :meth:`frame` renders ``env`` (``render_mode="rgb_array"``) with
    ``path_points`` as the overlay. ``seconds`` is the wall time spent rendering and encoding.
    """

    def __init__(self, path, fps: float):
        import imageio_ffmpeg

        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.fps = float(fps)
        self.frames = 0
        self.seconds = 0.0
        self._open = imageio_ffmpeg.write_frames
        self._writer = None

    def frame(self, env, path_points) -> None:
        t0 = time.perf_counter()
        u = env.unwrapped
        pts = None if path_points is None or len(path_points) < 2 else np.asarray(path_points)[:, :2]
        u.set_path_overlay(pts)
        img = np.asarray(u.render(), dtype=np.uint8)
        h, w = img.shape[0] + img.shape[0] % 2, img.shape[1] + img.shape[1] % 2  # yuv420p: even sides
        if (h, w) != img.shape[:2]:
            img = np.pad(img, ((0, h - img.shape[0]), (0, w - img.shape[1]), (0, 0)), mode="edge")
        if self._writer is None:
            self._writer = self._open(str(self.part), (w, h), fps=self.fps, codec="libx264",
                                      pix_fmt_out="yuv420p", macro_block_size=2,
                                      output_params=["-f", "mp4"])  # fmt: skip
            self._writer.send(None)
        self._writer.send(np.ascontiguousarray(img))
        self.frames += 1
        self.seconds += time.perf_counter() - t0

    def close(self, keep: bool = True) -> None:
        """Finish the file (renamed to ``path`` when ``keep``, else deleted)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if keep and self.frames and self.part.exists():
            self.part.replace(self.path)
        else:
            self.part.unlink(missing_ok=True)


def check_video(video, out) -> int:
    """``video`` (episodes to record per agent) as an int; :class:`EvaluationError` unless it is an
    integer >= 0, or when it is > 0 but the run writes no files (``out=False``) or no mp4 can be written."""
    from astarlab.planners.checks import check_number  # on use: astarlab.planners loads numba

    try:
        n = check_number("video", video, minimum=0, integer=True)
    except ValueError as exc:
        raise EvaluationError(str(exc)) from None
    if n and out is False:
        raise EvaluationError("video: the videos go into the output folder; give out= (not out=False)")
    if n:
        require_video()
    return n


def assign_videos(tasks, n: int, pending: Path) -> list[str]:
    """Give the tasks of each agent's first ``n`` episodes a video path in ``pending`` (``task.video``);
    returns the file names. Two labels that make the same file name get the agent's place appended."""
    stems: dict[str, str] = {}
    for t in tasks:
        if t.spec.label not in stems:
            stem = video_name(t.spec.label, 0)[: -len("_ep0.mp4")]
            if stem in stems.values():
                stem = f"{stem}_{len(stems)}"
            stems[t.spec.label] = stem
    names = []
    for t in tasks:
        if t.episode < n:
            name = f"{stems[t.spec.label]}_ep{int(t.episode)}.mp4"
            t.video = str(Path(pending) / name)
            names.append(name)
    return names
