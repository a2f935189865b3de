"""The space-time search (planners/spacetime.py), the fusion's ``mover_search`` and the crowd
oracle (iacodwa_bench/crowd_oracle.py)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from iacodwa_bench.commands import crowd_oracle as oracle_cli
from iacodwa_bench.crowd_oracle import CrowdOracle, record_people
from iacodwa_bench.evaluation import EpisodeSpec, run_episode
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.robot import QBOT2E
from planners.fusion import make_fusion_policy
from planners.moving import Movers
from planners.spacetime import _expand, free_lattice, search, time_to_go

DT, SUB = 0.25, 5


def open_grid(size: int = 20) -> OccupancyGrid:
    return OccupancyGrid(np.zeros((size, size), dtype=bool), 0.5)


def head_on(n: int = 24) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot at (3, 5) heading +x at 0.5 m/s; a 0.3 m disc at (7, 5) walking -x at
    0.6 m/s (they would meet after 3.6 s)."""
    state = np.array([3.0, 5.0, 0.0, 0.5, 0.0])
    t = DT * np.arange(n + 1)
    discs = np.stack([np.stack([7.0 - 0.6 * t, np.full_like(t, 5.0)], axis=1)], axis=1)
    return state, discs, np.array([0.3])


def plan(state, discs, radii, goal=(9.0, 5.0), margin=0.05, **kw):
    grid = open_grid()
    free, spacing = free_lattice(grid, QBOT2E.radius)
    n = discs.shape[0] - 1
    return search(
        state, discs, radii, QBOT2E, DT, SUB, free, spacing, grid.origin,
        time_to_go(goal, QBOT2E), np.full(n, margin), 300, **kw,
    )  # fmt: skip


def test_the_search_steps_aside_from_a_disc_walking_at_the_robot():
    state, discs, radii = head_on()
    found = plan(state, discs, radii, comfort=0.5, comfort_weight=5.0)  # the fusion's
    assert found.survived == discs.shape[0] - 1
    gap = np.hypot(*(found.states[:, :2] - discs[:, 0]).T) - radii[0] - QBOT2E.radius
    assert gap.min() > 0.05 - 1e-9  # the margin, at every period's end
    # Holding the command (the DWA's constant arcs) would meet the disc.
    x = state[0] + state[3] * DT * np.arange(discs.shape[0])
    assert (np.abs(discs[:, 0, 0] - x) < radii[0] + QBOT2E.radius).any()


def test_with_braking_the_robot_does_not_tailgate_a_disc_that_may_stop():
    # A disc 1 m ahead (surface to surface) walking away at 0.6 m/s: speeding up to 0.7 m/s
    # never meets it within 3 s but comes nearer than the 0.82 m the robot needs to stop.
    state = np.array([3.0, 5.0, 0.0, 0.6, 0.0])
    t = DT * np.arange(13)
    gap0 = 1.0 + 0.3 + QBOT2E.radius
    discs = np.stack([np.stack([3.0 + gap0 + 0.6 * t, np.full_like(t, 5.0)], axis=1)], axis=1)
    loose = plan(state, discs, np.array([0.3]), goal=(15.0, 5.0), margin=0.0)
    tight = plan(state, discs, np.array([0.3]), goal=(15.0, 5.0), margin=0.0, braking=True)
    assert loose.survived == tight.survived == 12
    for found in (loose, tight):
        assert (found.states[:, 3] >= 0).all()
    x, y, th, v = (tight.states[1:, i] for i in range(4))
    ahead = discs[1:, 0]
    gap = np.hypot(ahead[:, 0] - x, ahead[:, 1] - y) - 0.3 - QBOT2E.radius
    forward = (ahead[:, 0] - x) * np.cos(th) + (ahead[:, 1] - y) * np.sin(th) > 0
    assert (gap[forward] >= v[forward] ** 2 / (2 * QBOT2E.lin_dec)).all()
    loose_gap = np.hypot(*(discs[1:, 0] - loose.states[1:, :2]).T) - 0.3 - QBOT2E.radius
    assert (loose_gap < loose.states[1:, 3] ** 2 / (2 * QBOT2E.lin_dec)).any()


def test_the_commands_lie_in_each_periods_window_and_the_search_is_deterministic():
    state, discs, radii = head_on()
    a = plan(state, discs, radii, comfort=0.5, comfort_weight=5.0)
    b = plan(state, discs, radii, comfort=0.5, comfort_weight=5.0)
    assert np.array_equal(a.states, b.states)
    dv, dw = np.diff(a.states[:, 3]), np.diff(a.states[:, 4])
    assert (dv <= QBOT2E.lin_acc * DT + 1e-12).all() and (dv >= -QBOT2E.lin_dec * DT - 1e-12).all()
    assert (np.abs(dw) <= QBOT2E.ang_acc * DT + 1e-12).all()
    assert (a.states[:, 3] >= 0).all() and (a.states[:, 3] <= QBOT2E.v_max + 1e-12).all()


def test_without_discs_the_search_reaches_a_goal_and_stops_there():
    state = np.array([3.0, 5.0, 0.0, 0.0, 0.0])
    discs = np.zeros((60, 0, 2))
    found = search(
        state, discs, np.zeros(0), QBOT2E, DT, SUB, *free_lattice(open_grid(), QBOT2E.radius),
        (0.0, 0.0), time_to_go((6.0, 5.0), QBOT2E), np.zeros(59), 100, (6.0, 5.0), 0.2,
    )  # fmt: skip
    assert found.reached
    assert np.hypot(*(found.states[-1, :2] - (6.0, 5.0))) < 0.2


def expand_by_numpy(s, dv, dw, p0, p1, reach, free, spacing, braking):
    """The compiled period's children, written out in numpy (the reference)."""
    r = QBOT2E
    v = np.clip(s[:, 3:4] + dv[None, :], r.v_min, r.v_max).repeat(len(dw), axis=1).ravel()
    om = np.tile(np.clip(s[:, 4:5] + dw[None, :], -r.omega_max, r.omega_max), (1, len(dv)))
    om = om.ravel()
    parent = np.repeat(np.arange(len(s)), len(dv) * len(dw))
    x, y, th = s[parent, 0].copy(), s[parent, 1].copy(), s[parent, 2].copy()
    ok = np.ones(len(x), dtype=bool)
    near = np.full(len(x), np.inf)
    for j in range(SUB):
        x += v * np.cos(th) * (DT / SUB)
        y += v * np.sin(th) * (DT / SUB)
        th += om * (DT / SUB)
        pj = p0 + (p1 - p0) * ((j + 1) / SUB)
        d = np.hypot(x[:, None] - pj[None, :, 0], y[:, None] - pj[None, :, 1]) - reach[None, :]
        ok &= (d > 0).all(axis=1)
        near = np.minimum(near, d.min(axis=1))
        c, rr = np.floor(x / spacing).astype(int), np.floor(y / spacing).astype(int)
        inside = (c >= 0) & (c < free.shape[1]) & (rr >= 0) & (rr < free.shape[0])
        ok &= inside
        ok[inside] &= free[rr[inside], c[inside]]
    if braking:
        dx, dy = p1[None, :, 0] - x[:, None], p1[None, :, 1] - y[:, None]
        ahead = dx * np.cos(th)[:, None] + dy * np.sin(th)[:, None] > 0
        short = np.hypot(dx, dy) - reach[None, :] < (v**2 / (2 * r.lin_dec))[:, None]
        ok &= ~(ahead & short).any(axis=1)
    return np.stack([x, y, th, v, om], axis=1), ok, near


@pytest.mark.parametrize("braking", [False, True])
def test_the_compiled_period_matches_the_numpy_reference(braking):
    cells = np.zeros((20, 20), dtype=bool)
    cells[8:12, 8:12] = True
    free, spacing = free_lattice(OccupancyGrid(cells, 0.5), QBOT2E.radius)
    rng = np.random.default_rng(3)
    s = np.column_stack([
        rng.uniform(1, 9, 200), rng.uniform(1, 9, 200), rng.uniform(-4, 4, 200),
        rng.uniform(0, QBOT2E.v_max, 200), rng.uniform(-1, 1, 200),
    ])  # fmt: skip
    dv = np.array([-QBOT2E.lin_dec * DT, 0.0, QBOT2E.lin_acc * DT])
    dw = np.linspace(-QBOT2E.ang_dec * DT, QBOT2E.ang_acc * DT, 7)
    p0 = rng.uniform(1, 9, (4, 2))
    p1 = p0 + rng.uniform(-0.3, 0.3, (4, 2))
    reach = 0.3 + QBOT2E.radius + rng.uniform(0, 0.1, 4)
    got = _expand(
        s, dv, dw, QBOT2E.v_min, QBOT2E.v_max, QBOT2E.omega_max, DT / SUB, SUB, p0, p1, reach,
        free, spacing, 0.0, 0.0, True, braking, QBOT2E.lin_dec,
    )  # fmt: skip
    want = expand_by_numpy(s, dv, dw, p0, p1, reach, free, spacing, braking)
    assert 0 < want[1].sum() < len(want[1])  # some children clear, some not
    np.testing.assert_array_equal(got[1], want[1])
    ok = want[1]
    np.testing.assert_allclose(got[0][ok], want[0][ok], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[2][ok], want[2][ok], rtol=0, atol=1e-12)


def test_the_free_lattice_keeps_the_centre_off_walls_and_the_edge():
    cells = np.zeros((10, 10), dtype=bool)
    cells[:, 5] = True  # a wall at x in [2.5, 3.0]
    free, s = free_lattice(OccupancyGrid(cells, 0.5), 0.2)
    ys = np.arange(free.shape[0]) * s + s / 2
    xs = np.arange(free.shape[1]) * s + s / 2
    X, Y = np.meshgrid(xs, ys)
    near_wall = (X > 2.5 - 0.2) & (X < 3.0 + 0.2)
    assert not free[near_wall].any()
    assert free[(X > 1.0) & (X < 2.0) & (Y > 1.0) & (Y < 4.0)].all()
    assert not free[0].any() and not free[:, 0].any()  # the map's edge


def test_mover_search_changes_nothing_without_movers():
    env = gym.make(ENV_ID, map="aco_classic_20x20")
    actions = []
    for over in ({}, {"mover_search": True}):
        policy = make_fusion_policy("iacodwa-plus", seed=0, **over)
        obs, info = env.reset(seed=0)
        policy.reset(obs, info)
        seq = []
        for _ in range(60):
            a, _ = policy.predict(obs)
            obs, _, term, trunc, info = env.step(a)
            policy.observe(info)
            seq.append(a.tobytes())
            if term or trunc:
                break
        actions.append(seq)
    assert actions[0] == actions[1]


def test_with_no_sequence_keeping_the_margin_the_fusion_searches_without_it():
    env = gym.make(ENV_ID, map="crowd_circle", observe_movers=True)
    policy = make_fusion_policy("iacodwa-plus", seed=0)
    obs, info = env.reset(seed=0)
    policy.reset(obs, info)
    pose = np.asarray(info["pose"], dtype=float)
    # A standing disc 2 cm from the robot's surface, inside the 5 cm margin: every sequence
    # breaks the margin at once; standing still keeps clear of the disc itself.
    ahead = pose[:2] + (QBOT2E.radius + 0.3 + 0.02) * np.array([np.cos(pose[2]), np.sin(pose[2])])
    movers = Movers(ahead[None], np.zeros((1, 2)), np.array([0.3]))
    command = policy._search(pose, np.zeros(3), policy.route[policy.index], movers)
    assert command is not None
    free, spacing = free_lattice(policy.grid, QBOT2E.radius + policy.config.body_margin)
    discs = np.repeat(ahead[None, None], 13, axis=0)
    strict = search(
        np.array([*pose, 0.0, 0.0]), discs, np.array([0.3]), QBOT2E, DT, SUB, free, spacing,
        policy.grid.origin, time_to_go(policy.goal, QBOT2E), np.full(12, 0.05), 300,
    )  # fmt: skip
    assert strict.survived == 0  # the margin alone: nothing (the DWA's arcs would drive)


def first_contact(seed: int, steps: int, **options) -> int | None:
    """The step of iacodwa-plus's first mover contact on dynabarn_easy within ``steps``."""
    env = gym.make(ENV_ID, map="dynabarn_easy", observe_movers=True)
    policy = make_fusion_policy("iacodwa-plus", seed=seed, **options)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    for step in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        policy.observe(info)
        if info["mover_collision"]:
            return step
        if terminated or truncated:
            break
    return None


def test_a_doomed_goal_directed_beam_escapes_a_crossing_mover():
    # dynabarn_easy seed 28: from 5 s on, a 0.5 m mover crosses the robot's way at constant
    # velocity; every sequence the beam keeps (by time to go) brakes into its path, and the
    # robot stands where it is hit. The escape search (search_escape) finds the way out.
    assert first_contact(28, 100, search_escape=False) is not None
    assert first_contact(28, 100) is None


def test_iacodwa_plus_with_the_search_passes_a_crowd_the_dwa_alone_does_not():
    kw = {"map": "crowd_circle", "observe_movers": True}
    spec = EpisodeSpec("iacodwa-plus", 2, kw)
    assert run_episode(spec)["reason"] == "goal"
    without = EpisodeSpec("iacodwa-plus", 2, kw, {"mover_search": False})
    assert run_episode(without)["reason"] == "collision"


def test_the_people_blind_to_the_robot_move_whatever_it_does():
    kw = {"map": "crowd_circle", "observe_movers": True}
    people, radii = record_people(kw, 3)
    env = gym.make(ENV_ID, **kw, on_collision="continue")
    _, info = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for k in range(1, 20):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert np.array_equal(np.asarray(info["movers"]["position"]), people[k])
    assert radii.shape == (people.shape[1],)
    with pytest.raises(ValueError, match="see the robot"):
        record_people({**kw, "people_see_robot": True}, 3)


def test_the_oracle_reaches_the_goal_of_a_seed_where_policies_collide(tmp_path):
    kw = {"map": "crowd_circle", "observe_movers": True}
    oracle = CrowdOracle(kw, 4, beam=1000)
    row = run_episode(EpisodeSpec("crowd-oracle", 4, kw), policy=oracle)
    assert row["reason"] == "goal" and oracle.found and oracle.searches >= 1
    out = tmp_path / "o.json"
    args = ["--episodes", "1", "--seed", "5", "--beam", "500", "--json", str(out), "--no-progress"]
    assert oracle_cli.main(args) == 0
    doc = json.loads(out.read_text())
    assert doc["counts"]["episodes"] == 1 and doc["episodes"][0]["seed"] == 5
    assert oracle_cli.main(args) == 2  # an existing --json is not overwritten
