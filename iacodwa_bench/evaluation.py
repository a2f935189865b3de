"""One evaluation path for scripted and learned policies: episodes (through
:func:`iacodwa_bench.rollout.rollout`), played serially or in a process pool, and the plain-text
table of their summary (:func:`iacodwa_bench.summary.summarise`)."""

from __future__ import annotations

import json
import math
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers the env, in worker processes too)
from iacodwa_bench.progress import Progress
from iacodwa_bench.rollout import rollout
from iacodwa_bench.summary import jsonable
from iacodwa_gym.env import resolve_map
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES
from iacodwa_gym.movers.suites import is_suite
from iacodwa_gym.registration import ENV_ID
from planners.policies import make_policy


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to play: a policy on an env configuration under a seed."""

    policy: str
    seed: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    record_trajectory: bool = False


#: The learned policies, whose loaded model an :class:`EpisodePlayer` keeps between episodes.
LEARNED_POLICIES = ("ppo", "sac", "recurrent-ppo", "ppo-guided")


def run_episode(spec: EpisodeSpec, policy: Any = None) -> dict[str, Any]:
    """Play one episode; return its metrics (the final step's ``info["metrics"]``) and more:
    ``timeout``, ``return``, ``wall_time_s``, ``replans``, ``model`` (when the spec names
    one), ``start``, ``goal``, ``global_path``, ``key_nodes`` and, with
    ``spec.record_trajectory``, the (N, 3) ``trajectory``.

    Args:
        spec: the episode.
        policy: the spec's policy, already built (a learned policy whose model is loaded);
            None builds it from the spec.
    """
    env = gym.make(ENV_ID, **spec.env_kwargs)
    try:
        if policy is None:
            policy = make_policy(spec.policy, seed=spec.seed, **spec.policy_kwargs)
        ep = rollout(env, policy, spec.seed, record_trajectory=spec.record_trajectory)
        episode: dict[str, Any] = {"policy": spec.policy, "seed": spec.seed}
        episode.update({k: jsonable(v) for k, v in ep.info["metrics"].items()})
        episode.update(
            {
                "return": ep.total_reward,
                "wall_time_s": ep.wall_time_s,
                "timeout": ep.info["metrics"].get("reason") == "timeout",
                "replans": int(getattr(policy, "replans", 0)),
                "start": list(ep.start),
                "goal": list(ep.goal),
                "global_path": jsonable(policy.global_path),
                "key_nodes": jsonable(policy.key_nodes),
            }
        )
        if spec.policy_kwargs.get("model") is not None:
            episode["model"] = str(spec.policy_kwargs["model"])
        if spec.record_trajectory:
            episode["trajectory"] = jsonable(np.asarray(ep.trajectory))
        return episode
    finally:
        env.close()


class EpisodePlayer:
    """Plays episodes for one worker (a process of the pool, a Ray actor, the serial loop)
    and keeps what they share: a named map (a shipped name or a map file) is loaded once and
    every later episode on it gets the loaded grid, which is the grid the env would load
    (the same rows) and lets the env reuse what it derives from a grid; a learned policy
    (``LEARNED_POLICIES``) is built once per model and settings, so its model is loaded once.
    choice: a kept learned policy plays every later seed; its seed only seeds the sampling
    of ``deterministic=False`` actions, and the episodes act deterministically, so the rows
    are those of a fresh policy (``tests/test_store.py`` compares them).

    Args:
        episode_fn: plays one spec (default :func:`run_episode`, looked up at each call).
    """

    def __init__(self, episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None = None) -> None:
        self._fn = episode_fn
        self._maps: dict[str, OccupancyGrid] = {}
        self._learned: dict[str, Any] = {}

    def play(self, spec: EpisodeSpec) -> dict[str, Any]:
        """Play one spec, its named map taken from this worker's maps."""
        m = spec.env_kwargs.get("map")
        # A suite's name (iacodwa_gym.movers.suites) is more than a map: the env resolves it.
        if isinstance(m, (str, Path)) and str(m) not in GENERATOR_FAMILIES and not is_suite(m):
            name = str(m)
            if name not in self._maps:
                self._maps[name] = resolve_map(m)
            spec = replace(spec, env_kwargs={**spec.env_kwargs, "map": self._maps[name]})
        if self._fn is not None:
            return self._fn(spec)
        if spec.policy in LEARNED_POLICIES:
            key = json.dumps([spec.policy, spec.policy_kwargs], sort_keys=True, default=str)
            if key not in self._learned:
                self._learned[key] = make_policy(spec.policy, seed=spec.seed, **spec.policy_kwargs)
            return run_episode(spec, policy=self._learned[key])
        return run_episode(spec)


#: The pool worker's player (set by :func:`_start_worker` in each worker process only).
_WORKER_PLAYER: EpisodePlayer | None = None


def pool_context() -> multiprocessing.context.BaseContext:
    """How worker processes start: forked (fast, and a script needs no ``__main__`` guard),
    except where this process runs Ray. Ray's threads (gRPC) do not survive a fork: a forked
    worker can die in their destructors (a SIGSEGV on CI, in a local run after ``ray.init``).
    There, workers come from a fork server, a fresh interpreter that preloads this module."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return multiprocessing.get_context("fork")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([__name__])
    return context


def _start_worker(episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None) -> None:
    global _WORKER_PLAYER
    _WORKER_PLAYER = EpisodePlayer(episode_fn)


def _play_in_worker(spec: EpisodeSpec) -> dict[str, Any]:
    assert _WORKER_PLAYER is not None, "_start_worker runs first in every worker"
    return _WORKER_PLAYER.play(spec)


class EpisodesLost(RuntimeError):
    """A worker process died (killed, out of memory): the episodes that finished are kept.

    Attributes:
        results: ``{index in specs: episode}`` of the episodes that finished.
        lost: the indices of the episodes that did not.
    """

    def __init__(self, results: dict[int, dict[str, Any]], lost: list[int]) -> None:
        super().__init__(f"a worker process died; {len(lost)} episode(s) lost")
        self.results = results
        self.lost = lost


def evaluate(
    specs: Sequence[EpisodeSpec],
    workers: int = 1,
    progress: bool = False,
    on_result: Callable[[int, dict[str, Any]], None] | None = None,
    episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None = None,
    on_failure: Callable[[int, str], None] | None = None,
    retries: int = 1,
) -> list[dict[str, Any] | None]:
    """Play every episode, serially or in ``workers`` processes; results keep the input order.

    Each episode depends only on its spec, so parallel results equal serial ones. With
    ``progress``, a bar (a terminal) or lines (otherwise) on stderr. Worker processes are
    started as needed, at most ``min(workers, len(specs))``.

    Args:
        on_result: called with (index in ``specs``, episode) as each episode finishes (in
            the order they finish), e.g. to write it at once.
        episode_fn: plays one spec (default :func:`run_episode`; picklable for workers).
        on_failure: with it, an episode that raises an ``Exception`` is played again up to
            ``retries`` times, then reported as (index, ``"Type: message"``) and left None in
            the results (the other episodes go on). Without it, the exception propagates.
        retries: the extra attempts of a failing episode (with ``on_failure``).

    Raises:
        EpisodesLost: a worker process died; it holds the finished episodes and the lost ones.
    """
    player = EpisodePlayer(episode_fn)  # the serial loop's; each pool worker has its own
    bar = Progress(len(specs), "episodes", enabled=progress)
    done: dict[int, dict[str, Any]] = {}

    def finish(i: int, episode: dict[str, Any]) -> None:
        done[i] = episode
        if on_result is not None:
            on_result(i, episode)
        bar.update(note=_episode_note(specs[i], episode))

    attempts = dict.fromkeys(range(len(specs)), 0)
    failed: dict[int, str] = {}

    def retry(i: int, err: BaseException) -> bool:
        """Whether episode ``i`` is played again; after the last attempt, report it."""
        if on_failure is None or not isinstance(err, Exception):
            raise err
        attempts[i] += 1
        if attempts[i] <= retries:
            return True
        failed[i] = f"{type(err).__name__}: {err}"
        on_failure(i, failed[i])
        bar.update(note=f"{specs[i].policy} seed {specs[i].seed}: failed")
        return False

    try:
        if workers <= 1 or len(specs) <= 1:
            for i, spec in enumerate(specs):
                while True:
                    try:
                        episode = player.play(spec)
                    except Exception as err:  # noqa: BLE001 - reported by retry()
                        if retry(i, err):
                            continue
                        break
                    finish(i, episode)
                    break
        else:
            with ProcessPoolExecutor(
                max_workers=min(workers, len(specs)),
                mp_context=pool_context(),
                initializer=_start_worker,
                initargs=(episode_fn,),
            ) as pool:
                futures = {pool.submit(_play_in_worker, spec): i for i, spec in enumerate(specs)}
                pending = set(futures)
                try:
                    while pending:
                        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in sorted(finished, key=futures.__getitem__):
                            err = fut.exception()
                            if err is None:
                                finish(futures[fut], fut.result())
                            elif isinstance(err, BrokenProcessPool):
                                raise err
                            elif retry(futures[fut], err):
                                again = pool.submit(_play_in_worker, specs[futures[fut]])
                                futures[again] = futures[fut]
                                pending.add(again)
                except BrokenProcessPool:
                    for fut, i in futures.items():  # finished before the pool broke
                        if i not in done and fut.done() and not fut.cancelled():
                            if fut.exception() is None:
                                finish(i, fut.result())
                    gone = set(done) | set(failed)
                    lost = sorted(i for i in range(len(specs)) if i not in gone)
                    raise EpisodesLost(dict(done), lost) from None
                except BaseException:
                    for fut in pending:
                        fut.cancel()
                    raise
    finally:
        bar.close()
    return [done.get(i) for i in range(len(specs))]


def _episode_note(spec: EpisodeSpec, episode: dict[str, Any]) -> str:
    """``policy seed S: reason`` (rows of other kinds than episodes may have no reason)."""
    reason = episode.get("reason")
    return f"{spec.policy} seed {spec.seed}" + ("" if reason is None else f": {reason}")


_COLUMNS = (
    ("length m", "path_length", 1.0, "{:.2f}"),
    ("turns", "turns", 1.0, "{:.1f}"),
    ("heading deg", "total_heading_change", 180.0 / math.pi, "{:.0f}"),
    ("min clear m", "min_clearance", 1.0, "{:.3f}"),
    ("mean clear m", "mean_clearance", 1.0, "{:.3f}"),
    ("time s", "time_s", 1.0, "{:.1f}"),
    ("wall s", "wall_time_s", 1.0, "{:.2f}"),
)


#: End reasons of the env; a reason not among these gets a column of its own.
_KNOWN_REASONS = ("goal", "collision", "timeout")


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """A plain-text table: per policy the counts (success, collisions, timeouts and any other
    end reason) and the best, mean and worst over successful episodes; under it, the model
    file of every policy that names one."""
    extra = sorted(
        {r for row in summary.values() for r in row.get("reasons", {}) if r not in _KNOWN_REASONS}
    )
    counts = [("timeouts", "timeout")] + [(r, r) for r in extra]
    header = ["policy", "stat", "success", "collisions"] + [c[0] for c in counts]
    header += [c[0] for c in _COLUMNS]
    n_counts = 2 + len(counts)
    rows = [header]
    for name, row in summary.items():
        reasons = row.get("reasons", {})
        for i, stat in enumerate(("best", "mean", "worst")):
            cells = [name if i == 0 else "", stat]
            if i == 0:
                cells += [f"{row['successes']}/{row['episodes']}", str(row["collisions"])]
                cells += [
                    str(row.get("timeouts", reasons.get("timeout", 0)))
                    if key == "timeout"
                    else str(reasons.get(key, 0))
                    for _, key in counts
                ]
            else:
                cells += [""] * n_counts
            for _, key, scale, fmt in _COLUMNS:
                value = row[key][stat]
                cells.append("-" if math.isnan(value) else fmt.format(value * scale))
            rows.append(cells)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = [
        "  ".join(c.rjust(w) if j > 1 else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths)))
        for r in rows
    ]
    lines.insert(1, "-" * len(lines[0]))
    for name, row in summary.items():
        if row.get("model") is not None:
            models = row["model"] if isinstance(row["model"], list) else [row["model"]]
            lines.append(f"{name}: model {', '.join(models)}")
    return "\n".join(lines)
