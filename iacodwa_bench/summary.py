"""THE statistics of the harness (best / mean / worst over runs or episodes) and THE table
writers (Markdown, CSV, strict JSON) every report goes through."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: Episode metric -> whether larger is better; the order is that of :func:`summarise`.
SUMMARY_METRICS: dict[str, bool] = {
    "path_length": False,
    "turns": False,
    "total_heading_change": False,
    "max_curvature": False,
    "min_clearance": True,
    "mean_clearance": True,
    "time_s": False,
    "wall_time_s": False,
}


def stats(
    values: Iterable[Any],
    larger_better: bool = False,
    *,
    finite_only: bool = False,
    empty: float | None = None,
) -> dict[str, float | None]:
    """Best / worst / mean of ``values``: ``{"best", "worst", "mean"}``.

    "Best" is the smallest value, or the largest when ``larger_better``; "worst" the other end.

    Args:
        values: numbers (anything ``float`` accepts).
        larger_better: whether the largest value is the best.
        finite_only: drop None and non-finite values first.
        empty: the value of all three entries when there are no values (None or NaN).
    """
    if finite_only:
        values = (x for x in values if x is not None and math.isfinite(float(x)))
    v = np.array([float(x) for x in values], dtype=float)
    if len(v) == 0:
        return {"best": empty, "worst": empty, "mean": empty}
    best, worst = (v.max(), v.min()) if larger_better else (v.min(), v.max())
    return {"best": float(best), "worst": float(worst), "mean": float(v.mean())}


def summarise(episodes: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per policy: counts, success and collision rates, best / mean / worst of each metric.

    The counts: ``episodes``, ``successes``, ``collisions`` (episodes with any contact),
    ``timeouts``, and ``reasons`` (episodes per end reason, e.g. ``{"goal": 4, "timeout": 1}``);
    ``model``: the model file of the episodes, when they name one.

    Geometric metrics are taken over the successful episodes only, as in the paper's
    Tables 3-4 (a path that does not reach the goal has no length to compare). A metric with
    no successful episode is NaN (``to_json`` writes it as null).
    """
    by_policy: dict[str, list[dict[str, Any]]] = {}
    for ep in episodes:
        by_policy.setdefault(ep["policy"], []).append(ep)
    summary: dict[str, dict[str, Any]] = {}
    for name, eps in by_policy.items():
        ok = [e for e in eps if e["success"]]
        row: dict[str, Any] = {
            "episodes": len(eps),
            "successes": len(ok),
            "success_rate": len(ok) / len(eps),
            "collisions": sum(bool(e["collision"]) for e in eps),
            "collision_rate": sum(bool(e["collision"]) for e in eps) / len(eps),
            "timeouts": sum(e.get("reason") == "timeout" for e in eps),
            "reasons": _reason_counts(eps),
        }
        models = sorted({str(e["model"]) for e in eps if e.get("model") is not None})
        if models:
            row["model"] = models[0] if len(models) == 1 else models
        for metric, larger_better in SUMMARY_METRICS.items():
            s = stats((e[metric] for e in ok if metric in e), larger_better, empty=math.nan)
            row[metric] = {"best": s["best"], "mean": s["mean"], "worst": s["worst"]}
        summary[name] = row
    return summary


def _reason_counts(episodes: list[dict[str, Any]]) -> dict[str, int]:
    """Episodes per end reason ("goal", "collision", "timeout", ...), in first-seen order."""
    counts: dict[str, int] = {}
    for e in episodes:
        if "reason" in e:
            counts[str(e["reason"])] = counts.get(str(e["reason"]), 0) + 1
    return counts


# --------------------------------------------------------------------- cells and tables
def fmt_cell(value: Any, fmt: str = ".2f") -> str:
    """``format(value, fmt)``, or ``-`` for None and non-finite floats."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, fmt)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub Markdown table (cells converted with ``str``)."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_csv(path: Path, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Write a CSV file (its folder created; None cells empty)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(headers)
        for row in rows:
            writer.writerow(["" if c is None else c for c in row])


def write_table(
    folder: Path,
    name: str,
    command: str,
    caption: str,
    headers: Sequence[str],
    md_rows: Sequence[Sequence[Any]],
    csv_headers: Sequence[str],
    csv_rows: Sequence[Sequence[Any]],
) -> str:
    """Write ``folder/<name>.md`` (command, caption, table) and ``folder/<name>.csv``.

    Returns:
        The Markdown text.
    """
    text = f"Command: `{command}`\n\n{caption}\n\n" + markdown_table(headers, md_rows) + "\n"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.md").write_text(text)
    write_csv(folder / f"{name}.csv", csv_headers, csv_rows)
    return text


# --------------------------------------------------------------------- JSON
def to_json(obj: Any) -> Any:
    """Plain JSON values, recursively: arrays to lists, numpy scalars to Python, paths to
    strings, and non-finite floats to None (strict JSON has no NaN or infinity)."""
    if isinstance(obj, dict):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_json(obj.tolist())
    if isinstance(obj, np.generic):
        return to_json(obj.item())
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def jsonable(value: Any) -> Any:
    """One value made JSON-friendly at the top level (arrays and tuples to lists, numpy
    scalars to Python); unlike :func:`to_json`, non-finite floats are kept."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    return value
