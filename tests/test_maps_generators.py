"""Procedural map families (:mod:`iacodwa_gym.maps.generators`): determinism, valid tasks
for a robot of given radius, the structural promises of each family, and the errors."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from scipy import ndimage

from iacodwa_gym.maps import MapError, OccupancyGrid
from iacodwa_gym.maps import generators as G

FAMILIES = sorted(G.GENERATORS)


def test_registry_names_the_four_families() -> None:
    assert FAMILIES == ["caves", "maze", "rectangles", "rooms"]


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_same_map_other_seed_other_map(family: str) -> None:
    a = G.generate(family, np.random.default_rng(123))
    b = G.generate(family, np.random.default_rng(123))
    assert (a.cells == b.cells).all() and a.meta == b.meta
    others = [G.generate(family, np.random.default_rng(s)) for s in range(4)]
    assert any((o.cells != a.cells).any() or o.meta.start != a.meta.start for o in others)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("resolution,radius", [(1.0, 0.2), (0.25, 0.2), (0.1, 0.18), (0.5, 0.0)])
def test_start_and_goal_are_free_and_connected_for_the_robot(
    family: str, resolution: float, radius: float
) -> None:
    for seed in range(4):
        rng = np.random.default_rng(seed)
        size = (40, 40) if resolution < 0.5 else (24, 30)
        g = G.generate(family, rng, size=size, resolution=resolution, robot_radius=radius)
        assert g.shape == size and g.resolution == resolution
        s, goal = g.meta.start, g.meta.goal
        # Free on the raw map, and connected on the map inflated by the robot (border too).
        g.check_query(s, goal)
        g.inflate(radius, outside_blocked=True).check_query(s, goal)
        # Cell centres, at least half the shorter side apart (the default min_distance).
        for p in (s, goal):
            assert np.allclose(g.cell_to_world(g.world_to_cell(p)), p)
        assert np.hypot(*np.subtract(s, goal)) >= 0.5 * min(size) * resolution - 1e-9
        assert g.meta.name == f"{family}-{size[0]}x{size[1]}" and family in g.meta.source


def test_size_specs() -> None:
    rng = np.random.default_rng(0)
    assert G.draw_size(rng, 17) == (17, 17)
    assert G.draw_size(rng, (12, 30)) == (12, 30)
    drawn = {G.draw_size(rng, ((10, 12), (20, 21))) for _ in range(60)}
    assert drawn == {(r, c) for r in (10, 11, 12) for c in (20, 21)}
    squares = {G.draw_size(rng, range(8, 11)) for _ in range(40)}
    assert squares == {(8, 8), (9, 9), (10, 10)}
    for bad in (1, (5,), "20", (20, 1.5), ((5, 3), (4, 6)), range(0), True):
        with pytest.raises(MapError, match="size"):
            G.draw_size(rng, bad)  # type: ignore[arg-type]
    g = G.rooms(np.random.default_rng(1), size=((20, 30), (25, 35)))
    assert 20 <= g.height <= 30 and 25 <= g.width <= 35


def test_generate_rejects_typos_and_bad_arguments() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(MapError, match="unknown map family .*did you mean 'maze'.*valid: caves"):
        G.generate("maez", rng)
    with pytest.raises(MapError, match="unknown argument 'radius'.*valid: size, resolution"):
        G.generate("caves", rng, radius=0.2)
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        G.generate("caves", 42)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        G.maze(np.random.RandomState(0))  # type: ignore[arg-type]
    for kwargs, msg in [
        ({"resolution": 0}, "resolution"),
        ({"robot_radius": -1}, "robot_radius"),
        ({"max_tries": 0}, "max_tries"),
        ({"min_corridor": 0}, "min_corridor"),
        ({"start": (1, 2, 3)}, "start must be two finite numbers"),
    ]:
        with pytest.raises(MapError, match=msg):
            G.generate("rectangles", rng, **kwargs)
    with pytest.raises(MapError, match="density"):
        G.rectangles(rng, density=0.95)
    with pytest.raises(MapError, match="max_side"):
        G.rectangles(rng, min_side=4, max_side=3)
    with pytest.raises(MapError, match="fill"):
        G.caves(rng, fill=1.0)
    with pytest.raises(MapError, match="corridor_width"):
        G.maze(rng, corridor_width=1)
    with pytest.raises(MapError, match="too small"):
        G.maze(rng, size=(3, 3))
    with pytest.raises(MapError, match="extra_doors"):
        G.rooms(rng, extra_doors=2)


def test_impossible_requests_fail_with_a_clear_error_after_bounded_tries() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(MapError, match=r"caves: no map .* in 5 tries; arguments: size="):
        G.caves(rng, size=(20, 20), fill=0.9, smoothing=1, max_tries=5)
    with pytest.raises(MapError, match="rectangles: no map"):
        G.rectangles(rng, size=(10, 10), min_distance=100.0, max_tries=3)
    with pytest.raises(MapError, match="maze: no map"):  # a robot wider than the corridors
        G.maze(rng, size=(21, 21), corridor_width=2, robot_radius=1.0, max_tries=3)


def test_automaton_step_matches_a_loop() -> None:
    rng = np.random.default_rng(4)
    cells = rng.random((9, 12)) < 0.45
    for birth, survive in ((5, 4), (6, 3)):
        got = G.automaton_step(cells, birth, survive)
        padded = np.pad(cells, 1, constant_values=True)
        for r in range(9):
            for c in range(12):
                n = padded[r : r + 3, c : c + 3].sum() - padded[r + 1, c + 1]
                assert got[r, c] == (n >= survive if cells[r, c] else n >= birth)
    # No smoothing, no fill: an empty cave.
    empty = G.caves(np.random.default_rng(0), size=10, fill=0.0, smoothing=0)
    assert not empty.cells.any()


def test_rectangles_gaps_shapes_and_fixed_points() -> None:
    g = G.rectangles(
        np.random.default_rng(5),
        size=(40, 40),
        density=0.25,
        min_side=2,
        max_side=6,
        l_shapes=0.5,
        gap=2,
        start=(3.5, 0.5),
        goal=(36.5, 38.5),
        clear_radius=2.0,
        min_corridor=2,
    )
    assert (g.meta.start, g.meta.goal) == ((3.5, 0.5), (36.5, 38.5))
    blocks, n = ndimage.label(g.cells, structure=np.ones((3, 3), bool))
    assert n > 10
    for k in range(1, n + 1):
        grown = ndimage.binary_dilation(blocks == k, np.ones((3, 3), bool), iterations=2)
        assert not (grown & (blocks > 0) & (blocks != k)).any()
    # Some obstacles are L-shaped: not equal to their bounding box.
    boxes = ndimage.find_objects(blocks)
    assert any((blocks[b] != k + 1).any() for k, b in enumerate(boxes))
    # Nothing within clear_radius of the fixed points.
    centres = g.cell_to_world(np.argwhere(g.cells))
    for p in (g.meta.start, g.meta.goal):
        d = np.hypot(*np.maximum(np.abs(centres - p) - 0.5, 0).T)
        assert d.min() >= 2.0
    assert G.corridor_connected(g, g.meta.start, g.meta.goal, 2)
    dense = G.rectangles(np.random.default_rng(6), size=(30, 30), density=0.3)
    assert dense.cells.mean() >= 0.3


def test_rooms_are_all_connected_through_doors() -> None:
    for seed in range(5):
        g = G.rooms(np.random.default_rng(seed), size=(36, 44), extra_doors=0.0)
        labels = g.connected_components()
        assert labels.max() == 1  # a spanning tree of doors joins every room
        # Walls exist: whole rows / columns that are mostly blocked.
        assert (g.cells.mean(axis=1) > 0.6).any() and (g.cells.mean(axis=0) > 0.6).any()
        # Every door is 2 cells wide: every free cell sits in a free 2x2 block.
        assert _every_free_cell_in_a_block(g.cells, 2)
    fine = G.rooms(
        np.random.default_rng(0),
        size=(80, 80),
        resolution=0.1,
        robot_radius=0.2,
        min_room=20,
        max_room=35,
    )
    fine.inflate(0.2, outside_blocked=True).check_query(fine.meta.start, fine.meta.goal)


def _every_free_cell_in_a_block(cells: np.ndarray, k: int) -> bool:
    ok = G.footprint_components(cells, k) > 0
    covered = np.zeros_like(cells)
    for r, c in np.argwhere(ok):
        covered[r : r + k, c : c + k] = True
    return bool((covered == ~cells).all())


@pytest.mark.parametrize("resolution,radius", [(1.0, 0.2), (0.25, 0.2), (0.05, 0.2)])
def test_maze_corridors_fit_the_robot(resolution: float, radius: float) -> None:
    cw = G.fit_cells(resolution, radius)
    size = (7 * (cw + 1), 9 * (cw + 1))
    g = G.maze(np.random.default_rng(1), size=size, resolution=resolution, robot_radius=radius)
    assert cw >= 2
    assert _every_free_cell_in_a_block(g.cells, cw)  # corridors at least cw wide
    assert g.connected_components().max() == 1  # a perfect maze: one free region
    inflated = g.inflate(radius, outside_blocked=True)
    assert inflated.connected_components().max() == 1  # the robot reaches everywhere
    loopy = G.maze(
        np.random.default_rng(1), size=size, resolution=resolution, robot_radius=radius, loops=0.5
    )
    assert loopy.cells.sum() < g.cells.sum()


def test_fit_cells_is_the_narrowest_corridor_a_robot_fits() -> None:
    for res in (1.0, 0.5, 0.25, 0.1, 0.05, 0.03):
        for radius in (0.0, 0.1, 0.18, 0.2, 0.35, 0.5):
            n = G.fit_cells(res, radius)

            def passable(width: int, res: float = res, radius: float = radius) -> bool:
                cells = np.ones((3, width + 2), bool)
                cells[:, 1:-1] = False
                return bool((~OccupancyGrid(cells, res).inflate(radius).cells[1, 1:-1]).any())

            assert passable(n), (res, radius)
            assert n == 2 or not passable(n - 1), (res, radius)


def bfs_block_positions(cells: np.ndarray, k: int) -> np.ndarray:
    h, w = cells.shape
    ok = np.array(
        [
            [not cells[r : r + k, c : c + k].any() for c in range(w - k + 1)]
            for r in range(h - k + 1)
        ],
        bool,
    )
    labels = np.zeros(ok.shape, int)
    n = 0
    for r0, c0 in np.argwhere(ok):
        if labels[r0, c0]:
            continue
        n += 1
        labels[r0, c0] = n
        q = deque([(r0, c0)])
        while q:
            r, c = q.popleft()
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                rr, cc = r + dr, c + dc
                if (
                    0 <= rr < ok.shape[0]
                    and 0 <= cc < ok.shape[1]
                    and ok[rr, cc]
                    and not labels[rr, cc]
                ):
                    labels[rr, cc] = n
                    q.append((rr, cc))
    return labels


def test_footprint_components_match_a_search() -> None:
    rng = np.random.default_rng(2)
    for k in (2, 3):
        for _ in range(10):
            cells = rng.random((11, 13)) < 0.2
            got, want = G.footprint_components(cells, k), bfs_block_positions(cells, k)
            assert ((got > 0) == (want > 0)).all()
            pairs = set(zip(got[got > 0].tolist(), want[want > 0].tolist(), strict=True))
            assert len(pairs) == len(set(want[want > 0].tolist()))


def test_corridor_connected_needs_a_wide_route() -> None:
    cells = np.zeros((6, 9), bool)
    cells[:, 4] = True
    cells[2, 4] = False  # a one-cell gap
    g = OccupancyGrid(cells)
    s, goal = (0.5, 0.5), (8.5, 5.5)
    assert g.connected(s, goal) and not G.corridor_connected(g, s, goal, 2)
    cells[3, 4] = False  # two cells: wide enough
    g = OccupancyGrid(cells)
    assert G.corridor_connected(g, s, goal, 2) and not G.corridor_connected(g, s, goal, 3)
    assert not G.corridor_connected(g, (-1, 0), goal, 2)
