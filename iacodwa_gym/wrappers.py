"""Wrappers of IndoorAGV-v0.

* :class:`RandomMapEnv`: the random-map training env (a fresh map, start and goal every
  episode, across generator families), a ``gym.Wrapper`` around an :class:`IndoorAGVEnv`.
* :class:`RecordEpisode`: records the start and goal from ``reset``'s info and the trajectory
  from the infos' ``"pose"``, for the harness (which never reads ``env.unwrapped``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

from iacodwa_gym.maps.corners import far_corners
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES, GENERATORS, generate
from iacodwa_gym.maps.grid import MapError
from iacodwa_gym.registration import ENV_ID, register_envs
from iacodwa_gym.validation import reject_unknown

register_envs()  # idempotent; a subprocess may import this module first

#: Reset seeds. Training episodes draw theirs from TRAIN_SEEDS, the periodic evaluation during
#: training uses EVAL_SEEDS; both ranges lie above anything evaluate.py uses by default (0...),
#: so shipped-model numbers reported with small seeds are on maps never seen in training.
TRAIN_SEEDS: tuple[int, int] = (2**31, 2**32)
EVAL_SEEDS: tuple[int, int] = (2**30, 2**31)

#: Generator families a ``map="mixed"`` training env draws from.
MIXED_FAMILIES: tuple[str, ...] = GENERATOR_FAMILIES


def _families(map_spec: Any) -> tuple[str, ...] | None:
    """The families a map spec randomises over, or None for a fixed map."""
    if isinstance(map_spec, str) and map_spec == "mixed":
        return MIXED_FAMILIES
    if isinstance(map_spec, str) and map_spec in GENERATORS:
        return (map_spec,)
    if isinstance(map_spec, (list, tuple)):
        if len(map_spec) == 0:
            raise ValueError("map: an empty list of generator families")
        reject_unknown("map", map_spec, GENERATORS, what="generator family", error=ValueError)
        return tuple(str(m) for m in map_spec)
    return None


def _size_spec(size: Any) -> Any:
    """YAML lists -> generator size tuples: n, [rows, cols], [[rmin, rmax], [cmin, cmax]]."""
    if isinstance(size, list):
        return tuple(_size_spec(s) for s in size)
    return size


#: Curriculum: generator keyword -> (value at difficulty 0, value at difficulty 1). The
#: generators expose no difficulty of their own; these knobs set how cluttered a map is.
#: Difficulty 1 is each family's default (or the configured value).
CURRICULUM_KNOBS: dict[str, tuple[str, float, float]] = {
    "rectangles": ("density", 0.05, 0.2),
    "caves": ("fill", 0.30, 0.45),
}


class RandomMapEnv(gym.Wrapper):
    """IndoorAGV-v0 with a fresh map, start and goal every episode, across generator families.

    Each ``reset`` draws, from this wrapper's own generator, a family (uniformly from
    ``map``) and an episode seed in ``seed_range``; the map is generated from that seed
    (``iacodwa_gym.maps.generators.generate``, start and goal in its metadata) and handed to the env
    as the ``map`` reset option, with the same seed for the env's own draws (the heading).
    Training and evaluation use disjoint seed ranges (``TRAIN_SEEDS``, ``EVAL_SEEDS``), so the
    evaluation maps are held apart from the training maps.

    Args:
        map: a family name, ``"mixed"`` (all of ``MIXED_FAMILIES``), a list of families, or a
            fixed map the env accepts (then only start/goal vary, as the env draws them).
        map_size: generated map size in cells: ``n``, ``[rows, cols]``, or
            ``[[rmin, rmax], [cmin, cmax]]`` to draw rows and columns per episode (inclusive).
        generator_kwargs: ``{family: {keyword: value}}`` passed to that family's generator.
        seed_range: ``[low, high)`` for the episode seeds.
        corner_fraction: the share in [0, 1] of episodes (on generated maps) whose start and
            goal are far corners instead of the generator's pair: with that probability a
            corner is drawn and :func:`~iacodwa_gym.maps.corners.far_corners` places the
            start near it and the goal near the opposite one (0, the default, draws nothing
            more: the episodes are those of a wrapper without the option).
        **env_kwargs: the other IndoorAGV-v0 keywords (robot, n_beams, reward_weights, ...),
            validated by the env.
    """

    def __init__(
        self,
        map: Any = "mixed",
        map_size: Any = 20,
        generator_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
        seed_range: tuple[int, int] = TRAIN_SEEDS,
        corner_fraction: float = 0.0,
        **env_kwargs: Any,
    ) -> None:
        if (
            isinstance(corner_fraction, bool)
            or not isinstance(corner_fraction, (int, float))
            or not 0.0 <= corner_fraction <= 1.0
        ):
            raise ValueError(f"corner_fraction must be a number in [0, 1], got {corner_fraction!r}")
        self.corner_fraction = float(corner_fraction)
        low, high = (int(v) for v in seed_range)
        if not 0 <= low < high:
            raise ValueError(f"seed_range must satisfy 0 <= low < high, got {seed_range}")
        self.seed_range = (low, high)
        self.families = _families(map)
        self.map_size = _size_spec(map_size)
        self.generator_kwargs = {k: dict(v) for k, v in (generator_kwargs or {}).items()}
        if self.families is not None:
            unknown = sorted(set(self.generator_kwargs) - set(self.families))
            if unknown:
                raise ValueError(
                    f"generator_kwargs: famil(ies) {unknown} not in map {list(self.families)}"
                )
        self.env_kwargs = dict(env_kwargs)
        self.difficulty = 1.0
        if self.families is None:
            # map_size means nothing to a fixed map; a size range would only confuse the env
            inner_kwargs = dict(env_kwargs, map=map)
        else:
            inner_kwargs = dict(env_kwargs, map=self.families[0])
        # choice: the bare env (no gym.make checker wrappers), as before.
        super().__init__(gym.make(ENV_ID, **inner_kwargs).unwrapped)
        self._episode_rng: np.random.Generator | None = None
        self.family: str | None = None
        if self.families is not None:  # generate one map of each family now: bad kwargs fail here
            rng = np.random.default_rng(0)
            for family in self.families:
                self._generate(family, rng)

    def _generate(self, family: str, rng: np.random.Generator) -> Any:
        kwargs = dict(self.generator_kwargs.get(family, {}))
        knob = CURRICULUM_KNOBS.get(family)
        if knob is not None and self.difficulty < 1.0:
            name, easy, hard = knob
            hard = float(kwargs.get(name, hard))
            kwargs[name] = easy + self.difficulty * (hard - easy)
        resolution = float(self.env_kwargs.get("map_resolution", 1.0))
        return generate(family, rng, size=self.map_size, resolution=resolution, **kwargs)

    def set_difficulty(self, difficulty: float) -> None:
        """Curriculum hook: 0 = open maps, 1 = the families' usual clutter (CURRICULUM_KNOBS)."""
        if not 0.0 <= difficulty <= 1.0:
            raise ValueError(f"difficulty must be in [0, 1], got {difficulty}")
        self.difficulty = float(difficulty)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        # The wrapper's own generator, seeded as gym.Env.reset seeds an env's np_random.
        if seed is not None or self._episode_rng is None:
            self._episode_rng, _ = seeding.np_random(seed)
        rng = self._episode_rng
        opts = dict(options or {})
        episode_seed = int(rng.integers(*self.seed_range))
        if self.families is not None and "map" not in opts:
            self.family = self.families[int(rng.integers(len(self.families)))]
            for _ in range(10):  # a generator that gives up: draw another seed
                try:
                    opts["map"] = self._generate(self.family, np.random.default_rng(episode_seed))
                    break
                except MapError:
                    episode_seed = int(rng.integers(*self.seed_range))
            else:
                raise MapError(f"{self.family}: 10 seeds in a row gave no map")
            if self.corner_fraction > 0.0 and rng.random() < self.corner_fraction:
                corner = int(rng.integers(4))
                pair = far_corners(opts["map"], corner, self.env.robot.radius)
                if pair is not None:  # else the generator's own start and goal
                    opts["start"], opts["goal"] = pair
        obs, info = self.env.reset(seed=episode_seed, options=opts or None)
        info = dict(info, family=self.family, episode_seed=episode_seed)
        return obs, info


class RecordEpisode(gym.Wrapper):
    """Records an episode from what ``reset`` and ``step`` return, nothing else.

    Attributes:
        start: ``reset``'s ``info["start"]`` (x, y), metres (None before the first reset).
        goal: ``reset``'s ``info["goal"]`` (x, y), metres.
        trajectory: (N, 3) poses (x, y, theta) from reset's and every step's ``info["pose"]``
            (equal to the env's own ``trajectory``).
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.start: tuple[float, float] | None = None
        self.goal: tuple[float, float] | None = None
        self._poses: list[tuple[float, float, float]] = []

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.start = info["start"]
        self.goal = info["goal"]
        self._poses = [info["pose"]]
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._poses.append(info["pose"])
        return obs, reward, terminated, truncated, info

    @property
    def trajectory(self) -> np.ndarray:
        """(N, 3) poses of the episode so far, the start included."""
        return np.array(self._poses, dtype=float).reshape(-1, 3)
