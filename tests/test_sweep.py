"""iacodwa_bench.sweep and scripts/sweep_fusion.py: the keys in --help, bad keys before work."""

from __future__ import annotations

import dataclasses

import pytest

from iacodwa_bench import sweep
from iacodwa_bench.commands import sweep_fusion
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
