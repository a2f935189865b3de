"""BARN as its own ROS map files give it (``iacodwa_gym.maps.io.barn_ros_world``): the 50 test
worlds from ``map_files/yaml_N.yaml`` + pgm, the goal just past the obstacle field, and the
env's defaults for everything else (goal tolerance, time budget), so a world counts as reached
only if the robot gets through it as fast as the env asks of any map."""

from __future__ import annotations

from typing import Any

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.reproduce.config import ReproConfig, robot_text, write_table
from iacodwa_bench.reproduce.quality import (
    BARN_OFF_ROWS,
    BARN_TEST_SET,
    BARN_VARIANTS,
    barn_score,
)
from iacodwa_bench.summary import fmt_cell, write_csv
from iacodwa_gym.config import EnvConfig
from iacodwa_gym.maps.io import BARN_ROS_GOAL, BARN_START, barn_ros_world
from iacodwa_gym.metrics import path_length
from iacodwa_gym.robot import get_preset

#: The policies of this block: the article's DWA and IACO-DWA, our refinement, our baselines.
BARN_ROS_POLICIES = ("dwa", "iacodwa", "iacodwa-plus", "astar-dwa", "theta-dwa")
#: Extra rows: the BARN table's variants of our fusion (a preset with FusionConfig overrides,
#: under "preset, setting" labels).
BARN_ROS_VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    label: row for label, row in BARN_VARIANTS.items() if row[0] == "iacodwa-plus"
}


def barn_ros_quality(cfg: ReproConfig) -> dict[str, Any]:
    """Every policy of ``BARN_ROS_POLICIES`` on the BARN test set loaded from the ROS files."""
    folder = cfg.shared_dir / "benchmarks" / "barn"
    if not (folder / "map_files").is_dir():
        return {"skipped": f"BARN data not found at {folder} (pass --shared DIR)"}
    present = {int(p.stem.split("_")[1]) for p in (folder / "map_files").glob("yaml_*.yaml")}
    ids = [i for i in BARN_TEST_SET if i in present]
    rows_of = {name: (name, {}) for name in BARN_ROS_POLICIES} | BARN_ROS_VARIANTS
    if cfg.quick:
        ids = ids[:2]
        rows_of = {name: (name, {}) for name in ("iacodwa", "iacodwa-plus")}
    robot = get_preset("qbot2e")
    worlds = {i: barn_ros_world(folder, i) for i in ids}
    specs = [
        EpisodeSpec(
            policy,
            cfg.seed,
            {"map": worlds[i][0], "start": BARN_START, "goal": BARN_ROS_GOAL, "robot": "qbot2e"},
            overrides,
        )
        for policy, overrides in rows_of.values()
        for i in ids
    ]
    episodes = cfg.play(specs)
    per_world, md_rows, csv_rows, rows = [], [], [], {}
    for k, name in enumerate(rows_of):
        eps = episodes[k * len(ids) : (k + 1) * len(ids)]
        scores = []
        for i, e in zip(ids, eps):
            t_opt = path_length(worlds[i][1]) / robot.v_max
            scores.append(barn_score(e["success"], e["time_s"], t_opt))
            per_world.append([name, i, e["success"], e["collision"], e["reason"], e["time_s"]])
        ok = [e for e in eps if e["success"]]
        missed = [i for i, e in zip(ids, eps) if not e["success"]]
        row = {
            "reached": len(ok),
            "worlds": len(eps),
            "collisions": sum(bool(e["collision"]) for e in eps),
            "timeouts": sum(e["reason"] == "timeout" for e in eps),
            "score": sum(scores) / len(scores),
            "time_s_mean": sum(e["time_s"] for e in ok) / len(ok) if ok else None,
            "missed": missed,
        }
        rows[name] = row
        md_rows.append(
            [
                f"`{name}`",
                f"{len(ok)}/{len(eps)}",
                row["collisions"],
                row["timeouts"],
                f"{row['score']:.4f}",
                fmt_cell(row["time_s_mean"], ".1f"),
                ", ".join(map(str, missed)) or "-",
            ]
        )
        csv_rows.append([name, len(ok), len(eps), row["collisions"], row["timeouts"],
                         row["score"], row["time_s_mean"], " ".join(map(str, missed))])  # fmt: skip
    defaults = EnvConfig()
    caption = (
        f"BARN from its own ROS files: {len(ids)} worlds (ids {ids[0]}-{ids[-1]}) loaded from"
        " `map_files/yaml_N.yaml` + pgm (`iacodwa_gym.maps.io.barn_ros_world`),"
        f" {robot_text(robot)}, start (-2.25, 3.0) heading +y, goal {BARN_ROS_GOAL} (just past"
        f" the obstacle field), the env's defaults: goal within {defaults.goal_tolerance:g} m,"
        " the default time budget (docs/ENV.md), a contact ends the episode. Score as in the"
        f" table above (t_opt at {robot.v_max:g} m/s). Seed {cfg.seed}."
    )
    if not cfg.quick:
        caption += (
            ' Row "iacodwa-plus, route_piece=0.3": ours with the route cut into pieces of'
            " 0.3 m before the clearance band (FusionConfig.route_piece; docs/DWA.md). Rows"
            f' "iacodwa-plus, X=False": ours with the FusionConfig field X off, i.e. without its'
            f" refinement ({BARN_OFF_ROWS}; planners.fusion.REFINEMENTS, docs/DWA.md)."
        )
    tables = {
        "barn_ros": write_table(
            cfg,
            "barn_ros",
            caption,
            [
                "policy",
                "reached",
                "collisions",
                "timeouts",
                "score",
                "time s mean (successes)",
                "worlds missed",
            ],  # fmt: skip
            md_rows,
            [
                "policy",
                "successes",
                "worlds",
                "collisions",
                "timeouts",
                "score",
                "time_mean_s",
                "missed",
            ],  # fmt: skip
            csv_rows,
        )
    }
    write_csv(
        cfg.out / "tables" / "barn_ros_worlds.csv",
        ["policy", "world", "success", "collision", "reason", "time_s"],
        per_world,
    )
    return {"worlds": ids, "robot": "qbot2e", "rows": rows, "tables": tables}
