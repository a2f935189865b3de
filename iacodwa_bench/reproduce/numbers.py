"""The article's own numbers (Xiao et al. 2022), quoted for comparison beside ours."""

from __future__ import annotations

#: Quoted from the article (Xiao et al. 2022): the abstract and Sections 6.3.1-6.3.2. The
#: "vs [35]" values are computed from Tables 3-4 (the text gives 3.1 % for the 20x20 map).
PAPER_CLAIMS: dict[str, dict[str, float]] = {
    "table3": {
        "length_vs_aco_pct": 9.9,
        "turns_vs_aco_pct": 60.0,
        "length_vs_fusion35_pct": 3.1,
        "aco_length": 30.5563,
        "aco_turns": 10,
        "iacodwa_length": 27.5460,
        "iacodwa_turns": 4,
    },
    "table4": {
        "length_vs_aco_pct": 14.1,
        "turns_vs_aco_pct": 54.8,
        "length_vs_fusion35_pct": 100.0 * (64.7160 - 63.6731) / 64.7160,
        "aco_length": 74.1543,
        "aco_turns": 31,
        "iacodwa_length": 63.6731,
        "iacodwa_turns": 14,
    },
}

#: Table 1 of the article (its own 20x20 map, not public): best / worst / mean.
PAPER_TABLE1: dict[str, tuple[tuple[float, float, float], ...]] = {
    "Experiment 1": (
        (30.6274, 32.6274, 31.4528),
        (7, 14, 9),
        (24, 34, 26),
        (7.3519, 8.1519, 7.7435),
    ),
    "Experiment 2": (
        (30.3848, 32.0416, 30.7660),
        (5, 9, 5),
        (21, 30, 22),
        (8.1400, 8.5116, 8.4083),
    ),
    "Experiment 3": ((29.7990, 29.7990, 29.7990), (4, 4, 4), (4, 10, 7), (4.5592, 5.4723, 4.8123)),
    "ACO": ((32.0416, 36.4558, 32.9850), (8, 16, 11), (27, 40, 32), (10.0538, 12.2822, 10.7681)),
    "IACO": ((28.6595, 28.6595, 28.6595), (3, 3, 3), (4, 9, 6), (8.2838, 9.7868, 8.8456)),
}

#: Tables 3-4 of the article (its own maps, not public): per algorithm, whether it reached the
#: target, its optimal path length (m) and number of turns (None: not reached).
PAPER_FUSION: dict[str, dict[str, tuple[float | None, int | None]]] = {
    "table3": {
        "DWA": (None, None),
        "ACO": (30.5563, 10),
        "[33]": (28.5563, 9),
        "[35]": (28.4260, 4),
        "IACO-DWA": (27.5460, 4),
    },
    "table4": {
        "DWA": (None, None),
        "ACO": (74.1543, 31),
        "[33]": (66.1573, 20),
        "[35]": (64.7160, 14),
        "IACO-DWA": (63.6731, 14),
    },
}
