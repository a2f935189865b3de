"""The BARN protocol of reproduce_paper.py: worlds of any folder laid out as the BARN release,
the test set or all worlds, seeded runs per world, the challenge's rates, and its tables
rebuilt from the results store without playing."""

import csv
import shutil
from pathlib import Path

import pytest

from iacodwa_bench import evaluation
from iacodwa_bench.commands import reproduce_paper
from iacodwa_bench.reproduce.quality import BARN_TEST_SET, barn_world_ids
from iacodwa_bench.store import CODE_VERSION_ENV

ROOT = Path(__file__).resolve().parents[1]
BARN = ROOT.parent / "shared" / "benchmarks" / "barn"


pytestmark = pytest.mark.skipif(
    not (BARN / "grid_files").is_dir(), reason="shared/ benchmarks not beside the repo"
)


@pytest.fixture()
def barn_folder(tmp_path):
    """A folder laid out as the BARN release with three of its worlds (0, 6, 7), copied from
    the release beside the repository, and a grid without its path (not a world)."""
    folder = tmp_path / "barn_copy"
    for sub, stem in (("grid_files", "grid"), ("path_files", "path")):
        (folder / sub).mkdir(parents=True)
        for i in (0, 6, 7):
            shutil.copy(BARN / sub / f"{stem}_{i}.npy", folder / sub / f"{stem}_{i}.npy")
    shutil.copy(BARN / "grid_files" / "grid_12.npy", folder / "grid_files")  # no path: not a world
    return folder


def test_the_test_set_is_every_sixth_world_and_all_is_every_world(barn_folder):
    assert BARN_TEST_SET == tuple(range(0, 300, 6)) and len(BARN_TEST_SET) == 50
    assert barn_world_ids(barn_folder, "test") == [0, 6]
    assert barn_world_ids(barn_folder, "all") == [0, 6, 7]
    assert barn_world_ids(BARN, "all") == list(range(300))
    assert barn_world_ids(BARN, "test") == list(BARN_TEST_SET)


def _read(path):
    with path.open() as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_barn_runs_per_world_and_tables_from_the_store(barn_folder, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(CODE_VERSION_ENV, "test-barn")
    store, out = tmp_path / "barn.sqlite", tmp_path / "out"
    common = ["--part", "barn", "--quick", "--barn", str(barn_folder), "--barn-set", "all"]
    common += ["--store", str(store), "--quiet"]
    argv = [*common, "--barn-runs", "2"]
    assert reproduce_paper.main([*argv, "--out", str(out)]) == 0
    worlds = _read(out / "tables" / "barn_worlds.csv")
    # quick: the first 2 worlds of the set, 3 policies, 2 seeded runs each
    assert len(worlds) == 3 * 2 * 2
    assert {(r["world"], r["seed"]) for r in worlds} == {(w, s) for w in "06" for s in "01"}
    rows = _read(out / "tables" / "barn.csv")
    for r in rows:
        n = int(r["episodes"])
        assert n == 4 and r["runs_per_world"] == "2"
        assert float(r["success_rate"]) == pytest.approx(int(r["successes"]) / n)
        assert float(r["collision_rate"]) == pytest.approx(int(r["collisions"]) / n)
        assert float(r["timeout_rate"]) == pytest.approx(int(r["timeouts"]) / n)
    # the same tables from the store alone: nothing played
    monkeypatch.setattr(evaluation, "run_episode", lambda spec: pytest.fail("played"))
    again = tmp_path / "again"
    assert reproduce_paper.main([*argv, "--from-store", "--out", str(again)]) == 0
    for name in ("barn.csv", "barn_worlds.csv"):
        assert (again / "tables" / name).read_text() == (out / "tables" / name).read_text()
    # one run more than stored: an error naming the store
    more = [*common, "--barn-runs", "3", "--from-store", "--out", str(tmp_path / "more")]
    assert reproduce_paper.main(more) == 2
    assert f"store {store}: 6 of 18 episode(s)" in capsys.readouterr().err


def test_from_store_refuses_parts_without_episodes(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    assert reproduce_paper.main(["--from-store", "--store", str(store), "--quiet"]) == 2
    assert "no such file" in capsys.readouterr().err
    store.write_text("")  # an empty file is a new SQLite database: a store once opened
    argv = ["--from-store", "--store", str(store), "--part", "table1", "--quiet"]
    assert reproduce_paper.main(argv) == 2
    assert "time code on this machine" in capsys.readouterr().err
