"""Rendering for ``AStarLab-v0``: numpy rasterisation (``rgb_array``) and a matplotlib window (``human``).

:class:`Renderer` pre-renders the static map once per grid into an RGB buffer (walls
dark, the band the robot's centre cannot enter -- the map inflated by the robot
radius -- light grey); each frame copies it and draws, with plain numpy on small
bounding boxes, the path overlay, the goal, the lidar hits, the people and the robot
with its heading. Image row 0 is the map's top (highest y).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["HumanWindow", "Renderer"]

WALL = (40, 40, 48)
INFLATED = (222, 222, 228)
FREE = (255, 255, 255)
GOAL = (40, 170, 60)
PATH = (30, 110, 230)
HIT = (230, 30, 30)
HUMAN = (245, 150, 30)
HUMAN_EDGE = (150, 80, 0)
ROBOT = (20, 60, 200)
HEADING = (255, 255, 255)


class Renderer:
    """Draws frames of one map.

    Args:
        grid: the :class:`~astarlab.planners.OccupancyGrid`.
        size: pixels of the frame's longest side.
        robot_radius: radius used for the inflated band and the robot disc.
    """

    def __init__(self, grid, size: int = 800, robot_radius: float = 0.2):
        self.grid = grid
        self.robot_radius = float(robot_radius)
        xmin, xmax, ymin, ymax = grid.extent
        self.xmin, self.ymax = xmin, ymax
        span = max(xmax - xmin, ymax - ymin)
        self.scale = float(size) / span  # px per metre
        self.width = max(1, int(round((xmax - xmin) * self.scale)))
        self.height = max(1, int(round((ymax - ymin) * self.scale)))
        # nearest-neighbour lookup pixel -> cell
        px = (np.arange(self.width) + 0.5) / self.scale
        py = (np.arange(self.height) + 0.5) / self.scale
        cols = np.clip((px / grid.resolution).astype(np.int64), 0, grid.width - 1)
        rows = np.clip(((ymax - ymin - py) / grid.resolution).astype(np.int64), 0, grid.height - 1)
        occ = grid.occupied[np.ix_(rows, cols)]
        from .maps import inflated

        infl = inflated(grid, self.robot_radius).occupied[np.ix_(rows, cols)]
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        img[...] = FREE
        img[infl] = INFLATED
        img[occ] = WALL
        self.background = img

    # -------------------------------------------------------------- geometry
    def to_px(self, xy) -> np.ndarray:
        """World points ``(N, 2)`` to pixel ``(N, 2)`` (column, row) floats."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.stack([(p[:, 0] - self.xmin) * self.scale, (self.ymax - p[:, 1]) * self.scale], axis=1)

    def _disc(self, img, cx, cy, r, color, edge=None, edge_px=1.5):
        h, w = img.shape[:2]
        r_out = r + (edge_px if edge is not None else 0.0)
        c0, c1 = max(0, int(cx - r_out - 1)), min(w, int(cx + r_out + 2))
        r0, r1 = max(0, int(cy - r_out - 1)), min(h, int(cy + r_out + 2))
        if c0 >= c1 or r0 >= r1:
            return
        yy = np.arange(r0, r1)[:, None] + 0.5 - cy
        xx = np.arange(c0, c1)[None, :] + 0.5 - cx
        d2 = xx * xx + yy * yy
        sub = img[r0:r1, c0:c1]
        if edge is not None:
            sub[d2 <= r_out * r_out] = edge
        sub[d2 <= r * r] = color

    def _ring(self, img, cx, cy, r, color, width=2.0):
        h, w = img.shape[:2]
        c0, c1 = max(0, int(cx - r - width - 1)), min(w, int(cx + r + width + 2))
        r0, r1 = max(0, int(cy - r - width - 1)), min(h, int(cy + r + width + 2))
        if c0 >= c1 or r0 >= r1:
            return
        yy = np.arange(r0, r1)[:, None] + 0.5 - cy
        xx = np.arange(c0, c1)[None, :] + 0.5 - cx
        d = np.sqrt(xx * xx + yy * yy)
        img[r0:r1, c0:c1][np.abs(d - r) <= width / 2] = color

    def _polyline(self, img, pts_px, color, width=2):
        if len(pts_px) < 2:
            return
        a, b = pts_px[:-1], pts_px[1:]
        seg = np.hypot(*(b - a).T)
        n = np.maximum(1, np.ceil(seg * 2).astype(np.int64))
        idx = np.repeat(np.arange(len(a)), n)
        t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        p = a[idx] + (b[idx] - a[idx]) * t[:, None]
        self._dots(img, p, color, width)

    def _dots(self, img, pts_px, color, size=2):
        if len(pts_px) == 0:
            return
        h, w = img.shape[:2]
        c = pts_px[:, 0].astype(np.int64)
        r = pts_px[:, 1].astype(np.int64)
        off = range(-(size // 2), size - size // 2)
        for dr in off:
            for dc in off:
                rr, cc = r + dr, c + dc
                ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
                img[rr[ok], cc[ok]] = color

    # ----------------------------------------------------------------- frame
    def draw(
        self, pose, goal, goal_tolerance, humans, human_radius, lidar_hits=None, path=None
    ) -> np.ndarray:
        """One ``(H, W, 3)`` uint8 frame."""
        img = self.background.copy()
        s = self.scale
        if path is not None and len(path) >= 2:
            self._polyline(img, self.to_px(path), PATH, width=max(2, int(round(0.03 * s))))
        g = self.to_px(goal)[0]
        self._ring(img, g[0], g[1], max(3.0, goal_tolerance * s), GOAL, width=max(2.0, 0.03 * s))
        self._disc(img, g[0], g[1], max(2.0, 0.05 * s), GOAL)
        if lidar_hits is not None and len(lidar_hits):
            self._dots(img, self.to_px(lidar_hits), HIT, size=max(2, int(round(0.03 * s))))
        hr = human_radius * s
        for hx, hy in self.to_px(humans).tolist() if len(humans) else []:
            self._disc(img, hx, hy, hr, HUMAN, edge=HUMAN_EDGE)
        x, y, th = pose
        c = self.to_px((x, y))[0]
        rr = self.robot_radius * s
        self._disc(img, c[0], c[1], rr, ROBOT)
        tip = self.to_px(
            (x + 0.9 * self.robot_radius * math.cos(th), y + 0.9 * self.robot_radius * math.sin(th))
        )
        self._polyline(img, np.stack([c, tip[0]]), HEADING, width=max(2, int(round(0.04 * s))))
        return img


_NON_INTERACTIVE = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}


class HumanWindow:
    """A matplotlib window showing frames (``render_mode="human"``).

    Under a non-interactive backend (e.g. ``MPLBACKEND=Agg`` on a headless machine)
    the frame is drawn into the figure's canvas and nothing is shown.
    """

    def __init__(self, title: str = "AStarLab-v0", fps: float = 10.0):
        import matplotlib.pyplot as plt

        self._plt = plt
        self.fps = float(fps)
        backend = str(plt.get_backend()).lower()
        self.interactive = not (backend in _NON_INTERACTIVE or backend.startswith("module://"))
        self.fig = None
        self.title = title
        self.image = None

    def show(self, frame: np.ndarray) -> None:
        plt = self._plt
        if self.fig is None or not plt.fignum_exists(self.fig.number):
            self.fig, ax = plt.subplots(figsize=(frame.shape[1] / 100, frame.shape[0] / 100), dpi=100)
            ax.set_axis_off()
            self.fig.subplots_adjust(0, 0, 1, 1)
            self.image = ax.imshow(frame, interpolation="nearest")
            if self.fig.canvas.manager is not None:
                self.fig.canvas.manager.set_window_title(self.title)
            if self.interactive:
                plt.show(block=False)
        else:
            self.image.set_data(frame)
        if self.interactive:
            self.fig.canvas.draw_idle()
            self.fig.canvas.flush_events()
            plt.pause(1.0 / self.fps)
        else:
            self.fig.canvas.draw()

    def close(self) -> None:
        if self.fig is not None:
            self._plt.close(self.fig)
            self.fig = None
