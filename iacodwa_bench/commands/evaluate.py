"""Play policies in IndoorAGV-v0 on the same episodes and report their metrics.

With no arguments: IACO-DWA and DWA on the default map, a metrics table, and a figure.

    python scripts/evaluate.py --policy iacodwa --policy dwa --map paper_50x50 --episodes 5
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

from iacodwa_bench.cli import key_value, nonneg_int, point, positive_int
from iacodwa_bench.evaluation import EpisodeSpec, evaluate, format_table
from iacodwa_bench.figures import plot_episodes, record_video
from iacodwa_bench.summary import summarise, to_json
from iacodwa_gym.registration import ENV_ID
from planners.policies import POLICIES

DEFAULT_POLICIES = ["iacodwa", "dwa"]
DEFAULT_MAP = "paper_50x50"
DEFAULT_PLOT = Path("out/evaluate.png")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Evaluate planners and learned policies in IndoorAGV-v0.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--policy",
        action="append",
        choices=list(POLICIES),
        help=f"policy to play (repeat to compare); default: {' '.join(DEFAULT_POLICIES)}",
    )
    p.add_argument("--model", type=Path, help="model file for ppo / sac")
    p.add_argument(
        "--map",
        default=DEFAULT_MAP,
        help="map file, shipped map name, or generator family (caves, rectangles, ...)",
    )
    p.add_argument("--map-size", type=positive_int, help="cells per side of generated maps")
    p.add_argument(
        "--env",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other env keyword (value read as YAML), e.g. --env n_beams=180",
    )
    p.add_argument("--start", type=point, help="start X,Y in metres")
    p.add_argument("--goal", type=point, help="goal X,Y in metres")
    p.add_argument("--episodes", type=positive_int, default=5)
    p.add_argument("--seed", type=nonneg_int, default=0, help="episode i uses seed + i")
    p.add_argument("--robot", default="qbot2e", help="robot preset (qbot2e, paper)")
    p.add_argument("--workers", type=positive_int, default=1, help="parallel processes")
    p.add_argument("--json", type=Path, help="write episodes and summary as JSON")
    p.add_argument("--csv", type=Path, help="write one row per episode as CSV")
    p.add_argument(
        "--trajectories", action="store_true", help="include executed trajectories in the JSON"
    )
    p.add_argument("--plot", type=Path, help="figure of the first episode of every policy")
    p.add_argument(
        "--video", type=Path, help="video (.mp4 or .gif) of the first policy's first episode"
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    plain_run = len(argv) == 0
    policies = args.policy or DEFAULT_POLICIES
    if args.plot is None and plain_run:
        args.plot = DEFAULT_PLOT
    if args.model is not None and not args.model.exists():
        parser.error(f"--model: file not found: {args.model}")

    env_kwargs: dict[str, Any] = {"map": args.map, "robot": args.robot, **dict(args.env)}
    if args.map_size is not None:
        env_kwargs["map_size"] = args.map_size
    if args.start is not None:
        env_kwargs["start"] = args.start
    if args.goal is not None:
        env_kwargs["goal"] = args.goal
    try:
        _check_env(env_kwargs)
    except (ValueError, TypeError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    specs = []
    for name in policies:
        policy_kwargs: dict[str, Any] = {}
        if name in ("ppo", "sac") and args.model is not None:
            policy_kwargs["model"] = str(args.model)
        for i in range(args.episodes):
            specs.append(
                EpisodeSpec(name, args.seed + i, env_kwargs, policy_kwargs, record_trajectory=True)
            )
    try:
        episodes = evaluate(specs, workers=args.workers, progress=not args.no_progress)
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    summary = summarise(episodes)
    print(
        f"map {args.map}, robot {args.robot}, {args.episodes} episode(s) per policy, "
        f"seeds {args.seed}..{args.seed + args.episodes - 1}"
    )
    print(format_table(summary))

    if args.plot:
        firsts = [next(e for e in episodes if e["policy"] == name) for name in policies]
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_episodes(env_kwargs, args.seed, firsts, args.plot)
        print(f"figure: {args.plot}")
    if args.video:
        args.video.parent.mkdir(parents=True, exist_ok=True)
        record_video(
            policies[0], env_kwargs, args.seed, args.video, policy_kwargs=specs[0].policy_kwargs
        )
        print(f"video: {args.video}")
    if args.json:
        keep = (
            episodes
            if args.trajectories
            else [{k: v for k, v in e.items() if k != "trajectory"} for e in episodes]
        )
        doc = {
            "policy": policies if len(policies) > 1 else policies[0],
            "map": args.map,
            "robot": args.robot,
            "env": env_kwargs,
            "episodes": keep,
            "summary": summary,
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(to_json(doc), indent=1, allow_nan=False))
        print(f"json: {args.json}")
    if args.csv:
        scalar = [k for k, v in episodes[0].items() if isinstance(v, (int, float, str, bool))]
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=scalar, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(episodes)
        print(f"csv: {args.csv}")
    return 0


def _check_env(env_kwargs: dict[str, Any]) -> None:
    """Build the env once so that a bad map or point fails before any episode runs."""
    env = gym.make(ENV_ID, **env_kwargs)
    try:
        env.reset(seed=0)
    finally:
        env.close()


