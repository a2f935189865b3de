"""Every script of scripts/ is a shim over ``iacodwa_bench.commands.<name>.main``: it imports
no other script, edits no sys.path, and ``--help`` exits 0 (run as a real process)."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p.stem for p in (ROOT / "scripts").glob("*.py"))


def test_every_script_has_a_command():
    assert len(SCRIPTS) >= 11
    for name in SCRIPTS:
        module = importlib.import_module(f"iacodwa_bench.commands.{name}")
        assert callable(module.main), name
        text = (ROOT / "scripts" / f"{name}.py").read_text()
        assert f"from iacodwa_bench.commands.{name} import main" in text, name
        assert "sys.path" not in text, name
        other = [s for s in SCRIPTS if s != name and f"import {s}" in text]
        assert not other, (name, other)


@pytest.mark.parametrize("name", SCRIPTS)
def test_help_exits_zero(name):
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / f"{name}.py"), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout


@pytest.mark.parametrize("name", SCRIPTS)
def test_help_in_process(name, capsys):
    module = importlib.import_module(f"iacodwa_bench.commands.{name}")
    with pytest.raises(SystemExit) as err:
        module.main(["--help"])
    assert err.value.code == 0
    assert "usage:" in capsys.readouterr().out


def _parser_of(name, monkeypatch):
    """The argparse parser ``main`` builds (caught at ``parse_args(["--help"])``)."""
    import argparse

    seen = []
    original = argparse.ArgumentParser.parse_args

    def spy(self, args=None, namespace=None):
        seen.append(self)
        return original(self, args, namespace)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", spy)
    module = importlib.import_module(f"iacodwa_bench.commands.{name}")
    with pytest.raises(SystemExit):
        module.main(["--help"])
    assert seen, name
    return seen[0]


@pytest.mark.parametrize("name", SCRIPTS)
def test_help_has_text_for_every_option_and_one_default_each(name, monkeypatch, capsys):
    import argparse

    parser = _parser_of(name, monkeypatch)
    capsys.readouterr()
    formatter = parser._get_formatter()
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or not action.option_strings:
            continue
        option = "/".join(action.option_strings)
        assert action.help and action.help.strip(), f"{name} {option}: no help text"
        text = formatter._expand_help(action)
        assert text.lower().count("default") <= 1, f"{name} {option}: {text!r}"
        assert "(default: None)" not in text and "(default: False)" not in text, (name, text)


LONG_COMMANDS = (
    "evaluate",
    "bench_fusion",
    "benchmark",
    "bench_planners",
    "reproduce_paper",
    "sweep_fusion",
    "train",
    "plan",
)


@pytest.mark.parametrize("name", LONG_COMMANDS)
def test_long_commands_take_no_progress(name, monkeypatch, capsys):
    parser = _parser_of(name, monkeypatch)
    assert "--no-progress" in parser._option_string_actions, name
