"""Quality on third-party ground truth: the global planners on Moving AI scenarios (ratio to the
octile optimum of the ``.scen`` files) and the policies on the BARN worlds (success, collisions,
BARN score). Both read ``benchmarks/`` under ``ReproConfig.shared_dir`` and are skipped, with a
message, when it is absent."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.figures import barn_figure
from iacodwa_bench.reproduce.config import ReproConfig, robot_text, write_table
from iacodwa_bench.summary import fmt_cell, stats, write_csv
from iacodwa_gym.env import resolve_map
from iacodwa_gym.maps.io import BARN_GOAL, BARN_START, barn_world, read_scen
from iacodwa_gym.metrics import path_length
from iacodwa_gym.robot import get_preset
from planners.fusion import REFINEMENTS
from planners.learned import DEFAULT_MODEL_DIR
from planners.registry import make_planner

# BARN (shared/benchmarks/barn/README.md); the world loader and its frame are
# iacodwa_gym.maps.io.barn_world's.
BARN_GOAL_RADIUS = 1.0  # metres
BARN_TIME_LIMIT = 100.0  # seconds
# Extra BARN rows: a preset with FusionConfig overrides, under "preset, field" labels.
BARN_VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "acodwa, switch_needs_sight": ("acodwa", {"switch_needs_sight": True}),
    "iacodwa-plus, route_piece=0.3": ("iacodwa-plus", {"route_piece": 0.3}),
    # ours without the refinements made for BARN's narrow gaps
    "iacodwa-plus, switch_needs_sight=False": ("iacodwa-plus", {"switch_needs_sight": False}),
    "iacodwa-plus, margin_escape=False": ("iacodwa-plus", {"margin_escape": False}),
    "iacodwa-plus, margin_search=False": ("iacodwa-plus", {"margin_search": False}),
}


def _off_rows() -> str:
    """What the "iacodwa-plus, X=False" rows switch off, for the captions: each field X and
    the refinement of ``REFINEMENTS`` that sets it, where the names differ."""
    parts = []
    for label in BARN_VARIANTS:
        if label.startswith("iacodwa-plus, ") and label.endswith("=False"):
            field = label.split(", ")[1].removesuffix("=False")
            name = next(k for k, fields in REFINEMENTS.items() if field in fields)
            parts.append(field if name == field else f"{field}: refinement {name}")
    return ", ".join(parts)


#: The fields (and refinements) the "iacodwa-plus, X=False" rows switch off.
BARN_OFF_ROWS = _off_rows()
#: The BARN challenge's test set: worlds 0, 6, ..., 294 (the release holds all 300).
BARN_TEST_SET: tuple[int, ...] = tuple(range(0, 300, 6))
BARN_CHALLENGE_SPEED = 2.0  # m/s, the speed the challenge's score uses for its robot

MOVINGAI_MAPF = (
    "room-32-32-4",
    "maze-32-32-2",
    "random-32-32-20",
    "random-64-64-20",
    "room-64-64-8",
    "den312d",
    "warehouse-10-20-10-2-1",
    "Berlin_1_256",
)
MOVINGAI_GRID = (
    "arena2",
    "8room_000",
    "maze512-1-0",
    "random512-10-0",
    "Berlin_0_512",
    "AR0011SR",
)
#: choice: the ant colonies run on maps of at most this many cells (50 ants x 100
#: iterations on a 512 x 512 map would take hours on the CI machine).
ACO_MAX_CELLS = 64 * 64 * 2


def _octile_length(cells: np.ndarray) -> float | None:
    """Length of an 8-connected cell path in cells (None if a step is not one grid move,
    e.g. the sparse vertices Theta* reports)."""
    c = np.asarray(cells, dtype=float)
    if len(c) < 2:
        return 0.0 if len(c) else None
    d = np.abs(np.diff(c, axis=0))
    if (d.max(axis=1) > 1).any() or (d.sum(axis=1) == 0).any():
        return None
    return float(np.sum(np.where(d.sum(axis=1) == 2, math.sqrt(2.0), 1.0)))


#: The kind of the Moving AI rows in a results store (part of their keys).
MOVINGAI_KIND = "movingai-planner"


def movingai_row(spec: EpisodeSpec) -> dict[str, Any]:
    """All sampled lines (``spec.env_kwargs["lines"]``, 0-based) of one map (``map``, its
    ``name`` and ``scenarios`` file) for the planner ``spec.policy``: the runner's episode
    function."""
    kw = spec.env_kwargs
    map_path, scen_path, line_ids = kw["map"], kw["scenarios"], kw["lines"]
    planner_name, seed = spec.policy, spec.seed
    grid = resolve_map(map_path)  # the runner's worker hands it over loaded, once per worker
    scen = read_scen(scen_path)
    planner = make_planner(planner_name, seed=seed)
    records = []
    for line in line_ids:
        sc = scen[line]
        s, g = sc.start_goal_m(grid)
        res = planner.plan(grid, s, g)
        rec = {
            "line": line + 1,
            "optimal": sc.optimal_length,
            "status": res.status.value,
            "time_s": float(res.time_s),
            "ratio": None,
            "grid_ratio": None,
        }
        if res.found and sc.optimal_length > 0:
            rec["ratio"] = float(res.length) / grid.resolution / sc.optimal_length
            # Theta* and the visibility graph report sparse vertices, not a grid path.
            grid_path = planner_name not in ("theta", "visibility") and len(res.grid_path)
            grid_len = _octile_length(res.grid_path) if grid_path else None
            if grid_len is not None:
                rec["grid_ratio"] = grid_len / sc.optimal_length
        records.append(rec)
    return {"map": kw["name"], "planner": planner_name, "records": records}


def movingai_quality(cfg: ReproConfig) -> dict[str, Any]:
    """Global planners on a sample of Moving AI scenario lines: length / octile optimum.

    choice: per map, ``k`` lines evenly spaced through the ``.scen`` file (the files are
    sorted by length bucket, so the sample spans short to long queries), skipping lines with
    start == goal. ACO and IACO run only on maps of at most ``ACO_MAX_CELLS`` cells.
    """
    root = cfg.shared_dir / "benchmarks" / "movingai"
    if not root.is_dir():
        return {"skipped": f"Moving AI data not found at {root} (pass --shared DIR)"}
    if cfg.quick:
        maps = [("mapf", "room-32-32-4")]
        planners_ = ("astar", "theta", "iaco")
        k = 3
    else:
        maps = [("mapf", m) for m in MOVINGAI_MAPF] + [("grid", m) for m in MOVINGAI_GRID]
        planners_ = ("astar", "theta", "visibility", "aco", "iaco")
        k = 10
    specs = []
    for sub, name in maps:
        map_path = root / sub / f"{name}.map"
        scen_path = (
            root / sub / f"{name}-random-1.scen"
            if sub == "mapf"
            else root / sub / f"{name}.map.scen"
        )
        if not (map_path.is_file() and scen_path.is_file()):
            continue
        scen = read_scen(scen_path)
        valid = [i for i, sc in enumerate(scen) if sc.optimal_length > 0]
        ids = [valid[int(j)] for j in np.linspace(0, len(valid) - 1, min(k, len(valid)))]
        cells = scen[0].width * scen[0].height
        for p in planners_:
            if p in ("aco", "iaco") and cells > ACO_MAX_CELLS:
                continue
            if p == "visibility" and cells > 256 * 256:
                continue  # choice: the visibility graph of a 512 x 512 map is too slow here
            task = {"map": str(map_path), "name": name, "scenarios": str(scen_path), "lines": ids}
            specs.append(EpisodeSpec(p, cfg.seed, task))
    results = cfg.play(specs, episode_fn=movingai_row, kind=MOVINGAI_KIND)
    rows, tables = movingai_tables(cfg, k, results)
    return {"lines_per_map": k, "rows": rows, "tables": tables}


def movingai_tables(
    cfg: ReproConfig, k: int, results: list[dict[str, Any]]
) -> tuple[dict[str, Any], dict[str, str]]:
    """Per map and planner: the summary row; write ``tables/movingai.{md,csv}`` and
    ``movingai_lines.csv``. Returns the rows and the Markdown texts by block name."""
    md_rows, csv_rows, run_rows = [], [], []
    rows = {}
    for res in results:
        recs = res["records"]
        ratios = [r["ratio"] for r in recs if r["ratio"] is not None]
        gratios = [r["grid_ratio"] for r in recs if r["grid_ratio"] is not None]
        row = {
            "lines": len(recs),
            "found": sum(r["status"] == "found" for r in recs),
            "ratio": stats(ratios, finite_only=True),
            "grid_ratio": stats(gratios, finite_only=True),
            "optimal": sum(abs(x - 1.0) <= 1e-6 for x in gratios if x is not None),
            "time_s_mean": float(np.mean([r["time_s"] for r in recs])) if recs else None,
        }
        rows[f"{res['map']}/{res['planner']}"] = row
        any_angle = res["planner"] in ("theta", "visibility", "iaco")
        md_rows.append(
            [
                f"`{res['map']}`",
                f"`{res['planner']}`",
                f"{row['found']}/{row['lines']}",
                fmt_cell(row["ratio"]["mean"], ".4f"),
                fmt_cell(row["ratio"]["best"], ".4f"),
                fmt_cell(row["ratio"]["worst"], ".4f"),
                fmt_cell(row["grid_ratio"]["mean"], ".4f") if gratios else "-",
                f"{row['optimal']}/{len(gratios)}" if gratios else "-",
                fmt_cell(row["time_s_mean"], ".4f"),
                "yes" if any_angle else "no",
            ]
        )
        csv_rows.append(
            [
                res["map"],
                res["planner"],
                row["found"],
                row["lines"],
                row["ratio"]["mean"],
                row["ratio"]["best"],
                row["ratio"]["worst"],
                row["grid_ratio"]["mean"],
                row["optimal"],
                row["time_s_mean"],
            ]
        )
        for r in recs:
            run_rows.append(
                [
                    res["map"],
                    res["planner"],
                    r["line"],
                    r["optimal"],
                    r["status"],
                    r["ratio"],
                    r["grid_ratio"],
                    r["time_s"],
                ]
            )
    caption = (
        f"Moving AI: {k} scenario lines per map, evenly spaced through the `.scen` file"
        " (`random-1` for the MAPF maps); ratio = returned path length / the file's optimal"
        " length (8-connected, no corner cutting); grid ratio = the raw grid path's octile"
        " length / optimal, for planners that report an 8-connected grid path (A*, the ant"
        " colonies; `optimal` counts grid ratios within 1e-6 of 1)."
        " Any-angle outputs (Theta*, visibility graph, IACO's key-node path) can be shorter"
        " than the octile optimum, so a ratio below 1 is expected for them."
        f" ACO/IACO only on maps of at most {ACO_MAX_CELLS} cells; visibility graph up to"
        " 256 x 256. Planner seed " + str(cfg.seed) + "."
    )
    headers = [
        "map",
        "planner",
        "found",
        "ratio mean",
        "ratio min",
        "ratio max",
        "grid ratio mean",
        "grid path optimal",
        "time s mean",
        "any-angle",
    ]
    tables = {
        "movingai": write_table(
            cfg,
            "movingai",
            caption,
            headers,
            md_rows,
            [
                "map",
                "planner",
                "found",
                "lines",
                "ratio_mean",
                "ratio_min",
                "ratio_max",
                "grid_ratio_mean",
                "grid_optimal",
                "time_mean_s",
            ],
            csv_rows,
        )
    }
    write_csv(
        cfg.out / "tables" / "movingai_lines.csv",
        ["map", "planner", "line", "optimal", "status", "ratio", "grid_ratio", "time_s"],
        run_rows,
    )
    return rows, tables


# --------------------------------------------------------------------- BARN
def barn_score(success: bool, time_s: float, optimal_time_s: float) -> float:
    """The BARN score: success x t_opt / clip(t, 2 t_opt, 8 t_opt) (at most 0.5).

    Raises:
        ValueError: ``optimal_time_s`` is not positive (a negative reference length, as
            DynaBARN's run.py's -31 m, makes the clip's bounds cross and every success 0.125).
    """
    if not optimal_time_s > 0:
        raise ValueError(
            f"barn_score: the optimal time must be positive, got {optimal_time_s!r} s (is the"
            " reference path length positive?)"
        )
    if not success:
        return 0.0
    return float(optimal_time_s / np.clip(time_s, 2.0 * optimal_time_s, 8.0 * optimal_time_s))


def barn_world_ids(folder: Path, barn_set: str = "test") -> list[int]:
    """The world ids of a folder laid out as the BARN release (``grid_files/grid_N.npy`` with
    ``path_files/path_N.npy``): the test set's that are present (``test``), or all (``all``)."""
    grids = {int(p.stem.split("_")[1]) for p in (folder / "grid_files").glob("grid_*.npy")}
    paths = {int(p.stem.split("_")[1]) for p in (folder / "path_files").glob("path_*.npy")}
    present = grids & paths
    return sorted(present) if barn_set == "all" else [i for i in BARN_TEST_SET if i in present]


def barn_quality(cfg: ReproConfig) -> dict[str, Any]:
    """The BARN protocol: every policy on the worlds of ``cfg.barn_set``, ``cfg.barn_runs``
    seeded runs per world (the challenge: 10; run j uses seed ``cfg.seed + j``, which draws
    the planners' seeds), with the challenge's figures: success, collision and timeout
    rates and the BARN score, averaged over worlds x runs.

    Robot ``qbot2e`` (v_max 0.7 m/s), start (-2.25, 3.0) heading +y, goal
    (-2.25, 13.0) within 1 m, 100 s limit, a contact ends the episode (a failure). The score
    uses t_opt = reference path length / the robot's maximum speed; the score with
    the challenge's 2 m/s is reported beside it. The worlds come from ``cfg.barn_dir``, any
    folder laid out as the BARN release.
    """
    folder = cfg.barn_dir
    if not ((folder / "grid_files").is_dir() and (folder / "path_files").is_dir()):
        where = "--barn DIR" if cfg.barn is not None else "--shared DIR or --barn DIR"
        return {"skipped": f"BARN data not found at {folder} (pass {where})"}
    ids = barn_world_ids(folder, cfg.barn_set)
    if not ids:
        return {"skipped": f"no BARN world of the {cfg.barn_set} set in {folder}"}
    runs = cfg.barn_runs if cfg.barn_runs is not None else (1 if cfg.quick else 10)
    if cfg.quick:
        ids, policies = ids[:2], ("dwa", "iacodwa", "iacodwa-plus")
    else:
        policies = ("dwa", "idwa", "acodwa", "iacodwa", "iacodwa-plus", "astar-dwa", "theta-dwa")
        # The shipped learned baselines (planners/learned.py), where their models exist.
        policies += tuple(a for a in ("ppo", "sac") if (DEFAULT_MODEL_DIR / a).is_dir())
    rows_of = {name: (name, {}) for name in policies}
    if not cfg.quick:
        rows_of.update(BARN_VARIANTS)
    robot = get_preset("qbot2e")
    worlds = {i: barn_world(folder, i) for i in ids}
    dt = robot.dt
    specs = []
    for name, overrides in rows_of.values():
        for i in ids:
            env_kwargs = {
                "map": worlds[i][0],
                "start": BARN_START,
                "goal": BARN_GOAL,
                "robot": "qbot2e",
                "goal_tolerance": BARN_GOAL_RADIUS,
                "max_steps": int(round(BARN_TIME_LIMIT / dt)),
            }
            for j in range(runs):
                specs.append(
                    EpisodeSpec(name, cfg.seed + j, env_kwargs, overrides, record_trajectory=True)
                )
    episodes = cfg.play(specs)
    k = 0
    per_world = []
    for name in rows_of:
        for i in ids:
            ref_len = path_length(worlds[i][1])
            t_opt = ref_len / robot.v_max
            t_opt2 = ref_len / BARN_CHALLENGE_SPEED
            for _ in range(runs):
                e = episodes[k]
                k += 1
                e["policy"] = name  # the row's label
                e["world"] = i
                e["score"] = barn_score(e["success"], e["time_s"], t_opt)
                e["score_2mps"] = barn_score(e["success"], e["time_s"], t_opt2)
                per_world.append(
                    [
                        name,
                        i,
                        e["seed"],
                        e["success"],
                        e["collision"],
                        e["reason"],
                        e["time_s"],
                        e["path_length"],
                        ref_len,
                        e["score"],
                        e["score_2mps"],
                    ]
                )
    rows, tables = barn_tables(cfg, ids, runs, rows_of, episodes, per_world, robot)
    figures = [barn_figure(cfg.out, worlds, episodes, ids[:3], policies, BARN_START, BARN_GOAL)]
    return {
        "worlds": ids,
        "runs_per_world": runs,
        "barn_set": cfg.barn_set,
        "robot": "qbot2e",
        "speed_for_score": robot.v_max,
        "rows": rows,
        "tables": tables,
        "figures": figures,
    }


def barn_tables(
    cfg: ReproConfig,
    ids: list[int],
    runs: int,
    rows_of: dict[str, tuple[str, dict[str, Any]]],
    episodes: list[dict[str, Any]],
    per_world: list[list[Any]],
    robot: Any,
) -> tuple[dict[str, Any], dict[str, str]]:
    """Per row: success, collisions, timeouts, scores; write ``tables/barn.{md,csv}`` and
    ``barn_worlds.csv``. Returns the rows and the Markdown texts by block name."""
    rows = {}
    md_rows, csv_rows = [], []
    for name in rows_of:
        eps = [e for e in episodes if e["policy"] == name]
        ok = [e for e in eps if e["success"]]
        collisions = sum(bool(e["collision"]) for e in eps)
        timeouts = sum(e["reason"] == "timeout" for e in eps)
        row = {
            "worlds": len(ids),
            "runs_per_world": runs,
            "episodes": len(eps),
            "success_rate": len(ok) / len(eps),
            "collision_rate": collisions / len(eps),
            "timeout_rate": timeouts / len(eps),
            "collisions": collisions,
            "timeouts": timeouts,
            "score": float(np.mean([e["score"] for e in eps])),
            "score_2mps": float(np.mean([e["score_2mps"] for e in eps])),
            "time_s_mean": float(np.mean([e["time_s"] for e in ok])) if ok else None,
            "min_clearance_mean": (
                float(np.mean([e["min_clearance"] for e in ok])) if ok else None
            ),
        }
        rows[name] = row
        md_rows.append(
            [
                f"`{name}`",
                f"{len(ok)}/{len(eps)}",
                f"{100 * row['success_rate']:.0f} %",
                row["collisions"],
                row["timeouts"],
                f"{row['score']:.4f}",
                f"{row['score_2mps']:.4f}",
                fmt_cell(row["time_s_mean"], ".1f"),
                fmt_cell(row["min_clearance_mean"], ".3f"),
            ]
        )
        csv_rows.append(
            [
                name,
                len(ok),
                len(eps),
                row["success_rate"],
                row["collisions"],
                row["timeouts"],
                row["score"],
                row["score_2mps"],
                row["time_s_mean"],
                row["min_clearance_mean"],
                row["collision_rate"],
                row["timeout_rate"],
                runs,
            ]
        )
    which = "the challenge's test set" if cfg.barn_set == "test" else "every world"
    caption = (
        f"BARN: {len(ids)} worlds ({which}, ids {ids[0]}-{ids[-1]}) x {runs} seeded run(s)"
        f" (seeds {cfg.seed}..{cfg.seed + runs - 1}), {robot_text(robot)} in"
        " IndoorAGV-v0 on the 0.15 m grid, start (-2.25, 3.0) heading +y, goal (-2.25, 13.0)"
        " within 1 m, 100 s limit, a contact ends the episode. Score = mean over worlds x runs of"
        " success x t_opt / clip(t, 2 t_opt, 8 t_opt) (at most 0.5), t_opt = reference path"
        f" length (start -> path_N -> goal) / {robot.v_max:g} m/s (the robot's maximum"
        ' speed); "score at 2 m/s" uses the challenge\'s 2 m/s instead. Policies see'
        " the map (obstacles from its distance field); `ppo`/`sac` are the shipped learned"
        " models (planners/models/), which see only their observation."
    )
    if not cfg.quick:
        caption += (
            ' Row "acodwa, switch_needs_sight": the [35] stand-in with'
            " `switch_needs_sight=True` (FusionConfig: a key node is kept, and aimed at, until"
            ' the body fits along the line to the next one); row "iacodwa-plus,'
            ' route_piece=0.3": ours with the route cut into pieces of 0.3 m before the'
            ' clearance band (FusionConfig.route_piece); rows "iacodwa-plus, X=False": ours'
            f" with the FusionConfig field X off, i.e. without its refinement ({BARN_OFF_ROWS};"
            " planners.fusion.REFINEMENTS)."
        )
    tables = {
        "barn": write_table(
            cfg,
            "barn",
            caption,
            [
                "policy",
                "reached",
                "success rate",
                "collisions",
                "timeouts",
                f"score ({robot.v_max:g} m/s)",
                "score at 2 m/s",
                "time s mean (successes)",
                "min clearance m mean",
            ],
            md_rows,
            [
                "policy",
                "successes",
                "episodes",
                "success_rate",
                "collisions",
                "timeouts",
                "score",
                "score_2mps",
                "time_mean_s",
                "min_clearance_mean_m",
                "collision_rate",
                "timeout_rate",
                "runs_per_world",
            ],
            csv_rows,
        )
    }
    write_csv(
        cfg.out / "tables" / "barn_worlds.csv",
        [
            "policy",
            "world",
            "seed",
            "success",
            "collision",
            "reason",
            "time_s",
            "path_length_m",
            "reference_length_m",
            "score",
            "score_2mps",
        ],
        per_world,
    )
    return rows, tables
