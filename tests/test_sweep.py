"""iacodwa_bench.sweep and scripts/sweep_fusion.py: the keys in --help, bad keys before work."""

from __future__ import annotations

import dataclasses

import pytest

from iacodwa_bench import sweep
from iacodwa_bench.commands import sweep_fusion
from iacodwa_bench.runner import RunOptions, run
from planners.fusion import FusionConfig


def test_fusion_keys_cover_every_field_with_a_meaning_and_its_default():
    keys = sweep.fusion_keys()
    assert [k for k, _, _ in keys] == [f.name for f in dataclasses.fields(FusionConfig)]
    assert all(meaning for _, _, meaning in keys)
    defaults = {k: d for k, d, _ in keys}
    assert defaults["switch_radius"] == FusionConfig().switch_radius
    assert defaults["planner_params"] == {}


def test_help_lists_every_key_with_its_default(capsys):
    with pytest.raises(SystemExit) as err:
        sweep_fusion.main(["--help"])
    assert err.value.code == 0
    text = capsys.readouterr().out
    for name, default, _ in sweep.fusion_keys():
        assert f"  {name} (default {default!r}" in text, name


@pytest.mark.parametrize(
    "setting, words", [("no_such_key=1", "no_such_key"), ("switch_radius=-1", "switch_radius")]
)
def test_a_bad_key_exits_2_with_one_line_before_any_worker(setting, words, monkeypatch, capsys):
    def no_workers(*args, **kwargs):
        raise AssertionError("the sweep started")

    monkeypatch.setattr(sweep_fusion, "sweep", no_workers)
    assert sweep_fusion.main(["--set", setting]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and words in err


def test_a_sweep_stores_its_episodes_and_a_rerun_plays_none(tmp_path, monkeypatch):
    monkeypatch.setenv("IACODWA_CODE_VERSION", "test-sweep")  # the tree may change meanwhile
    small = [
        ("qbot2e", "iacodwa-plus", "aco_classic_20x20", 0, {}),
        ("table3", "acodwa", "table3", 0, {}),
    ]
    monkeypatch.setattr(sweep, "cases", lambda overrides: small)
    store = tmp_path / "sweep.sqlite"
    first = sweep.sweep({}, RunOptions(store=store))
    assert first["summary"]["qbot2e/iacodwa-plus"]["episodes"] == 1
    assert "point_ratio_mean" in first["summary"]["qbot2e/iacodwa-plus"]
    monkeypatch.setattr(sweep, "_episode", lambda spec: pytest.fail("played"))
    assert sweep.sweep({}, RunOptions(store=store)) == first
    # the sweep's rows are of their own kind: an evaluation of the same spec plays it

    played = run([sweep.case_spec(small[0])], store=store)
    assert played.played == 1 and "length_ratio" not in played.episodes[0]
