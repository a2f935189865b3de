"""One evaluation path for scripted and learned policies: episodes (through
:func:`iacodwa_bench.rollout.rollout`), played serially or in a process pool, and the plain-text
table of their summary (:func:`iacodwa_bench.summary.summarise`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers the env, in worker processes too)
from iacodwa_bench.progress import Progress
from iacodwa_bench.rollout import rollout
from iacodwa_bench.summary import jsonable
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


def run_episode(spec: EpisodeSpec) -> dict[str, Any]:
    """Play one episode; return its metrics (the final step's ``info["metrics"]``) and more:
    ``timeout``, ``return``, ``wall_time_s``, ``replans``, ``model`` (when the spec names
    one), ``start``, ``goal``, ``global_path``, ``key_nodes`` and, with
    ``spec.record_trajectory``, the (N, 3) ``trajectory``."""
    env = gym.make(ENV_ID, **spec.env_kwargs)
    try:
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


def parallel_map(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int,
    progress: bool = False,
    desc: str = "tasks",
) -> list[Any]:
    """``[fn(x) for x in items]``, in ``workers`` processes when > 1 (order kept); with
    ``progress``, counted on stderr under ``desc``."""
    with Progress(len(items), desc, enabled=progress) as bar:
        if workers <= 1 or len(items) <= 1:
            results = []
            for x in items:
                results.append(fn(x))
                bar.update()
            return results
        with ProcessPoolExecutor(max_workers=min(workers, len(items))) as pool:
            results = []
            for r in pool.map(fn, items):
                results.append(r)
                bar.update()
            return results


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
) -> list[dict[str, Any]]:
    """Play every episode, serially or in ``workers`` processes; results keep the input order.

    Each episode depends only on its spec, so parallel results equal serial ones. With
    ``progress``, a bar (a terminal) or lines (otherwise) on stderr. Worker processes are
    started as needed, at most ``min(workers, len(specs))``.

    Args:
        on_result: called with (index in ``specs``, episode) as each episode finishes (in
            the order they finish), e.g. to write it at once.
        episode_fn: plays one spec (default :func:`run_episode`; picklable for workers).

    Raises:
        EpisodesLost: a worker process died; it holds the finished episodes and the lost ones.
    """
    fn = run_episode if episode_fn is None else episode_fn
    bar = Progress(len(specs), "episodes", enabled=progress)
    done: dict[int, dict[str, Any]] = {}

    def finish(i: int, episode: dict[str, Any]) -> None:
        done[i] = episode
        if on_result is not None:
            on_result(i, episode)
        bar.update(note=_episode_note(episode))

    try:
        if workers <= 1 or len(specs) <= 1:
            for i, spec in enumerate(specs):
                finish(i, fn(spec))
        else:
            with ProcessPoolExecutor(max_workers=min(workers, len(specs))) as pool:
                futures = {pool.submit(fn, spec): i for i, spec in enumerate(specs)}
                pending = set(futures)
                try:
                    while pending:
                        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in sorted(finished, key=futures.__getitem__):
                            if fut.exception() is None or not isinstance(
                                fut.exception(), BrokenProcessPool
                            ):
                                finish(futures[fut], fut.result())
                            else:
                                raise fut.exception()
                except BrokenProcessPool:
                    for fut, i in futures.items():  # finished before the pool broke
                        if i not in done and fut.done() and not fut.cancelled():
                            if fut.exception() is None:
                                finish(i, fut.result())
                    lost = sorted(i for i in range(len(specs)) if i not in done)
                    raise EpisodesLost(dict(done), lost) from None
                except BaseException:
                    for fut in pending:
                        fut.cancel()
                    raise
    finally:
        bar.close()
    return [done[i] for i in range(len(specs))]


def _episode_note(episode: dict[str, Any]) -> str:
    return f"{episode['policy']} seed {episode['seed']}: {episode['reason']}"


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
