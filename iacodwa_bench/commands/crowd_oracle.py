"""The crowd oracle (docs/CROWDS.md, "How much can a robot reach"): on a suite whose people do
not see the robot, the episodes of a robot that knows their future.

    python scripts/crowd_oracle.py --map crowd_circle --episodes 50 --workers 2

Per seed one episode (:mod:`iacodwa_bench.crowd_oracle`) through the experiment runner
(``--workers``, ``--store FILE [--from-store]``, ``--backend ray``). Prints successes,
collisions, timeouts and the seeds where the search found no trajectory.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from iacodwa_bench.cli import (
    add_run_options,
    exit_codes,
    positive_int,
    run_failure,
    run_options,
)
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.crowd_oracle import BEAM, MARGIN, play_oracle
from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.outputs import OutputError, atomic_write_text, check_output, strict_json
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS
from iacodwa_bench.summary import summarise
from iacodwa_gym.movers.suites import SUITES

POLICY = "crowd-oracle"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="crowd_oracle.py",
        description="Episodes of a robot that knows the future of people blind to it (an"
        " upper bound for any policy of this robot, up to the search's misses).",
        epilog=exit_codes("episodes failed twice or a worker died (the rest are stored)"),
        formatter_class=HelpFormatter,
    )
    p.add_argument("--map", default="crowd_circle", choices=sorted(SUITES), help="the suite")
    p.add_argument("--episodes", type=positive_int, default=50, help="seeds SEED..SEED+N-1")
    p.add_argument("--seed", type=int, default=0, help="the first seed")
    p.add_argument("--beam", type=positive_int, default=BEAM, help="states kept per period")
    p.add_argument(
        "--margin", type=float, default=MARGIN, help="metres the plan keeps from people, walls"
    )
    p.add_argument("--json", type=Path, help="write the episodes (scalars) and the counts here")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json file")
    add_run_options(p, workers=1)
    add_progress_option(p, "episodes")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.margin >= 0.0:
        parser.error(f"--margin must be a number >= 0, got {args.margin}")
    opts = run_options(parser, args, not args.no_progress, argv)
    try:
        if args.json is not None:
            check_output(args.json, "--json", force=args.force)
    except OutputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    env = {"map": args.map, "observe_movers": True}
    kwargs = {"beam": args.beam, "margin": args.margin}
    seeds = range(args.seed, args.seed + args.episodes)
    specs = [EpisodeSpec(POLICY, s, env, kwargs) for s in seeds]
    try:
        episodes = opts.play(specs, episode_fn=play_oracle, kind=POLICY)
    except RUN_ERRORS as err:
        return run_failure(parser.prog, err, opts.store)
    counts = summarise(episodes)[POLICY]
    missed = [e["seed"] for e in episodes if not e["plan_found"]]
    failed = [(e["seed"], e["reason"]) for e in episodes if e["reason"] != "goal"]
    n = counts["episodes"]
    print(f"crowd oracle on {args.map}, seeds {args.seed}..{args.seed + n - 1}, beam"
          f" {args.beam}, margin {args.margin:g} m")  # fmt: skip
    print(
        f"success {counts['successes']}/{n} ({100 * counts['success_rate']:.1f} %),"
        f" collisions {counts['collisions']}, timeouts {counts['timeouts']}"
    )
    print(f"no trajectory found: {missed or 'none'}; not reached: {failed or 'none'}")
    if args.json is not None:
        scalars = [
            {k: v for k, v in e.items() if isinstance(v, (int, float, str, bool))} for e in episodes
        ]
        args.json.parent.mkdir(parents=True, exist_ok=True)
        doc = {"argv": argv, "counts": counts, "episodes": scalars}
        atomic_write_text(args.json, strict_json(doc, indent=1))
        print(f"json: {args.json}")
    return 0
