"""One evaluation path for scripted and learned policies: episodes (through
:func:`iacodwa_bench.rollout.rollout`), played serially or in a process pool, and the plain-text
table of their summary (:func:`iacodwa_bench.summary.summarise`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import iacodwa_gym  # noqa: F401  (registers the env, in worker processes too)
from iacodwa_bench.rollout import rollout
from iacodwa_bench.summary import jsonable
from iacodwa_gym.registration import ENV_ID
from planners.policies import make_policy


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to play: a policy on an env configuration under a seed."""

    policy: str
    seed: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    record_trajectory: bool = False


def run_episode(spec: EpisodeSpec) -> dict[str, Any]:
    """Play one episode; return its metrics (the final step's ``info["metrics"]``) and more:
    ``return``, ``wall_time_s``, ``replans``, ``start``, ``goal``, ``global_path``,
    ``key_nodes`` and, with ``spec.record_trajectory``, the (N, 3) ``trajectory``."""
    env = gym.make(ENV_ID, **spec.env_kwargs)
    try:
        policy = make_policy(spec.policy, seed=spec.seed, **spec.policy_kwargs)
        ep = rollout(env, policy, spec.seed, record_trajectory=spec.record_trajectory)
        episode: dict[str, Any] = {"policy": spec.policy, "seed": spec.seed}
        episode.update({k: jsonable(v) for k, v in ep.info["metrics"].items()})
        episode.update(
            {
                "return": ep.total_reward,
                "wall_time_s": ep.wall_time_s,
                "replans": int(getattr(policy, "replans", 0)),
                "start": list(ep.start),
                "goal": list(ep.goal),
                "global_path": jsonable(policy.global_path),
                "key_nodes": jsonable(policy.key_nodes),
            }
        )
        if spec.record_trajectory:
            episode["trajectory"] = jsonable(np.asarray(ep.trajectory))
        return episode
    finally:
        env.close()


def parallel_map(fn: Callable[[Any], Any], items: Sequence[Any], workers: int) -> list[Any]:
    """``[fn(x) for x in items]``, in ``workers`` processes when > 1 (order kept)."""
    if workers <= 1 or len(items) <= 1:
        return [fn(x) for x in items]
    with ProcessPoolExecutor(max_workers=min(workers, len(items))) as pool:
        return list(pool.map(fn, items))


def evaluate(
    specs: Sequence[EpisodeSpec], workers: int = 1, progress: bool = False
) -> list[dict[str, Any]]:
    """Play every episode, serially or in ``workers`` processes; results keep the input order.

    Each episode depends only on its spec, so parallel results equal serial ones.
    """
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
