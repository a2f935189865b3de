"""The file formats' parsers and writers (:mod:`iacodwa_gym.maps.formats`) on bytes, without
files: round trips, the ROS occupancy semantics, and errors naming where and what.

Loading and saving files through ``load_map`` / ``save_map`` is tested in test_maps_io.py."""

from __future__ import annotations

import io

import numpy as np
import pytest

from iacodwa_gym.maps import MapError
from iacodwa_gym.maps.formats import (
    format_01,
    format_movingai,
    format_pgm,
    parse_01,
    parse_movingai,
    parse_npy,
    parse_pgm,
    ros_occupancy,
)

CELLS = np.random.default_rng(0).random((7, 11)) < 0.3


def test_movingai_and_01_text_round_trip():
    assert (parse_movingai(format_movingai(CELLS)) == CELLS).all()
    assert (parse_01(format_01(CELLS)) == CELLS).all()
    assert format_movingai(CELLS).startswith(b"type octile\nheight 7\nwidth 11\nmap\n")


def test_pgm_round_trip_and_npy():
    pixels = np.random.default_rng(1).integers(0, 256, (5, 9)).astype(np.uint8)
    back, maxval = parse_pgm(format_pgm(pixels))
    assert maxval == 255 and back.shape == (5, 9) and (back == pixels).all()
    buf = io.BytesIO()
    np.save(buf, CELLS.astype(np.uint8))
    assert (parse_npy(buf.getvalue()) == CELLS).all()


@pytest.mark.parametrize(
    ("parse", "data", "message"),
    [
        (parse_movingai, b"", r"<here>: file is empty"),
        (parse_movingai, b"type octile\nheight 2\nwidth 2\n", r"<here>: header ends before"),
        (parse_movingai, b"type octile\nheight 1\nwidth 2\nmap\n.x\n", r"<here>: line 5"),
        (parse_01, b"012\n", r"<here>"),
        (parse_pgm, b"P6 1 1 255\n\x00", r"<here>: not a PGM image"),
        (parse_npy, b"not an array", r"<here>"),
    ],
)
def test_parse_errors_name_where(parse, data, message):
    with pytest.raises(MapError, match=message):
        parse(data, "<here>")


def test_ros_occupancy_trinary_negate_and_unknown():
    shade = np.array([[0.0, 1.0, 0.5]])  # black (occupied), white (free), grey (unknown)
    assert ros_occupancy(shade).tolist() == [[True, False, True]]
    assert ros_occupancy(shade, unknown_as_blocked=False).tolist() == [[True, False, False]]
    assert ros_occupancy(shade, negate=True).tolist() == [[False, True, True]]
    with pytest.raises(MapError, match="mode must be one of trinary, scale, raw"):
        ros_occupancy(shade, mode="binary")


# ============================================================= bounded input (issue #14)
def test_movingai_header_number_of_thousands_of_digits_is_a_map_error():
    data = b"type octile\nheight " + b"9" * 5000 + b"\nwidth 2\nmap\n..\n"
    with pytest.raises(MapError, match=r"f\.map: header height must be a positive integer"):
        parse_movingai(data, "f.map")
