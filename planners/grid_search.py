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

import math
import time
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iacodwa_gym.maps import (
    NEIGHBOUR_COSTS,
    NEIGHBOUR_OFFSETS,
    OccupancyGrid,
    neighbour_mask,
    segment_free_uw,
)
from iacodwa_gym.metrics import count_turns, path_length
from iacodwa_gym.validation import check_bool, check_number
from planners.base import PlanResult, PlanStatus, validate_query

SQRT2 = math.sqrt(2.0)
_EPS = 1e-9


# --------------------------------------------------------------------- config helpers
def config_dict(config: Any) -> dict[str, Any]:
    """A planner config as a plain dict (JSON-ready)."""
    return {f.name: getattr(config, f.name) for f in fields(config)}


# --------------------------------------------------------------------- graph helpers
def neighbour_table(cells: np.ndarray, corner_cutting: bool) -> np.ndarray:
    """``nbr[n, k]``: flat index of the cell reached from flat cell ``n`` by move ``k``
    (``NEIGHBOUR_OFFSETS[k]``), or -1 where the move is not allowed."""
    h, w = cells.shape
    mask = neighbour_mask(cells, corner_cutting).reshape(h * w, 8)
    flat = np.arange(h * w, dtype=np.int64)[:, None]
    step = NEIGHBOUR_OFFSETS[:, 0] * w + NEIGHBOUR_OFFSETS[:, 1]
    return np.where(mask, flat + step[None, :], -1).astype(np.int64)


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


# --------------------------------------------------------------------- results
def cell_of(grid: OccupancyGrid, xy: Any) -> tuple[int, int]:
    """(row, col) of the cell holding a world point inside the map's bounds; a point on the
    top or right edge belongs to the first row / last column."""
    r, c = (int(v) for v in grid.world_to_cell(xy))
    return min(max(r, 0), grid.height - 1), min(max(c, 0), grid.width - 1)


def cells_to_polyline(
    grid: OccupancyGrid, cells_rc: np.ndarray, start: np.ndarray, goal: np.ndarray
) -> np.ndarray:
    """Centres of a cell path in metres, with the exact start and goal at its ends.

    The exact start (goal) is prepended (appended) only where it differs from its cell's
    centre, so the first and last segments stay inside one cell and cannot cut a corner.
    """
    pts = grid.cell_to_world(cells_rc) if len(cells_rc) else np.zeros((0, 2))

    def differ(a: np.ndarray, b: np.ndarray) -> bool:
        return bool(np.abs(a - b).max() > 1e-12)

    parts = []
    if len(pts) == 0 or differ(pts[0], start):
        parts.append(start[None, :])
    parts.append(pts)
    if len(pts) == 0 or differ(pts[-1], goal):
        parts.append(goal[None, :])
    out = np.concatenate(parts, axis=0)
    if len(out) == 2 and not differ(out[0], out[1]):
        out = out[:1]
    return out


def found_result(
    path: np.ndarray,
    t0: float,
    corner_cutting: bool,
    grid_path: np.ndarray | None = None,
    key_nodes: np.ndarray | None = None,
    history: np.ndarray | None = None,
    iterations_to_best: int = 0,
    message: str = "",
) -> PlanResult:
    """A FOUND result with length and turns from ``iacodwa_gym.metrics``."""
    return PlanResult(
        PlanStatus.FOUND,
        path=np.asarray(path, dtype=float),
        length=path_length(path) if len(path) > 1 else 0.0,
        turns=count_turns(path) if len(path) > 2 else 0,
        grid_path=np.zeros((0, 2), dtype=np.int64) if grid_path is None else grid_path,
        key_nodes=np.zeros((0, 2)) if key_nodes is None else key_nodes,
        history=np.zeros(0) if history is None else history,
        iterations_to_best=iterations_to_best,
        time_s=time.perf_counter() - t0,
        message=message or f"corner_cutting={corner_cutting}",
        corner_cutting=corner_cutting,
    )


def failed_result(result: PlanResult, t0: float) -> PlanResult:
    """Stamp the wall time on a failed result from :func:`~planners.base.validate_query`."""
    result.time_s = time.perf_counter() - t0
    return result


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
        check_bool(type(self).__name__, "corner_cutting", self.corner_cutting)
        check_bool(type(self).__name__, "key_nodes", self.key_nodes)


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
        from planners.key_nodes import key_nodes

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
        check_bool(type(self).__name__, "corner_cutting", self.corner_cutting)
        check_number(type(self).__name__, "radius", self.radius, low=0.0)


def corner_vertices(cells: np.ndarray, corner_cutting: bool = False) -> np.ndarray:
    """Grid vertices (u, w) where a shortest any-angle path can bend.

    These are the convex corners of the obstacles: vertices with exactly one blocked cell among
    the four around them (the map's outside counts as blocked); with corner cutting also the
    vertices shared by exactly two diagonally opposite blocked cells.
    """
    p = np.pad(cells, 1, constant_values=True)
    nw, ne, sw, se = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
    count = nw.astype(int) + ne + sw + se
    keep = count == 1
    if corner_cutting:
        keep |= (count == 2) & ((nw & se) | (ne & sw))
    kw, ku = np.nonzero(keep)  # vertex (ku, kw) sits at padded index [kw, ku]
    return np.stack([ku, kw], axis=1).astype(float)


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
        from planners.disc_path import disc_shortest_path

        cc = self.config.corner_cutting
        path, length, why = disc_shortest_path(grid, s_pt, g_pt, self.config.radius)
        if path is None:
            status = PlanStatus.NO_PATH if why.startswith("no route") else PlanStatus.INVALID_QUERY
            return failed_result(PlanResult(status, message=why, corner_cutting=cc), t0)
        result = found_result(path, t0, cc, key_nodes=path.copy())
        result.length = length  # arcs as arcs, not as the drawn chords
        return result


# --------------------------------------------------------------------- Moving AI files
@dataclass(frozen=True)
class Scenario:
    """One line of a Moving AI ``.scen`` file (cells: x = column, y = row from the top)."""

    bucket: int
    map_name: str
    width: int
    height: int
    start_xy: tuple[int, int]
    goal_xy: tuple[int, int]
    optimal_length: float

    def start_goal_m(self, grid: OccupancyGrid) -> tuple[tuple[float, float], tuple[float, float]]:
        """Start and goal as world points (metres) at the centres of their cells on ``grid``."""
        s = grid.cell_to_world((self.start_xy[1], self.start_xy[0]))
        g = grid.cell_to_world((self.goal_xy[1], self.goal_xy[0]))
        return (float(s[0]), float(s[1])), (float(g[0]), float(g[1]))


def read_scen(path: str | Path) -> list[Scenario]:
    """Parse a Moving AI scenario file (``version 1`` header, tab-separated lines).

    Raises:
        ValueError: naming the file and line of a malformed entry.
    """
    p = Path(path)
    try:
        lines = p.read_text().replace("\r", "").splitlines()
    except OSError as err:
        raise ValueError(f"cannot read scenario file {p}: {err}") from err
    out = []
    for no, line in enumerate(lines, start=1):
        if not line.strip() or line.lower().startswith("version"):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 9:
            raise ValueError(f"{p}:{no}: expected 9 fields, got {len(parts)}: {line!r}")
        try:
            b, mw, mh, sx, sy, gx, gy = (int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            opt = float(parts[8])
        except ValueError as err:
            raise ValueError(f"{p}:{no}: malformed number in {line!r}") from err
        out.append(Scenario(b, parts[1], mw, mh, (sx, sy), (gx, gy), opt))
    return out
