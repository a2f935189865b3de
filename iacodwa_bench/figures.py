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
from iacodwa_bench.progress import Progress
from iacodwa_bench.rollout import rollout
from iacodwa_gym.maps import OccupancyGrid
from iacodwa_gym.metrics import path_length
from iacodwa_gym.registration import ENV_ID
from planners.policies import ORIGIN, make_policy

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


#: Where a legend goes: to the right of its axes, outside the map (never over it).
LEGEND_RIGHT = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}
#: Or below its axes (for rows of panels).
LEGEND_BELOW = {"loc": "upper center", "bbox_to_anchor": (0.5, -0.14), "borderaxespad": 0.0}


def plural(n: float, word: str) -> str:
    """``"1 turn"``, ``"2 turns"``, ``"1.5 turns"``."""
    text = f"{n:g}" if isinstance(n, float) else str(n)
    return f"{text} {word}" + ("" if n == 1 else "s")


def map_title(grid: OccupancyGrid, fallback: Any = "") -> str:
    """The map's name (``grid.meta.name``), else the stem of ``fallback`` (a file or name):
    never a full file path."""
    name = grid.meta.name if grid.meta is not None else ""
    if not name and fallback:
        name = Path(str(fallback)).stem
    return name or "map"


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
    fig, ax = plt.subplots(figsize=(10, 6.5 * grid.height / max(grid.width, 1) + 0.8))
    draw_grid(ax, grid)
    for colour, ep in zip(COLOURS, episodes):
        name = ep["policy"]
        whose = ORIGIN.get(name)
        name = f"{name} ({whose})" if whose else name
        label = f"{name}: {ep['reason']}, {ep['path_length']:.1f} m, {plural(ep['turns'], 'turn')}"
        gp = np.asarray(ep.get("global_path") or np.zeros((0, 2)))
        if len(gp):
            ax.plot(
                gp[:, 0],
                gp[:, 1],
                "--",
                color=colour,
                lw=1,
                alpha=0.8,
                label=f"{name}: global path",
            )
        kn = np.asarray(ep.get("key_nodes") or np.zeros((0, 2)))
        if len(kn):
            ax.plot(kn[:, 0], kn[:, 1], "*", color=colour, ms=9, label=f"{name}: key nodes")
        traj = np.asarray(ep.get("trajectory") or np.zeros((0, 2)))
        if len(traj):
            ax.plot(traj[:, 0], traj[:, 1], "-", color=colour, lw=2, label=label)
    start, goal = np.asarray(info["start"]), np.asarray(info["goal"])
    ax.plot(*start, "o", color="black", ms=8, label="start")
    ax.plot(*goal, "X", color="black", ms=9, label="goal")
    ax.legend(fontsize=8, **LEGEND_RIGHT)
    ax.set_title(f"{map_title(grid, env_kwargs.get('map'))}, seed {seed}")
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def record_video(
    policy_name: str,
    env_kwargs: dict[str, Any],
    seed: int,
    path: Path,
    policy_kwargs: dict[str, Any] | None = None,
    fps: int = 10,
    progress: bool = False,
) -> int:
    """Render one episode to ``path`` (.gif with pillow; .mp4 needs the ``video`` extra:
    imageio and imageio-ffmpeg). Each frame shows the policy's global path and a caption
    (policy, step, time, return).

    Args:
        policy_name: a registered policy.
        env_kwargs: the env's keywords.
        seed: the reset seed.
        path: the .gif or .mp4 file.
        policy_kwargs: the policy's keywords.
        fps: frames per second.
        progress: count the rendered steps on stderr.

    Returns:
        The number of frames written.
    """
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--video: use a .gif or .mp4 file name, got {path.name!r}")
    env = _Captioned(gym.make(ENV_ID, render_mode="rgb_array", **env_kwargs), policy_name)
    policy = make_policy(policy_name, seed=seed, **(policy_kwargs or {}))
    with Progress(None, f"video {path.name}: steps", enabled=progress, every=100) as bar:
        env.on_step = bar.update
        try:
            frames = rollout(env, policy, seed, render=True, overlay=True).frames
        finally:
            env.close()
        bar.line(f"{len(frames)} frames")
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


class _Captioned(gym.Wrapper):
    """Sets the env's frame caption (policy, step, time, return) after reset and every step,
    through the env's public ``set_caption``."""

    def __init__(self, env: gym.Env, policy_name: str) -> None:
        super().__init__(env)
        self.policy_name = policy_name
        self.on_step: Any = None
        self._set = env.get_wrapper_attr("set_caption")
        self._steps, self._return, self._dt = 0, 0.0, 0.1

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._steps, self._return, self._dt = 0, 0.0, float(info.get("dt", 0.1))
        self._caption()
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        self._return += float(reward)
        self._caption(info.get("reason", "") if terminated or truncated else "")
        if self.on_step is not None:
            self.on_step()
        return obs, reward, terminated, truncated, info

    def _caption(self, end: str = "") -> None:
        text = (
            f"{self.policy_name}  step {self._steps}  t {self._steps * self._dt:.1f} s"
            f"  return {self._return:.1f}" + (f"  {end}" if end else "")
        )
        self._set(text)


def plot_report(grid: Any, report: dict[str, Any], out: Path) -> None:
    """Map with every run's path (the best in bold) and key nodes; convergence curves."""
    plt = pyplot()
    curves = [r for r in report["runs"] if r["history"]]
    if curves:
        fig, (ax, axc) = plt.subplots(1, 2, figsize=(14, 5.5), width_ratios=(1.35, 1))
    else:  # not an iterative planner: no convergence panel
        fig, ax = plt.subplots(figsize=(8.5, 5.5))
        axc = None
    draw_grid(ax, grid)
    found = [r for r in report["runs"] if r["status"] == "found"]
    best = min(found, key=lambda r: r["length"]) if found else None
    others = [r for r in found if r is not best]
    for i, r in enumerate(others):
        p = np.asarray(r["path"])
        label = plural(len(others), "other run") if i == 0 else None
        ax.plot(p[:, 0], p[:, 1], color="tab:blue", alpha=0.25, lw=1, label=label)
    if best is not None:
        p = np.asarray(best["path"])
        ax.plot(
            p[:, 0],
            p[:, 1],
            color="tab:red",
            lw=2,
            label=f"best: {best['length']:.3f} m, {plural(best['turns'], 'turn')}"
            f" (seed {best['seed']})",
        )
        k = np.asarray(best["key_nodes"])
        if len(k):
            ax.plot(k[:, 0], k[:, 1], "*", color="gold", mec="k", ms=10, label="key nodes")
    ax.plot(*report["start"], "o", color="tab:green", ms=8, label="start")
    ax.plot(*report["goal"], "s", color="tab:purple", ms=8, label="goal")
    cc = report["params"].get("corner_cutting", False)
    name = map_title(grid, report.get("map"))
    ax.set_title(f"{report['planner']} on {name} (corner cutting {'on' if cc else 'off'})")
    ax.legend(fontsize=8, **LEGEND_RIGHT)
    if axc is not None:
        for r in curves:
            h = np.array([np.nan if v is None else v for v in r["history"]], dtype=float)
            axc.plot(np.arange(1, len(h) + 1), h, lw=1, alpha=0.7)
        axc.set_title(
            f"convergence: best grid-path length per iteration ({plural(len(curves), 'run')})"
        )
        axc.set_xlabel("iteration")
        axc.set_ylabel("length / m")
    fig.tight_layout()
    fig.savefig(out, dpi=110, bbox_inches="tight")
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
    fig, axes = plt.subplots(1, 4, figsize=(16, 5.4))
    for ax, label in zip(axes, ("Experiment 1", "Experiment 2", "Experiment 3", "IACO")):
        draw_grid(ax, grid)
        best = _best_run(reports[label])
        title = label
        if best is not None:
            p = np.asarray(best["path"])
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:red", lw=2, label="best path")
            if label == "IACO":
                kn = np.asarray(best["key_nodes"])
                ax.plot(kn[:, 0], kn[:, 1], "*", color="tab:blue", ms=10, label="key nodes")
            title += (
                f":\n{best['length']:.2f} m, {plural(best['turns'], 'turn')} (seed {best['seed']})"
            )
        ax.plot(*start, "o", color="black", ms=7, label="start")
        ax.plot(*goal, "X", color="black", ms=8, label="goal")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, ncols=2, **LEGEND_BELOW)
    fig.suptitle(f"Figure 6 (ours): best path of each gradient step, {map_title(grid)}")
    fig.tight_layout()
    written.append(save_figure(fig, out, "fig6_gradient_paths.png"))

    # Figure 7(a): the best path of every algorithm; 7(b): convergence.
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 6.6))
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
            label=f"{label} ({best['length']:.2f} m, {plural(best['turns'], 'turn')})",
        )
    ax.plot(*start, "o", color="black", ms=7, label="start")
    ax.plot(*goal, "X", color="black", ms=8, label="goal")
    ax.legend(fontsize=7, ncols=2, **LEGEND_BELOW)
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
        fig, axes = plt.subplots(1, len(indices), figsize=(4.6 * len(indices), 5.9))
        for ax, index in zip(axes, indices):
            label = variants[index][0]
            fig_name = next((name for i, name in panels if i == index), "extra")
            runs = [r for r in results if r["task"] == task and r["variant"] == label]
            draw_grid(ax, grid)
            labelled: set[bool] = set()
            for r in runs:
                if r["nominal_heading"]:
                    continue
                p = r["poses"]
                kind = bool(r["reached"])
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    "-",
                    lw=0.7,
                    alpha=0.5,
                    color="tab:green" if kind else "tab:orange",
                    label=None
                    if kind in labelled
                    else ("random heading: reached" if kind else "random heading: not reached"),
                )
                labelled.add(kind)
            nominal = next(r for r in runs if r["nominal_heading"])
            p = nominal["poses"]
            ax.plot(p[:, 0], p[:, 1], "-", lw=2.2, color="tab:red", label="nominal run")
            if nominal["key_nodes"] is not None:
                kn = nominal["key_nodes"]
                ax.plot(
                    kn[:, 0], kn[:, 1], "--*", color="tab:blue", lw=0.8, ms=8, label="key nodes"
                )
            ax.plot(*start, "o", color="black", ms=7, label="start")
            ax.plot(*goal, "X", color="black", ms=8, label="goal")
            ax.legend(fontsize=7, ncols=2, **LEGEND_BELOW)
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
    fig, axes = plt.subplots(1, 4, figsize=(20, 6.6))

    def traj(ax: Any, label: str, colour: str, lw: float = 2.0, show_global: bool = False):
        e = _best_episode(by_label[label])
        if e is None or not e.get("trajectory"):
            return
        p = np.asarray(e["trajectory"])
        state = "" if e["success"] else f", NOT reached ({e['reason']})"
        text = (
            f"{label}: {e['path_length']:.2f} m, {plural(e['turns'], 'turn')}{state}"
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
                ("A*-DWA (ours)", "tab:green"),
                ("IACO-DWA-plus (ours)", "tab:cyan"),
                ("IACO-DWA", "tab:red"),
            ],
            False,
        ),
    )
    for ax, (title, lines, show_global) in zip(axes, panels):
        draw_grid(ax, grid)
        if title.startswith("(a)"):
            runs = [e for e in by_label["DWA"] if e.get("trajectory")]
            for i, e in enumerate(runs):
                p = np.asarray(e["trajectory"])
                label = f"all DWA runs ({len(runs)})" if i == 0 else None
                ax.plot(p[:, 0], p[:, 1], "-", color="tab:orange", lw=0.6, alpha=0.4, label=label)
        for label, colour in lines:
            traj(ax, label, colour, show_global=show_global)
        ax.plot(*start, "o", color="black", ms=7, label="start")
        ax.plot(*goal, "X", color="black", ms=8, label="goal")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7, **LEGEND_BELOW)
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
    fig, axes = plt.subplots(1, len(ids), figsize=(4.2 * len(ids), 9.5))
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
        ax.plot(*start[:2], "o", color="black", ms=6, label="start")
        ax.plot(*goal, "X", color="black", ms=8, label="goal")
        ax.set_title(f"BARN world {i}", fontsize=9)
        ax.legend(fontsize=6, **LEGEND_BELOW)
    fig.tight_layout()
    return save_figure(fig, out, "barn_examples.png")
