"""Redo the article's experiments on this project's maps: tables (Markdown, CSV) and figures.

    python scripts/reproduce_paper.py                      # everything, into docs/
    python scripts/reproduce_paper.py --quick --out out/repro   # the CI smoke run
    python scripts/reproduce_paper.py --part table1 --part dwa --workers 2

Parts: table1 (Table 1, Figures 6-7), dwa (Section 6.2, Figures 3/8 and 4/9), fusion
(Tables 3-4, Figures 10-11, the headline claims), movingai and barn (quality on third-party
ground truth, from --shared DIR; skipped with a message when it is absent). The logic lives in
``iacodwa_bench/reproduce/``; docs/REPRODUCTION.md describes the choices.
"""

from iacodwa_bench.commands.reproduce_paper import main

if __name__ == "__main__":
    raise SystemExit(main())
