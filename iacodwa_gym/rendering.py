"""Rendering of IndoorAGV-v0: frames drawn with numpy and PIL from a :class:`FrameState`
(what the env shows, built by the env's ``render``; the renderer reads nothing else), shown
with matplotlib in the "human" mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from iacodwa_gym.maps.grid import OccupancyGrid

RENDER_MODES = ("human", "rgb_array")


@dataclass(frozen=True, eq=False)
class FrameState:
    """What one frame shows.

    Attributes:
        grid: the map.
        pose: the robot's (x, y, theta), metres and radians.
        trajectory: (N, 3) poses of the episode so far.
        ranges: (n,) beam ranges of the last scan, metres.
        beam_angles: (n,) beam angles relative to the heading, radians.
        start: the start (x, y), metres.
        goal: the goal (x, y), metres.
        goal_tolerance: metres (the circle around the goal).
        robot_radius: metres.
        overlay_path: (N, 2) global path in metres, or None.
        overlay_nodes: (K, 2) key nodes in metres, or None.
        caption: a line of text drawn at the top left (e.g. policy, step, time, return), or
            None.
        movers: (M, 2) moving obstacles' positions, metres, or None.
        mover_radii: (M,) metres.
        mover_tracks: (K, M, 2) the movers' recent positions, oldest first, or None.
    """

    grid: OccupancyGrid
    pose: tuple[float, float, float]
    trajectory: np.ndarray
    ranges: np.ndarray
    beam_angles: np.ndarray
    start: tuple[float, float]
    goal: tuple[float, float]
    goal_tolerance: float
    robot_radius: float
    overlay_path: np.ndarray | None = None
    overlay_nodes: np.ndarray | None = None
    caption: str | None = None
    movers: np.ndarray | None = None
    mover_radii: np.ndarray | None = None
    mover_tracks: np.ndarray | None = None


class Renderer:
    """Frames drawn with numpy and PIL; the "human" mode shows them with matplotlib.

    Args:
        grid: the map.
        size: (width, height) of every frame in pixels; the map is scaled to fit, its aspect
            kept, centred on a light border. None: a whole number of pixels per cell, the
            longer side near ``TARGET_PX``.
    """

    TARGET_PX = 640
    #: The robot's drawn radius never falls below this (pixels), so it stays visible.
    MIN_ROBOT_PX = 6.0

    def __init__(self, grid: OccupancyGrid, size: tuple[int, int] | None = None) -> None:
        self.grid = grid
        self.size = size
        h, w = grid.shape
        free = np.array([245, 245, 240], np.uint8)
        wall = np.array([40, 40, 48], np.uint8)
        img = np.where(grid.cells[:, :, None], wall, free)
        self.offset = (0.0, 0.0)
        if size is None:
            self.scale: float = max(1, min(48, self.TARGET_PX // max(h, w)))
            s = int(self.scale)
            img = np.repeat(np.repeat(img, s, axis=0), s, axis=1)
            if s >= 8:  # faint cell lines
                img[::s, :, :] = (img[::s, :, :] * 0.9).astype(np.uint8)
                img[:, ::s, :] = (img[:, ::s, :] * 0.9).astype(np.uint8)
        else:
            from PIL import Image  # lazy: only rendering needs PIL

            width, height = size
            self.scale = min(width / w, height / h)
            mw, mh = max(1, round(w * self.scale)), max(1, round(h * self.scale))
            cells = Image.fromarray(np.ascontiguousarray(img)).resize(
                (mw, mh), Image.Resampling.NEAREST
            )
            canvas = np.full((height, width, 3), 225, np.uint8)
            ox, oy = (width - mw) // 2, (height - mh) // 2
            canvas[oy : oy + mh, ox : ox + mw] = np.asarray(cells)
            self.offset = (float(ox), float(oy))
            img = canvas
        self.base = np.ascontiguousarray(img)
        self.fig = None
        self.im = None

    def px(self, xy: Any) -> np.ndarray:
        """World points to pixel coordinates (column, row)."""
        g = self.grid
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        u = (p[:, 0] - g.origin[0]) / g.resolution * self.scale + self.offset[0]
        v = (g.height - (p[:, 1] - g.origin[1]) / g.resolution) * self.scale + self.offset[1]
        return np.stack([u, v], axis=1)

    def draw(self, frame: FrameState) -> np.ndarray:
        from PIL import Image, ImageDraw  # lazy: only rendering needs PIL

        img = Image.fromarray(self.base)
        d = ImageDraw.Draw(img)
        m = self.scale / self.grid.resolution  # pixels per metre
        x, y, theta = frame.pose
        # Lidar beams.
        ranges = frame.ranges
        a = theta + frame.beam_angles
        hits = np.stack([x + ranges * np.cos(a), y + ranges * np.sin(a)], axis=1)
        c = tuple(self.px((x, y))[0])
        for hx, hy in self.px(hits):
            d.line([c, (hx, hy)], fill=(250, 170, 170), width=1)
        # Global path and key nodes.
        if frame.overlay_path is not None and len(frame.overlay_path) >= 2:
            d.line([tuple(p) for p in self.px(frame.overlay_path)], fill=(60, 110, 220), width=2)
        if frame.overlay_nodes is not None:
            for px, py in self.px(frame.overlay_nodes):
                r = max(2.0, 0.12 * m)
                d.rectangle([px - r, py - r, px + r, py + r], outline=(60, 110, 220), width=2)
        # Trajectory.
        if len(frame.trajectory) >= 2:
            pts = self.px(np.asarray(frame.trajectory)[:, :2])
            d.line([tuple(p) for p in pts], fill=(230, 120, 20), width=2)
        # Moving obstacles and their recent tracks.
        if frame.movers is not None and len(frame.movers):
            tracks = frame.mover_tracks
            if tracks is not None and len(tracks) >= 2:
                for k in range(tracks.shape[1]):
                    d.line([tuple(p) for p in self.px(tracks[:, k])], fill=(150, 120, 200), width=1)
            for (mx, my), r in zip(self.px(frame.movers), frame.mover_radii):
                rm = max(2.0, float(r) * m)
                d.ellipse(
                    [mx - rm, my - rm, mx + rm, my + rm], fill=(120, 80, 190), outline=(60, 30, 110)
                )
        # Goal with its tolerance.
        gx, gy = self.px(frame.goal)[0]
        rt = max(3.0, frame.goal_tolerance * m)
        d.ellipse([gx - rt, gy - rt, gx + rt, gy + rt], outline=(20, 160, 60), width=2)
        d.line([gx - rt, gy, gx + rt, gy], fill=(20, 160, 60), width=1)
        d.line([gx, gy - rt, gx, gy + rt], fill=(20, 160, 60), width=1)
        # Robot and heading.
        rr = max(self.MIN_ROBOT_PX, frame.robot_radius * m)
        d.ellipse(
            [c[0] - rr, c[1] - rr, c[0] + rr, c[1] + rr], fill=(200, 40, 40), outline=(90, 0, 0)
        )
        d.line(
            [c, (c[0] + rr * 1.4 * math.cos(theta), c[1] - rr * 1.4 * math.sin(theta))],
            fill=(255, 255, 255),
            width=max(1, int(rr / 4)),
        )
        if frame.caption:
            box = d.textbbox((4, 4), frame.caption)
            d.rectangle([box[0] - 3, box[1] - 3, box[2] + 3, box[3] + 3], fill=(255, 255, 255))
            d.text((4, 4), frame.caption, fill=(20, 20, 20))
        return np.asarray(img, dtype=np.uint8)

    def show(self, frame: np.ndarray) -> None:
        import matplotlib  # lazy: only the "human" mode needs matplotlib (slow to import)
        import matplotlib.pyplot as plt

        if self.fig is None:
            self.fig, ax = plt.subplots(figsize=(6, 6 * frame.shape[0] / frame.shape[1]))
            ax.set_axis_off()
            self.im = ax.imshow(frame)
            self.fig.tight_layout()
            interactive = matplotlib.get_backend().lower() not in {
                "agg",
                "pdf",
                "ps",
                "svg",
                "cairo",
                "template",
                "pgf",
            }
            self.interactive = interactive
            if interactive:
                plt.ion()
                plt.show(block=False)
        else:
            self.im.set_data(frame)
        self.fig.canvas.draw_idle()
        self.fig.canvas.flush_events()
        if self.interactive:
            plt.pause(1e-3)

    def close(self) -> None:
        if self.fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
            self.fig = None
