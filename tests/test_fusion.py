"""The fusion policies (global planner + DWA) in IndoorAGV-v0."""

import numpy as np
import pytest

import iacodwa_gym  # noqa: F401
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.robot import get_preset
from planners.evaluation import EpisodeSpec, run_episode
from planners.fusion import FusionConfig, make_fusion_policy, polyline_corners
from planners.policies import make_policy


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


def test_polyline_corners_keeps_only_direction_changes():
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [3, 3]], float)
    assert np.array_equal(polyline_corners(path), [[0, 0], [2, 0], [2, 2], [3, 3]])
    assert np.array_equal(polyline_corners(path[:2]), path[:2])


def test_unknown_preset_and_option_are_named():
    with pytest.raises(ValueError, match="unknown fusion preset 'x'"):
        make_fusion_policy("x")
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['bogus'\]"):
        make_fusion_policy("iacodwa", bogus=1)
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
        "astar-dwa", seed=0, switch_radius=0.5, advance="radius", route_clearance=0.0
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


def test_replans_from_the_current_pose_when_stuck():
    grid = open_room(12, wall=(slice(0, 9), 6))
    policy = make_policy("iacodwa", seed=1, stuck_time=1.0)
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


@pytest.mark.parametrize("name", ["iacodwa", "astar-dwa", "theta-dwa", "acodwa"])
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
    a = run_episode(EpisodeSpec("iacodwa", 5, env_kwargs, record_trajectory=True))
    b = run_episode(EpisodeSpec("iacodwa", 5, env_kwargs, record_trajectory=True))
    assert a["trajectory"] == b["trajectory"]
    assert a["global_path"] == b["global_path"]


def test_scan_based_tracking_reaches_the_goal():
    env_kwargs = {"map": open_room(12, wall=(slice(0, 8), 6)), "start": (2.5, 9.5, 0.0),
                  "goal": (10.5, 9.5), "n_beams": 90}
    ep = run_episode(EpisodeSpec("astar-dwa", 0, env_kwargs, {"obstacles": "scan"}))
    assert ep["reason"] == "goal" and not ep["collision"]
