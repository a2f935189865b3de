"""What each refinement of iacodwa-plus buys: the ablation table of docs/DWA.md.

python scripts/ablate_fusion.py --workers 2
"""

from iacodwa_bench.commands.ablate_fusion import main

if __name__ == "__main__":
    raise SystemExit(main())
