"""Play policies in IndoorAGV-v0 on the same episodes and report their metrics.

With no arguments: the article's IACO-DWA (``iacodwa``), our refinement of it
(``iacodwa-plus``) and the article's traditional DWA (``dwa``) on the default map, a metrics
table, and a figure.

    python scripts/evaluate.py --policy iacodwa --policy iacodwa-plus --policy dwa --map paper_50x50
"""

from iacodwa_bench.commands.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
