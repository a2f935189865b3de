"""Key-node path optimisation (Xiao et al. 2022, Section 3.2.4), usable on any planner's path.

From the current key node P_s the path points P_{s+2}, P_{s+3}, ... are joined to P_s in turn;
at the first P_i whose segment P_s P_i is not free, P_{i-1} becomes a key node and the new
P_s. The start and the goal are always key nodes. Visibility is
:meth:`OccupancyGrid.line_of_sight`: exact, and without corner cutting it also refuses
to squeeze between two blocked cells that touch at a corner, so key nodes never cut through an
obstacle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from iacodwa_gym.maps import OccupancyGrid, segment_free_uw
from planners.grid import corner_vertices


def blocked_sums(cells: np.ndarray) -> np.ndarray:
    """Summed-area table of the blocked cells: ``sums[r, c]`` = blocked cells above-left of
    (r, c), shape (H + 1, W + 1); :func:`key_node_scan` uses it to skip obstacle-free boxes."""
    sums = np.zeros((cells.shape[0] + 1, cells.shape[1] + 1), dtype=np.int64)
    sums[1:, 1:] = np.cumsum(np.cumsum(cells, axis=0), axis=1)
    return sums


@njit(cache=True)
def _box_clear(sums: np.ndarray, u0: float, w0: float, u1: float, w1: float) -> bool:
    """Whether both points lie strictly inside cells and no cell of their bounding box of
    cells is blocked: then the segment between them is free (it stays inside the box)."""
    eps = 1e-9
    for x in (u0, w0, u1, w1):
        if abs(x - round(x)) < eps:
            return False  # on a grid line: the box test does not cover it
    c0, c1 = int(math.floor(min(u0, u1))), int(math.floor(max(u0, u1)))
    r0, r1 = int(math.floor(min(w0, w1))), int(math.floor(max(w0, w1)))
    if r0 < 0 or c0 < 0 or r1 >= sums.shape[0] - 1 or c1 >= sums.shape[1] - 1:
        return False
    return sums[r1 + 1, c1 + 1] - sums[r0, c1 + 1] - sums[r1 + 1, c0] + sums[r0, c0] == 0


@njit(cache=True)
def key_node_scan(
    cells: np.ndarray, sums: np.ndarray, uw: np.ndarray, corner_cutting: bool
) -> np.ndarray:
    """Indices of the key nodes of the polyline ``uw`` (grid coordinates), compiled: the
    scan of Section 3.2.4 (see the module docstring). ``sums``: :func:`blocked_sums` of
    ``cells``; a segment whose box of cells holds no obstacle needs no exact test."""
    n = uw.shape[0]
    keep = np.empty(n, dtype=np.int64)
    keep[0] = 0
    m = 1
    s = 0
    i = 2
    while i < n:
        u0, w0, u1, w1 = uw[s, 0], uw[s, 1], uw[i, 0], uw[i, 1]
        if _box_clear(sums, u0, w0, u1, w1) or segment_free_uw(
            cells, u0, w0, u1, w1, corner_cutting
        ):
            i += 1
            continue
        # Paper, Step 3: P_{i-1} is the key node. The new start is P_{i-1}, not P_i as
        # printed: the segment P_{i-1} P_i would otherwise never be checked.
        s = i - 1
        keep[m] = s
        m += 1
        i = s + 2
    if n > 1:
        keep[m] = n - 1
        m += 1
    return keep[:m]


@njit(cache=True)
def _shortest_through(
    cells: np.ndarray, nodes: np.ndarray, n_path: int, corner_cutting: bool
) -> np.ndarray:
    """Dijkstra from node 0 to node ``n_path - 1`` over straight segments in sight; the first
    ``n_path`` nodes are the input path, whose own segments count as joined even if not free.
    Sight is tested only for a segment that would shorten a tentative distance. Returns the
    node indices of the shortest route."""
    n = nodes.shape[0]
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    dist[0] = 0.0
    target = n_path - 1
    for _ in range(n):
        u = -1
        best = np.inf
        for i in range(n):
            if not done[i] and dist[i] < best:
                best = dist[i]
                u = i
        if u < 0 or u == target:
            break
        done[u] = True
        for v in range(n):
            if done[v]:
                continue
            d = best + math.hypot(nodes[v, 0] - nodes[u, 0], nodes[v, 1] - nodes[u, 1])
            if d >= dist[v]:
                continue
            own = u < n_path and v < n_path and abs(u - v) == 1
            if own or segment_free_uw(
                cells, nodes[u, 0], nodes[u, 1], nodes[v, 0], nodes[v, 1], corner_cutting
            ):
                dist[v] = d
                pred[v] = u
    m = 1
    k = target
    while k != 0:
        k = pred[k]
        m += 1
    order = np.empty(m, dtype=np.int64)
    k = target
    for i in range(m - 1, -1, -1):
        order[i] = k
        k = pred[k]
    return order


def key_node_indices(grid: OccupancyGrid, path: Any, corner_cutting: bool = False) -> np.ndarray:
    """Indices into ``path`` (an (N, 2) polyline in metres) of its key nodes."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"key_nodes: path must have shape (N, 2) in metres, got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("key_nodes: path must be finite")
    if len(p) == 0:
        return np.zeros(0, dtype=np.int64)
    uw = np.ascontiguousarray(grid.grid_coords(p))
    return key_node_scan(grid.cells, blocked_sums(grid.cells), uw, bool(corner_cutting))


def key_nodes(
    grid: OccupancyGrid, path: Any, corner_cutting: bool = False, refine: bool = False
) -> np.ndarray:
    """Key nodes of a polyline (metres): the shortened path, start and goal included.

    Args:
        grid: the map the path lives on.
        path: (N, 2) points in metres, e.g. the cell centres of a grid path.
        corner_cutting: whether squeezing between diagonally touching blocked cells is allowed.
        refine: repeat the procedure on its own output until no node is dropped (the paper
            applies it once).

    Returns:
        (K, 2) key nodes in metres, a subsequence of ``path``; consecutive key nodes see each
        other (unless the input path itself was not free there), so the result is never
        longer than ``path``.
    """
    p = np.asarray(path, dtype=float)
    idx = key_node_indices(grid, p, corner_cutting)
    out = p[idx]
    while refine and len(out) > 2:
        nxt = out[key_node_indices(grid, out, corner_cutting)]
        if len(nxt) == len(out):
            break
        out = nxt
    return out


@njit(cache=True)
def _near_corners(uw: np.ndarray, corners: np.ndarray, h: int, w: int, margin: int) -> np.ndarray:
    """Which corners (u, w) touch a cell within ``margin`` cells of the polyline ``uw``: the
    cells the path passes (sampled every quarter cell), dilated by the margin."""
    tube = np.zeros((h + 2, w + 2), dtype=np.bool_)  # padded by one cell
    for i in range(uw.shape[0] - 1):
        du, dw = uw[i + 1, 0] - uw[i, 0], uw[i + 1, 1] - uw[i, 1]
        n = max(int(math.ceil(max(abs(du), abs(dw)) * 4.0)), 1)
        for k in range(n + 1):
            r = min(max(int(math.floor(uw[i, 1] + dw * k / n)), 0), h - 1)
            c = min(max(int(math.floor(uw[i, 0] + du * k / n)), 0), w - 1)
            for rr in range(max(r - margin, 0), min(r + margin, h - 1) + 1):
                for cc in range(max(c - margin, 0), min(c + margin, w - 1) + 1):
                    tube[rr + 1, cc + 1] = True
    near = np.zeros(corners.shape[0], dtype=np.bool_)
    for j in range(corners.shape[0]):
        ku, kw = int(corners[j, 0]), int(corners[j, 1])
        # Vertex (ku, kw) touches cells rows kw-1..kw, cols ku-1..ku (padded: kw..kw+1, ...).
        near[j] = tube[kw, ku] or tube[kw, ku + 1] or tube[kw + 1, ku] or tube[kw + 1, ku + 1]
    return near


def taut_path(
    grid: OccupancyGrid,
    path: Any,
    corner_cutting: bool = False,
    margin: int = 1,
    corners: np.ndarray | None = None,
) -> np.ndarray:
    """Pull a free polyline taut over the obstacle corners near it (an extension, not in the
    article).

    Builds the visibility graph of the path's own points and the obstacles' convex corners
    (:func:`planners.grid.corner_vertices`) lying on cells within ``margin`` cells of
    the path, and returns its shortest path from the first to the last point. Key nodes through
    cell centres cannot bend exactly at an obstacle's corner; this moves the bends there.

    Args:
        grid: the map.
        path: (N, 2) free polyline in metres.
        corner_cutting: as in :func:`key_nodes`.
        margin: cells around the path whose corners are candidates (>= 0).
        corners: ``corner_vertices(grid.cells, corner_cutting)``, if the caller has it
            (a planner that pulls many paths taut on one map computes it once).

    Returns:
        (K, 2) polyline in metres, never longer than ``path``, same ends.
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"taut_path: path must have shape (N, 2) in metres, got {p.shape}")
    if margin < 0:
        raise ValueError(f"taut_path: margin must be >= 0 cells, got {margin}")
    if len(p) < 3:
        return p.copy()
    uw = np.ascontiguousarray(grid.grid_coords(p))
    if corners is None:
        corners = corner_vertices(grid.cells, corner_cutting)
    near = _near_corners(uw, np.ascontiguousarray(corners), grid.shape[0], grid.shape[1], margin)
    nodes = np.ascontiguousarray(np.concatenate([uw, corners[near]]))
    # The input's own segments are kept even if not free, so a route always exists.
    order = _shortest_through(grid.cells, nodes, len(p), bool(corner_cutting))
    out_uw = nodes[order]
    x = grid.origin[0] + out_uw[:, 0] * grid.resolution
    y = grid.origin[1] + (grid.height - out_uw[:, 1]) * grid.resolution
    out = np.stack([x, y], axis=1)
    out[0], out[-1] = p[0], p[-1]
    return out
