"""Fusion policies (global planner + DWA) in IndoorAGV-v0: speed and quality, as JSON.

``python scripts/bench_fusion.py [--quick]`` (or ``scripts/benchmark.py --suite fusion``),
:func:`run`:
wall time of full ``iacodwa-plus`` episodes on ``paper_50x50`` (target <= 2 s) with a
breakdown (global planning, DWA steps, env steps), and the quality of ``iacodwa``,
``iacodwa-plus`` and ``acodwa`` on
``aco_classic_20x20`` and ``paper_50x50``.

``python scripts/bench_fusion.py --tables [--seeds 3] [--generated 10] [--json FILE]``,
:func:`quality` and :func:`markdown`: the
quality tables of docs/DWA.md ("Fusion"): success, collisions, executed length against two
exact references, and turns, for every policy on every shipped map (``--seeds`` episodes each,
random initial heading) and on ``--generated`` fresh maps of every generator family. The
references: "point", the exact any-angle shortest path of the robot's centre on the raw map
(planner ``visibility``), which no robot with a body can drive; "body", the exact shortest
path of a disc of the robot's radius (``visibility`` with ``radius``: every point keeps the
radius from obstacles), the shortest drive there is.

Every episode is one ``gym.make`` + ``reset(seed)``; the reference is planned on the map and
start / goal that ``reset`` returned. Lengths are metres, times seconds.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers the env)
from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.rollout import rollout
from iacodwa_bench.runner import RunOptions
from iacodwa_bench.summary import stats
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from iacodwa_gym.registration import ENV_ID
from planners.fusion import FusionConfig, FusionPolicy
from planners.policies import make_policy
from planners.registry import make_planner

SHIPPED = (
    "aco_classic_20x20",
    "paper_50x50",
    "paper_env2_20x20",
    "indoor_lab",
    "iqaco_map_base_20",
    "iqaco_map_base_30",
    "winsleo_improved_ant_20x20",
)
POLICIES = ("iacodwa", "iacodwa-plus", "acodwa", "astar-dwa", "theta-dwa", "dwa")
TARGET_EPISODE_S = 2.0
TARGET_LENGTH_RATIO = 1.08


def reference_length(grid: Any, start: Any, goal: Any) -> tuple[float, str]:
    """Exact any-angle shortest path length (``visibility``), Theta* if that finds none."""
    for name in ("visibility", "theta"):
        res = make_planner(name).plan(grid, start, goal)
        if res.found:
            return float(res.length), name
    return math.nan, "none"


def references(grid: Any, start: Any, goal: Any, radius: float) -> dict[str, Any]:
    """The point reference (:func:`reference_length`) and the exact shortest path for a disc
    of the robot's ``radius`` (``visibility`` with ``radius``; NaN if the disc has none)."""
    point, name = reference_length(grid, start, goal)
    body = make_planner("visibility", radius=radius).plan(grid, start, goal)
    return {
        "reference_length": point,
        "reference": name,
        "body_reference_length": float(body.length) if body.found else math.nan,
    }


def with_ratios(episode: dict[str, Any], refs: dict[str, Any]) -> dict[str, Any]:
    """``episode`` with the references and its completed length over each: the executed path
    plus the straight line left from where the episode ended to the goal (the env ends an
    episode within ``goal_tolerance``, 0.2 m, while the references end at the goal)."""
    episode.update(refs)
    done = episode["path_length"] + episode["to_goal_m"]
    for key, ref in (
        ("length_ratio", "reference_length"),
        ("body_length_ratio", "body_reference_length"),
    ):
        r = refs[ref]
        episode[key] = done / r if r > 0 else math.nan
    return episode


def play(
    policy: str | FusionConfig,
    env_kwargs: dict[str, Any],
    seed: int,
    policy_kwargs: dict[str, Any] | None = None,
    reference: bool = True,
    profile: bool = False,
) -> dict[str, Any]:
    """One episode of ``policy`` (a registry name, or a ``FusionConfig`` played as a
    ``FusionPolicy``); its metrics, the reference length and (``profile``) a time breakdown."""
    env = gym.make(ENV_ID, **env_kwargs)
    refs: dict[str, Any] = {
        "reference_length": math.nan,
        "reference": "",
        "body_reference_length": math.nan,
    }

    def plan_references(obs: Any, info: dict[str, Any]) -> None:
        if reference:
            refs.update(references(info["grid"], info["start"], info["goal"], info["robot"].radius))

    try:
        if isinstance(policy, FusionConfig):
            pol = FusionPolicy(policy, seed=seed)
        else:
            pol = make_policy(policy, seed=seed, **(policy_kwargs or {}))
        ep = rollout(env, pol, seed, on_reset=plan_references, profile=profile)
        info = ep.info
        goal = np.asarray(ep.goal, dtype=float)
        m = info["metrics"]
        out = {
            "policy": policy if isinstance(policy, str) else "FusionConfig",
            "seed": seed,
            "success": bool(m["success"]),
            "collision": bool(m["collision"]),
            "reason": m["reason"],
            "path_length": float(m["path_length"]),
            "to_goal_m": float(np.hypot(*(np.asarray(info["pose"][:2]) - goal))),
            "turns": int(m["turns"]),
            "time_s": float(m["time_s"]),
            "min_clearance": float(m["min_clearance"]),
            "replans": int(getattr(pol, "replans", 0)),
            "wall_time_s": ep.wall_time_s,
        }
        with_ratios(out, refs)
        if profile:
            assert ep.profile is not None
            out["profile_s"] = {
                "policy_reset": ep.profile["policy_reset"],
                "policy_act": ep.profile["policy_act"],
                "env_step": ep.profile["env_step"],
                "steps": int(m["steps"]),
            }
        return out
    finally:
        env.close()


def summarise_quality(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Success / collisions / length ratio / turns over a list of episodes of one policy
    (means and worst values through :func:`iacodwa_bench.summary.stats`)."""
    ok = [e for e in episodes if e["success"]]
    ratio = stats((e["length_ratio"] for e in ok), empty=math.nan)
    body = stats((e["body_length_ratio"] for e in ok), empty=math.nan)
    return {
        "episodes": len(episodes),
        "successes": len(ok),
        "collisions": sum(e["collision"] for e in episodes),
        "ratio_mean": ratio["mean"],
        "ratio_max": ratio["worst"],
        "within_8pct": int(sum(e["length_ratio"] <= TARGET_LENGTH_RATIO for e in ok)),
        "body_ratio_mean": body["mean"],
        "body_ratio_max": body["worst"],
        "body_within_8pct": int(sum(e["body_length_ratio"] <= TARGET_LENGTH_RATIO for e in ok)),
        "turns_mean": stats((e["turns"] for e in ok), empty=math.nan)["mean"],
        "wall_mean_s": stats(e["wall_time_s"] for e in episodes)["mean"],
    }


#: The kinds of the rows :func:`quality` and the ablation store (part of their keys).
EPISODE_KIND = "fusion-episode"
REFERENCE_KIND = "fusion-references"


def episode_row(spec: EpisodeSpec) -> dict[str, Any]:
    """One episode of ``spec`` as :func:`play` scores it, without references (the runner's
    episode function; :func:`reference_row` plans them once per task)."""
    return play(spec.policy, dict(spec.env_kwargs), spec.seed, dict(spec.policy_kwargs), False)


def reference_row(spec: EpisodeSpec) -> dict[str, Any]:
    """The exact references of the task ``reset(seed)`` draws for ``spec.env_kwargs``
    (the runner's episode function for the rows of kind :data:`REFERENCE_KIND`)."""
    env = gym.make(ENV_ID, **spec.env_kwargs)
    try:
        _, info = env.reset(seed=spec.seed)
        refs = references(info["grid"], info["start"], info["goal"], info["robot"].radius)
        return {"policy": spec.policy, "seed": spec.seed, **refs}
    finally:
        env.close()


def scored(
    cases: list[tuple[str, dict[str, Any], int]],
    runs: list[tuple[str, dict[str, Any]]],
    opts: RunOptions,
) -> list[dict[str, Any]]:
    """Every run on every case through the runner, with its length ratios.

    Args:
        cases: (label, env keywords, seed) of each task.
        runs: (policy name, policy keywords) of each run.
        opts: where the episodes run and are stored.

    Returns:
        per case, per run: the episode of :func:`episode_row` with the ratios of
        :func:`with_ratios` and ``map`` = the case's label.
    """
    refs = opts.play(
        [EpisodeSpec("references", seed, env) for _, env, seed in cases],
        episode_fn=reference_row,
        kind=REFERENCE_KIND,
    )
    specs = [EpisodeSpec(p, seed, env, kw) for _, env, seed in cases for p, kw in runs]
    episodes = opts.play(specs, episode_fn=episode_row, kind=EPISODE_KIND)
    keys = ("reference_length", "reference", "body_reference_length")
    out = []
    for i, ep in enumerate(episodes):
        j = i // len(runs)
        out.append({**with_ratios(ep, {k: refs[j][k] for k in keys}), "map": cases[j][0]})
    return out


def quality(
    policies: tuple[str, ...] = POLICIES,
    maps: tuple[str, ...] = SHIPPED,
    seeds: int = 3,
    families: tuple[str, ...] = GENERATOR_FAMILIES,
    generated: int = 10,
    robot: str = "qbot2e",
    opts: RunOptions | None = None,
) -> dict[str, Any]:
    """Per (map or family, policy): a summary; plus every episode, played through the runner
    with ``opts`` (default: one process, nothing stored)."""
    cases: list[tuple[str, dict[str, Any], int]] = []
    for name in maps:
        cases += [(name, {"map": name, "robot": robot}, s) for s in range(seeds)]
    for fam in families:
        # Seeds 1000+: maps none of the tests use.
        cases += [(fam, {"map": fam, "robot": robot}, 1000 + s) for s in range(generated)]
    episodes = scored(cases, [(p, {}) for p in policies], opts or RunOptions())
    table: dict[str, dict[str, Any]] = {}
    for label in list(maps) + list(families):
        table[label] = {
            pol: summarise_quality(
                [e for e in episodes if e["map"] == label and e["policy"] == pol]
            )
            for pol in policies
        }
    return {
        "robot": robot,
        "seeds": seeds,
        "generated": generated,
        "table": table,
        "episodes": episodes,
    }


def markdown(result: dict[str, Any]) -> str:
    """The quality table as Markdown (one row per map or family and policy)."""
    lines = [
        "| map | policy | success | collisions | length / exact point (mean, max) | within 8%"
        " | length / exact body (mean, max) | within 8% | turns |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, rows in result["table"].items():
        for pol, r in rows.items():
            n = r["successes"]
            cells = [f"`{label}`", pol, f"{n}/{r['episodes']}", str(r["collisions"])]
            for pre in ("", "body_"):
                cells += (
                    ["-", "-"]
                    if n == 0
                    else [
                        f"{r[pre + 'ratio_mean']:.3f}, {r[pre + 'ratio_max']:.3f}",
                        f"{r[pre + 'within_8pct']}/{n}",
                    ]
                )
            cells.append("-" if n == 0 else f"{r['turns_mean']:.1f}")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def speed(repeats: int = 3) -> dict[str, Any]:
    """Full ``iacodwa-plus`` episodes on ``paper_50x50`` (qbot2e), wall time and breakdown."""
    play("iacodwa-plus", {"map": "paper_50x50"}, 0, reference=False)  # warm-up (numba caches)
    runs = [
        play("iacodwa-plus", {"map": "paper_50x50"}, s, reference=False, profile=True)
        for s in range(repeats)
    ]
    walls = [r["wall_time_s"] for r in runs]
    med = float(np.median(walls))
    return {
        "episodes": repeats,
        "wall_time_s": [round(w, 3) for w in walls],
        "median_wall_time_s": round(med, 3),
        "target_s": TARGET_EPISODE_S,
        "meets_target": med <= TARGET_EPISODE_S,
        "breakdown_s": [
            {k: (round(v, 4) if isinstance(v, float) else v) for k, v in r["profile_s"].items()}
            for r in runs
        ],
        "success": [r["success"] for r in runs],
    }


def run(quick: bool = False, opts: RunOptions | None = None) -> dict[str, Any]:
    """Speed of a paper_50x50 episode (in this process: a timing), and quality on the two
    article-style maps (through the runner with ``opts``)."""
    out: dict[str, Any] = {"episode_paper_50x50": speed(1 if quick else 3)}
    q = quality(
        ("iacodwa", "iacodwa-plus", "acodwa"),
        ("aco_classic_20x20", "paper_50x50"),
        seeds=1 if quick else 3,
        families=(),
        generated=0,
        opts=opts,
    )
    out["quality"] = q["table"]
    return out
