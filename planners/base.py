"""What every global planner returns, and the query checks they share."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from iacodwa_gym.maps import MapError, OccupancyGrid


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
