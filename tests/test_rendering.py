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


# ----------------------------------------------------------------------------- size, robot, caption
ROBOT_RGB = (200, 40, 40)
PATH_RGB = (60, 110, 220)


def _count(frame: np.ndarray, rgb) -> int:
    return int(np.all(frame == np.array(rgb, np.uint8), axis=-1).sum())


def test_render_size_gives_frames_of_exactly_that_size():
    env = gym.make(
        "IndoorAGV-v0", map="paper_50x50", render_mode="rgb_array", render_size=(320, 200)
    )
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (200, 320, 3) and frame.dtype == np.uint8
    env.close()


@pytest.mark.parametrize("size", [(8, 100), (100,), "big", (100.5, 100), (True, 100), (5000, 100)])
def test_bad_render_size_is_a_config_error(size):
    from iacodwa_gym.validation import ConfigError

    with pytest.raises(ConfigError, match="render_size"):
        gym.make("IndoorAGV-v0", render_size=size)


def test_robot_is_drawn_at_least_six_pixels_in_radius():
    grid = OccupancyGrid(np.zeros((600, 600), dtype=bool), resolution=1.0)
    r = Renderer(grid)  # 1 px per cell: the 0.177 m robot would be a fraction of a pixel
    frame = r.draw(_frame(grid, pose=(300.0, 300.0, 0.0), ranges=np.full(16, 0.0)))
    assert _count(frame, ROBOT_RGB) >= np.pi * 5.0**2


def test_caption_is_drawn_and_cleared_at_reset():
    env = gym.make("IndoorAGV-v0", map="aco_classic_20x20", render_mode="rgb_array")
    env.reset(seed=0)
    plain = env.render()
    env.get_wrapper_attr("set_caption")("iacodwa  step 3  t 0.3 s  return 1.2")
    captioned = env.render()
    changed = np.any(plain != captioned, axis=-1)
    rows, cols = np.nonzero(changed)
    assert changed.any() and rows.max() < 30 and cols.min() < 10  # top left only
    env.reset(seed=0)
    assert np.array_equal(env.render(), plain)
    with pytest.raises(TypeError):
        env.get_wrapper_attr("set_caption")(3)
    env.close()


def test_frames_recorded_through_policy_feed_show_the_global_path():
    from planners.policies import make_policy
    from planners.policy import PolicyFeed

    class Keep(gym.Wrapper):  # stands for RecordVideo: renders after reset and every step
        frames: list = []

        def reset(self, **kw):
            out = self.env.reset(**kw)
            self.frames.append(self.env.render())
            return out

        def step(self, action):
            out = self.env.step(action)
            self.frames.append(self.env.render())
            return out

    policy = make_policy("astar-dwa", seed=0)
    inner = gym.make("IndoorAGV-v0", map="aco_classic_20x20", render_mode="rgb_array")
    env = Keep(PolicyFeed(inner, policy))
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    env.step(action)
    assert len(env.frames) == 2
    assert all(_count(f, PATH_RGB) > 50 for f in env.frames)
    bare = gym.make("IndoorAGV-v0", map="aco_classic_20x20", render_mode="rgb_array")
    bare.reset(seed=0)
    assert _count(bare.render(), PATH_RGB) < _count(env.frames[0], PATH_RGB)
    env.close()
    bare.close()


def test_record_video_writes_an_mp4_with_the_video_extra(tmp_path):
    pytest.importorskip("moviepy")
    pytest.importorskip("imageio_ffmpeg")
    from gymnasium.wrappers import RecordVideo

    from planners.policies import make_policy
    from planners.policy import PolicyFeed

    policy = make_policy("astar-dwa", seed=0)
    env = gym.make(
        "IndoorAGV-v0",
        map="aco_classic_20x20",
        render_mode="rgb_array",
        render_size=(320, 320),
        max_steps=15,
    )
    env = RecordVideo(PolicyFeed(env, policy), str(tmp_path / "videos"), disable_logger=True)
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        done = term or trunc
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert video.stat().st_size > 1000


def test_evaluate_video_mp4_with_the_video_extra(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from iacodwa_bench.figures import record_video

    out = tmp_path / "ep.mp4"
    n = record_video("dwa", {"map": "aco_classic_20x20", "max_steps": 10}, 0, out)
    assert n == 11 and out.stat().st_size > 1000
