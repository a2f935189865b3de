"""The crowd oracle: episodes of a robot that knows the future of people blind to it.

    python scripts/crowd_oracle.py --map crowd_circle --episodes 50 --workers 2

Logic: iacodwa_bench/commands/crowd_oracle.py.
"""

from iacodwa_bench.commands.crowd_oracle import main

if __name__ == "__main__":
    raise SystemExit(main())
