"""Figures of the harness: episodes (like the paper's Figures 10-11) and episode videos, the
planner trials of ``scripts/plan.py``, the shipped-map pictures, and the reproduction's figures
(Figures 6-7, 3/8 and 4/9, 10-11, the BARN examples).

matplotlib is imported on first use (choice: ``import iacodwa_bench.figures`` stays light for the
process-pool workers that never draw).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import iacodwa_gym  # noqa: F401  (registers the env)
from iacodwa_bench.rollout import rollout
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.metrics import path_length
from iacodwa_gym.registration import ENV_ID
from planners.policies import make_policy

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


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, out: Path, name: str) -> str:
    """Save ``fig`` as ``out/figures/<name>`` and close it; return ``figures/<name>``."""
    folder = Path(out) / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / name, dpi=110)
    pyplot().close(fig)
    return f"figures/{name}"


def plot_episodes(
    env_kwargs: dict[str, Any], seed: int, episodes: list[dict[str, Any]], path: Path
) -> None:
    """Map, global paths (dashed), key nodes (stars) and executed trajectories, one colour
    per policy; the episodes must share the map of ``env_kwargs`` under ``seed``."""
    plt = pyplot()
    env = gym.make(ENV_ID, **env_kwargs)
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
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--video: use a .gif or .mp4 file name, got {path.name!r}")
    env = gym.make(ENV_ID, render_mode="rgb_array", **env_kwargs)
    policy = make_policy(policy_name, seed=seed, **(policy_kwargs or {}))
    try:
        frames = rollout(env, policy, seed, render=True, overlay=True).frames
    finally:
        env.close()
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)
    else:
        try:
            import imageio.v2 as imageio  # optional: only .mp4 needs it
        except ImportError as err:
            raise ValueError("--video .mp4 needs imageio and imageio-ffmpeg; use .gif") from err
        imageio.mimwrite(path, frames, fps=fps)
    return len(frames)


def plot_report(grid: Any, report: dict[str, Any], out: Path) -> None:
    """Map with every run's path (the best in bold) and key nodes; convergence curves."""
    plt = pyplot()
    fig, (ax, axc) = plt.subplots(1, 2, figsize=(12, 5.5))
    draw_grid(ax, grid)
    found = [r for r in report["runs"] if r["status"] == "found"]
    best = min(found, key=lambda r: r["length"]) if found else None
    for r in found:
        p = np.asarray(r["path"])
        if r is not best:
            ax.plot(p[:, 0], p[:, 1], color="tab:blue", alpha=0.25, lw=1)
    if best is not None:
        p = np.asarray(best["path"])
        ax.plot(
            p[:, 0],
            p[:, 1],
            color="tab:red",
            lw=2,
            label=f"best: {best['length']:.3f} m, {best['turns']} turns (seed {best['seed']})",
        )
        k = np.asarray(best["key_nodes"])
        if len(k):
            ax.plot(k[:, 0], k[:, 1], "*", color="gold", mec="k", ms=10, label="key nodes")
    ax.plot(*report["start"], "o", color="tab:green", ms=8, label="start")
    ax.plot(*report["goal"], "s", color="tab:purple", ms=8, label="goal")
    cc = report["params"].get("corner_cutting", False)
    ax.set_title(f"{report['planner']} on {report['map']} (corner cutting {'on' if cc else 'off'})")
    ax.legend(loc="best", fontsize=8)
    curves = [r for r in report["runs"] if r["history"]]
    for r in curves:
        h = np.array([np.nan if v is None else v for v in r["history"]], dtype=float)
        axc.plot(np.arange(1, len(h) + 1), h, lw=1, alpha=0.7)
    axc.set_title("convergence: best grid-path length per iteration")
    axc.set_xlabel("iteration")
    axc.set_ylabel("length / m")
    if not curves:
        axc.text(
            0.5, 0.5, "not an iterative planner", ha="center", va="center", transform=axc.transAxes
        )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def render_map(grid: OccupancyGrid, path: Path) -> None:
    """A PNG of the map: obstacles black, start green circle, goal red star, task goals."""
    plt = pyplot()
    w_m, h_m = grid.size_m
    scale = 4.5 / max(w_m, h_m)
    fig, ax = plt.subplots(figsize=(w_m * scale + 2.2, h_m * scale + 0.7), dpi=100)
    draw_grid(ax, grid, cmap="gray_r", vmax=1.25)
    colours = ["tab:orange", "tab:purple", "tab:cyan", "tab:olive", "tab:pink"]
    m = grid.meta
    for k, (task, (s, g)) in enumerate(m.tasks.items()):
        c = colours[k % len(colours)]
        if s != m.start:
            ax.plot(*s, "o", ms=6, mfc="none", mec=c)
        if g != m.goal:
            ax.plot(*g, "D", ms=6, color=c, label=task)
    if m.start is not None:
        ax.plot(*m.start, "o", ms=8, color="tab:green", label="start")
    if m.goal is not None:
        ax.plot(*m.goal, "*", ms=12, color="tab:red", label="goal")
    ax.set_title(f"{m.name}: {grid.height}x{grid.width} cells of {grid.resolution:g} m", fontsize=9)
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    if m.start is not None or m.tasks:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def _best_run(report: dict[str, Any]) -> dict[str, Any] | None:
    found = [r for r in report["runs"] if r["status"] == "found"]
    if not found:
        return None
    return min(found, key=lambda r: (r["length"], r["turns"], r["seed"]))


def gradient_figures(
    out: Path,
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    reports: dict[str, dict[str, Any]],
    rows: Sequence[tuple[str, str]],
) -> list[str]:
    """Figure 6 (the best path of each gradient step) and Figure 7 (the best path of every
    algorithm of ``rows``, and the convergence curves) of the Table 1 ``reports``."""
    plt = pyplot()
    written = []
    # Figure 6: the best path of each gradient step.
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4))
    for ax, label in zip(axes, ("Experiment 1", "Experiment 2", "Experiment 3", "IACO")):
        draw_grid(ax, grid)
        best = _best_run(reports[label])
        title = label
        if best is not None:
            p = np.asarray(best["path"])
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:red", lw=2)
            if label == "IACO":
                kn = np.asarray(best["key_nodes"])
                ax.plot(kn[:, 0], kn[:, 1], "*", color="tab:blue", ms=10)
            title += f": {best['length']:.2f} m, {best['turns']} turns (seed {best['seed']})"
        ax.plot(*start, "o", color="black", ms=7)
        ax.plot(*goal, "X", color="black", ms=8)
        ax.set_title(title, fontsize=9)
    fig.suptitle("Figure 6 (ours): best path of each gradient step, aco_classic_20x20")
    fig.tight_layout()
    written.append(save_figure(fig, out, "fig6_gradient_paths.png"))

    # Figure 7(a): the best path of every algorithm; 7(b): convergence.
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.6))
    draw_grid(ax, grid)
    for colour, (label, _) in zip(COLOURS, rows):
        best = _best_run(reports[label])
        if best is None:
            continue
        p = np.asarray(best["path"])
        ax.plot(
            p[:, 0],
            p[:, 1],
            "-",
            color=colour,
            lw=1.8,
            label=f"{label} ({best['length']:.2f} m, {best['turns']} turns)",
        )
    ax.plot(*start, "o", color="black", ms=7)
    ax.plot(*goal, "X", color="black", ms=8)
    ax.legend(fontsize=7, loc="lower left", framealpha=0.9)
    ax.set_title("(a) best path of each algorithm")
    for colour, (label, name) in zip(COLOURS, rows):
        if name in ("astar", "theta"):
            continue
        hist = np.array(
            [[np.nan if h is None else h for h in r["history"]] for r in reports[label]["runs"]],
            dtype=float,
        )
        if hist.size == 0:
            continue
        it = np.arange(1, hist.shape[1] + 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # iterations before any path
            mean = np.nanmean(hist, axis=0)
            low, high = np.nanmin(hist, axis=0), np.nanmax(hist, axis=0)
        # IACO's colony is Experiment 3's (same seeds): the curves coincide, IACO dashed.
        bx.plot(it, mean, "--" if name == "iaco" else "-", color=colour, lw=1.6, label=label)
        bx.fill_between(it, low, high, color=colour, alpha=0.12)
    astar = reports["A*"]["summary"]["length"]["best"]
    if astar is not None:
        bx.axhline(astar, color="black", ls=":", lw=1.2, label="A* (grid optimum)")
    bx.set_xlabel("iteration")
    bx.set_ylabel("best grid-path length so far (m)")
    bx.set_title(
        f"(b) convergence: mean over {len(next(iter(reports.values()))['runs'])} runs,"
        " band = min-max"
    )
    bx.legend(fontsize=7)
    fig.tight_layout()
    written.append(save_figure(fig, out, "fig7_paths_convergence.png"))
    return written


def dwa_figures(
    out: Path,
    grid: OccupancyGrid,
    tasks: dict[str, tuple[Any, Any]],
    variants: Sequence[tuple[str, Any, bool]],
    results: list[dict[str, Any]],
) -> list[str]:
    """Section 6.2's figures (3/8 and 4/9): per task of ``tasks`` (name -> start, goal), one
    panel per variant of ``variants`` with its runs of ``results``."""
    plt = pyplot()
    written = []
    pairs = {
        "detour": ((0, "Figure 3"), (1, "Figure 8")),
        "goal_near_obstacle": ((1, "Figure 4"), (3, "Figure 9")),
    }
    for task, panels in pairs.items():
        start, goal = tasks[task]
        indices = [p[0] for p in panels] + [
            i for i in range(len(variants)) if i not in [p[0] for p in panels]
        ]
        fig, axes = plt.subplots(1, len(indices), figsize=(4.6 * len(indices), 4.9))
        for ax, index in zip(axes, indices):
            label = variants[index][0]
            fig_name = next((name for i, name in panels if i == index), "extra")
            runs = [r for r in results if r["task"] == task and r["variant"] == label]
            draw_grid(ax, grid)
            for r in runs:
                if r["nominal_heading"]:
                    continue
                p = r["poses"]
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    "-",
                    lw=0.7,
                    alpha=0.5,
                    color="tab:green" if r["reached"] else "tab:orange",
                )
            nominal = next(r for r in runs if r["nominal_heading"])
            p = nominal["poses"]
            ax.plot(p[:, 0], p[:, 1], "-", lw=2.2, color="tab:red")
            if nominal["key_nodes"] is not None:
                kn = nominal["key_nodes"]
                ax.plot(kn[:, 0], kn[:, 1], "--*", color="tab:blue", lw=0.8, ms=8)
            ax.plot(*start, "o", color="black", ms=7)
            ax.plot(*goal, "X", color="black", ms=8)
            drawn = [r for r in runs if not r["nominal_heading"]]
            reached = sum(r["reached"] for r in drawn)
            state = "reached" if nominal["reached"] else "NOT reached"
            ax.set_title(
                f"{label}\n({fig_name}) nominal: {state}"
                f", {reached}/{len(drawn)} random-heading runs reached",
                fontsize=8,
            )
        fig.suptitle(
            f"Section 6.2, task {task}: red = nominal run, green/orange = random-heading"
            " runs that did / did not reach the goal",
            fontsize=9,
        )
        fig.tight_layout()
        written.append(save_figure(fig, out, f"dwa_{task}.png"))
    return written


def _best_episode(eps: list[dict[str, Any]]) -> dict[str, Any] | None:
    ok = [e for e in eps if e["success"]]
    if ok:
        return min(ok, key=lambda e: (e["path_length"], e["turns"], e["seed"]))
    return eps[0] if eps else None


def fusion_figure(
    out: Path,
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    by_label: dict[str, list[dict[str, Any]]],
    figure: str,
    name: str,
) -> str:
    """Figure 10 or 11: the best run of each row of ``by_label`` (label -> episodes)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(20, 5.4))

    def traj(ax: Any, label: str, colour: str, lw: float = 2.0, show_global: bool = False):
        e = _best_episode(by_label[label])
        if e is None or not e.get("trajectory"):
            return
        p = np.asarray(e["trajectory"])
        state = "" if e["success"] else f", NOT reached ({e['reason']})"
        text = (
            f"{label}: {e['path_length']:.2f} m, {e['turns']} turns{state}"
            if e["success"]
            else f"{label} (seed {e['seed']}){state}"
        )
        ax.plot(p[:, 0], p[:, 1], "-", color=colour, lw=lw, label=text)
        if show_global and e.get("global_path"):
            gp = np.asarray(e["global_path"])
            ax.plot(gp[:, 0], gp[:, 1], "--", color="black", lw=0.9, label="IACO global path")
            kn = np.asarray(e.get("key_nodes") or np.zeros((0, 2)))
            if len(kn):
                ax.plot(kn[:, 0], kn[:, 1], "*", color="black", ms=9, label="key nodes")

    panels = (
        ("(a) DWA", [("DWA", "tab:orange")], False),
        ("(b) IACO-DWA", [("IACO-DWA", "tab:red")], True),
        ("(c) IACO-DWA vs ACO", [("ACO", "tab:blue"), ("IACO-DWA", "tab:red")], False),
        (
            "(d) IACO-DWA vs fusions",
            [
                ("ACO-DWA ([35] stand-in)", "tab:purple"),
                ("A*-DWA", "tab:green"),
                ("IACO-DWA", "tab:red"),
            ],
            False,
        ),
    )
    for ax, (title, lines, show_global) in zip(axes, panels):
        draw_grid(ax, grid)
        if title.startswith("(a)"):
            for e in by_label["DWA"]:
                if e.get("trajectory"):
                    p = np.asarray(e["trajectory"])
                    ax.plot(p[:, 0], p[:, 1], "-", color="tab:orange", lw=0.6, alpha=0.4)
        for label, colour in lines:
            traj(ax, label, colour, show_global=show_global)
        ax.plot(*start, "o", color="black", ms=7)
        ax.plot(*goal, "X", color="black", ms=8)
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7, loc="upper left", framealpha=0.9)
    fig.suptitle(
        f"{figure} (ours): best run of each algorithm on {grid.meta.name}"
        " (thin lines in (a): all DWA runs)",
        fontsize=10,
    )
    fig.tight_layout()
    return save_figure(fig, out, name)


def barn_figure(
    out: Path,
    worlds: dict[int, Any],
    episodes: list[dict[str, Any]],
    ids: list[int],
    policies: Sequence[str],
    start: Any,
    goal: Any,
) -> str:
    """The BARN examples: per world of ``ids``, the reference and every policy's trajectory."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(ids), figsize=(4.2 * len(ids), 8))
    axes = np.atleast_1d(axes)
    for ax, i in zip(axes, ids):
        grid, ref = worlds[i]
        ref_len = path_length(ref)
        draw_grid(ax, grid)
        ax.plot(
            ref[:, 0], ref[:, 1], ":", color="black", lw=1.2, label=f"reference ({ref_len:.2f} m)"
        )
        for colour, name in zip(COLOURS, policies):
            e = next(e for e in episodes if e["policy"] == name and e["world"] == i)
            p = np.asarray(e.get("trajectory") or np.zeros((0, 2)))
            if len(p):
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    "-",
                    color=colour,
                    lw=1.5,
                    label=f"{name}: {e['reason']}, {e['time_s']:.1f} s",
                )
        ax.plot(*start[:2], "o", color="black", ms=6)
        ax.plot(*goal, "X", color="black", ms=8)
        ax.set_title(f"BARN world {i}", fontsize=9)
        ax.legend(fontsize=6, loc="lower left", framealpha=0.9)
    fig.tight_layout()
    return save_figure(fig, out, "barn_examples.png")
