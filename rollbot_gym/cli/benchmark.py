"""Score policies on the same seeded episodes of every robot and task: table, CSV, JSON, plots.

    rollbot-gym benchmark --policies controller random ppo sac --seeds 0..9 \\
        --readme baselines/README.md

(``python scripts/benchmark.py`` in a checkout is the same command.)

Each policy (a spec of :mod:`rollbot_gym.training.policies`: ``controller``, ``random``, ``ppo``, ``sac``,
``sb3:path/to/agent.zip`` with optional ``{robot}``/``{task}`` placeholders, ``rllib:checkpoint``)
runs one episode per seed on each robot and task, every episode from ``reset(seed=s)``: all
policies face the same goals and start orientations. SB3 agents see observations normalised by
their saved ``VecNormalize`` statistics and act deterministically. A policy that cannot serve a
robot and task (no agent file for it, an optional module absent) is listed as not scored.
``--agents`` names agent ``.zip`` files and folders of them (each agent found by its sidecar);
by default the folder ``baselines/agents`` of the working directory, where it exists. Agents are
pickles: score only agents you trust (:mod:`rollbot_gym.training.policies`).

Written to ``--out`` (default ``outputs/benchmark``): ``table.md``; ``results.csv`` (mean, std
and max of every metric of :mod:`rollbot_gym.training.metrics` per policy, robot and task);
``episodes.csv`` (one row per episode); ``results.json`` (all of it, with the settings);
``trajectory_<task>.png`` (the centre's path over the reference, first seed, each policy and
robot) and ``energy_per_metre.png`` (where matplotlib is installed: the ``plots`` extra).
``--readme`` writes only when it is given. ``--readme FILE`` rewrites the part of FILE between
``<!-- benchmark:start -->`` and ``<!-- benchmark:end -->`` with the table, and the section
``agents`` with one row per agent scored: its training (from the sidecar) and its scores beside
the controller's, against the learning targets (:data:`LINE_TARGETS`). ``--section NAME`` sends
the table to another section instead (a comparison of controller settings, say). ``--video N`` also
writes ``videos/<policy>_<robot>_<task>[_<setting>]_seed<s>.mp4``, the first N episodes of each
row as they were scored, with the task drawn and the numbers on every frame (:mod:`rollbot_gym.tools.video`;
rendering needs an OpenGL backend, ``MUJOCO_GL=egl`` on a headless machine).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import importlib.util

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.cli.common import agents_folder
from rollbot_gym.training.metrics import Episode, aggregate, episode_metrics, evaluate
from rollbot_gym.training.policies import (
    PolicyUnavailable,
    agent_env,
    load_policy,
    parse_env_kwargs,
    policy_label,
    read_sidecar,
    sidecar_path,
    trained_on,
)
from rollbot_gym.tools.readme import markers, write_section
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.tools.video import episode_frames, write_video

ENV_IDS = {robot: env_id for env_id, robot in rollbot_gym.ENV_IDS.items()}
README_SECTION = "benchmark"
README_START, README_END = markers(README_SECTION)
AGENTS_SECTION = "agents"  # the agents beside the controller on their own envs (written with --readme)
# What a from-scratch agent should reach (the learning issue's targets): on the line task the 1 cm
# success test on at least 90 % of the episodes, RMS tracking of at most 1 cm and energy per metre of
# at most 1.1 x the controller's on the same env and episodes; on the other tasks, 80 % success.
LINE_TARGETS = {"success": 0.9, "tracking_rms": 0.01, "energy_ratio": 1.1}
# Agents on springs stiff enough to carry the spokes' loads have the energy-learning issue's targets
# instead: per base drive, the robot whose controller (bases at home) is the reference (None: the
# agent's own env) and the ratio of its energy per metre to reach; the same success and RMS. The
# analytic schedules of that drive are scored beside them.
CARRYING_STIFFNESS = 50.0  # N/m: the energy study's "stiff enough to share a load" (controllers.py)
SPRING_TARGETS = {"self_locking": ("nominal", 0.25), "direct": (None, 0.7)}
SCHEDULES = {"self_locking": ("controller:improved,support", "controller:improved,support,0.9"),
             "direct": ("controller:improved,share",)}
OTHER_SUCCESS_TARGET = 0.8

# Table columns: header, metric, statistic ("mean±std", "mean" or "max"), factor, decimals.
COLUMNS = (
    ("success", "success", "mean", 1.0, 2),
    ("tracking RMS (mm)", "tracking_rms", "mean±std", 1e3, 2),
    ("tracking max (mm)", "tracking_max", "max", 1e3, 2),
    ("tracking max (% of path)", "tracking_max_path", "max", 100.0, 3),
    ("distance (m)", "distance", "mean", 1.0, 2),
    ("energy/m (J/m)", "energy_per_m", "mean±std", 1.0, 2),
    ("positive work/m (J/m)", "work_positive_per_m", "mean", 1.0, 2),
    ("Joule loss/m (J/m)", "joule_loss_per_m", "mean", 1.0, 2),
    ("peak force (N)", "peak_force", "max", 1.0, 1),
    ("CoT", "cost_of_transport", "mean", 1.0, 3),
    ("return", "return", "mean±std", 1.0, 1),
)


@dataclass
class Result:
    """The episodes of one policy on one robot and task."""

    policy: str  # label
    spec: str
    robot: str
    task: str
    seeds: list[int]
    metrics: list[dict[str, float]]  # per episode
    summary: dict[str, dict[str, float]]  # per metric: mean, std, max
    example: Episode  # the first seed's episode, for the trajectory plot
    env: str = ""  # the env's id and kwargs where they are not the grid's (an agent's own env)


@dataclass
class Skipped:
    """A policy that could not be scored on a robot and task, and why."""

    policy: str
    robot: str
    task: str
    reason: str


# -- arguments ---------------------------------------------------------------------------------------
def parse_seeds(items: list[str]) -> list[int]:
    """Seeds from integers and inclusive ranges: ``["0..4", "10"]`` -> ``[0, 1, 2, 3, 4, 10]``."""
    seeds: list[int] = []
    for item in items:
        first, sep, last = item.partition("..")
        seeds += list(range(int(first), int(last) + 1)) if sep else [int(item)]
    if not seeds:
        raise ValueError("no seeds")
    return seeds


def seed_text(seeds: list[int]) -> str:
    """``[0, 1, 2, 3]`` -> ``"0..3"``; a list that is not such a range as it is."""
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 1:
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(map(str, seeds))


# -- scoring -----------------------------------------------------------------------------------------
def unique_labels(specs: list[str]) -> dict[str, str]:
    """Short table names of the specs; a name that two specs would share is replaced by the specs."""
    short = {spec: policy_label(spec) for spec in specs}
    names = list(short.values())
    return {spec: label if names.count(label) == 1 else spec for spec, label in short.items()}


# Arguments that change what a render looks like, never an episode: left out of the env column.
RENDER_ARGUMENTS = frozenset({"render_mode", "width", "height", "camera_name", "render_reference"})


def score(specs: list[str], robots: list[str], tasks: list[str], seeds: list[int], env_kwargs: dict[str, Any],
          videos: int = 0, video_dir: Path = Path("videos")) -> tuple[list[Result], list[Skipped]]:
    """Every policy on every robot and task, one episode per seed; videos of the first ``videos`` in ``video_dir``."""
    results, skipped = [], []
    labels = unique_labels(specs)
    for robot in robots:
        for task in tasks:
            env = gym.make(ENV_IDS[robot], task=task, **env_kwargs)
            setting = ", ".join(f"{k}={v}" for k, v in sorted(env_kwargs.items()) if k not in RENDER_ARGUMENTS)
            _score_on(env, [(labels[spec], spec) for spec in specs], seeds, setting, results, skipped, videos,
                      video_dir)
            env.close()
    return results, skipped


def _score_on(env: gym.Env, policies: list[tuple[str, str]], seeds: list[int], setting: str, results: list[Result],
              skipped: list[Skipped], videos: int = 0, video_dir: Path = Path("videos")) -> None:
    """Each ``(label, spec)`` on ``env``, one episode per seed, appended to ``results`` or ``skipped``;
    videos of the first ``videos`` episodes in ``video_dir``."""
    robot, task = env.unwrapped.robot, env.unwrapped.task.name
    where = f"{robot}/{task}" + (f" [{setting}]" if setting else "")
    for label, spec in policies:
        try:
            policy = load_policy(spec, env)
        except PolicyUnavailable as exc:
            skipped.append(Skipped(label, robot, task, str(exc)))
            print(f"skipped {label} on {where}: {exc}", file=sys.stderr)
            continue
        start = time.perf_counter()
        episodes = evaluate(env, policy, seeds)
        metrics = [episode_metrics(episode) for episode in episodes]
        results.append(Result(label, spec, robot, task, seeds, metrics, aggregate(metrics), episodes[0], setting))
        print(f"scored {label} on {where}: {len(seeds)} episodes in {time.perf_counter() - start:.1f} s",
              file=sys.stderr)
        if videos:
            for path in record_videos(env, label, spec, seeds[:videos], setting, video_dir):
                print(f"wrote {path}", file=sys.stderr)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", text).strip("_")


def record_videos(env: gym.Env, label: str, spec: str, seeds: list[int], setting: str, folder: Path) -> list[Path]:
    """Videos of ``spec``'s episodes on ``seeds`` as the benchmark scores them: a fresh policy, on
    ``env`` made anew to render, plays the seeds in the same order."""
    core = env.unwrapped
    name = "_".join(_slug(part) for part in (label, core.robot, core.task.name, setting) if part)
    paths = []
    with gym.make(env.spec, render_mode="rgb_array") as render_env:
        policy = load_policy(spec, render_env)
        for seed in seeds:
            paths.append(folder / f"{name}_seed{seed}.mp4")
            frames = episode_frames(render_env, policy, seed, title=label)
            write_video(paths[-1], frames, render_env.metadata["render_fps"])
    return paths


# -- shipped agents ----------------------------------------------------------------------------------
def shipped_agents(folder: Path) -> list[Path]:
    """Every agent with a sidecar under ``folder``, its model files in sorted order."""
    return sorted(p.with_suffix(".zip") for p in folder.rglob("*.yml") if p.with_suffix(".zip").is_file())


def agent_files(items: list[Path] | None) -> list[Path]:
    """The agents ``--agents`` names: each ``.zip``, and every agent of each folder (:func:`shipped_agents`);
    by default those of ``baselines/agents`` in the working directory, where it exists."""
    if items is None:
        folder = agents_folder()
        items = [folder] if folder else []
    files = []
    for item in items:
        if item.is_dir():
            files += shipped_agents(item)
        elif item.suffix == ".zip":
            files.append(item)
        else:
            raise ValueError(f"--agents {item}: neither a folder nor an agent .zip")
    return files



def setting_label(sidecar: dict[str, Any], overrides: dict[str, Any] | None = None) -> str:
    """What an agent's env is beyond its robot and task: the id's version and the other kwargs,
    the sidecar's and the command line's ``overrides`` over them."""
    version = sidecar["env_id"].rpartition("-")[2]
    extra = {k: v for k, v in {**sidecar["env_kwargs"], **(overrides or {})}.items()
             if k != "task" and k not in RENDER_ARGUMENTS}
    return ", ".join([version] + [f"{k}={v}" for k, v in sorted(extra.items())])


def setting_kwargs(label: str) -> str:
    """A :func:`setting_label` without its leading id version: the kwargs alone ("" for a grid row)."""
    return label.partition(", ")[2] if label else ""


def score_agents(agents: list[Path], baselines: list[str], seeds: list[int], env_kwargs: dict[str, Any],
                 videos: int = 0, video_dir: Path = Path("videos")) -> tuple[list[Result], list[Skipped]]:
    """Each agent on the env of its sidecar, with the ``baselines`` policies on the same env and
    episodes (once per distinct env, shared by the agents trained on it); videos as :func:`score`."""
    groups: dict[str, tuple[dict[str, Any], list[Path]]] = {}
    for agent in agents:
        sidecar = read_sidecar(sidecar_path(agent))
        key = json.dumps([sidecar["env_id"], sidecar["env_kwargs"]], sort_keys=True)
        groups.setdefault(key, (sidecar, []))[1].append(agent)
    results, skipped = [], []
    for sidecar, members in groups.values():
        env = agent_env(sidecar, **env_kwargs)
        drive = carrying_drive(env)
        policies = [(policy_label(spec), spec) for spec in (*baselines, *SCHEDULES.get(drive, ()))]
        policies += [(agent.stem, f"sb3:{agent}") for agent in members]
        _score_on(env, policies, seeds, setting_label(sidecar, env_kwargs), results, skipped, videos, video_dir)
        env.close()
    return results, skipped


# -- table -------------------------------------------------------------------------------------------
def _cell(summary: dict[str, dict[str, float]], metric: str, statistic: str, factor: float, decimals: int) -> str:
    values = summary[metric]
    if statistic == "mean±std":
        mean, std = values["mean"] * factor, values["std"] * factor
        return "n/a" if math.isnan(mean) else f"{mean:.{decimals}f} ± {std:.{decimals}f}"
    value = values[statistic] * factor
    return "n/a" if math.isnan(value) else f"{value:.{decimals}f}"


def markdown_table(results: list[Result]) -> str:
    """One row per policy, robot and task."""
    headers = ["policy", "robot", "task", "env"] + [column[0] for column in COLUMNS]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in results:
        cells = [r.policy, r.robot, r.task, r.env or "default"] + [_cell(r.summary, *column[1:]) for column in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def skipped_lines(skipped: list[Skipped]) -> list[str]:
    """One line per policy that was not scored somewhere, with where and the first reason."""
    by_policy: dict[str, list[Skipped]] = {}
    for s in skipped:
        by_policy.setdefault(s.policy, []).append(s)
    lines = []
    for policy, items in by_policy.items():
        reasons = {s.reason for s in items}
        why = items[0].reason if len(reasons) == 1 else f"{items[0].reason} (and the like for the others)"
        lines.append(f"- `{policy}` on {', '.join(f'{s.robot}/{s.task}' for s in items)}: {why}")
    return lines


def report(results: list[Result], skipped: list[Skipped], command: str, seeds: list[int], energy_model: str) -> str:
    """The Markdown section: how it was made, the table, what was not scored."""
    lines = [
        f"Made by `{command}`: {len(seeds)} episodes per row (seeds {seed_text(seeds)}), the same for every "
        f"policy; energy model `{energy_model}`. Mean over episodes (± standard deviation); the tracking max "
        "and peak force columns are the largest over all episodes.",
        "",
        markdown_table(results) if results else "(no policy could be scored)",
    ]
    if skipped:
        lines += ["", "Not scored:", *skipped_lines(skipped)]
    return "\n".join(lines) + "\n"


def carrying_drive(env: gym.Env) -> str | None:
    """The spring-base drive of a VSS robot whose springs can carry its loads (a key of
    :data:`SPRING_TARGETS`), or None for the other robots."""
    core = env.unwrapped
    if core.params.moving_spring_bases and core.params.spring_stiffness >= CARRYING_STIFFNESS:
        return core.base_drive
    return None


def targets_met(task: str, agent: dict[str, dict[str, float]], controller: dict[str, dict[str, float]],
                energy_ratio: float = LINE_TARGETS["energy_ratio"]) -> str:
    """Which of the targets (:data:`LINE_TARGETS`, :data:`OTHER_SUCCESS_TARGET`) an agent's summary
    meets; ``energy_ratio`` of the reference controller's energy per metre (:data:`SPRING_TARGETS`)."""
    success = agent["success"]["mean"]
    if task != "line":
        return f"{'met' if success >= OTHER_SUCCESS_TARGET else 'missed'} (success >= {OTHER_SUCCESS_TARGET:.0%})"
    met = [success >= LINE_TARGETS["success"], agent["tracking_rms"]["mean"] <= LINE_TARGETS["tracking_rms"],
           agent["energy_per_m"]["mean"] <= energy_ratio * controller["energy_per_m"]["mean"]]
    if all(met):
        return "all met"
    if not any(met):
        return "all missed"
    names = ("success", "RMS", "energy")
    return "missed: " + ", ".join(name for name, ok in zip(names, met) if not ok)


def agents_table(results: list[Result], agents: list[Path], controller: str = "controller") -> str:
    """One row per shipped agent: its sidecar's training (steps, wall time, from scratch or not) and
    its scores beside the controller's on the same env and episodes (:func:`score_agents`)."""
    lines = ["| agent | from scratch | steps | wall time | success | RMS tracking | energy/m (reference) | targets |",
             "|---|---|---|---|---|---|---|---|"]
    for agent in agents:
        sidecar = read_sidecar(sidecar_path(agent))
        mine = [r for r in results if r.spec == f"sb3:{agent}"]
        if not mine:
            continue
        r = mine[0]
        with agent_env(sidecar) as env:
            drive = carrying_drive(env)
        robot, ratio = SPRING_TARGETS.get(drive, (None, LINE_TARGETS["energy_ratio"]))
        # Another robot's controller is matched on the env's kwargs alone: a reward version does not
        # change what the controller spends, and that robot has no id of the agent's version.
        setting = setting_kwargs if robot else str
        base = next((c for c in results if c.policy == controller and (c.robot, c.task) == (robot or r.robot, r.task)
                     and setting(c.env) == setting(r.env)), None)
        energy = f"{r.summary['energy_per_m']['mean']:.2f} J/m"
        if base:
            whose = f"{robot} robot's controller" if robot else "controller"
            energy += f" ({base.summary['energy_per_m']['mean']:.2f}, {whose}; target {ratio:g} x)"
        scratch = bool(sidecar["from_scratch"])
        targets = targets_met(r.task, r.summary, base.summary, ratio) if scratch and base else "n/a"
        lines.append(f"| `{agent.stem}` | {'yes' if scratch else 'no'} | {sidecar['timesteps'] / 1e6:.1f} M | "
                     f"{sidecar['wall_time_s'] / 60:.0f} min | {r.summary['success']['mean']:.0%} | "
                     f"{r.summary['tracking_rms']['mean'] * 1e3:.2f} mm | {energy} | {targets} |")
    return "\n".join(lines) + "\n"


# -- files -------------------------------------------------------------------------------------------
def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def write_csv(results: list[Result], out: Path) -> tuple[Path, Path]:
    """``results.csv`` (statistics per row of the table) and ``episodes.csv`` (one row per episode)."""
    metrics = list(results[0].summary) if results else []
    summary_path, episodes_path = out / "results.csv", out / "episodes.csv"
    with open(summary_path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["policy", "spec", "robot", "task", "env", "episodes"] + [f"{m}_{s}" for m in metrics
                                                                                  for s in ("mean", "std", "max")])
        for r in results:
            writer.writerow([r.policy, r.spec, r.robot, r.task, r.env, len(r.seeds)]
                            + [r.summary[m][s] for m in metrics for s in ("mean", "std", "max")])
    with open(episodes_path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["policy", "robot", "task", "env", "seed"] + metrics)
        for r in results:
            for seed, values in zip(r.seeds, r.metrics, strict=True):
                writer.writerow([r.policy, r.robot, r.task, r.env, seed] + [values[m] for m in metrics])
    return summary_path, episodes_path


def write_json(results: list[Result], skipped: list[Skipped], settings: dict[str, Any], out: Path) -> Path:
    """``results.json``: settings, every row's statistics and episodes, what was not scored (NaN -> null)."""
    rows = [{"policy": r.policy, "spec": r.spec, "robot": r.robot, "task": r.task, "env": r.env, "seeds": r.seeds,
             "summary": {m: {s: _finite(v) for s, v in stats.items()} for m, stats in r.summary.items()},
             "episodes": [{m: _finite(v) for m, v in values.items()} for values in r.metrics]} for r in results]
    document = {"settings": settings, "results": rows, "skipped": [vars(s) for s in skipped]}
    path = out / "results.json"
    path.write_text(json.dumps(document, indent=2, allow_nan=False))
    return path


# -- plots -------------------------------------------------------------------------------------------
def _pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend: files only, no display needed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _colours(results: list[Result]) -> dict[str, Any]:
    plt = _pyplot()
    policies = list(dict.fromkeys(r.policy for r in results))
    return {policy: plt.get_cmap("tab10")(i % 10) for i, policy in enumerate(policies)}


def plot_trajectories(results: list[Result], robots: list[str], tasks: list[str], out: Path) -> list[Path]:
    """Per task, one panel per robot: each policy's centre path over the reference (first seed)."""
    plt, colours, paths = _pyplot(), _colours(results), []
    for task in tasks:
        rows = [r for r in results if r.task == task]
        if not rows:
            continue
        fig, axes = plt.subplots(1, len(robots), figsize=(4.5 * len(robots), 4.5), squeeze=False)
        for ax, robot in zip(axes[0], robots, strict=True):
            here = [r for r in rows if r.robot == robot]
            if here:
                reference = here[0].example.reference_path
                ax.plot(reference[:, 0], reference[:, 1], "k--", lw=1.0, label="reference", zorder=3)
                ax.plot(*reference[-1], "k*", ms=9, zorder=3)  # the goal task's reference is this point alone
            for r in here:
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


def plot_energy(results: list[Result], robots: list[str], tasks: list[str], energy_model: str, out: Path) -> Path:
    """Bars of energy per metre (mean ± std) per policy and robot, one panel per task."""
    plt, colours = _pyplot(), _colours(results)
    policies = list(colours)
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.8), squeeze=False)
    width = 0.8 / max(len(policies), 1)
    for ax, task in zip(axes[0], tasks, strict=True):
        for i, policy in enumerate(policies):
            stats = [next((r.summary["energy_per_m"] for r in results
                           if (r.policy, r.robot, r.task) == (policy, robot, task)), None) for robot in robots]
            mean = [s["mean"] if s else np.nan for s in stats]
            std = [s["std"] if s else np.nan for s in stats]
            ax.bar(np.arange(len(robots)) + (i - (len(policies) - 1) / 2) * width, mean, width, yerr=std,
                   color=colours[policy], label=policy, capsize=2)
        ax.set_xticks(np.arange(len(robots)), robots)
        heights = [r.summary["energy_per_m"]["mean"] for r in results if r.task == task]
        if heights and min(heights) > 0:  # NaN fails the test too: then the scale stays linear
            ax.set_yscale("log")  # policies differ by orders of magnitude
        ax.set(title=task, ylabel=f"energy per metre, {energy_model} (J/m)")
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    path = out / "energy_per_metre.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- command line ------------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym benchmark", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", nargs="*", default=["controller", "random"],
                   help="policy specs scored on every robot and task of the default envs (default: %(default)s)")
    p.add_argument("--agents", nargs="*", type=Path,
                   help="agent .zip files with sidecars and folders of them, each agent scored on its own env "
                        "(default: every agent under baselines/agents of the working directory, where it exists; "
                        "give the flag alone for none)")
    p.add_argument("--baselines", nargs="*", default=["controller"],
                   help="policies scored beside the agents on each agent's env (default: %(default)s)")
    p.add_argument("--robots", nargs="+", default=list(ENV_IDS), choices=list(ENV_IDS))
    p.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    p.add_argument("--seeds", nargs="+", default=["0..9"], help="integers and inclusive ranges A..B (default 0..9)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="environment arguments for every env, e.g. energy_model=positive_work")
    p.add_argument("--out", default="outputs/benchmark", help="output folder (default %(default)s)")
    p.add_argument("--readme", type=Path, help="Markdown file whose benchmark section to rewrite")
    p.add_argument("--section", default=README_SECTION,
                   help=f"the --readme section the table goes to (default %(default)s; the agents table goes to "
                        f"{AGENTS_SECTION!r} only with the default)")
    p.add_argument("--video", type=int, default=0, metavar="N",
                   help="also record the first N episodes of each row to OUT/videos (default %(default)s)")
    p.add_argument("--torch-threads", type=int, default=1,
                   help="torch threads for SB3 agents (default %(default)s: one observation at a time gains "
                        "nothing from more, and on a busy machine extra threads cost ~10x)")
    return p


def limit_torch_threads(n: int) -> None:
    """``torch.set_num_threads(n)`` where torch is installed (it is needed for SB3 agents only)."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(n)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    seeds, env_kwargs = parse_seeds(args.seeds), parse_env_kwargs(args.env_kwargs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    limit_torch_threads(args.torch_threads)
    results, skipped = score(args.policies, args.robots, args.tasks, seeds, env_kwargs, args.video, out / "videos")
    wanted = {(robot, task) for robot in args.robots for task in args.tasks}
    agents = [a for a in agent_files(args.agents)
              if trained_on(read_sidecar(sidecar_path(a))) in wanted]
    more, more_skipped = score_agents(agents, args.baselines, seeds, env_kwargs, args.video, out / "videos")
    results, skipped = results + more, skipped + more_skipped
    energy_model = results[0].example.energy_model if results else str(env_kwargs.get("energy_model", "default"))
    command = shlex.join(["python", "scripts/benchmark.py", *argv])
    section = report(results, skipped, command, seeds, energy_model)
    (out / "table.md").write_text(section)
    write_csv(results, out)
    settings = {"command": command, "policies": args.policies, "robots": args.robots, "tasks": args.tasks,
                "seeds": seeds, "env_kwargs": env_kwargs, "energy_model": energy_model}
    write_json(results, skipped, settings, out)
    if results and importlib.util.find_spec("matplotlib") is None:
        print("no figures: matplotlib is not installed (pip install 'rollbot-gym[plots]')", file=sys.stderr)
    elif results:
        plot_trajectories(results, args.robots, args.tasks, out)
        plot_energy(results, args.robots, args.tasks, energy_model, out)
    if args.readme:
        write_section(args.readme, args.section, section)
        if agents and args.section == README_SECTION:
            write_section(args.readme, AGENTS_SECTION, agents_table(results, agents))
    print(section)
    return 0


if __name__ == "__main__":
    sys.exit(main())
