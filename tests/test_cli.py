"""iacodwa_bench.cli: argument types, negative points as typed, the workers bound, and the exit
codes every command's --help documents."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import pkgutil

import pytest

import iacodwa_bench.commands
from iacodwa_bench.cli import check_workers, join_points, point


@pytest.mark.parametrize(
    "argv, want",
    [
        (["--start", "-2.25,3.0"], ["--start=-2.25,3.0"]),
        (["--start", "-2.25", "3.0"], ["--start=-2.25,3.0"]),
        (["--goal", "-2.25", "-13", "--x"], ["--goal=-2.25,-13", "--x"]),
        (["--start", "1e-3,-4"], ["--start=1e-3,-4"]),
        (["--start", "-2.25", "--goal", "1,2"], ["--start", "-2.25", "--goal=1,2"]),
        (["--map", "-2,3"], ["--map", "-2,3"]),  # only point options
    ],
)
def test_join_points(argv, want):
    assert join_points(argv) == want


def test_negative_points_parse_as_typed():
    p = argparse.ArgumentParser()
    p.add_argument("--start", type=point)
    with pytest.raises(SystemExit):  # what argparse does without join_points
        p.parse_args(["--start", "-2.25,3.0"])
    for argv in (["--start", "-2.25,3.0"], ["--start", "-2.25", "3.0"]):
        assert p.parse_args(join_points(argv)).start == (-2.25, 3.0)


def test_workers_are_bounded_by_the_machine_and_clamped_to_the_jobs():
    limit = 4 * (os.cpu_count() or 1)
    assert check_workers(limit, 3) == 3
    assert check_workers(2, 10) == 2
    with pytest.raises(ValueError, match="more than 4 x"):
        check_workers(limit + 1, 10_000)


def _commands():
    pkg = iacodwa_bench.commands
    return sorted(m.name for m in pkgutil.iter_modules(pkg.__path__))


@pytest.mark.parametrize("name", _commands())
def test_every_help_documents_the_exit_codes(name):
    module = importlib.import_module(f"iacodwa_bench.commands.{name}")
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as exc:
        module.main(["--help"])
    assert exc.value.code == 0
    text = out.getvalue()
    assert "exit status:" in text and "0  done" in text and "1  the result is a failure" in text
    assert "2  bad input" in text
