"""Rendering (:mod:`iacodwa_gym.rendering`): frames drawn from a FrameState, the env's
"rgb_array" and "human" modes, and video recording; through the public API only."""

from __future__ import annotations

import sys
import types

import gymnasium as gym
import numpy as np
import pytest

import iacodwa_gym  # noqa: F401  (registers IndoorAGV-v0)
from iacodwa_gym.env import IndoorAGVEnv
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.rendering import FrameState, Renderer


def test_rgb_array_frames_show_the_scene(open_map):
    env = IndoorAGVEnv(
        map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), render_mode="rgb_array"
    )
    env.reset(seed=0)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.shape[0] >= 300
    scale = f0.shape[0] / 10  # pixels per metre
    robot_px = f0[int((10 - 5.0) * scale), int((1.5 - 0.1) * scale)]  # behind the heading line
    assert robot_px[0] > 150 and robot_px[1] < 100  # red robot
    goal_px = f0[int((10 - 5.0) * scale), int(8.5 * scale)]
    assert goal_px[1] > goal_px[0]  # green goal marker
    for _ in range(20):
        env.step(np.array([1.0, 0.5], np.float32))
    env.set_overlay(path=[(1.5, 5.0), (5.0, 8.0), (8.5, 5.0)], key_nodes=[(5.0, 8.0)])
    f1 = env.render()
    assert f1.shape == f0.shape and not np.array_equal(f0, f1)
    blue = (f1[..., 2] > 180) & (f1[..., 0] < 100)
    assert blue.sum() > 50  # the global path overlay
    with pytest.raises(ValueError, match="path"):
        env.set_overlay(path=[1, 2, 3])


def test_human_mode_renders_without_display(monkeypatch, open_map):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    env = IndoorAGVEnv(map=open_map(), start=(1.5, 5.0), goal=(8.5, 5.0), render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step(np.array([1.0, 0.0], np.float32))
    shown = set(plt.get_fignums()) - before
    assert len(shown) == 1  # one window, reused by the step's render
    env.close()
    assert set(plt.get_fignums()) == before  # closed with the env
    env.close()  # closing twice is harmless


def test_record_video_gets_frames(tmp_path, monkeypatch):
    frames: list = []

    class FakeClip:
        def __init__(self, images, fps):
            frames.extend(images)
            self.fps = fps

        def write_videofile(self, path, logger=None):
            open(path, "wb").close()

    for name in ("moviepy", "moviepy.video", "moviepy.video.io"):
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    clip_mod = types.ModuleType("moviepy.video.io.ImageSequenceClip")
    clip_mod.ImageSequenceClip = FakeClip
    monkeypatch.setitem(sys.modules, "moviepy.video.io.ImageSequenceClip", clip_mod)
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("IndoorAGV-v0", render_mode="rgb_array"),
        str(tmp_path / "videos"),
        episode_trigger=lambda e: True,
    )
    env.reset(seed=0)
    for _ in range(15):
        _, _, term, trunc, _ = env.step(np.array([0.5, 0.2], np.float32))
        if term or trunc:
            break
    env.close()
    assert len(frames) >= 10
    assert all(f.dtype == np.uint8 and f.shape == frames[0].shape for f in frames)


def _frame(grid: OccupancyGrid, **kw) -> FrameState:
    angles = np.linspace(-np.pi, np.pi, 16, endpoint=False)
    state = {
        "grid": grid,
        "pose": (2.0, 1.5, 0.0),
        "trajectory": np.array([[1.0, 1.0, 0.0], [2.0, 1.5, 0.0]]),
        "ranges": np.full(16, 1.0),
        "beam_angles": angles,
        "start": (1.0, 1.0),
        "goal": (5.0, 2.5),
        "goal_tolerance": 0.2,
        "robot_radius": 0.177,
    }
    return FrameState(**{**state, **kw})


def test_renderer_draws_an_rgb_frame_of_the_maps_shape(open_map):
    grid = open_map(4, 6, 0.5)  # 3 x 2 m
    renderer = Renderer(grid)
    frame = renderer.draw(_frame(grid))
    s = renderer.scale
    assert frame.dtype == np.uint8 and frame.shape == (4 * s, 6 * s, 3)
    assert max(frame.shape[:2]) <= Renderer.TARGET_PX
    # The robot (red) is drawn at its pose: x = 2 m, y = 1.5 m, so pixel column 2 / 0.5 * s
    # and row (4 - 1.5 / 0.5) * s; just behind the white heading line.
    u, v = renderer.px((2.0 - 0.05, 1.5))[0]
    r, g, b = frame[int(v), int(u)]
    assert r > 150 and g < 100 and b < 100
    # The frame shows only what the state holds: the same state, the same frame; an overlay
    # path changes it.
    np.testing.assert_array_equal(renderer.draw(_frame(grid)), frame)
    path = np.array([[0.5, 0.5], [2.5, 1.8]])
    assert not np.array_equal(renderer.draw(_frame(grid, overlay_path=path)), frame)
    with pytest.raises(AttributeError):
        _frame(grid).pose = (0.0, 0.0, 0.0)  # frozen


def test_env_frame_is_the_renderer_drawing_the_env_frame_state(open_map):
    env = IndoorAGVEnv(
        map=open_map(), start=(1.5, 5.0, 0.0), goal=(8.5, 5.0), render_mode="rgb_array"
    )
    _, reset_info = env.reset(seed=0)
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([1.0, 0.3], np.float32))
    env.set_overlay(path=[(1.5, 5.0), (8.5, 5.0)], key_nodes=[(5.0, 5.0)])
    state = env.frame_state()
    assert state.grid is reset_info["grid"] and state.pose == info["pose"]
    assert (state.start, state.goal) == (reset_info["start"], reset_info["goal"])
    assert state.trajectory.shape == (6, 3) and state.ranges.shape == state.beam_angles.shape
    np.testing.assert_array_equal(state.overlay_nodes, [[5.0, 5.0]])
    np.testing.assert_array_equal(env.render(), Renderer(state.grid).draw(state))
    env.set_overlay()
    assert env.frame_state().overlay_path is None and env.frame_state().overlay_nodes is None
