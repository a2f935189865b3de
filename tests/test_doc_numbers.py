"""Every decimal number quoted in the prose of the results docs comes from a generated table
or from the article: a number in docs/REPRODUCTION.md or docs/BENCHMARKS.md outside the
generated blocks must appear in a table the code wrote
(docs/tables/*.md, *.csv, the generated ``<!-- repro:NAME -->`` blocks) or among the article's
own figures (iacodwa_bench.reproduce.numbers). A stale figure left in the discussion after a
rerun fails here."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from iacodwa_bench.reproduce.numbers import PAPER_CLAIMS, PAPER_FUSION, PAPER_TABLE1

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("docs/REPRODUCTION.md", "docs/BENCHMARKS.md")

_BLOCK = re.compile(r"<!-- repro:([\w-]+) -->\n.*?<!-- /repro:\1 -->", re.DOTALL)
_FENCE = re.compile(r"```.*?```", re.DOTALL)
_TABLE_ROW = re.compile(r"^\|.*\|\s*$", re.MULTILINE)
# a decimal number: 25.77, 1.049, +25.1, -0.164 (not a version like 2.9.1, not part of a name)
_NUMBER = re.compile(r"(?<![\w.])[-+]?(\d+\.\d+)(?![\w.]*\d)")


# Parameters quoted in the prose that are inputs, not results (each with its reason); keep short.
PARAMETERS = {
    "4.425": "BARN world frame: x = 0.15 r - 4.425 of cell row r (the challenge's dataset)",
    "5.175": "BARN world frame: y = 0.15 c + 5.175 of cell column c (the challenge's dataset)",
    "0.35": "the article's Table 2: Eq. (24)'s safety distance R = 0.35 m",
}


def _article_numbers() -> set[str]:
    values: list[float] = []
    for claims in PAPER_CLAIMS.values():
        values += [float(v) for v in claims.values()]
    for rows in PAPER_TABLE1.values():
        values += [float(v) for triple in rows for v in triple]
    for rows in PAPER_FUSION.values():
        values += [float(v) for pair in rows.values() for v in pair if v is not None]
    out: set[str] = set()
    for v in values:
        for digits in range(1, 5):
            out.add(f"{v:.{digits}f}")
    return out


def _generated_text() -> str:
    parts = [p.read_text() for p in sorted((ROOT / "docs" / "tables").glob("*.md"))]
    parts += [p.read_text() for p in sorted((ROOT / "docs" / "tables").glob("*.csv"))]
    for doc in (*DOCS, "docs/DWA.md", "README.md"):
        parts += [m.group(0) for m in _BLOCK.finditer((ROOT / doc).read_text())]
    return "\n".join(parts)


def _prose(text: str) -> str:
    """The doc without its generated blocks, code blocks and tables."""
    for pattern in (_BLOCK, _FENCE, _TABLE_ROW):
        text = pattern.sub("", text)
    return text


def _generated_numbers(text: str) -> set[str]:
    return {m.group(1) for m in _NUMBER.finditer(text)}


def test_the_number_pattern_finds_quoted_figures() -> None:
    found = _generated_numbers("25.77 m, +10.9 %, ratio 1.049; v2.9.1 and iaco-exp3 are not")
    assert found == {"25.77", "10.9", "1.049"}


@pytest.mark.parametrize("doc", DOCS)
def test_every_decimal_in_the_prose_comes_from_a_generated_table(doc: str) -> None:
    known = _generated_numbers(_generated_text()) | _article_numbers() | set(PARAMETERS)
    prose = _prose((ROOT / doc).read_text())
    stale = sorted({m.group(1) for m in _NUMBER.finditer(prose)} - known)
    assert not stale, f"{doc}: numbers in the prose that no generated table holds: {stale}"
