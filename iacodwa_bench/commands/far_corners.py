"""Far-corner test of policies on unseen generated maps (docs/RL.md, ``ppo-guided``).

    python scripts/far_corners.py --policy ppo-guided --sizes 20 40 60 --seeds 10 --workers 2
    python scripts/far_corners.py --policy ppo-guided --model runs/ppo-guided-s1 --json out.json

Per family, size and seed one episode (:func:`iacodwa_bench.far_corners.far_corner_specs`):
the map of ``generate(family, default_rng(seed), size=n)``, the start near corner ``seed %
4``, the goal near the opposite one. Prints, per policy and family, successes, collisions and
timeouts, and the totals. The episodes go through the experiment runner (``--workers``,
``--store FILE [--from-store]``, ``--backend ray``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from iacodwa_bench.cli import (
    add_run_options,
    exit_codes,
    positive_int,
    run_failure,
    run_options,
)
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.evaluation import LEARNED_POLICIES
from iacodwa_bench.far_corners import far_corner_specs
from iacodwa_bench.outputs import OutputError, atomic_write_text, check_output, strict_json
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS
from iacodwa_bench.summary import summarise
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from planners.policies import POLICIES, make_policy


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="far_corners.py",
        description="Far-corner episodes on unseen generated maps, per family.",
        epilog=exit_codes("episodes failed twice or a worker died (the rest are stored)"),
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--policy",
        action="append",
        choices=sorted(POLICIES),
        help="repeatable (default: ppo-guided)",
    )
    p.add_argument("--model", type=Path, help="model file or run directory of the learned policy")
    p.add_argument(
        "--family", action="append", choices=GENERATOR_FAMILIES, help="repeatable (default: all)"
    )
    p.add_argument(
        "--sizes", type=positive_int, nargs="+", default=[20, 40, 60], help="map sides, cells"
    )
    p.add_argument(
        "--seeds", type=positive_int, default=10, help="seeds 0..N-1 per family and size"
    )
    p.add_argument("--json", type=Path, help="write the episodes (scalars) and the table here")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json file")
    p.add_argument(
        "--aggregate",
        type=Path,
        nargs="+",
        metavar="JSON",
        help="play nothing: the mean, min and max over these --json outputs (one per training"
        " seed) of each family's success and collision rates",
    )
    add_run_options(p, workers=1)
    add_progress_option(p, "episodes")
    return p


def aggregate(docs: list[dict[str, Any]]) -> str:
    """Per family (and all): mean [min, max] over runs of the success and collision rates."""
    by: dict[str, list[dict[str, Any]]] = {}
    for doc in docs:
        for row in doc["rows"]:
            by.setdefault(row["family"], []).append(row)
    cols = f"{'success % mean [min, max]':<28}collisions % mean [min, max]"
    head = f"{'family':<12}{'runs':>5}  {cols}"
    lines = [head, "-" * len(head)]
    for family, rows in by.items():
        cells = []
        for key in ("success_rate", "collision_rate"):
            v = [100 * r[key] for r in rows]
            cells.append(f"{sum(v) / len(v):5.1f} [{min(v):5.1f}, {max(v):5.1f}]")
        lines.append(f"{family:<12}{len(rows):>5}  {cells[0]:<28}{cells[1]}")
    return "\n".join(lines)


#: The per-group counts of the table (and of the ``--json`` rows).
_COUNTS = ("episodes", "successes", "success_rate", "collisions", "collision_rate", "timeouts")


def table(episodes: list[dict[str, Any]]) -> tuple[str, list[dict[str, Any]]]:
    """Per policy and family (then all families): episodes, successes, collisions, timeouts
    (the counts of :func:`iacodwa_bench.summary.summarise`)."""
    rows: list[dict[str, Any]] = []
    for policy in dict.fromkeys(e["policy"] for e in episodes):
        mine = [e for e in episodes if e["policy"] == policy]
        for family in [*dict.fromkeys(e["family"] for e in mine), "all"]:
            eps = [e for e in mine if family in ("all", e["family"])]
            counts = summarise(eps)[policy]
            rows.append({"policy": policy, "family": family} | {k: counts[k] for k in _COUNTS})
    head = f"{'policy':<14}{'family':<12}{'success':>14}{'collisions':>16}{'timeouts':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['policy']:<14}{r['family']:<12}"
            f"{r['successes']:>5}/{r['episodes']:<3} {100 * r['success_rate']:4.0f} %"
            f"{r['collisions']:>7} {100 * r['collision_rate']:5.1f} %{r['timeouts']:>10}"
        )
    return "\n".join(lines), rows


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.aggregate:
        try:
            docs = [json.loads(p.read_text()) for p in args.aggregate]
        except (OSError, ValueError) as err:
            print(f"error: --aggregate: {err}", file=sys.stderr)
            return 2
        print(f"far corners, {len(docs)} run(s): {', '.join(map(str, args.aggregate))}")
        print(aggregate(docs))
        return 0
    policies = args.policy or ["ppo-guided"]
    families = args.family or list(GENERATOR_FAMILIES)
    if args.model is not None and not args.model.exists():
        parser.error(f"--model: file not found: {args.model}")
    if args.model is not None and not any(name in LEARNED_POLICIES for name in policies):
        parser.error(f"--model is for a learned policy ({', '.join(LEARNED_POLICIES)})")
    opts = run_options(parser, args, not args.no_progress, argv)
    try:
        if args.json is not None:
            check_output(args.json, "--json", force=args.force)
        for name in policies:
            if name in LEARNED_POLICIES:
                make_policy(name, model=args.model)  # the file checked before any episode
        specs = []
        for name in policies:
            kwargs = {"model": str(args.model)} if name in LEARNED_POLICIES and args.model else {}
            for family in families:
                seeds = range(args.seeds)
                specs += far_corner_specs(name, [family], args.sizes, seeds, None, kwargs)
    except (ValueError, FileNotFoundError, OutputError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        episodes = opts.play(specs)
    except RUN_ERRORS as err:
        return run_failure(parser.prog, err, opts.store)
    per_family = len(args.sizes) * args.seeds
    for i, ep in enumerate(episodes):
        ep["family"] = families[(i // per_family) % len(families)]
        ep["size"] = args.sizes[(i // args.seeds) % len(args.sizes)]
    text, rows = table(episodes)
    seeds = f"seeds 0..{args.seeds - 1}"
    print(f"far corners, families {', '.join(families)}, sizes {args.sizes}, {seeds}")
    print(text)
    if args.json is not None:
        scalars = [
            {k: v for k, v in e.items() if isinstance(v, (int, float, str, bool))} for e in episodes
        ]
        args.json.parent.mkdir(parents=True, exist_ok=True)
        doc = {"argv": argv, "rows": rows, "episodes": scalars}
        atomic_write_text(args.json, strict_json(doc, indent=1))
        print(f"json: {args.json}")
    return 0
