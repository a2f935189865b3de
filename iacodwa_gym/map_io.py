"""Map files: loaders, savers, metadata sidecars and the shipped-map catalogue.

``load_map`` and ``save_map`` dispatch on the file suffix:

========================  ===============================================================
suffix                    format
========================  ===============================================================
``.map``                  Moving AI grid (``type octile``, ``height``, ``width``, ``map``)
``.txt``                  plain 0/1 matrix (ACO literature), first line = top row
``.yaml`` / ``.yml``      ROS map_server YAML + its image (PGM P5/P2, PNG, ...)
``.pgm`` / ``.png``       a map image alone, read with the ROS default thresholds
``.npy``                  NumPy array, 1 = obstacle (BARN format)
========================  ===============================================================

Formats that store no cell size (all but ROS YAML) load with 1 m cells and origin (0, 0)
unless the metadata sidecar or the ``resolution`` argument says otherwise.

A map ``foo.<suffix>`` may have a metadata sidecar ``foo.meta.yaml`` next to it (name,
source, licence, default start/goal in metres, named tasks; see ``docs/MAPS.md``). A shipped
map is such a pair in :data:`iacodwa_gym.maps.SHIPPED_MAPS_DIR` and loads by name:
``load_map("aco_classic_20x20")``.

Every problem with a file raises :class:`~iacodwa_gym.maps.MapError` naming the file.
"""

from __future__ import annotations

import difflib
import io
import math
import os
import re
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from iacodwa_gym import maps as _maps
from iacodwa_gym.maps import MapError, MapMeta, OccupancyGrid

PathLike = str | os.PathLike

META_SUFFIX = ".meta.yaml"
# Order of preference when a shipped map name matches several files.
MAP_SUFFIXES = (".yaml", ".yml", ".map", ".txt", ".npy", ".pgm", ".png")
MAX_FILE_BYTES = 512 * 2**20  # refuse to read anything bigger (a map is far smaller)
MAX_CELLS = 100_000_000

# ROS map_saver's defaults, used for images loaded alone and for keys a YAML leaves out.
ROS_DEFAULT_OCCUPIED_THRESH = 0.65
ROS_DEFAULT_FREE_THRESH = 0.196
ROS_MODES = ("trinary", "scale", "raw")
# Pixel values written by save_map (as ROS map_saver does: 0 occupied, 254 free).
_PGM_OCCUPIED = 0
_PGM_FREE = 254

MOVINGAI_FREE = ".GS"
MOVINGAI_BLOCKED = "@OTW"

_ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
_META_KEYS = ("name", "source", "licence", "start", "goal", "tasks", "resolution", "origin")
_TASK_KEYS = ("start", "goal")

# Moving AI character table: 0 free, 1 blocked, 2 not allowed.
_MOVINGAI_LUT = np.full(256, 2, dtype=np.uint8)
for _ch in MOVINGAI_FREE:
    _MOVINGAI_LUT[ord(_ch)] = 0
for _ch in MOVINGAI_BLOCKED:
    _MOVINGAI_LUT[ord(_ch)] = 1


# ===================================================================== public API
def load_map(
    path_or_name: PathLike,
    resolution: float | None = None,
    *,
    unknown_as_blocked: bool = True,
    read_meta: bool = True,
) -> OccupancyGrid:
    """Load a map file, or a shipped map by name.

    Args:
        path_or_name: a file path (the suffix picks the format), or the name of a shipped map
            (see :func:`list_maps`).
        resolution: cell side in metres for formats that store none (Moving AI, 0/1 text,
            ``.npy``, a bare image); it overrides the sidecar's. Default: the sidecar's, else
            1 m. For a ROS YAML it must agree with the file's ``resolution`` if given.
        unknown_as_blocked: ROS maps only: treat unknown cells (between the thresholds, or
            transparent in ``scale`` mode) as blocked (default) or as free.
        read_meta: read the ``<stem>.meta.yaml`` sidecar if there is one.

    Returns:
        The grid, with ``meta`` from the sidecar (or just ``name`` = the file's stem).

    Raises:
        MapError: naming the file and the problem (missing, empty, truncated, malformed,
            unknown suffix, inconsistent header, bad sidecar, ...).
    """
    path = resolve_map_path(path_or_name)
    if resolution is not None:
        resolution = _check_resolution(resolution, "load_map: resolution")
    suffix = path.suffix.lower()
    loader = _LOADERS.get(suffix)
    if loader is None:
        raise MapError(
            f"{path}: unknown map suffix {path.suffix!r}; known: {', '.join(sorted(_LOADERS))}"
        )
    cells, file_res, file_origin = loader(path, unknown_as_blocked)

    sidecar = meta_path(path)
    fields: dict[str, Any] = {}
    if read_meta and sidecar.is_file():
        fields = _read_sidecar(sidecar)
    if file_res is not None:
        for key in ("resolution", "origin"):
            if key in fields:
                raise MapError(
                    f"{sidecar}: '{key}' is only for formats that store none; {path.name}"
                    f" already gives {key} {file_res if key == 'resolution' else file_origin}"
                )
        if resolution is not None and not math.isclose(resolution, file_res, rel_tol=1e-12):
            raise MapError(
                f"{path}: load_map(resolution={resolution:g}) disagrees with the file's"
                f" resolution {file_res:g}"
            )
        res, origin = file_res, file_origin
    else:
        res = resolution if resolution is not None else fields.get("resolution", 1.0)
        origin = fields.get("origin", (0.0, 0.0))
    grid = OccupancyGrid(cells, res, origin)
    meta = _meta_from_fields(fields, grid, default_name=_stem(path), where=str(sidecar))
    return OccupancyGrid(grid.cells, grid.resolution, grid.origin, meta)


def save_map(grid: OccupancyGrid, path: PathLike, *, write_meta: bool = True) -> Path:
    """Write a grid in the format its suffix names (see :func:`load_map`).

    ``.yaml`` writes the YAML and a ``<stem>.pgm`` image beside it (0 = occupied,
    254 = free, ``negate: 0``, ROS default thresholds, ``mode: trinary``).

    Args:
        grid: the map.
        path: destination; its suffix picks the format.
        write_meta: also write the ``<stem>.meta.yaml`` sidecar with ``grid.meta``, and for
            formats that store no cell size, the resolution and origin; without it those
            two are lost for such formats (an existing sidecar is left as it is).

    Returns:
        The path of the map file written.

    Raises:
        MapError: unknown suffix, or a file that cannot be written.
    """
    if not isinstance(grid, OccupancyGrid):
        raise MapError(f"save_map: expected an OccupancyGrid, got {type(grid).__name__}")
    path = Path(path)
    suffix = path.suffix.lower()
    if path.name.lower().endswith(META_SUFFIX):
        raise MapError(f"{path}: '{META_SUFFIX}' names a metadata sidecar, not a map file")
    writer = _WRITERS.get(suffix)
    if writer is None:
        raise MapError(
            f"{path}: cannot save to suffix {path.suffix!r}; known: {', '.join(sorted(_WRITERS))}"
        )
    try:
        stores_placement = writer(grid, path)
        if write_meta:
            placement = not stores_placement
            save_meta(
                grid.meta,
                meta_path(path),
                resolution=grid.resolution if placement else None,
                origin=grid.origin if placement else None,
            )
    except OSError as err:
        raise MapError(f"{path}: cannot write: {err}") from err
    return path


def list_maps() -> list[str]:
    """Names of the shipped maps (each a map file with a ``.meta.yaml`` sidecar), sorted."""
    return sorted(_shipped_index())


def shipped_map_path(name: str) -> Path:
    """Path of the map file of a shipped map.

    Raises:
        MapError: no shipped map has that name (the message lists them).
    """
    index = _shipped_index()
    if name not in index:
        close = difflib.get_close_matches(name, list(index), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise MapError(
            f"no map file or shipped map named {name!r}{hint} (shipped maps:"
            f" {', '.join(sorted(index)) or 'none'}; folder {_maps.SHIPPED_MAPS_DIR})"
        )
    return index[name]


def resolve_map_path(path_or_name: PathLike) -> Path:
    """The file ``load_map`` would read for ``path_or_name`` (a path or a shipped map's name).

    Raises:
        MapError: the argument is no path, the file is missing, or it is a directory.
    """
    if not isinstance(path_or_name, (str, os.PathLike)):
        raise MapError(
            f"load_map: expected a path or a shipped map name, got {type(path_or_name).__name__}"
        )
    text = os.fspath(path_or_name)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if text == "":
        raise MapError("load_map: empty path")
    path = Path(text)
    if path.is_file():
        return path
    bare = "/" not in text and os.sep not in text and path.suffix.lower() not in _LOADERS
    if bare:
        return shipped_map_path(text)
    if path.is_dir():
        raise MapError(f"{path}: is a directory, not a map file")
    if path.name.lower().endswith(META_SUFFIX):
        raise MapError(f"{path}: '{META_SUFFIX}' names a metadata sidecar; load the map file")
    raise MapError(f"{path}: no such map file")


def meta_path(map_path: PathLike) -> Path:
    """The sidecar path of a map file: ``foo.map`` -> ``foo.meta.yaml``."""
    p = Path(map_path)
    return p.with_name(_stem(p) + META_SUFFIX)


# ===================================================================== shipped maps
def _shipped_index() -> dict[str, Path]:
    folder = Path(_maps.SHIPPED_MAPS_DIR)
    index: dict[str, Path] = {}
    if not folder.is_dir():
        return index
    for sidecar in folder.glob("*" + META_SUFFIX):
        name = sidecar.name[: -len(META_SUFFIX)]
        for suffix in MAP_SUFFIXES:
            candidate = folder / (name + suffix)
            if candidate.is_file():
                index[name] = candidate
                break
    return index


def _stem(path: Path) -> str:
    name = path.name
    if name.lower().endswith(META_SUFFIX):
        return name[: -len(META_SUFFIX)]
    return path.stem


# ===================================================================== reading helpers
def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise MapError(f"{path}: {size} bytes is too large for a map file")
        data = path.read_bytes()
    except OSError as err:
        raise MapError(f"{path}: cannot read: {err}") from err
    if not data.strip():
        raise MapError(f"{path}: file is empty")
    return data


def _ascii_lines(data: bytes, where: str) -> list[str]:
    """Decode ASCII text and split it into lines (LF or CRLF)."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as err:
        raise MapError(
            f"{where}: not ASCII text (byte 0x{data[err.start]:02x} at offset {err.start})"
        ) from None
    lines = text.split("\n")
    return [line[:-1] if line.endswith("\r") else line for line in lines]


def _bad_char(line: str, allowed: str, where: str, line_no: int) -> MapError:
    for col, ch in enumerate(line):
        if ch not in allowed:
            return MapError(
                f"{where}: line {line_no}, column {col + 1}: unknown character {ch!r}"
                f" (allowed: {' '.join(repr(a) for a in allowed)})"
            )
    return MapError(f"{where}: line {line_no}: unknown character")  # pragma: no cover


def _check_size(rows: int, cols: int, where: str) -> None:
    if rows * cols > MAX_CELLS:
        raise MapError(f"{where}: {rows}x{cols} cells is more than the limit of {MAX_CELLS}")


def _check_resolution(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MapError(f"{what} must be a number of metres, got {value!r}")
    res = float(value)
    if not math.isfinite(res) or res <= 0:
        raise MapError(f"{what} must be a positive number of metres, got {value!r}")
    return res


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise MapError(f"{what} must be finite, got {value!r}")
    return v


def _point(value: Any, what: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise MapError(f"{what} must be a list of two numbers [x, y] in metres, got {value!r}")
    return (_number(value[0], what), _number(value[1], what))


def _read_yaml(path: Path) -> dict[str, Any]:
    data = _read_bytes(path)
    try:
        doc = yaml.safe_load(data)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as err:
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise MapError(f"{path}: not valid YAML: {msg}") from None
    if not isinstance(doc, dict):
        raise MapError(f"{path}: expected a YAML mapping of keys, got {type(doc).__name__}")
    for key in doc:
        if not isinstance(key, str):
            raise MapError(f"{path}: keys must be strings, got {key!r}")
    return doc


def _unknown_keys(doc: Mapping[str, Any], valid: tuple[str, ...], where: str) -> None:
    for key in doc:
        if key not in valid:
            close = difflib.get_close_matches(key, valid, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise MapError(f"{where}: unknown key {key!r}{hint}; valid keys: {', '.join(valid)}")


# ===================================================================== Moving AI .map
def parse_movingai(data: bytes, where: str = "<movingai>") -> np.ndarray:
    """Cells (True = blocked) of a Moving AI ``.map`` file's bytes.

    ``.`` ``G`` ``S`` are free; ``@`` ``O`` ``T`` ``W`` are blocked; CRLF is accepted.
    """
    if not data.strip():
        raise MapError(f"{where}: file is empty")
    lines = _ascii_lines(data, where)
    fields: dict[str, str] = {}
    i = 0
    while True:
        if i >= len(lines):
            raise MapError(f"{where}: header ends before its 'map' line (truncated?)")
        line = lines[i].strip()
        i += 1
        if line == "":
            continue
        if line.lower() == "map":
            break
        parts = line.split()
        key = parts[0].lower()
        if len(parts) != 2 or key not in ("type", "height", "width"):
            raise MapError(
                f"{where}: line {i}: expected a header line 'type octile', 'height H',"
                f" 'width W' or 'map', got {line[:40]!r}"
            )
        if key in fields:
            raise MapError(f"{where}: line {i}: header key {key!r} given twice")
        fields[key] = parts[1]
    for key in ("type", "height", "width"):
        if key not in fields:
            raise MapError(f"{where}: header has no {key!r} line")
    if fields["type"].lower() != "octile":
        raise MapError(f"{where}: map type {fields['type']!r} is not supported (only 'octile')")
    dims = {}
    for key in ("height", "width"):
        value = fields[key]
        if not value.isdigit() or int(value) == 0:
            raise MapError(f"{where}: header {key} must be a positive integer, got {value!r}")
        dims[key] = int(value)
    h, w = dims["height"], dims["width"]
    _check_size(h, w, where)
    body = lines[i:]
    while body and body[-1].strip() == "":
        body.pop()
    if len(body) < h:
        raise MapError(
            f"{where}: header says height {h} but only {len(body)} map rows follow (truncated?)"
        )
    if len(body) > h:
        raise MapError(f"{where}: header says height {h} but {len(body)} map rows follow")
    for k, row in enumerate(body):
        if len(row) != w:
            raise MapError(
                f"{where}: line {i + k + 1}: map row {k} has {len(row)} characters,"
                f" header says width {w}"
            )
    codes = _MOVINGAI_LUT[np.frombuffer("".join(body).encode("ascii"), dtype=np.uint8)]
    codes = codes.reshape(h, w)
    bad = np.argwhere(codes == 2)
    if len(bad):
        r = int(bad[0, 0])
        raise _bad_char(body[r], MOVINGAI_FREE + MOVINGAI_BLOCKED, where, i + r + 1)
    return codes == 1


def format_movingai(cells: np.ndarray) -> bytes:
    """Moving AI ``.map`` bytes for boolean cells ('.' free, '@' blocked)."""
    h, w = cells.shape
    rows = np.where(cells, ord("@"), ord(".")).astype(np.uint8)
    body = b"\n".join(r.tobytes() for r in rows)
    return f"type octile\nheight {h}\nwidth {w}\nmap\n".encode("ascii") + body + b"\n"


def _load_movingai(path: Path, unknown_as_blocked: bool) -> _Loaded:
    return parse_movingai(_read_bytes(path), str(path)), None, None


def _save_movingai(grid: OccupancyGrid, path: Path) -> bool:
    path.write_bytes(format_movingai(grid.cells))
    return False


# ===================================================================== 0/1 text
_BLANKS = " \t\r\v\f"
_SEPARATORS = re.compile(r"[ \t\v\f,;]+")


def parse_01(data: bytes, where: str = "<0/1 text>") -> np.ndarray:
    """Cells of a plain 0/1 matrix (1 = blocked), one row per line, first line = top row.

    Rows may be written without separators (``0110``) or with spaces, tabs, commas or
    semicolons between the digits (``0 1 1 0``). Blank lines before and after are ignored;
    a blank line between rows is an error.
    """
    lines = _ascii_lines(data, where)
    numbered = [(k + 1, line.strip(_BLANKS)) for k, line in enumerate(lines)]
    while numbered and numbered[-1][1] == "":
        numbered.pop()
    while numbered and numbered[0][1] == "":
        numbered.pop(0)
    if not numbered:
        raise MapError(f"{where}: file is empty")
    rows: list[np.ndarray] = []
    for line_no, line in numbered:
        if line == "":
            raise MapError(f"{where}: line {line_no}: blank line between matrix rows")
        if _SEPARATORS.search(line):
            tokens = [t for t in _SEPARATORS.split(line) if t]
            if any(t not in ("0", "1") for t in tokens):
                bad = next(t for t in tokens if t not in ("0", "1"))
                raise MapError(
                    f"{where}: line {line_no}: unknown entry {bad[:20]!r} (allowed: '0' free,"
                    " '1' obstacle)"
                )
            row = np.array([t == "1" for t in tokens], dtype=bool)
            if len(row) == 0:
                raise MapError(f"{where}: line {line_no}: separators but no 0/1 entries")
        else:
            codes = np.frombuffer(line.encode("ascii"), dtype=np.uint8)
            if not np.isin(codes, (48, 49)).all():
                raise _bad_char(line, "01", where, line_no)
            row = codes == 49
        if rows and len(row) != len(rows[0]):
            raise MapError(
                f"{where}: line {line_no}: row {len(rows)} has {len(row)} entries,"
                f" the first row has {len(rows[0])} (rows of different lengths)"
            )
        rows.append(row)
        _check_size(len(rows), len(row), where)
    return np.array(rows, dtype=bool)


def format_01(cells: np.ndarray) -> bytes:
    """0/1 matrix text for boolean cells, one row per line, first line = top row."""
    rows = np.where(cells, ord("1"), ord("0")).astype(np.uint8)
    return b"\n".join(r.tobytes() for r in rows) + b"\n"


def _load_01(path: Path, unknown_as_blocked: bool) -> _Loaded:
    return parse_01(_read_bytes(path), str(path)), None, None


def _save_01(grid: OccupancyGrid, path: Path) -> bool:
    path.write_bytes(format_01(grid.cells))
    return False


# ===================================================================== .npy (BARN)
def parse_npy(data: bytes, where: str = "<npy>") -> np.ndarray:
    """Cells of a ``.npy`` file's bytes: a 2-D array of 0 (free) and 1 (obstacle).

    Boolean, integer and float arrays are accepted if every value is exactly 0 or 1; object
    arrays are refused (nothing is unpickled).
    """
    f = io.BytesIO(data)
    try:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise MapError(f"{where}: unsupported .npy format version {version}")
    except MapError:
        raise
    except Exception as err:  # noqa: BLE001
        # numpy parses the header with ast/tokenize and np.dtype; a damaged header can fail
        # in many ways (ValueError, SyntaxError, tokenize.TokenError, TypeError, ...).
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise MapError(f"{where}: not a valid .npy file: {type(err).__name__}: {msg}") from None
    if dtype.hasobject or dtype.kind not in "biuf" or dtype.fields is not None:
        raise MapError(f"{where}: array dtype {dtype} is not boolean, integer or float")
    if len(shape) != 2 or shape[0] <= 0 or shape[1] <= 0:
        raise MapError(f"{where}: expected a non-empty 2-D array, got shape {shape}")
    _check_size(shape[0], shape[1], where)
    offset = f.tell()
    need = shape[0] * shape[1] * dtype.itemsize
    have = len(data) - offset
    if have < need:
        raise MapError(
            f"{where}: truncated: shape {shape} of {dtype} needs {need} data bytes, found {have}"
        )
    if have > need:
        raise MapError(f"{where}: {have - need} unexpected bytes after the array data")
    arr = np.frombuffer(data, dtype=dtype, count=shape[0] * shape[1], offset=offset)
    arr = arr.reshape(shape, order="F" if fortran else "C")
    if dtype.kind == "b":
        return arr.astype(bool)
    ok = (arr == 0) | (arr == 1)
    if not ok.all():
        r, c = (int(v) for v in np.argwhere(~ok)[0])
        raise MapError(
            f"{where}: values must be 0 (free) or 1 (obstacle); found {arr[r, c].item()!r}"
            f" at [{r}, {c}]"
        )
    return arr == 1


def _load_npy(path: Path, unknown_as_blocked: bool) -> _Loaded:
    return parse_npy(_read_bytes(path), str(path)), None, None


def _save_npy(grid: OccupancyGrid, path: Path) -> bool:
    with path.open("wb") as f:
        np.save(f, grid.cells.astype(np.uint8), allow_pickle=False)
    return False


# ===================================================================== images (PGM, PNG)
_WS = b" \t\r\n\v\f"


def parse_pgm(data: bytes, where: str = "<pgm>") -> tuple[np.ndarray, int]:
    """Pixel values (row 0 = top) and maxval of a PGM image, binary (P5) or plain (P2).

    Comments (``#`` to end of line) are allowed in the header; 16-bit P5 is big-endian.
    """
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise MapError(f"{where}: not a PGM image (starts with {magic!r}, expected P5 or P2)")
    pos = 2
    values: list[int] = []
    names = ("width", "height", "maxval")
    for name in names:
        if pos < len(data) and data[pos] not in _WS and data[pos] != ord("#"):
            raise MapError(f"{where}: PGM header: expected whitespace before the {name}")
        while True:  # skip whitespace and comments
            if pos >= len(data):
                raise MapError(f"{where}: PGM header truncated before the {name}")
            ch = data[pos]
            if ch in _WS:
                pos += 1
            elif ch == ord("#"):
                end = data.find(b"\n", pos)
                pos = len(data) if end < 0 else end + 1
            else:
                break
        start = pos
        while pos < len(data) and 48 <= data[pos] <= 57 and pos - start < 12:
            pos += 1
        if pos == start:
            raise MapError(
                f"{where}: PGM header: the {name} must be a decimal integer, found"
                f" {data[start : start + 10]!r}"
            )
        values.append(int(data[start:pos]))
    if pos >= len(data) or data[pos] not in _WS:
        raise MapError(f"{where}: PGM header: expected one whitespace character after maxval")
    pos += 1
    w, h, maxval = values
    if w <= 0 or h <= 0:
        raise MapError(f"{where}: PGM size must be positive, got {w}x{h}")
    if not 0 < maxval < 65536:
        raise MapError(f"{where}: PGM maxval must be in 1..65535, got {maxval}")
    _check_size(h, w, where)
    if magic == b"P5":
        bpp = 1 if maxval < 256 else 2
        need, have = w * h * bpp, len(data) - pos
        if have < need:
            raise MapError(
                f"{where}: truncated: a {w}x{h} P5 image needs {need} pixel bytes, found {have}"
            )
        if have > need:
            raise MapError(f"{where}: {have - need} unexpected bytes after the pixel data")
        arr = np.frombuffer(data, dtype=np.uint8 if bpp == 1 else ">u2", count=w * h, offset=pos)
        arr = arr.reshape(h, w).astype(np.int64)
    else:
        body = data[pos:]
        if re.fullmatch(rb"[0-9 \t\r\n\v\f]*", body) is None:
            bad = re.search(rb"[^0-9 \t\r\n\v\f]", body)
            raise MapError(
                f"{where}: P2 pixel data: unexpected byte {body[bad.start() : bad.start() + 1]!r}"
                f" at offset {pos + bad.start()}"
            )
        tokens = body.split()
        if len(tokens) != w * h:
            raise MapError(
                f"{where}: a {w}x{h} P2 image needs {w * h} pixel values, found {len(tokens)}"
                + (" (truncated?)" if len(tokens) < w * h else "")
            )
        long = next((t for t in tokens if len(t) > 6), None)
        if long is not None:
            raise MapError(f"{where}: P2 pixel value {long[:12]!r} is too long (maxval {maxval})")
        arr = np.array(tokens).astype(np.int64).reshape(h, w)
    if (arr > maxval).any():
        r, c = (int(v) for v in np.argwhere(arr > maxval)[0])
        raise MapError(f"{where}: pixel ({r}, {c}) = {arr[r, c]} exceeds maxval {maxval}")
    return arr, maxval


def format_pgm(pixels: np.ndarray) -> bytes:
    """Binary P5 PGM bytes for 8-bit pixel values (row 0 = top)."""
    h, w = pixels.shape
    return f"P5\n{w} {h}\n255\n".encode("ascii") + np.ascontiguousarray(pixels, np.uint8).tobytes()


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_png_chunks(data: bytes, where: str) -> None:
    """Verify every chunk's CRC up to IEND: pillow skips the CRC of the image data (IDAT), so
    a damaged PNG could otherwise decode to wrong pixels without an error."""
    pos = len(_PNG_SIGNATURE)
    while True:
        if pos + 12 > len(data):
            raise MapError(f"{where}: truncated PNG (no IEND chunk)")
        length = int.from_bytes(data[pos : pos + 4], "big")
        kind = data[pos + 4 : pos + 8]
        end = pos + 12 + length
        if length > 2**31 - 1 or end > len(data):
            raise MapError(f"{where}: truncated or damaged PNG chunk {kind!r} at offset {pos}")
        crc = int.from_bytes(data[end - 4 : end], "big")
        if zlib.crc32(data[pos + 4 : end - 4]) != crc:
            raise MapError(f"{where}: damaged PNG: CRC mismatch in chunk {kind!r} at offset {pos}")
        pos = end
        if kind == b"IEND":
            break
    if pos != len(data):
        raise MapError(f"{where}: {len(data) - pos} unexpected bytes after the PNG's IEND chunk")


def _read_image(path: Path, where: str) -> tuple[np.ndarray, np.ndarray | None]:
    """(shade in [0, 1] with 1 = white, alpha in [0, 1] or None) of an image file.

    Colour channels are averaged, as ROS 1 map_server does.
    """
    data = _read_bytes(path)
    if data[:2] in (b"P5", b"P2"):
        arr, maxval = parse_pgm(data, where)
        return arr / maxval, None
    if data[:8] == _PNG_SIGNATURE:
        _check_png_chunks(data, where)
    # Pillow can fail on a damaged file in many ways (OSError, SyntaxError, struct.error,
    # ValueError, EOFError, ...): any failure to decode is reported as a MapError.
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as im:
            im.load()
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                arr = np.asarray(im, dtype=np.float64)
                if arr.ndim != 2 or arr.min() < 0 or arr.max() > 65535:
                    raise MapError(f"{where}: unsupported image mode {im.mode}")
                return arr / 65535.0, None
            if im.mode == "F":
                raise MapError(f"{where}: floating-point images are not supported")
            rgba = np.asarray(im.convert("RGBA"), dtype=np.float64)
    except MapError:
        raise
    except Exception as err:  # noqa: BLE001 - see the comment above
        raise MapError(f"{where}: cannot decode image: {type(err).__name__}: {err}") from None
    if rgba.ndim != 3 or rgba.shape[0] == 0 or rgba.shape[1] == 0:
        raise MapError(f"{where}: image has no pixels")
    _check_size(rgba.shape[0], rgba.shape[1], where)
    return rgba[..., :3].mean(axis=-1) / 255.0, rgba[..., 3] / 255.0


def ros_occupancy(
    shade: np.ndarray,
    alpha: np.ndarray | None = None,
    *,
    negate: bool = False,
    occupied_thresh: float = ROS_DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = ROS_DEFAULT_FREE_THRESH,
    mode: str = "trinary",
    unknown_as_blocked: bool = True,
) -> np.ndarray:
    """Blocked cells from image shades, with ROS map_server's semantics.

    ``p = 1 - shade`` (``shade`` if ``negate``) is the occupancy probability. ``trinary``:
    ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free, anything else unknown.
    ``scale``: the same, and a pixel that is not fully opaque is unknown; the scaled values
    in between are unknown for a boolean grid. ``raw``: the value ``round(255 shade)`` is an
    occupancy percentage; 0..100 is compared with the thresholds (``v/100``), above 100 is
    unknown. Unknown cells are blocked unless ``unknown_as_blocked`` is False.
    """
    if mode not in ROS_MODES:
        raise MapError(f"mode must be one of {', '.join(ROS_MODES)}, got {mode!r}")
    if mode == "raw":
        v = np.rint(shade * 255.0)
        p = np.where(v <= 100, v / 100.0, np.nan)
    else:
        p = shade if negate else 1.0 - shade
    occupied = p > occupied_thresh
    free = p < free_thresh
    if mode == "scale" and alpha is not None:
        opaque = alpha >= 1.0
        occupied &= opaque
        free &= opaque
    unknown = ~(occupied | free)
    return occupied | (unknown & unknown_as_blocked)


def _load_image(path: Path, unknown_as_blocked: bool) -> _Loaded:
    shade, _alpha = _read_image(path, str(path))
    return ros_occupancy(shade, unknown_as_blocked=unknown_as_blocked), None, None


def _save_image(grid: OccupancyGrid, path: Path) -> bool:
    pixels = np.where(grid.cells, _PGM_OCCUPIED, _PGM_FREE).astype(np.uint8)
    if path.suffix.lower() == ".pgm":
        path.write_bytes(format_pgm(pixels))
    else:
        from PIL import Image

        Image.fromarray(pixels, mode="L").save(path)
    return False


# ===================================================================== ROS map_server YAML
def _load_ros_yaml(path: Path, unknown_as_blocked: bool) -> _Loaded:
    where = str(path)
    if path.name.lower().endswith(META_SUFFIX):
        raise MapError(f"{path}: '{META_SUFFIX}' names a metadata sidecar; load the map file")
    doc = _read_yaml(path)
    _unknown_keys(doc, _ROS_KEYS, where)
    for key in ("image", "resolution", "origin"):
        if key not in doc:
            raise MapError(f"{where}: ROS map YAML has no {key!r} key")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise MapError(f"{where}: 'image' must be the image file's name, got {image!r}")
    res = _check_resolution(doc["resolution"], f"{where}: resolution")
    origin = doc["origin"]
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise MapError(f"{where}: 'origin' must be [x, y, yaw], got {origin!r}")
    ox, oy = (_number(v, f"{where}: origin") for v in origin[:2])
    if len(origin) == 3 and _number(origin[2], f"{where}: origin yaw") != 0.0:
        # Our grids are axis-aligned; ignoring a rotation would misplace every cell.
        raise MapError(f"{where}: origin yaw {origin[2]!r} is not supported (only 0)")
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapError(f"{where}: 'negate' must be 0 or 1, got {negate!r}")
    occ = doc.get("occupied_thresh", ROS_DEFAULT_OCCUPIED_THRESH)
    occ = _number(occ, f"{where}: occupied_thresh")
    free = _number(doc.get("free_thresh", ROS_DEFAULT_FREE_THRESH), f"{where}: free_thresh")
    if not 0.0 <= free <= occ <= 1.0:
        raise MapError(
            f"{where}: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1,"
            f" got free_thresh {free}, occupied_thresh {occ}"
        )
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise MapError(f"{where}: 'mode' must be one of {', '.join(ROS_MODES)}, got {mode!r}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    if not image_path.is_file():
        raise MapError(f"{where}: its image {image!r} was not found (looked for {image_path})")
    shade, alpha = _read_image(image_path, f"{where}: image {image_path}")
    cells = ros_occupancy(
        shade,
        alpha,
        negate=bool(negate),
        occupied_thresh=occ,
        free_thresh=free,
        mode=mode,
        unknown_as_blocked=unknown_as_blocked,
    )
    return cells, res, (ox, oy)


def _save_ros_yaml(grid: OccupancyGrid, path: Path) -> bool:
    image = path.with_name(path.stem + ".pgm")
    _save_image(grid, image)
    doc = {
        "image": image.name,
        "resolution": grid.resolution,
        "origin": [grid.origin[0], grid.origin[1], 0.0],
        "negate": 0,
        "occupied_thresh": ROS_DEFAULT_OCCUPIED_THRESH,
        "free_thresh": ROS_DEFAULT_FREE_THRESH,
        "mode": "trinary",
    }
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return True


# ===================================================================== metadata sidecar
def _read_sidecar(path: Path) -> dict[str, Any]:
    """Validated fields of a sidecar (points are checked against the map later)."""
    where = str(path)
    doc = _read_yaml(path)
    _unknown_keys(doc, _META_KEYS, where)
    fields: dict[str, Any] = {}
    for key in ("name", "source", "licence"):
        if key in doc:
            if not isinstance(doc[key], str):
                raise MapError(f"{where}: {key!r} must be a string, got {doc[key]!r}")
            fields[key] = doc[key].strip()
    for key in ("start", "goal"):
        if key in doc:
            fields[key] = _point(doc[key], f"{where}: {key}")
    if "resolution" in doc:
        fields["resolution"] = _check_resolution(doc["resolution"], f"{where}: resolution")
    if "origin" in doc:
        fields["origin"] = _point(doc["origin"], f"{where}: origin")
    tasks = doc.get("tasks", {})
    if tasks is None:
        tasks = {}
    if not isinstance(tasks, dict):
        raise MapError(f"{where}: 'tasks' must map task names to {{start, goal}}, got {tasks!r}")
    parsed: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {}
    for name, task in tasks.items():
        what = f"{where}: tasks.{name}"
        if not isinstance(name, str) or not name:
            raise MapError(f"{where}: task names must be non-empty strings, got {name!r}")
        if not isinstance(task, dict):
            raise MapError(f"{what} must be a mapping with 'goal' (and optional 'start')")
        _unknown_keys(task, _TASK_KEYS, what)
        if "goal" not in task:
            raise MapError(f"{what} has no 'goal'")
        if "start" in task:
            start = _point(task["start"], f"{what}.start")
        elif "start" in fields:
            start = fields["start"]
        else:
            raise MapError(f"{what} has no 'start' and the map has no default start")
        parsed[name] = (start, _point(task["goal"], f"{what}.goal"))
    fields["tasks"] = parsed
    return fields


def _meta_from_fields(
    fields: Mapping[str, Any], grid: OccupancyGrid, default_name: str, where: str
) -> MapMeta:
    """MapMeta from sidecar fields; every point must be inside the map, in a free cell."""

    def check(p: tuple[float, float], what: str) -> tuple[float, float]:
        arr = np.asarray(p, dtype=float)
        if not grid.contains(arr):
            raise MapError(f"{where}: {what} {p} is outside the map {grid._describe()}")
        if grid.is_blocked(arr):
            rc = tuple(int(v) for v in grid._point_cells(arr))
            raise MapError(f"{where}: {what} {p} lies in blocked cell {rc}")
        return p

    start = fields.get("start")
    goal = fields.get("goal")
    tasks = dict(fields.get("tasks", {}))
    if start is not None:
        check(start, "start")
    if goal is not None:
        check(goal, "goal")
    for name, (s, g) in tasks.items():
        check(s, f"tasks.{name}.start")
        check(g, f"tasks.{name}.goal")
    return MapMeta(
        name=fields.get("name") or default_name,
        source=fields.get("source", ""),
        licence=fields.get("licence", ""),
        start=start,
        goal=goal,
        tasks=tasks,
    )


def save_meta(
    meta: MapMeta,
    path: PathLike,
    *,
    resolution: float | None = None,
    origin: tuple[float, float] | None = None,
) -> Path:
    """Write a metadata sidecar (``<stem>.meta.yaml``; see ``docs/MAPS.md``).

    Args:
        meta: what to write (an empty name is written as the file's stem).
        path: the sidecar's path, or the map file's (then its sidecar path is used).
        resolution: cell side in metres, only for map formats that store none.
        origin: bottom-left corner (x, y) in metres, likewise.

    Returns:
        The sidecar's path.
    """
    path = Path(path)
    if not path.name.lower().endswith(META_SUFFIX):
        path = meta_path(path)
    doc: dict[str, Any] = {"name": meta.name or _stem(path)}
    if meta.source:
        doc["source"] = meta.source
    if meta.licence:
        doc["licence"] = meta.licence
    if resolution is not None:
        doc["resolution"] = float(resolution)
    if origin is not None:
        doc["origin"] = [float(origin[0]), float(origin[1])]
    if meta.start is not None:
        doc["start"] = [float(v) for v in meta.start]
    if meta.goal is not None:
        doc["goal"] = [float(v) for v in meta.goal]
    if meta.tasks:
        doc["tasks"] = {
            name: {"start": [float(v) for v in s], "goal": [float(v) for v in g]}
            for name, (s, g) in meta.tasks.items()
        }
    try:
        path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100))
    except OSError as err:
        raise MapError(f"{path}: cannot write: {err}") from err
    return path


# ===================================================================== dispatch tables
_Loaded = tuple[np.ndarray, "float | None", "tuple[float, float] | None"]

_LOADERS: dict[str, Callable[[Path, bool], _Loaded]] = {
    ".map": _load_movingai,
    ".txt": _load_01,
    ".yaml": _load_ros_yaml,
    ".yml": _load_ros_yaml,
    ".npy": _load_npy,
    ".pgm": _load_image,
    ".png": _load_image,
}

# Each writer returns whether the format itself stores the resolution and origin.
_WRITERS: dict[str, Callable[[OccupancyGrid, Path], bool]] = {
    ".map": _save_movingai,
    ".txt": _save_01,
    ".yaml": _save_ros_yaml,
    ".yml": _save_ros_yaml,
    ".npy": _save_npy,
    ".pgm": _save_image,
    ".png": _save_image,
}
