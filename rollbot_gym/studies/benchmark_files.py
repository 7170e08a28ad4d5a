"""A benchmark run's files: ``table.md`` and ``agents.md`` (:mod:`rollbot_gym.studies.benchmark_pages`),
``results.csv``, ``episodes.csv`` and ``results.json`` (every number of every row), and the figures
(trajectories, energy bars, Pareto fronts; the ``plots`` extra), all by :func:`write_outputs`."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rollbot_gym.studies.benchmark import Results, Row, slug
from rollbot_gym.studies.benchmark_pages import agents_table, report


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _metric_names(rows: Sequence[Row]) -> list[str]:
    return list(dict.fromkeys(m for r in rows for m in r.summary))


def write_csv(results: Sequence[Row], out: str | Path) -> tuple[Path, Path]:
    """``results.csv`` (statistics per row of the table, the ratios) and ``episodes.csv`` (one row per episode)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = _metric_names(results)
    nan = {"mean": math.nan, "std": math.nan, "max": math.nan}
    summary_path, episodes_path = out / "results.csv", out / "episodes.csv"
    with open(summary_path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(
            [
                "policy",
                "spec",
                "robot",
                "task",
                "env",
                "env_id",
                "env_kwargs",
                "episodes",
                "energy_vs_best_schedule",
                "best_schedule",
            ]
            + [f"{m}_{s}" for m in metrics for s in ("mean", "std", "max")]
        )
        for r in results:
            writer.writerow(
                [
                    r.policy,
                    r.spec,
                    r.robot,
                    r.task,
                    r.env,
                    r.env_id,
                    json.dumps(r.env_kwargs, default=str),
                    len(r.seeds),
                    r.energy_vs_best,
                    r.best_schedule or "",
                ]
                + [r.summary.get(m, nan)[s] for m in metrics for s in ("mean", "std", "max")]
            )
    with open(episodes_path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["policy", "robot", "task", "env", "seed"] + metrics)
        for r in results:
            for seed, values in zip(r.seeds, r.metrics, strict=True):
                writer.writerow([r.policy, r.robot, r.task, r.env, seed] + [values.get(m, math.nan) for m in metrics])
    return summary_path, episodes_path


def row_document(row: Row) -> dict[str, Any]:
    """A row as JSON-ready data (NaN -> None)."""
    floor = row.summary.get("tracking_max_floor", {})
    return {
        "policy": row.policy,
        "spec": row.spec,
        "robot": row.robot,
        "task": row.task,
        "env": row.env,
        "env_id": row.env_id,
        "env_kwargs": row.env_kwargs,
        "seeds": row.seeds,
        "agent": row.agent,
        "schedule": row.schedule,
        "controller": row.controller,
        "randomised_pass": row.randomised_pass,
        "energy_per_m_vs_best_schedule": {"ratio": _finite(row.energy_vs_best), "schedule": row.best_schedule},
        "tracking_max_vs_floor": {
            "mean": _finite(floor.get("mean", math.nan)),
            "max": _finite(floor.get("max", math.nan)),
        },
        "summary": {m: {s: _finite(v) for s, v in stats.items()} for m, stats in row.summary.items()},
        "episodes": [{m: _finite(v) for m, v in values.items()} for values in row.metrics],
    }


def write_json(results: Results, out: str | Path, settings: dict[str, Any] | None = None) -> Path:
    """``results.json``: the settings, every row (:func:`row_document`), what was not scored."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    document = {
        "settings": {**results.settings, **(settings or {})},
        "results": [row_document(r) for r in results],
        "skipped": [vars(s) for s in results.skipped],
        "unscored": [{"agent": u.agent, "reason": u.reason} for u in results.unscored],
    }
    path = out / "results.json"
    path.write_text(json.dumps(document, indent=2, allow_nan=False, default=str))
    return path


# -- figures -----------------------------------------------------------------------------------------------
def _colours(names: Iterable[str]) -> dict[str, Any]:
    from rollbot_gym.tools.plots import pyplot

    names = list(dict.fromkeys(names))
    size = 10 if len(names) <= 10 else 20
    cmap = pyplot().get_cmap(f"tab{size}")
    return {name: cmap(i % size) for i, name in enumerate(names)}


def _robots_tasks(rows: Sequence[Row]) -> tuple[list[str], list[str]]:
    return list(dict.fromkeys(r.robot for r in rows)), list(dict.fromkeys(r.task for r in rows))


def plot_trajectories(results: Sequence[Row], out: str | Path) -> list[Path]:
    """Per task, one panel per robot: each policy's centre path over the reference (first seed)."""
    from rollbot_gym.tools.plots import pyplot

    plt, colours, paths, out = pyplot(), _colours(r.policy for r in results), [], Path(out)
    robots, tasks = _robots_tasks(results)
    for task in tasks:
        rows = [r for r in results if r.task == task and r.example is not None]
        if not rows:
            continue
        fig, axes = plt.subplots(1, len(robots), figsize=(4.5 * len(robots), 4.5), squeeze=False)
        for ax, robot in zip(axes[0], robots, strict=True):
            here = [r for r in rows if r.robot == robot]
            if here:
                assert here[0].example is not None  # (rows are those with an example)
                reference = here[0].example.reference_path
                ax.plot(reference[:, 0], reference[:, 1], "k--", lw=1.0, label="reference", zorder=3)
                ax.plot(*reference[-1], "k*", ms=9, zorder=3)  # the goal task's reference is this point alone
            for r in here:
                assert r.example is not None
                path = r.example.path
                ax.plot(path[:, 0], path[:, 1], color=colours[r.policy], lw=1.2, label=r.policy)
                ax.plot(*path[0], "o", color=colours[r.policy], ms=4)
            ax.set(title=f"{robot} / {task} (seed {rows[0].seeds[0]})", xlabel="x (m)", ylabel="y (m)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(out / f"trajectory_{task}.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def plot_energy(results: Sequence[Row], out: str | Path, energy_model: str = "") -> Path:
    """Bars of energy per metre (mean ± std) per policy and robot, one panel per task."""
    from rollbot_gym.tools.plots import pyplot

    plt, colours = pyplot(), _colours(r.policy for r in results)
    robots, tasks = _robots_tasks(results)
    policies = list(colours)
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.8), squeeze=False)
    width = 0.8 / max(len(policies), 1)
    for ax, task in zip(axes[0], tasks, strict=True):
        for i, policy in enumerate(policies):
            stats = [
                next(
                    (
                        r.summary["energy_per_m"]
                        for r in results
                        if (r.policy, r.robot, r.task) == (policy, robot, task)
                    ),
                    None,
                )
                for robot in robots
            ]
            mean = [s["mean"] if s else np.nan for s in stats]
            std = [s["std"] if s else np.nan for s in stats]
            ax.bar(
                np.arange(len(robots)) + (i - (len(policies) - 1) / 2) * width,
                mean,
                width,
                yerr=std,
                color=colours[policy],
                label=policy,
                capsize=2,
            )
        ax.set_xticks(np.arange(len(robots)), robots)
        heights = [r.mean("energy_per_m") for r in results if r.task == task]
        if heights and min(heights) > 0:  # NaN fails the test too: then the scale stays linear
            ax.set_yscale("log")  # policies differ by orders of magnitude
        ax.set(title=task, ylabel=f"energy per metre{', ' + energy_model if energy_model else ''} (J/m)")
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    path = Path(out) / "energy_per_metre.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_pareto(results: Sequence[Row], out: str | Path) -> list[Path]:
    """``pareto_<robot>.png`` per robot: energy per metre against RMS tracking (means over the
    episodes), one panel per task, every row a point coloured by its env and named; the analytic
    schedules are squares, agents circles, the other policies triangles; both axes logarithmic."""
    from rollbot_gym.tools.plots import pyplot

    plt, out, paths = pyplot(), Path(out), []
    robots, _ = _robots_tasks(results)
    for robot in robots:
        rows = [r for r in results if r.robot == robot]
        tasks = list(dict.fromkeys(r.task for r in rows))
        colours = _colours(r.env for r in rows)
        fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 4.8), squeeze=False)
        for ax, task in zip(axes[0], tasks, strict=True):
            here = [r for r in rows if r.task == task]
            for r in here:
                x, y = r.mean("tracking_rms") * 1e3, r.mean("energy_per_m")
                if not (math.isfinite(x) and math.isfinite(y)):
                    continue
                marker, size = ("s", 70) if r.schedule else ("o", 45) if r.agent else ("^", 45)
                ax.scatter(
                    x, y, marker=marker, s=size, color=colours[r.env], edgecolor="k" if r.schedule else "none", zorder=3
                )
                ax.annotate(
                    r.schedule.schedule_name if r.schedule else r.policy,
                    (x, y),
                    textcoords="offset points",
                    xytext=(4, 3),
                    fontsize=6,
                )
            values = [(r.mean("tracking_rms"), r.mean("energy_per_m")) for r in here]
            if values and all(v > 0 for pair in values for v in pair if math.isfinite(v)):
                ax.set_xscale("log")
                ax.set_yscale("log")
            ax.set(title=f"{robot} / {task}", xlabel="tracking RMS (mm)", ylabel="energy per metre (J/m)")
            ax.grid(alpha=0.3, which="both")
        handles = [plt.Line2D([], [], ls="", marker="o", color=colour, label=env) for env, colour in colours.items()]
        handles += [
            plt.Line2D([], [], ls="", marker=m, color="grey", markeredgecolor="k" if m == "s" else "none", label=name)
            for m, name in (("s", "analytic schedule"), ("o", "agent"), ("^", "other"))
        ]
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=7)
        fig.tight_layout(rect=(0, 0.06 + 0.03 * (len(handles) // 4), 1, 1))
        paths.append(out / f"pareto_{slug(robot)}.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def write_outputs(results: Results, out: str | Path, command: str = "", figures: bool = True) -> list[Path]:
    """Every file of a run into ``out``: ``table.md`` (:func:`report`), ``agents.md`` (where agents
    were scored), ``results.csv``, ``episodes.csv``, ``results.json`` and, with ``figures`` (and
    matplotlib), the trajectories, energy bars and Pareto figures. Returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "table.md"]
    paths[0].write_text(report(results, command))
    if any(r.agent for r in results) or results.unscored:
        paths.append(out / "agents.md")
        paths[-1].write_text(agents_table(results))
    paths += write_csv(results, out)
    paths.append(write_json(results, out, {"command": command} if command else None))
    if figures and results:
        paths += plot_trajectories(results, out)
        paths.append(plot_energy(results, out, results.settings.get("energy_model", "")))
        paths += plot_pareto(results, out)
    return paths
