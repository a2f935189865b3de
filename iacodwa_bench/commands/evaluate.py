"""Play policies in IndoorAGV-v0 on the same episodes and report their metrics.

With no arguments: the article's IACO-DWA (``iacodwa``), our refinement of it
(``iacodwa-plus``) and the article's traditional DWA (``dwa``) on the default map, a metrics
table, and a figure.

    python scripts/evaluate.py --policy iacodwa --policy iacodwa-plus --policy dwa --map paper_50x50
"""

from __future__ import annotations

import argparse
import csv
import shlex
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
from iacodwa_bench.evaluation import LEARNED_POLICIES, EpisodesLost, EpisodeSpec, format_table
from iacodwa_bench.figures import plot_episodes, record_video
from iacodwa_bench.outputs import (
    OutputError,
    atomic_path,
    atomic_write_text,
    check_output,
    strict_json,
)
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import BACKENDS, EpisodesFailed, MissingEpisodes, run
from iacodwa_bench.store import ResultStore, StoreError, spec_key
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
        epilog=exit_codes(
            "episodes were lost (a worker process died) or failed twice; rerun to resume"
        )
        + "\n\nOutputs (docs/RELIABILITY.md): every path is checked before the first episode;"
        "\nan existing --json/--csv/--plot/--video is not overwritten without --force; each"
        "\nepisode is written to the results store (--store, default <json or csv>.sqlite)"
        "\nas it finishes; the same command skips what is stored, so it resumes after a crash"
        "\nor Ctrl-C, and --from-store rebuilds the tables without playing (docs/BENCHMARKS.md)."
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
    p.add_argument(
        "--policy-option",
        type=key_value,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting of every --policy (value read as YAML), e.g. a FusionConfig field of"
        " the fusions: --policy-option mover_search=false (the table says so)",
    )
    p.add_argument("--start", type=point, help="start X,Y (or X Y) in metres, e.g. -2.25,3.0")
    p.add_argument("--goal", type=point, help="goal X,Y (or X Y) in metres")
    p.add_argument("--episodes", type=positive_int, default=5, help="episodes per policy")
    p.add_argument("--seed", type=nonneg_int, default=0, help="episode i uses seed + i")
    p.add_argument("--robot", default="qbot2e", help="robot preset (qbot2e, paper)")
    p.add_argument(
        "--workers",
        type=positive_int,
        help="local: parallel processes (1 unless given; at most 4 x the CPUs; clamped to"
        " the episodes to play); ray: actors (one per CPU of the cluster unless given)",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="where episodes run: local (a process pool) or ray (pip install '.[ray]')",
    )
    p.add_argument(
        "--address",
        help="ray: the cluster to join (auto, HOST:6379, ray://HOST:10001); default: start a"
        " local Ray instance",
    )
    p.add_argument("--json", type=Path, help="write episodes and summary as JSON")
    p.add_argument("--csv", type=Path, help="write one row per episode as CSV")
    p.add_argument(
        "--store",
        type=Path,
        help="results store (SQLite): one row per episode as it finishes; stored episodes are"
        " read back, not played (default with --json/--csv: <stem>.sqlite beside it)",
    )
    p.add_argument(
        "--from-store",
        action="store_true",
        help="play nothing: the table from the rows of --store (an error if any is missing)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite existing --json/--csv/--plot/--video (stored episodes are never"
        " overwritten)",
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
    if args.model is not None and not any(name in LEARNED_POLICIES for name in policies):
        parser.error(
            f"--model is for a learned policy ({', '.join(LEARNED_POLICIES)}); the policies"
            f" {', '.join(policies)} take no model"
        )
    if args.address is not None and args.backend != "ray":
        parser.error("--address is for --backend ray")
    if args.from_store and args.store is None:
        parser.error("--from-store needs --store FILE")
    try:
        jobs = args.episodes * len(policies)
        if args.backend == "local":
            workers = check_workers(args.workers or 1, jobs)
        else:
            workers = None if args.workers is None else min(args.workers, jobs)
        outputs = [("--json", args.json), ("--csv", args.csv), ("--plot", args.plot)]
        outputs.append(("--video", args.video))
        for option, path in outputs:
            if path is not None:  # the plain run's default figure is ours to replace
                check_output(path, option, force=args.force or path is DEFAULT_PLOT)
        store_file = args.store or store_path(args.json, args.csv)
        if store_file is not None and store_file in {p for _, p in outputs}:
            raise OutputError(f"--store {store_file}: is also another output")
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
    options = dict(args.policy_option)
    try:
        _check_env(env_kwargs, seeds)
        for name in policies:
            if name in LEARNED_POLICIES:
                if options:
                    raise ValueError(f"--policy-option is for the planner policies, not {name}")
                _check_model(name, args.model, args.trust_model, env_kwargs)
            elif options:
                try:  # an unknown or bad setting fails here, naming it
                    make_policy(name, seed=0, **options)
                except TypeError as err:
                    raise ValueError(f"--policy-option for {name}: {err}") from None
    except (ValueError, TypeError, KeyError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    specs = []
    for name in policies:
        policy_kwargs: dict[str, Any] = dict(options)
        if name in LEARNED_POLICIES and args.model is not None:
            policy_kwargs["model"] = str(args.model)
        if name in LEARNED_POLICIES and args.trust_model:
            policy_kwargs["trust"] = True
        for i in range(args.episodes):
            specs.append(
                EpisodeSpec(name, args.seed + i, env_kwargs, policy_kwargs, record_trajectory=True)
            )
    try:
        store = None if store_file is None else ResultStore(
            store_file, create=not args.from_store, run=shlex.join(["evaluate.py", *argv]),
            backend=args.backend,
        )  # fmt: skip
    except StoreError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        episodes = run(
            specs,
            store=store,
            backend=args.backend,
            workers=workers,
            address=args.address,
            progress=not args.no_progress,
            from_store=args.from_store,
            on_resume=lambda stored, todo: print(
                f"resuming from {store_file}: {stored} episode(s) stored, {todo} to play",
                file=sys.stderr,
            ),
        ).episodes
    except (ValueError, FileNotFoundError, MissingEpisodes, RuntimeError) as err:
        if isinstance(err, (EpisodesLost, EpisodesFailed)):
            return _report_lost(err, specs, store_file)
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = len(store.get(spec_key(s) for s in specs)) if store is not None else 0
        where = f"{kept} finished episode(s) kept in {store_file}; " if store else ""
        print(f"interrupted: {where}rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        if store is not None:
            store.close()
    summary = summarise(episodes)
    print(
        f"map {args.map}, robot {args.robot}, {args.episodes} episode(s) per policy, "
        f"seeds {args.seed}..{args.seed + args.episodes - 1}"
        + (f", model {args.model}" if args.model is not None else "")
        + (f", policy options {options}" if options else "")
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
            **({"policy_options": options} if options else {}),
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


STORE_SUFFIX = ".sqlite"


def store_path(json_path: Path | None, csv_path: Path | None) -> Path | None:
    """The default store: ``<json or csv stem>.sqlite`` beside it."""
    base = json_path if json_path is not None else csv_path
    return None if base is None else base.with_name(base.stem + STORE_SUFFIX)


def _report_lost(
    err: EpisodesLost | EpisodesFailed, specs: list[EpisodeSpec], store_file: Path | None
) -> int:
    """The one-line report of episodes lost (a dead worker) or failed twice; exit 1."""
    kept = f"; the finished ones are in {store_file}" if store_file else ""
    if isinstance(err, EpisodesLost):
        lost = ", ".join(f"{specs[i].policy} seed {specs[i].seed}" for i in err.lost)
        print(
            f"error: a worker process died: {len(err.lost)} episode(s) lost ({lost}), "
            f"{len(specs) - len(err.lost)} finished{kept}; rerun the same command to play"
            " the lost ones",
            file=sys.stderr,
        )
    else:
        print(f"error: {err}{kept}; rerun the same command to try them again", file=sys.stderr)
    return 1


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
        want, got = policy.env_observation_space, env.observation_space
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
