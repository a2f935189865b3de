"""Play policies in IndoorAGV-v0 on the same episodes and report their metrics.

With no arguments: IACO-DWA and DWA on the default map, a metrics table, and a figure.

    python scripts/evaluate.py --policy iacodwa --policy dwa --map paper_50x50 --episodes 5
"""

from iacodwa_bench.commands.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
