"""Figures of evaluated episodes (like the paper's Figures 10-11) and episode videos."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from iacodwa_gym.maps import OccupancyGrid

COLOURS = (
    "tab:red",
    "tab:blue",
    "tab:green",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
)


def draw_grid(ax: Any, grid: OccupancyGrid, cmap: str = "Greys", vmax: float = 1.4) -> None:
    """Blocked cells in dark grey, in world coordinates (metres), row 0 at the top.

    Args:
        ax: a matplotlib Axes.
        grid: the map.
        cmap: colour map of the cells (0 free, 1 blocked).
        vmax: top of the colour scale; above 1 a blocked cell is drawn lighter than black.
    """
    xmin, ymin, xmax, ymax = grid.bounds
    ax.imshow(
        grid.cells,
        cmap=cmap,
        vmin=0,
        vmax=vmax,
        origin="upper",
        extent=(xmin, xmax, ymin, ymax),
        interpolation="nearest",
    )
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_episodes(
    env_kwargs: dict[str, Any], seed: int, episodes: list[dict[str, Any]], path: Path
) -> None:
    """Map, global paths (dashed), key nodes (stars) and executed trajectories, one colour
    per policy; the episodes must share the map of ``env_kwargs`` under ``seed``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import iacodwa_gym  # noqa: F401

    env = gym.make("IndoorAGV-v0", **env_kwargs)
    _, info = env.reset(seed=seed)
    env.close()
    grid = info["grid"]
    fig, ax = plt.subplots(figsize=(7, 7 * grid.height / max(grid.width, 1) + 0.5))
    draw_grid(ax, grid)
    for colour, ep in zip(COLOURS, episodes):
        label = f"{ep['policy']} ({ep['reason']}, {ep['path_length']:.1f} m, {ep['turns']} turns)"
        gp = np.asarray(ep.get("global_path") or np.zeros((0, 2)))
        if len(gp):
            ax.plot(gp[:, 0], gp[:, 1], "--", color=colour, lw=1, alpha=0.8)
        kn = np.asarray(ep.get("key_nodes") or np.zeros((0, 2)))
        if len(kn):
            ax.plot(kn[:, 0], kn[:, 1], "*", color=colour, ms=9)
        traj = np.asarray(ep.get("trajectory") or np.zeros((0, 2)))
        if len(traj):
            ax.plot(traj[:, 0], traj[:, 1], "-", color=colour, lw=2, label=label)
    start, goal = np.asarray(info["start"]), np.asarray(info["goal"])
    ax.plot(*start, "o", color="black", ms=8, label="start")
    ax.plot(*goal, "X", color="black", ms=9, label="goal")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(f"{env_kwargs.get('map', 'default map')}, seed {seed}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def record_video(
    policy_name: str,
    env_kwargs: dict[str, Any],
    seed: int,
    path: Path,
    policy_kwargs: dict[str, Any] | None = None,
    fps: int = 10,
) -> int:
    """Render one episode to ``path`` (.gif with pillow; .mp4 needs imageio-ffmpeg).

    Returns:
        The number of frames written.
    """
    import iacodwa_gym  # noqa: F401
    from planners.policies import make_policy

    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--video: use a .gif or .mp4 file name, got {path.name!r}")
    env = gym.make("IndoorAGV-v0", render_mode="rgb_array", **env_kwargs)
    policy = make_policy(policy_name, seed=seed, **(policy_kwargs or {}))
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    _share_overlay(env, policy)
    frames = [env.render()]
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        policy.observe(info)
        _share_overlay(env, policy)
        frames.append(env.render())
        if terminated or truncated:
            break
    env.close()
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)
    else:
        try:
            import imageio.v2 as imageio
        except ImportError as err:
            raise ValueError("--video .mp4 needs imageio and imageio-ffmpeg; use .gif") from err
        imageio.mimwrite(path, frames, fps=fps)
    return len(frames)


def _share_overlay(env: gym.Env, policy: Any) -> None:
    setter = getattr(env.unwrapped, "set_overlay", None)
    if setter is not None and len(policy.global_path):
        setter(path=policy.global_path, key_nodes=policy.key_nodes)
