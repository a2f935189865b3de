"""One evaluation loop for scripted and learned policies: episodes, summaries, tables, plots."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from planners.policies import make_policy

ENV_ID = "IndoorAGV-v0"

# metric -> whether larger is better; the order is the table's.
SUMMARY_METRICS: dict[str, bool] = {
    "path_length": False,
    "turns": False,
    "total_heading_change": False,
    "max_curvature": False,
    "min_clearance": True,
    "mean_clearance": True,
    "time_s": False,
    "wall_time_s": False,
}


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to play: a policy on an env configuration under a seed."""

    policy: str
    seed: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    record_trajectory: bool = False


def to_json(obj: Any) -> Any:
    """Plain JSON values, recursively: arrays to lists, numpy scalars to Python, paths to
    strings, and non-finite floats to None (strict JSON has no NaN or infinity)."""
    if isinstance(obj, dict):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_json(obj.tolist())
    if isinstance(obj, np.generic):
        return to_json(obj.item())
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    return value


def run_episode(spec: EpisodeSpec) -> dict[str, Any]:
    """Play one episode; return its metrics (the final step's ``info["metrics"]``) and more."""
    import iacodwa_gym  # noqa: F401  (registers the env in worker processes)

    env = gym.make(ENV_ID, **spec.env_kwargs)
    try:
        policy = make_policy(spec.policy, seed=spec.seed, **spec.policy_kwargs)
        obs, info = env.reset(seed=spec.seed)
        start_wall = time.perf_counter()
        policy.reset(obs, info)
        total_reward = 0.0
        while True:
            action, _ = policy.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            policy.observe(info)
            total_reward += float(reward)
            if terminated or truncated:
                break
        wall = time.perf_counter() - start_wall
        episode: dict[str, Any] = {"policy": spec.policy, "seed": spec.seed}
        episode.update({k: _jsonable(v) for k, v in info["metrics"].items()})
        episode.update(
            {
                "return": total_reward,
                "wall_time_s": wall,
                "replans": int(getattr(policy, "replans", 0)),
                "start": _jsonable(np.asarray(env.unwrapped.start)),
                "goal": _jsonable(np.asarray(env.unwrapped.goal)),
                "global_path": _jsonable(policy.global_path),
                "key_nodes": _jsonable(policy.key_nodes),
            }
        )
        if spec.record_trajectory:
            episode["trajectory"] = _jsonable(np.asarray(env.unwrapped.trajectory))
        return episode
    finally:
        env.close()


def evaluate(
    specs: Sequence[EpisodeSpec], workers: int = 1, progress: bool = False
) -> list[dict[str, Any]]:
    """Play every episode, serially or in ``workers`` processes; results keep the input order.

    Each episode depends only on its spec, so parallel results equal serial ones.
    """
    from tqdm import tqdm

    bar = tqdm(total=len(specs), desc="episodes", disable=not progress, leave=False)
    results: list[dict[str, Any]] = []
    try:
        if workers <= 1:
            for spec in specs:
                results.append(run_episode(spec))
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for result in pool.map(run_episode, specs):
                    results.append(result)
                    bar.update()
    finally:
        bar.close()
    return results


def summarise(episodes: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per policy: counts, success and collision rates, best / mean / worst of each metric.

    Geometric metrics are taken over the successful episodes only, as in the paper's
    Tables 3-4 (a path that does not reach the goal has no length to compare).
    """
    by_policy: dict[str, list[dict[str, Any]]] = {}
    for ep in episodes:
        by_policy.setdefault(ep["policy"], []).append(ep)
    summary: dict[str, dict[str, Any]] = {}
    for name, eps in by_policy.items():
        ok = [e for e in eps if e["success"]]
        row: dict[str, Any] = {
            "episodes": len(eps),
            "successes": len(ok),
            "success_rate": len(ok) / len(eps),
            "collisions": sum(bool(e["collision"]) for e in eps),
            "collision_rate": sum(bool(e["collision"]) for e in eps) / len(eps),
            "timeouts": sum(e["reason"] == "timeout" for e in eps),
        }
        for metric, larger_better in SUMMARY_METRICS.items():
            values = np.array([float(e[metric]) for e in ok if metric in e], dtype=float)
            if len(values) == 0:
                row[metric] = {"best": math.nan, "mean": math.nan, "worst": math.nan}
                continue
            best, worst = values.min(), values.max()
            if larger_better:
                best, worst = worst, best
            row[metric] = {"best": float(best), "mean": float(values.mean()), "worst": float(worst)}
        summary[name] = row
    return summary


_COLUMNS = (
    ("length m", "path_length", 1.0, "{:.2f}"),
    ("turns", "turns", 1.0, "{:.1f}"),
    ("heading deg", "total_heading_change", 180.0 / math.pi, "{:.0f}"),
    ("min clear m", "min_clearance", 1.0, "{:.3f}"),
    ("mean clear m", "mean_clearance", 1.0, "{:.3f}"),
    ("time s", "time_s", 1.0, "{:.1f}"),
    ("wall s", "wall_time_s", 1.0, "{:.2f}"),
)


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """A plain-text table: per policy the best, mean and worst over successful episodes."""
    header = ["policy", "stat", "success", "collisions"] + [c[0] for c in _COLUMNS]
    rows = [header]
    for name, row in summary.items():
        for i, stat in enumerate(("best", "mean", "worst")):
            cells = [name if i == 0 else "", stat]
            if i == 0:
                cells += [f"{row['successes']}/{row['episodes']}", str(row["collisions"])]
            else:
                cells += ["", ""]
            for _, key, scale, fmt in _COLUMNS:
                value = row[key][stat]
                cells.append("-" if math.isnan(value) else fmt.format(value * scale))
            rows.append(cells)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = [
        "  ".join(c.rjust(w) if j > 1 else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths)))
        for r in rows
    ]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)
