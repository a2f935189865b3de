"""Redo the article's experiments on this project's maps: tables (Markdown, CSV) and figures.

    python scripts/reproduce_paper.py                      # everything, into docs/
    python scripts/reproduce_paper.py --quick --out out/repro   # the CI smoke run
    python scripts/reproduce_paper.py --part table1 --part dwa --workers 2
    python scripts/reproduce_paper.py --store out/repro.sqlite --backend ray --address auto
    python scripts/reproduce_paper.py --store out/repro.sqlite --from-store --out out/repro

Parts: table1 (Table 1, Figures 6-7), dwa (Section 6.2, Figures 3/8 and 4/9), fusion
(Tables 3-4, Figures 10-11, the headline claims), movingai and barn (quality on third-party
ground truth, from --shared DIR; skipped with a message when it is absent). The logic lives in
``iacodwa_bench/reproduce/``; docs/REPRODUCTION.md describes the choices.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from iacodwa_bench.cli import exit_codes, nonneg_int, positive_int
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.reproduce.config import BARN_SETS, STORE_PARTS
from iacodwa_bench.reproduce.report import PARTS, ReproConfig, fill_docs_from_tables, reproduce
from iacodwa_bench.runner import BACKENDS, MissingEpisodes
from iacodwa_bench.store import ResultStore, StoreError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="reproduce_paper.py",
        description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
        epilog=exit_codes("(not used: a finished run exits 0)"),
        allow_abbrev=False,
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("docs"),
        help="output folder (tables/, figures/, results.json); the default, docs, overwrites"
        " the shipped tables and figures and refreshes the docs' generated blocks",
    )
    p.add_argument("--quick", action="store_true", help="CI mode: a few runs per row, small maps")
    p.add_argument(
        "--runs", type=positive_int, help="runs per row (default: 20, or 2-3 with --quick)"
    )
    p.add_argument("--seed", type=nonneg_int, default=0, help="run i uses seed + i")
    p.add_argument("--workers", type=positive_int, default=1, help="processes for the episodes")
    p.add_argument(
        "--shared",
        type=Path,
        help="folder holding benchmarks/ (default: ../shared beside the repo)",
    )
    p.add_argument(
        "--store",
        type=Path,
        help="results store (SQLite) of every episode played: stored episodes are read back,"
        " not played, so a rerun resumes (docs/BENCHMARKS.md)",
    )
    p.add_argument(
        "--from-store",
        action="store_true",
        help=f"play nothing: the tables of the parts made of stored rows ({', '.join(STORE_PARTS)})"
        " from --store alone (an error naming what is missing)",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="where episodes run: local (--workers processes) or ray (every CPU of the"
        " cluster; pip install '.[ray]')",
    )
    p.add_argument("--address", help="ray: the cluster to join (default: a local Ray instance)")
    p.add_argument(
        "--barn",
        type=Path,
        help="BARN worlds: any folder laid out as the BARN release (grid_files/, path_files/);"
        " default: benchmarks/barn under --shared",
    )
    p.add_argument(
        "--barn-set",
        choices=BARN_SETS,
        default="test",
        help="test: the challenge's 50 test worlds (0, 6, ..., 294); all: every world",
    )
    p.add_argument(
        "--barn-runs",
        type=positive_int,
        help="seeded runs per BARN world (default: 10, the challenge's; 1 with --quick)",
    )
    p.add_argument(
        "--part",
        action="append",
        choices=list(PARTS),
        help="run only this part (repeatable; default: all)",
    )
    p.add_argument(
        "--no-progress",
        "--quiet",
        dest="no_progress",
        action="store_true",
        help="no progress on stderr (shown by default: one line per part, and a bar on a"
        " terminal or lines of its episodes and runs)",
    )
    p.add_argument(
        "--fill-docs",
        action="store_true",
        help="run nothing: refresh the repro blocks of OUT/REPRODUCTION.md and"
        " OUT/BENCHMARKS.md from the tables already in OUT/tables",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    args = build_parser().parse_args(argv)
    if args.fill_docs:
        if not (args.out / "tables").is_dir():
            print(f"error: --fill-docs: no tables in {args.out / 'tables'}", file=sys.stderr)
            return 2
        for doc_name, names in fill_docs_from_tables(args.out).items():
            print(f"refreshed {len(names)} block(s) of {args.out / doc_name}: {', '.join(names)}")
        return 0
    if args.shared is not None and not args.shared.is_dir():
        print(
            f"note: --shared {args.shared} is not a folder; the Moving AI and BARN parts"
            " will be skipped",
            file=sys.stderr,
        )
    parts = tuple(args.part) if args.part else PARTS
    if args.from_store:
        if args.store is None:
            print("error: --from-store needs --store FILE", file=sys.stderr)
            return 2
        if not args.store.is_file():
            print(f"error: --store {args.store}: no such file", file=sys.stderr)
            return 2
        other = [p for p in parts if p not in STORE_PARTS]
        if args.part and other:
            print(
                f"error: --from-store rebuilds only the parts made of stored rows"
                f" ({', '.join(STORE_PARTS)}); {', '.join(other)} time code on this machine:"
                " run them without --from-store",
                file=sys.stderr,
            )
            return 2
        parts = tuple(p for p in parts if p in STORE_PARTS)
    if args.address is not None and args.backend != "ray":
        print("error: --address is for --backend ray", file=sys.stderr)
        return 2
    if args.store is not None:
        try:  # a bad store fails now, not after the parts before the first episode
            ResultStore(args.store, create=not args.from_store).close()
        except StoreError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
    cfg = ReproConfig(
        out=args.out,
        runs=args.runs,
        seed=args.seed,
        workers=args.workers,
        quick=args.quick,
        shared=args.shared,
        parts=parts,
        command=" ".join(["python scripts/reproduce_paper.py", *map(shlex.quote, argv)]).strip(),
        progress=not args.no_progress,
        store=args.store,
        backend=args.backend,
        address=args.address,
        from_store=args.from_store,
        barn=args.barn,
        barn_set=args.barn_set,
        barn_runs=args.barn_runs,
    )
    try:
        doc = reproduce(cfg)
    except (StoreError, MissingEpisodes) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for name in cfg.parts:
        res = doc.get(name) or {}
        if "skipped" in res:
            print(f"{name}: skipped: {res['skipped']}")
    claims = doc.get("claims")
    if claims:
        print(claims["tables"]["claims"])
    print(
        f"wrote {cfg.out / 'results.json'}, tables in {cfg.out / 'tables'},"
        f" figures in {cfg.out / 'figures'} ({doc['elapsed_s']['total']} s)"
    )
    for doc_name, names in doc.get("filled_blocks", {}).items():
        print(f"refreshed {len(names)} block(s) of {cfg.out / doc_name}")
    return 0
