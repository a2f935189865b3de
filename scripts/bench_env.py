"""IndoorAGV-v0 speed: env.step per second with random actions on a 50 x 50 map.

``python scripts/bench_env.py [--quick]`` prints JSON; ``scripts/benchmark.py`` calls
:func:`run`. Figures are medians over several runs in one process; each run plays
``steps`` random actions (drawn beforehand from a seeded generator), resetting whenever an
episode ends, so reset and the final-step metrics are included ("unwrapped": the env class,
"gym_make": through gym.make's checker wrappers). Random actions hit a wall every ~100
steps; "no_resets" drives on through contacts (``on_collision="continue"``) for the cost of
a step alone. The targets apply to the default configuration ("unwrapped").
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np

from iacodwa_gym.maps import OccupancyGrid

TARGETS = {64: 10_000, 360: 5_000}  # steps per second


def bench_map() -> tuple[OccupancyGrid, str]:
    """The shipped paper_50x50 map, else the same generator recipe, else a seeded random map."""
    try:
        from iacodwa_gym.maps import load_map

        return load_map("paper_50x50"), "paper_50x50"
    except Exception:  # noqa: BLE001 (any failure: fall back to the next source)
        pass
    try:
        from iacodwa_gym import generators as gen

        grid = gen.generate(
            "rectangles", np.random.default_rng(gen.PAPER_50X50_SEED), **gen.PAPER_50X50_KWARGS
        )
        return grid, "rectangles(paper_50x50 recipe)"
    except Exception:  # noqa: BLE001
        pass
    rng = np.random.default_rng(2022)
    cells = rng.random((50, 50)) < 0.2
    cells[-3:, :4] = False
    cells[:3, -4:] = False
    return OccupancyGrid(cells, 1.0), "random 50x50 (20 % blocked)"


def steps_per_second(env: Any, steps: int, seed: int) -> tuple[float, int]:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (steps, 2)).astype(np.float32)
    env.reset(seed=seed)
    episodes = 0
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
            episodes += 1
    return steps / (time.perf_counter() - t0), episodes


def run(quick: bool = False) -> dict[str, Any]:
    """Median env.step/s for 64 and 360 beams, unwrapped and through ``gym.make``."""
    import gymnasium as gym

    import iacodwa_gym  # noqa: F401  (registers the env)
    from iacodwa_gym.env import IndoorAGVEnv

    grid, source = bench_map()
    start, goal = None, None
    if grid.meta.start is None:
        free = grid.cell_to_world(grid.free_cells())
        start, goal = tuple(free[0]), tuple(free[-1])
    repeats, steps = (3, 2000) if quick else (7, 10_000)
    out: dict[str, Any] = {
        "map": source,
        "map_shape": list(grid.shape),
        "steps_per_run": steps,
        "runs": repeats,
        "unit": "env.step per second (median)",
    }
    for n_beams, target in TARGETS.items():
        kwargs = {"map": grid, "n_beams": n_beams, "start": start, "goal": goal}
        steady = {**kwargs, "on_collision": "continue", "max_steps": 10**9}
        for label, make in (
            ("unwrapped", lambda kw=kwargs: IndoorAGVEnv(**kw)),
            ("gym_make", lambda kw=kwargs: gym.make("IndoorAGV-v0", **kw)),
            ("no_resets", lambda kw=steady: IndoorAGVEnv(**kw)),
        ):
            env = make()
            steps_per_second(env, 200, 0)  # warm-up (numba, caches)
            rates, eps = [], []
            for r in range(repeats):
                rate, n_ep = steps_per_second(env, steps, r + 1)
                rates.append(rate)
                eps.append(n_ep)
            env.close()
            out[f"beams_{n_beams}_{label}"] = {
                "steps_per_s": round(statistics.median(rates), 1),
                "min": round(min(rates), 1),
                "max": round(max(rates), 1),
                "episodes_per_run": statistics.median(eps),
                "target": target,
                "meets_target": statistics.median(rates) >= target,
            }
    # Reset cost on this map (space rebuild; the geodesic field is cached per goal).
    env = IndoorAGVEnv(map=grid, start=start, goal=goal)
    env.reset(seed=0)
    t0 = time.perf_counter()
    n = 20 if quick else 100
    for i in range(n):
        env.reset(seed=i)
    out["reset_ms_same_goal"] = round((time.perf_counter() - t0) / n * 1e3, 3)
    # Start and goal drawn every reset: a new geodesic field each time.
    env = IndoorAGVEnv(map=OccupancyGrid(grid.cells, grid.resolution, grid.origin))
    env.reset(seed=0)
    t0 = time.perf_counter()
    for i in range(n // 5):
        env.reset(seed=i)
    out["reset_ms_new_goal"] = round((time.perf_counter() - t0) / (n // 5) * 1e3, 3)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    args = parser.parse_args(argv)
    print(json.dumps(run(quick=args.quick), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
