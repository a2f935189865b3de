"""Grid search baselines: A* (8-connected), Theta* (any-angle) and the exact any-angle
shortest path on a visibility graph.

All planners take an :class:`~iacodwa_gym.maps.OccupancyGrid` and a start and goal in metres,
and return a :class:`~planners.base.PlanResult`; "no path" is a status, never an exception.

Move model: a cell has up to eight neighbours; straight moves cost one cell side, diagonal moves
sqrt(2). Without corner cutting (the default) a diagonal move needs both orthogonally adjacent
cells free, as in the Moving AI benchmarks; with ``corner_cutting=True`` it needs only its two
end cells free, as in the ACO literature's MATLAB codes.

Line of sight is :meth:`OccupancyGrid.line_of_sight` (exact; numba kernel
:func:`~iacodwa_gym.maps.segment_free_uw`). Without corner cutting a segment may not pass through
a grid vertex where two diagonally opposite cells are blocked: the any-angle analogue of the
forbidden diagonal move.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import NEIGHBOUR_COSTS, OccupancyGrid, segment_free_uw
from iacodwa_gym.validation import ConfigError, check_bool, check_number
from planners.base import PlanResult, PlanStatus, failed_result, found_result, validate_query
from planners.disc_path import disc_shortest_path
from planners.grid import cell_of, cells_to_polyline, corner_vertices, neighbour_table
from planners.key_nodes import key_nodes

SQRT2 = math.sqrt(2.0)
_EPS = 1e-9


@njit(cache=True)
def _less(f: np.ndarray, h: np.ndarray, a: int, b: int) -> bool:
    return f[a] < f[b] or (f[a] == f[b] and h[a] < h[b])


@njit(cache=True)
def _sift_up(heap: np.ndarray, pos: np.ndarray, f: np.ndarray, h: np.ndarray, i: int) -> None:
    v = heap[i]
    while i > 0:
        parent = (i - 1) // 2
        u = heap[parent]
        if not _less(f, h, v, u):
            break
        heap[i] = u
        pos[u] = i
        i = parent
    heap[i] = v
    pos[v] = i


@njit(cache=True)
def _pop(heap: np.ndarray, pos: np.ndarray, f: np.ndarray, h: np.ndarray, size: int) -> int:
    """Remove and return the top of a heap holding ``size`` entries."""
    top = heap[0]
    pos[top] = -2  # closed
    size -= 1
    if size == 0:
        return top
    v = heap[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(f, h, heap[c + 1], heap[c]):
            c += 1
        if not _less(f, h, heap[c], v):
            break
        heap[i] = heap[c]
        pos[heap[i]] = i
        i = c
    heap[i] = v
    pos[v] = i
    return top


@njit(cache=True)
def _search(
    nbr: np.ndarray,
    step_cost: np.ndarray,
    cells: np.ndarray,
    s: int,
    t: int,
    any_angle: bool,
    corner_cutting: bool,
) -> np.ndarray:
    """A* (``any_angle=False``, octile heuristic) or Theta* (Euclidean heuristic); returns the
    parent array (-1 for cells never reached; ``parent[s] == s``)."""
    n = nbr.shape[0]
    width = cells.shape[1]
    g = np.full(n, np.inf)
    f = np.full(n, np.inf)
    hh = np.zeros(n)
    parent = np.full(n, -1, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)  # -1 never queued, -2 closed, else heap index
    heap = np.empty(n, dtype=np.int64)
    tr = t // width
    tc = t % width
    g[s] = 0.0
    parent[s] = s
    dr = abs(s // width - tr)
    dc = abs(s % width - tc)
    if any_angle:
        hh[s] = math.sqrt(dr * dr + dc * dc)
    else:
        hh[s] = (SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)
    f[s] = hh[s]
    heap[0] = s
    pos[s] = 0
    size = 1
    while size > 0:
        u = _pop(heap, pos, f, hh, size)
        size -= 1
        if u == t:
            break
        p = parent[u]
        pr = p // width
        pc = p % width
        for k in range(8):
            v = nbr[u, k]
            if v < 0 or pos[v] == -2:
                continue
            vr = v // width
            vc = v % width
            if (
                any_angle
                and p != u
                and segment_free_uw(cells, pc + 0.5, pr + 0.5, vc + 0.5, vr + 0.5, corner_cutting)
            ):
                ng = g[p] + math.sqrt((vr - pr) ** 2 + (vc - pc) ** 2)
                np_ = p
            else:
                ng = g[u] + step_cost[k]
                np_ = u
            if ng < g[v] - 1e-12:
                g[v] = ng
                parent[v] = np_
                if pos[v] == -1:
                    dr = abs(vr - tr)
                    dc = abs(vc - tc)
                    if any_angle:
                        hh[v] = math.sqrt(dr * dr + dc * dc)
                    else:
                        hh[v] = (SQRT2 - 1.0) * min(dr, dc) + max(dr, dc)
                    f[v] = ng + hh[v]
                    heap[size] = v
                    pos[v] = size
                    size += 1
                    _sift_up(heap, pos, f, hh, size - 1)
                else:
                    f[v] = ng + hh[v]
                    _sift_up(heap, pos, f, hh, pos[v])
    return parent


def _trace(parent: np.ndarray, s: int, t: int) -> np.ndarray:
    if parent[t] < 0:
        return np.zeros(0, dtype=np.int64)
    out = [t]
    while out[-1] != s:
        out.append(int(parent[out[-1]]))
    return np.array(out[::-1], dtype=np.int64)


# --------------------------------------------------------------------- A* and Theta*
@dataclass(frozen=True)
class GridSearchConfig:
    """Options of A* and Theta*.

    Attributes:
        corner_cutting: allow diagonal moves past a blocked corner cell.
        key_nodes: shorten the path with the key-node strategy (Section 3.2.4).
    """

    corner_cutting: bool = False
    key_nodes: bool = False

    def __post_init__(self) -> None:
        check_bool(type(self).__name__, "corner_cutting", self.corner_cutting, error=ConfigError)
        check_bool(type(self).__name__, "key_nodes", self.key_nodes, error=ConfigError)


class _GridSearch:
    any_angle = False

    def __init__(self, config: GridSearchConfig | None = None) -> None:
        self.config = GridSearchConfig() if config is None else config
        if not isinstance(self.config, GridSearchConfig):
            raise TypeError(f"config must be a GridSearchConfig, got {type(config).__name__}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config})"

    def plan(self, grid: OccupancyGrid, start: Any, goal: Any) -> PlanResult:
        """Plan from ``start`` to ``goal`` (metres) on ``grid``."""
        t0 = time.perf_counter()
        cc = self.config.corner_cutting
        pts, failed = validate_query(grid, start, goal, corner_cutting=cc)
        if failed is not None:
            return failed_result(failed, t0)
        s_pt, g_pt = pts
        cells_rc = grid_search_cells(grid, s_pt, g_pt, cc, self.any_angle)
        if cells_rc is None:  # unreachable despite the connectivity check: cannot happen
            return failed_result(
                PlanResult(PlanStatus.NO_PATH, message="search exhausted", corner_cutting=cc), t0
            )
        path = cells_to_polyline(grid, cells_rc, s_pt, g_pt)
        keys = None
        if self.config.key_nodes:
            keys = key_nodes(grid, path, corner_cutting=cc)
            path = keys
        return found_result(path, t0, cc, grid_path=cells_rc, key_nodes=keys)


def grid_search_cells(
    grid: OccupancyGrid,
    start: np.ndarray,
    goal: np.ndarray,
    corner_cutting: bool = False,
    any_angle: bool = False,
) -> np.ndarray | None:
    """Cells (row, col) of an A* (or Theta*, ``any_angle=True``) path between the cells
    containing world points ``start`` and ``goal``; None if unreachable.

    For Theta* consecutive cells are the path's vertices (joined by line of sight), not
    neighbours.
    """
    h, w = grid.shape
    sr, sc = cell_of(grid, start)
    tr, tc = cell_of(grid, goal)
    s = sr * w + sc
    t = tr * w + tc
    if s == t:
        return np.array([[sr, sc]], dtype=np.int64)
    nbr = neighbour_table(grid.cells, corner_cutting)
    parent = _search(nbr, NEIGHBOUR_COSTS, grid.cells, s, t, any_angle, corner_cutting)
    flat = _trace(parent, s, t)
    if len(flat) == 0:
        return None
    return np.stack([flat // w, flat % w], axis=1)


class AStar(_GridSearch):
    """A* on the 8-connected grid with the octile heuristic (optimal for that move model)."""

    any_angle = False


class ThetaStar(_GridSearch):
    """Basic Theta* (Nash et al. 2007): A* whose cells may take their grandparent as parent
    where line of sight allows; any-angle, never longer than the 8-connected optimum."""

    any_angle = True


# --------------------------------------------------------------------- visibility graph
@dataclass(frozen=True)
class VisibilityConfig:
    """Options of the visibility-graph planner.

    Attributes:
        corner_cutting: allow squeezing between two blocked cells touching at a corner.
        radius: metres; > 0 plans for a disc of that radius instead of a point (the exact
            shortest path whose every point keeps ``radius`` from obstacles and the map's
            edge, :mod:`planners.disc_path`; ``corner_cutting`` is then moot).
    """

    corner_cutting: bool = False
    radius: float = 0.0

    def __post_init__(self) -> None:
        check_bool(type(self).__name__, "corner_cutting", self.corner_cutting, error=ConfigError)
        check_number(type(self).__name__, "radius", self.radius, low=0.0, error=ConfigError)


@njit(cache=True)
def _visibility_edges(
    cells: np.ndarray, nodes: np.ndarray, corner_cutting: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = nodes.shape[0]
    cap = 1024
    ii = np.empty(cap, dtype=np.int64)
    jj = np.empty(cap, dtype=np.int64)
    ww = np.empty(cap)
    m = 0
    for i in range(n):
        for j in range(i + 1, n):
            if segment_free_uw(
                cells, nodes[i, 0], nodes[i, 1], nodes[j, 0], nodes[j, 1], corner_cutting
            ):
                if m == cap:
                    cap *= 2
                    ii2 = np.empty(cap, dtype=np.int64)
                    jj2 = np.empty(cap, dtype=np.int64)
                    ww2 = np.empty(cap)
                    ii2[:m] = ii[:m]
                    jj2[:m] = jj[:m]
                    ww2[:m] = ww[:m]
                    ii, jj, ww = ii2, jj2, ww2
                ii[m] = i
                jj[m] = j
                ww[m] = math.hypot(nodes[i, 0] - nodes[j, 0], nodes[i, 1] - nodes[j, 1])
                m += 1
    return ii[:m], jj[:m], ww[:m]


def visibility_graph(
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    corner_cutting: bool = False,
    extra: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The visibility graph of ``start`` (node 0), ``goal`` (node 1), the points ``extra``
    ((K, 2) grid coordinates (u, w), if any) and the obstacles' convex corners: (nodes (u, w)
    in cells, edge ends i, j, edge lengths in cells)."""
    ends = grid.grid_coords(np.array([start, goal], dtype=float))
    parts = [ends] + ([] if extra is None else [extra])
    nodes = np.ascontiguousarray(
        np.concatenate(parts + [corner_vertices(grid.cells, corner_cutting)]), dtype=float
    )
    ii, jj, ww = _visibility_edges(grid.cells, nodes, corner_cutting)
    return nodes, ii, jj, ww


def fewest_bends(grid: OccupancyGrid, start: Any, goal: Any, corner_cutting: bool = False) -> int:
    """The fewest bends (segments - 1) of any collision-free polyline from ``start`` to
    ``goal`` (metres) that bends only at the centre or the four quarter points of a free cell
    or at an obstacle's convex corner, at any length: a breadth-first search over the
    straight segments between those points (exact line of sight). The article's key nodes
    lie on cell centres and taut paths bend at corners, so no IACO path bends fewer times.
    A bend under 10 degrees is no turn for ``count_turns``, so this bounds turns only
    approximately. -1: no such polyline reaches the goal."""
    rows, cols = np.nonzero(~grid.cells)
    offsets = ((0.5, 0.5), (0.25, 0.25), (0.25, 0.75), (0.75, 0.25), (0.75, 0.75))
    lattice = np.concatenate([np.stack([cols + du, rows + dw], axis=1) for du, dw in offsets])
    nodes, ii, jj, _ = visibility_graph(grid, start, goal, corner_cutting, extra=lattice)
    n = len(nodes)
    hops = dijkstra(
        csr_matrix((np.ones(len(ii)), (ii, jj)), shape=(n, n)),
        directed=False,
        indices=0,
        unweighted=True,
    )[1]
    return int(hops) - 1 if np.isfinite(hops) else -1


def turns_front(
    grid: OccupancyGrid, start: Any, goal: Any, corner_cutting: bool, max_turns: int = 12
) -> dict[int, float]:
    """Trade-off between turns and length among the paths that bend at obstacle corners (the
    taut paths an any-angle planner or IACO's key nodes return): for each number of turns k,
    the shortest such path with exactly k bends of 10 degrees or more (the count_turns
    threshold; count_turns also merges bends of one sign less than 0.3 m apart, which no two
    corners or cell centres are on grids of 0.5 m cells or larger), if it is shorter than
    every such path with fewer; the smallest key is the fewest turns of any such path. Exact
    for these paths (a label-setting search over (node, previous node, turns) on the
    visibility graph); a path that bends in open space could have fewer turns, so for paths
    in general it is an upper bound on the fewest turns, not a proof."""
    nodes, ii, jj, ww = visibility_graph(grid, start, goal, corner_cutting)
    adj: dict[int, list[tuple[int, float]]] = {}
    for a, b, w in zip(ii.tolist(), jj.tolist(), ww.tolist()):
        adj.setdefault(a, []).append((b, w))
        adj.setdefault(b, []).append((a, w))
    threshold = math.radians(10.0)
    front: dict[int, float] = {}
    heap: list[tuple[float, int, int, int]] = [(0.0, 0, 0, -1)]
    seen: set[tuple[int, int, int]] = set()
    while heap:
        d, k, v, prev = heapq.heappop(heap)
        if (k, v, prev) in seen:
            continue
        seen.add((k, v, prev))
        if v == 1:
            if all(k < kk for kk in front):
                front[k] = d * grid.resolution
            continue
        for w, length in adj.get(v, []):
            if w == prev:
                continue
            kk = k
            if prev >= 0:
                a, b = nodes[v] - nodes[prev], nodes[w] - nodes[v]
                kk += abs(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)) >= threshold
            if kk <= max_turns and (kk, w, v) not in seen:
                heapq.heappush(heap, (d + length, kk, w, v))
    return dict(sorted(front.items()))


class VisibilityGraph:
    """Exact any-angle shortest path: Dijkstra on the visibility graph of the start, the goal
    and the obstacles' convex corners (:func:`corner_vertices`), joined by exact line of sight.

    A reference for the other planners, not a fast one: it tests every pair of nodes,
    O(V^2) line-of-sight checks.
    """

    def __init__(self, config: VisibilityConfig | None = None) -> None:
        self.config = VisibilityConfig() if config is None else config
        if not isinstance(self.config, VisibilityConfig):
            raise TypeError(f"config must be a VisibilityConfig, got {type(config).__name__}")

    def __repr__(self) -> str:
        return f"VisibilityGraph({self.config})"

    def plan(self, grid: OccupancyGrid, start: Any, goal: Any) -> PlanResult:
        """Plan from ``start`` to ``goal`` (metres) on ``grid``."""
        t0 = time.perf_counter()
        cc = self.config.corner_cutting
        pts, failed = validate_query(grid, start, goal, corner_cutting=cc)
        if failed is not None:
            return failed_result(failed, t0)
        s_pt, g_pt = pts
        if self.config.radius > 0:
            return self._plan_disc(grid, s_pt, g_pt, t0)
        nodes, ii, jj, ww = visibility_graph(grid, s_pt, g_pt, cc)
        n = len(nodes)
        # Tiny positive floor: csgraph treats explicit zeros as missing edges.
        adj = csr_matrix((np.maximum(ww, 1e-300), (ii, jj)), shape=(n, n))
        dist, pred = dijkstra(adj, directed=False, indices=0, return_predecessors=True)
        if not math.isfinite(dist[1]):
            return failed_result(
                PlanResult(PlanStatus.NO_PATH, message="no visible route", corner_cutting=cc), t0
            )
        order = [1]
        while order[-1] != 0:
            order.append(int(pred[order[-1]]))
        uw = nodes[order[::-1]]
        x = grid.origin[0] + uw[:, 0] * grid.resolution
        y = grid.origin[1] + (grid.height - uw[:, 1]) * grid.resolution
        path = np.stack([x, y], axis=1)
        path[0], path[-1] = s_pt, g_pt
        if len(path) == 2 and np.allclose(path[0], path[1], atol=1e-12):
            path = path[:1]
        return found_result(path, t0, cc, key_nodes=path.copy())

    def _plan_disc(
        self, grid: OccupancyGrid, s_pt: np.ndarray, g_pt: np.ndarray, t0: float
    ) -> PlanResult:
        cc = self.config.corner_cutting
        path, length, why = disc_shortest_path(grid, s_pt, g_pt, self.config.radius)
        if path is None:
            status = PlanStatus.NO_PATH if why.startswith("no route") else PlanStatus.INVALID_QUERY
            return failed_result(PlanResult(status, message=why, corner_cutting=cc), t0)
        result = found_result(path, t0, cc, key_nodes=path.copy())
        result.length = length  # arcs as arcs, not as the drawn chords
        return result
