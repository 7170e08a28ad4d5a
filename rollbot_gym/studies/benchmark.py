"""The benchmark as a library: policies and agents scored on the same seeded episodes, as rows of data.

    >>> from rollbot_gym.studies.benchmark import benchmark
    >>> from rollbot_gym.studies.benchmark_pages import markdown_table
    >>> rows = benchmark(policies=["controller"], env_ids=["rollbot_gym/RollbotNominal-v1"], tasks=["line"],
    ...                  seeds=[0, 1])
    >>> [(row.policy, row.env, row.summary["success"]["mean"]) for row in rows]
    [('controller', 'RollbotNominal-v1', 1.0)]
    >>> print(markdown_table(rows))  # doctest: +SKIP

:func:`benchmark` runs one episode per seed of every policy (a
:class:`~rollbot_gym.agents.spec.PolicySpec`, or its string: ``controller``,
``controller:improved,support``, ``random``, ``sb3:PATH.zip``) on every env and task it is given,
each episode from ``reset(seed=s)``, so every policy faces the same goals, start orientations and,
under ``randomize=True``, the same drawn robots. Agents (``agents=``, model files with sidecars)
each run on the env of their sidecar, beside the ``baselines`` policies. Beside them all, on every
env, it scores the controller's analytic spring-base schedules (:data:`SCHEDULES`, those the robot
has): the denominator of each row's energy ratio. It returns :class:`Results`, a list of
:class:`Row` (per-episode metrics of :mod:`rollbot_gym.agents.episodes`, their mean, std and max),
with what was not scored: policies that cannot serve an env (``Results.skipped``) and agent files
that cannot be used at all (``Results.unscored``, one line each, from
:class:`~rollbot_gym.agents.errors.AgentFileError`).

Every row also holds two distances from an optimum:

- ``energy_vs_best``: its energy per metre over that of the best analytic schedule on the same env
  and episodes (the schedule of least energy per metre among those that reach the task's success
  target there; ``best_schedule`` names it). A ratio of the means over the episodes.
- the metric ``tracking_max_floor`` of each line episode: its maximum tracking error over that
  episode's tracking floor (:func:`rollbot_gym.control.tracking_floor.tracking_floor`, the least any
  controller can reach from its first state; ``tracking_floor`` is the floor itself, in m). Other
  tasks have no floor: NaN.

The rows are data; :mod:`rollbot_gym.studies.benchmark_targets` judges an agent's row against its
reference controller's, :mod:`rollbot_gym.studies.benchmark_pages` writes the Markdown tables of
``docs/results/benchmark.md`` and the README's headline, and :mod:`rollbot_gym.studies.benchmark_files`
the CSV, JSON and figures of a run. Agents are pickles: score only agents you trust.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym

from rollbot_gym import ROBOT_IDS
from rollbot_gym.agents.controller import controller_settings, same_controller
from rollbot_gym.agents.episodes import Episode, aggregate, episode_metrics, evaluate
from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.sidecar import check_agent, find_agents, trained_on
from rollbot_gym.agents.spec import PolicySpec, unique_labels
from rollbot_gym.control.tracking_floor import tracking_floor
from rollbot_gym.control.tunings import default_tuning
from rollbot_gym.seeds import BENCHMARK_SEEDS
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.sim.terrain import TERRAIN_ARGUMENTS
from rollbot_gym.studies.benchmark_store import RowStore, Stored, row_key

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

# What a from-scratch agent should reach (the learning issue's targets): on the line task the 1 cm
# success test on at least 90 % of the episodes, RMS tracking of at most 1 cm and energy per metre of
# at most 1.1 x the controller's on the same env and episodes; on the other tasks, 80 % success.
LINE_TARGETS = {"success": 0.9, "tracking_rms": 0.01, "energy_ratio": 1.1}
OTHER_SUCCESS_TARGET = 0.8
# The controller's analytic spring-base schedules, each with the default tuning (on a terrain env the
# slope-aware one: schedules_for), scored on every env whose robot has them: the denominator of each
# row's energy ratio is the best of them that succeeds there. A policy asked for that builds the same
# controller (the plain ``controller`` is the one of them that suits its robot, e.g.
# ``controller:adaptive,home`` on the nominal robot) stands for the schedule, which is then not
# scored twice.
SCHEDULES = tuple(
    PolicySpec.parse(spec)
    for spec in (
        "controller:adaptive,home",
        "controller:adaptive,share",
        "controller:adaptive,support",
        "controller:adaptive,support,0.9",
    )
)


def schedules_for(env: gym.Env, schedules: Sequence[PolicySpec]) -> list[PolicySpec]:
    """``schedules`` on ``env``'s default tuning (:func:`~rollbot_gym.control.tunings.default_tuning`):
    as they are on flat ground, the slope-aware tuning's on a terrain env, whose flat tunings do not
    hold a grade."""
    tuning = default_tuning(env)
    return [
        spec
        if spec.kind != "controller" or spec.fields[:1] == (tuning,)
        else PolicySpec.parse(f"controller:{','.join((tuning, *spec.fields[1:]))}")
        for spec in schedules
    ]


# The learning targets' reference (benchmark_targets.SPRING_TARGETS): the controller with its bases at
# home, which is the default controller of every robot but the VSS ones with load-carrying springs.
HOME_SCHEDULE = SCHEDULES[0]
# Arguments that change what a render looks like, never an episode: left out of the env column.
RENDER_ARGUMENTS = frozenset({"render_mode", "width", "height", "camera_name", "render_reference"})

Progress = Callable[[str], None]


# -- rows ------------------------------------------------------------------------------------------------
@dataclass
class Row:
    """The episodes of one policy on one env and task."""

    policy: str  # the table's name of it
    spec: PolicySpec
    robot: str
    task: str
    env_id: str  # the registered ID
    env_kwargs: dict[str, Any]  # everything gym.make was given besides the ID, the task included
    seeds: list[int]
    metrics: list[dict[str, float]]  # per episode
    summary: dict[str, dict[str, float]]  # per metric: mean, std, max over the episodes
    agent: str | None = None  # the model file, where the row is an agent's
    schedule: PolicySpec | None = None  # the analytic schedule (one of SCHEDULES) the row's policy is
    controller: dict[str, Any] | None = None  # tuning and spring bases, where the policy names them
    randomised_pass: bool = False  # scored for the agents table's randomize=True column
    energy_vs_best: float = math.nan  # energy per metre over the best schedule's on this env
    best_schedule: PolicySpec | None = None  # that schedule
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


def physics_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The arguments beyond the ID's own that change an episode, with the ground the ID registers (a
    terrain ID's grade and relief), so that a reference on another robot's ID stands on the same ground."""
    ground = {
        k: v
        for k, v in gym.spec(env_id).kwargs.items()
        if k in TERRAIN_ARGUMENTS and k != "observe_terrain"  # what the robot observes is no ground
    }
    extra = {k: v for k, v in _extra_kwargs(env_id, env_kwargs).items() if k not in OBSERVATION_OPTIONS}
    return {**ground, **extra}


def env_key(env_id: str, env_kwargs: dict[str, Any]) -> str:
    kwargs = {k: v for k, v in env_kwargs.items() if k not in RENDER_ARGUMENTS}
    return json.dumps([env_id, kwargs], sort_keys=True, default=str)


def success_target(task: str) -> float:
    """The share of episodes a policy must pass the task's own test on: 90 % on the line, else 80 %."""
    return LINE_TARGETS["success"] if task == "line" else OTHER_SUCCESS_TARGET


# -- agents ------------------------------------------------------------------------------------------------
def agent_files(items: Iterable[str | Path]) -> list[Path]:
    """The agents ``items`` name: each ``.zip``, and every agent with a sidecar under each folder
    (:func:`rollbot_gym.agents.sidecar.find_agents`). Anything else raises ``ValueError``."""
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
    policies: list[tuple[str, PolicySpec, str | None]]
    randomised_pass: bool = False
    sidecars: dict[str, dict[str, Any]] = field(default_factory=dict)


def benchmark(
    policies: Sequence[str | PolicySpec] = ("controller", "random"),
    *,
    robots: Sequence[str] | None = None,
    env_ids: Sequence[str] | None = None,
    tasks: Sequence[str] = tuple(TASKS),
    seeds: Iterable[int] = BENCHMARK_SEEDS,
    env_kwargs: dict[str, Any] | None = None,
    agents: Iterable[str | Path] = (),
    agent_robots: Sequence[str] | None = None,
    agent_tasks: Sequence[str] | None = None,
    baselines: Sequence[str | PolicySpec] = ("controller",),
    schedules: bool = True,
    randomised: bool = False,
    videos: int = 0,
    video_dir: str | Path = "videos",
    progress: Progress | None = None,
    keep: str | Path | None = None,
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
    a line per row scored. ``keep`` names a folder where each row is kept once scored and read back,
    instead of scored again, by a run with the same arguments
    (:mod:`rollbot_gym.studies.benchmark_store`): an interrupted run resumes there.
    """
    seeds, env_kwargs, say = [int(seed) for seed in seeds], dict(env_kwargs or {}), progress or (lambda line: None)
    if not seeds:
        raise ValueError("no seeds")
    extra = [spec for spec in SCHEDULES if schedules]
    grid, references = [PolicySpec.parse(p) for p in policies], [PolicySpec.parse(p) for p in baselines]
    settings: list[_Setting] = []
    ids = list(env_ids) if env_ids is not None else [ROBOT_IDS[robot] for robot in (robots or ROBOT_IDS)]
    labels = unique_labels(grid)
    for env_id in ids if grid else []:  # no policies: no grid (and no schedules on it)
        for task in tasks:
            settings.append(
                _Setting(env_id, {"task": task, **env_kwargs}, [(labels[spec], spec, None) for spec in grid])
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
            key = env_key(sidecar["env_id"], kwargs)
            if key not in groups:
                base = unique_labels(references)
                groups[key] = _Setting(
                    sidecar["env_id"], kwargs, [(base[spec], spec, None) for spec in references], randomised_pass
                )
            groups[key].policies.append((agent.stem, PolicySpec.parse(f"sb3:{agent}"), str(agent)))
            groups[key].sidecars[str(agent)] = sidecar
    settings += groups.values()
    results = Results(unscored=unscored)
    store = RowStore(keep) if keep is not None else None
    for setting in settings:
        _score_setting(setting, extra, seeds, results, videos, Path(video_dir), say, store)
    _energy_ratios(results)
    energy_model = (
        results[0].example.energy_model
        if results and results[0].example
        else str(env_kwargs.get("energy_model", "default"))
    )
    results.settings = {
        "policies": [str(spec) for spec in grid],
        "env_ids": ids,
        "tasks": list(tasks),
        "seeds": seeds,
        "env_kwargs": env_kwargs,
        "agents": [str(a) for a in agents],
        "baselines": [str(spec) for spec in references],
        "schedules": schedules,
        "randomised": randomised,
        "energy_model": energy_model,
    }
    return results


def _floor_at_reset(env: gym.Env) -> dict[str, float]:
    return {"tracking_floor": tracking_floor(env)}


def _no_floor(env: gym.Env) -> dict[str, float]:
    return {"tracking_floor": math.nan}


def _score_setting(
    setting: _Setting,
    schedules: Sequence[PolicySpec],
    seeds: list[int],
    results: Results,
    videos: int,
    video_dir: Path,
    say: Progress,
    store: RowStore | None = None,
) -> None:
    """Every policy of ``setting`` and the ``schedules`` its robot has, appended to ``results`` (its
    rows, or what it ``skipped`` or left ``unscored``); rows kept in ``store`` are read back."""
    with gym.make(setting.env_id, **setting.env_kwargs) as env:
        core = cast("RollbotEnv", env.unwrapped)
        robot, task = core.robot, core.task.name
        label = env_label(setting.env_id, setting.env_kwargs)
        where = f"{robot}/{task} [{label}]"
        at_reset = _floor_at_reset if task == "line" else _no_floor
        entries: list[tuple[str, PolicySpec, str | None, PolicySpec | None]] = [
            (name, spec, agent, None) for name, spec, agent in setting.policies
        ]
        schedules = schedules_for(env, schedules)
        entries += [
            (spec.label, spec, None, spec) for spec in schedules if spec not in [s for _, s, _ in setting.policies]
        ]
        built: list[tuple[str, PolicySpec, str | None, PolicySpec | None, Any]] = []
        for name, spec, agent, schedule in entries:
            try:
                policy = spec.load(env)
            except PolicyUnavailable as exc:
                if schedule is None:  # a reference the robot does not have is no news
                    results.skipped.append(Skipped(name, robot, task, label, str(exc)))
                    say(f"skipped {name} on {where}: {exc}")
                continue
            except AgentFileError as exc:
                if str(exc.path) not in {u.agent for u in results.unscored}:
                    results.unscored.append(Unscored(str(exc.path), exc.problem))
                say(f"not scored: {exc}")
                continue
            if schedule is not None and any(same_controller(policy, other) for *_, other in built):
                for i, (n, s, a, sch, other) in enumerate(built):  # the policy asked for stands for it
                    if sch is None and same_controller(policy, other):
                        built[i] = (n, s, a, schedule, other)
                continue
            built.append((name, spec, agent, schedule or (spec if spec in schedules else None), policy))
        for name, spec, agent, schedule, policy in built:
            start = time.perf_counter()
            key = row_key(env_key(setting.env_id, setting.env_kwargs), name, str(spec), agent, seeds)
            kept = store.load(key) if store is not None else None
            fresh = kept is None
            if kept is None:
                episodes = evaluate(env, policy, seeds, at_reset=at_reset)
                kept = Stored([_with_floor_ratio(episode_metrics(episode)) for episode in episodes], episodes[0])
            metrics = kept.metrics
            results.append(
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
                    example=kept.example,
                    sidecar=setting.sidecars.get(agent) if agent else None,
                )
            )
            if not fresh:  # read back, its videos already recorded
                say(f"read {name} on {where} back from the rows kept by an earlier run")
                continue
            say(f"scored {name} on {where}: {len(seeds)} episodes in {time.perf_counter() - start:.1f} s")
            if videos:
                for path in record_videos(env, name, spec, seeds[:videos], video_dir, label):
                    say(f"wrote {path}")
            if store is not None:  # after its videos: an interrupted row is scored again whole
                store.save(key, kept)


def _with_floor_ratio(metrics: dict[str, float]) -> dict[str, float]:
    floor = metrics.get("tracking_floor", math.nan)
    ratio = metrics["tracking_max"] / floor if floor > 0 else math.nan
    return {**metrics, "tracking_floor": floor, "tracking_max_floor": ratio}


def _energy_ratios(rows: list[Row]) -> None:
    """Each row's energy per metre over the best succeeding schedule's on its env (:data:`SCHEDULES`)."""
    by_env: dict[str, list[Row]] = {}
    for row in rows:
        by_env.setdefault(env_key(row.env_id, row.env_kwargs), []).append(row)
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


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", text).strip("_")


def record_videos(
    env: gym.Env, label: str, spec: PolicySpec, seeds: Sequence[int], folder: str | Path, setting: str = ""
) -> list[Path]:
    """Videos of ``spec``'s episodes on ``seeds`` as the benchmark scores them: a fresh policy, on
    ``env`` made anew to render, plays the seeds in the same order. Named
    ``<label>_<robot>_<task>_<setting>_seed<s>.mp4``, ``setting`` the row's env column."""
    from rollbot_gym.tools.video import episode_frames, write_video

    core = cast("RollbotEnv", env.unwrapped)
    name = "_".join(slug(part) for part in (label, core.robot, core.task.name, setting) if part)
    paths = []
    assert env.spec is not None  # (an env of gym.make)
    with gym.make(env.spec, render_mode="rgb_array") as render_env:
        policy = spec.load(render_env)
        for seed in seeds:
            paths.append(Path(folder) / f"{name}_seed{seed}.mp4")
            frames = episode_frames(render_env, policy, seed, title=label)
            write_video(paths[-1], frames, render_env.metadata["render_fps"])
    return paths
