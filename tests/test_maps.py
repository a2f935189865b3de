"""OccupancyGrid core (coordinates, distance field, line of sight, inflation, connectivity),
the map loaders and savers, and the shipped maps."""

from __future__ import annotations

import io
import math
import subprocess
import sys
from collections import deque
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from PIL import Image

from iacodwa_gym.maps import (
    NEIGHBOUR_OFFSETS,
    SHIPPED_MAPS_DIR,
    MapError,
    MapMeta,
    OccupancyGrid,
    formats,
    list_maps,
    load_map,
    neighbour_mask,
    save_map,
)
from iacodwa_gym.maps import io as map_io

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
BENCH = SHARED / "benchmarks"
needs_shared = pytest.mark.skipif(not BENCH.is_dir(), reason="shared/benchmarks not present")

FORMATS = (".map", ".txt", ".yaml", ".npy", ".pgm", ".png")


def write(path: Path, data: bytes | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    path.write_bytes(data)
    return path


def random_cells(rng: np.random.Generator, h: int, w: int, p: float = 0.3) -> np.ndarray:
    return rng.random((h, w)) < p


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("maps")


# ============================================================= coordinate convention
def test_cell_centre_round_trips_and_top_row_is_highest_y() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        h, w = rng.integers(1, 30, size=2)
        res = float(rng.uniform(0.01, 3))
        origin = tuple(rng.uniform(-50, 50, size=2))
        g = OccupancyGrid(np.zeros((h, w), bool), res, origin)
        rc = np.stack([rng.integers(0, h, 100), rng.integers(0, w, 100)], axis=-1)
        assert (g.world_to_cell(g.cell_to_world(rc)) == rc).all()
        top, bottom = g.cell_to_world([0, 0]), g.cell_to_world([h - 1, 0])
        assert top[1] > bottom[1] or h == 1
        # The bottom-left cell's centre is half a cell from the origin in x and y.
        assert np.allclose(bottom, np.add(origin, res / 2))
        # Any point of a cell maps to it (not only the centre).
        jitter = rng.uniform(-0.499, 0.499, size=(100, 2)) * res
        assert (g.world_to_cell(g.cell_to_world(rc) + jitter) == rc).all()


def test_first_text_line_is_the_top_row(scratch: Path) -> None:
    g = load_map(write(scratch / "orient.txt", "10\n00\n"))
    assert g.is_blocked((0.5, 1.5)) and not g.is_blocked((0.5, 0.5))
    g = load_map(write(scratch / "orient.map", "type octile\nheight 2\nwidth 2\nmap\n.@\n..\n"))
    assert g.is_blocked((1.5, 1.5)) and not g.is_blocked((1.5, 0.5))


def test_points_on_the_top_and_right_edges_belong_to_the_grid() -> None:
    # Regression: connected() looked these up in row -1 (the bottom row) / column W (IndexError).
    cells = np.zeros((3, 3), bool)
    cells[1, :] = True  # a wall splitting the top row from the bottom rows
    g = OccupancyGrid(cells)
    assert g.connected((0.5, 3.0), (2.9, 2.5))
    assert not g.connected((0.5, 3.0), (0.5, 0.5))
    g.check_query((3.0, 2.5), (0.5, 3.0))
    with pytest.raises(MapError, match="not connected"):
        g.check_query((3.0, 0.5), (0.5, 3.0))
    assert not g.connected((-1.0, 0.5), (0.5, 0.5))  # outside: never connected


def test_grid_does_not_freeze_the_callers_array() -> None:
    cells = np.zeros((3, 3), bool)
    g = OccupancyGrid(cells)
    cells[0, 0] = True  # still writable, and the grid kept its own copy
    assert not g.cells[0, 0]
    assert not g.cells.flags.writeable


# ============================================================= distance field
def brute_signed_distance(g: OccupancyGrid, pts: np.ndarray) -> np.ndarray:
    """Exact signed distance to the union of blocked squares and the map's outside."""
    res = g.resolution
    centres = g.cell_to_world(np.argwhere(np.ones(g.shape, bool)))
    blocked = g.cells.ravel()

    def to_squares(mask: np.ndarray) -> np.ndarray:
        if not mask.any():
            return np.full(len(pts), np.inf)
        c = centres[mask]
        dx = np.maximum(np.abs(pts[:, None, 0] - c[None, :, 0]) - res / 2, 0)
        dy = np.maximum(np.abs(pts[:, None, 1] - c[None, :, 1]) - res / 2, 0)
        return np.hypot(dx, dy).min(axis=1)

    xmin, ymin, xmax, ymax = g.bounds
    to_outside = np.minimum.reduce(
        [pts[:, 0] - xmin, xmax - pts[:, 0], pts[:, 1] - ymin, ymax - pts[:, 1]]
    )
    d_obstacle = np.minimum(to_squares(blocked), to_outside)
    d_free = to_squares(~blocked)
    inside = g.is_blocked(pts)
    return np.where(inside, -d_free, d_obstacle)


@pytest.mark.parametrize("res", [1.0, 0.5, 0.1])
def test_distance_field_matches_brute_force(res: float) -> None:
    rng = np.random.default_rng(int(res * 10))
    for _ in range(3):
        cells = random_cells(rng, 9, 11, 0.25)
        g = OccupancyGrid(cells, res, tuple(rng.uniform(-5, 5, 2)))
        xmin, ymin, xmax, ymax = g.bounds
        pts = np.column_stack([rng.uniform(xmin, xmax, 1500), rng.uniform(ymin, ymax, 1500)])
        got = g.distance_field(pts)
        want = brute_signed_distance(g, pts)
        spacing = g.distance_field.spacing
        assert spacing <= 0.05 + 1e-12
        assert np.abs(got - want).max() <= spacing
        assert np.allclose(g.clearance(pts), got)


def test_distance_field_is_exact_along_a_wall() -> None:
    cells = np.zeros((20, 10), bool)
    cells[:, 0] = True  # the outside counts as obstacle too: stay far from the other sides
    g = OccupancyGrid(cells, 1.0)
    pts = np.column_stack([np.linspace(1.5, 4.5, 7), np.full(7, 10.3)])
    assert np.allclose(g.distance_field(pts), pts[:, 0] - 1.0, atol=1e-9)
    assert np.allclose(g.distance_field([[0.5, 10.3]]), -0.5, atol=1e-9)


# ============================================================= line of sight
def brute_line_of_sight(g: OccupancyGrid, a: np.ndarray, b: np.ndarray, n: int = 20001) -> bool:
    """Dense sampling: blocked iff a sample lies in the interior of the union of the blocked
    cells and the map's outside, i.e. every cell whose closure holds the sample is blocked
    (outside cells count as blocked)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    p = a + t * (b - a)
    u = (p[:, 0] - g.origin[0]) / g.resolution
    v = (p[:, 1] - g.origin[1]) / g.resolution  # rows from the bottom
    eps = 1e-9
    padded = np.pad(g.cells, 1, constant_values=True)[::-1]  # [row from bottom + 1, col + 1]
    blocked_everywhere = np.ones(len(p), dtype=bool)
    for du in (-eps * 10, eps * 10):
        for dv in (-eps * 10, eps * 10):
            on_u = np.abs(u - np.round(u)) < eps
            on_v = np.abs(v - np.round(v)) < eps
            cu = np.floor(np.where(on_u, np.round(u) + du, u)).astype(int) + 1
            cv = np.floor(np.where(on_v, np.round(v) + dv, v)).astype(int) + 1
            inside = (cu >= 0) & (cu < padded.shape[1]) & (cv >= 0) & (cv < padded.shape[0])
            cell_blocked = np.ones(len(p), dtype=bool)
            cell_blocked[inside] = padded[cv[inside], cu[inside]]
            blocked_everywhere &= cell_blocked
    return not blocked_everywhere.any()


@pytest.mark.parametrize("res,origin", [(1.0, (0.0, 0.0)), (0.5, (-2.0, 3.0))])
def test_line_of_sight_matches_brute_force_on_a_lattice(res: float, origin: tuple) -> None:
    # Endpoints on a quarter-cell lattice hit grid lines and corners exactly (grazing cases)
    # while every interior piece stays long enough for dense sampling to see it.
    rng = np.random.default_rng(7)
    n_blocked_seen = n_clear_seen = 0
    for _ in range(6):
        h, w = (int(v) for v in rng.integers(3, 9, 2))
        g = OccupancyGrid(random_cells(rng, h, w, 0.3), res, origin)
        for _ in range(60):
            q = rng.integers(0, 4 * np.array([w, h]) + 1, size=(2, 2)) / 4.0
            a, b = np.asarray(origin) + q * res
            want = brute_line_of_sight(g, a, b)
            assert g.line_of_sight(a, b) == want, (g.cells.astype(int), a, b)
            n_blocked_seen += not want
            n_clear_seen += want
    assert n_blocked_seen > 50 and n_clear_seen > 50


def test_line_of_sight_random_segments_agree_outside_grazing_cases() -> None:
    rng = np.random.default_rng(11)
    for _ in range(4):
        g = OccupancyGrid(random_cells(rng, 8, 8, 0.3), 1.0)
        for _ in range(100):
            a, b = rng.uniform(0, 8, size=(2, 2))
            assert g.line_of_sight(a, b) == brute_line_of_sight(g, a, b)


def test_line_of_sight_grazing_edges_and_corners() -> None:
    cells = np.zeros((3, 3), bool)
    cells[1, 1] = True  # the centre square [1, 2] x [1, 2]
    g = OccupancyGrid(cells)
    assert g.line_of_sight((0, 2), (3, 2))  # along its top edge
    assert g.line_of_sight((1, 0), (1, 3))  # along its left edge
    assert g.line_of_sight((0, 3), (1, 2))  # ends at its corner
    assert g.line_of_sight((0, 1), (1, 0)) and g.line_of_sight((2, 3), (3, 2))
    assert not g.line_of_sight((0, 0), (3, 3))  # through the diagonal
    assert not g.line_of_sight((0, 1.5), (3, 1.5))  # through the middle
    assert not g.line_of_sight((0.5, 0.5), (1.5, 1.5))  # ends inside
    assert g.line_of_sight((0.5, 0.5), (0.5, 0.5)) and not g.line_of_sight((1.5, 1.5), (1.5, 1.5))
    assert g.line_of_sight((0, 0), (3, 0))  # along the map's border
    assert not g.line_of_sight((0, -0.1), (3, -0.1))  # outside
    # Two blocked squares touching at a corner: the segment through that point is clear.
    diag = OccupancyGrid(np.array([[False, True], [True, False]]))
    assert diag.line_of_sight((0, 2), (2, 0))
    assert not diag.line_of_sight((0, 0), (2, 2))
    assert g.line_of_sight_cells((0, 0), (0, 2)) and not g.line_of_sight_cells((0, 1), (2, 1))


# ============================================================= inflation
def brute_inflate(g: OccupancyGrid, r: float, outside: bool) -> np.ndarray:
    h, w = g.shape
    res = g.resolution
    rc = np.argwhere(np.ones((h, w), bool))
    centres = g.cell_to_world(rc)
    bc = g.cell_to_world(np.argwhere(g.cells))
    out = g.cells.copy().ravel()
    if len(bc):
        dx = np.maximum(np.abs(centres[:, None, 0] - bc[None, :, 0]) - res / 2, 0)
        dy = np.maximum(np.abs(centres[:, None, 1] - bc[None, :, 1]) - res / 2, 0)
        out |= (np.hypot(dx, dy) <= r).any(axis=1)
    if outside:
        xmin, ymin, xmax, ymax = g.bounds
        edge = np.minimum.reduce(
            [centres[:, 0] - xmin, xmax - centres[:, 0], centres[:, 1] - ymin, ymax - centres[:, 1]]
        )
        out |= edge <= r
    return out.reshape(h, w)


@pytest.mark.parametrize("outside", [False, True])
def test_inflation_matches_brute_force(outside: bool) -> None:
    rng = np.random.default_rng(3)
    for _ in range(25):
        res = float(rng.choice([1.0, 0.25, 0.05]))
        g = OccupancyGrid(random_cells(rng, 12, 14, 0.08), res)
        r = float(rng.uniform(0, 4)) * res
        got = g.inflate(r, outside_blocked=outside).cells
        assert (got == brute_inflate(g, r, outside)).all(), (res, r)
        assert (got >= g.cells).all()


def test_inflation_below_half_a_cell_changes_nothing_and_rejects_bad_radius() -> None:
    g = OccupancyGrid(np.eye(5, dtype=bool))
    assert (g.inflate(0.2).cells == g.cells).all()
    assert (g.inflate(0.2, outside_blocked=True).cells == g.cells).all()
    assert g.inflate(0.5).cells.sum() > g.cells.sum()
    for bad in (-0.1, math.inf, math.nan):
        with pytest.raises(MapError, match="radius"):
            g.inflate(bad)


# ============================================================= neighbours, connectivity
def test_neighbours_with_and_without_corner_cutting() -> None:
    cells = np.zeros((3, 3), bool)
    cells[0, 1] = True  # above the centre
    g = OccupancyGrid(cells)
    strict = {tuple(v) for v in g.neighbours((1, 1))}
    cutting = {tuple(v) for v in g.neighbours((1, 1), corner_cutting=True)}
    assert strict == {(2, 1), (1, 0), (1, 2), (2, 0), (2, 2)}
    assert cutting == strict | {(0, 0), (0, 2)}
    assert len(g.neighbours((0, 1))) == 0  # a blocked cell has none
    assert {tuple(v) for v in g.neighbours((0, 0))} == {(1, 0)}  # the map's edge


def test_neighbour_mask_matches_a_loop() -> None:
    rng = np.random.default_rng(5)
    for corner in (False, True):
        cells = random_cells(rng, 9, 7, 0.35)
        mask = neighbour_mask(cells, corner)
        h, w = cells.shape

        def free(r: int, c: int, cells: np.ndarray = cells) -> bool:
            return 0 <= r < cells.shape[0] and 0 <= c < cells.shape[1] and not cells[r, c]

        for r in range(h):
            for c in range(w):
                for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
                    ok = free(r, c) and free(r + dr, c + dc)
                    if k >= 4 and not corner:
                        ok = ok and free(r + dr, c) and free(r, c + dc)
                    assert mask[r, c, k] == ok


def bfs_labels(cells: np.ndarray, corner_cutting: bool) -> np.ndarray:
    h, w = cells.shape
    mask = neighbour_mask(cells, corner_cutting)
    labels = np.zeros((h, w), int)
    n = 0
    for r0 in range(h):
        for c0 in range(w):
            if cells[r0, c0] or labels[r0, c0]:
                continue
            n += 1
            labels[r0, c0] = n
            queue = deque([(r0, c0)])
            while queue:
                r, c = queue.popleft()
                for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
                    if mask[r, c, k] and not labels[r + dr, c + dc]:
                        labels[r + dr, c + dc] = n
                        queue.append((r + dr, c + dc))
    return labels


def same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    fa, fb = a.ravel(), b.ravel()
    if not ((fa == 0) == (fb == 0)).all():
        return False
    pairs = set(zip(fa[fa > 0].tolist(), fb[fb > 0].tolist(), strict=True))
    return len(pairs) == len(set(fa[fa > 0].tolist())) == len(set(fb[fb > 0].tolist()))


def test_connected_components_match_breadth_first_search() -> None:
    rng = np.random.default_rng(9)
    for _ in range(10):
        g = OccupancyGrid(random_cells(rng, 12, 10, 0.42))
        for corner in (False, True):
            assert same_partition(g.connected_components(corner), bfs_labels(g.cells, corner))
    diag = OccupancyGrid(np.array([[False, True], [True, False]]))
    assert diag.connected((0.5, 1.5), (1.5, 0.5), corner_cutting=True)
    assert not diag.connected((0.5, 1.5), (1.5, 0.5))


def test_check_query_errors() -> None:
    cells = np.zeros((4, 4), bool)
    cells[:, 2] = True
    g = OccupancyGrid(cells, meta=MapMeta(name="split"))
    s, goal = g.check_query((0.5, 0.5), (1.5, 3.5))
    assert np.allclose(s, (0.5, 0.5)) and np.allclose(goal, (1.5, 3.5))
    with pytest.raises(MapError, match=r"start \(-1, 0.5\) is outside the map 'split'"):
        g.check_query((-1, 0.5), (0.5, 0.5))
    with pytest.raises(MapError, match=r"goal \(2.5, 0.5\) lies in blocked cell \(3, 2\)"):
        g.check_query((0.5, 0.5), (2.5, 0.5))
    with pytest.raises(MapError, match="not connected"):
        g.check_query((0.5, 0.5), (3.5, 0.5))
    with pytest.raises(MapError, match="finite"):
        g.check_query((math.nan, 0.5), (0.5, 0.5))
    with pytest.raises(MapError, match="two finite numbers"):
        g.check_query((1, 2, 3), (0.5, 0.5))


# ============================================================= loaders: each format
def test_movingai_all_characters_and_crlf(scratch: Path) -> None:
    text = "type octile\nheight 2\nwidth 7\nmap\n.GS@OTW\n@@@....\n"
    want = np.array([[0, 0, 0, 1, 1, 1, 1], [1, 1, 1, 0, 0, 0, 0]], bool)
    assert (load_map(write(scratch / "chars.map", text)).cells == want).all()
    g = load_map(write(scratch / "crlf.map", text.replace("\n", "\r\n")))
    assert (g.cells == want).all() and g.resolution == 1.0 and g.origin == (0.0, 0.0)
    assert g.name == "crlf"


def test_01_text_with_and_without_separators(scratch: Path) -> None:
    want = np.array([[0, 1, 1], [1, 0, 0]], bool)
    texts = ["011\n100\n", "0 1 1\n1 0 0", "0,1,1\r\n1,0,0\r\n", "\n011\n100\n\n", "0;1;1\n1\t0\t0"]
    for k, text in enumerate(texts):
        g = load_map(write(scratch / f"sep{k}.txt", text))
        assert (g.cells == want).all()


def test_npy_dtypes_and_orders(scratch: Path) -> None:
    want = np.array([[0, 1, 1], [1, 0, 0]], bool)
    for k, arr in enumerate(
        [
            want,
            want.astype(np.int64),
            want.astype(np.float32),
            np.asfortranarray(want.astype(np.uint8)),
        ]
    ):
        buf = io.BytesIO()
        np.save(buf, arr)
        g = load_map(write(scratch / f"arr{k}.npy", buf.getvalue()))
        assert (g.cells == want).all()


def pgm_p2(pixels: np.ndarray, maxval: int = 255) -> str:
    h, w = pixels.shape
    rows = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels)
    return f"P2\n# a comment\n{w} {h}\n{maxval}\n{rows}\n"


def ros_yaml(image: str, **kw: object) -> str:
    doc = {
        "image": image,
        "resolution": 0.05,
        "origin": [-1.0, 2.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    doc.update(kw)
    return yaml.safe_dump({k: v for k, v in doc.items() if v is not None})


def test_ros_yaml_trinary_unknown_negate_and_origin(scratch: Path) -> None:
    pixels = np.array([[0, 254, 205], [255, 100, 50]])  # occupied, free, unknown / ...
    write(scratch / "ros" / "lab.pgm", pgm_p2(pixels))
    y = write(scratch / "ros" / "lab.yaml", ros_yaml("lab.pgm"))
    g = load_map(y)
    # p = 1 - v/255: 1.0 occ, 0.004 free, 0.196 unknown, 0 free, 0.61 unknown, 0.80 occ
    assert (g.cells == np.array([[1, 0, 1], [0, 1, 1]], bool)).all()
    assert g.resolution == 0.05 and g.origin == (-1.0, 2.0)
    free = load_map(y, unknown_as_blocked=False)
    assert (free.cells == np.array([[1, 0, 0], [0, 0, 1]], bool)).all()
    neg = load_map(write(scratch / "ros" / "neg.yaml", ros_yaml("lab.pgm", negate=1)))
    # negate: p = v/255: 0 free, 0.996 occ, 0.80 occ, 1.0 occ, 0.39 unknown, 0.196 unknown
    assert (neg.cells == np.array([[0, 1, 1], [1, 1, 1]], bool)).all()
    with pytest.raises(MapError, match="disagrees"):
        load_map(y, resolution=0.1)
    assert load_map(y, resolution=0.05).resolution == 0.05


def test_ros_yaml_with_p5_png_raw_and_scale(scratch: Path) -> None:
    pixels = np.array([[0, 254], [205, 254]], np.uint8)
    write(scratch / "ros2" / "a.pgm", formats.format_pgm(pixels))
    g = load_map(write(scratch / "ros2" / "a.yaml", ros_yaml("a.pgm", mode="trinary")))
    assert (g.cells == np.array([[1, 0], [1, 0]], bool)).all()
    # A relative image path is relative to the YAML; an absolute one works too.
    g2 = load_map(write(scratch / "elsewhere.yaml", ros_yaml(str(scratch / "ros2" / "a.pgm"))))
    assert (g2.cells == g.cells).all()
    # PNG, RGB: channels are averaged.
    rgb = np.zeros((2, 2, 3), np.uint8)
    rgb[0, 1] = 254
    rgb[1, 1] = (254, 254, 0)  # mean 169 -> p = 0.34: unknown
    Image.fromarray(rgb, "RGB").save(scratch / "ros2" / "c.png")
    g = load_map(write(scratch / "ros2" / "c.yaml", ros_yaml("c.png")), unknown_as_blocked=False)
    assert (g.cells == np.array([[1, 0], [1, 0]], bool)).all()
    # scale: transparent pixels are unknown.
    rgba = np.full((1, 2, 4), 254, np.uint8)
    rgba[..., 3] = 255
    rgba[0, 1, 3] = 0
    Image.fromarray(rgba, "RGBA").save(scratch / "ros2" / "d.png")
    g = load_map(write(scratch / "ros2" / "d.yaml", ros_yaml("d.png", mode="scale")))
    assert (g.cells == np.array([[0, 1]], bool)).all()
    g = load_map(write(scratch / "ros2" / "d2.yaml", ros_yaml("d.png", mode="trinary")))
    assert not g.cells.any()
    # raw: the value is an occupancy percentage (0 free, 100 occupied, >100 unknown).
    write(scratch / "ros2" / "r.pgm", formats.format_pgm(np.array([[0, 100, 255, 50]], np.uint8)))
    g = load_map(write(scratch / "ros2" / "r.yaml", ros_yaml("r.pgm", mode="raw")))
    assert (g.cells == np.array([[0, 1, 1, 1]], bool)).all()


def test_png_with_damaged_image_data_is_rejected(scratch: Path) -> None:
    buf = io.BytesIO()
    Image.fromarray(np.full((4, 4), 254, np.uint8), "L").save(buf, format="PNG")
    data = bytearray(buf.getvalue())
    idat = data.index(b"IDAT")
    data[idat + 6] ^= 0x10  # inside the compressed pixels; pillow does not check this CRC
    with pytest.raises(MapError, match="CRC mismatch in chunk b'IDAT'"):
        load_map(write(scratch / "idat.png", bytes(data)))
    with pytest.raises(MapError, match="unexpected bytes after the PNG"):
        load_map(write(scratch / "tail.png", buf.getvalue() + b"x"))


def test_image_alone_uses_ros_defaults(scratch: Path) -> None:
    g = load_map(
        write(scratch / "alone.pgm", formats.format_pgm(np.array([[0, 254, 205]]))), resolution=0.1
    )
    assert (g.cells == np.array([[1, 0, 1]], bool)).all() and g.resolution == 0.1
    Image.fromarray(np.array([[254, 0]], np.uint8), "L").save(scratch / "alone.png")
    assert (load_map(scratch / "alone.png").cells == np.array([[0, 1]], bool)).all()


def test_sidecar_gives_meta_and_placement(scratch: Path) -> None:
    write(scratch / "side" / "m.txt", "000\n010\n000\n")
    write(
        scratch / "side" / "m.meta.yaml",
        """
name: my_map
source: test
licence: CC0
resolution: 0.5
origin: [10, 20]
start: [10.25, 20.25]
goal: [11.25, 21.25]
tasks:
  a: {goal: [10.25, 21.25]}
  b: {start: [11.25, 20.25], goal: [10.75, 20.25]}
""",
    )
    g = load_map(scratch / "side" / "m.txt")
    assert g.resolution == 0.5 and g.origin == (10.0, 20.0)
    m = g.meta
    assert (m.name, m.source, m.licence) == ("my_map", "test", "CC0")
    assert m.start == (10.25, 20.25) and m.goal == (11.25, 21.25)
    assert m.tasks == {"a": ((10.25, 20.25), (10.25, 21.25)), "b": ((11.25, 20.25), (10.75, 20.25))}
    assert load_map(scratch / "side" / "m.txt", read_meta=False).meta == MapMeta(name="m")
    with pytest.raises(MapError, match="blocked cell"):  # the argument beats the sidecar
        load_map(scratch / "side" / "m.txt", resolution=1.0)


def test_load_by_name_and_list_maps() -> None:
    names = list_maps()
    assert {"aco_classic_20x20", "paper_env2_20x20", "paper_50x50", "indoor_lab"} <= set(names)
    assert names == sorted(names)
    g = load_map("aco_classic_20x20")
    assert g.shape == (20, 20) and g.name == "aco_classic_20x20"
    with pytest.raises(MapError, match="did you mean aco_classic_20x20"):
        load_map("aco_clasic_20x20")
    assert Path(map_io.shipped_map_path("indoor_lab")).parent == Path(SHIPPED_MAPS_DIR)


# ============================================================= loaders: bad input
BAD_FILES = [
    ("empty.map", b"", "empty"),
    ("blank.txt", b"\n \n", "empty"),
    ("short.map", b"type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "only 2 map rows"),
    ("long.map", b"type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "2 map rows follow"),
    ("width.map", b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "header says width 3"),
    ("char.map", b"type octile\nheight 1\nwidth 3\nmap\n.x.\n", "column 2: unknown character 'x'"),
    ("nomap.map", b"type octile\nheight 1\nwidth 1\n", "before its 'map' line"),
    ("type.map", b"type hex\nheight 1\nwidth 1\nmap\n.\n", "only 'octile'"),
    ("dims.map", b"type octile\nheight -1\nwidth 1\nmap\n.\n", "positive integer"),
    ("dup.map", b"type octile\nheight 1\nheight 1\nwidth 1\nmap\n.\n", "given twice"),
    ("utf.map", "type octile\nheight 1\nwidth 1\nmap\né\n".encode(), "not ASCII"),
    ("ragged.txt", b"0101\n010\n", "rows of different lengths"),
    ("digit.txt", b"0102\n0101\n", "unknown character '2'"),
    ("token.txt", b"0 1 2\n", "unknown entry '2'"),
    ("gap.txt", b"01\n\n01\n", "blank line between"),
    ("junk.npy", b"not an npy file", "not a valid .npy"),
    ("bad.suffix", b"...", "unknown map suffix '.suffix'"),
    ("noimage.yaml", b"resolution: 0.05\norigin: [0, 0, 0]\n", "no 'image' key"),
    (
        "missing.yaml",
        b"image: nowhere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
        "'nowhere.pgm' was not found",
    ),
    ("list.yaml", b"- 1\n- 2\n", "expected a YAML mapping"),
    ("syntax.yaml", b"image: [unclosed\n", "not valid YAML"),
    (
        "key.yaml",
        b"image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegat: 0\n",
        "unknown key 'negat' .did you mean 'negate'",
    ),
    ("res0.yaml", b"image: a.pgm\nresolution: 0\norigin: [0, 0, 0]\n", "positive number"),
    ("resneg.yaml", b"image: a.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n", "positive number"),
    ("resstr.yaml", b"image: a.pgm\nresolution: fine\norigin: [0, 0, 0]\n", "number of metres"),
    ("yaw.yaml", b"image: a.pgm\nresolution: 1\norigin: [0, 0, 0.5]\n", "yaw"),
    (
        "thr.yaml",
        b"image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n",
        "free_thresh <= occupied_thresh",
    ),
    ("mode.yaml", b"image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fuzzy\n", "'mode'"),
    ("trunc.pgm", b"P5\n4 4\n255\n\x00\x00", "truncated"),
    ("hdr.pgm", b"P5\n4", "truncated before the height"),
    ("maxval.pgm", b"P2\n1 1\n3\n7\n", "exceeds maxval"),
    ("count.pgm", b"P2\n2 2\n255\n1 2 3\n", "needs 4 pixel values"),
    ("p6.pgm", b"P6\n2 2\n255\n\x00\x00\x00", "cannot decode image"),
    ("magic.pgm", b"GIF89a", "cannot decode image"),
    ("junk.png", b"\x89PNG\r\n\x1a\nnot really", "truncated PNG"),
    ("crc.png", b"\x89PNG\r\n\x1a\n\x00\x00\x00\x00IEND\x00\x00\x00\x00", "CRC mismatch"),
]


@pytest.mark.parametrize("name,data,message", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_files_raise_map_error_naming_file_and_problem(
    scratch: Path, name: str, data: bytes, message: str
) -> None:
    path = write(scratch / "bad" / name, data)
    write(scratch / "bad" / "a.pgm", formats.format_pgm(np.zeros((2, 2), np.uint8)))
    with pytest.raises(MapError, match=message) as err:
        load_map(path)
    assert name in str(err.value)


def test_bad_npy_contents(scratch: Path) -> None:
    cases = {
        "vals.npy": (np.array([[0, 2]]), "0 .free. or 1 .obstacle.; found 2 at \\[0, 1\\]"),
        "nan.npy": (np.array([[0.0, np.nan]]), "found nan"),
        "one_d.npy": (np.zeros(3), "2-D"),
        "empty.npy": (np.zeros((0, 3)), "non-empty"),
        "str.npy": (np.array([["a"]]), "dtype"),
    }
    for name, (arr, message) in cases.items():
        buf = io.BytesIO()
        np.save(buf, arr)
        with pytest.raises(MapError, match=message):
            load_map(write(scratch / "npy" / name, buf.getvalue()))
        with pytest.raises(MapError):
            load_map(write(scratch / "npy" / ("t" + name), buf.getvalue()[:-1]))
    buf = io.BytesIO()
    np.save(buf, np.zeros((3, 3), np.int64))
    with pytest.raises(MapError, match="truncated: shape .3, 3. of int64 needs 72 data bytes"):
        load_map(write(scratch / "npy" / "short.npy", buf.getvalue()[:-8]))
    with pytest.raises(MapError, match="8 unexpected bytes after the array"):
        load_map(write(scratch / "npy" / "long.npy", buf.getvalue() + bytes(8)))
    buf = io.BytesIO()
    np.save(buf, np.array([[None]], dtype=object), allow_pickle=True)
    with pytest.raises(MapError, match="dtype object"):
        load_map(write(scratch / "npy" / "obj.npy", buf.getvalue()))


def test_bad_paths_and_arguments(scratch: Path) -> None:
    with pytest.raises(MapError, match="no such map file"):
        load_map(scratch / "absent.map")
    with pytest.raises(MapError, match="is a directory"):
        load_map(scratch)
    with pytest.raises(MapError, match="expected a path"):
        load_map(42)  # type: ignore[arg-type]
    ok = write(scratch / "ok.txt", "00\n")
    for bad in (0, -1.0, math.nan, math.inf, "1", True):
        with pytest.raises(MapError, match="resolution"):
            load_map(ok, resolution=bad)  # type: ignore[arg-type]
    with pytest.raises(MapError, match="metadata sidecar"):
        load_map(write(scratch / "ok.meta.yaml", "name: ok\n"))
    with pytest.raises(MapError, match="cannot save to suffix '.bmp'"):
        save_map(load_map(ok), scratch / "out.bmp")


BAD_SIDECARS = [
    ("name: [1]\n", "'name' must be a string"),
    ("licence: MIT\nlicense: MIT\n", "unknown key 'license' .did you mean 'licence'"),
    ("start: [0.5]\n", "start must be a list of two numbers"),
    ("start: [0.5, .nan]\n", "must be finite"),
    ("start: [5.5, 0.5]\n", "start .5.5, 0.5. is outside the map"),
    ("goal: [1.5, 1.5]\n", "goal .1.5, 1.5. lies in blocked cell .1, 1."),
    ("resolution: 0\n", "positive number"),
    ("origin: [0, 0, 0]\n", "origin must be a list of two numbers"),
    ("tasks: [1, 2]\n", "'tasks' must map"),
    ("tasks:\n  t: {goal: [0.5, 0.5]}\n", "no 'start' and the map has no default start"),
    ("tasks:\n  t: {start: [0.5, 0.5]}\n", "has no 'goal'"),
    ("tasks:\n  t: {start: [0.5, 0.5], goal: [1.5, 1.5]}\n", "tasks.t.goal"),
    ("tasks:\n  t: {start: [0.5, 0.5], goal: [0.5, 2.5], via: 1}\n", "unknown key 'via'"),
    ("[unclosed\n", "not valid YAML"),
]


@pytest.mark.parametrize("text,message", BAD_SIDECARS)
def test_bad_sidecars(scratch: Path, text: str, message: str) -> None:
    write(scratch / "sc" / "m.txt", "000\n010\n000\n")
    write(scratch / "sc" / "m.meta.yaml", text)
    with pytest.raises(MapError, match=message) as err:
        load_map(scratch / "sc" / "m.txt")
    assert "m.meta.yaml" in str(err.value)


def test_ros_yaml_refuses_sidecar_placement(scratch: Path) -> None:
    write(scratch / "rp" / "a.pgm", formats.format_pgm(np.full((2, 2), 254, np.uint8)))
    write(scratch / "rp" / "a.yaml", ros_yaml("a.pgm"))
    write(scratch / "rp" / "a.meta.yaml", "resolution: 1.0\n")
    with pytest.raises(MapError, match="only for formats that store none"):
        load_map(scratch / "rp" / "a.yaml")


# ============================================================= property tests
@st.composite
def grids(draw: st.DrawFn) -> OccupancyGrid:
    h = draw(st.integers(1, 9))
    w = draw(st.integers(1, 9))
    flat = draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))
    cells = np.array(flat, bool).reshape(h, w)
    res = draw(st.floats(1e-3, 1e3, allow_nan=False, allow_infinity=False))
    origin = tuple(draw(st.floats(-1e4, 1e4, allow_nan=False)) for _ in range(2))
    g = OccupancyGrid(cells, res, origin)
    free = np.argwhere(~cells)
    start = goal = None
    tasks = {}
    if len(free):
        pick = [free[draw(st.integers(0, len(free) - 1))] for _ in range(2)]
        start, goal = (tuple(float(v) for v in g.cell_to_world(p)) for p in pick)
        tasks = {"t": (goal, start)}
    meta = MapMeta(
        name=draw(st.sampled_from(["", "x", "a b"])),
        source="s: x",
        licence="MIT",
        start=start,
        goal=goal,
        tasks=tasks,
    )
    return OccupancyGrid(cells, res, origin, meta)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(g=grids(), fmt=st.sampled_from(FORMATS))
def test_round_trip_every_format(scratch: Path, g: OccupancyGrid, fmt: str) -> None:
    path = scratch / "rt" / f"rt_{fmt[1:]}{fmt}"
    path.parent.mkdir(exist_ok=True)
    save_map(g, path)
    back = load_map(path)
    assert (back.cells == g.cells).all()
    assert back.resolution == g.resolution
    assert back.origin == g.origin
    assert back.meta.start == g.meta.start and back.meta.goal == g.meta.goal
    assert back.meta.tasks == g.meta.tasks
    assert back.meta.name == (g.meta.name or path.stem)
    assert (back.meta.source, back.meta.licence) == (g.meta.source, g.meta.licence)
    if fmt == ".yaml":  # the ROS YAML stores the placement itself, not the sidecar
        assert "resolution" not in yaml.safe_load(map_io.meta_path(path).read_text())
    bare = load_map(path, read_meta=False, resolution=g.resolution)
    assert (bare.cells == g.cells).all()


def reference_01(data: bytes) -> np.ndarray | None:
    """An independent parse of 0/1 text, or None if it is not one."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        return None
    rows = [line.strip(" \t\r\x0b\x0c") for line in text.replace("\r\n", "\n").split("\n")]
    while rows and not rows[-1]:
        rows.pop()
    while rows and not rows[0]:
        rows.pop(0)
    parsed = []
    for line in rows:
        digits = [ch for ch in line if ch in "01"]
        if not digits or any(ch not in "01 \t,;\x0b\x0c\r" for ch in line):
            return None
        if any(ch in "01" and nxt in "01" for ch, nxt in zip(line, line[1:], strict=False)) and any(
            ch in " \t,;\x0b\x0c" for ch in line
        ):
            return None  # "01 1" mixes styles: not a matrix the loader accepts
        parsed.append(digits)
    if not parsed or len({len(r) for r in parsed}) != 1:
        return None
    return np.array(parsed) == "1"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.binary(max_size=300), fmt=st.sampled_from(FORMATS + (".yml",)))
@example(data=b",", fmt=".txt")  # found by the random search: a row of separators only
def test_random_bytes_give_map_error_or_a_correct_map(scratch: Path, data: bytes, fmt: str) -> None:
    path = write(scratch / "fuzz" / f"f{fmt}", data)
    try:
        g = load_map(path)
    except MapError as err:
        assert str(path) in str(err)
        return
    # Random bytes rarely form a valid file; when they do, the result must be right.
    if fmt == ".txt":
        want = reference_01(data)
        assert want is not None and (g.cells == want).all()
    else:
        assert fmt == ".map" and b"octile" in data.lower() and b"map" in data.lower()


@st.composite
def mutated(draw: st.DrawFn) -> tuple[str, bytes]:
    fmt = draw(st.sampled_from(FORMATS))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    cells = rng.random((int(rng.integers(1, 7)), int(rng.integers(1, 7)))) < 0.4
    buf = {
        ".map": formats.format_movingai(cells),
        ".txt": formats.format_01(cells),
        ".pgm": formats.format_pgm(np.where(cells, 0, 254)),
    }
    if fmt == ".npy":
        b = io.BytesIO()
        np.save(b, cells.astype(np.int64))
        buf[fmt] = b.getvalue()
    elif fmt == ".png":
        b = io.BytesIO()
        Image.fromarray(np.where(cells, 0, 254).astype(np.uint8), "L").save(b, format="PNG")
        buf[fmt] = b.getvalue()
    elif fmt == ".yaml":
        buf[fmt] = ros_yaml("ok.pgm").encode()
    data = bytearray(buf[fmt])
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "delete", "insert", "truncate"]))
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[pos] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 8))]
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        else:
            del data[pos:]
    return fmt, bytes(data)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=mutated())
def test_damaged_files_give_map_error_or_a_map(scratch: Path, case: tuple[str, bytes]) -> None:
    fmt, data = case
    write(scratch / "mut" / "ok.pgm", formats.format_pgm(np.full((2, 3), 254, np.uint8)))
    path = write(scratch / "mut" / f"m{fmt}", data)
    try:
        g = load_map(path)
    except MapError as err:
        assert str(path) in str(err)
        return
    assert isinstance(g, OccupancyGrid) and g.cells.dtype == bool


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cut=st.integers(0, 10_000), fmt=st.sampled_from([".map", ".npy", ".pgm"]))
def test_truncated_files_are_always_rejected(scratch: Path, cut: int, fmt: str) -> None:
    cells = np.random.default_rng(cut).random((5, 4)) < 0.5
    path = scratch / "trunc" / f"t{fmt}"
    path.parent.mkdir(exist_ok=True)
    save_map(OccupancyGrid(cells), path, write_meta=False)
    data = path.read_bytes()
    # Dropping only a trailing newline leaves a valid text map; cut at least 2 bytes.
    keep = cut % (len(data) - 1)
    write(path, data[:keep])
    with pytest.raises(MapError):
        load_map(path)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.binary(max_size=200))
def test_random_sidecar_bytes_give_map_error(scratch: Path, data: bytes) -> None:
    write(scratch / "rs" / "m.txt", "00\n00\n")
    write(scratch / "rs" / "m.meta.yaml", data)
    try:
        g = load_map(scratch / "rs" / "m.txt")
    except MapError as err:
        assert "m.meta.yaml" in str(err)
        return
    # Only an empty document, or one that happens to set valid keys, gets through.
    doc = yaml.safe_load(data) if data.strip() else None
    assert doc is None or isinstance(doc, dict), doc
    assert g.shape == (2, 2)


# ============================================================= shipped maps
@pytest.mark.parametrize("name", list_maps())
def test_every_shipped_map_loads_with_a_valid_default_task(name: str) -> None:
    g = load_map(name)
    m = g.meta
    assert m.name == name and m.source and m.licence
    assert m.start is not None and m.goal is not None
    if name == "aco_classic_20x20":
        g.check_query(m.start, m.goal)  # the ACO literature's task on the raw map
    else:
        g.inflate(0.2).check_query(m.start, m.goal)
        g.inflate(0.2, outside_blocked=True).check_query(m.start, m.goal)
    for task, (s, goal) in m.tasks.items():
        g.inflate(0.2).check_query(s, goal, what=task)


def test_aco_classic_is_the_benchmark_matrix_with_its_task() -> None:
    g = load_map("aco_classic_20x20")
    assert g.cells.sum() == 118  # aco_ground_truth.csv: n_obstacle_cells
    assert tuple(g.world_to_cell(g.meta.start)) == (0, 0)
    assert tuple(g.world_to_cell(g.meta.goal)) == (19, 19)


def test_paper_env2_has_the_dwa_failure_mode_features() -> None:
    from iacodwa_gym.maps.generators import corridor_connected

    g = load_map("paper_env2_20x20")
    m = g.meta
    assert g.shape == (20, 20) and m.start == (2.5, 0.5)
    assert m.tasks["detour"][1] == (17.5, 11.5)
    near = m.tasks["goal_near_obstacle"][1]
    assert near == (9.5, 12.5)
    r, c = g.world_to_cell(near)
    assert any(g.cells[r + dr, c + dc] for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)))
    labels = g.connected_components()
    assert labels.max() == 1  # one free region
    from scipy import ndimage

    blocks, n = ndimage.label(g.cells)
    assert n >= 5
    # Gaps of at least two cells between the blocks: dilating each block by one cell (8-way)
    # never touches another block.
    for k in range(1, n + 1):
        grown = ndimage.binary_dilation(blocks == k, np.ones((3, 3), bool), iterations=2)
        assert not (grown & (blocks > 0) & (blocks != k)).any(), k
    for _, (s, goal) in m.tasks.items():
        assert corridor_connected(g, s, goal, 2)


def test_paper_50x50_is_reproducible_and_robot_sized() -> None:
    from iacodwa_gym.maps.generators import corridor_connected
    from iacodwa_gym.maps.shipped import paper_50x50_map

    g = load_map("paper_50x50")
    assert g.shape == (50, 50)
    assert (g.meta.start, g.meta.goal) == ((3.5, 0.5), (47.5, 45.5))
    assert corridor_connected(g.inflate(0.2), g.meta.start, g.meta.goal, 2)
    assert 0.15 < g.cells.mean() < 0.4
    assert (paper_50x50_map().cells == g.cells).all()


def test_indoor_lab_is_a_ros_map_reproducible_from_its_seed(tmp_path: Path) -> None:
    from iacodwa_gym.maps.shipped import write_indoor_lab

    g = load_map("indoor_lab")
    assert g.resolution == 0.05 and g.origin == (0.0, 0.0)
    assert 7.9 < g.size_m[0] < 9.0 and 5.9 < g.size_m[1] < 7.0
    doc = yaml.safe_load((Path(SHIPPED_MAPS_DIR) / "indoor_lab.yaml").read_text())
    assert doc["image"] == "indoor_lab.pgm" and doc["mode"] == "trinary"
    unknown_free = load_map("indoor_lab", unknown_as_blocked=False)
    assert unknown_free.cells.sum() < g.cells.sum()  # it has unknown pixels
    write_indoor_lab(tmp_path)
    for name in ("indoor_lab.pgm", "indoor_lab.yaml", "indoor_lab.meta.yaml"):
        assert (tmp_path / name).read_bytes() == (Path(SHIPPED_MAPS_DIR) / name).read_bytes()


def test_render_script_check_passes_and_renders(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "render_maps.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    sys.path.insert(0, str(REPO / "scripts"))
    try:
        import render_maps
    finally:
        sys.path.pop(0)
    png = tmp_path / "x.png"
    render_maps.render(load_map("paper_env2_20x20"), png)
    assert Image.open(png).size[0] > 100
    table = render_maps.catalogue(["aco_classic_20x20"])
    assert "| `aco_classic_20x20` | `aco_classic_20x20.txt` | 20 x 20 | 1 m |" in table


# ============================================================= third-party benchmark files
@needs_shared
def test_moving_ai_maps_agree_with_their_scenarios() -> None:
    for mp in sorted((BENCH / "movingai").glob("*/*.map")):
        scen = [p for p in mp.parent.glob(mp.stem + "*.scen")][0]
        g = load_map(mp)
        for line in scen.read_text().splitlines()[1:40]:
            f = line.split("\t")
            assert (int(f[2]), int(f[3])) == (g.width, g.height)
            for x, y in ((int(f[4]), int(f[5])), (int(f[6]), int(f[7]))):
                assert not g.cells[y, x]  # scenario (x = column, y = first-line row) is free


@needs_shared
def test_barn_yaml_and_npy_agree() -> None:
    r, c = np.meshgrid(range(30), range(30), indexing="ij")
    for i in (0, 6, 150, 294):
        y = load_map(BENCH / "barn" / "map_files" / f"yaml_{i}.yaml")
        assert y.shape == (66, 30) and y.resolution == 0.15 and y.origin == (-4.5, 0.0)
        grid = load_map(BENCH / "barn" / "grid_files" / f"grid_{i}.npy", resolution=0.15)
        assert grid.shape == (30, 30)
        # BARN README: pixel column = r, pixel row from the bottom = c + 33.
        assert (y.cells[32 - c, r] == grid.cells).all()


@needs_shared
def test_aco_benchmark_maps_load() -> None:
    import csv

    with (BENCH / "aco" / "aco_ground_truth.csv").open() as f:
        for row in csv.DictReader(f):
            g = load_map(BENCH / "aco" / row["file"])
            assert g.shape == (int(row["rows"]), int(row["cols"]))
            assert g.cells.sum() == int(row["n_obstacle_cells"])


def test_line_of_sight_along_a_shared_edge_of_two_blocked_cells_is_blocked() -> None:
    cells = np.zeros((4, 4), bool)
    cells[1, 1] = cells[1, 2] = True  # a wall x in [1, 3], y in [2, 3]
    cells[2, 0] = cells[3, 0] = True  # a wall against the map's left edge, y in [0, 2]
    g = OccupancyGrid(cells)
    assert not g.line_of_sight((2, 2.1), (2, 2.9))  # inside the wall, on the line x = 2
    assert not g.line_of_sight((2, 1.5), (2, 3.5))
    assert g.line_of_sight((0.5, 3), (3.5, 3))  # grazes the wall's top face
    assert g.line_of_sight((1, 0.5), (1, 1.9))  # runs along the left wall's face
    assert not g.line_of_sight((0, 0.5), (0, 1.5))  # on the map edge, against a blocked cell
    assert g.line_of_sight((0, 2.5), (0, 3.5))  # on the map edge, beside free cells
