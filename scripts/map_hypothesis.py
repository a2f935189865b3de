"""Test whether the shipped 20x20 literature maps are the article's map (docs/MAP_HYPOTHESIS.md)."""

from iacodwa_bench.commands.map_hypothesis import main

if __name__ == "__main__":
    raise SystemExit(main())
