"""Route geometry of the fusion (Section 5): the corners of a polyline, the clearance of a
segment on the map's distance field, and the elastic band that moves key nodes off obstacles
(:func:`clear_route`, ``FusionConfig.route_clearance``; the reasons are in docs/DWA.md,
"Fusion"). Metres throughout.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from iacodwa_gym.maps import OccupancyGrid

SAMPLE_STEP = 0.05  # metres between clearance samples along a route segment
RIDGE_GRADIENT = 0.2  # below this gradient norm the distance field has no clear way up


def polyline_corners(path: np.ndarray) -> np.ndarray:
    """The vertices of a polyline where its direction changes (ends included)."""
    p = np.asarray(path, dtype=float)
    if len(p) <= 2:
        return p.copy()
    d = np.diff(p, axis=0)
    keep = np.ones(len(p), dtype=bool)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = np.sum(d[:-1] * d[1:], axis=1)
    keep[1:-1] = (np.abs(cross) > 1e-9) | (dot <= 0)
    return p[keep]


# --------------------------------------------------------------------------- route clearance
def distance_gradient(grid: OccupancyGrid, p: np.ndarray, h: float = 0.02) -> np.ndarray:
    """Central-difference gradient of the map's distance field at points (N, 2)."""
    ex = np.array([h, 0.0])
    ey = np.array([0.0, h])
    f = grid.distance_field
    gx = f(p + ex) - f(p - ex)
    gy = f(p + ey) - f(p - ey)
    return np.stack([gx, gy], axis=-1) / (2.0 * h)


def segment_clearance(grid: OccupancyGrid, a: Any, b: Any) -> tuple[float, np.ndarray]:
    """Smallest centre clearance along the segment a-b (sampled every 5 cm) and where."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(2, int(math.ceil(np.hypot(*(b - a)) / SAMPLE_STEP)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + t * (b - a)
    d = grid.distance_field(pts)
    i = int(np.argmin(d))
    return float(d[i]), pts[i]


def clear_route(
    grid: OccupancyGrid,
    route: Any,
    radius: float,
    margin: float,
    iters: int = 60,
    step: float = 0.03,
    piece: float = 1.0,
    simplify_slack: float = 0.04,
) -> np.ndarray:
    """Key nodes moved so that a body of ``radius`` along the route clears obstacles by ``margin``.

    A small elastic band with repulsion only. The segments between key nodes are sampled every
    5 cm; every sample closer than ``radius + margin`` to an obstacle pulls the two ends of its
    segment up the distance field, in proportion to its shortfall and to the ends' share of it
    (linear interpolation weights). Each sweep moves every interior node by the weighted mean
    pull, at most ``step`` metres, so a segment along a wall slides off it as a whole and a node
    on an obstacle corner moves away from the corner. Where the target cannot be met (a passage
    narrower than the body plus twice the margin) the pulls from both sides cancel near the
    passage's centre line. The ends (start and goal) never move; a node whose move would break
    the line of sight to a neighbour stays where it was. Segments are first split into pieces
    of at most ``piece`` metres (so that a segment touching two obstacles can bend), and the
    nodes the result does not need are dropped at the end (a shortcut may come up to
    ``simplify_slack`` metres closer to obstacles than the target).
    """
    pts = np.array(route, dtype=float)
    if len(pts) <= 2 or margin <= 0:
        return pts.copy()
    target = radius + margin
    pts = _subdivide(pts, piece)
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    counts = np.maximum(2, np.ceil(lengths / SAMPLE_STEP).astype(int) + 1)
    seg = np.repeat(np.arange(len(pts) - 1), counts)
    t = np.concatenate([np.linspace(0.0, 1.0, c) for c in counts])[:, None]
    fixed = np.zeros(len(pts), dtype=bool)
    fixed[[0, -1]] = True
    for _ in range(iters):
        samples = (1.0 - t) * pts[seg] + t * pts[seg + 1]
        short = target - grid.distance_field(samples)
        bad = short > 1e-3
        if not bad.any():
            break
        g = distance_gradient(grid, samples[bad])
        gn = np.hypot(g[:, 0], g[:, 1])
        ok = gn > RIDGE_GRADIENT
        pull = np.zeros((bad.sum(), 2))
        pull[ok] = g[ok] / gn[ok, None] * short[bad][ok, None]
        wa = 1.0 - t[bad, 0]
        wb = t[bad, 0]
        force = np.zeros_like(pts)
        weight = np.zeros(len(pts))
        k = seg[bad]
        np.add.at(force, k, pull * wa[:, None])
        np.add.at(force, k + 1, pull * wb[:, None])
        np.add.at(weight, k, wa)
        np.add.at(weight, k + 1, wb)
        move = np.where(weight[:, None] > 1e-9, force / np.maximum(weight, 1e-9)[:, None], 0.0)
        norm = np.hypot(move[:, 0], move[:, 1])
        move *= (np.minimum(norm, step) / np.maximum(norm, 1e-12))[:, None]
        move[fixed] = 0.0
        if np.abs(move).max() < 1e-4:
            break
        new = pts + move
        for i in np.flatnonzero(np.abs(move).sum(axis=1) > 0):
            for scale in (0.5, 0.25, 0.0):  # shorter moves, then none, if sight breaks
                if grid.line_of_sight(new[i - 1], new[i]) and grid.line_of_sight(
                    new[i], new[i + 1]
                ):
                    break
                new[i] = pts[i] + scale * move[i]
        pts = new
    return _simplify(grid, pts, target, simplify_slack)


def _subdivide(pts: np.ndarray, piece: float) -> np.ndarray:
    """Insert evenly spaced nodes so that no segment is longer than ``piece`` metres."""
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(1, int(math.ceil(np.hypot(*(b - a)) / piece)))
        out += [a + (b - a) * (j / k) for j in range(1, k + 1)]
    return np.array(out)


def _simplify(
    grid: OccupancyGrid, pts: np.ndarray, target: float, slack: float = 0.0
) -> np.ndarray:
    """Drop nodes that the route does not need: from each kept node, jump to the furthest
    node whose straight segment is in sight and no closer to obstacles than
    ``min(target - slack, the band's own clearance over that stretch)``."""
    clear = np.array([segment_clearance(grid, a, b)[0] for a, b in zip(pts[:-1], pts[1:])])
    keep = [0]
    i = 0
    n = len(pts)
    while i < n - 1:
        j_best = i + 1
        floor = clear[i]
        for j in range(i + 2, n):
            floor = min(floor, clear[j - 1])
            need = min(target - slack, floor) - 1e-3
            if not grid.line_of_sight(pts[i], pts[j]):
                break
            if segment_clearance(grid, pts[i], pts[j])[0] >= need:
                j_best = j
        keep.append(j_best)
        i = j_best
    return pts[keep]
