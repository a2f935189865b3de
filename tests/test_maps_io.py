"""Map files (:mod:`iacodwa_gym.maps.io`): every loader and saver, sidecars, the errors
naming the file and the problem, random and damaged files, and the third-party benchmark
files (Moving AI, BARN, the ACO matrices)."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from PIL import Image

from iacodwa_gym.maps import MapError, MapMeta, OccupancyGrid, formats, load_map, save_map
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


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("maps")


# ============================================================= loaders: each format
def test_first_text_line_is_the_top_row(scratch: Path) -> None:
    g = load_map(write(scratch / "orient.txt", "10\n00\n"))
    assert g.is_blocked((0.5, 1.5)) and not g.is_blocked((0.5, 0.5))
    g = load_map(write(scratch / "orient.map", "type octile\nheight 2\nwidth 2\nmap\n.@\n..\n"))
    assert g.is_blocked((1.5, 1.5)) and not g.is_blocked((1.5, 0.5))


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


# ============================================================= errors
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


# ============================================================= properties: round trips, fuzzing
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


# ============================================================= bounded, hostile input (#14)
def _png_bytes(width: int, height: int, idat: bytes) -> bytes:
    import struct
    import zlib

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)  # 8-bit greyscale
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def test_huge_png_is_refused_from_its_header_before_decoding(scratch: Path) -> None:
    import time
    import zlib

    n = 13_000
    # one row of pixels compressed, repeated: ~13000 rows of zeros compress to ~170 KB
    idat = zlib.compress(b"\x00" * (n + 1) * n, 9)
    data = _png_bytes(n, n, idat)
    assert len(data) < 400_000
    path = write(scratch / "big" / "huge.png", data)
    t0 = time.perf_counter()
    with pytest.raises(MapError, match=r"huge\.png: 13000x13000 cells is more than the limit"):
        load_map(path)
    assert time.perf_counter() - t0 < 1.0  # refused from the header, nothing decoded
    assert n * n > formats.MAX_CELLS


def test_ros_yaml_resolution_written_as_5e_2_is_0_05(scratch: Path) -> None:
    write(scratch / "r5" / "m.pgm", formats.format_pgm(np.full((2, 3), 254, np.uint8)))
    text = ros_yaml("m.pgm").replace("resolution: 0.05", "resolution: 5e-2")
    assert yaml.safe_load(text)["resolution"] == "5e-2"  # YAML 1.1 reads a string
    g = load_map(write(scratch / "r5" / "m.yaml", text))
    assert g.resolution == 0.05
    bad = ros_yaml("m.pgm").replace("resolution: 0.05", "resolution: fine")
    with pytest.raises(MapError, match=r"m\.yaml: resolution must be a number"):
        load_map(write(scratch / "r5" / "m.yaml", bad))


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-1", "x"])
def test_scen_with_nan_or_inf_optimal_length_names_file_and_line(scratch: Path, value: str) -> None:
    good = "0\tm.map\t4\t4\t0\t0\t1\t1\t1.41421356"
    path = write(scratch / "scen" / "s.scen", f"version 1\n{good}\n{good[:-10]}{value}\n")
    with pytest.raises(MapError, match=r"s\.scen:3: the optimal length must be a finite number"):
        map_io.read_scen(path)


def test_scen_with_huge_or_binary_numbers_is_a_map_error(scratch: Path) -> None:
    path = write(
        scratch / "scen" / "h.scen", "version 1\n0\tm.map\t4\t4\t" + "9" * 5000 + "\t0\t1\t1\t1\n"
    )
    with pytest.raises(MapError, match=r"h\.scen:2: .*integers"):
        map_io.read_scen(path)
    with pytest.raises(MapError, match=r"b\.scen: not a text file"):
        map_io.read_scen(write(scratch / "scen" / "b.scen", b"\xff\xfe\x00"))


_SCEN_TOKEN = st.one_of(
    st.integers(-5, 10**12).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=12),
    st.sampled_from(["nan", "inf", "m.map", "version 1", "9" * 5000]),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    lines=st.lists(st.lists(_SCEN_TOKEN, min_size=0, max_size=10), max_size=8),
    sep=st.sampled_from(["\t", " "]),
    raw=st.binary(max_size=2000),
)
def test_fuzz_scen_gives_map_error_naming_the_file_or_scenarios(
    scratch: Path, lines: list[list[str]], sep: str, raw: bytes
) -> None:
    text = "\n".join(sep.join(t) for t in lines)
    for data in (text.encode("utf-8", "surrogatepass"), raw):
        path = write(scratch / "fz" / "f.scen", data)
        try:
            out = map_io.read_scen(path)
        except MapError as err:
            assert str(path) in str(err)
            continue
        assert all(math.isfinite(s.optimal_length) for s in out)


_YAML_VALUE = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(10**30), 10**30),
        st.floats(),
        st.text(max_size=20),
        st.sampled_from(["5e-2", "1e999", "nan", "m.pgm", "-0.5"]),
    ),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=12,
)
_ROS_FUZZ_KEYS = (
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
)
_META_FUZZ_KEYS = ("name", "source", "licence", "start", "goal", "tasks", "resolution", "origin")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    doc=st.dictionaries(st.sampled_from(_ROS_FUZZ_KEYS + ("junk",)), _YAML_VALUE, max_size=8),
    base=st.booleans(),
)
def test_fuzz_ros_yaml_documents(scratch: Path, doc: dict, base: bool) -> None:
    write(scratch / "fy" / "m.pgm", formats.format_pgm(np.full((2, 3), 254, np.uint8)))
    full = (yaml.safe_load(ros_yaml("m.pgm")) if base else {}) | doc
    path = write(scratch / "fy" / "f.yaml", yaml.safe_dump(full))
    try:
        g = load_map(path)
    except MapError as err:
        assert str(path) in str(err)
        return
    assert isinstance(g, OccupancyGrid) and math.isfinite(g.resolution) and g.resolution > 0


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=st.dictionaries(st.sampled_from(_META_FUZZ_KEYS + ("junk",)), _YAML_VALUE, max_size=8))
def test_fuzz_sidecar_documents(scratch: Path, doc: dict) -> None:
    write(scratch / "fs" / "m.txt", "000\n000\n")
    write(scratch / "fs" / "m.meta.yaml", yaml.safe_dump(doc))
    try:
        g = load_map(scratch / "fs" / "m.txt")
    except MapError as err:
        assert "m.meta.yaml" in str(err)
        return
    assert g.shape == (2, 3)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.binary(min_size=300, max_size=4000), fmt=st.sampled_from(FORMATS + (".meta.yaml",)))
def test_fuzz_every_loader_with_kilobytes(scratch: Path, data: bytes, fmt: str) -> None:
    if fmt == ".meta.yaml":
        write(scratch / "fk" / "s.txt", "00\n00\n")
        write(scratch / "fk" / "s.meta.yaml", data)
        path, name = scratch / "fk" / "s.txt", "s.meta.yaml"
    else:
        path = write(scratch / "fk" / f"k{fmt}", data)
        name = str(path)
    try:
        g = load_map(path)
    except MapError as err:
        assert name in str(err)
        return
    assert isinstance(g, OccupancyGrid)
