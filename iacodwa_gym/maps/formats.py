"""Map file formats below the dispatch of :mod:`iacodwa_gym.maps.io`: reading helpers and
the parsers and writers of Moving AI ``.map``, 0/1 text, ``.npy`` and images (PGM, PNG).

Every problem with a file raises :class:`~iacodwa_gym.maps.MapError` naming the file.
"""

from __future__ import annotations

import io
import math
import re
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from iacodwa_gym.maps.grid import MapError, OccupancyGrid
from iacodwa_gym.validation import reject_unknown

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

# Moving AI character table: 0 free, 1 blocked, 2 not allowed.
_MOVINGAI_LUT = np.full(256, 2, dtype=np.uint8)
for _ch in MOVINGAI_FREE:
    _MOVINGAI_LUT[ord(_ch)] = 0
for _ch in MOVINGAI_BLOCKED:
    _MOVINGAI_LUT[ord(_ch)] = 1

_Loaded = tuple[np.ndarray, "float | None", "tuple[float, float] | None"]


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
        raise MapError(
            f"{where}: {rows}x{cols} cells is more than the limit of {MAX_CELLS} cells"
            " (the largest map loaded: MAX_CELLS in iacodwa_gym/maps/formats.py)"
        )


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
    reject_unknown(where, doc, valid, error=MapError)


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
        # at most 9 digits: a header number of thousands of digits is no map (and int() of
        # more than 4300 digits raises Python's own ValueError)
        if not (value.isascii() and value.isdigit()) or len(value) > 9 or int(value) == 0:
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


def _check_png_header(data: bytes, where: str) -> None:
    """Refuse a PNG whose IHDR header (the first chunk) gives more than
    ``MAX_CELLS`` pixels, before any pixel data is decompressed (a small file can hold a
    huge image)."""
    if len(data) < 24 or data[12:16] != b"IHDR":
        return  # no size to read: the chunk check reports the damage
    width = int.from_bytes(data[16:20], "big")
    height = int.from_bytes(data[20:24], "big")
    if width == 0 or height == 0:
        raise MapError(f"{where}: PNG size must be positive, got {width}x{height}")
    _check_size(height, width, where)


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
        _check_png_header(data, where)  # the size, before anything is decoded
        _check_png_chunks(data, where)
    # Pillow can fail on a damaged file in many ways (OSError, SyntaxError, struct.error,
    # ValueError, EOFError, ...): any failure to decode is reported as a MapError.
    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as im:
            _check_size(im.size[1], im.size[0], where)  # from the header, before decoding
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
