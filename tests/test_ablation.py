"""iacodwa_bench.ablation (scripts/ablate_fusion.py): the variants as specs of registry
policies, and the table through the results store."""

from __future__ import annotations

import pytest

from iacodwa_bench import ablation
from iacodwa_bench.commands import ablate_fusion
from iacodwa_bench.runner import RunOptions
from planners.fusion import REFINEMENTS, make_fusion_policy


def test_every_variant_is_its_preset_with_its_overrides():
    configs, runs = ablation.variants(), ablation.variant_runs()
    assert list(runs) == list(configs) and len(runs) == 2 + 2 * len(REFINEMENTS)
    for name, (base, overrides) in runs.items():
        assert make_fusion_policy(base, **overrides).config == configs[name], name
    assert runs[ablation.ARTICLE] == (ablation.ARTICLE, {})
    assert runs[ablation.PLUS] == (ablation.PLUS, {})
    assert runs["iacodwa + route_clearance"] == ("iacodwa", REFINEMENTS["route_clearance"])


def test_the_table_rebuilds_from_the_store(tmp_path, monkeypatch):
    few = {k: v for k, v in ablation.variants().items() if k in ("iacodwa", "iacodwa-plus")}
    monkeypatch.setattr(ablation, "variants", lambda: few)
    monkeypatch.setattr(ablation, "SHIPPED", ("paper_env2_20x20",))
    store = tmp_path / "a.sqlite"
    played = ablation.run(1, 0, RunOptions(store=store))
    assert [e["variant"] for e in played["episodes"]] == ["iacodwa", "iacodwa-plus"]
    assert played["table"]["iacodwa-plus"]["shipped"]["episodes"] == 1
    again = ablation.run(1, 0, RunOptions(store=store, from_store=True))
    assert again == played
    assert ablation.markdown(again) == ablation.markdown(played)


def test_ablate_fusion_reports_a_store_that_lacks_rows(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(ablation, "SHIPPED", ("paper_env2_20x20",))
    store = tmp_path / "empty.sqlite"
    store.write_text("")  # an empty file is a new SQLite database
    argv = ["--seeds", "1", "--generated", "0", "--store", str(store), "--from-store"]
    assert ablate_fusion.main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ablate_fusion.py: error: store ") and "are not stored" in err
    with pytest.raises(SystemExit) as exit_info:
        ablate_fusion.main(["--backend", "local", "--address", "auto"])
    assert exit_info.value.code == 2
