"""The tables, the generated discussion and the doc block of the map hypothesis test
(:mod:`iacodwa_bench.reproduce.map_hypothesis`): every number printed comes from the scored
candidates, none is typed by hand."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from iacodwa_bench.reproduce.map_hypothesis import (
    ACO_READINGS,
    COLONY_RUNS,
    LENGTH_TOL,
    SEEN_LENGTHS,
    TABLE1_FIGURES,
    TABLE3_FIGURES,
    fits,
    score_task,
    violations,
)
from iacodwa_bench.summary import markdown_table, write_csv


def _corners(cut: bool) -> str:
    return "cut" if cut else "no-cut"


def candidate_name(c: dict[str, Any]) -> str:
    """E.g. ``aco_classic_20x20/flipud T1 cut printed, T3 no-cut mirrored``."""
    return (
        f"{c['map']}/{c['orientation']} T1 {_corners(c['cc1'])} {c['t1']},"
        f" T3 {_corners(c['cc3'])} {c['t3']}"
    )


def _cell(rec: dict[str, Any], label: str, mark: tuple[bool, bool] = (False, False)) -> str:
    if rec["status"] != "ok":
        return rec["status"]
    p = rec["planners"][label]
    if p["best"] is None:
        return "no path"
    length, turns = f"{p['best']:.4f}", f"{p['turns_best']}"
    if p["turns_at_best"] != p["turns_best"]:
        turns += f" ({p['turns_at_best']})"
    length = f"**{length}**" if mark[0] else length
    turns = f"**{turns}**" if mark[1] else turns
    hits = f" ({p['best_hits']}/{p['runs']})" if p["runs"] > 1 else ""
    return f"{length}{hits} / {turns}"


def _marks(c: dict[str, Any], s: str, row: str) -> tuple[bool, bool]:
    return (f"{row} length" in c[s]["matched"], f"{row} turns" in c[s]["matched"])


N_SEEN = sum(len(v) for v in SEEN_LENGTHS.values())
HEADERS = [
    "rank",
    "candidate",
    "role",
    f"score /{len(TABLE1_FIGURES) + len(TABLE3_FIGURES)}",
    f"T1 /{len(TABLE1_FIGURES)}",
    f"T3 /{len(TABLE3_FIGURES)}",
    f"seen /{N_SEEN}",
    "violations",
    "T1 A*",
    "T1 any-angle",
    "T1 Theta*",
    "Exp1",
    "Exp2",
    "Exp3",
    "ACO (reading)",
    "IACO",
    "T3 A*",
    "T3 any-angle",
    "T3 ACO (reading)",
    "T3 IACO R 0.5",
]
CSV_HEADERS = [
    "rank",
    "map",
    "orientation",
    "t1_corner_cutting",
    "t1_convention",
    "t3_corner_cutting",
    "t3_convention",
    "same_corners",
    "role",
    "score",
    "t1_matched",
    "t3_matched",
    "seen",
    "fits",
    "violations",
    "matched",
    "twin",
    "t1_status",
    "t1_astar",
    "t1_astar_turns",
    "t1_visibility",
    "t1_theta",
    "t1_theta_turns",
    *[f"t1_{p}_{k}" for p in COLONY_RUNS["table1"] for k in ("best", "hits", "turns")],
    "t3_status",
    "t3_astar",
    "t3_astar_turns",
    "t3_visibility",
    *[f"t3_{p}_{k}" for p in COLONY_RUNS["table3"] for k in ("best", "hits", "turns")],
]


def md_row(rank: int, c: dict[str, Any], role: str) -> list[str]:
    t1, t3 = c["table1"], c["table3"]
    aco1 = c["s1"]["aco"] or "aco-goal"
    aco3 = c["s3"]["aco"] or "aco-goal"
    return [
        str(rank),
        candidate_name(c),
        role,
        str(c["score"]),
        str(len(c["s1"]["matched"])),
        str(len(c["s3"]["matched"])),
        str(c["seen"]),
        ", ".join(c["violations"]) or "-",
        _cell(t1, "astar"),
        _cell(t1, "visibility"),
        _cell(t1, "theta"),
        _cell(t1, "iaco-exp1", _marks(c, "s1", "Experiment 1")),
        _cell(t1, "iaco-exp2", _marks(c, "s1", "Experiment 2")),
        _cell(t1, "iaco-exp3", _marks(c, "s1", "Experiment 3")),
        _cell(t1, aco1, _marks(c, "s1", "ACO")) + f" ({aco1})",
        _cell(t1, "iaco", _marks(c, "s1", "IACO")),
        _cell(t3, "astar", ("[33] length" in c["s3"]["matched"], False)),
        _cell(t3, "visibility"),
        _cell(t3, aco3, _marks(c, "s3", "ACO")) + f" ({aco3})",
        _cell(t3, "iaco"),
    ]


def _get(rec: dict[str, Any], label: str, key: str) -> Any:
    return rec["planners"][label][key] if rec["status"] == "ok" else None


def csv_row(rank: int, c: dict[str, Any], role: str) -> list[Any]:
    t1, t3 = c["table1"], c["table3"]
    return [
        rank,
        c["map"],
        c["orientation"],
        c["cc1"],
        c["t1"],
        c["cc3"],
        c["t3"],
        c["same_corners"],
        role,
        c["score"],
        len(c["s1"]["matched"]),
        len(c["s3"]["matched"]),
        c["seen"],
        fits(c),
        "; ".join(c["violations"]),
        "; ".join(c["s1"]["matched"] + c["s3"]["matched"]),
        c["twin"],
        t1["status"],
        _get(t1, "astar", "best"),
        _get(t1, "astar", "turns_best"),
        _get(t1, "visibility", "best"),
        _get(t1, "theta", "best"),
        _get(t1, "theta", "turns_best"),
        *[
            _get(t1, p, k)
            for p in COLONY_RUNS["table1"]
            for k in ("best", "best_hits", "turns_best")
        ],
        t3["status"],
        _get(t3, "astar", "best"),
        _get(t3, "astar", "turns_best"),
        _get(t3, "visibility", "best"),
        *[
            _get(t3, p, k)
            for p in COLONY_RUNS["table3"]
            for k in ("best", "best_hits", "turns_best")
        ],
    ]


# --------------------------------------------------------------------- discussion
def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.4f}"


def _details(c: dict[str, Any]) -> list[str]:
    """What the candidate's runs gave, per planner, with the article lengths among them."""
    out = []
    for task, s in (("table1", "s1"), ("table3", "s3")):
        rec = c[task]
        if rec["status"] != "ok":
            out.append(f"  - {task}: {rec['status']}")
            continue
        parts = []
        for label, p in rec["planners"].items():
            seen = [
                v for v in SEEN_LENGTHS[task] if any(abs(v - w) <= LENGTH_TOL for w in p["lengths"])
            ]
            extra = (
                f", article lengths among its runs: {', '.join(map(_fmt, seen))}" if seen else ""
            )
            hits = f" ({p['best_hits']}/{p['runs']} runs)" if p["runs"] > 1 else ""
            parts.append(
                f"`{label}` {_fmt(p['best'])} m{hits}, fewest turns {p['turns_best']}{extra}"
            )
        out.append(
            f"  - {task} (start {tuple(rec['start'])}, goal {tuple(rec['goal'])}): "
            + "; ".join(parts)
            + f". Matched: {', '.join(c[s]['matched']) or 'none'}."
        )
    return out


def _task_records(cands: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """The distinct task records of ``cands``, by task."""
    out: dict[str, dict[tuple[Any, ...], dict[str, Any]]] = {"table1": {}, "table3": {}}
    for c in cands:
        for task in out:
            r = c[task]
            out[task][(r["map"], r["orientation"], r["corner_cutting"], r["convention"])] = r
    return {t: list(v.values()) for t, v in out.items()}


def _query_lines(cands: list[dict[str, Any]]) -> list[str]:
    """Per task: the queries skipped, consistent with the constraints, and how many of the
    consistent ones match or see each article figure."""
    lines = []
    for task, recs in _task_records(cands).items():
        figs = TABLE1_FIGURES if task == "table1" else TABLE3_FIGURES
        skipped: dict[str, int] = {}
        for r in recs:
            if r["status"] != "ok":
                skipped[r["status"]] = skipped.get(r["status"], 0) + 1
        ok = [r for r in recs if not violations({task: r}, tasks=(task,))]
        lines.append(
            f"- {task}: {len(recs)} queries (map, orientation, corner model, convention);"
            f" skipped {sum(skipped.values())}"
            + (f" ({', '.join(f'{v} {k}' for k, v in sorted(skipped.items()))})" if skipped else "")
            + f"; {len(ok)} consistent with the {task} constraints"
            + (f" ({', '.join(sorted({r['map'] for r in ok}))})." if ok else ".")
        )
        scored = [score_task(r, figs) for r in ok]
        for f in figs:
            k = sum(f"{f.row} {f.metric}" in sc["matched"] for sc in scored)
            lines.append(f"  - {f.row} {f.metric} {f.value:g}: matched by {k} of {len(ok)}")
        for v in SEEN_LENGTHS[task]:
            k = sum(v in sc["seen"] for sc in scored)
            lines.append(f"  - {v:.4f} m among the runs of {k} of {len(ok)}")
    return lines


def discussion(cands: list[dict[str, Any]], maps: list[dict[str, str]], seeds: int) -> str:
    """A Markdown discussion of the scores, every number taken from ``cands``."""
    roles = {m["map"]: m["role"] for m in maps}
    n = len(cands)
    clean = [c for c in cands if not c["violations"]]
    names = list(dict.fromkeys(c["map"] for c in cands))
    lines = [
        f"- {n} candidates: {len(names)} maps x 8 orientations x (2 corner models x 2"
        f" conventions) for Table 1 x the same 4 for Table 3; {seeds} seeds per colony"
        f" planner and query."
    ]
    for m in maps:
        if m["copy_of"]:
            lines.append(f"- `{m['map']}` is skipped: its cells are {m['copy_of']}.")
    lines += _query_lines(cands)
    by_map = {m: sum(1 for c in clean if c["map"] == m) for m in names}
    lines.append(
        f"- {len(clean)} of {n} candidates violate no constraint: "
        + ", ".join(f"`{m}` {k}" for m, k in by_map.items())
        + "."
    )
    for title, group in (
        ("one corner model for both tables", [c for c in clean if c["same_corners"]]),
        ("a corner model per table", [c for c in clean if not c["same_corners"]]),
    ):
        if not group:
            lines.append(f"- No violation-free candidate with {title}.")
            continue
        top = [c for c in group if c["score"] == group[0]["score"]]
        lines.append(
            f"- Best violation-free candidate with {title}: score {group[0]['score']}/"
            f"{len(TABLE1_FIGURES) + len(TABLE3_FIGURES)} ({len(top)} candidates at that"
            " score):"
        )
        for c in top[:3]:
            lines.append(
                f"  - {candidate_name(c)} ({roles[c['map']]}): Table 1"
                f" {len(c['s1']['matched'])}/{len(TABLE1_FIGURES)}, Table 3"
                f" {len(c['s3']['matched'])}/{len(TABLE3_FIGURES)}, article lengths"
                f" seen {c['seen']}/{N_SEEN}."
            )
        lines.append(f"  - Details of {candidate_name(group[0])}:")
        lines += ["  " + x for x in _details(group[0])]
    fitting = [c for c in cands if fits(c)]
    need = len(TABLE1_FIGURES) // 2 + 1
    if fitting:
        lines.append(
            f"- **Fits** (no violation, at least {need} of {len(TABLE1_FIGURES)}"
            f" Table 1 figures): " + "; ".join(candidate_name(c) for c in fitting) + "."
        )
    else:
        most = max((len(c["s1"]["matched"]) for c in clean), default=0)
        lines.append(
            f"- **No candidate fits** by the rule (no violation and at least {need} of"
            f" {len(TABLE1_FIGURES)} Table 1 figures): the most Table 1 figures"
            f" matched without violation is {most}."
        )
    for role in ("literature", "control"):
        mine = [c for c in clean if roles[c["map"]] == role]
        if mine:
            lines.append(
                f"- Best violation-free score of a {role} map: {mine[0]['score']}"
                f" (seen {mine[0]['seen']}), {candidate_name(mine[0])}."
                + (
                    " A control map cannot be the article's: a score it reaches is what"
                    " chance gives."
                    if role == "control"
                    else ""
                )
            )
    lines.append("- Best candidate of each map (violation-free if any):")
    for m in names:
        c = next(c for c in cands if c["map"] == m)
        lines.append(
            f"  - `{m}` ({roles[m]}): {candidate_name(c)}, score {c['score']},"
            f" seen {c['seen']}, violations: {', '.join(c['violations']) or 'none'}."
        )
    counts = dict.fromkeys(ACO_READINGS, 0)
    for r in _task_records(cands)["table1"]:
        sc = score_task(r, TABLE1_FIGURES)
        if any(x.startswith("ACO") for x in sc["matched"]):
            counts[sc["aco"]] += 1
    lines.append(
        "- Table 1 queries whose ACO row matched at least one figure, by the reading that"
        " matched: " + ", ".join(f"`{r}` {k}" for r, k in counts.items()) + "."
    )
    lines += _twin_lines(cands)
    return "\n".join(lines) + "\n"


def _twin_lines(cands: list[dict[str, Any]]) -> list[str]:
    """Seed noise, measured on twin pairs: (T, mirrored) and (twin(T), printed) of Table 1
    are one query up to a reflection."""
    t1 = {}
    for c in cands:
        rec = c["table1"]
        t1[(c["map"], c["orientation"], c["cc1"], c["t1"])] = (rec, c["twin"])
    pairs = same_opt = same_score = 0
    for (m, _o, cc, conv), (rec, tw) in t1.items():
        twin_rec = t1.get((m, tw, cc, "printed"))
        if conv != "mirrored" or rec["status"] != "ok" or twin_rec is None:
            continue
        other = twin_rec[0]
        pairs += 1
        p, q = rec["planners"], other["planners"]
        same_opt += all(
            abs(p[k]["best"] - q[k]["best"]) <= LENGTH_TOL for k in ("astar", "visibility")
        )
        n1 = len(score_task(rec, TABLE1_FIGURES)["matched"])
        same_score += n1 == len(score_task(other, TABLE1_FIGURES)["matched"])
    if not pairs:
        return []
    return [
        f"- Seed noise: of {pairs} Table 1 twin pairs (a y-mirrored query and the same"
        f" query on the flipud-composed orientation, one query up to a reflection),"
        f" {same_opt} have the same A* and any-angle optima (all should) and {same_score}"
        f" the same number of Table 1 figures matched; the others differ only by the"
        f" colonies' random draws."
    ]


# --------------------------------------------------------------------- outputs
BEGIN = "<!-- map_hypothesis:begin (generated by scripts/map_hypothesis.py; do not edit) -->"
END = "<!-- map_hypothesis:end -->"


def write_outputs(
    out: Path,
    cands: list[dict[str, Any]],
    maps: list[dict[str, str]],
    seeds: int,
    command: str,
    wall_s: float,
    top: int = 20,
) -> dict[str, Path]:
    """Write ``out/tables/map_hypothesis.{md,csv}`` and the generated block of
    ``out/MAP_HYPOTHESIS.md`` (the file is created if missing); return the paths."""
    roles = {m["map"]: m["role"] for m in maps}
    md_rows = [md_row(i + 1, c, roles[c["map"]]) for i, c in enumerate(cands)]
    csv_rows = [csv_row(i + 1, c, roles[c["map"]]) for i, c in enumerate(cands)]
    caption = (
        f"Candidates for the article's 20x20 map, sorted: no violation first, then score"
        f" (article figures matched: lengths within {LENGTH_TOL:g} m, turns exactly), then"
        f" article lengths seen among any run. Cells: best length (runs reaching it) / fewest"
        f" turns over {seeds} seeds (in brackets: the turns of the shortest run, where they"
        f" differ); bold = matches the article. Wall time {wall_s:.0f} s."
    )
    tables = out / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    md = tables / "map_hypothesis.md"
    md.write_text(f"Command: `{command}`\n\n{caption}\n\n{markdown_table(HEADERS, md_rows)}\n")
    csv = tables / "map_hypothesis.csv"
    write_csv(csv, CSV_HEADERS, csv_rows)
    sources = "\n".join(
        f"| `{m['map']}` | {m['role']} | {m['copy_of'] or '-'} | {m['source']} |" for m in maps
    )
    block = "\n".join(
        [
            BEGIN,
            "",
            f"Command: `{command}` (wall time {wall_s:.0f} s).",
            "",
            "| map | role | copy of | source |",
            "|---|---|---|---|",
            sources,
            "",
            f"The first {min(top, len(cands))} of {len(cands)} candidates (all:"
            " [tables/map_hypothesis.md](tables/map_hypothesis.md),"
            " [.csv](tables/map_hypothesis.csv)). " + caption,
            "",
            markdown_table(HEADERS, md_rows[:top]),
            "",
            "### What the numbers say",
            "",
            discussion(cands, maps, seeds),
            END,
        ]
    )
    doc = out / "MAP_HYPOTHESIS.md"
    text = doc.read_text() if doc.is_file() else "# Is a shipped map the article's map?\n\n"
    if BEGIN.split(" (")[0] in text and END in text:
        head = text[: text.index(BEGIN.split(" (")[0])]
        tail = text[text.index(END) + len(END) :]
        text = head + block + tail
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    doc.write_text(text)
    return {"md": md, "csv": csv, "doc": doc}
