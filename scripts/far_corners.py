"""Far-corner test of policies on unseen generated maps (docs/RL.md, ``ppo-guided``).

    python scripts/far_corners.py --policy ppo-guided --sizes 20 40 60 --seeds 10 --workers 2

Logic: iacodwa_bench/commands/far_corners.py.
"""

from iacodwa_bench.commands.far_corners import main

if __name__ == "__main__":
    raise SystemExit(main())
