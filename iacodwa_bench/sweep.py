"""Sweep one fusion setting over a fixed suite of episodes: ``python scripts/sweep_fusion.py``.

``--set KEY=VALUE`` (repeatable, values read as YAML) overrides ``FusionConfig`` fields of
every fused policy, e.g. ``--set corner_tolerance=0.15`` or ``--set align_tolerance=null``.
The suite is the one the choices in docs/DWA.md ("Fusion") were measured on:

* qbot2e: every shipped map (seeds 0-2) plus 5 ``maze`` and 5 ``rooms`` maps (seeds
  1000-1004), ``iacodwa-plus`` (ours); executed length (completed to the goal) over the
  exact point and body references of :mod:`iacodwa_bench.bench_fusion`;
* the article's Tables 3-4 set-ups (``paper`` robot, goal within 0.05 m, seeds 0-19),
  ``iacodwa-plus`` and ``acodwa``.

Prints one JSON object: per part, goals, collisions, re-plans, mean length (or ratio), turns
and episode time.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

from iacodwa_bench.bench_fusion import SHIPPED, play
from iacodwa_bench.evaluation import EpisodeSpec, run_episode
from iacodwa_bench.runner import RunOptions
from iacodwa_bench.summary import stats
from planners.fusion import PRESETS, FusionConfig, make_fusion_policy

#: The fused policies the sweep plays (its ``--set`` applies to each).
SWEPT_POLICIES = ("iacodwa-plus", "acodwa")

TABLES = {
    "table3": {"map": "aco_classic_20x20", "start": (1.5, 0.5), "goal": (18.5, 18.5)},
    "table4": {"map": "paper_50x50", "start": (3.5, 0.5), "goal": (47.5, 45.5)},
}


#: The kind of the sweep's rows in a results store (its qbot2e rows carry reference ratios).
ROW_KIND = "sweep-fusion"


def case_spec(case: tuple[str, str, str, int, dict[str, Any]]) -> EpisodeSpec:
    """The episode spec of one case of :func:`cases`."""
    part, policy, where, seed, overrides = case
    if part == "qbot2e":
        env: dict[str, Any] = {"map": where, "robot": "qbot2e"}
    else:
        env = {**TABLES[part], "robot": "paper", "goal_tolerance": 0.05}
    return EpisodeSpec(policy, seed, env, dict(overrides))


def _episode(spec: EpisodeSpec) -> dict[str, Any]:
    """One episode of the suite (the runner's episode function): on the qbot2e part, with
    the exact references of :mod:`iacodwa_bench.bench_fusion`."""
    if spec.env_kwargs.get("robot") == "qbot2e":
        return play(spec.policy, dict(spec.env_kwargs), spec.seed, dict(spec.policy_kwargs))
    return run_episode(spec)


def cases(overrides: dict[str, Any]) -> list[tuple[str, str, str, int, dict[str, Any]]]:
    """Every episode of the suite."""
    plus = SWEPT_POLICIES[0]
    out = [("qbot2e", plus, m, s, overrides) for m in SHIPPED for s in range(3)]
    out += [("qbot2e", plus, f, 1000 + s, overrides) for f in ("maze", "rooms") for s in range(5)]
    out += [(t, p, t, s, overrides) for t in TABLES for p in SWEPT_POLICIES for s in range(20)]
    return out


def summarise_sweep(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Per part and policy: goals, collisions, re-plans, lengths, turns, time."""
    out: dict[str, Any] = {}
    for part in ("qbot2e", *TABLES):
        for policy in SWEPT_POLICIES:
            eps = [e for e in episodes if e["part"] == part and e["policy"] == policy]
            if not eps:
                continue
            ok = [e for e in eps if e["success"]]
            row = {
                "episodes": len(eps),
                "goals": len(ok),
                "collisions": sum(bool(e["collision"]) for e in eps),
                "replans": sum(int(e.get("replans", 0)) for e in eps),
                "turns_mean": stats(e["turns"] for e in ok)["mean"],
                "time_s_mean": stats(e["time_s"] for e in ok)["mean"],
            }
            if part == "qbot2e":
                row["point_ratio_mean"] = stats(e["length_ratio"] for e in ok)["mean"]
                row["within_8pct_point"] = int(sum(e["length_ratio"] <= 1.08 for e in ok))
                row["within_8pct_body"] = int(sum(e["body_length_ratio"] <= 1.08 for e in ok))
            else:
                lengths = stats(e["path_length"] for e in ok)
                row["length_best"] = lengths["best"]
                row["length_mean"] = lengths["mean"]
            out[f"{part}/{policy}"] = row
    return out


def fusion_keys() -> list[tuple[str, Any, str]]:
    """Every ``FusionConfig`` field: (name, default, meaning), the meaning taken from the
    class docstring's "Attributes" section."""
    meanings: dict[str, str] = {}
    current = None
    for line in inspect.cleandoc(FusionConfig.__doc__ or "").splitlines():
        stripped = line.strip()
        if line.startswith("    ") and not line.startswith("        ") and ":" in stripped:
            current, _, text = stripped.partition(":")
            meanings[current] = text.strip()
        elif line.startswith("        ") and current is not None:
            meanings[current] += " " + stripped
        elif stripped and not line.startswith(" "):
            current = None
    out = []
    for f in dataclasses.fields(FusionConfig):
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        out.append((f.name, default, meanings.get(f.name, "")))
    return out


def check_overrides(overrides: dict[str, Any]) -> None:
    """Build every swept policy under ``overrides`` once.

    Raises:
        ValueError: an unknown key (the message lists the valid ones) or a bad value.
    """
    for name in SWEPT_POLICIES:
        make_fusion_policy(name, **overrides)


def preset_values(key: str) -> dict[str, Any]:
    """The swept presets' values of ``key`` where they differ from ``FusionConfig``'s."""
    default = {k: d for k, d, _ in fusion_keys()}[key]
    values = {name: getattr(PRESETS[name], key) for name in SWEPT_POLICIES}
    return {name: v for name, v in values.items() if v != default}


def sweep(overrides: dict[str, Any], opts: RunOptions | None = None) -> dict[str, Any]:
    """Every episode of :func:`cases` under ``overrides``, through the runner with ``opts``
    (default: one process, nothing stored; each row in ``opts.store`` as it finishes, stored
    rows read back); the ``{"overrides", "summary"}`` document ``scripts/sweep_fusion.py``
    prints."""
    suite = cases(overrides)
    rows = (opts or RunOptions()).play(
        [case_spec(c) for c in suite], episode_fn=_episode, kind=ROW_KIND
    )
    episodes = [{"part": case[0], **e, "policy": case[1]} for case, e in zip(suite, rows)]
    return {"overrides": overrides, "summary": summarise_sweep(episodes)}
