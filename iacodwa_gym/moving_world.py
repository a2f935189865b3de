"""The moving obstacles of one IndoorAGV-v0 env across its episodes (docs/CROWDS.md):
:class:`EnvMovers` holds the crowd's state (:class:`~iacodwa_gym.movers.Crowd`), the suite's
world of the episode, the movers' pymunk bodies in a world of the env's own, and the log of
their positions and velocities (metrics, the tracks a frame draws, copies of the env).

The env has one only with ``people=``, ``movers=`` or a suite of moving obstacles; without
them it runs exactly the code it always ran.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from iacodwa_gym.config import EnvConfig
from iacodwa_gym.maps.grid import OccupancyGrid
from iacodwa_gym.metrics import crowd_metrics
from iacodwa_gym.movers import Crowd
from iacodwa_gym.movers.suites import get_suite, world_movers, world_of_seed
from iacodwa_gym.physics import MoverBodies, StaticWorld
from iacodwa_gym.sensors import cast_rays_circles

MOVER_TRACK_STEPS = 30  # control periods of each mover's recent track drawn in a frame


class EnvMovers:
    """One env's moving obstacles.

    Args:
        config: the env's configuration (``people_spec``, ``movers``, ``suite``).
        dt: the control period, seconds.
    """

    def __init__(self, config: EnvConfig, dt: float) -> None:
        self.people_spec = config.people_spec
        self.dt = dt
        self.crowd = Crowd(config.people_spec, config.movers, dt) if config.has_movers else None
        # A suite with fixed worlds (docs/CROWDS.md, "Suites") replaces the movers at each reset.
        self.suite = get_suite(config.suite) if config.suite is not None else None
        self.world_id: int | None = None
        self.bodies: MoverBodies | None = None
        self.world: StaticWorld | None = None
        self.log: list[np.ndarray] = []  # positions at reset and after every control period
        self.vel_log: list[np.ndarray] = []
        self.hit = False

    @property
    def active(self) -> bool:
        """Whether this episode has movers."""
        return self.crowd is not None

    def reset(
        self,
        grid: OccupancyGrid,
        seed: int | None,
        rng: np.random.Generator,
        start: tuple[float, float],
        goal: tuple[float, float],
        radius: float,
    ) -> None:
        """The suite's world of ``seed`` (its movers' phases from ``rng``), then the movers'
        own generator, seeded from ``rng`` (drawn only with movers)."""
        if self.suite is not None and self.suite.worlds:
            self.world_id = world_of_seed(self.suite, seed, rng)
            specs = world_movers(self.suite, self.world_id, rng)
            self.crowd = Crowd(self.people_spec, specs, self.dt)
        if self.crowd is not None:
            crowd_rng = np.random.default_rng(int(rng.integers(2**63)))
            self.crowd.reset(grid, crowd_rng, start, goal, radius)
            self.log = [self.crowd.pos.copy()]
            self.vel_log = []
            self.hit = False

    def world_for(self, grid: OccupancyGrid, rectangles: Any) -> StaticWorld:
        """The env's own static world (never shared with other robots), kept across resets,
        with the previous episode's mover bodies removed."""
        if self.world is None or self.world.grid is not grid:
            self.world = StaticWorld(grid, rectangles)
            self.bodies = None
        if self.bodies is not None:
            self.bodies.remove()
        return self.world

    def add_bodies(self) -> None:
        """The movers' bodies at their reset positions, after the robot (a fresh space's
        order)."""
        assert self.crowd is not None and self.world is not None
        self.bodies = MoverBodies(self.world.space, self.log[0], self.crowd.radius)

    def decide(self, pose: tuple[float, float, float], v: float, radius: float) -> None:
        """The movers decide on the robot as it is now; pymunk moves them over the period."""
        x0, y0, th0 = pose
        self.crowd.step((x0, y0), (v * math.cos(th0), v * math.sin(th0)), radius)
        self.bodies.move(self.crowd.vel)

    def after_period(self) -> bool:
        """Log the period; whether the robot touched a mover in it."""
        self.log.append(self.crowd.pos)  # a new array every period
        self.vel_log.append(self.crowd.vel)
        self.hit = self.bodies.contacts.take()
        return self.hit

    def scan(self, x: float, y: float, theta: float, angles: np.ndarray, ranges: Any) -> None:
        """Shorten the beams ``ranges`` (in place) to the movers' discs."""
        cast_rays_circles(x, y, theta, angles, self.crowd.pos, self.crowd.radius, ranges)

    def step_info(self, observe: bool) -> dict[str, Any]:
        """``mover_collision`` and, with ``observe``, ``movers`` of a step's info."""
        info: dict[str, Any] = {"mover_collision": self.hit}
        if observe:
            info["movers"] = self.crowd.state()
        return info

    def metrics(
        self,
        trajectory: np.ndarray,
        robot_radius: float,
        reason: str,
        reference: float,
    ) -> dict[str, Any]:
        """The crowd metrics of the episode (:func:`iacodwa_gym.metrics.crowd_metrics`), the
        reference length (the static shortest start-goal path: SPL's l and the BARN-style
        score's) and the suite's world."""
        out = crowd_metrics(
            trajectory,
            np.asarray(self.log),
            self.crowd.radius,
            robot_radius,
            self.dt,
            reason,
            reference,
        )
        out["reference_length"] = float(reference)
        if self.world_id is not None:
            out["suite_world"] = self.world_id
        return out

    def frame(self) -> dict[str, Any]:
        """The movers' part of a :class:`~iacodwa_gym.rendering.FrameState`."""
        if self.crowd is None:
            return {"movers": None, "mover_radii": None, "mover_tracks": None}
        return {
            "movers": self.crowd.pos.copy(),
            "mover_radii": self.crowd.radius.copy(),
            "mover_tracks": np.asarray(self.log[-MOVER_TRACK_STEPS - 1 :]),
        }

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["bodies"] = None  # rebuilt from the log, as the robot from its drive
        state["world"] = None
        return state
