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
