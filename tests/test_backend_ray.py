"""The runner's ray backend on a local Ray instance of 2 CPUs (one per test session): the same
rows as the local backend, streaming into the store, retries, a dead worker, code versions.

Ray is a test dependency (README's test command installs ``.[dev,rl,ray]``): without it
this module fails to import, rather than skipping in silence."""

import os
import sys
from functools import partial
from pathlib import Path

import pytest
import ray  # a test dependency: without it this module fails, never skips
import ray.cloudpickle

from iacodwa_bench.evaluation import EpisodeSpec, pool_context, run_episode
from iacodwa_bench.ray_backend import BackendError
from iacodwa_bench.runner import EpisodesFailed, run
from iacodwa_bench.store import CODE_VERSION_ENV, ResultStore

pytestmark = pytest.mark.slow  # a Ray instance: about a minute in all, still run in CI
CHEAP = {"map": "aco_classic_20x20", "max_steps": 5}
# The episode functions below reach the workers by value (the workers cannot import tests/).
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])


def _no_wall(episodes):
    return [{k: v for k, v in e.items() if k != "wall_time_s"} for e in episodes]


def test_ray_and_local_give_identical_rows(local_ray, tmp_path):
    # a local pool beside Ray: its workers come from a fork server, never a fork of this
    # process, whose Ray threads a forked worker can die of (a SIGSEGV seen on CI)
    assert pool_context().get_start_method() == "forkserver"
    env = {"map": "paper_env2_20x20", "robot": "qbot2e"}
    specs = [EpisodeSpec("iacodwa-plus", s, env, record_trajectory=True) for s in (0, 1)]
    specs += [EpisodeSpec("random", s, CHEAP) for s in range(4)]
    specs += [EpisodeSpec("astar-dwa", 2, {"map": "rectangles", "map_size": 16})]
    local = run(specs, store=tmp_path / "local.sqlite", backend="local", workers=2)
    remote = run(specs, store=tmp_path / "ray.sqlite", backend="ray", workers=2)
    assert remote.played == len(specs)
    assert _no_wall(remote.episodes) == _no_wall(local.episodes)
    assert remote.keys == local.keys
    assert remote.episodes[0]["success"] and len(remote.episodes[0]["trajectory"]) > 10
    # the ray store's rows read back equal the ray run's episodes
    again = run(specs, store=tmp_path / "ray.sqlite", backend="ray", from_store=True)
    assert again.episodes == remote.episodes


def _count_stored(path, spec):
    """An episode that also says how many rows the store held when it started."""
    import sqlite3

    with sqlite3.connect(path) as db:
        stored = db.execute("SELECT count(*) FROM episodes").fetchone()[0]
    return {**run_episode(spec), "stored_before": stored}


def test_ray_resumes_from_the_store_and_streams_each_row(local_ray, tmp_path):
    path = tmp_path / "s.sqlite"
    specs = [EpisodeSpec("random", s, CHEAP) for s in range(8)]
    run(specs[:2], store=path, backend="ray", workers=2)
    result = run(
        specs, store=path, backend="ray", workers=1, episode_fn=partial(_count_stored, path)
    )
    assert (result.played, result.reused) == (6, 2)
    assert [e["seed"] for e in result.episodes] == list(range(8))
    seen = [e["stored_before"] for e in result.episodes[2:]]
    # each row is stored as it finishes, not at the end: later episodes see more rows
    assert seen == sorted(seen) and seen[0] == 2 and seen[-1] >= 6


def _fails_on_seed_1(spec):
    if spec.seed == 1:
        raise RuntimeError("boom on seed 1")
    return run_episode(spec)


def _fails_once(folder, spec):
    marker = Path(folder) / f"seed{spec.seed}"
    if not marker.exists():
        marker.write_text("failed once")
        raise RuntimeError("transient")
    return run_episode(spec)


def _dies_once(folder, spec):
    """Kill the worker process on seed 2's first attempt."""
    marker = Path(folder) / "died"
    if spec.seed == 2 and not marker.exists():
        marker.write_text("died")
        os._exit(1)
    return run_episode(spec)


def test_a_failing_task_is_retried_once_then_reported_by_name(local_ray, tmp_path):
    path = tmp_path / "s.sqlite"
    specs = [EpisodeSpec("random", s, CHEAP) for s in range(3)]
    with pytest.raises(EpisodesFailed) as exc:
        run(specs, store=path, backend="ray", workers=2, episode_fn=_fails_on_seed_1)
    assert "random seed 1 on aco_classic_20x20: RuntimeError: boom on seed 1" in str(exc.value)
    assert list(exc.value.failed) == [1]
    stored = run(specs[::2], store=path, from_store=True)  # seeds 0 and 2 were stored
    assert [e["seed"] for e in stored.episodes] == [0, 2]
    with ResultStore(path) as db:
        (failure,) = db.failures()
    assert (failure["seed"], failure["attempts"], failure["backend"]) == (1, 2, "ray")


def test_a_transient_failure_and_a_dead_worker_are_retried(local_ray, tmp_path):
    specs = [EpisodeSpec("random", s, CHEAP) for s in range(4)]
    fn = partial(_fails_once, str(tmp_path))
    a = run(specs, store=tmp_path / "a.sqlite", backend="ray", workers=2, episode_fn=fn)
    assert [e["seed"] for e in a.episodes] == [0, 1, 2, 3]
    assert len(list(tmp_path.glob("seed*"))) == 4  # every episode failed once first
    fn = partial(_dies_once, str(tmp_path))
    b = run(specs, store=tmp_path / "b.sqlite", backend="ray", workers=2, episode_fn=fn)
    assert (tmp_path / "died").exists()  # a worker did die, and its episode was replayed
    assert _no_wall(b.episodes) == _no_wall(a.episodes)


def test_a_worker_running_other_code_is_refused(local_ray, tmp_path, monkeypatch):
    monkeypatch.setenv(CODE_VERSION_ENV, "another-version")  # this process only
    with pytest.raises(BackendError, match="runs code version test-ray"):
        run([EpisodeSpec("random", 0, CHEAP)], store=tmp_path / "s.sqlite", backend="ray")
    with ResultStore(tmp_path / "s.sqlite") as db:
        assert db.count() == 0


def test_rows_of_other_kinds_are_the_same_on_ray(local_ray, tmp_path):
    """The bench scripts' own rows (references, planner runs) through both backends."""
    from iacodwa_bench import bench_fusion, bench_planners

    refs = [EpisodeSpec("references", s, {"map": "aco_classic_20x20"}) for s in (0, 1)]
    plans = [
        EpisodeSpec("iaco", s, {"map": "aco_classic_20x20"}, {"corner_cutting": False})
        for s in (0, 1)
    ]
    for specs, fn, kind in (
        (refs, bench_fusion.reference_row, bench_fusion.REFERENCE_KIND),
        (plans, bench_planners.plan_row, bench_planners.PLAN_KIND),
    ):
        local = run(specs, store=tmp_path / "l.sqlite", episode_fn=fn, kind=kind, workers=2)
        remote = run(specs, store=tmp_path / "r.sqlite", backend="ray", episode_fn=fn, kind=kind)
        drop = {"wall_time_s", "time_s"}  # measured where they ran
        assert [{k: v for k, v in e.items() if k not in drop} for e in remote.episodes] == [
            {k: v for k, v in e.items() if k not in drop} for e in local.episodes
        ]
        assert remote.keys == local.keys and remote.played == 2
