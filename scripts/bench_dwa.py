"""Speed of one DWA / IDWA control step, as JSON: ``python scripts/bench_dwa.py [--quick]``.

Cases: the article's Table 2 resolutions (a 5 x 11 window), and a 320-rollout window at the
``qbot2e`` limits (8 v x 40 omega samples, 30 steps of 0.1 s each, like the widely used
PythonRobotics example), each with obstacles from the map's distance field and from a
360-beam scan. Targets: <= 1 ms per step at the paper's resolutions, <= 2 ms with 320 rollouts
(map obstacles). The median of repeated steps is reported, in milliseconds.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from iacodwa_gym.maps import OccupancyGrid  # noqa: E402
from planners.dwa import DWAConfig, DWAPlanner, dynamic_window, sample_window  # noqa: E402

TARGET_MS = {"paper": 1.0, "rollouts_320": 2.0}


def _grid() -> OccupancyGrid:
    """20 x 20 m, 0.5 m cells, a border and a few blocks (the distance field is 0.05 m)."""
    cells = np.zeros((40, 40), dtype=bool)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = True
    cells[10:14, 8:30] = True
    cells[24:34, 20:24] = True
    cells[20:22, 4:12] = True
    return OccupancyGrid(cells, resolution=0.5)


def _scan(grid: OccupancyGrid, pose: np.ndarray, beams: int = 360, max_range: float = 8.0):
    """Hit points of a simple ray-marched scan (world frame), for the scan case."""
    angles = pose[2] + np.linspace(-math.pi, math.pi, beams, endpoint=False)
    r = np.arange(0.0, max_range, 0.02)
    pts = pose[:2] + r[None, :, None] * np.stack([np.cos(angles), np.sin(angles)], -1)[:, None]
    hit = grid.is_blocked(pts)
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), -1)
    ok = first >= 0
    return pts[np.flatnonzero(ok), first[ok]]


def _configs() -> dict[str, DWAConfig]:
    paper = DWAConfig.improved()
    # qbot2e limits (v_max 0.7 m/s, 180 deg/s, 0.3 m/s^2, 3.5 rad/s^2): the window at
    # v = 0.3 m/s, omega = 0 spans 0.06 m/s and 0.7 rad/s; 8 x 40 samples.
    qbot = DWAConfig(
        improved=True,
        v_max=0.7,
        omega_max=math.pi,
        a_v=0.3,
        a_w=3.5,
        robot_radius=0.177,
        v_res=0.06 / 7 * (1 + 1e-6),
        omega_res=0.7 / 39 * (1 + 1e-6),
    )
    return {"paper": paper, "rollouts_320": qbot}


def _time_steps(planner: DWAPlanner, pose, vel, route, scan, repeats: int) -> float:
    """Median seconds of ``step`` towards route[1] (IDWA: all terms, pass-through on)."""
    kw = {"scan_points": scan, "next_goal": route[2], "route": route}
    planner.step(pose, vel, route[1], **kw)  # warm-up (and numba compilation)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        planner.step(pose, vel, route[1], **kw)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def run(quick: bool = False) -> dict:
    """Median milliseconds per control step for each case; ``meets_target`` per case."""
    repeats = 30 if quick else 300
    grid = _grid()
    pose = np.array([3.0, 3.0, 0.3])
    vel = (0.3, 0.0)
    route = np.array([[3.0, 3.0], [15.5, 8.0], [17.0, 17.0]])
    scan = _scan(grid, pose)
    out: dict = {"repeats": repeats, "scan_points": int(scan.shape[0]), "cases": {}}
    for name, cfg in _configs().items():
        n = int(sample_window(dynamic_window(vel, cfg), cfg).shape[0])
        for source in ("map", "scan"):
            planner = DWAPlanner(cfg, grid)
            ms = _time_steps(planner, pose, vel, route, scan if source == "scan" else None, repeats)
            case = {"rollouts": n, "steps_per_rollout": cfg.n_steps, "ms_per_step": round(ms, 4)}
            if source == "map":
                case["target_ms"] = TARGET_MS[name]
                case["meets_target"] = ms <= TARGET_MS[name]
            out["cases"][f"{name}/{source}"] = case
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    print(json.dumps(run(quick="--quick" in args), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
