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
    assert list(speed.SUITES) == ["env", "planners", "dwa", "fusion", "train"]


def test_env_benchmark_has_the_people_entries_with_their_targets(monkeypatch):
    made = []

    def fake_rate(env, steps, seed):
        made.append(env.unwrapped.config.people)
        return (12_000.0 if env.unwrapped.config.people == 5 else 4_000.0), 1

    monkeypatch.setattr(speed, "steps_per_second", fake_rate)
    out = speed.run_env(quick=True)
    for n, target, meets in ((5, 10_000, True), (20, 5_000, False)):
        for model in ("orca", "social_force"):
            body = out[f"beams_64_people_{n}_{model}"]
            assert body["target"] == target and body["meets_target"] is meets
    assert made.count(5) == made.count(20) == 2 * 4  # warm-up + 3 runs, each model


def test_train_suite_computes_its_ratios_against_the_targets(monkeypatch):
    from iacodwa_bench import speed_train
    from iacodwa_bench.speed_report import train_tables

    monkeypatch.setattr(speed_train, "VECTOR_K", 2)
    monkeypatch.setattr(
        speed_train, "reset_ms", lambda env, n: 0.5 if env.grid.shape == (50, 50) else 60.0
    )
    monkeypatch.setattr(
        speed_train,
        "play_rate",
        lambda env, steps, seed: 10_000.0 if env.grid.shape == (50, 50) else 9_000.0,
    )
    vector_steps = []
    monkeypatch.setattr(
        speed_train,
        "vector_rate",
        lambda venv, steps, seed: vector_steps.append(steps) or 95_000.0,
    )
    made = []
    real_env = speed_train.IndoorAGVEnv
    monkeypatch.setattr(
        speed_train, "IndoorAGVEnv", lambda **kw: made.append(real_env(**kw)) or made[-1]
    )
    out = speed_train.run_train(quick=True)
    # The warm-up builds each map's clearance field (no episode ends here: play is faked), so
    # that no timed run pays it.
    assert len(made) == 2 and all("distance_field" in env.grid.__dict__ for env in made)
    assert out["reset_ms_paper_50x50"]["meets_target"] is True  # 0.5 <= 1 ms
    assert out["reset_ms_tiled_200x200"]["meets_target"] is False  # 60 > 50 ms
    assert out["play_ratio_200_over_50"]["value"] == 0.9
    assert out["play_ratio_200_over_50"]["meets_target"] is True
    # The single env's rate in the vector comparison is the paper map's play rate.
    assert out["vector_speedup"]["value"] == 9.5 and out["vector_speedup"]["meets_target"] is False
    # The vector env is warmed up long enough for most robots' first episodes to end.
    assert vector_steps[0] == speed_train.VECTOR_WARMUP_STEPS >= 200
    assert vector_steps[1:] == [out["vector_steps_per_run"]] * out["runs"]
    table = train_tables(out)
    assert "vector speedup" in table and "FAIL" in table and "PASS" in table
