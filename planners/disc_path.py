"""Exact shortest path for a disc robot of radius r among the grid's blocked cells.

A disc of radius r fits where its centre keeps a distance of at least r from every blocked
cell (and from the map's edge): the free space shrunk by r, whose boundary is made of straight
edges and quarter circles of radius r around the obstacles' convex corners. A shortest path
in it runs along common tangents of those circles and along their arcs (the tangent graph).
This module builds that graph and searches it, so the length is exact up to the arc check's
sampling (one degree): the reference a robot with a body can actually drive, where the
point-robot ``visibility`` path is one it cannot. Like ``visibility`` it is a reference, not a
fast planner: it tests the tangents of every pair of corners, O(C^2) for C convex corners
(about 1 s on Moving AI's random-64-64-20, 0.03 s on a 32x32 room map).

Coordinates inside are grid units (u along the columns, w along the rows from the top, cell
(row, col) covering u in [col, col + 1], w in [row, row + 1]); :func:`disc_shortest_path`
takes and returns metres.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import OccupancyGrid

_EPS = 1e-7  # clearance tolerance, cells
_ARC_STEP = math.radians(1.0)


# --------------------------------------------------------------------- clearance tests
@njit(cache=True)
def _point_box_d2(px: float, py: float, u0: float, w0: float) -> float:
    dx = max(u0 - px, 0.0, px - (u0 + 1.0))
    dy = max(w0 - py, 0.0, py - (w0 + 1.0))
    return dx * dx + dy * dy


@njit(cache=True)
def _point_segment_d2(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    vx, vy = bx - ax, by - ay
    L2 = vx * vx + vy * vy
    t = 0.0 if L2 == 0.0 else min(1.0, max(0.0, ((px - ax) * vx + (py - ay) * vy) / L2))
    dx, dy = ax + t * vx - px, ay + t * vy - py
    return dx * dx + dy * dy


@njit(cache=True)
def _segment_hits_box(ax: float, ay: float, bx: float, by: float, u0: float, w0: float) -> bool:
    """Whether segment a-b meets the closed unit box at (u0, w0) (Liang-Barsky clipping)."""
    t0, t1 = 0.0, 1.0
    dx, dy = bx - ax, by - ay
    for k in range(4):
        if k == 0:
            p, q = -dx, ax - u0
        elif k == 1:
            p, q = dx, u0 + 1.0 - ax
        elif k == 2:
            p, q = -dy, ay - w0
        else:
            p, q = dy, w0 + 1.0 - ay
        if p == 0.0:
            if q < 0.0:
                return False
        else:
            t = q / p
            if p < 0.0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
            if t0 > t1:
                return False
    return True


@njit(cache=True)
def _segment_box_d2(ax: float, ay: float, bx: float, by: float, u0: float, w0: float) -> float:
    if _segment_hits_box(ax, ay, bx, by, u0, w0):
        return 0.0
    d = min(_point_box_d2(ax, ay, u0, w0), _point_box_d2(bx, by, u0, w0))
    for k in range(4):
        cu, cw = u0 + float(k % 2), w0 + float(k // 2)
        d = min(d, _point_segment_d2(cu, cw, ax, ay, bx, by))
    return d


@njit(cache=True)
def _segment_clear(cells: np.ndarray, ax: float, ay: float, bx: float, by: float, r: float) -> bool:
    """Whether every point of segment a-b is at least r from every blocked cell and the edge."""
    h, w = cells.shape
    lim = r - _EPS
    if min(ax, bx) < lim or min(ay, by) < lim or max(ax, bx) > w - lim or max(ay, by) > h - lim:
        return False
    r2 = lim * lim
    row0 = max(0, int(math.floor(min(ay, by) - r)))
    row1 = min(h - 1, int(math.floor(max(ay, by) + r)))
    dx, dy = bx - ax, by - ay
    for row in range(row0, row1 + 1):
        # Columns the segment, widened by r, can reach within this row's band.
        lo, hi = row - r, row + 1.0 + r
        if abs(dy) < 1e-12:
            u_lo, u_hi = min(ax, bx), max(ax, bx)
        else:
            ta = min(1.0, max(0.0, (lo - ay) / dy))
            tb = min(1.0, max(0.0, (hi - ay) / dy))
            ua, ub = ax + ta * dx, ax + tb * dx
            u_lo, u_hi = min(ua, ub), max(ua, ub)
        c0 = max(0, int(math.floor(u_lo - r)))
        c1 = min(w - 1, int(math.floor(u_hi + r)))
        for col in range(c0, c1 + 1):
            if cells[row, col] and _segment_box_d2(ax, ay, bx, by, float(col), float(row)) < r2:
                return False
    return True


@njit(cache=True)
def _arc_clear(cells: np.ndarray, cx: float, cy: float, r: float, a0: float, sweep: float) -> bool:
    """Whether the arc of radius r about (cx, cy) from angle a0 over ``sweep`` radians (signed)
    keeps r from every blocked cell, sampled every degree."""
    h, w = cells.shape
    n = max(1, int(math.ceil(abs(sweep) / _ARC_STEP)))
    lim = r * (1.0 - 1e-4)  # a chord between samples comes r (1 - cos 0.5 deg) closer
    k = int(math.ceil(r)) + 1
    for i in range(n + 1):
        a = a0 + sweep * i / n
        px, py = cx + r * math.cos(a), cy + r * math.sin(a)
        if px < lim or py < lim or px > w - lim or py > h - lim:
            return False
        pr, pc = int(math.floor(py)), int(math.floor(px))
        for row in range(max(0, pr - k), min(h, pr + k + 1)):
            for col in range(max(0, pc - k), min(w, pc + k + 1)):
                if cells[row, col] and _point_box_d2(px, py, float(col), float(row)) < lim * lim:
                    return False
    return True


# --------------------------------------------------------------------- the tangent graph
def _circle_centres(cells: np.ndarray) -> np.ndarray:
    """Grid vertices a disc can wrap: exactly one blocked cell of the four around them, or two
    diagonally opposite ones (the map's outside counts as blocked)."""
    p = np.pad(cells, 1, constant_values=True)
    nw, ne, sw, se = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    count = nw.astype(int) + ne + sw + se
    keep = (count == 1) | ((count == 2) & ((nw & se) | (ne & sw)))
    kw, ku = np.nonzero(keep)
    return np.stack([ku, kw], axis=1).astype(float)


@njit(cache=True)
def _tangents(
    cells: np.ndarray, ends: np.ndarray, centres: np.ndarray, r: float
) -> tuple[np.ndarray, np.ndarray]:
    """Every free tangent segment between the two end points and the circles.

    Returns (entities, points): rows (entity_a, entity_b) with -1 for the start, -2 for the
    goal, else a circle index; and rows (ax, ay, bx, by), the segment from a to b (the caller
    adds the way back).
    """
    n = centres.shape[0]
    cap = 4096
    ents = np.empty((cap, 2), dtype=np.int64)
    pts = np.empty((cap, 4))
    m = 0
    cand = np.empty((4, 4))
    for i in range(-2, n):
        for j in range(i + 1, n):
            nc = 0
            if i < 0 and j < 0:  # goal (i = -2) - start (j = -1)
                cand[0] = (ends[1, 0], ends[1, 1], ends[0, 0], ends[0, 1])
                nc = 1
            elif i < 0:  # end point - circle j
                sx, sy = ends[-1 - i, 0], ends[-1 - i, 1]
                cx, cy = centres[j, 0], centres[j, 1]
                dx, dy = sx - cx, sy - cy
                d = math.hypot(dx, dy)
                if d <= r:
                    continue
                base = math.atan2(dy, dx)
                off = math.acos(r / d)
                for s in (-1.0, 1.0):
                    a = base + s * off
                    cand[nc] = (sx, sy, cx + r * math.cos(a), cy + r * math.sin(a))
                    nc += 1
            else:  # circle i - circle j
                ax, ay = centres[i, 0], centres[i, 1]
                bx, by = centres[j, 0], centres[j, 1]
                dx, dy = bx - ax, by - ay
                d = math.hypot(dx, dy)
                if d < 1e-12:
                    continue
                nx, ny = -dy / d * r, dx / d * r
                cand[0] = (ax + nx, ay + ny, bx + nx, by + ny)
                cand[1] = (ax - nx, ay - ny, bx - nx, by - ny)
                nc = 2
                if d > 2.0 * r:
                    base = math.atan2(dy, dx)
                    off = math.acos(2.0 * r / d)
                    for s in (-1.0, 1.0):
                        a = base + s * off
                        ux, uy = math.cos(a), math.sin(a)
                        cand[nc] = (ax + r * ux, ay + r * uy, bx - r * ux, by - r * uy)
                        nc += 1
            for k in range(nc):
                if not _segment_clear(cells, cand[k, 0], cand[k, 1], cand[k, 2], cand[k, 3], r):
                    continue
                if m == cap:
                    cap *= 2
                    e2 = np.empty((cap, 2), dtype=np.int64)
                    p2 = np.empty((cap, 4))
                    e2[:m] = ents[:m]
                    p2[:m] = pts[:m]
                    ents, pts = e2, p2
                ents[m, 0], ents[m, 1] = i, j
                pts[m] = cand[k]
                m += 1
    return ents[:m], pts[:m]


def _orientation(centre: np.ndarray, point: np.ndarray, direction: np.ndarray) -> int:
    """+1 if a path through ``point`` along ``direction`` goes anticlockwise about ``centre``."""
    v = point - centre
    return 1 if v[0] * direction[1] - v[1] * direction[0] > 0 else -1


def disc_shortest_path(
    grid: OccupancyGrid, start: Any, goal: Any, radius: float
) -> tuple[np.ndarray | None, float, str]:
    """Shortest path for a disc of ``radius`` metres from ``start`` to ``goal`` (metres).

    Returns (path, length, message): the path as an (N, 2) polyline in metres with its arcs
    drawn every 5 degrees, and its exact length (arcs as arcs); (None, inf, why) if the disc
    does not fit at the start or the goal or cannot get through.
    """
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"disc_shortest_path: radius must be > 0 metres, got {radius}")
    cells = np.ascontiguousarray(grid.cells)
    r = float(radius) / grid.resolution
    ends = np.ascontiguousarray(grid.grid_coords(np.array([start, goal], dtype=float)))
    for name, e in (("start", ends[0]), ("goal", ends[1])):
        if not _segment_clear(cells, e[0], e[1], e[0], e[1], r):
            return None, math.inf, f"a disc of radius {radius} m does not fit at the {name}"
    centres = _circle_centres(cells)
    ents, segs = _tangents(cells, ends, np.ascontiguousarray(centres), r)

    # Nodes: 0 start, 1 goal, then (circle, orientation, angle) tangent points.
    node_of: dict[tuple[int, int, float], int] = {}
    on_circle: dict[tuple[int, int], list[tuple[float, int]]] = {}
    xy = [ends[0], ends[1]]

    def node(ent: int, p: np.ndarray, o: int) -> int:
        if ent < 0:
            return -1 - ent  # -1 -> 0 (start), -2 -> 1 (goal)
        ang = math.atan2(p[1] - centres[ent, 1], p[0] - centres[ent, 0])
        key = (ent, o, round(ang, 9))
        if key not in node_of:
            node_of[key] = len(xy)
            xy.append(p)
            on_circle.setdefault((ent, o), []).append((ang, node_of[key]))
        return node_of[key]

    src, dst, wgt, arcs = [], [], [], {}
    for (ea, eb), s in zip(ents, segs):
        a, b = s[:2], s[2:]
        d = b - a
        length = float(np.hypot(*d))
        oa = _orientation(centres[ea], a, d) if ea >= 0 else 0
        ob = _orientation(centres[eb], b, d) if eb >= 0 else 0
        # a -> b, and b -> a travelled the other way round both circles.
        for p, q, ep, eq, op, oq in ((a, b, ea, eb, oa, ob), (b, a, eb, ea, -ob, -oa)):
            src.append(node(ep, p, op))
            dst.append(node(eq, q, oq))
            wgt.append(length)
    for (ent, o), items in on_circle.items():
        items.sort()
        if len(items) < 2:
            continue
        cx, cy = centres[ent]
        for k in range(len(items)):
            (a0, n0), (a1, n1) = items[k], items[(k + 1) % len(items)]
            sweep = (a1 - a0) % (2.0 * math.pi)
            if o < 0:  # clockwise: from n1 back to n0
                a0, n0, a1, n1 = a1, n1, a0, n0
                sweep = -sweep
            if abs(sweep) < 1e-12 or not _arc_clear(cells, cx, cy, r, a0, sweep):
                continue
            src.append(n0)
            dst.append(n1)
            wgt.append(r * abs(sweep))
            arcs[(n0, n1)] = (ent, a0, sweep)
    n = len(xy)
    adj = csr_matrix(
        (np.maximum(np.array(wgt, dtype=float), 1e-300), (np.array(src), np.array(dst))),
        shape=(n, n),
    )
    dist, pred = dijkstra(adj, directed=True, indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        return None, math.inf, f"no route for a disc of radius {radius} m"
    order = [1]
    while order[-1] != 0:
        order.append(int(pred[order[-1]]))
    order.reverse()
    pts = [xy[0]]
    for p, q in zip(order[:-1], order[1:]):
        if (p, q) in arcs:
            ent, a0, sweep = arcs[(p, q)]
            k = max(1, int(math.ceil(abs(sweep) / math.radians(5.0))))
            ang = a0 + sweep * np.arange(1, k + 1) / k
            pts += list(centres[ent] + r * np.stack([np.cos(ang), np.sin(ang)], axis=1))
        else:
            pts.append(xy[q])
    uw = np.array(pts)
    x = grid.origin[0] + uw[:, 0] * grid.resolution
    y = grid.origin[1] + (grid.height - uw[:, 1]) * grid.resolution
    return np.stack([x, y], axis=1), float(dist[1]) * grid.resolution, ""
