"""What every global planner returns, the query checks they share and the builders of their
results."""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from iacodwa_gym.maps import MapError, OccupancyGrid
from iacodwa_gym.metrics import count_turns, path_length


class PlanStatus(str, enum.Enum):
    """Outcome of a planning query. "No path" is a status, never an exception."""

    FOUND = "found"
    NO_PATH = "no path"
    INVALID_QUERY = "invalid query"


@dataclass
class PlanResult:
    """Result of ``planner.plan(grid, start, goal)``.

    Attributes:
        status: found, no path, or invalid query.
        path: (N, 2) polyline in metres from start to goal (empty unless found); for planners
            with key-node shortening this is the shortened path.
        length: polyline length in metres (``inf`` unless found).
        turns: number of turns of ``path`` (``iacodwa_gym.metrics.count_turns``).
        grid_path: (M, 2) int cells (row, col) of the raw grid path, when the planner has one.
        key_nodes: (K, 2) key nodes in metres (start and goal included), when computed.
        history: best length found so far after each iteration (iterative planners).
        iterations_to_best: first iteration (1-based) at which the final best was found.
        time_s: wall time of the query, seconds.
        message: why the query failed, or notes.
        corner_cutting: whether diagonal moves could cut obstacle corners.
    """

    status: PlanStatus
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    length: float = float("inf")
    turns: int = 0
    grid_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    key_nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations_to_best: int = 0
    time_s: float = 0.0
    message: str = ""
    corner_cutting: bool = False

    @property
    def found(self) -> bool:
        return self.status is PlanStatus.FOUND


class GlobalPlanner(Protocol):
    """Anything with ``plan(grid, start, goal) -> PlanResult`` (start, goal in metres)."""

    def plan(self, grid: OccupancyGrid, start: Any, goal: Any) -> PlanResult: ...


def validate_query(
    grid: OccupancyGrid, start: Any, goal: Any, corner_cutting: bool = False
) -> tuple[tuple[np.ndarray, np.ndarray] | None, PlanResult | None]:
    """Check a query; return ((start, goal), None) or (None, a failed PlanResult).

    A start or goal that is malformed, outside the map or blocked is an invalid query; two
    free points in different components give "no path".
    """
    try:
        pts = grid.check_query(start, goal, corner_cutting=corner_cutting, what="plan")
    except MapError as err:
        status = PlanStatus.NO_PATH if "not connected" in str(err) else PlanStatus.INVALID_QUERY
        return None, PlanResult(status, message=str(err), corner_cutting=corner_cutting)
    return pts, None


# --------------------------------------------------------------------- result builders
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
    """Stamp the wall time on a failed result from :func:`validate_query`."""
    result.time_s = time.perf_counter() - t0
    return result
