"""Far-corner test episodes on unseen generated maps: the test of ``ppo-guided`` in docs/RL.md
(``scripts/far_corners.py``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_gym.maps.corners import far_corners
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES, generate
from iacodwa_gym.robot import get_preset


def far_corner_specs(
    policy: str,
    families: Sequence[str] = GENERATOR_FAMILIES,
    sizes: Sequence[int] = (20, 40, 60),
    seeds: Sequence[int] = range(10),
    env_kwargs: dict[str, Any] | None = None,
    policy_kwargs: dict[str, Any] | None = None,
) -> list[EpisodeSpec]:
    """Far-corner episodes on unseen generated maps, the test of docs/RL.md (``ppo-guided``).

    Per family, size n (an n x n map) and seed: the map ``generate(family,
    np.random.default_rng(seed), size=n)`` (small seeds: below the training and periodic
    evaluation ranges, so no training map), its start near corner ``seed % 4`` and its goal
    near the opposite one (:func:`iacodwa_gym.maps.corners.far_corners`, for the robot's
    radius); the env's own seed is the seed too (it draws the heading).

    Args:
        policy: the registry name.
        families: generator families.
        sizes: map sides, cells.
        seeds: map seeds.
        env_kwargs: other IndoorAGV-v0 keywords (``robot``, ...).
        policy_kwargs: e.g. ``{"model": "runs/x/best_policy.json"}``.

    Returns:
        the specs, family by family, size by size, seed by seed; each spec's ``env_kwargs``
        holds the grid (``map``), ``start`` and ``goal``.
    """
    base = dict(env_kwargs or {})
    radius = get_preset(base.get("robot")).radius
    specs = []
    for family in families:
        for n in sizes:
            for seed in seeds:
                rng = np.random.default_rng(seed)
                grid = generate(family, rng, size=int(n), robot_radius=radius)
                pair = far_corners(grid, seed % 4, radius)
                if pair is None:
                    raise ValueError(f"{family} {n}x{n} seed {seed}: no free cell for far corners")
                kwargs = dict(base, map=grid, start=pair[0], goal=pair[1])
                specs.append(EpisodeSpec(policy, int(seed), kwargs, dict(policy_kwargs or {})))
    return specs
