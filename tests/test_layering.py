"""The layering contracts of pyproject.toml ([tool.importlinter]) hold: the env imports neither
the planners nor the harness, the planners never import the harness, no package has an import
cycle, and the core imports no torch. A new cycle fails the suite, and so CI."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _lint_imports() -> list[str]:
    exe = shutil.which("lint-imports")
    if exe is not None:
        return [exe]
    return [
        sys.executable,
        "-c",
        "import sys; from importlinter.cli import lint_imports_command;"
        " sys.exit(lint_imports_command())",
    ]


def test_import_contracts_are_kept() -> None:
    pytest.importorskip("importlinter")
    proc = subprocess.run(_lint_imports(), cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    summary = re.search(r"Contracts: (\d+) kept, (\d+) broken", proc.stdout)
    assert summary is not None and int(summary.group(1)) >= 3, proc.stdout[-2000:]
    assert summary.group(2) == "0", proc.stdout[-3000:]
