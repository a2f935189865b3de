import math

import numpy as np
import pytest

from iacodwa_gym.validation import check_bool, check_number


class OwnError(ValueError):
    pass


def test_check_number_returns_floats_within_the_range():
    assert check_number("cfg", "x", 3) == 3.0 and isinstance(check_number("cfg", "x", 3), float)
    assert check_number("cfg", "x", np.float32(0.5), low=0.0, high=1.0) == 0.5
    assert check_number("cfg", "x", 0.0, low=0.0) == 0.0  # closed bound
    assert check_number("cfg", "n", np.int64(4), low=1, integer=True) == 4.0


@pytest.mark.parametrize(
    ("value", "kwargs", "match"),
    [
        (True, {}, r"cfg: x must be a number, got True"),
        ("1", {}, "must be a number"),
        (1.5, {"integer": True}, "must be an integer, got 1.5"),
        (50.0, {"integer": True}, "must be an integer, got 50.0"),  # a size numpy refuses
        (math.nan, {}, "must be finite"),
        (math.inf, {"low": 0.0}, "must be finite"),
        (0.0, {"low": 0.0, "low_open": True}, r"must lie in \(0, inf\), got 0.0"),
        (1.0, {"high": 1.0, "high_open": True}, r"must lie in \(-inf, 1\), got 1.0"),
        (-1.0, {"low": 0.0, "high": 2.0, "unit": "m"}, r"must lie in \[0, 2\] m, got -1.0"),
    ],
)
def test_check_number_names_owner_field_range_and_value(value, kwargs, match):
    with pytest.raises(OwnError, match=match):
        check_number("cfg", "x", value, error=OwnError, **kwargs)


def test_check_bool():
    assert check_bool("cfg", "flag", np.bool_(True)) is True
    with pytest.raises(ValueError, match="cfg: flag must be True or False, got 1"):
        check_bool("cfg", "flag", 1)
    with pytest.raises(OwnError):
        check_bool("cfg", "flag", "yes", error=OwnError)
