"""THE experiment runner: a list of episode specs played on a backend, each finished episode
one row of the results store (:mod:`iacodwa_bench.store`).

A spec already stored under the current code version is read back, not played, so a rerun
skips what is stored and an interrupted run resumes where it stopped; ``from_store`` plays
nothing and rebuilds a table from the rows alone. Backends:

- ``local``: the process pool of :func:`iacodwa_bench.evaluation.evaluate` (the default);
- ``ray``: Ray actors on a running cluster (``address``) or on a local Ray instance
  (:mod:`iacodwa_bench.ray_backend`; the optional extra ``.[ray]``).

Both play an episode with the same function on the same spec, so they give the same rows
(the measured ``wall_time_s`` aside). On both, an episode that raises is played once more,
then written to the store's ``failures`` table and reported by name
(:class:`EpisodesFailed`); the others go on and are stored.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from iacodwa_bench.evaluation import EpisodesLost, EpisodeSpec, evaluate
from iacodwa_bench.store import ResultStore, Stored, StoreError, spec_key
from iacodwa_gym.maps import OccupancyGrid

BACKENDS = ("local", "ray")


def episode_name(spec: EpisodeSpec) -> str:
    """A spec's name in messages: ``policy seed S on MAP``."""
    m = spec.env_kwargs.get("map")
    where = m.meta.name if isinstance(m, OccupancyGrid) else m
    return f"{spec.policy} seed {spec.seed}" + (f" on {where}" if where is not None else "")


class MissingEpisodes(LookupError):
    """``from_store``: some episodes of the run are not in the store.

    Attributes:
        missing: the specs not stored.
    """

    def __init__(self, path: Path, missing: list[EpisodeSpec], total: int) -> None:
        names = ", ".join(episode_name(s) for s in missing[:3])
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        super().__init__(
            f"store {path}: {len(missing)} of {total} episode(s) of this run are not stored"
            f" under this code version ({names}{more}); run without --from-store to play them"
        )
        self.missing = missing


class EpisodesFailed(RuntimeError):
    """Episodes that raised on every attempt; every other episode finished (and is stored).

    Attributes:
        episodes: the finished episodes, None at the failed indices.
        failed: ``{index in specs: "Type: message"}``.
        names: ``{index: episode_name(spec)}`` of the failed ones.
    """

    def __init__(
        self, episodes: list[dict[str, Any] | None], failed: dict[int, str], names: dict[int, str]
    ) -> None:
        shown = "; ".join(f"{names[i]}: {failed[i]}" for i in list(failed)[:5])
        more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
        super().__init__(f"{len(failed)} episode(s) failed twice: {shown}{more}")
        self.episodes = episodes
        self.failed = failed
        self.names = names


#: What :func:`run` raises when it stops a run (a bad store, a missing row, failed or lost
#: episodes); :func:`iacodwa_bench.cli.run_failure` reports them.
RUN_ERRORS: tuple[type[Exception], ...] = (
    StoreError,
    MissingEpisodes,
    EpisodesFailed,
    EpisodesLost,
)


@dataclass(frozen=True)
class RunOptions:
    """Where and how a command plays its episodes: the options every bench, sweep and
    reproduction script takes (``--store``, ``--from-store``, ``--backend``, ``--address``,
    ``--workers``; :func:`iacodwa_bench.cli.add_run_options`).

    Attributes:
        store: the results store's file; None: nothing stored.
        backend: ``local`` or ``ray``.
        address: ray: the cluster to join; None: a local Ray instance.
        workers: local: processes (ray: ignored, one actor per CPU of the cluster).
        progress: a bar or lines on stderr.
        from_store: play nothing: every row from ``store``.
        label: written with every row (the command line).
    """

    store: Path | None = None
    backend: str = "local"
    address: str | None = None
    workers: int = 1
    progress: bool = False
    from_store: bool = False
    label: str = ""

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r}: unknown; valid: {', '.join(BACKENDS)}")
        if self.address is not None and self.backend != "ray":
            raise ValueError("address is for the ray backend (--address needs --backend ray)")
        if self.from_store and self.store is None:
            raise ValueError("from_store needs a store (--from-store needs --store FILE)")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")

    def play(
        self,
        specs: Sequence[EpisodeSpec],
        episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None = None,
        kind: str | None = None,
    ) -> list[dict[str, Any]]:
        """The rows of ``specs`` through :func:`run`, in the specs' order."""
        return run(
            specs,
            store=self.store,
            backend=self.backend,
            workers=self.workers if self.backend == "local" else None,
            address=self.address,
            progress=self.progress,
            from_store=self.from_store,
            episode_fn=episode_fn,
            label=self.label,
            kind=kind,
        ).episodes


@dataclass(frozen=True)
class RunResult:
    """What :func:`run` did.

    Attributes:
        episodes: one row per spec, in the order of the specs.
        keys: the store key of each spec.
        played: episodes played by this call.
        reused: specs whose row came from the store.
    """

    episodes: list[dict[str, Any]]
    keys: list[str]
    played: int
    reused: int


def run(
    specs: Sequence[EpisodeSpec],
    *,
    store: ResultStore | str | Path | None = None,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = False,
    from_store: bool = False,
    episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None = None,
    label: str = "",
    on_resume: Callable[[int, int], None] | None = None,
    kind: str | None = None,
) -> RunResult:
    """Play the specs not yet in ``store`` on ``backend``; return every spec's row.

    Args:
        specs: the episodes; equal specs are played once.
        store: a :class:`ResultStore` or its file (created if absent); None: nothing stored.
        backend: ``local`` or ``ray``.
        workers: local: processes (None: 1); ray: actors (None: one per CPU of the cluster).
        address: ray: the cluster to join (``auto``, ``ray://host:10001``, ``host:6379``);
            None starts a local Ray instance (or uses the one this process started).
        progress: a bar or lines on stderr.
        from_store: play nothing: every row must be stored (else :class:`MissingEpisodes`).
        episode_fn: plays one spec (default :func:`iacodwa_bench.evaluation.run_episode`).
            One that returns other rows than the default (extra fields, another loop) must
            name them with ``kind``; one that only watches or wraps it need not.
        label: written with every row (the ``run`` column), e.g. the command line.
        on_resume: called with (stored, to play) before playing, when some rows are stored.
        kind: what the rows are, when not the default episodes (part of every key), e.g.
            ``"sweep-fusion"``: rows of another kind are never mistaken for these.

    Raises:
        MissingEpisodes: ``from_store`` and some spec is not stored.
        EpisodesFailed: some episodes raised twice (the rest are stored).
        EpisodesLost: local: a worker process died (the finished episodes are stored).
        ValueError: an unknown backend.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r}: unknown; valid: {', '.join(BACKENDS)}")
    if from_store and store is None:
        raise ValueError("from_store needs a store")
    own = store is not None and not isinstance(store, ResultStore)
    db = ResultStore(store, run=label, backend=backend) if own else store
    try:
        return _run(specs, db, backend, workers, address, progress, from_store, episode_fn,
                    on_resume, kind)  # fmt: skip
    finally:
        if own:
            db.close()


def _run(
    specs: Sequence[EpisodeSpec],
    db: ResultStore | None,
    backend: str,
    workers: int | None,
    address: str | None,
    progress: bool,
    from_store: bool,
    episode_fn: Callable[[EpisodeSpec], dict[str, Any]] | None,
    on_resume: Callable[[int, int], None] | None,
    kind: str | None,
) -> RunResult:
    keys = [spec_key(s, kind=kind) for s in specs]
    done = db.get(keys) if db is not None else {}
    first: dict[str, int] = {}
    for i, k in enumerate(keys):
        if k not in done:
            first.setdefault(k, i)
    todo = list(first.values())  # one index per missing key, in the specs' order
    if from_store and todo:
        raise MissingEpisodes(db.path, [specs[i] for i in todo], len(specs))
    reused = sum(k in done for k in keys)
    if todo and reused and on_resume is not None:
        on_resume(reused, len(todo))
    failed: dict[int, str] = {}

    def keep(j: int, episode: dict[str, Any]) -> None:
        i = todo[j]
        if db is not None:
            db.put([Stored(keys[i], specs[i], episode)])
        done[keys[i]] = episode

    def fail(j: int, error: str) -> None:
        i = todo[j]
        failed[i] = error
        if db is not None:
            db.record_failure(keys[i], specs[i], error, attempts=2)

    todo_specs = [specs[i] for i in todo]
    if todo_specs:
        if backend == "local":
            try:
                evaluate(
                    todo_specs,
                    workers=min(workers or 1, len(todo_specs)),
                    progress=progress,
                    on_result=keep,
                    episode_fn=episode_fn,
                    on_failure=fail,
                )
            except EpisodesLost as err:
                raise EpisodesLost(
                    {todo[j]: e for j, e in err.results.items()}, [todo[j] for j in err.lost]
                ) from None
        else:
            from iacodwa_bench.ray_backend import play_on_ray

            play_on_ray(
                todo_specs,
                workers=workers,
                address=address,
                progress=progress,
                on_result=keep,
                on_failure=fail,
                episode_fn=episode_fn,
            )
    episodes = [None if k not in done else dict(done[k]) for k in keys]  # one dict each
    if failed:
        bad = {i for i, k in enumerate(keys) if k in {keys[j] for j in failed}}
        failures = {i: failed.get(i) or failed[first[keys[i]]] for i in sorted(bad)}
        raise EpisodesFailed(episodes, failures, {i: episode_name(specs[i]) for i in failures})
    return RunResult(episodes=episodes, keys=keys, played=len(todo), reused=reused)
