"""The paper's fusion (Section 5): a global planner's key nodes tracked by a DWA, as a policy.

Steps 1-7 of Section 5: plan a global path with key nodes (Step 2); take the key nodes one by
one as local sub-goals (Step 3); run the (improved) DWA towards the current one (Steps 4-5);
move on to the next key node once the current one is reached (Step 6); stop at the goal
(Step 7, the env ends the episode).

What the paper leaves open, chosen here (each switchable in :class:`FusionConfig`; the
reasons and measurements are in docs/DWA.md, "Fusion"):

* **Body clearance of the route** (``route_clearance``). Key nodes of an any-angle path sit on
  obstacle corners, those of a grid path at cell centres next to walls. Each interior key node
  is pushed up the map's distance field until the robot's body would clear the obstacles by
  ``route_clearance`` (or a local maximum of clearance is reached, e.g. a corridor's centre
  line), and a point is inserted where a straight segment between key nodes comes closer. If
  the planner finds no path on the map inflated by the robot's radius, the raw map is used.
* **Switching** (``advance``). "radius": the next key node becomes the sub-goal within
  ``switch_radius`` of the current one (Step 6 as written). "sight": also as soon as the next
  key node is in clear sight (the straight line to it keeps the body ``sight_clearance`` away
  from obstacles) and the current one is within ``sight_radius`` (the robot has rounded the
  corner and the current key node no longer guides it), or when the robot is within twice
  ``switch_radius`` and already beyond the current key node along the next leg.
* **Where the rollouts are scored** (``horizon``). "fixed": at the end of the forecast period
  (Table 2: 3 s). "adaptive": at the time the sub-goal is reached at top speed, and with
  ``turn_eval`` no later than ``min_eval_time`` plus the time to turn towards it at
  ``corner_turn_rate * omega_max`` (so a robot facing its sub-goal scores its rollouts after
  ``min_eval_time``), clipped to [``min_eval_time``, ``predict_time``]. The
  heading term of Eqs. (23)/(26) is then measured near the sub-goal rather than metres beyond
  it (at 0.7 m/s a 3 s rollout is 2.1 m long, key nodes are 1-3 m apart), and a sharp turn is
  scored by arcs that complete it soon instead of wide arcs that end aligned. Admissibility
  (Eq. 21) still covers the whole forecast period, so safety is unchanged.
* **Corners**: with ``corner_tolerance`` > 0 the speed is limited so that a circular turn
  (towards the sub-goal now, and at the sub-goal towards the next key node, less the braking
  distance) stays within that distance of the corner; ``turn_rate_cap`` caps the DWA's turn
  rate (constant-omega rollouts with a fast turn rate but a slow angular acceleration make the
  robot overshoot and spin); ``body_margin`` enlarges the body the DWA checks;
  with ``align_tolerance`` a robot at rest at the start of an episode or of a re-plan first
  turns on the spot until it faces its first sub-goal within that angle, which a
  differential drive can do and a wide arc wastes length (and a turn) on.
* **Eq. (24)** (``safety_reference``): R measured from the robot's centre ("centre", the
  article's point robot on a grid, R = sqrt(2)/4 L) or from its body ("body").
* **Stuck recovery**: if the remaining route length has not dropped by ``progress_epsilon`` for
  ``stuck_time`` seconds, or the DWA finds no admissible velocity for ``stuck_steps`` steps in
  a row, the global path is re-planned from the robot's current position (at most
  ``max_replans`` times). Pure DWA (no global planner) never re-plans: its failure modes are
  what the paper's Section 6.2 shows.
* **Moving obstacles** (``moving_obstacles``, not in the article; docs/DWA.md, "Moving
  obstacles"): the DWA scores its rollouts against movers predicted at constant velocity,
  taken from ``info["movers"]`` where the env gives them, else (``"auto"``, in an env whose
  step info says it has movers, ``info["mover_collision"]``; or ``"scan"``) estimated from the
  scan by :class:`planners.moving.MoverTracker`. With ``blocked_time`` (ours), a route whose
  segment to the sub-goal a predicted mover has blocked for that long while the robot made
  no progress is re-planned with the blocking movers' discs as temporary obstacles (within
  ``max_replans``). Without movers none of this runs.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.validation import ConfigError, check_bool, check_number, reject_unknown
from planners.dwa import DWAConfig, DWAPlanner
from planners.moving import (
    Movers,
    MoverTracker,
    TrackerConfig,
    as_movers,
    block_discs,
    predict,
    route_blocked,
)
from planners.policy import Policy
from planners.registry import make_planner
from planners.route import (
    RIDGE_GRADIENT,
    clear_route,
    distance_gradient,
    polyline_corners,
    segment_clearance,
)
from planners.spacetime import free_lattice, search, time_to_go
from planners.turning import turn_command

_HORIZONS = ("fixed", "adaptive")
_MOVING = ("auto", "info", "scan", "off")
_ADVANCES = ("radius", "sight")
_SEARCH_SUBSTEPS = 5  # sub-steps a period of mover_search checks the discs at
_ESCAPE_COMFORT = 100.0  # metres: search_escape's nearness counts every mover in the horizon
_ESCAPE_SLACK = 0.01  # metres: margin_escape's body lies this far inside the clearance
_MARGIN_SEARCH_SLACK = 0.015  # metres: margin_search keeps the robot's centre radius + this off
_MARGIN_SEARCH_SPEED = 0.2  # m/s: margin_search's top speed
_MARGIN_SEARCH_GAIN = 0.2  # seconds of the time to go margin_search's sequence must gain ...
_MARGIN_SEARCH_MOVING = 0.05  # m/s: ... unless it drives the robot faster than this already
_SIGHT_BISECTIONS = 5  # bisection steps of the furthest point of a leg in sight
_BACK_OFF = 0.2  # metres: how far up the distance field a backing-off sub-goal lies


@dataclass(frozen=True)
class FusionConfig:
    """How a fusion policy is put together.

    Attributes:
        planner: global planner registry name, or None to drive straight at the goal.
        planner_params: keyword parameters of the global planner.
        improved_dwa: Eq. (26) (True) or Eq. (23) (False).
        dwa_params: overrides of ``DWAConfig`` fields (limits come from the robot preset).
        route: "key_nodes" (the planner's key nodes), "corners" (every direction change of
            the planner's polyline, for planners without key nodes).
        switch_radius: metres: the next key node becomes the sub-goal within this distance.
        switch_needs_sight: the next key node counts only where the body fits along the
            straight line to it (centre clearance >= the robot's radius): within
            ``switch_radius`` the switch needs that sight (or the robot within its radius of
            the current key node), so does the "passed" switch of ``advance="sight"``, and
            the DWA's rollouts that pass the current key node aim at the furthest point of
            the next leg in that sight instead of the next key node (none in sight: at the
            current key node alone). So a key node that leads around an obstacle is not
            dropped, nor aimed past, in clutter (BARN).
        stuck_time: seconds without progress before re-planning.
        progress_epsilon: metres of route that count as progress.
        stuck_steps: consecutive steps without an admissible velocity before re-planning.
        max_replans: re-plans allowed per episode.
        obstacles: "map" (the map's distance field, the paper's setting) or "scan" (the lidar
            hit points: ``info["scan_points"]`` where ``info["scan_hit"]``).
        route_clearance: metres of body clearance the route is pushed to (0: the planner's
            key nodes unchanged).
        advance: "radius" or "sight" (see the module docstring).
        sight_radius: metres: with ``advance="sight"``, how near the current key node the
            robot must be before a clear sight of the next one switches to it.
        sight_clearance: metres of body clearance a sight line needs.
        horizon: "fixed" or "adaptive" forecast period (see the module docstring).
        min_eval_time: seconds, the earliest adaptive evaluation time.
        corner_tolerance: metres; > 0 slows the robot before a sharp turn at the sub-goal,
            so that a circular turn at ``corner_turn_rate * omega_max`` would pass within this
            distance of the key node (0: off).
        corner_turn_rate: fraction of the robot's top turn rate a corner is planned with.
        safety_reference: "body" or "centre": where Eq. (24)'s R is measured from (the
            DWA's ``safety_reference``).
        body_margin: metres added to the robot's radius in the DWA (its ``robot_radius``), for
            the mismatch between the rollouts of Eq. (18) and the simulated body. While the
            robot is inside that margin, its sub-goal is a point 0.2 m along the distance
            field's gradient (backing off), so that it does not freeze facing the obstacle.
        admissibility: the DWA's reading of Eq. (21), "whole" or "braking" (``DWAConfig``).
        turn_eval: with ``horizon="adaptive"``, also score earlier when a turn is needed.
        turn_rate_cap: rad/s, an upper bound on the DWA's turn rate (None: the robot's).
        align_tolerance: radians; at the start of an episode and of every re-plan, a robot at
            rest whose heading error towards its first sub-goal exceeds this holds its speed
            at 0 and turns on the spot until the error is within it (None: off); the turn is
            commanded by ``planners.turning.turn_command`` (braking so as not to overshoot),
            not by the DWA's arcs.
        route_piece: metres; with ``route_clearance`` the route's segments are cut into pieces
            no longer than this before the band moves them (shorter pieces let the route bend
            to a gap's centre line and enter it along its axis).
        moving_obstacles: where the DWA's moving obstacles come from (docs/DWA.md, "Moving
            obstacles"): "auto" (``info["movers"]`` where the env gives them, else, in an env
            with movers (its step info has ``mover_collision``), tracked from the scan), "info"
            (only ``info["movers"]``), "scan" (always tracked from the scan) or "off". Without
            movers every choice is the static fusion, exactly.
        tracker_params: ``planners.moving.TrackerConfig`` fields for the scan tracker.
        blocked_time: seconds; when a mover predicted over ``blocked_horizon`` has sat on the
            segment from the robot to its sub-goal for this long and the route has made no
            progress for as long, re-plan with the blocking movers' discs blocked (counts
            against ``max_replans``). None: off.
        blocked_horizon: seconds of constant-velocity prediction for ``blocked_time``.
        mover_search: among movers, the command comes from a search in space and time
            (``planners.spacetime``, docs/DWA.md "Moving obstacles: the space-time search")
            instead of the DWA's arcs: sequences of commands against the movers predicted at
            constant velocity. Without movers: nothing changes.
        search_horizon: seconds of commands ``mover_search`` plans over.
        search_margin: metres ``mover_search`` keeps from the movers at the start ...
        search_margin_rate: ... plus these metres a second of prediction.
        search_beam: states ``mover_search`` keeps a period.
        search_comfort: metres beyond the margin within which a mover costs ...
        search_comfort_weight: ... these seconds per metre and second spent there.
        search_braking: with ``mover_search``, a sequence must also stay able to stop short
            of every mover ahead of the robot at the end of each period (v^2 / 2 lin_dec).
        search_escape: with ``mover_search``, when no sequence towards the goal stays clear
            over the horizon (the beam, kept by time to go, holds no way out), the search
            runs again keeping the sequences farthest from the movers (summed nearness), and
            its first command is taken if its sequence stays clear longer.
        margin_escape: while the robot is inside its ``body_margin``, the DWA checks a body
            1 cm inside the clearance the robot has (never less than the radius + 1 cm)
            instead of the margin's, so a move that keeps the clearance is admissible: the
            robot backs off instead of freezing where no move regains the margin at once, and
            on a ridge (a passage narrower than the margin allows) it drives on to its
            sub-goal instead of staying put. Off by default, on in ``iacodwa-plus`` (docs/DWA.md,
            "margin_escape").
        margin_search: while the robot is inside its ``body_margin`` among no movers, its
            command comes from :func:`planners.spacetime.search` over command sequences
            against the static map (centre 1.5 cm beyond the radius off obstacles, at most
            0.2 m/s, towards the sub-goal and on along the route), when the best sequence
            stays clear over ``search_horizon`` and either reaches the goal or gains at least
            0.2 s of the time to go (a sequence that only waits is no way out); else the
            margin's back-off. Once the search drives the robot, it does until the DWA has an
            admissible arc again. For passages the margin does not fit in, where a robot that
            backs off swings from one side's margin to the other's (BARN). Off by default, on
            in ``iacodwa-plus`` (docs/DWA.md, "margin_search").
    """

    planner: str | None = "iaco"
    planner_params: dict[str, Any] = dataclasses.field(default_factory=dict)
    improved_dwa: bool = True
    dwa_params: dict[str, Any] = dataclasses.field(default_factory=dict)
    route: str = "key_nodes"
    switch_radius: float = 0.5
    switch_needs_sight: bool = False
    stuck_time: float = 8.0
    progress_epsilon: float = 0.1
    stuck_steps: int = 10
    max_replans: int = 0
    obstacles: str = "map"
    route_clearance: float = 0.0
    advance: str = "radius"
    sight_radius: float = 1.5
    sight_clearance: float = 0.05
    horizon: str = "fixed"
    min_eval_time: float = 0.5
    corner_tolerance: float = 0.0
    corner_turn_rate: float = 0.5
    safety_reference: str = "body"
    body_margin: float = 0.03
    admissibility: str = "whole"
    turn_eval: bool = True
    turn_rate_cap: float | None = None
    align_tolerance: float | None = None
    route_piece: float = 1.0
    moving_obstacles: str = "auto"
    tracker_params: dict[str, Any] = dataclasses.field(default_factory=dict)
    blocked_time: float | None = None
    blocked_horizon: float = 1.0
    mover_search: bool = False
    search_horizon: float = 3.0
    search_margin: float = 0.05
    search_margin_rate: float = 0.05
    search_beam: int = 300
    search_comfort: float = 0.5
    search_comfort_weight: float = 5.0
    search_braking: bool = True
    search_escape: bool = True
    margin_escape: bool = False
    margin_search: bool = False

    def __post_init__(self) -> None:
        me = "FusionConfig"
        choices = (
            ("route", ("key_nodes", "corners")),
            ("obstacles", ("map", "scan")),
            ("horizon", _HORIZONS),
            ("advance", _ADVANCES),
            ("admissibility", ("whole", "braking")),
            ("safety_reference", ("body", "centre")),
            ("moving_obstacles", _MOVING),
        )
        for name, valid in choices:
            reject_unknown(me, [getattr(self, name)], valid, what=name)
        for name in (
            "improved_dwa",
            "turn_eval",
            "switch_needs_sight",
            "mover_search",
            "search_braking",
            "search_escape",
            "margin_escape",
            "margin_search",
        ):
            check_bool(me, name, getattr(self, name), error=ConfigError)
        for name in (
            "switch_radius",
            "stuck_time",
            "progress_epsilon",
            "sight_radius",
            "min_eval_time",
            "route_piece",
            "blocked_horizon",
            "search_horizon",
        ):
            check_number(me, name, getattr(self, name), low=0.0, low_open=True, error=ConfigError)
        check_number(
            me,
            "corner_turn_rate",
            self.corner_turn_rate,
            low=0.0,
            high=1.0,
            low_open=True,
            error=ConfigError,
        )
        for name in (
            "route_clearance",
            "sight_clearance",
            "corner_tolerance",
            "body_margin",
            "search_margin",
            "search_margin_rate",
            "search_comfort",
            "search_comfort_weight",
        ):
            check_number(me, name, getattr(self, name), low=0.0, error=ConfigError)
        for name in ("stuck_steps", "max_replans", "search_beam"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{me}.{name} must be an integer >= 0, got {value!r}")
        if self.search_beam < 1:
            raise ConfigError(f"{me}.search_beam must be >= 1, got {self.search_beam!r}")
        if self.turn_rate_cap is not None:
            check_number(
                me, "turn_rate_cap", self.turn_rate_cap, low=0.0, low_open=True, error=ConfigError
            )
        if self.blocked_time is not None:
            check_number(
                me, "blocked_time", self.blocked_time, low=0.0, low_open=True, error=ConfigError
            )
        try:  # an unknown or bad tracker field fails here, not at the first tracked scan
            TrackerConfig.from_dict(self.tracker_params)
        except ConfigError as err:
            raise ConfigError(f"{me}.tracker_params: {err}") from None
        if self.align_tolerance is not None:
            check_number(
                me,
                "align_tolerance",
                self.align_tolerance,
                low=0.0,
                high=math.pi,
                low_open=True,
                error=ConfigError,
            )
        if "improved" in self.dwa_params:
            raise ConfigError(
                f"{me}.dwa_params: 'improved' is no DWAConfig field here: Eq. 23 or 26 is"
                " improved_dwa"
            )
        dwa_fields = [f.name for f in dataclasses.fields(DWAConfig) if f.name != "improved"]
        reject_unknown(f"{me}.dwa_params", self.dwa_params, dwa_fields, what="DWAConfig field")
        if self.planner is not None:
            try:  # an unknown planner name or parameter fails here, not at the first reset
                make_planner(self.planner, **self.planner_params)
            except ValueError as err:
                raise ConfigError(f"{me}.planner: {err}") from None


#: The article's IACO-DWA as published (Section 5; the readings where it is silent are in
#: docs/DWA.md, "The article's method"): the full IACO with R = 0.5 (Section 6.3.1), Eq. (26),
#: Table 2's DWA, key nodes as sub-goals one after the other (Step 6: the next one within
#: ``switch_radius``), no re-planning, no margin on the body.
ARTICLE_IACODWA = FusionConfig(planner="iaco", planner_params={"R": 0.5}, improved_dwa=True)

#: Our refinements of the article's fusion, each a named switch: the FusionConfig fields it
#: sets (reasons and measurements in docs/DWA.md, "Fusion"; each switched alone in the ablation
#: table, ``python scripts/ablate_fusion.py``). ``iacodwa-plus`` has them all.
REFINEMENTS: dict[str, dict[str, Any]] = {
    # ants ranked by their key-node length, bounded pheromone, the key-node path pulled taut
    # (planner ``iaco-fusion`` = ``iaco-taut``, docs/PLANNERS.md "Extensions")
    "taut_planner": {"planner": "iaco-fusion"},
    "route_clearance": {"route_clearance": 0.1},
    "sight_switching": {"advance": "sight"},
    "adaptive_horizon": {"horizon": "adaptive"},
    "corner_speed": {"corner_tolerance": 0.01, "corner_turn_rate": 0.7},
    "turn_rate_cap": {"turn_rate_cap": math.radians(90.0)},
    "turn_on_the_spot": {"align_tolerance": math.radians(10.0)},
    # key nodes switched to, and aimed at past the current one, only in the body's sight
    "sight_checked_switching": {"switch_needs_sight": True},
    # inside the body margin, the DWA checks the clearance the robot has (docs/DWA.md)
    "margin_escape": {"margin_escape": True},
    # inside the body margin, command sequences searched against the map (docs/DWA.md)
    "margin_search": {"margin_search": True},
    "centre_safety": {"safety_reference": "centre"},
    # Eq. (24)'s R = 0.25 m instead of Table 2's 0.35 m (the only refinement that sets
    # dwa_params, so switching it off restores the article's empty dwa_params)
    "safety_distance": {"dwa_params": {"safety_distance": 0.25}},
    "braking_admissibility": {"admissibility": "braking"},
    "replanning": {"max_replans": 5},
    # re-plan round a mover that blocks the route (moving obstacles, docs/DWA.md)
    "blocked_replanning": {"blocked_time": 3.0},
    # among movers, command sequences searched in space and time instead of the DWA's arcs
    "spacetime_search": {"mover_search": True},
}


def refined(base: FusionConfig, names: Any = tuple(REFINEMENTS)) -> FusionConfig:
    """``base`` with the refinements ``names`` (keys of :data:`REFINEMENTS`) switched on."""
    names = list(names)
    reject_unknown("refined", names, REFINEMENTS, what="refinement")
    fields: dict[str, Any] = {}
    for name in names:
        fields.update(REFINEMENTS[name])
    return dataclasses.replace(base, **fields)


def unrefined(base: FusionConfig, names: Any) -> FusionConfig:
    """``base`` with the refinements ``names`` switched back to the article's values."""
    names = list(names)
    reject_unknown("unrefined", names, REFINEMENTS, what="refinement")
    fields: dict[str, Any] = {}
    for name in names:
        fields.update({k: getattr(ARTICLE_IACODWA, k) for k in REFINEMENTS[name]})
    return dataclasses.replace(base, **fields)


#: Our tracking refinements without the planner's (for fusions of other global planners).
_TRACKING = [name for name in REFINEMENTS if name != "taut_planner"]

PRESETS: dict[str, FusionConfig] = {
    # The article's traditional DWA (Eq. 23) and improved DWA (Eq. 26), straight at the goal.
    "dwa": FusionConfig(planner=None, improved_dwa=False),
    "idwa": FusionConfig(planner=None, improved_dwa=True),
    "iacodwa": ARTICLE_IACODWA,
    # Ours: the article's fusion with every refinement of REFINEMENTS.
    "iacodwa-plus": refined(ARTICLE_IACODWA),
    # The stand-in for the existing fusion [35]: the traditional ACO's grid path, every corner
    # of it a sub-goal in turn (Step 6 as written: no skipping of key nodes in sight, which would
    # amount to the key-node optimisation of IACO, Section 3.2.4), the traditional DWA with the
    # weights the article gives for [35] (Section 6.3.1: sigma 0.3, tau 0.05, gamma 0.2).
    "acodwa": FusionConfig(
        planner="aco",
        improved_dwa=False,
        route="corners",
        dwa_params={"sigma": 0.3, "tau": 0.05, "gamma": 0.2},
    ),
    # Baselines of ours: A* + key nodes and Theta*, tracked with our refinements.
    "astar-dwa": refined(FusionConfig(planner="astar-key", improved_dwa=True), _TRACKING),
    "theta-dwa": refined(
        FusionConfig(planner="theta", improved_dwa=True, route="corners"), _TRACKING
    ),
}


def make_fusion_policy(name: str, seed: int | None = None, **overrides: Any) -> FusionPolicy:
    """A fusion preset by name, with ``FusionConfig`` field overrides."""
    reject_unknown("make_fusion_policy", [name], PRESETS, what="fusion preset")
    reject_unknown(name, overrides, [f.name for f in dataclasses.fields(FusionConfig)], "option")
    return FusionPolicy(dataclasses.replace(PRESETS[name], **overrides), seed=seed)


def _no_cost(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
    """No time to go anywhere (``search_escape``'s sequences pay only their nearness)."""
    return np.zeros(x.shape)


def _wrap_angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _turn_speed(phi: float, omega: float, tol: float) -> float | None:
    """Speed at which a circular turn by ``phi`` radians at turn rate ``omega`` stays within
    ``tol`` metres of the corner: ``omega * tol / (1 / cos(phi / 2) - 1)``; None: no limit."""
    half = 0.5 * phi
    if half < 1e-6:
        return None
    bulge = 1.0 / max(math.cos(half), 1e-6) - 1.0
    return omega * tol / bulge


# --------------------------------------------------------------------------- the policy
class FusionPolicy(Policy):
    """A global planner + DWA tracker played as a policy (see the module docstring)."""

    def __init__(self, config: FusionConfig, seed: int | None = None) -> None:
        super().__init__(seed)
        self.config = config
        self.plan_result: Any = None

    # ------------------------------------------------------------------ episode set-up
    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.grid: OccupancyGrid = info["grid"]
        self.robot = info["robot"]
        self.goal = np.asarray(info["goal"], dtype=float)
        dwa_params = {"dt": float(info.get("dt", self.robot.dt)), **self.config.dwa_params}
        dwa_params.setdefault("safety_reference", self.config.safety_reference)
        dwa_params.setdefault("admissibility", self.config.admissibility)
        dwa_params.setdefault("robot_radius", self.robot.radius + self.config.body_margin)
        if self.config.turn_rate_cap is not None:
            dwa_params.setdefault("omega_max", min(self.robot.omega_max, self.config.turn_rate_cap))
        dwa_config = DWAConfig.from_robot(
            self.robot, improved=self.config.improved_dwa, **dwa_params
        )
        self.dwa = DWAPlanner(dwa_config, grid=self.grid)
        self.dt = dwa_config.dt
        self.replans = 0
        self._stalled_steps = 0
        self._tracker: MoverTracker | None = None  # built at the first scan it must track
        self.movers: Movers | None = None  # the movers the last step used
        self.goal_tolerance = float(info.get("goal_tolerance", 0.0))
        self._lattices: dict[float, tuple[np.ndarray, float]] = {}  # the searches' (_lattice)
        self._margin_searching = False  # margin_search drove the last step
        self._plan(np.asarray(info["start"], dtype=float))

    def _plan(self, origin: np.ndarray, grid: OccupancyGrid | None = None) -> None:
        """Global path and route from ``origin`` to the goal (or just the goal).

        ``grid``: a copy of the map with temporary obstacles (movers' discs) to plan on
        first; the map itself when that has no path.
        """
        self.index = 0
        self.route_grid = self.grid  # the map the route was planned on
        self._blocked_since: float | None = None
        self._best_remaining = math.inf
        self._aligning = False  # turning on the spot (align_tolerance)
        self._align_best = math.inf  # its smallest heading error so far
        self._fresh = True  # no step taken since this plan
        self._last_progress_time = 0.0
        self._time = 0.0
        if self.config.planner is None:
            self.route = np.array([origin, self.goal])
            return
        seed = None if self.seed is None else int(self.seed) + 7919 * self.replans
        planner = make_planner(self.config.planner, seed=seed, **self.config.planner_params)
        result = None
        grids = (self.grid.inflate(self.robot.radius), self.grid)
        if grid is not None:
            grids = (grid.inflate(self.robot.radius), grid, *grids)
        for i, g in enumerate(grids):
            result = planner.plan(g, origin, self.goal)
            if result.found:
                if grid is not None and i < 2:
                    self.route_grid = grid
                break
        self.plan_result = result
        if result is None or not result.found:
            # No global path: head for the goal and let the DWA do what it can.
            self.route = np.array([origin, self.goal])
            return
        path = np.asarray(result.path, dtype=float)
        if self.config.route == "key_nodes" and len(result.key_nodes) >= 2:
            route = np.asarray(result.key_nodes, dtype=float)
        else:
            route = polyline_corners(path)
        if self.config.route_clearance > 0:
            route = clear_route(
                self.route_grid,
                route,
                self.robot.radius,
                self.config.route_clearance,
                piece=self.config.route_piece,
            )
        self.global_path = path
        self.key_nodes = route
        self.route = route

    # ------------------------------------------------------------------ control
    def _advance(self, pose: np.ndarray, targets: np.ndarray) -> None:
        cfg = self.config
        r = self.robot.radius
        while self.index < len(targets) - 1:
            cur, nxt = targets[self.index], targets[self.index + 1]
            d = float(np.hypot(*(pose[:2] - cur)))
            if d <= cfg.switch_radius and (
                not cfg.switch_needs_sight or d <= r or self._body_clear(pose[:2], nxt, r)
            ):
                self.index += 1
                continue
            if cfg.advance == "sight" and d <= cfg.sight_radius:
                passed = float((pose[:2] - cur) @ (nxt - cur)) > 0.0
                if (
                    passed
                    and d <= 2.0 * cfg.switch_radius
                    and (not cfg.switch_needs_sight or self._body_clear(pose[:2], nxt, r))
                ):
                    self.index += 1  # beyond the key node along the next leg: it is passed
                    continue
                if self._body_clear(pose[:2], nxt, r + cfg.sight_clearance):
                    self.index += 1
                    continue
            break

    def _in_sight_along(self, p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """``b`` if the body fits along the line from ``p`` to it, else the furthest point of
        the segment a-b found so (bisection, 1/32 of the segment); None if not even ``a``, or
        if no point past ``a`` is (to 1/32)."""
        r = self.robot.radius
        if self._body_clear(p, b, r):
            return b
        if not self._body_clear(p, a, r):
            return None
        lo, hi = 0.0, 1.0
        for _ in range(_SIGHT_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if self._body_clear(p, a + mid * (b - a), r):
                lo = mid
            else:
                hi = mid
        return a + lo * (b - a) if lo > 0.0 else None

    def _body_clear(self, a: np.ndarray, b: np.ndarray, clearance: float) -> bool:
        """Whether the straight line a-b is in sight and keeps its centre ``clearance`` off."""
        g = self.route_grid
        return g.line_of_sight(a, b) and segment_clearance(g, a, b)[0] >= clearance

    def _eval_time(self, goal: np.ndarray, pose: np.ndarray) -> float | None:
        """When the DWA reads its terms this step (see ``FusionConfig.horizon``); None: end."""
        if self.config.horizon == "fixed":
            return None
        base = self.dwa.config
        a = goal - pose[:2]
        d = float(np.hypot(*a))
        t = d / base.v_max
        if self.config.turn_eval:
            psi = abs(_wrap_angle(math.atan2(a[1], a[0]) - pose[2]))
            rate = self.config.corner_turn_rate * base.omega_max
            t = min(t, self.config.min_eval_time + psi / rate)
        return min(max(t, self.config.min_eval_time), base.predict_time)

    def _turns_on_the_spot(self, pose: np.ndarray, speed: float, goal: np.ndarray) -> bool:
        """Whether to hold the speed at 0 and turn in place (``FusionConfig.align_tolerance``).

        Only at the first step of a plan (the start of the episode, or a re-plan), and only if
        the robot is at rest (it can stop within one step), faces more than
        ``align_tolerance`` away from ``goal``, and could then drive straight at it (the line
        keeps the body ``sight_clearance`` off obstacles); then until it faces ``goal``
        within ``align_tolerance``, or until it has gained no heading for ``stuck_time``.
        While it gains heading this is no stall (a slow robot needs seconds for 180 deg; it
        can gain at most pi, so this cannot last)."""
        tol = self.config.align_tolerance
        if tol is None:
            return False
        a = goal - pose[:2]
        psi = abs(_wrap_angle(math.atan2(a[1], a[0]) - pose[2]))
        if self._fresh:
            self._fresh = False
            at_rest = abs(speed) <= self.dwa.config.dec_v * self.dt + 1e-9
            if at_rest and psi > tol:
                need = self.robot.radius + self.config.sight_clearance
                self._aligning = self._body_clear(pose[:2], goal, need)
        if self._aligning and (
            psi <= tol or self._time - self._last_progress_time >= self.config.stuck_time
        ):
            self._aligning = False  # aligned, or the turn makes no headway: drive on
        if self._aligning and psi < self._align_best - 1e-3:
            self._align_best = psi
            self._last_progress_time = self._time
        return self._aligning

    def _speed_limit(
        self, pose: np.ndarray, goal: np.ndarray, next_goal: np.ndarray | None
    ) -> float | None:
        """Top speed now so that the turn at the sub-goal stays within ``corner_tolerance``.

        A circular arc of radius rho tangent to both legs of a turn by phi passes the corner at
        rho (1 / cos(phi / 2) - 1); at the turn rate ``corner_turn_rate * omega_max`` that
        radius is driven at ``v = omega rho``. Before the corner the limit rises with the
        braking distance, ``sqrt(v^2 + 2 dec_v d)``.
        """
        tol = self.config.corner_tolerance
        if tol <= 0:
            return None
        cfg = self.dwa.config
        omega = self.config.corner_turn_rate * cfg.omega_max
        a = goal - pose[:2]
        # The turn the robot must make now, towards the sub-goal.
        psi = abs(float(_wrap_angle(math.atan2(a[1], a[0]) - pose[2])))
        limit = _turn_speed(psi, omega, tol)
        if next_goal is None:
            # Final approach: arrive as if to stop at the goal (sqrt(2 dec_v d)), and no faster
            # than the turn rate allows on the arc that reaches it (radius d / (2 sin psi) at
            # heading error psi), so the robot neither sweeps past a goal it must hit within
            # a few centimetres nor overshoots into what lies behind it.
            d = float(np.hypot(*a))
            v_goal = math.sqrt(2.0 * cfg.dec_v * d)
            s = math.sin(min(psi, math.pi / 2))
            if s > 1e-6:
                v_goal = min(v_goal, omega * d / (2.0 * s))
            return v_goal if limit is None else min(limit, v_goal)
        b = next_goal - goal
        na, nb = float(np.hypot(*a)), float(np.hypot(*b))
        if na < 1e-9 or nb < 1e-9:
            return limit
        phi = math.acos(float(np.clip(a @ b / (na * nb), -1.0, 1.0)))
        v_corner = _turn_speed(phi, omega, tol)
        if v_corner is None:
            return limit
        ahead = math.sqrt(v_corner**2 + 2.0 * cfg.dec_v * na)
        return ahead if limit is None else min(limit, ahead)

    def act(self, obs: Any) -> np.ndarray:
        pose = np.asarray(self.info["pose"], dtype=float)
        velocity = np.asarray(self.info["velocity"], dtype=float)
        targets = self.route[1:]
        self._advance(pose, targets)
        goal = targets[self.index]
        next_goal = targets[self.index + 1] if self.index + 1 < len(targets) else None
        if next_goal is not None and self.config.switch_needs_sight:
            next_goal = self._in_sight_along(pose[:2], goal, next_goal)
        sub_goal = goal
        movers = None if self.config.moving_obstacles == "off" else self._movers(pose)
        scan = None
        backing_off = False
        escape_radius = None
        searched = None  # margin_search's command
        tried = False  # whether margin_search ran this step
        if self.config.obstacles == "scan":
            scan = np.asarray(self.info["scan_points"])[np.asarray(self.info["scan_hit"])]
        static_search = (
            self.config.margin_search
            and self.config.body_margin > 0
            and scan is None
            and (movers is None or not len(movers.radius))
        )
        if self.config.body_margin > 0 and scan is None:
            # Inside the margin: back off before going on (every arc towards the sub-goal
            # would get closer, so the DWA could only turn in place). The sub-goal is a point
            # _BACK_OFF metres along the distance field's gradient, a direction to turn to and
            # drive along; the nearest clearer point can lie straight ahead along an arc that
            # closes in, and the robot froze facing it (BARN). On a ridge, none: stay put
            # (or, with margin_escape, drive on). With margin_search, a searched sequence of
            # commands first, if one gets on.
            r = self.dwa.config.robot_radius
            d_now = float(self.grid.distance_field(pose[None, :2])[0])
            if d_now <= r + 0.005:
                g = distance_gradient(self.grid, pose[None, :2])[0]
                n = float(np.hypot(*g))
                if self.config.margin_escape:
                    # The DWA's body this step: _ESCAPE_SLACK inside the robot's clearance, so
                    # that a move that keeps the clearance is admissible (with the margin's
                    # body Eq. 21 admits none), and _ESCAPE_SLACK larger than the robot at least.
                    escape = max(self.robot.radius + _ESCAPE_SLACK, d_now - _ESCAPE_SLACK)
                    escape_radius = min(r, escape)
                if static_search:
                    searched = self._margin_search(pose, velocity, goal)
                    tried = True
                if searched is None and (n > RIDGE_GRADIENT or escape_radius is None):
                    goal = pose[:2] + _BACK_OFF * g / n if n > RIDGE_GRADIENT else pose[:2].copy()
                    next_goal = None
                    backing_off = True
        # Turning on the spot gains no clearance, so not while backing off.
        on_the_spot = not backing_off and self._turns_on_the_spot(pose, velocity[0], goal)
        decision = self.dwa.step(
            pose,
            velocity,
            goal,
            scan_points=scan,
            next_goal=next_goal,
            route=self.route,
            eval_time=self._eval_time(goal, pose),
            v_limit=0.0 if on_the_spot else self._speed_limit(pose, goal, next_goal),
            movers=movers,
            robot_radius=escape_radius,
        )
        self._time += self.dt
        if static_search and not tried and self._margin_searching and not decision.ok:
            # The search's sequences, at speed, are not the DWA's arcs: once it drives, it
            # drives until the DWA has an admissible arc again.
            searched = self._margin_search(pose, velocity, sub_goal)
        self._margin_searching = searched is not None
        v, omega = decision.v, decision.omega
        if on_the_spot:
            a = goal - pose[:2]
            v, omega = turn_command(
                _wrap_angle(math.atan2(a[1], a[0]) - pose[2]), velocity, self.dwa.config
            )
        if searched is not None:
            v, omega = searched
        if movers is not None and self.config.mover_search and len(movers.radius):
            found = self._search(pose, velocity, goal, movers)
            if found is not None:
                v, omega = found
        if self._stuck(pose, decision.ok or searched is not None):
            self.replans += 1
            self._stalled_steps = 0
            self._plan(pose[:2])
        elif movers is not None and self.config.blocked_time is not None:
            self._replan_if_blocked(pose, sub_goal, movers)
        return self.robot.command_to_action(v, omega)

    # ------------------------------------------------------------------ moving obstacles
    def _movers(self, pose: np.ndarray) -> Movers | None:
        """This step's movers (``FusionConfig.moving_obstacles``); None: none (static)."""
        mode = self.config.moving_obstacles
        info = self.info
        if mode != "scan" and "movers" in info:
            self.movers = as_movers(info["movers"])
            return self.movers
        if mode == "scan" or (mode == "auto" and "mover_collision" in info):
            if self._tracker is None:
                tracker_config = TrackerConfig.from_dict(self.config.tracker_params)
                self._tracker = MoverTracker(self.grid, tracker_config)
            hits = np.asarray(info["scan_points"])[np.asarray(info["scan_hit"])]
            self.movers = self._tracker.update(hits, pose[:2], self.dt)
            return self.movers
        return None

    def _lattice(self, clearance: float) -> tuple[np.ndarray, float]:
        """:func:`free_lattice` of the map at ``clearance``, built once an episode."""
        if clearance not in self._lattices:
            self._lattices[clearance] = free_lattice(self.grid, clearance)
        return self._lattices[clearance]

    def _search_periods(self) -> int:
        """Control periods in the searches' horizon (``search_horizon``)."""
        return max(1, int(round(self.config.search_horizon / self.dt)))

    def _time_to_go(self, goal: np.ndarray) -> Any:
        """The searches' ``cost_to_go``: to ``goal``, then on along the route after it."""
        after = self.route[self.index + 1 :]
        extra = float(np.sum(np.hypot(*np.diff(after, axis=0).T))) if len(after) > 1 else 0.0
        return time_to_go(goal, self.robot, extra)

    def _search(
        self, pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray, movers: Movers
    ) -> tuple[float, float] | None:
        """The first command of :func:`planners.spacetime.search` towards ``goal`` and on along
        the route, against the movers predicted at constant velocity (``mover_search``);
        None when no mover is within reach over the horizon or no sequence stays clear for
        one period, with the margin and the braking test or, tried next, without them."""
        cfg = self.config
        free, spacing = self._lattice(self.robot.radius + cfg.body_margin)
        n = self._search_periods()
        times = self.dt * np.arange(n + 1)
        discs = predict(movers, times)
        margins = cfg.search_margin + cfg.search_margin_rate * times
        # Only the movers the robot could come within its margin and comfort of in the horizon
        # count (the others change no sequence's fate or cost); none: the DWA's command.
        gap = np.hypot(*(discs - pose[:2]).transpose(2, 0, 1)) - movers.radius
        reach = self.robot.v_max * times + self.robot.radius + margins + cfg.search_comfort
        near = (gap <= reach[:, None]).any(axis=0)
        if not near.any():
            return None
        # No sequence that keeps the margin (and can stop short) for one period: the same
        # search without either (a command that still clears the predicted discs beats the
        # DWA's arcs).
        state = np.array([*pose[:3], *velocity[:2]], dtype=float)
        cost_to_go = self._time_to_go(goal)
        among = functools.partial(
            search,
            state,
            discs[:, near],
            movers.radius[near],
            self.robot,
            self.dt,
            _SEARCH_SUBSTEPS,
            free,
            spacing,
            self.grid.origin,
        )
        for kept, braking in ((margins[1:], cfg.search_braking), (np.zeros(n), False)):
            found = among(
                cost_to_go,
                kept,
                cfg.search_beam,
                self.goal,
                self.goal_tolerance,
                cfg.search_comfort,
                cfg.search_comfort_weight,
                braking,
            )
            if not found.survived:
                continue
            if cfg.search_escape and not found.reached and found.survived < n:
                # Doomed within the horizon: the sequences farthest from the movers instead.
                escape = among(
                    _no_cost,
                    kept,
                    cfg.search_beam,
                    comfort=_ESCAPE_COMFORT,
                    comfort_weight=1.0,
                    braking=braking,
                )
                if escape.survived > found.survived:
                    return escape.first_command
            return found.first_command
        return None

    def _margin_search(
        self, pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray
    ) -> tuple[float, float] | None:
        """The first command of :func:`planners.spacetime.search` towards ``goal`` and on along
        the route, against the map alone (``margin_search``), the centre ``_MARGIN_SEARCH_SLACK``
        beyond the radius off obstacles, at most ``_MARGIN_SEARCH_SPEED`` (or the speed the
        robot has); None unless the best sequence reaches the goal, or stays clear over the
        horizon and either gains ``_MARGIN_SEARCH_GAIN`` seconds of the time to go (a sequence
        that only waits would freeze the robot) or continues a search that drives the robot."""
        cfg = self.config
        free, spacing = self._lattice(self.robot.radius + _MARGIN_SEARCH_SLACK)
        n = self._search_periods()
        cost_to_go = self._time_to_go(goal)
        state = np.array([*pose[:3], *velocity[:2]], dtype=float)
        # Slow (a robot it hands back at speed would need room to brake), never faster than now.
        top = min(self.robot.v_max, max(_MARGIN_SEARCH_SPEED, abs(float(velocity[0]))))
        found = search(
            state,
            np.zeros((n + 1, 0, 2)),
            np.zeros(0),
            dataclasses.replace(self.robot, v_max=top),
            self.dt,
            _SEARCH_SUBSTEPS,
            free,
            spacing,
            self.grid.origin,
            cost_to_go,
            np.zeros(n),
            cfg.search_beam,
            self.goal,
            self.goal_tolerance,
        )
        if found.reached:
            return found.first_command
        if found.survived < n:
            return None
        if self._margin_searching and abs(velocity[0]) > _MARGIN_SEARCH_MOVING:
            return found.first_command  # driving: a clear sequence beats the DWA's braking
        ends = found.states[[0, -1]]
        before, after_search = cost_to_go(ends[:, 0], ends[:, 1], ends[:, 2])
        return found.first_command if before - after_search >= _MARGIN_SEARCH_GAIN else None

    def _replan_if_blocked(self, pose: np.ndarray, sub_goal: np.ndarray, movers: Movers) -> None:
        """Re-plan round the movers that sit on the segment to the sub-goal
        (``FusionConfig.blocked_time``)."""
        cfg = self.config
        if self.config.planner is None or self.replans >= cfg.max_replans:
            return
        r = self.dwa.config.robot_radius
        blocking = route_blocked(pose[:2], sub_goal, movers, r, cfg.blocked_horizon)
        if not blocking.any():
            self._blocked_since = None
            return
        if self._blocked_since is None:
            self._blocked_since = self._time
        waited = self._time - self._blocked_since
        if waited < cfg.blocked_time or self._time - self._last_progress_time < cfg.blocked_time:
            return
        # The blocking movers' discs over the prediction horizon, as temporary obstacles.
        m = movers.subset(blocking)
        times = np.linspace(0.0, cfg.blocked_horizon, 3)
        centres = predict(m, times).reshape(-1, 2)
        radii = np.tile(m.radius + self.robot.radius, len(times))
        grid = block_discs(self.grid, centres, radii, keep=(pose[:2], self.goal))
        self.replans += 1
        self._stalled_steps = 0
        self._plan(pose[:2], grid=grid)

    def _stuck(self, pose: np.ndarray, admissible: bool) -> bool:
        if self.config.planner is None or self.replans >= self.config.max_replans:
            return False
        self._stalled_steps = 0 if admissible else self._stalled_steps + 1
        remaining = float(np.hypot(*(pose[:2] - self.route[self.index + 1])))
        remaining += float(np.sum(np.hypot(*np.diff(self.route[self.index + 1 :], axis=0).T)))
        if remaining < self._best_remaining - self.config.progress_epsilon:
            self._best_remaining = remaining
            self._last_progress_time = self._time
        no_progress = self._time - self._last_progress_time >= self.config.stuck_time
        return no_progress or self._stalled_steps >= self.config.stuck_steps
