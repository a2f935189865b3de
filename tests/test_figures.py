"""iacodwa_bench.figures (map pictures, episode figures) and the maps catalogue of
scripts/render_maps.py (iacodwa_bench.commands.render_maps)."""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from iacodwa_bench.commands import render_maps
from iacodwa_bench.evaluation import EpisodeSpec, run_episode
from iacodwa_bench.figures import plot_episodes, render_map
from iacodwa_gym.maps import load_map


def test_render_map_and_catalogue(tmp_path: Path) -> None:
    png = tmp_path / "x.png"
    render_map(load_map("paper_env2_20x20"), png)
    assert Image.open(png).size[0] > 100
    table = render_maps.catalogue(["aco_classic_20x20"])
    assert "| `aco_classic_20x20` | `aco_classic_20x20.txt` | 20 x 20 | 1 m |" in table
    assert render_maps.main(["--check"]) == 0


def test_plot_episodes_draws_a_png(tmp_path: Path) -> None:
    env = {"map": "aco_classic_20x20", "max_steps": 30}
    ep = run_episode(EpisodeSpec("iacodwa", 0, env, record_trajectory=True))
    png = tmp_path / "e.png"
    plot_episodes(env, 0, [ep], png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------- legends


def _capture_figures(monkeypatch):
    """Keep every figure the functions close (matplotlib's own API inspects them after)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = []
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    return kept


def _map_axes(fig):
    return [ax for ax in fig.axes if ax.images]


def _assert_legends_off_the_maps(fig):
    """No legend's box intersects a map's axes (after a draw, in display pixels)."""
    fig.canvas.draw()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends, "the figure has no legend"
    maps = _map_axes(fig)
    assert maps
    renderer = fig.canvas.get_renderer()
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in maps:
            area = ax.get_window_extent(renderer)
            assert not box.overlaps(area), (legend.get_texts()[0].get_text(), box, area)
    fig_box = fig.bbox
    for ax in fig.axes:  # titles not clipped
        title = ax.title
        if title.get_text():
            t = title.get_window_extent(renderer)
            assert t.x0 >= fig_box.x0 - 1 and t.x1 <= fig_box.x1 + 1, title.get_text()


def _legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_episode_figure_legend_is_outside_the_map_and_names_every_element(tmp_path, monkeypatch):
    env = {"map": "aco_classic_20x20", "max_steps": 30}
    ep = run_episode(EpisodeSpec("iacodwa", 0, env, record_trajectory=True))
    kept = _capture_figures(monkeypatch)
    plot_episodes(env, 0, [ep], tmp_path / "e.png")
    (fig,) = kept
    _assert_legends_off_the_maps(fig)
    texts = _legend_texts(fig.axes[0])
    # every element, and whose the policy is (the article's method here)
    assert "iacodwa (article): global path" in texts
    assert "iacodwa (article): key nodes" in texts
    assert any(t.startswith("iacodwa (article): timeout") for t in texts)
    assert {"start", "goal"} <= set(texts)
    assert fig.axes[0].get_title() == "aco_classic_20x20, seed 0"


def test_episode_figure_title_is_the_maps_name_not_its_path(tmp_path, monkeypatch):
    from iacodwa_gym.maps.catalogue import shipped_map_path

    path = shipped_map_path("aco_classic_20x20")
    env = {"map": str(path), "max_steps": 5}
    ep = run_episode(EpisodeSpec("dwa", 0, env, record_trajectory=True))
    kept = _capture_figures(monkeypatch)
    plot_episodes(env, 0, [ep], tmp_path / "e.png")
    title = kept[0].axes[0].get_title()
    assert "/" not in title and title.startswith("aco_classic_20x20")


def test_plural():
    from iacodwa_bench.figures import plural

    assert plural(1, "turn") == "1 turn" and plural(2, "turn") == "2 turns"
    assert plural(0, "run") == "0 runs"


def _report(planner, runs):
    from iacodwa_bench.trials import run_trials

    grid = load_map("aco_classic_20x20")
    rep = run_trials(planner, grid, grid.meta.start, grid.meta.goal, runs=runs, seed=0)
    rep["map"] = "/some/long/folder/aco_classic_20x20.txt"
    return grid, rep


def test_plan_figure_one_panel_for_a_non_iterative_planner(tmp_path, monkeypatch):
    from iacodwa_bench.figures import plot_report

    grid, rep = _report("astar-key", 1)
    kept = _capture_figures(monkeypatch)
    plot_report(grid, rep, tmp_path / "p.png")
    (fig,) = kept
    assert len(fig.axes) == 1
    _assert_legends_off_the_maps(fig)
    title = fig.axes[0].get_title()
    assert "aco_classic_20x20" in title and "/" not in title
    assert "key nodes" in _legend_texts(fig.axes[0])


def test_plan_figure_of_an_iterative_planner_names_other_runs(tmp_path, monkeypatch):
    from iacodwa_bench.figures import plot_report

    grid, rep = _report("aco", 3)
    kept = _capture_figures(monkeypatch)
    plot_report(grid, rep, tmp_path / "p.png")
    (fig,) = kept
    assert len(fig.axes) == 2
    _assert_legends_off_the_maps(fig)
    texts = _legend_texts(fig.axes[0])
    assert any(t.startswith("2 other runs") for t in texts), texts
    assert any(t.startswith("best:") and ("turns" in t or "1 turn" in t) for t in texts)


def _synthetic_run(seed, length=30.0, turns=3):
    path = [[0.5, 19.5], [10.0, 10.0], [19.5, 0.5]]
    return {
        "seed": seed,
        "status": "found",
        "length": length,
        "turns": turns,
        "path": path,
        "key_nodes": path,
        "history": [length + 2, length + 1, length],
    }


def test_reproduction_figures_keep_legends_off_the_maps(tmp_path, monkeypatch):
    import collections

    import numpy as np

    from iacodwa_bench import figures

    grid = load_map("aco_classic_20x20")
    start, goal = grid.meta.start, grid.meta.goal
    rows = [
        ("Experiment 1", "iaco-exp1"),
        ("Experiment 2", "iaco-exp2"),
        ("Experiment 3", "iaco-exp3"),
        ("IACO", "iaco"),
        ("A*", "astar"),
    ]
    reports = {
        label: {"runs": [_synthetic_run(0), _synthetic_run(1, 31.0, 1)]} for label, _ in rows
    }
    reports["A*"]["summary"] = {"length": {"best": 29.0}}
    kept = _capture_figures(monkeypatch)
    figures.gradient_figures(tmp_path, grid, start, goal, reports, rows)
    assert len(kept) == 2
    for fig in kept:
        _assert_legends_off_the_maps(fig)
    assert "(30.00 m, 3 turns)" in kept[1].axes[0].get_legend().get_texts()[1].get_text()

    kept.clear()
    poses = np.array([[0.5, 19.5, 0.0], [10.0, 10.0, 0.0], [19.5, 0.5, 0.0]])
    variants = [(f"variant {i}", None, i % 2 == 0) for i in range(4)]
    results = [
        {
            "task": task,
            "variant": label,
            "nominal_heading": nominal,
            "poses": poses,
            "reached": reached,
            "key_nodes": poses[:, :2],
        }
        for task in ("detour", "goal_near_obstacle")
        for label, _, _ in variants
        for nominal, reached in ((True, True), (False, True), (False, False))
    ]
    tasks = {"detour": (start, goal), "goal_near_obstacle": (start, goal)}
    figures.dwa_figures(tmp_path, grid, tasks, variants, results)
    assert len(kept) == 2
    for fig in kept:
        _assert_legends_off_the_maps(fig)
        texts = _legend_texts(fig.axes[0])
        assert {"nominal run", "key nodes", "start", "goal"} <= set(texts), texts

    kept.clear()
    episode = {
        "success": True,
        "reason": "goal",
        "path_length": 30.0,
        "turns": 1,
        "seed": 0,
        "trajectory": poses.tolist(),
        "global_path": poses[:, :2].tolist(),
        "key_nodes": poses[:, :2].tolist(),
    }
    by_label = collections.defaultdict(lambda: [episode])  # every row the figure draws
    figures.fusion_figure(tmp_path, grid, start, goal, by_label, "Fig", "f.png")
    (fig,) = kept
    _assert_legends_off_the_maps(fig)
    texts = _legend_texts(fig.axes[1])
    assert "IACO global path" in texts and "key nodes" in texts
    assert any("1 turn" in t and "turns" not in t for t in texts)

    kept.clear()
    ref = poses[:, :2]
    eps = [
        {"policy": p, "world": 0, "reason": "goal", "time_s": 9.0, "trajectory": poses.tolist()}
        for p in ("dwa", "iacodwa")
    ]
    figures.barn_figure(tmp_path, {0: (grid, ref)}, eps, [0], ("dwa", "iacodwa"), start, goal)
    (fig,) = kept
    _assert_legends_off_the_maps(fig)
