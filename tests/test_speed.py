"""iacodwa_bench.speed: the DWA step benchmark and the report driver (run in-process)."""

from __future__ import annotations

from iacodwa_bench import speed


def test_dwa_benchmark_reports_both_windows():
    out = speed.run_dwa(quick=True)
    cases = out["cases"]
    assert set(cases) == {"paper/map", "paper/scan", "rollouts_320/map", "rollouts_320/scan"}
    assert cases["paper/map"]["rollouts"] == 55
    assert cases["rollouts_320/map"]["rollouts"] == 320
    assert all(c["steps_per_rollout"] == 30 and c["ms_per_step"] > 0 for c in cases.values())


def test_report_runs_the_chosen_suites_in_order(monkeypatch):
    monkeypatch.setitem(speed.SUITES, "dwa", lambda quick: {"quick": quick})
    report = speed.benchmark_report(["dwa"], quick=True)
    assert list(report) == ["machine", "started", "dwa"] and report["dwa"] == {"quick": True}
    assert list(speed.SUITES) == ["env", "planners", "dwa", "fusion"]
