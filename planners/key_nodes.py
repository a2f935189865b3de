"""Key-node path optimisation (Xiao et al. 2022, Section 3.2.4), usable on any planner's path.

From the current key node P_s the path points P_{s+2}, P_{s+3}, ... are joined to P_s in turn;
at the first P_i whose segment P_s P_i is not free, P_{i-1} becomes a key node and the new
P_s. The start and the goal are always key nodes. Visibility is
:meth:`OccupancyGrid.line_of_sight`: exact, and without corner cutting it also refuses
to squeeze between two blocked cells that touch at a corner, so key nodes never cut through an
obstacle.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import OccupancyGrid, segment_free_uw
from planners.grid_search import _visibility_edges, corner_vertices


@njit(cache=True)
def _greedy(cells: np.ndarray, uw: np.ndarray, corner_cutting: bool) -> np.ndarray:
    n = uw.shape[0]
    keep = np.empty(n, dtype=np.int64)
    keep[0] = 0
    m = 1
    s = 0
    i = 2
    while i < n:
        if segment_free_uw(cells, uw[s, 0], uw[s, 1], uw[i, 0], uw[i, 1], corner_cutting):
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
    return _greedy(grid.cells, uw, bool(corner_cutting))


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


def taut_path(
    grid: OccupancyGrid, path: Any, corner_cutting: bool = False, margin: int = 1
) -> np.ndarray:
    """Pull a free polyline taut over the obstacle corners near it (an extension, not in the
    article).

    Builds the visibility graph of the path's own points and the obstacles' convex corners
    (:func:`planners.grid_search.corner_vertices`) lying on cells within ``margin`` cells of
    the path, and returns its shortest path from the first to the last point. Key nodes through
    cell centres cannot bend exactly at an obstacle's corner; this moves the bends there.

    Args:
        grid: the map.
        path: (N, 2) free polyline in metres.
        corner_cutting: as in :func:`key_nodes`.
        margin: cells around the path whose corners are candidates (>= 0).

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
    uw = grid.grid_coords(p)
    h, w = grid.shape
    # Cells the path passes, sampled every quarter cell, dilated by the margin.
    seg = np.diff(uw, axis=0)
    n_sub = np.maximum(np.ceil(np.abs(seg).max(axis=1) * 4).astype(int), 1)
    samples = np.concatenate(
        [uw[i] + seg[i] * np.linspace(0, 1, n + 1)[:, None] for i, n in enumerate(n_sub)]
    )
    tube = np.zeros((h, w), dtype=bool)
    r = np.clip(np.floor(samples[:, 1]).astype(int), 0, h - 1)
    c = np.clip(np.floor(samples[:, 0]).astype(int), 0, w - 1)
    tube[r, c] = True
    if margin > 0:
        tube = ndimage.binary_dilation(tube, iterations=margin, structure=np.ones((3, 3), bool))
    corners = corner_vertices(grid.cells, corner_cutting)
    ku = corners[:, 0].astype(int)
    kw = corners[:, 1].astype(int)
    tpad = np.pad(tube, 1)
    # Vertex (ku, kw) touches cells rows kw-1..kw, cols ku-1..ku (padded: kw..kw+1, ku..ku+1).
    near = tpad[kw, ku] | tpad[kw, ku + 1] | tpad[kw + 1, ku] | tpad[kw + 1, ku + 1]
    nodes = np.ascontiguousarray(np.concatenate([uw, corners[near]]))
    ii, jj, ww = _visibility_edges(grid.cells, nodes, bool(corner_cutting))
    # The input's own segments are kept even if not free, so a route always exists.
    k = np.arange(len(p) - 1)
    ii = np.concatenate([ii, k])
    jj = np.concatenate([jj, k + 1])
    ww = np.concatenate([ww, np.hypot(*seg.T)])
    n = len(nodes)
    adj = csr_matrix((np.maximum(ww, 1e-300), (ii, jj)), shape=(n, n))
    _, pred = dijkstra(adj, directed=False, indices=0, return_predecessors=True)
    order = [len(p) - 1]
    while order[-1] != 0:
        order.append(int(pred[order[-1]]))
    out_uw = nodes[order[::-1]]
    x = grid.origin[0] + out_uw[:, 0] * grid.resolution
    y = grid.origin[1] + (grid.height - out_uw[:, 1]) * grid.resolution
    out = np.stack([x, y], axis=1)
    out[0], out[-1] = p[0], p[-1]
    return out
