"""The benchmark as a library: policies and agents scored on the same seeded episodes, as rows of data.

    >>> from rollbot_gym.studies.benchmark import benchmark, markdown_table
    >>> rows = benchmark(policies=["controller"], env_ids=["rollbot_gym/RollbotNominal-v1"], tasks=["line"],
    ...                  seeds=[0, 1])
    >>> [(row.policy, row.env, row.summary["success"]["mean"]) for row in rows]
    [('controller', 'RollbotNominal-v1', 1.0)]
    >>> print(markdown_table(rows))  # doctest: +SKIP

:func:`benchmark` runs one episode per seed of every policy (a spec of
:mod:`rollbot_gym.training.policies`: ``controller``, ``controller:improved,support``, ``random``,
``sb3:PATH.zip``) on every env and task it is given, each episode from ``reset(seed=s)``, so every
policy faces the same goals, start orientations and, under ``randomize=True``, the same drawn
robots. Agents (``agents=``, model files with sidecars) each run on the env of their sidecar,
beside the ``baselines`` policies. Beside them all, on every env, it scores the controller's
analytic spring-base schedules (:data:`SCHEDULES`, those the robot has): the denominator of each
row's energy ratio. It returns :class:`Results`, a list of :class:`Row` (per-episode metrics of
:mod:`rollbot_gym.training.metrics`, their mean, std and max), with what was not scored: policies
that cannot serve an env (``Results.skipped``) and agent files that cannot be used at all
(``Results.unscored``, one line each, from :class:`~rollbot_gym.training.policies.AgentFileError`).

Every row also holds two distances from an optimum:

- ``energy_vs_best``: its energy per metre over that of the best analytic schedule on the same env
  and episodes (the schedule of least energy per metre among those that reach the task's success
  target there; ``best_schedule`` names it). A ratio of the means over the episodes.
- the metric ``tracking_max_floor`` of each line episode: its maximum tracking error over that
  episode's tracking floor (:func:`rollbot_gym.control.tracking_floor.tracking_floor`, the least any
  controller can reach from its first state; ``tracking_floor`` is the floor itself, in m). Other
  tasks have no floor: NaN.

The rest turns rows into files, each a function of the rows alone: :func:`markdown_table`,
:func:`report` (the benchmark section of ``docs/results/benchmark.md``), :func:`agents_table`,
:func:`headline_table` (the README's headline numbers), :func:`write_csv`, :func:`write_json`,
:func:`plot_trajectories`, :func:`plot_energy`, :func:`plot_pareto` (energy per metre against RMS
tracking, per robot, the schedules marked), or all of them by :func:`write_outputs`. Agents are
pickles: score only agents you trust.
"""

from __future__ import annotations

import csv
import json
import math
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.control.controllers import default_spring_bases
from rollbot_gym.control.tracking_floor import tracking_floor
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.tools.tables import seed_text
from rollbot_gym.training.metrics import Episode, aggregate, episode_metrics, evaluate
from rollbot_gym.training.policies import (
    AgentFileError,
    PolicyUnavailable,
    check_agent,
    controller_settings,
    find_agents,
    load_policy,
    policy_label,
    trained_on,
)

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

ENV_IDS = dict(rollbot_gym.ROBOT_IDS)  # robot -> the latest ID of it: the grid of --robots
# What a from-scratch agent should reach (the learning issue's targets): on the line task the 1 cm
# success test on at least 90 % of the episodes, RMS tracking of at most 1 cm and energy per metre of
# at most 1.1 x the controller's on the same env and episodes; on the other tasks, 80 % success.
LINE_TARGETS = {"success": 0.9, "tracking_rms": 0.01, "energy_ratio": 1.1}
OTHER_SUCCESS_TARGET = 0.8
# Agents on springs stiff enough to carry the spokes' loads have the energy-learning issue's targets
# instead: per base drive, the robot whose controller is the reference (None: the agent's own env)
# and the ratio of its energy per metre to reach; the same success and RMS.
SPRING_TARGETS = {"self_locking": ("nominal", 0.25), "direct": (None, 0.7)}
# The controller's analytic spring-base schedules, scored on every env whose robot has them: the
# denominator of each row's energy ratio is the best of them that succeeds there. A policy asked
# for that builds the same controller (``controller`` is ``controller:improved,home`` today)
# stands for the schedule, which is then not scored twice.
# The controller's spring-base schedules, each with the default tuning (which holds on the
# randomised robot); the plain "controller" is one of them, the one that suits its robot.
SCHEDULES = (
    "controller:adaptive,home",
    "controller:adaptive,share",
    "controller:adaptive,support",
    "controller:adaptive,support,0.9",
)
# The learning targets' reference (SPRING_TARGETS): the controller with its bases at home, which is the
# default controller of every robot but the VSS ones with load-carrying springs.
HOME_SCHEDULE = SCHEDULES[0]
# Arguments that change what a render looks like, never an episode: left out of the env column.
RENDER_ARGUMENTS = frozenset({"render_mode", "width", "height", "camera_name", "render_reference"})
ENERGY_HEADER = "energy/m ÷ best schedule's energy/m"
FLOOR_HEADER = "tracking max ÷ tracking floor (mean / max)"
RANDOMISED_HEADER = "randomize=True: success / RMS / max % of path / J/m"

Progress = Callable[[str], None]


# -- rows ------------------------------------------------------------------------------------------------
@dataclass
class Row:
    """The episodes of one policy on one env and task."""

    policy: str  # the table's name of it
    spec: str
    robot: str
    task: str
    env_id: str  # the registered ID
    env_kwargs: dict[str, Any]  # everything gym.make was given besides the ID, the task included
    seeds: list[int]
    metrics: list[dict[str, float]]  # per episode
    summary: dict[str, dict[str, float]]  # per metric: mean, std, max over the episodes
    agent: str | None = None  # the model file, where the row is an agent's
    schedule: str | None = None  # the analytic schedule (a spec of SCHEDULES) the row's policy is
    controller: dict[str, Any] | None = None  # tuning and spring bases, where the policy names them
    randomised_pass: bool = False  # scored for the agents table's randomize=True column
    energy_vs_best: float = math.nan  # energy per metre over the best schedule's on this env
    best_schedule: str | None = None  # that schedule
    example: Episode | None = field(default=None, repr=False, compare=False)  # the first seed's
    sidecar: dict[str, Any] | None = field(default=None, repr=False, compare=False)  # the agent's

    @property
    def env(self) -> str:
        """The env column: the registered ID and the kwargs that differ from its registered ones."""
        return env_label(self.env_id, self.env_kwargs)

    def mean(self, metric: str) -> float:
        return self.summary[metric]["mean"]


@dataclass
class Skipped:
    """A policy that could not be scored on an env and task, and why."""

    policy: str
    robot: str
    task: str
    env: str
    reason: str


@dataclass
class Unscored:
    """An agent file that cannot be used: its path and what is wrong (one line)."""

    agent: str
    reason: str

    @property
    def message(self) -> str:
        return f"{self.agent}: {self.reason}"


class Results(list):
    """The rows of a benchmark run, a list of :class:`Row`; ``skipped`` lists the policies that could
    not serve an env, ``unscored`` the agent files that could not be used, ``settings`` the run's."""

    def __init__(
        self,
        rows: Iterable[Row] = (),
        skipped: Iterable[Skipped] = (),
        unscored: Iterable[Unscored] = (),
        settings: dict[str, Any] | None = None,
    ):
        super().__init__(rows)
        self.skipped, self.unscored, self.settings = list(skipped), list(unscored), dict(settings or {})


def env_label(env_id: str, env_kwargs: dict[str, Any]) -> str:
    """``RollbotVSSLocking-v2, frame_skip=4``: the ID without its namespace, then the kwargs that
    differ from the ID's registered ones (the task and render arguments left out)."""
    return ", ".join(
        [env_id.rpartition("/")[2]] + [f"{k}={v}" for k, v in sorted(_extra_kwargs(env_id, env_kwargs).items())]
    )


def _extra_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    registered = gym.spec(env_id).kwargs
    return {
        k: v
        for k, v in env_kwargs.items()
        if k != "task" and k not in RENDER_ARGUMENTS and not (k in registered and registered[k] == v)
    }


# Options that change only what a policy observes: a reference on another robot need not share them.
OBSERVATION_OPTIONS = ("observe_setpoints",)


def _physics_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in _extra_kwargs(env_id, env_kwargs).items() if k not in OBSERVATION_OPTIONS}


def _env_key(env_id: str, env_kwargs: dict[str, Any]) -> str:
    kwargs = {k: v for k, v in env_kwargs.items() if k not in RENDER_ARGUMENTS}
    return json.dumps([env_id, kwargs], sort_keys=True, default=str)


def success_target(task: str) -> float:
    """The share of episodes a policy must pass the task's own test on: 90 % on the line, else 80 %."""
    return LINE_TARGETS["success"] if task == "line" else OTHER_SUCCESS_TARGET


def schedule_name(spec: str) -> str:
    """``controller:improved,support,0.9`` -> ``support 0.9``: a schedule's name in a cell."""
    return " ".join(spec.partition(":")[2].split(",")[1:]) or spec


def unique_labels(specs: Sequence[str]) -> dict[str, str]:
    """Short table names of the specs; a name that two specs would share is replaced by the specs."""
    short = {spec: policy_label(spec) for spec in specs}
    names = list(short.values())
    return {spec: label if names.count(label) == 1 else spec for spec, label in short.items()}


def carrying_drive(env: gym.Env) -> str | None:
    """The spring-base drive of a VSS robot whose springs can carry its loads (a key of
    :data:`SPRING_TARGETS`), or None for the other robots."""
    return cast("RollbotEnv", env.unwrapped).base_drive if default_spring_bases(env) != "home" else None


# -- agents ------------------------------------------------------------------------------------------------
def agent_files(items: Iterable[str | Path]) -> list[Path]:
    """The agents ``items`` name: each ``.zip``, and every agent with a sidecar under each folder
    (:func:`rollbot_gym.training.policies.find_agents`). Anything else raises ``ValueError``."""
    files = []
    for item in map(Path, items):
        if item.is_dir():
            files += find_agents(item)
        elif item.suffix == ".zip":
            files.append(item)
        else:
            raise ValueError(f"{item}: neither a folder nor an agent .zip")
    return files


shipped_agents = find_agents  # the name of 0.2


# -- scoring -----------------------------------------------------------------------------------------------
@dataclass
class _Setting:
    """One env the run scores policies on: its ID, kwargs and ``(label, spec, agent)`` entries."""

    env_id: str
    env_kwargs: dict[str, Any]
    policies: list[tuple[str, str, str | None]]
    randomised_pass: bool = False
    sidecars: dict[str, dict[str, Any]] = field(default_factory=dict)


def benchmark(
    policies: Sequence[str] = ("controller", "random"),
    *,
    robots: Sequence[str] | None = None,
    env_ids: Sequence[str] | None = None,
    tasks: Sequence[str] = tuple(TASKS),
    seeds: Iterable[int] = range(10),
    env_kwargs: dict[str, Any] | None = None,
    agents: Iterable[str | Path] = (),
    agent_robots: Sequence[str] | None = None,
    agent_tasks: Sequence[str] | None = None,
    baselines: Sequence[str] = ("controller",),
    schedules: bool = True,
    randomised: bool = False,
    videos: int = 0,
    video_dir: str | Path = "videos",
    progress: Progress | None = None,
) -> Results:
    """Score ``policies`` on every env of ``env_ids`` (default: the latest ID of each of ``robots``,
    default every robot) and task of ``tasks``, and each agent of ``agents`` on its own env beside
    ``baselines``, one episode per seed; ``env_kwargs`` go to every env.

    ``agent_robots`` and ``agent_tasks`` keep only the agents trained on those (default: all).
    ``schedules`` also scores the analytic schedules (:data:`SCHEDULES`) on every env that is scored
    (no ``policies``: no grid), the denominator of ``Row.energy_vs_best``. ``randomised`` scores
    every agent (and its references) once more with ``randomize=True``, for the agents table's
    randomised column (rows with ``randomised_pass``). ``videos`` records the first that many
    episodes of each row into ``video_dir`` (:mod:`rollbot_gym.tools.video`). ``progress`` receives
    a line per row scored.
    """
    seeds, env_kwargs, say = [int(seed) for seed in seeds], dict(env_kwargs or {}), progress or (lambda line: None)
    if not seeds:
        raise ValueError("no seeds")
    extra = [spec for spec in SCHEDULES if schedules]
    settings: list[_Setting] = []
    ids = list(env_ids) if env_ids is not None else [ENV_IDS[robot] for robot in (robots or ENV_IDS)]
    labels = unique_labels(list(policies))
    for env_id in ids if policies else []:  # no policies: no grid (and no schedules on it)
        for task in tasks:
            settings.append(
                _Setting(env_id, {"task": task, **env_kwargs}, [(labels[spec], spec, None) for spec in policies])
            )
    unscored: list[Unscored] = []
    groups: dict[str, _Setting] = {}
    for agent in map(Path, agents):
        try:
            sidecar = check_agent(agent)
        except AgentFileError as exc:
            unscored.append(Unscored(str(exc.path), exc.problem))
            say(f"not scored: {exc}")
            continue
        robot, task = trained_on(sidecar)
        if (agent_robots is not None and robot not in agent_robots) or (
            agent_tasks is not None and task not in agent_tasks
        ):
            continue
        passes = [False] + ([True] if randomised and not env_kwargs.get("randomize") else [])
        for randomised_pass in passes:
            kwargs = {**sidecar["env_kwargs"], **env_kwargs, **({"randomize": True} if randomised_pass else {})}
            if len(passes) == 2 and not randomised_pass:
                # an agent trained under randomisation gets its nominal column on the nominal robot too
                kwargs.pop("randomize", None)
            key = _env_key(sidecar["env_id"], kwargs)
            if key not in groups:
                base = unique_labels(list(baselines))
                groups[key] = _Setting(
                    sidecar["env_id"], kwargs, [(base[spec], spec, None) for spec in baselines], randomised_pass
                )
            groups[key].policies.append((agent.stem, f"sb3:{agent}", str(agent)))
            groups[key].sidecars[str(agent)] = sidecar
    settings += groups.values()
    rows: list[Row] = []
    skipped: list[Skipped] = []
    for setting in settings:
        _score_setting(setting, extra, seeds, rows, skipped, unscored, videos, Path(video_dir), say)
    _energy_ratios(rows)
    energy_model = (
        rows[0].example.energy_model if rows and rows[0].example else str(env_kwargs.get("energy_model", "default"))
    )
    run = {
        "policies": list(policies),
        "env_ids": ids,
        "tasks": list(tasks),
        "seeds": seeds,
        "env_kwargs": env_kwargs,
        "agents": [str(a) for a in agents],
        "baselines": list(baselines),
        "schedules": schedules,
        "randomised": randomised,
        "energy_model": energy_model,
    }
    return Results(rows, skipped, unscored, run)


def _floor_at_reset(env: gym.Env) -> dict[str, float]:
    return {"tracking_floor": tracking_floor(env)}


def _no_floor(env: gym.Env) -> dict[str, float]:
    return {"tracking_floor": math.nan}


def _same_controller(a: Any, b: Any) -> bool:
    """Whether two policies are the same controller (type, tuning, schedule, fraction, feed-forward)."""
    names = ("tuning", "tuning_name", "spring_bases", "support_fraction", "spring_feedforward")
    return (
        type(a) is type(b)
        and controller_settings(a) is not None
        and all(getattr(a, name, None) == getattr(b, name, None) for name in names)
    )


def _score_setting(
    setting: _Setting,
    schedules: Sequence[str],
    seeds: list[int],
    rows: list[Row],
    skipped: list[Skipped],
    unscored: list[Unscored],
    videos: int,
    video_dir: Path,
    say: Progress,
) -> None:
    """Every policy of ``setting`` and the ``schedules`` its robot has, appended to ``rows``,
    ``skipped`` or ``unscored``."""
    with gym.make(setting.env_id, **setting.env_kwargs) as env:
        core = cast("RollbotEnv", env.unwrapped)
        robot, task = core.robot, core.task.name
        label = env_label(setting.env_id, setting.env_kwargs)
        where = f"{robot}/{task} [{label}]"
        at_reset = _floor_at_reset if task == "line" else _no_floor
        entries: list[tuple[str, str, str | None, str | None]] = [
            (name, spec, agent, None) for name, spec, agent in setting.policies
        ]
        entries += [
            (policy_label(spec), spec, None, spec)
            for spec in schedules
            if spec not in [s for _, s, _ in setting.policies]
        ]
        built: list[tuple[str, str, str | None, str | None, Any]] = []
        for name, spec, agent, schedule in entries:
            try:
                policy = load_policy(spec, env)
            except PolicyUnavailable as exc:
                if schedule is None:  # a reference the robot does not have is no news
                    skipped.append(Skipped(name, robot, task, label, str(exc)))
                    say(f"skipped {name} on {where}: {exc}")
                continue
            except AgentFileError as exc:
                if str(exc.path) not in {u.agent for u in unscored}:
                    unscored.append(Unscored(str(exc.path), exc.problem))
                say(f"not scored: {exc}")
                continue
            if schedule is not None and any(_same_controller(policy, other) for *_, other in built):
                for i, (n, s, a, sch, other) in enumerate(built):  # the policy asked for stands for it
                    if sch is None and _same_controller(policy, other):
                        built[i] = (n, s, a, schedule, other)
                continue
            built.append((name, spec, agent, schedule or (spec if spec in SCHEDULES else None), policy))
        for name, spec, agent, schedule, policy in built:
            start = time.perf_counter()
            episodes = evaluate(env, policy, seeds, at_reset=at_reset)
            metrics = [_with_floor_ratio(episode_metrics(episode)) for episode in episodes]
            rows.append(
                Row(
                    name,
                    spec,
                    robot,
                    task,
                    setting.env_id,
                    dict(setting.env_kwargs),
                    list(seeds),
                    metrics,
                    aggregate(metrics),
                    agent=agent,
                    schedule=schedule,
                    controller=controller_settings(policy),
                    randomised_pass=setting.randomised_pass,
                    example=episodes[0],
                    sidecar=setting.sidecars.get(agent) if agent else None,
                )
            )
            say(f"scored {name} on {where}: {len(seeds)} episodes in {time.perf_counter() - start:.1f} s")
            if videos:
                for path in record_videos(env, name, spec, seeds[:videos], video_dir, label):
                    say(f"wrote {path}")


def _with_floor_ratio(metrics: dict[str, float]) -> dict[str, float]:
    floor = metrics.get("tracking_floor", math.nan)
    ratio = metrics["tracking_max"] / floor if floor > 0 else math.nan
    return {**metrics, "tracking_floor": floor, "tracking_max_floor": ratio}


def _energy_ratios(rows: list[Row]) -> None:
    """Each row's energy per metre over the best succeeding schedule's on its env (:data:`SCHEDULES`)."""
    by_env: dict[str, list[Row]] = {}
    for row in rows:
        by_env.setdefault(_env_key(row.env_id, row.env_kwargs), []).append(row)
    for group in by_env.values():
        candidates = [
            r
            for r in group
            if r.schedule
            and r.mean("success") >= success_target(r.task)
            and math.isfinite(r.mean("energy_per_m"))
            and r.mean("energy_per_m") > 0
        ]
        if not candidates:
            continue
        best = min(candidates, key=lambda r: r.mean("energy_per_m"))
        for row in group:
            row.energy_vs_best = row.mean("energy_per_m") / best.mean("energy_per_m")
            row.best_schedule = best.schedule


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", text).strip("_")


def record_videos(
    env: gym.Env, label: str, spec: str, seeds: Sequence[int], folder: str | Path, setting: str = ""
) -> list[Path]:
    """Videos of ``spec``'s episodes on ``seeds`` as the benchmark scores them: a fresh policy, on
    ``env`` made anew to render, plays the seeds in the same order. Named
    ``<label>_<robot>_<task>_<setting>_seed<s>.mp4``, ``setting`` the row's env column."""
    from rollbot_gym.tools.video import episode_frames, write_video

    core = cast("RollbotEnv", env.unwrapped)
    name = "_".join(_slug(part) for part in (label, core.robot, core.task.name, setting) if part)
    paths = []
    assert env.spec is not None  # (an env of gym.make)
    with gym.make(env.spec, render_mode="rgb_array") as render_env:
        policy = load_policy(spec, render_env)
        for seed in seeds:
            paths.append(Path(folder) / f"{name}_seed{seed}.mp4")
            frames = episode_frames(render_env, policy, seed, title=label)
            write_video(paths[-1], frames, render_env.metadata["render_fps"])
    return paths


# -- targets -----------------------------------------------------------------------------------------------
def targets_met(
    task: str,
    agent: dict[str, dict[str, float]],
    controller: dict[str, dict[str, float]],
    energy_ratio: float = LINE_TARGETS["energy_ratio"],
) -> str:
    """Which of the targets (:data:`LINE_TARGETS`, :data:`OTHER_SUCCESS_TARGET`) an agent's summary
    meets; ``energy_ratio`` of the reference controller's energy per metre (:data:`SPRING_TARGETS`)."""
    success = agent["success"]["mean"]
    if task != "line":
        return f"{'met' if success >= OTHER_SUCCESS_TARGET else 'missed'} (success >= {OTHER_SUCCESS_TARGET:.0%})"
    met = [
        success >= LINE_TARGETS["success"],
        agent["tracking_rms"]["mean"] <= LINE_TARGETS["tracking_rms"],
        agent["energy_per_m"]["mean"] <= energy_ratio * controller["energy_per_m"]["mean"],
    ]
    if all(met):
        return "all met"
    if not any(met):
        return "all missed"
    names = ("success", "RMS", "energy")
    return "missed: " + ", ".join(name for name, ok in zip(names, met, strict=True) if not ok)


def reference_row(results: Sequence[Row], row: Row, controller: str = HOME_SCHEDULE) -> tuple[Row | None, float, str]:
    """The controller row an agent's ``row`` is judged against, its energy target ratio and whose it is:
    the schedule ``controller`` (default: bases at home, the controller of the learning targets) on
    the same env, or for load-carrying springs on :data:`SPRING_TARGETS`' robot with the same kwargs
    (a reward version does not change what the controller spends, so the ID's version is not matched)."""
    with gym.make(row.env_id, **row.env_kwargs) as env:
        drive = carrying_drive(env)
    default: tuple[str | None, float] = (None, LINE_TARGETS["energy_ratio"])
    robot, ratio = SPRING_TARGETS.get(drive, default) if drive is not None else default
    for other in results:
        if other.schedule != controller or other.task != row.task or other.randomised_pass != row.randomised_pass:
            continue
        if robot is None and _env_key(other.env_id, other.env_kwargs) == _env_key(row.env_id, row.env_kwargs):
            return other, ratio, "its controller, bases at home"
        if (
            robot is not None
            and other.robot == robot
            and _physics_kwargs(other.env_id, other.env_kwargs) == _physics_kwargs(row.env_id, row.env_kwargs)
        ):
            return other, ratio, f"{robot} robot's controller"
    return None, ratio, ""


# -- tables ------------------------------------------------------------------------------------------------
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
RATIO_AFTER = "energy/m (J/m)"  # the two ratio columns follow this one


def _cell(summary: dict[str, dict[str, float]], metric: str, statistic: str, factor: float, decimals: int) -> str:
    values = summary[metric]
    if statistic == "mean±std":
        mean, std = values["mean"] * factor, values["std"] * factor
        return "n/a" if math.isnan(mean) else f"{mean:.{decimals}f} ± {std:.{decimals}f}"
    value = values[statistic] * factor
    return "n/a" if math.isnan(value) else f"{value:.{decimals}f}"


def energy_cell(row: Row) -> str:
    """``1.95 (support 0.9)``: the row's energy ratio and the best schedule; ``n/a`` where none succeeded."""
    if not math.isfinite(row.energy_vs_best):
        return "n/a"
    return f"{row.energy_vs_best:.2f} ({schedule_name(row.best_schedule or '')})"


def floor_cell(row: Row) -> str:
    """``2.41 / 3.60``: the mean and the largest of the episodes' tracking max over their floor."""
    stats = row.summary.get("tracking_max_floor", {"mean": math.nan, "max": math.nan})
    if not math.isfinite(stats["mean"]):
        return "n/a"
    return f"{stats['mean']:.2f} / {stats['max']:.2f}"


def table_headers() -> list[str]:
    """The benchmark table's headers, in order."""
    headers = ["policy", "robot", "task", "env"]
    for column in COLUMNS:
        headers.append(column[0])
        if column[0] == RATIO_AFTER:
            headers += [ENERGY_HEADER, FLOOR_HEADER]
    return headers


def policy_cell(row: Row) -> str:
    """The table's policy name, and for a controller named without its settings what it ran:
    ``controller (adaptive, support)``."""
    settings = row.controller
    if not settings or row.policy != row.spec or "," in row.spec:
        return row.policy
    return f"{row.policy} ({settings['tuning']}, {settings['spring_bases']})"


def markdown_table(rows: Sequence[Row]) -> str:
    """One line per row: policy, robot, task, env, the metrics of :data:`COLUMNS` and the two ratios."""
    headers = table_headers()
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        cells = [policy_cell(r), r.robot, r.task, r.env]
        for column in COLUMNS:
            cells.append(_cell(r.summary, *column[1:]))
            if column[0] == RATIO_AFTER:
                cells += [energy_cell(r), floor_cell(r)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def skipped_lines(skipped: Sequence[Skipped]) -> list[str]:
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


def unscored_lines(unscored: Sequence[Unscored]) -> list[str]:
    """One line per agent file that could not be used: its path and what is wrong."""
    return [f"- `{u.agent}`: {u.reason}" for u in unscored]


def report(results: Results, command: str) -> str:
    """The Markdown section: how it was made, the table, what was not scored."""
    seeds = results.settings.get("seeds") or (results[0].seeds if results else [])
    energy_model = results.settings.get("energy_model", "default")
    lines = [
        f"Made by `{command}`: {len(seeds)} episodes per row (seeds {seed_text(seeds) if seeds else 'none'}), the "
        f"same for every policy; energy model `{energy_model}`. Mean over episodes (± standard deviation); the "
        "tracking max and peak force columns are the largest over all episodes. The env column is the registered "
        "ID and the arguments that differ from its own. Energy/m ÷ best schedule's: over the least energy per "
        "metre of the controller's analytic spring-base schedules that succeed on the same env and episodes "
        "(named in brackets). Tracking max ÷ tracking floor: each line episode's maximum error over the least "
        "any controller can reach from its first state (mean / largest over the episodes).",
        "",
        markdown_table(results) if results else "(no policy could be scored)",
    ]
    if results.skipped:
        lines += ["", "Not scored:", *skipped_lines(results.skipped)]
    if results.unscored:
        lines += ["", "Agent files not scored:", *unscored_lines(results.unscored)]
    return "\n".join(lines) + "\n"


def _randomised_cell(results: Sequence[Row], row: Row) -> str:
    mine = next((r for r in results if r.agent == row.agent and r.env_kwargs.get("randomize")), None)
    if mine is None:
        return "not scored"
    return (
        f"{mine.mean('success'):.0%} / {mine.mean('tracking_rms') * 1e3:.2f} mm / "
        f"{mine.summary['tracking_max_path']['max'] * 100:.3f} % / {mine.mean('energy_per_m'):.2f} J/m"
    )


def agents_table(results: Results, controller: str = HOME_SCHEDULE) -> str:
    """One line per agent scored: its sidecar's training (steps, wall time, from scratch or not), its
    scores beside the reference controller's on the same env and episodes, the two ratios, the
    targets and, where the run scored it (``randomised``), its scores under ``randomize=True``."""
    randomised = any(r.agent and r.env_kwargs.get("randomize") for r in results)
    headers = [
        "agent",
        "from scratch",
        "steps",
        "wall time",
        "success",
        "RMS tracking",
        "energy/m (reference)",
        ENERGY_HEADER,
        FLOOR_HEADER,
        "targets",
    ] + ([RANDOMISED_HEADER] if randomised else [])
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in results:
        if not r.agent or r.randomised_pass or r.sidecar is None:
            continue
        base, ratio, whose = reference_row(results, r, controller)
        energy = f"{r.mean('energy_per_m'):.2f} J/m"
        if base:
            energy += f" ({base.mean('energy_per_m'):.2f}, {whose}; target {ratio:g} x)"
        scratch = bool(r.sidecar["from_scratch"])
        targets = targets_met(r.task, r.summary, base.summary, ratio) if scratch and base else "n/a"
        cells = [
            f"`{Path(r.agent).stem}`",
            "yes" if scratch else "no",
            f"{r.sidecar['timesteps'] / 1e6:.1f} M",
            f"{r.sidecar['wall_time_s'] / 60:.0f} min",
            f"{r.mean('success'):.0%}",
            f"{r.mean('tracking_rms') * 1e3:.2f} mm",
            energy,
            energy_cell(r),
            floor_cell(r),
            targets,
        ]
        if randomised:
            cells.append(_randomised_cell(results, r))
        lines.append("| " + " | ".join(cells) + " |")
    if results.unscored:
        lines += ["", "Not scored:", *unscored_lines(results.unscored)]
    return "\n".join(lines) + "\n"


def _nominal_controller(rows: Sequence[Row], like: Row) -> Row | None:
    """The nominal robot's controller (its bases at home, its one schedule) on ``like``'s task and
    seeds, with the same arguments beyond the two IDs' own: the headline's denominator."""
    extra = _physics_kwargs(like.env_id, like.env_kwargs)
    found = [
        r
        for r in rows
        if r.robot == "nominal"
        and r.schedule == HOME_SCHEDULE
        and r.task == like.task
        and r.seeds == like.seeds
        and not r.randomised_pass
        and _physics_kwargs(r.env_id, r.env_kwargs) == extra
    ]
    return min(found, key=lambda r: r.env_id != ENV_IDS["nominal"], default=None)  # the latest ID first


def headline_table(results: Sequence[Row], command: str | None = None) -> str:
    """The README's headline numbers, from a benchmark run that scored the agents of the recommended
    robot (:data:`rollbot_gym.RECOMMENDED_ID`) and the nominal robot's controller on the same line
    episodes and arguments: on the recommended robot its default controller, the best analytic
    schedule and the best agent (the least energy per metre among those that reach the success
    target, else among all), and on the nominal robot its controller; each with energy per metre,
    that over the nominal robot's controller on the same lines and settings, RMS tracking and
    success. Raises ``ValueError`` naming what the run lacks."""
    line = [r for r in results if r.task == "line" and not r.randomised_pass]
    recommended = [r for r in line if r.env_id == rollbot_gym.RECOMMENDED_ID]
    agents = [r for r in recommended if r.agent]
    best_agent = min(
        agents, key=lambda r: (r.mean("success") < success_target(r.task), r.mean("energy_per_m")), default=None
    )
    if not recommended:
        raise ValueError(f"no line rows on {rollbot_gym.RECOMMENDED_ID}: score its agents, or give it in --env-ids")
    key = _env_key((best_agent or recommended[0]).env_id, (best_agent or recommended[0]).env_kwargs)
    group = [r for r in recommended if _env_key(r.env_id, r.env_kwargs) == key]
    controller = next((r for r in group if r.spec == "controller"), None)
    best = next((r for r in group if r.schedule and r.schedule == r.best_schedule), None)
    nominal = _nominal_controller(line, group[0])
    if nominal is None:
        raise ValueError(f"no row of the nominal robot's controller on the seeds and arguments of {group[0].env}")
    entries: list[tuple[str, Row]] = []
    for name, row in (
        ("its default controller", controller),
        ("the best analytic schedule", best),
        ("the best agent", best_agent),
        ("its controller: the ratio's denominator", nominal),
    ):
        if row is None:
            continue
        if any(other is row for _, other in entries):  # the controller is the best schedule: one row, both names
            entries = [(f"{label}, {name}" if other is row else label, other) for label, other in entries]
        else:
            entries.append((name, row))
    seeds = group[0].seeds
    made = f"Made by `{command}`: " if command else ""
    lines = [
        f"{made}the line task, seeds {seed_text(seeds)}, every row on the same episodes and env arguments "
        f"({group[0].env}; the nominal robot: {nominal.env}). Energy per metre and RMS tracking are means over "
        "the episodes, success the share of them that passed the task's test.",
        "",
        f"| robot | what | policy | energy/m (J/m) | × the nominal robot's controller on the same {len(seeds)} "
        f"line{'s' * (len(seeds) != 1)} | tracking RMS (mm) | success |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, row in entries:
        robot = "nominal" if row is nominal else "recommended"
        lines.append(
            f"| {robot} | {name} | `{policy_cell(row)}` | {row.mean('energy_per_m'):.2f} | "
            f"{row.mean('energy_per_m') / nominal.mean('energy_per_m'):.3f} | "
            f"{row.mean('tracking_rms') * 1e3:.2f} | {row.mean('success'):.0%} |"
        )
    return "\n".join(lines) + "\n"


# -- files -------------------------------------------------------------------------------------------------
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
                    schedule_name(r.schedule) if r.schedule else r.policy,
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
        paths.append(out / f"pareto_{_slug(robot)}.png")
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
