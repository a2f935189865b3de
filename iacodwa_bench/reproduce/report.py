"""The reproduction's driver: :func:`reproduce` runs the parts of ``PARTS`` (speed, Table 1,
Section 6.2, Tables 3-4 and the claims, Moving AI, BARN), writes ``results.json`` with each
part's provenance (command, git commit, modified code files), and refreshes the
``<!-- repro:NAME -->`` blocks of the docs; plus the speed part (the benchmarks of
``scripts/benchmark.py`` in this process, rendered as Markdown).

``python scripts/reproduce_paper.py`` is the command line. Choices where the article (or the
issue) leaves room are marked "choice:" and listed in docs/REPRODUCTION.md with their reasons.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import re
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from iacodwa_bench.reproduce.barn_ros import barn_ros_quality
from iacodwa_bench.reproduce.config import PARTS, ROOT, ReproConfig, cpu_name, log
from iacodwa_bench.reproduce.crowds import crowds_experiment
from iacodwa_bench.reproduce.quality import barn_quality, movingai_quality
from iacodwa_bench.reproduce.sec62 import dwa_experiment
from iacodwa_bench.reproduce.table1 import gradient_experiment
from iacodwa_bench.reproduce.tables34 import fusion_experiment, headline_claims
from iacodwa_bench.speed import benchmark_report
from iacodwa_bench.speed_report import speed_markdown
from iacodwa_bench.summary import to_json

__all__ = [
    "PARTS",
    "ReproConfig",
    "fill_doc_blocks",
    "fill_docs_from_tables",
    "reproduce",
    "speed_benchmark",
]


# --------------------------------------------------------------------- speed (benchmark.py)
def speed_benchmark(cfg: ReproConfig) -> dict[str, Any]:
    """Run the speed benchmarks of ``scripts/benchmark.py`` (``--quick`` in quick mode)
    in this process, first and alone, keep their JSON as ``tables/benchmark.json`` and render
    it (:func:`iacodwa_bench.speed_report.speed_markdown`).

    A failing benchmark is reported as skipped (with its error), not raised: the speed figures
    are another suite's business.
    """
    folder = cfg.out / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / "benchmark.json"
    try:
        report = benchmark_report(quick=cfg.quick)
    except Exception as err:  # noqa: BLE001 (any failure: report it, run the other parts)
        return {"skipped": f"scripts/benchmark.py failed: {type(err).__name__}: {err}"}
    target.write_text(json.dumps(report, indent=2) + "\n")
    command = "python scripts/benchmark.py" + (" --quick" if cfg.quick else "")
    text = f"Command: `{command}` (run by `{cfg.command}`)\n\n" + speed_markdown(report, cpu_name())
    (folder / "speed.md").write_text(text)
    return {
        "suites": [k for k in report if k not in ("machine", "started")],
        "tables": {"speed": text},
    }


# --------------------------------------------------------------------- docs, driver
_BLOCK = re.compile(
    r"(<!-- repro:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /repro:(?P=name) -->)", re.DOTALL
)


def fill_doc_blocks(path: Path, blocks: dict[str, str]) -> list[str]:
    """Replace the text between ``<!-- repro:NAME -->`` and ``<!-- /repro:NAME -->`` lines.

    Blocks whose name is not in ``blocks`` are left as they are.

    Returns:
        The names of the blocks that were filled.
    """
    text = Path(path).read_text()
    filled: list[str] = []

    def repl(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in blocks:
            return m.group(0)
        filled.append(name)
        return m.group(1) + blocks[name].rstrip("\n") + "\n" + m.group(4)

    new = _BLOCK.sub(repl, text)
    if new != text:
        Path(path).write_text(new)
    return filled


def fill_docs_from_tables(out: Path) -> dict[str, list[str]]:
    """Refresh the ``repro:NAME`` blocks of ``out/REPRODUCTION.md`` and ``out/BENCHMARKS.md``
    from the tables already written under ``out/tables`` (``NAME.md``), without running
    anything.

    Returns:
        Per document, the names of the blocks that were filled.
    """
    out = Path(out)
    bench, speed = out / "tables" / "benchmark.json", out / "tables" / "speed.md"
    if bench.is_file() and speed.is_file():
        # Re-render the speed figures from the kept JSON, under the original command line.
        header = speed.read_text().split("\n", 1)[0]
        speed.write_text(header + "\n\n" + speed_markdown(json.loads(bench.read_text())))
    blocks = {p.stem: p.read_text() for p in sorted((out / "tables").glob("*.md"))}
    aliases = {"dwa_sec6_2": "dwa"}  # table file -> block name
    for stem, name in aliases.items():
        if stem in blocks:
            blocks[name] = blocks[stem]
    filled = {}
    for doc_name in ("REPRODUCTION.md", "BENCHMARKS.md", "CROWDS.md"):
        path = out / doc_name
        if path.is_file():
            filled[doc_name] = fill_doc_blocks(path, blocks)
    return filled


def _git(*args: str) -> str:
    try:
        proc = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
        return proc.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _git_commit() -> str:
    return _git("rev-parse", "--short", "HEAD") or "unknown"


def _code_state() -> dict[str, Any]:
    """The commit and the code files that differ from it (the code a part really ran)."""
    changed = _git(
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        "iacodwa_bench",
        "planners",
        "iacodwa_gym",
        "scripts",
        "maps",
    )
    return {
        "git_commit": _git_commit(),
        "modified_files": [
            line.split(maxsplit=1)[1] for line in changed.splitlines() if line.strip()
        ],
    }


def reproduce(cfg: ReproConfig) -> dict[str, Any]:
    """Run the selected parts, write tables, figures and ``results.json`` under ``cfg.out``.

    Markdown files ``REPRODUCTION.md`` and ``BENCHMARKS.md`` found in ``cfg.out`` get their
    ``<!-- repro:NAME -->`` blocks refreshed with the new tables (see :func:`fill_doc_blocks`).
    An existing ``results.json`` keeps the parts not run this time; every part records its
    command, start time, git commit and the code files modified against it (``meta``).

    Returns:
        The results document (also written to ``out/results.json``).
    """
    cfg.out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    doc: dict[str, Any] = {
        "command": cfg.command,
        "config": {k: v for k, v in dataclasses.asdict(cfg).items() if k != "progress"},
        **_code_state(),
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu": cpu_name(),
            "machine": platform.machine(),
        },
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "elapsed_s": {},
    }
    blocks: dict[str, str] = {}

    def part(name: str, fn: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        t0 = time.perf_counter()
        log(cfg, f"[reproduce] {name} ...")
        meta = {"command": cfg.command, "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        meta.update(_code_state())
        res = fn()
        doc["elapsed_s"][name] = round(time.perf_counter() - t0, 1)
        meta["elapsed_s"] = doc["elapsed_s"][name]
        res["meta"] = meta
        for key, text in res.get("tables", {}).items():
            blocks[key] = text
        if "skipped" in res:
            blocks[name] = f"Skipped: {res['skipped']}.\n"
            log(cfg, f"[reproduce] {name} skipped: {res['skipped']}")
        else:
            log(cfg, f"[reproduce] {name} done in {doc['elapsed_s'][name]} s")
        return res

    if "speed" in cfg.parts:
        doc["speed"] = part("speed", lambda: speed_benchmark(cfg))
    if "table1" in cfg.parts:
        doc["table1"] = part("table1", lambda: gradient_experiment(cfg))
    if "dwa" in cfg.parts:
        doc["dwa"] = part("dwa", lambda: dwa_experiment(cfg))
    if "fusion" in cfg.parts:
        fusion = {t: part(t, lambda t=t: fusion_experiment(cfg, t)) for t in ("table3", "table4")}
        doc.update(fusion)
        doc["claims"] = part("claims", lambda: headline_claims(cfg, fusion))
    if "movingai" in cfg.parts:
        doc["movingai"] = part("movingai", lambda: movingai_quality(cfg))
    if "barn" in cfg.parts:
        doc["barn"] = part("barn", lambda: barn_quality(cfg))
    if "barn-ros" in cfg.parts:
        doc["barn-ros"] = part("barn-ros", lambda: barn_ros_quality(cfg))
    if "crowds" in cfg.parts:
        doc["crowds"] = part("crowds", lambda: crowds_experiment(cfg))
    doc["elapsed_s"]["total"] = round(time.perf_counter() - t_all, 1)
    doc["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    slim = {
        k: ({kk: vv for kk, vv in v.items() if kk != "tables"} if isinstance(v, dict) else v)
        for k, v in doc.items()
    }
    # Parts not run this time keep their earlier results (each part carries its own meta).
    target = cfg.out / "results.json"
    merged: dict[str, Any] = {}
    if target.is_file():
        try:
            merged = json.loads(target.read_text())
        except json.JSONDecodeError:
            merged = {}
    elapsed = {**merged.get("elapsed_s", {}), **slim.get("elapsed_s", {})}
    merged.update(slim)
    merged["elapsed_s"] = elapsed
    target.write_text(json.dumps(to_json(merged), indent=1) + "\n")
    filled = {}
    for doc_name in ("REPRODUCTION.md", "BENCHMARKS.md", "CROWDS.md"):
        path = cfg.out / doc_name
        if path.is_file():
            filled[doc_name] = fill_doc_blocks(path, blocks)
    doc["filled_blocks"] = filled
    return doc
