"""The shipped maps: the catalogue (:mod:`iacodwa_gym.maps.catalogue`: lookup by name,
``list_maps``), their default tasks and features, the builders of the generated ones
(:mod:`iacodwa_gym.maps.shipped`) and the pictures and README table kept current."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import ndimage

from iacodwa_gym.maps import SHIPPED_MAPS_DIR, MapError, list_maps, load_map, shipped_map_path
from iacodwa_gym.maps.generators import corridor_connected
from iacodwa_gym.maps.shipped import paper_50x50_map, write_indoor_lab


def test_load_by_name_and_list_maps() -> None:
    names = list_maps()
    assert {"aco_classic_20x20", "paper_env2_20x20", "paper_50x50", "indoor_lab"} <= set(names)
    assert names == sorted(names)
    g = load_map("aco_classic_20x20")
    assert g.shape == (20, 20) and g.name == "aco_classic_20x20"
    with pytest.raises(MapError, match="did you mean aco_classic_20x20"):
        load_map("aco_clasic_20x20")
    assert Path(shipped_map_path("indoor_lab")).parent == Path(SHIPPED_MAPS_DIR)
    with pytest.raises(MapError, match=r"no map file or shipped map named 'nowhere'.*indoor_lab"):
        shipped_map_path("nowhere")  # the message lists the shipped maps


@pytest.mark.parametrize("name", list_maps())
def test_every_shipped_map_loads_with_a_valid_default_task(name: str) -> None:
    g = load_map(name)
    m = g.meta
    assert m.name == name and m.source and m.licence
    assert m.start is not None and m.goal is not None
    if name == "aco_classic_20x20":
        g.check_query(m.start, m.goal)  # the ACO literature's task on the raw map
    else:
        g.inflate(0.2).check_query(m.start, m.goal)
        g.inflate(0.2, outside_blocked=True).check_query(m.start, m.goal)
    for task, (s, goal) in m.tasks.items():
        g.inflate(0.2).check_query(s, goal, what=task)


def test_aco_classic_is_the_benchmark_matrix_with_its_task() -> None:
    g = load_map("aco_classic_20x20")
    assert g.cells.sum() == 118  # aco_ground_truth.csv: n_obstacle_cells
    assert tuple(g.world_to_cell(g.meta.start)) == (0, 0)
    assert tuple(g.world_to_cell(g.meta.goal)) == (19, 19)


def test_paper_env2_has_the_dwa_failure_mode_features() -> None:
    g = load_map("paper_env2_20x20")
    m = g.meta
    assert g.shape == (20, 20) and m.start == (2.5, 0.5)
    assert m.tasks["detour"][1] == (17.5, 11.5)
    near = m.tasks["goal_near_obstacle"][1]
    assert near == (9.5, 12.5)
    r, c = g.world_to_cell(near)
    assert any(g.cells[r + dr, c + dc] for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)))
    labels = g.connected_components()
    assert labels.max() == 1  # one free region
    blocks, n = ndimage.label(g.cells)
    assert n >= 5
    # Gaps of at least two cells between the blocks: dilating each block by one cell (8-way)
    # never touches another block.
    for k in range(1, n + 1):
        grown = ndimage.binary_dilation(blocks == k, np.ones((3, 3), bool), iterations=2)
        assert not (grown & (blocks > 0) & (blocks != k)).any(), k
    for _, (s, goal) in m.tasks.items():
        assert corridor_connected(g, s, goal, 2)


def test_paper_50x50_is_reproducible_and_robot_sized() -> None:
    g = load_map("paper_50x50")
    assert g.shape == (50, 50)
    assert (g.meta.start, g.meta.goal) == ((3.5, 0.5), (47.5, 45.5))
    assert corridor_connected(g.inflate(0.2), g.meta.start, g.meta.goal, 2)
    assert 0.15 < g.cells.mean() < 0.4
    assert (paper_50x50_map().cells == g.cells).all()
    assert not (paper_50x50_map(seed=1).cells == g.cells).all()  # the seed is what fixes it


def test_indoor_lab_is_a_ros_map_reproducible_from_its_seed(tmp_path: Path) -> None:
    g = load_map("indoor_lab")
    assert g.resolution == 0.05 and g.origin == (0.0, 0.0)
    assert 7.9 < g.size_m[0] < 9.0 and 5.9 < g.size_m[1] < 7.0
    doc = yaml.safe_load((Path(SHIPPED_MAPS_DIR) / "indoor_lab.yaml").read_text())
    assert doc["image"] == "indoor_lab.pgm" and doc["mode"] == "trinary"
    unknown_free = load_map("indoor_lab", unknown_as_blocked=False)
    assert unknown_free.cells.sum() < g.cells.sum()  # it has unknown pixels
    write_indoor_lab(tmp_path)
    for name in ("indoor_lab.pgm", "indoor_lab.yaml", "indoor_lab.meta.yaml"):
        assert (tmp_path / name).read_bytes() == (Path(SHIPPED_MAPS_DIR) / name).read_bytes()
