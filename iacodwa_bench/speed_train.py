"""The ``train`` speed suite (issue 17): what training on a fixed map costs, in one run.

* ``reset_ms``: IndoorAGV-v0's reset with a new start and goal (drawn by the env, no seed:
  what an autoreset does), on ``paper_50x50`` and on a 200 x 200 map (``paper_50x50`` tiled
  4 x 4, 1 m cells); targets 1 ms and 50 ms.
* ``play``: random-action env.step/s with resets (start and goal drawn every episode) on both
  maps; target: the 200 x 200 rate >= 0.8 x the paper_50x50 rate.
* ``vector``: random-action robot-steps/s with autoresets on paper_50x50, the single env
  against the vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) with
  K = 64; target >= 10 x.

Each figure is the median over ``repeats`` runs, the runs of compared figures interleaved so
that a loaded machine slows both alike. ``quick`` runs fewer and shorter runs.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np

from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.registration import ENV_ID

RESET_TARGET_MS = {"paper_50x50": 1.0, "tiled_200x200": 50.0}
PLAY_RATIO_TARGET = 0.8  # 200 x 200 steps/s over paper_50x50 steps/s
VECTOR_K = 64
VECTOR_TARGET = 10.0  # vector env robot-steps/s over single env steps/s
# Vector steps before the timed runs, in which most robots' first episodes end (52 of 64 with
# the suite's seeds; after a 5-step warm-up the first timed run was about half as fast as the
# next ones). Timed runs are 400 steps: runs of 80 spread 15k-27k robot-steps/s, runs of 400
# 23.0k-24.4k (one process).
VECTOR_WARMUP_STEPS = 200


def bench_maps() -> dict[str, OccupancyGrid]:
    """paper_50x50 and the 200 x 200 map, without start and goal (the env draws them)."""
    paper = load_map("paper_50x50")
    cells = paper.cells
    return {
        "paper_50x50": OccupancyGrid(cells, paper.resolution, paper.origin),
        "tiled_200x200": OccupancyGrid(np.tile(cells, (4, 4)), paper.resolution, paper.origin),
    }


def reset_ms(env: IndoorAGVEnv, n: int) -> float:
    """Median milliseconds of ``n`` resets (new start and goal, no seed)."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        env.reset()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def play_rate(env: Any, steps: int, seed: int) -> float:
    """env.step/s over ``steps`` random actions (drawn beforehand), resetting (no seed) when
    an episode ends."""
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector_rate(venv: Any, steps: int, seed: int) -> float:
    """Robot-steps/s of ``steps`` vector steps with random actions (autoreset inside)."""
    k = venv.num_envs
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, k, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return steps * k / (time.perf_counter() - t0)


def _entry(values: list[float], target: float, higher: bool, digits: int = 1) -> dict[str, Any]:
    med = statistics.median(values)
    return {
        "value": round(med, digits),
        "min": round(min(values), digits),
        "max": round(max(values), digits),
        "target": target,
        "meets_target": med >= target if higher else med <= target,
    }


def run_train(quick: bool = False) -> dict[str, Any]:
    """The suite's figures (see the module docstring) as a JSON-ready dict."""
    repeats = 2 if quick else 5
    n_resets = 20 if quick else 100
    play_steps = 1000 if quick else 5000
    vec_steps = 30 if quick else 400
    maps = bench_maps()
    out: dict[str, Any] = {
        "maps": {name: list(g.shape) for name, g in maps.items()},
        "runs": repeats,
        "resets_per_run": n_resets,
        "play_steps_per_run": play_steps,
        "vector_steps_per_run": vec_steps,
        "vector_k": VECTOR_K,
    }
    envs = {name: IndoorAGVEnv(map=g) for name, g in maps.items()}
    for i, env in enumerate(envs.values()):
        env.reset(seed=i)
        reset_ms(env, 3)  # warm-up: numba, the per-map caches (lattice, transform, world)
        play_rate(env, 200, 0)
        # and the clearance metric's distance field, built at the first episode's end: 1.3 s
        # on the 200 x 200 map, which fell in a timed run when no warm-up episode ended
        _ = env.grid.distance_field
    resets: dict[str, list[float]] = {name: [] for name in maps}
    plays: dict[str, list[float]] = {name: [] for name in maps}
    for r in range(repeats):
        for name, env in envs.items():
            resets[name].append(reset_ms(env, n_resets))
            plays[name].append(play_rate(env, play_steps, r + 1))
    for name in maps:
        out[f"reset_ms_{name}"] = _entry(resets[name], RESET_TARGET_MS[name], False, 3)
        out[f"play_steps_per_s_{name}"] = _entry(plays[name], 0.0, True)
    ratios = [b / a for a, b in zip(plays["paper_50x50"], plays["tiled_200x200"])]
    out["play_ratio_200_over_50"] = _entry(ratios, PLAY_RATIO_TARGET, True, 3)
    # The vector env against the single env, on paper_50x50, runs interleaved.
    single = envs["paper_50x50"]
    venv = gym.make_vec(
        ENV_ID,
        num_envs=VECTOR_K,
        vectorization_mode="vector_entry_point",
        map=maps["paper_50x50"],
    )
    venv.reset(seed=0)
    vector_rate(venv, VECTOR_WARMUP_STEPS, 0)
    singles, vectors = [], []
    for r in range(repeats):
        singles.append(play_rate(single, play_steps, 100 + r))
        vectors.append(vector_rate(venv, vec_steps, 100 + r))
    venv.close()
    out["single_steps_per_s"] = _entry(singles, 0.0, True)
    out[f"vector_{VECTOR_K}_steps_per_s"] = _entry(vectors, 0.0, True)
    out["vector_speedup"] = _entry(
        [v / s for s, v in zip(singles, vectors)], VECTOR_TARGET, True, 2
    )
    return out
