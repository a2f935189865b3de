"""iacodwa_bench.progress: a bar on a terminal, plain lines elsewhere, nothing when off."""

from __future__ import annotations

import io

from iacodwa_bench.progress import Progress, progress_iter


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_when_not_a_terminal():
    out = io.StringIO()
    with Progress(40, "episodes", stream=out) as bar:
        for i in range(40):
            bar.update(note=f"seed {i}")
    lines = out.getvalue().splitlines()
    assert 2 <= len(lines) <= 21
    assert lines[-1] == "episodes: 40/40 (seed 39)"
    assert all(line.startswith("episodes: ") for line in lines)


def test_every_item_when_asked_and_unknown_totals():
    out = io.StringIO()
    with Progress(None, "steps", stream=out, every=2) as bar:
        for _ in range(5):
            bar.update()
    assert out.getvalue().splitlines() == ["steps: 2", "steps: 4"]


def test_a_tqdm_bar_on_a_terminal_and_nothing_when_disabled():
    tty = _Tty()
    with Progress(3, "runs", stream=tty) as bar:
        assert bar._bar is not None
        for _ in range(3):
            bar.update()
        assert bar._bar.n == 3
    assert "runs" in tty.getvalue() and "\n" not in tty.getvalue()  # a bar, not lines
    quiet = io.StringIO()
    with Progress(3, "runs", stream=quiet, enabled=False) as bar:
        bar.update(3)
        bar.line("x")
    assert quiet.getvalue() == ""


def test_progress_iter_yields_every_item(capsys):
    assert list(progress_iter(range(4), 4, "items")) == [0, 1, 2, 3]
    err = capsys.readouterr().err
    assert "items: 4/4" in err
