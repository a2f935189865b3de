"""Resets that do not grow with the map (issue 17): the geodesic field on demand
(:class:`iacodwa_gym.maps.geodesic.LazyGeodesicField`) and the static pymunk world kept across
resets (:class:`iacodwa_gym.physics.StaticWorld`) give exactly the episodes of the full field
and of a fresh world; the per-map caches follow the map."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.maps.generators import generate
from iacodwa_gym.maps.geodesic import geodesic_field
from iacodwa_gym.maps.lazy_geodesic import GeodesicLattice
from iacodwa_gym.robot import QBOT2E
from iacodwa_gym.site import _far_cells


def paper_no_meta() -> OccupancyGrid:
    g = load_map("paper_50x50")
    return OccupancyGrid(g.cells, g.resolution, g.origin)  # the env draws start and goal


def caves_map() -> OccupancyGrid:
    g = generate("caves", np.random.default_rng(7), size=(30, 40), resolution=0.5)
    return OccupancyGrid(g.cells, g.resolution, g.origin)


def islands_map() -> OccupancyGrid:
    """Two rooms with no door (two lattice components) and thin walls."""
    cells = np.zeros((12, 20), dtype=bool)
    cells[:, 9] = True
    cells[4, 2:7] = True
    cells[2:9, 14] = True
    return OccupancyGrid(cells, 1.0)


@pytest.mark.parametrize("make", [paper_no_meta, caves_map, islands_map])
def test_lazy_field_is_the_full_dijkstra_field_bit_for_bit(make):
    grid = make()
    base = GeodesicLattice(grid, QBOT2E.radius)
    rng = np.random.default_rng(3)
    free = grid.cell_to_world(grid.free_cells())
    w, h = grid.size_m
    for trial in range(4):
        # Cell centres (the env's draws) and off-centre goals, one inside the inflation band.
        goal = free[rng.integers(len(free))] + (rng.uniform(-0.45, 0.45, 2) if trial else 0)
        eager = geodesic_field(grid, goal, QBOT2E.radius, base.lattice)
        lazy = base.field(goal)
        start = free[rng.integers(len(free))]
        lazy.aim(start)
        assert lazy.at(*start) == eager.at(*start)
        walk = start + np.cumsum(rng.normal(0.0, 0.1, (150, 2)), axis=0)
        anywhere = rng.uniform((0, 0), (w, h), (150, 2))
        for x, y in np.concatenate([walk, anywhere]):
            a, b = lazy.at(x, y), eager.at(x, y)
            assert a == b or (np.isnan(a) and np.isnan(b)), (x, y, a, b)
            assert lazy.reaches((x, y)) == eager.reaches((x, y))
        assert np.array_equal(lazy.reachable, eager.reachable)
        assert np.array_equal(lazy.values, eager.values)


def test_a_goal_inside_the_inflation_band_is_still_seeded():
    grid = islands_map()
    base = GeodesicLattice(grid, QBOT2E.radius)
    goal = (8.9, 6.0)  # 0.1 m from the wall: its lattice sample is blocked
    lazy = base.field(goal)
    assert lazy.forced >= 0
    eager = geodesic_field(grid, goal, QBOT2E.radius, base.lattice)
    assert lazy.at(2.5, 6.5) == eager.at(2.5, 6.5) and np.isfinite(eager.at(2.5, 6.5))
    assert np.array_equal(lazy.values, eager.values)
    # The other room is not reachable: finite values (nearest reachable plus straight distance).
    assert not lazy.reaches((12.0, 6.0)) and lazy.at(12.0, 6.0) == eager.at(12.0, 6.0)


def _play(env, seed, n_steps, fresh_each_reset=False):
    """Observations, rewards, flags and the step infos' numbers of random-action play."""
    rng = np.random.default_rng(seed)
    out = []

    def reset(**kw):
        if fresh_each_reset:  # drop every per-map cache and the world: built anew
            env._site = env._world = None
            env._rect_cache = None
        obs, info = env.reset(**kw)
        out.append((obs.tobytes(), info["max_steps"], info["start"], info["goal"], info["pose"]))

    reset(seed=seed)
    for _ in range(n_steps):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(
            (
                obs.tobytes(),
                r,
                term,
                trunc,
                info["pose"],
                info["geodesic_to_goal"],
                tuple(info["reward_terms"].values()),
                info.get("reason"),
            )
        )
        if term or trunc:
            reset()
    return out


def test_cached_and_fresh_resets_give_the_same_episodes():
    grid = paper_no_meta()
    cached = _play(IndoorAGVEnv(map=grid), 5, 600)
    fresh = _play(IndoorAGVEnv(map=grid), 5, 600, fresh_each_reset=True)
    assert cached == fresh
    ends = sum(1 for row in cached if len(row) == 8 and (row[2] or row[3]))
    assert ends >= 3  # several resets, so the caches were used
    collisions = sum(1 for row in cached if row[-1] == "collision")
    assert collisions >= 1  # contacts with a kept world


def test_episodes_are_those_of_the_full_geodesic_field(monkeypatch):
    """The env with today's eager Dijkstra field plays the same episodes."""
    grid = caves_map()
    lazy = _play(IndoorAGVEnv(map=grid), 9, 400)

    class Eager:
        def __init__(self, field):
            self.field = field

        def aim(self, xy):
            pass

        def __getattr__(self, name):
            return getattr(self.field, name)

    def eager_geodesic(self, grid, goal):
        return Eager(geodesic_field(grid, goal, self.robot.radius, self._site_of(grid).lattice))

    monkeypatch.setattr(IndoorAGVEnv, "_geodesic", eager_geodesic)
    assert _play(IndoorAGVEnv(map=grid), 9, 400) == lazy


def test_caches_follow_the_map_when_it_changes():
    a, b = paper_no_meta(), caves_map()
    env = IndoorAGVEnv(map=a)
    env.reset(seed=1)
    world_a = env._world
    env.step(np.array([0.5, 0.0], np.float32))
    obs_b, info_b = env.reset(seed=2, options={"map": b})
    assert env._world is not world_a and env._world.grid is b
    assert env._site.grid is b and env._site.geodesic_base.grid is b
    fresh = IndoorAGVEnv(map=b)
    obs_f, info_f = fresh.reset(seed=2)
    assert np.array_equal(obs_b, obs_f) and info_b["max_steps"] == info_f["max_steps"]
    assert env.n_static_shapes == fresh.n_static_shapes
    for _ in range(30):
        act = np.array([0.8, 0.3], np.float32)
        (o1, r1, *_), (o2, r2, *_) = env.step(act), fresh.step(act)
        assert np.array_equal(o1, o2) and r1 == r2
        if env._done:
            break
    # Back to the first map: its world is rebuilt for it, never the second map's.
    env.reset(seed=3, options={"map": a})
    assert env._world.grid is a and env._site.geodesic_base.grid is a


def test_a_content_equal_new_map_object_is_not_served_a_stale_entry():
    grid = paper_no_meta()
    env = IndoorAGVEnv(map=grid)
    env.reset(seed=0)
    changed = grid.cells.copy()
    changed[20:30, 20:30] = True  # a new block in the middle
    other = OccupancyGrid(changed, grid.resolution, grid.origin)
    env.reset(seed=0, options={"map": other})
    assert env._world.grid is other and env._site.geodesic_base.grid is other
    x, y = other.cell_to_world(np.array([[25, 25]]))[0]
    assert not env.geodesic.reaches((x, y))  # the new block is in the new field


def test_copies_of_an_env_with_a_kept_world_continue_identically():
    env = IndoorAGVEnv(map=paper_no_meta(), on_collision="continue")
    rng = np.random.default_rng(0)
    env.reset(seed=4)
    for _ in range(3):  # several resets: the world is reused
        for _ in range(40):
            env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        env.reset()
    for _ in range(60):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    actions = rng.uniform(-1, 1, (80, 2)).astype(np.float32)
    ref = [env.step(a)[:2] for a in actions]
    for twin in twins:
        assert twin._world is not env._world
        got = [twin.step(a)[:2] for a in actions]
        assert all(np.array_equal(o1, o2) and r1 == r2 for (o1, r1), (o2, r2) in zip(ref, got))


def test_the_draws_candidate_cells_are_numpys_in_one_pass():
    rng = np.random.default_rng(0)
    xy = (rng.integers(0, 100, (3000, 2)) + 0.5) * 0.5  # cell centres: exact ties in distance
    labels = rng.integers(0, 3, 3000)
    for i, d in ((0, 0.0), (1, -1.0), (5, 1.0), (7, 2.5), (9, 0.5 * 2**0.5), (11, 10.0), (13, 1e9)):
        x, y = xy[i]
        want = np.flatnonzero((labels == labels[i]) & (np.hypot(*(xy - xy[i]).T) >= d))
        got = _far_cells(xy, labels, int(labels[i]), x, y, d)
        np.testing.assert_array_equal(got, want)
    assert len(_far_cells(xy, labels, 99, 0.0, 0.0, 0.0)) == 0
