"""Tests of planners/dwa.py: each equation on hand-made cases, the planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.robot import window_limits
from planners.dwa import (
    DWAConfig,
    DWAPlanner,
    DWAStatus,
    Terms,
    admissible,
    clearance_from_grid,
    clearance_from_scan,
    dynamic_window,
    evaluate,
    heading_term,
    improved_obstacle_term,
    key_node_term,
    motion,
    normalise,
    obstacle_term,
    rollout,
    sample_window,
    scan_to_world,
    velocity_term,
)

DEG = math.pi / 180.0


def open_grid(n: int = 20) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((n, n), dtype=bool))


def grid_with(blocks: list[tuple[int, int, int, int]], n: int = 20) -> OccupancyGrid:
    """Blocks (x0, x1, y0, y1) in metres on a 1 m grid of n x n cells."""
    cells = np.zeros((n, n), dtype=bool)
    for x0, x1, y0, y1 in blocks:
        cells[n - y1 : n - y0, x0:x1] = True
    return OccupancyGrid(cells)


def straight(p0: tuple[float, float], theta: float, length: float, k: int = 10) -> np.ndarray:
    """A (K+1, 3) straight trajectory."""
    s = np.linspace(0.0, length, k + 1)
    return np.stack(
        [p0[0] + s * math.cos(theta), p0[1] + s * math.sin(theta), np.full_like(s, theta)], -1
    )


# --------------------------------------------------------------------------- Eq. (18)
def test_motion_is_eq_18():
    p = motion((1.0, 2.0, 0.5), 0.8, 0.3, 0.1)
    assert p == pytest.approx([1.0 + 0.08 * math.cos(0.5), 2.0 + 0.08 * math.sin(0.5), 0.53])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, math.pi / 2]])
    out = motion(poses, np.array([1.0, 2.0]), 0.0, 0.5)
    assert out == pytest.approx(np.array([[0.5, 0.0, 0.0], [1.0, 2.0, math.pi / 2]]))


def test_rollout_equals_iterated_motion():
    pose = np.array([3.0, 4.0, 1.0])
    samples = np.array([[0.5, 0.2], [1.0, -0.3], [0.0, 0.3], [0.2, 0.0]])
    traj = rollout(pose, samples, 0.1, 30)
    assert traj.shape == (4, 31, 3)
    for i, (v, w) in enumerate(samples):
        p = pose.copy()
        assert traj[i, 0] == pytest.approx(p)
        for k in range(30):
            p = motion(p, v, w, 0.1)
            assert traj[i, k + 1] == pytest.approx(p, abs=1e-12)


# --------------------------------------------------------------------------- Eqs. (19)-(20)
def test_window_at_paper_resolutions_is_5_by_11():
    c = DWAConfig()
    w = dynamic_window((0.5, 0.0), c)
    assert w == pytest.approx((0.48, 0.52, -5 * DEG, 5 * DEG))
    s = sample_window(w, c)
    assert s.shape == (55, 2)
    assert np.unique(s[:, 0].round(9)).size == 5
    assert np.unique(s[:, 1].round(9)).size == 11


def test_window_clamps_to_vm():
    c = DWAConfig()
    assert dynamic_window((0.0, 0.0), c)[:2] == pytest.approx((0.0, 0.02))
    assert dynamic_window((1.0, 20 * DEG), c) == pytest.approx((0.98, 1.0, 15 * DEG, 20 * DEG))
    # Far outside Vm (e.g. pushed by a collision): collapse onto the limit.
    assert dynamic_window((3.0, -2.0), c) == pytest.approx((1.0, 1.0, -20 * DEG, -20 * DEG))


@settings(max_examples=60, deadline=None)
@given(
    v=st.floats(0.0, 1.5),
    w=st.floats(-1.0, 1.0),
    v_max=st.floats(0.2, 1.5),
    w_max=st.floats(0.1, 3.0),
    a_v=st.floats(0.05, 2.0),
    dec_v=st.floats(0.05, 2.0),
    a_w=st.floats(0.1, 5.0),
)
def test_window_respects_limits(v, w, v_max, w_max, a_v, dec_v, a_w):
    c = DWAConfig(
        v_max=v_max, omega_max=w_max, a_v=a_v, dec_v=dec_v, a_w=a_w, v_res=0.02, omega_res=0.02
    )
    s = sample_window(dynamic_window((v, w), c), c)
    assert s.shape[0] >= 1
    assert (s[:, 0] >= c.v_min - 1e-12).all() and (s[:, 0] <= v_max + 1e-12).all()
    assert (np.abs(s[:, 1]) <= w_max + 1e-12).all()
    if v <= v_max:  # reachable from inside Vm: the accelerations hold
        assert (s[:, 0] <= v + a_v * c.dt + 1e-9).all()
        assert (s[:, 0] >= v - dec_v * c.dt - 1e-9).all()
    if abs(w) <= w_max:
        assert (np.abs(s[:, 1] - w) <= a_w * c.dt + 1e-9).all()
    # spacing no coarser than the resolution
    for col, res in ((0, c.v_res), (1, c.omega_res)):
        u = np.unique(s[:, col])
        if u.size > 1:
            assert np.diff(u).max() <= res + 1e-9


def test_window_is_the_env_eq_20_with_the_config_limits():
    cfg = DWAConfig(v_max=0.7, omega_max=1.0, a_v=0.5, dec_v=0.8, a_w=2.0, dec_w=3.0, dt=0.1)
    for vel in ((0.0, 0.0), (0.3, -0.5), (0.7, 1.0), (2.0, -4.0)):
        expect = window_limits(*vel, 0.1, 0.0, 0.7, 1.0, 0.5, 0.8, 2.0, 3.0)
        assert dynamic_window(vel, cfg) == expect
    # By hand: v in [0.3 - 0.08, 0.3 + 0.05], omega in [-0.5 - 0.3, -0.5 + 0.2].
    assert dynamic_window((0.3, -0.5), cfg) == pytest.approx((0.22, 0.35, -0.8, -0.3))


# --------------------------------------------------------------------------- Eq. (21)
def test_colliding_rollout_is_inadmissible():
    grid = grid_with([(10, 11, 0, 20)])  # a wall at x in [10, 11]
    c = DWAConfig()
    pose = np.array([8.0, 10.0, 0.0])
    samples = np.array([[1.0, 0.0], [0.0, 0.3], [0.5, 0.0]])
    traj = rollout(pose, samples, c.dt, c.n_steps)
    clear = clearance_from_grid(grid, traj[:, :, :2])
    mask = admissible(samples, clear, c)
    # 1 m/s for 3 s reaches x = 11: contact. Turning in place is safe; 0.5 m/s stops at 9.5.
    assert mask.tolist() == [False, True, True]


def test_a_corner_cannot_slip_between_samples():
    # Two samples 0.2 m apart with 0.05 m clearance each: the step in between may cross.
    samples = np.array([[2.0, 0.0], [0.2, 0.0]])
    c = DWAConfig(v_max=2.0, a_v=2.0, predict_time=0.1)
    clear = np.array([[0.05, 0.05], [0.05, 0.05]])
    assert admissible(samples, clear, c).tolist() == [False, True]


def test_va_braking_condition():
    # With no obstacle the condition reads v <= 2 dec_v T: 0.4 m/s needs T >= 1 s at 0.2 m/s^2.
    c = DWAConfig(predict_time=0.5)
    clear = np.full((2, c.n_steps + 1), 5.0)
    assert admissible(np.array([[0.2, 0.0], [0.4, 0.0]]), clear, c).tolist() == [True, False]


# --------------------------------------------------------------------------- Eqs. (23)-(26)
def test_heading_best_when_facing_goal():
    goal = (10.0, 0.0)
    trajs = np.stack(
        [
            straight((0, 0), 0.0, 2.0),  # towards the goal
            straight((0, 0), math.pi / 2, 2.0),  # sideways
            straight((0, 0), math.pi, 2.0),  # away
        ]
    )
    h = heading_term(trajs, goal)
    assert h[0] == pytest.approx(math.pi)
    assert h[1] == pytest.approx(math.pi / 2, abs=0.25)
    assert h[2] == pytest.approx(0.0, abs=1e-9)
    assert h[0] > h[1] > h[2]
    # A rollout ending on the goal scores pi; theta is wrapped (no negative heading).
    on = straight((12.0, 0.0), 3 * math.pi, 2.0)  # ends on the goal, theta unwrapped
    assert heading_term(on[None], goal)[0] == pytest.approx(math.pi)
    spun = straight((0, 0), 2 * math.pi + 0.1, 1.0)
    assert heading_term(spun[None], goal)[0] == pytest.approx(math.pi - 0.1, abs=0.02)


def test_heading_window_argmax_turns_towards_goal():
    c = DWAConfig()
    pose = (0.0, 0.0, 0.0)
    s = sample_window(dynamic_window((0.5, 0.0), c), c)
    traj = rollout(pose, s, c.dt, c.n_steps)
    left = heading_term(traj, (3.0, 3.0))
    right = heading_term(traj, (3.0, -3.0))
    assert s[np.argmax(left), 1] == pytest.approx(5 * DEG)
    assert s[np.argmax(right), 1] == pytest.approx(-5 * DEG)


def test_velocity_term_is_linear_speed():
    s = np.array([[0.1, 0.3], [0.7, -0.2], [0.0, 0.0]])
    assert velocity_term(s).tolist() == [0.1, 0.7, 0.0]


def test_traditional_obstacle_term_sees_far_obstacles():
    d = np.array([0.2, 0.5, 1.0, 3.0, 6.0])
    assert obstacle_term(d).tolist() == d.tolist()


def test_improved_obstacle_term_eq_24():
    r = 0.35
    d = np.array([0.1, 0.35, 0.36, 0.5, 0.7, 0.71, 3.0, 6.0])
    out = improved_obstacle_term(d, r)
    assert out.tolist() == pytest.approx([0, 0, 0.36, 0.5, 0.7, 0.7, 0.7, 0.7])
    # Beyond 2R nothing changes: two far end points score the same.
    assert improved_obstacle_term(np.array([1.0]), r) == improved_obstacle_term(np.array([9.0]), r)


def test_key_node_term_rewards_progress():
    pose = (0.0, 0.0)
    kp = (5.0, 0.0)
    trajs = np.stack(
        [straight(pose, 0.0, 2.0), straight(pose, math.pi / 2, 2.0), straight(pose, math.pi, 1.0)]
    )
    sg = key_node_term(trajs, kp, n_key_nodes=3)
    assert sg[0] == pytest.approx(2.0)  # 5 -> 3 m to go
    assert sg[1] == pytest.approx(5.0 - math.hypot(5.0, 2.0))
    assert sg[2] == pytest.approx(-1.0)
    assert sg[0] > sg[1] > sg[2]
    # n < 3: dist(S, E) for every rollout -- no effect on the choice.
    flat = key_node_term(trajs, kp, n_key_nodes=2)
    assert flat == pytest.approx([5.0, 5.0, 5.0])


def test_key_node_term_along_the_route_past_a_key_node():
    # Key node at (2, 0), next at (2, 3). A rollout through the key node turning up wins
    # over one that stops short of it, and over one that overshoots straight on.
    kp, nxt = (2.0, 0.0), (2.0, 3.0)
    through = np.array([[0, 0, 0], [1, 0, 0], [2, 0, math.pi / 2], [2, 1, math.pi / 2]], float)
    short = straight((0.0, 0.0), 0.0, 1.0, k=3)
    past = straight((0.0, 0.0), 0.0, 3.0, k=3)
    trajs = np.stack([through, short, past])
    sg = key_node_term(trajs, kp, 4, next_key_node=nxt, pass_radius=0.5)
    assert sg.tolist() == pytest.approx([3.0, 1.0, 5.0 - math.hypot(1.0, 3.0)])
    h = heading_term(trajs, kp, next_goal=nxt, pass_radius=0.5)
    assert h[0] == pytest.approx(math.pi)  # through: facing the next key node


def test_normalise_is_sum_over_window():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    mask = np.array([True, True, True, False])
    n = normalise(x, mask)
    assert n.tolist() == pytest.approx([1 / 6, 2 / 6, 3 / 6, 0.0])
    assert normalise(np.zeros(3)).tolist() == [0.0, 0.0, 0.0]
    signed = normalise(np.array([-1.0, 0.5, 2.0]))
    assert np.argsort(signed).tolist() == [0, 1, 2]
    assert np.abs(signed).sum() == pytest.approx(1.0)
    inf = normalise(np.array([1.0, np.inf, 3.0]))
    assert inf.tolist() == pytest.approx([1 / 7, 3 / 7, 3 / 7])


def test_evaluate_weights_and_masks():
    t = Terms(
        np.array([1.0, 3.0]), np.array([0.5, 0.5]), np.array([2.0, 2.0]), np.array([1.0, -1.0])
    )
    mask = np.array([True, True])
    g = evaluate(t, mask, DWAConfig())
    assert g.tolist() == pytest.approx(
        [0.2 * 0.25 + 0.3 * 0.5 + 0.2 * 0.5, 0.2 * 0.75 + 0.3 * 0.5 + 0.2 * 0.5]
    )
    ig = evaluate(t, mask, DWAConfig.improved())
    assert (ig - g).tolist() == pytest.approx([0.2 * 0.5, -0.2 * 0.5])
    assert evaluate(t, np.array([True, False]), DWAConfig())[1] == -np.inf


# --------------------------------------------------------------------------- clearance
def test_scan_clearance_matches_map_on_a_wall():
    grid = grid_with([(12, 13, 0, 20)])  # wall face at x = 12
    wall = np.stack([np.full(801, 12.0), np.linspace(0.0, 20.0, 801)], -1)  # 2.5 cm spacing
    q = np.stack(np.meshgrid(np.linspace(8, 11.8, 12), np.linspace(6, 14, 9)), -1).reshape(-1, 2)
    m = clearance_from_grid(grid, q, 0.2)
    s = clearance_from_scan(wall, q, 0.2)
    assert np.abs(m - s).max() < 0.02
    assert clearance_from_scan(np.zeros((0, 2)), q).min() == np.inf


def test_scan_to_world():
    pts = scan_to_world(np.array([[1.0, 0.0], [0.0, 2.0]]), (1.0, 1.0, math.pi / 2))
    assert pts == pytest.approx(np.array([[1.0, 2.0], [-1.0, 1.0]]))


def test_scan_and_map_planners_agree_on_a_wall():
    grid = grid_with([(12, 13, 0, 20)])
    wall = np.stack([np.full(801, 12.0), np.linspace(0.0, 20.0, 801)], -1)
    for cfg in (DWAConfig.traditional(), DWAConfig.improved()):
        planner = DWAPlanner(cfg, grid)
        args = ((9.0, 9.0, 0.3), (0.6, 0.05), (11.0, 15.0))
        a = planner.step(*args)
        b = planner.step(*args, scan_points=wall)
        assert (a.admissible == b.admissible).all()
        assert np.abs(a.terms.obstacle - b.terms.obstacle).max() < 0.02
        assert a.v == pytest.approx(b.v, abs=0.011)
        assert a.omega == pytest.approx(b.omega, abs=1.1 * DEG)


# --------------------------------------------------------------------------- planner
def test_step_in_open_space_accelerates_towards_goal():
    planner = DWAPlanner(DWAConfig.improved(), open_grid())
    d = planner.step((5.0, 5.0, 0.0), (0.3, 0.0), (15.0, 5.0))
    assert d.ok and d.status is DWAStatus.OK
    assert d.admissible_count == d.samples.shape[0] == 55
    assert d.v == pytest.approx(0.32)
    assert d.omega == pytest.approx(0.0, abs=1e-12)
    assert d.trajectory_best.shape == (31, 3)
    assert d.trajectory_best[-1, 0] > 5.0
    assert d.scores[d.best_index] == d.scores.max()


def test_traditional_veers_from_far_wall_improved_does_not():
    # Driving parallel to a wall 1.5 m away, goal straight ahead. The traditional term prefers
    # the far side; beyond 2R the improved one ignores the wall.
    grid = grid_with([(0, 20, 0, 3)], n=20)  # wall top at y = 3
    pose, vel, goal = (2.0, 4.5, 0.0), (0.5, 0.0), (18.0, 4.5)
    trad = DWAPlanner(DWAConfig.traditional(), grid).step(pose, vel, goal)
    imp = DWAPlanner(DWAConfig.improved(), grid).step(pose, vel, goal)
    assert trad.omega > 0  # turns away from the wall (left, +y)
    assert imp.omega == pytest.approx(0.0, abs=1e-12)


def test_step_is_deterministic():
    grid = grid_with([(8, 10, 4, 9), (12, 13, 10, 14)])
    planner = DWAPlanner(DWAConfig.improved(), grid)
    args = ((4.0, 4.0, 0.7), (0.4, 0.1), (15.0, 12.0))
    route = [(1.0, 1.0), (4.0, 4.0), (15.0, 12.0), (17.0, 17.0)]
    a = planner.step(*args, next_goal=(17.0, 17.0), route=route)
    b = DWAPlanner(DWAConfig.improved(), grid).step(*args, next_goal=(17.0, 17.0), route=route)
    assert (a.v, a.omega, a.best_index) == (b.v, b.omega, b.best_index)
    assert np.array_equal(a.scores, b.scores)
    assert np.array_equal(a.trajectories, b.trajectories)


def test_no_admissible_velocity_is_flagged_not_raised():
    # 1 m/s, 1.2 m from a wall ahead: every rollout hits it. Brake along the current arc.
    grid = grid_with([(10, 11, 0, 20)])
    planner = DWAPlanner(DWAConfig(), grid)
    d = planner.step((8.8, 10.0, 0.0), (1.0, 0.1), (15.0, 14.0))
    assert d.status is DWAStatus.NO_ADMISSIBLE and not d.ok
    assert d.admissible_count == 0 and d.best_index == -1
    assert d.v == pytest.approx(0.98)  # hardest braking the window allows
    assert d.omega / d.v == pytest.approx(0.1 / 1.0)  # same curvature
    assert np.isneginf(d.scores).all()
    # Stopped and touching the wall (radius 0.3 m, 0.2 m away): turn in place to the goal.
    touching = DWAPlanner(DWAConfig(robot_radius=0.3), grid)
    d = touching.step((9.8, 10.0, 0.0), (0.0, 0.0), (5.0, 14.0))
    assert d.status is DWAStatus.NO_ADMISSIBLE
    assert (d.v, d.omega) == pytest.approx((0.0, 5 * DEG))


@pytest.mark.parametrize(
    ("call", "word"),
    [
        (lambda p: p.step((1.0, 2.0), (0, 0), (5, 5)), "pose"),
        (lambda p: p.step((1.0, 2.0, float("nan")), (0, 0), (5, 5)), "pose"),
        (lambda p: p.step((1, 2, 0), (0,), (5, 5)), "velocity"),
        (lambda p: p.step((1, 2, 0), (0, 0), (5, 5, 5)), "goal"),
        (lambda p: p.step((1, 2, 0), (0, 0), (5, 5), scan_points=np.ones((3, 3))), "scan"),
        (lambda p: p.step((1, 2, 0), (0, 0), (5, 5), route=[(1, 2, 3)]), "route"),
        (lambda p: p.step((1, 2, 0), (0, 0), (5, 5), next_goal="x"), "next_goal"),
    ],
)
def test_bad_step_input_is_named(call, word):
    with pytest.raises(ValueError, match=word):
        call(DWAPlanner(DWAConfig(), open_grid()))


def test_planner_needs_obstacles_and_right_types():
    with pytest.raises(ValueError, match="grid"):
        DWAPlanner(DWAConfig()).step((1, 1, 0), (0, 0), (5, 5))
    with pytest.raises(TypeError, match="config"):
        DWAPlanner({"v_max": 1.0})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="grid"):
        DWAPlanner(DWAConfig(), np.zeros((3, 3)))  # type: ignore[arg-type]
    # Scan-only use needs no grid.
    wall = np.stack([np.full(50, 12.0), np.linspace(0.0, 20.0, 50)], -1)
    assert DWAPlanner(DWAConfig()).step((5, 5, 0), (0.2, 0), (15, 5), scan_points=wall).ok


# --------------------------------------------------------------------------- fusion-layer knobs
def test_braking_admissibility_allows_a_far_contact_that_braking_avoids():
    # A wall at x = 11 and a robot at x = 8 heading for it: 1 m/s for 3 s hits it at ~2.8 m.
    grid = grid_with([(11, 12, 0, 20)])
    pose = np.array([8.0, 10.0, 0.0])
    samples = np.array([[1.0, 0.0], [0.3, 0.0], [0.0, 0.3]])
    whole = DWAConfig(a_v=0.2)
    braking = whole.replace(admissibility="braking")
    traj = rollout(pose, samples, whole.dt, whole.n_steps)
    clear = clearance_from_grid(grid, traj[:, :, :2], 0.177)
    assert admissible(samples, clear, whole).tolist() == [False, True, True]
    # Braking from 1 m/s at 0.2 m/s^2 needs 2.5 m < ~2.6 m of free arc: admissible.
    assert admissible(samples, clear, braking).tolist() == [True, True, True]
    # With a weaker brake it is not.
    weak = braking.replace(dec_v=0.1)
    assert admissible(samples, clear, weak).tolist() == [False, True, True]
    with pytest.raises(ValueError, match="admissibility"):
        DWAConfig(admissibility="maybe")


def test_braking_admissibility_counts_the_step_before_braking_starts():
    cfg = DWAConfig(a_v=0.3, admissibility="braking")  # dt 0.1 s
    samples = np.array([[0.41, 0.0], [0.35, 0.0]])
    # Free for 7 steps: 0.287 m at 0.41 m/s, 0.245 m at 0.35 m/s; contact at step 8.
    clear = np.array([[0.5 - 0.041 * k for k in range(31)], [0.5 - 0.035 * k for k in range(31)]])
    clear[:, 8:] = -0.01
    # Continuous time would admit 0.41 m/s (0.41^2 / 0.6 = 0.280 m <= 0.287 m), but in steps of
    # 0.1 s the robot needs 0.280 + 0.0205 = 0.301 m; 0.35 m/s needs 0.204 + 0.0175 m.
    assert admissible(samples, clear, cfg).tolist() == [False, True]


def test_eval_time_reads_the_terms_earlier_in_the_rollout():
    planner = DWAPlanner(DWAConfig.improved(v_max=1.0), open_grid())
    pose, vel, goal = (2.0, 2.0, 0.0), (0.5, 0.0), (3.0, 2.0)
    late = planner.step(pose, vel, goal)
    early = planner.step(pose, vel, goal, eval_time=1.0)
    # The same rollouts (whole forecast period) but different terms.
    assert late.trajectories.shape == early.trajectories.shape
    assert not np.allclose(late.terms.heading, early.terms.heading)
    # Read at 1 s the straight rollouts end short of the goal, facing it: heading = pi.
    straight = np.flatnonzero(np.abs(early.samples[:, 1]) < 1e-12)
    assert np.allclose(early.terms.heading[straight], math.pi)
    with pytest.raises(ValueError, match="eval_time"):
        planner.step(pose, vel, goal, eval_time=-1.0)


def test_v_limit_lowers_the_top_of_the_window_but_never_below_braking():
    planner = DWAPlanner(DWAConfig.improved(), open_grid())
    d = planner.step((2.0, 2.0, 0.0), (0.5, 0.0), (15.0, 2.0), v_limit=0.49)
    assert d.samples[:, 0].max() <= 0.49 + 1e-12
    d = planner.step((2.0, 2.0, 0.0), (0.5, 0.0), (15.0, 2.0), v_limit=0.0)
    assert d.samples[:, 0].max() == pytest.approx(0.5 - 0.2 * 0.1)  # hardest braking
    with pytest.raises(ValueError, match="v_limit"):
        planner.step((2.0, 2.0, 0.0), (0.5, 0.0), (15.0, 2.0), v_limit=math.nan)


def test_safety_reference_centre_measures_eq_24_from_the_centre():
    grid = grid_with([(11, 12, 0, 20)])
    pose, vel, goal = (10.0, 10.0, math.pi / 2), (0.0, 0.0), (10.0, 15.0)
    body = DWAPlanner(DWAConfig.improved(robot_radius=0.177, predict_time=0.1), grid)
    centre = DWAPlanner(body.config.replace(safety_reference="centre"), grid)
    # Centre 1 m from the wall, body 0.823 m: Eq. (24) caps at 2R = 0.7 either way; at 0.5 m
    # from the centre the body clearance (0.323) is <= R, the centre's (0.5) is not.
    pose = (10.5, 10.0, math.pi / 2)
    tb = body.step(pose, vel, goal).terms.obstacle
    tc = centre.step(pose, vel, goal).terms.obstacle
    i = 0  # v = 0: the rollout stays put
    assert tb[i] == 0.0
    assert tc[i] == pytest.approx(0.5, abs=0.02)
    with pytest.raises(ValueError, match="safety_reference"):
        DWAConfig(safety_reference="wheels")


def test_braking_admissibility_lets_a_touching_body_back_off():
    # Body clearance 0 now (radius 0.5 m, centre 0.5 m from the wall at x = 11): arcs towards
    # the wall are inadmissible, arcs away from it (or turning in place) are not.
    grid = grid_with([(11, 12, 0, 20)])
    cfg = DWAConfig(robot_radius=0.5, admissibility="braking", a_v=1.0)
    pose = np.array([10.5, 10.0, 0.0])
    towards = rollout(pose, np.array([[0.1, 0.0]]), cfg.dt, cfg.n_steps)
    away = rollout(pose[[0, 1]].tolist() + [math.pi], np.array([[0.1, 0.0]]), cfg.dt, cfg.n_steps)
    samples = np.array([[0.1, 0.0]])
    for traj, expected in ((towards, False), (away, True)):
        clear = clearance_from_grid(grid, traj[:, :, :2], cfg.robot_radius)
        assert clear[0, 0] <= 0.0
        assert admissible(samples, clear, cfg).tolist() == [expected]
    whole = cfg.replace(admissibility="whole")
    clear = clearance_from_grid(grid, away[:, :, :2], cfg.robot_radius)
    assert admissible(samples, clear, whole).tolist() == [False]
