"""The fusion policies (global planner + DWA) in IndoorAGV-v0."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import iacodwa_gym  # noqa: F401
from iacodwa_bench.evaluation import EpisodeSpec, run_episode
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.maps.io import BARN_ROS_GOAL, BARN_START, barn_ros_world
from iacodwa_gym.robot import get_preset
from planners.fusion import (
    ARTICLE_IACODWA,
    PRESETS,
    REFINEMENTS,
    FusionConfig,
    make_fusion_policy,
    refined,
    unrefined,
)
from planners.policies import make_policy
from planners.registry import make_planner
from planners.route import segment_clearance


def open_room(n=12, wall=None):
    cells = np.zeros((n, n), dtype=bool)
    if wall is not None:
        cells[wall] = True
    return OccupancyGrid(cells, 1.0)


def planner_info(grid, start, goal, pose=None, velocity=(0.0, 0.0)):
    robot = get_preset("qbot2e")
    pose = (*start, 0.0) if pose is None else pose
    return {
        "grid": grid,
        "robot": robot,
        "start": start,
        "goal": goal,
        "dt": 0.1,
        "pose": pose,
        "velocity": velocity,
    }


def test_unknown_preset_and_option_are_named():
    with pytest.raises(ValueError, match="unknown fusion preset 'x'"):
        make_fusion_policy("x")
    with pytest.raises(ValueError, match=r"unknown option 'bogus'.*valid: .*switch_radius"):
        make_fusion_policy("iacodwa-plus", bogus=1)
    with pytest.raises(ValueError, match="switch_radius"):
        FusionConfig(switch_radius=-1.0)
    with pytest.raises(ValueError, match="obstacles"):
        FusionConfig(obstacles="sonar")


def test_global_path_and_key_nodes_avoid_the_wall():
    grid = open_room(12, wall=(slice(0, 9), 6))  # a wall x in [6, 7] from the top down to y = 3
    policy = make_policy("astar-dwa", seed=0)
    info = planner_info(grid, (1.5, 10.5), (10.5, 10.5))
    policy.reset(None, info)
    assert len(policy.key_nodes) >= 3
    assert np.allclose(policy.key_nodes[0], (1.5, 10.5)) and np.allclose(
        policy.key_nodes[-1], (10.5, 10.5)
    )
    # The route goes below the wall's end at y = 3.
    assert policy.key_nodes[:, 1].min() < 3.0
    for a, b in zip(policy.key_nodes[:-1], policy.key_nodes[1:]):
        assert grid.line_of_sight(a, b)


def test_sub_goal_switches_within_the_switch_radius():
    grid = open_room(12, wall=(slice(0, 9), 6))
    policy = make_policy(
        "astar-dwa",
        seed=0,
        switch_radius=0.5,
        advance="radius",
        route_clearance=0.0,
        switch_needs_sight=False,
    )
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    assert policy.index == 0
    first = policy.route[1]
    policy.observe({"pose": (first[0] + 0.3, first[1], 0.0), "velocity": (0.3, 0.0)})
    policy.act(None)
    assert policy.index == 1
    policy.observe({"pose": (first[0] + 0.9, first[1] + 0.9, 0.0), "velocity": (0.3, 0.0)})
    policy.act(None)
    assert policy.index == 1  # 1.27 m away: no further switch


def test_switch_needs_sight_keeps_a_key_node_whose_next_one_is_behind_the_wall():
    grid = open_room(12, wall=(slice(0, 9), 6))  # the wall ends at y = 3, x 6-7
    info = planner_info(grid, (1.5, 10.5), (10.5, 10.5))
    policies = {}
    for needs_sight in (False, True):
        policies[needs_sight] = make_policy(
            "astar-dwa",
            seed=0,
            route_clearance=0.0,
            advance="radius",
            switch_needs_sight=needs_sight,
        )
        policies[needs_sight].reset(None, info)
    first, second = policies[True].route[1], policies[True].route[2]
    assert np.allclose(first, (5.5, 2.5)) and np.allclose(second, (8.5, 3.5))

    def index_at(policy, xy):
        policy.index = 0
        policy.observe({"pose": (*xy, 0.0), "velocity": (0.3, 0.0)})
        policy.act(None)
        return policy.index

    hidden = (5.5, 2.95)  # 0.45 m from the key node; the line to the next one cuts the wall
    assert not grid.line_of_sight(hidden, second)
    assert index_at(policies[False], hidden) == 1
    assert index_at(policies[True], hidden) == 0
    assert index_at(policies[True], (5.55, 2.05)) == 1  # 0.45 m, and the body fits the line
    assert index_at(policies[True], (5.5, 2.62)) == 1  # within the robot's radius of it
    with pytest.raises(ValueError, match="switch_needs_sight"):
        FusionConfig(switch_needs_sight="yes")


def test_switch_needs_sight_aims_the_dwa_only_as_far_as_the_body_sees():
    grid = open_room(12, wall=(slice(0, 9), 6))  # the wall ends at y = 3, x 6-7
    aims = {}
    for needs_sight in (False, True):
        policy = make_policy(
            "astar-dwa",
            seed=0,
            route_clearance=0.0,
            advance="radius",
            switch_needs_sight=needs_sight,
        )
        policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
        first, second = policy.route[1], policy.route[2]
        step = policy.dwa.step
        seen = []

        def record(pose, velocity, goal, _step=step, _seen=seen, **kwargs):
            _seen.append((goal, kwargs["next_goal"]))
            return _step(pose, velocity, goal, **kwargs)

        policy.dwa.step = record
        policy.observe({"pose": (5.5, 2.95, 0.0), "velocity": (0.3, 0.0)})  # next one hidden
        policy.act(None)
        aims[needs_sight] = seen[-1]
    assert np.allclose(aims[False][0], second)  # switched past the key node at once
    goal, aim = aims[True]
    assert np.allclose(goal, first)
    # The DWA aims past it on the leg first -> second, short of it, in the body's sight.
    t = float((aim - first) @ (second - first) / ((second - first) @ (second - first)))
    assert 0.0 < t < 1.0 and np.allclose(first + t * (second - first), aim)
    assert segment_clearance(grid, (5.5, 2.95), aim)[0] >= 0.177
    assert segment_clearance(grid, (5.5, 2.95), second)[0] < 0.177


def test_inside_the_margin_the_sub_goal_lies_up_the_distance_field():
    grid = open_room(12, wall=(slice(0, 9), 6))  # x 6-7, y 3-12
    policy = make_fusion_policy("iacodwa-plus", 0, margin_search=False)  # the back-off alone
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    goals = []
    step = policy.dwa.step

    def record(pose, velocity, goal, **kwargs):
        goals.append(goal)
        return step(pose, velocity, goal, **kwargs)

    policy.dwa.step = record
    r = policy.dwa.config.robot_radius  # body + margin
    pose = (6.0 - r + 0.002, 7.0, 0.0)  # facing the wall, 2 mm inside the margin
    policy.observe({"pose": pose, "velocity": (0.0, 0.0)})
    policy.act(None)
    away = goals[-1] - np.array(pose[:2])
    assert np.hypot(*away) == pytest.approx(0.2, abs=1e-6)
    assert away[0] < -0.19  # straight back from the wall, not towards the route
    far = (3.0, 7.0, 0.0)  # clear of everything: the route's sub-goal
    policy.observe({"pose": far, "velocity": (0.0, 0.0)})
    policy.act(None)
    assert any(np.allclose(goals[-1], k) for k in policy.route)


def test_margin_escape_drives_through_a_passage_narrower_than_the_margin():
    # A 0.40 m gap in a 0.2 m wall: the body (0.354 m) fits, body + margin (0.414 m) does not.
    cells = np.zeros((75, 75), dtype=bool)
    cells[35:40, :] = True  # y in [1.4, 1.6]
    cells[35:40, 30:40] = False  # x in [1.2, 1.6]
    grid = OccupancyGrid(cells, 0.04)
    task = {"map": grid, "start": (1.4, 1.5, np.pi / 2), "goal": (1.4, 2.6), "robot": "qbot2e"}
    ends = {}
    for escape in (False, True):
        spec = EpisodeSpec(
            "iacodwa-plus", 0, task, {"margin_escape": escape, "margin_search": False}
        )
        ends[escape] = run_episode(spec)
    # Without it the robot, inside its margin on the gap's ridge, stays put to the end.
    assert ends[False]["reason"] == "timeout"
    assert ends[True]["success"] and not ends[True]["collision"]
    with pytest.raises(ValueError, match="margin_escape"):
        FusionConfig(margin_escape=1)


BARN = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "barn"


@pytest.mark.skipif(not (BARN / "map_files").is_dir(), reason="shared/ not beside the repo")
def test_margin_search_gets_through_the_barn_gaps_the_back_off_dithers_in():
    # BARN worlds 132 and 144 from their ROS files: gaps of three 0.15 m cells, under 5 cm a
    # side for the body. Backing off inside the margin swings the robot from one side's
    # margin to the other's until the time budget runs out; the search gets through.
    for world in (132, 144):
        grid, _ = barn_ros_world(BARN, world)
        task = {"map": grid, "start": BARN_START, "goal": BARN_ROS_GOAL, "robot": "qbot2e"}
        ends = {
            on: run_episode(EpisodeSpec("iacodwa-plus", 0, task, {"margin_search": on}))
            for on in (False, True)
        }
        assert ends[False]["reason"] == "timeout", world
        assert ends[True]["success"] and not ends[True]["collision"], world


def test_margin_search_needs_a_sequence_that_gets_on():
    grid = open_room(12, wall=(slice(0, 9), 6))  # x 6-7, y 3-12
    policy = make_policy("iacodwa-plus", seed=0)
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    r = policy.dwa.config.robot_radius
    pose = np.array([6.0 - r + 0.002, 7.0, 0.0])  # facing the wall, 2 mm inside the margin
    # A sub-goal straight through the wall: no sequence gains on it, so no command (the
    # back-off then), where waiting would be "clear over the horizon".
    assert policy._margin_search(pose, np.zeros(2), np.array([7.5, 7.0])) is None
    # A sub-goal behind the robot: turning round and driving off gains on it.
    v, omega = policy._margin_search(pose, np.zeros(2), np.array([3.0, 7.0]))
    assert abs(omega) > 0.0 and v >= 0.0
    with pytest.raises(ValueError, match="margin_search"):
        FusionConfig(margin_search="yes")


def test_dwa_step_checks_its_radius_override():
    policy = make_policy("iacodwa-plus", seed=0)
    policy.reset(None, planner_info(open_room(), (1.5, 1.5), (10.5, 10.5)))
    with pytest.raises(ValueError, match="robot_radius"):
        policy.dwa.step((1.5, 1.5, 0.0), (0.0, 0.0), (3.0, 1.5), robot_radius=-0.1)


def test_replans_from_the_current_pose_when_stuck():
    grid = open_room(12, wall=(slice(0, 9), 6))
    policy = make_policy("iacodwa-plus", seed=1, stuck_time=1.0)
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    assert policy.replans == 0
    stuck_pose = (2.0, 9.0, 0.0)
    for _ in range(30):  # 3 s without moving
        policy.observe({"pose": stuck_pose, "velocity": (0.0, 0.0)})
        policy.act(None)
    assert policy.replans >= 1
    assert np.allclose(policy.route[0], stuck_pose[:2])
    assert np.allclose(policy.route[-1], (10.5, 10.5))


def test_pure_dwa_never_replans():
    grid = open_room(12, wall=(slice(0, 9), 6))
    policy = make_policy("dwa", seed=0, stuck_time=0.5)
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    for _ in range(20):
        policy.observe({"pose": (2.0, 9.0, 0.0), "velocity": (0.0, 0.0)})
        action = policy.act(None)
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0 + 1e-6)
    assert policy.replans == 0
    assert len(policy.global_path) == 0


# Not acodwa: the [35] stand-in (traditional DWA with [35]'s weights, tau 0.05) stalls short of
# its sub-goals (docs/DWA.md, "The article's method").
@pytest.mark.parametrize("name", ["iacodwa", "iacodwa-plus", "astar-dwa", "theta-dwa"])
def test_fusion_policies_reach_the_goal_around_a_wall(name):
    env_kwargs = {
        "map": open_room(12, wall=(slice(0, 8), 6)),
        "start": (2.5, 9.5, 0.0),
        "goal": (10.5, 9.5),
    }
    ep = run_episode(EpisodeSpec(name, 0, env_kwargs, record_trajectory=True))
    assert ep["reason"] == "goal", ep["reason"]
    assert not ep["collision"]
    assert ep["min_clearance"] > 0.0
    traj = np.asarray(ep["trajectory"])
    assert np.hypot(*(traj[-1, :2] - (10.5, 9.5))) < 0.25


def test_episodes_are_deterministic_under_a_seed():
    env_kwargs = {"map": "rectangles", "map_size": 14}
    a = run_episode(EpisodeSpec("iacodwa-plus", 5, env_kwargs, record_trajectory=True))
    b = run_episode(EpisodeSpec("iacodwa-plus", 5, env_kwargs, record_trajectory=True))
    assert a["trajectory"] == b["trajectory"]
    assert a["global_path"] == b["global_path"]


def test_scan_based_tracking_reaches_the_goal():
    env_kwargs = {
        "map": open_room(12, wall=(slice(0, 8), 6)),
        "start": (2.5, 9.5, 0.0),
        "goal": (10.5, 9.5),
        "n_beams": 90,
    }
    ep = run_episode(EpisodeSpec("astar-dwa", 0, env_kwargs, {"obstacles": "scan"}))
    assert ep["reason"] == "goal" and not ep["collision"]


# --------------------------------------------------------------------------- tracking choices
def test_new_options_are_validated():
    with pytest.raises(ValueError, match="horizon"):
        FusionConfig(horizon="sometimes")
    with pytest.raises(ValueError, match="advance"):
        FusionConfig(advance="teleport")
    with pytest.raises(ValueError, match="safety_reference"):
        FusionConfig(safety_reference="wheel")
    with pytest.raises(ValueError, match="corner_turn_rate"):
        FusionConfig(corner_turn_rate=1.5)
    with pytest.raises(ValueError, match="route_clearance"):
        FusionConfig(route_clearance=-0.1)


def test_planner_dwa_params_and_types_are_checked_at_construction():
    with pytest.raises(ValueError, match="FusionConfig.planner: .*unknown planner 'nope'"):
        FusionConfig(planner="nope")
    with pytest.raises(ValueError, match=r"FusionConfig.planner: .*unknown parameter 'Rr'"):
        make_fusion_policy("iacodwa-plus", planner_params={"Rr": 0.5})
    with pytest.raises(
        ValueError, match=r"dwa_params: unknown DWAConfig field 'v_maxx'.*valid: .*v_max"
    ):
        FusionConfig(dwa_params={"v_maxx": 1.0})
    with pytest.raises(ValueError, match="improved_dwa"):
        FusionConfig(dwa_params={"improved": True})
    with pytest.raises(ValueError, match="turn_rate_cap"):
        FusionConfig(turn_rate_cap=-1.0)
    with pytest.raises(ValueError, match="improved_dwa must be True or False"):
        FusionConfig(improved_dwa="yes")
    with pytest.raises(ValueError, match="switch_radius must be a number"):
        FusionConfig(switch_radius=True)
    with pytest.raises(ValueError, match="stuck_steps"):
        FusionConfig(stuck_steps=2.5)
    assert FusionConfig(planner=None, planner_params={"anything": 1}).planner is None


def test_iacodwa_is_the_article_and_iacodwa_plus_adds_exactly_the_named_refinements():
    article = PRESETS["iacodwa"]
    assert article == ARTICLE_IACODWA
    assert article.planner == "iaco" and article.planner_params == {"R": 0.5}
    assert article.improved_dwa and article.route == "key_nodes" and article.advance == "radius"
    # The one reading added for safety (docs/DWA.md): a 3 cm margin on the body the DWA checks.
    assert article.body_margin == 0.03 and article.max_replans == 0
    assert article.dwa_params == {}  # Table 2's DWA
    plus = PRESETS["iacodwa-plus"]
    assert plus.planner == "iaco-fusion" and plus.planner_params == {"R": 0.5}
    changed = {
        f.name
        for f in dataclasses.fields(FusionConfig)
        if getattr(plus, f.name) != getattr(article, f.name)
    }
    named = {field for fields in REFINEMENTS.values() for field in fields}
    assert changed == named  # every difference is a named switch, and every switch differs
    assert refined(article) == plus
    assert unrefined(plus, REFINEMENTS) == article
    for name in REFINEMENTS:
        assert unrefined(refined(article, [name]), [name]) == article
    with pytest.raises(ValueError, match="unknown refinement 'taut'"):
        refined(article, ["taut"])
    # The [35] stand-in: traditional ACO + traditional DWA with [35]'s weights (Section 6.3.1).
    aco = PRESETS["acodwa"]
    assert aco.planner == "aco" and not aco.improved_dwa and aco.route == "corners"
    assert aco.dwa_params == {"sigma": 0.3, "tau": 0.05, "gamma": 0.2}
    assert aco.body_margin == 0.03 and aco.max_replans == 0


@pytest.mark.parametrize("map_name", ["aco_classic_20x20", "paper_env2_20x20"])
def test_the_articles_iacodwa_reaches_the_goal(map_name):
    ep = run_episode(EpisodeSpec("iacodwa", 0, {"map": map_name}))
    assert ep["reason"] == "goal", ep["reason"]
    assert ep["replans"] == 0


def test_speed_limit_is_lower_before_sharper_turns_and_rises_with_distance():
    grid = open_room(12)
    policy = make_policy("iacodwa-plus", seed=0)
    policy.reset(None, planner_info(grid, (1.5, 1.5), (10.5, 10.5)))
    pose = np.array([2.0, 2.0, 0.0])
    goal = np.array([4.0, 2.0])
    straight = policy._speed_limit(pose, goal, np.array([8.0, 2.0]))
    right_angle = policy._speed_limit(pose, goal, np.array([4.0, 6.0]))
    hairpin = policy._speed_limit(pose, goal, np.array([2.0, 2.5]))
    assert straight is None or straight > right_angle
    assert right_angle > hairpin > 0
    nearer = policy._speed_limit(np.array([3.5, 2.0, 0.0]), goal, np.array([4.0, 6.0]))
    assert nearer < right_angle
    # Facing away from the sub-goal: slow now, whatever comes next.
    away = policy._speed_limit(np.array([2.0, 2.0, np.pi]), goal, None)
    assert away is not None and away < 0.2


def test_evaluation_time_adapts_to_the_sub_goal():
    grid = open_room(12)
    info = planner_info(grid, (1.5, 1.5), (10.5, 10.5))
    here = np.array([2.0, 2.0, 0.0])
    far, near = np.array([10.0, 2.0]), np.array([2.7, 2.0])
    # Distance only: the time to reach the sub-goal at top speed, within [min, predict_time].
    dist = make_policy("iacodwa-plus", seed=0, turn_eval=False)
    dist.reset(None, info)
    v_max, t_max = dist.dwa.config.v_max, dist.dwa.config.predict_time
    assert dist._eval_time(far, here) == pytest.approx(t_max)
    assert dist._eval_time(near, here) == pytest.approx(0.7 / v_max)
    # With the turn: facing the sub-goal, scored early; facing away, up to the full period.
    turn = make_policy("iacodwa-plus", seed=0)
    turn.reset(None, info)
    assert turn._eval_time(far, here) == pytest.approx(turn.config.min_eval_time)
    behind = np.array([2.0, 2.0, np.pi])
    assert turn._eval_time(far, behind) == pytest.approx(t_max)
    assert turn._eval_time(far, here) < turn._eval_time(far, np.array([2.0, 2.0, 1.0]))
    fixed = make_policy("iacodwa-plus", seed=0, horizon="fixed")
    fixed.reset(None, info)
    assert fixed._eval_time(near, here) is None


def test_sight_switch_skips_a_key_node_once_the_next_is_in_clear_view():
    grid = open_room(12, wall=(slice(0, 9), 6))
    policy = make_policy("astar-dwa", seed=0, route_clearance=0.0)
    policy.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    first, second = policy.route[1], policy.route[2]
    assert policy.grid.line_of_sight(first, second)
    # 1 m before the first key node, with the second in clear sight: switch.
    d = (first - policy.route[0]) / np.hypot(*(first - policy.route[0]))
    pose = first - 1.0 * d
    if grid.line_of_sight(pose, second):
        policy.observe({"pose": (*pose, 0.0), "velocity": (0.3, 0.0)})
        policy.act(None)
        assert policy.index >= 1
    radius = make_policy("astar-dwa", seed=0, route_clearance=0.0, advance="radius")
    radius.reset(None, planner_info(grid, (1.5, 10.5), (10.5, 10.5)))
    radius.observe({"pose": (*(first - 1.0 * d), 0.0), "velocity": (0.3, 0.0)})
    radius.act(None)
    assert radius.index == 0


# --------------------------------------------------------------------------- episodes
SHIPPED = (
    "aco_classic_20x20",
    "paper_50x50",
    "paper_env2_20x20",
    "indoor_lab",
    "iqaco_map_base_20",
    "iqaco_map_base_30",
    "winsleo_improved_ant_20x20",
)


@pytest.mark.slow
@pytest.mark.parametrize("map_name", SHIPPED)
def test_iacodwa_reaches_the_goal_on_every_shipped_map(map_name):
    ep = run_episode(EpisodeSpec("iacodwa-plus", 0, {"map": map_name}))
    assert ep["reason"] == "goal", ep["reason"]
    assert not ep["collision"] and ep["min_clearance"] > 0.0


@pytest.mark.parametrize("family", ["caves", "rectangles", "rooms", "maze"])
@pytest.mark.parametrize("seed", [7, 8])
def test_iacodwa_reaches_the_goal_on_generated_maps(family, seed):
    ep = run_episode(EpisodeSpec("iacodwa-plus", seed, {"map": family, "map_size": 16}))
    assert ep["reason"] == "goal", ep["reason"]
    assert not ep["collision"]


@pytest.mark.slow
@pytest.mark.parametrize("map_name", ["aco_classic_20x20", "paper_50x50"])
def test_iacodwa_plus_turns_less_than_the_aco_path(map_name):
    ia = [run_episode(EpisodeSpec("iacodwa-plus", s, {"map": map_name})) for s in (0, 1)]
    assert all(e["reason"] == "goal" for e in ia)
    grid = load_map(map_name)
    aco = [make_planner("aco", seed=s).plan(grid, grid.meta.start, grid.meta.goal) for s in (0, 1)]
    assert np.mean([e["turns"] for e in ia]) < np.mean([r.turns for r in aco])


@pytest.mark.slow
def test_iacodwa_length_close_to_the_exact_shortest_path_on_paper_50x50():
    ep = run_episode(EpisodeSpec("iacodwa-plus", 0, {"map": "paper_50x50"}))
    grid_start, grid_goal = ep["start"], ep["goal"]
    from iacodwa_gym.maps import load_map

    exact = make_planner("visibility").plan(load_map("paper_50x50"), grid_start, grid_goal)
    assert ep["reason"] == "goal"
    assert ep["path_length"] <= 1.08 * exact.length


@pytest.mark.parametrize("name", ["astar-dwa", "iacodwa-plus"])
def test_final_approach_hits_a_goal_at_the_papers_tolerance(name):
    # Table 3's task with the paper's robot (20 deg/s) and 0.05 m tolerance: without the
    # final-approach speed limit the robot swept past this goal near the map's corner.
    env_kwargs = {
        "map": "aco_classic_20x20",
        "start": (1.5, 0.5),
        "goal": (18.5, 18.5),
        "robot": "paper",
        "goal_tolerance": 0.05,
    }
    for seed in (0, 3):
        ep = run_episode(EpisodeSpec(name, seed, env_kwargs))
        assert ep["reason"] == "goal", (seed, ep["reason"])


def test_turns_on_the_spot_at_the_start_until_facing_the_sub_goal():
    import gymnasium as gym

    grid = open_room(12)
    start, goal = (2.5, 6.5), (9.5, 6.5)
    g = np.array(goal)

    def fresh(**kwargs):
        pol = make_policy("iacodwa-plus", seed=0, **kwargs)
        pol.reset(None, planner_info(grid, start, goal))
        return pol

    away = np.array([*start, np.pi])  # facing straight back
    policy = fresh()
    assert policy._turns_on_the_spot(away, 0.0, g)  # at rest at the start: turn in place
    assert policy._turns_on_the_spot(np.array([*start, 0.5]), 0.0, g)  # 29 deg: still
    assert not policy._turns_on_the_spot(np.array([*start, 0.1]), 0.0, g)  # within 10 deg
    assert not policy._turns_on_the_spot(away, 0.0, g)  # only at the start of a plan
    assert not fresh()._turns_on_the_spot(away, 0.5, g)  # moving: it slows for the turn
    assert not fresh()._turns_on_the_spot(np.array([*start, 0.1]), 0.0, g)  # aligned already
    assert not fresh(align_tolerance=None)._turns_on_the_spot(away, 0.0, g)
    walled = open_room(12, wall=(slice(4, 8), 4))  # the sub-goal behind a wall: no turning
    pol = make_policy("iacodwa-plus", seed=0)
    pol.reset(None, planner_info(walled, start, goal))
    assert not pol._turns_on_the_spot(away, 0.0, g)
    with pytest.raises(ValueError, match="align_tolerance"):
        FusionConfig(align_tolerance=0.0)

    def drift_while_turning(**kwargs):
        """Metres the centre moves until the robot faces within 20 deg of the goal."""
        env = gym.make("IndoorAGV-v0", map=grid, start=start, goal=goal)
        for seed in range(20):  # a seed whose random heading faces away from the goal
            obs, info = env.reset(seed=seed)
            if abs(info["pose"][2]) > np.radians(120):
                break
        pol = make_policy("iacodwa-plus", seed=0, **kwargs)
        pol.reset(obs, info)
        while abs(info["pose"][2]) > np.radians(20):
            obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
            pol.observe(info)
            assert not (term or trunc)
        env.close()
        return float(np.hypot(*(np.asarray(info["pose"][:2]) - start)))

    assert drift_while_turning() < 0.02
    assert drift_while_turning(align_tolerance=None) > 0.05


def test_turning_on_the_spot_gives_up_when_the_heading_does_not_change():
    grid = open_room(12)
    start, goal = (2.5, 6.5), (9.5, 6.5)
    policy = make_policy("iacodwa-plus", seed=0, stuck_time=1.0)
    policy.reset(None, planner_info(grid, start, goal, pose=(*start, np.pi)))
    frozen = {"pose": (*start, np.pi), "velocity": (0.0, 0.0)}  # the robot does not turn
    aligning = []
    for _ in range(100):  # 10 s
        policy.observe(frozen)
        policy.act(None)
        aligning.append(policy._aligning)
    # Each plan turns in place for at most stuck_time without headway; the stall is seen
    # (a re-plan, which tries once more) and, once re-plans are used up, it drives on.
    assert aligning[0] and not aligning[-1]
    assert policy.replans == policy.config.max_replans
