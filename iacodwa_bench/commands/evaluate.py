"""Play policies in IndoorAGV-v0 on the same episodes and report their metrics.

With no arguments: the article's IACO-DWA (``iacodwa``), our refinement of it
(``iacodwa-plus``) and the article's traditional DWA (``dwa``) on the default map, a metrics
table, and a figure.

    python scripts/evaluate.py --policy iacodwa --policy iacodwa-plus --policy dwa --map paper_50x50
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

from iacodwa_bench.cli import (
    check_workers,
    exit_codes,
    join_points,
    key_value,
    nonneg_int,
    point,
    positive_int,
)
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.evaluation import EpisodesLost, EpisodeSpec, evaluate, format_table
from iacodwa_bench.figures import plot_episodes, record_video
from iacodwa_bench.outputs import (
    Journal,
    OutputError,
    atomic_path,
    atomic_write_text,
    check_output,
    episode_key,
    journal_path,
    strict_json,
)
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.summary import summarise
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from iacodwa_gym.registration import ENV_ID
from planners.policies import DESCRIPTIONS, POLICIES, make_policy

DEFAULT_POLICIES = ["iacodwa", "iacodwa-plus", "dwa"]
DEFAULT_MAP = "paper_50x50"
DEFAULT_PLOT = Path("out/evaluate.png")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Evaluate planners and learned policies in IndoorAGV-v0.",
        formatter_class=HelpFormatter,
        epilog=exit_codes("episodes were lost (a worker process died; rerun to resume)")
        + "\n\nOutputs (docs/RELIABILITY.md): every path is checked before the first episode;"
        "\nan existing --json/--csv/--plot/--video is not overwritten without --force; each"
        "\nepisode is appended to the journal (--jsonl, default <json or csv>.episodes.jsonl)"
        "\nas it finishes, and the same command resumes from it after a crash or Ctrl-C."
        + "\n\npolicies:\n"
        + "\n".join(f"  {name:<13} {DESCRIPTIONS[name]}" for name in POLICIES),
    )
    p.add_argument(
        "--policy",
        action="append",
        choices=list(POLICIES),
        help=f"policy to play (repeat to compare); default: {' '.join(DEFAULT_POLICIES)}",
    )
    p.add_argument(
        "--model",
        type=Path,
        help="model for ppo / sac: a safe .json (weights in the .pt beside it), a run"
        " directory, or an SB3 .zip (only with --trust-model)",
    )
    p.add_argument(
        "--trust-model",
        action="store_true",
        help="load an SB3 .zip model (it holds pickles: loading can run code; trust its source)",
    )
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
    p.add_argument("--start", type=point, help="start X,Y (or X Y) in metres, e.g. -2.25,3.0")
    p.add_argument("--goal", type=point, help="goal X,Y (or X Y) in metres")
    p.add_argument("--episodes", type=positive_int, default=5, help="episodes per policy")
    p.add_argument("--seed", type=nonneg_int, default=0, help="episode i uses seed + i")
    p.add_argument("--robot", default="qbot2e", help="robot preset (qbot2e, paper)")
    p.add_argument(
        "--workers",
        type=positive_int,
        default=1,
        help="parallel processes (at most 4 x the CPUs; clamped to the episodes to play)",
    )
    p.add_argument("--json", type=Path, help="write episodes and summary as JSON")
    p.add_argument("--csv", type=Path, help="write one row per episode as CSV")
    p.add_argument(
        "--jsonl",
        type=Path,
        help="journal: one JSON line per episode as it finishes, read back to resume"
        " (default with --json/--csv: <stem>.episodes.jsonl beside it)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite existing outputs and start the journal afresh",
    )
    p.add_argument(
        "--trajectories", action="store_true", help="include executed trajectories in the JSON"
    )
    p.add_argument("--plot", type=Path, help="figure of the first episode of every policy")
    p.add_argument(
        "--video", type=Path, help="video (.mp4 or .gif) of the first policy's first episode"
    )
    add_progress_option(p, "episodes")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(join_points(argv))
    plain_run = all(a == "--no-progress" for a in argv)  # the quick start's command
    policies = args.policy or DEFAULT_POLICIES
    if args.plot is None and plain_run:
        args.plot = DEFAULT_PLOT
    if args.model is not None and not args.model.exists():
        parser.error(f"--model: file not found: {args.model}")
    if args.model is not None and not any(name in LEARNED for name in policies):
        parser.error(
            f"--model is for a learned policy ({', '.join(LEARNED)}); the policies"
            f" {', '.join(policies)} take no model"
        )
    try:
        workers = check_workers(args.workers, args.episodes * len(policies))
        outputs = [("--json", args.json), ("--csv", args.csv), ("--plot", args.plot)]
        outputs.append(("--video", args.video))
        for option, path in outputs:
            if path is not None:  # the plain run's default figure is ours to replace
                check_output(path, option, force=args.force or path is DEFAULT_PLOT)
        journal_file = args.jsonl or journal_path(args.json, args.csv)
        if journal_file is not None and journal_file in {p for _, p in outputs}:
            raise OutputError(f"--jsonl {journal_file}: is also another output")
    except (ValueError, OutputError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    env_kwargs: dict[str, Any] = {"map": args.map, "robot": args.robot, **dict(args.env)}
    if args.map_size is not None:
        env_kwargs["map_size"] = args.map_size
    if args.start is not None:
        env_kwargs["start"] = args.start
    if args.goal is not None:
        env_kwargs["goal"] = args.goal
    seeds = range(args.seed, args.seed + args.episodes)
    try:
        _check_env(env_kwargs, seeds)
        for name in policies:
            if name in LEARNED:
                _check_model(name, args.model, args.trust_model, env_kwargs)
    except (ValueError, TypeError, KeyError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    specs = []
    for name in policies:
        policy_kwargs: dict[str, Any] = {}
        if name in LEARNED and args.model is not None:
            policy_kwargs["model"] = str(args.model)
        if name in LEARNED and args.trust_model:
            policy_kwargs["trust"] = True
        for i in range(args.episodes):
            specs.append(
                EpisodeSpec(name, args.seed + i, env_kwargs, policy_kwargs, record_trajectory=True)
            )
    try:
        journal = Journal(journal_file, force=args.force) if journal_file is not None else None
        keys = [episode_key(spec) for spec in specs]
        if journal is not None:
            journal.check_keys(set(keys))
    except OutputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        episodes = _play(specs, keys, journal, workers, not args.no_progress)
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except EpisodesLost as err:
        lost = ", ".join(f"{specs[i].policy} seed {specs[i].seed}" for i in err.lost)
        kept = f"; the finished ones are in {journal_file}" if journal_file else ""
        print(
            f"error: a worker process died: {len(err.lost)} episode(s) lost ({lost}), "
            f"{len(specs) - len(err.lost)} finished{kept}; rerun the same command to play"
            " the lost ones",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        done = len(journal.done) if journal is not None else 0
        where = f"{done} finished episode(s) kept in {journal_file}; " if journal else ""
        print(f"interrupted: {where}rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        if journal is not None:
            journal.close()
    summary = summarise(episodes)
    print(
        f"map {args.map}, robot {args.robot}, {args.episodes} episode(s) per policy, "
        f"seeds {args.seed}..{args.seed + args.episodes - 1}"
        + (f", model {args.model}" if args.model is not None else "")
    )
    print(format_table(summary))

    if args.plot:
        firsts = [next(e for e in episodes if e["policy"] == name) for name in policies]
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(args.plot) as tmp:
            plot_episodes(env_kwargs, args.seed, firsts, tmp)
        print(f"figure: {args.plot}")
    if args.video:
        args.video.parent.mkdir(parents=True, exist_ok=True)
        record_video(
            policies[0],
            env_kwargs,
            args.seed,
            args.video,
            policy_kwargs=specs[0].policy_kwargs,
            progress=not args.no_progress,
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
            **({"model": str(args.model)} if args.model is not None else {}),
            "env": env_kwargs,
            "episodes": keep,
            "summary": summary,
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.json, strict_json(doc, indent=1))
        print(f"json: {args.json}")
    if args.csv:
        scalar = [k for k, v in episodes[0].items() if isinstance(v, (int, float, str, bool))]
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(args.csv) as tmp, tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=scalar, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(episodes)
        print(f"csv: {args.csv}")
    return 0


LEARNED = ("ppo", "sac")


def _check_env(env_kwargs: dict[str, Any], seeds: range = range(1)) -> None:
    """Build the env once so that a bad map or point fails before any episode runs. On a
    generated map (a family name) with a fixed start or goal, every seed's map is checked
    (each seed draws another map): the error names the seed."""
    env = gym.make(ENV_ID, **env_kwargs)
    try:
        env.reset(seed=seeds[0] if len(seeds) else 0)
        family = env_kwargs.get("map") in GENERATOR_FAMILIES
        if family and ("start" in env_kwargs or "goal" in env_kwargs):
            for seed in seeds:
                try:
                    env.reset(seed=seed)
                except (ValueError, TypeError) as err:
                    raise ValueError(f"seed {seed}: {err}") from None
    finally:
        env.close()


def _check_model(name: str, model: Path | None, trust: bool, env_kwargs: dict[str, Any]) -> None:
    """Build the learned policy once (its file checked, an SB3 zip refused without trust) and
    compare its observation space with the env's, before any episode runs."""
    policy = make_policy(name, model=model, trust=trust)
    env = gym.make(ENV_ID, **env_kwargs)
    try:
        want, got = policy.observation_space, env.observation_space
    finally:
        env.close()
    if want != got:

        def short(space: gym.Space) -> str:
            shape = getattr(space, "shape", None)
            return f"{type(space).__name__}{'' if shape is None else tuple(shape)}"

        raise ValueError(
            f"{name} model {policy.path}: trained on observations {short(want)}, but this env"
            f" gives {short(got)} (observation={env_kwargs.get('observation', 'flat')!r}); the"
            " learned policies take observation='flat'"
        )


def _play(
    specs: list[EpisodeSpec],
    keys: list[str],
    journal: Journal | None,
    workers: int,
    progress: bool,
) -> list[dict[str, Any]]:
    """The episodes of ``specs``: those already in the journal read back, the others played
    (each written to the journal as it finishes)."""
    done = dict(journal.done) if journal is not None else {}
    todo = [i for i, k in enumerate(keys) if k not in done]
    if journal is not None and len(todo) < len(specs):
        print(
            f"resuming from {journal.path}: {len(specs) - len(todo)} episode(s) done,"
            f" {len(todo)} to play",
            file=sys.stderr,
        )

    def keep(j: int, episode: dict[str, Any]) -> None:
        done[keys[todo[j]]] = episode
        if journal is not None:
            journal.append(keys[todo[j]], episode)

    try:
        evaluate(
            [specs[i] for i in todo],
            workers=min(workers, max(len(todo), 1)),
            progress=progress,
            on_result=keep,
        )
    except EpisodesLost as err:
        raise EpisodesLost(
            {todo[j]: e for j, e in err.results.items()}, [todo[j] for j in err.lost]
        ) from None
    return [done[k] for k in keys]
