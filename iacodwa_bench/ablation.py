"""What each refinement of ``iacodwa-plus`` buys: the ablation table of docs/DWA.md.

``python scripts/ablate_fusion.py``: from the article's ``iacodwa``, each refinement
of :data:`planners.fusion.REFINEMENTS` switched on alone; from ``iacodwa-plus``, each switched
off alone; every variant on the same episodes (every shipped map, and fresh maps of every
generator family), scored as ``bench_fusion --tables`` scores them: success, collisions,
timeouts, executed length (completed to the goal) over the exact shortest path of the robot's
disc, turns and simulated time over the successful episodes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from iacodwa_bench.bench_fusion import SHIPPED, scored
from iacodwa_bench.runner import RunOptions
from iacodwa_bench.summary import markdown_table, stats
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from planners.fusion import ARTICLE_IACODWA, PRESETS, REFINEMENTS, FusionConfig, refined, unrefined

ARTICLE = "iacodwa"
PLUS = "iacodwa-plus"


def variants() -> dict[str, FusionConfig]:
    """Variant name -> config: the article's fusion, each refinement on alone, ours, and each
    refinement off alone (names ``iacodwa + NAME``, ``iacodwa-plus - NAME``)."""
    out = {ARTICLE: ARTICLE_IACODWA}
    out.update({f"{ARTICLE} + {name}": refined(ARTICLE_IACODWA, [name]) for name in REFINEMENTS})
    out[PLUS] = PRESETS[PLUS]
    out.update({f"{PLUS} - {name}": unrefined(PRESETS[PLUS], [name]) for name in REFINEMENTS})
    return out


def cases(seeds: int, generated: int) -> list[tuple[str, str, dict[str, Any], int]]:
    """(group, label, env keywords, seed) of every episode: the shipped maps with seeds
    0..seeds-1, and ``generated`` maps of every family (seeds 1000+, maps no test uses)."""
    out = [("shipped", name, {"map": name}, s) for name in SHIPPED for s in range(seeds)]
    out += [
        ("generated", fam, {"map": fam}, 1000 + s)
        for fam in GENERATOR_FAMILIES
        for s in range(generated)
    ]
    return out


def variant_runs() -> dict[str, tuple[str, dict[str, Any]]]:
    """Variant name -> (the preset it starts from, its ``FusionConfig`` overrides): how
    :func:`variants` are played, as episode specs of the registry's policies."""
    out = {}
    for name, config in variants().items():
        base = PLUS if name.startswith(PLUS) else ARTICLE
        preset = PRESETS[base]
        out[name] = (
            base,
            {
                f.name: getattr(config, f.name)
                for f in dataclasses.fields(FusionConfig)
                if getattr(config, f.name) != getattr(preset, f.name)
            },
        )
    return out


def run(seeds: int = 2, generated: int = 2, opts: RunOptions | None = None) -> dict[str, Any]:
    """Every variant on every case, through the runner with ``opts`` (default: one process,
    nothing stored); the episodes and a summary per (variant, group)."""
    all_cases = cases(seeds, generated)
    runs = variant_runs()
    episodes = scored(
        [(label, env, seed) for _, label, env, seed in all_cases],
        list(runs.values()),
        opts or RunOptions(),
    )
    names = list(runs)
    for i, ep in enumerate(episodes):
        ep.update(variant=names[i % len(names)], group=all_cases[i // len(names)][0])
    table = {
        name: {
            group: summarise_variant(
                [e for e in episodes if e["variant"] == name and e["group"] == group]
            )
            for group in ("shipped", "generated")
        }
        for name in runs
    }
    return {"seeds": seeds, "generated": generated, "table": table, "episodes": episodes}


def summarise_variant(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts, and means over the successful episodes (NaN when none)."""
    ok = [e for e in episodes if e["success"]]
    return {
        "episodes": len(episodes),
        "successes": len(ok),
        "collisions": sum(bool(e["collision"]) for e in episodes),
        "timeouts": sum(e["reason"] == "timeout" for e in episodes),
        "body_ratio": stats((e["body_length_ratio"] for e in ok), empty=math.nan),
        "turns_mean": stats((e["turns"] for e in ok), empty=math.nan)["mean"],
        "time_s_mean": stats((e["time_s"] for e in ok), empty=math.nan)["mean"],
    }


def _cells(row: dict[str, Any]) -> list[str]:
    n = row["successes"]
    head = [f"{n}/{row['episodes']}", str(row["collisions"]), str(row["timeouts"])]
    if n == 0:
        return head + ["-", "-", "-"]
    ratio = row["body_ratio"]
    return head + [
        f"{ratio['mean']:.3f} ({ratio['worst']:.3f})",
        f"{row['turns_mean']:.1f}",
        f"{row['time_s_mean']:.1f}",
    ]


def markdown(result: dict[str, Any]) -> str:
    """One row per variant: shipped maps, then generated maps."""
    headers = ["variant"]
    for group in ("shipped", "generated"):
        headers += [
            f"{group}: success",
            "collisions",
            "timeouts",
            "length / body path, mean (worst)",
            "turns",
            "time s",
        ]
    rows = [
        [f"`{name}`", *_cells(groups["shipped"]), *_cells(groups["generated"])]
        for name, groups in result["table"].items()
    ]
    maps = ", ".join(f"`{m}`" for m in SHIPPED)
    caption = (
        f"Robot `qbot2e`. Shipped maps ({maps}) with seeds 0-{result['seeds'] - 1};"
        f" {result['generated']} fresh maps of every generator family"
        f" ({', '.join(GENERATOR_FAMILIES)}; seeds 1000-{999 + result['generated']})."
        " Success, collisions and timeouts over all episodes; length (completed to the goal)"
        " over the exact shortest path of the robot's disc, turns and simulated time over the"
        " successful ones. `iacodwa + X`: the article's fusion with refinement X alone;"
        " `iacodwa-plus - X`: ours without X (planners.fusion.REFINEMENTS)."
    )
    return caption + "\n\n" + markdown_table(headers, rows)
