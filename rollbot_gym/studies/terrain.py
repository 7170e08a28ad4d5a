"""The analytic baselines on slopes and rough ground, against grade, direction and relief.

Each line of the study is a line-task episode on a terrain ID with its ground fixed by reset options
(:func:`line_options`): the grade, an uphill direction drawn from the line's seed, and the line run
``uphill``, ``downhill`` or ``across`` it (a random side), of the task's own length and duration
draws. The relief rows run random lines on flat mean ground under a relief of RMS height ``roughness``.
Lines run in batches through :func:`rollbot_gym.studies.batched.run_batch`.

Beside each row stands the share of its lines that statics lets a robot follow rolled without spin
(:func:`rollbot_gym.sim.limits.line_limit`: each line's own limit at or above the grade). It is no
bound: a sphere may also spin about the ground's normal while it rolls, which changes the
orientations it passes through, and the slope controller's lines use that. What no robot can
beat is the best orientation's holding limit (:func:`limits_table`). Energy per metre is over the
centre's path along the ground; ``floor`` is the potential energy that an uphill line must gain,
``M g sin(theta)`` per metre: no energy model here refunds anything downhill (none regenerates).
The relief rows give each relief's local grade (the 99th percentile over its surface,
:func:`relief_grade`) beside the robots' holding limits.

:func:`run` plays a :class:`Plan` into a :class:`Study` of rows;
:mod:`rollbot_gym.studies.terrain_pages` renders them (tables and the figure).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import mujoco
import numpy as np

from rollbot_gym.agents.episodes import episode_metrics
from rollbot_gym.agents.sidecar import read_sidecar, sidecar_path
from rollbot_gym.agents.spec import PolicySpec, load_policy
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.seeds import BENCHMARK_SEEDS
from rollbot_gym.sim.limits import GradeLimits, grade_limits, line_limit
from rollbot_gym.sim.tasks import LineTask
from rollbot_gym.sim.terrain import PAD_RADII, TerrainConfig
from rollbot_gym.studies.batched import run_batch

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

DIRECTIONS = ("uphill", "downhill", "across")
TERRAIN_IDS = ("rollbot_gym/RollbotNominalTerrain-v0", "rollbot_gym/RollbotVSSLockingTerrain-v0")
# The report's scheme as it is, the flat ground's default (adaptive) and the terrain IDs' default (slope).
POLICIES = ("controller:report", "controller:adaptive", "controller:slope")
GRADES = tuple(0.5 * k for k in range(10))  # deg: 0 to 4.5, past every robot's best-orientation hold
ROUGHNESS = (0.0, 0.001, 0.002, 0.003, 0.004, 0.005, 0.006)  # m RMS, to the curvature bound at 1 m wavelength
SEEDS = tuple(BENCHMARK_SEEDS)  # scoring only: the slope tuning chose on validation lines 700-707
ENV_KWARGS = {"timestep": 0.005, "frame_skip": 4}  # the training recipes' step
_STREAM = 7_331  # the line draws' own stream, apart from the env's use of the seed


def line_options(seed: int, direction: str, grade_deg: float) -> dict[str, Any]:
    """The reset options of line ``seed``: a length and duration drawn as the line task draws them,
    an uphill azimuth, the goal along, against or across it (``direction``), and no relief."""
    if direction not in DIRECTIONS:
        raise ValueError(f"unknown direction {direction!r}; expected one of {DIRECTIONS}")
    rng = np.random.default_rng([seed, _STREAM])
    length, duration = rng.uniform(*LineTask.length_range), rng.uniform(*LineTask.duration_range)
    uphill = rng.uniform(0.0, 360.0)
    side = 90.0 if rng.uniform() < 0.5 else -90.0
    heading = math.radians(uphill + {"uphill": 0.0, "downhill": 180.0, "across": side}[direction])
    goal = (length * math.cos(heading), length * math.sin(heading))
    return {
        "goal": goal,
        "duration": float(duration),
        "grade_deg": float(grade_deg),
        "uphill_deg": float(uphill),
        "roughness": 0.0,
    }


@dataclass(frozen=True)
class Plan:
    """What the study plays (module docstring); ``roughness`` runs on flat mean ground."""

    env_ids: tuple[str, ...] = TERRAIN_IDS
    policies: tuple[str, ...] = POLICIES
    grades: tuple[float, ...] = GRADES
    roughness: tuple[float, ...] = ROUGHNESS
    seeds: tuple[int, ...] = SEEDS
    env_kwargs: dict[str, Any] = field(default_factory=lambda: dict(ENV_KWARGS))


@dataclass
class Row:
    """One (robot, policy, ground) cell: its episodes' metrics and the statics bound over its lines."""

    env_id: str
    policy: str
    grade_deg: float
    direction: str  # one of DIRECTIONS, or "random" for the relief rows
    roughness: float
    metrics: list[dict[str, float]]
    feasible: float  # share of the lines whose statics limit is at or above the grade (nan: not computed)
    floor_per_m: float  # J/m an uphill line must gain (0 elsewhere)

    def mean(self, key: str) -> float:
        values = np.array([m[key] for m in self.metrics], dtype=float)
        return float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")

    def most(self, key: str) -> float:
        values = np.array([m[key] for m in self.metrics], dtype=float)
        return float(np.nanmax(values)) if np.isfinite(values).any() else float("nan")

    @property
    def success(self) -> float:
        return self.mean("success")


@dataclass
class Study:
    rows: list[Row]
    limits: dict[str, GradeLimits]
    plan: Plan


def _env(env_id: str, env_kwargs: dict[str, Any], n: int) -> RollbotVectorEnv:
    return RollbotVectorEnv(n, **{**gym.spec(env_id).kwargs, **env_kwargs})


def _line_bounds(env_id: str, env_kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[tuple[int, str], float]:
    """Each line's statics limit (deg), from the orientation its reset starts in."""
    env = gym.make(env_id, **env_kwargs)
    bounds = {}
    for direction in DIRECTIONS:
        for seed in seeds:
            options = line_options(seed, direction, 0.0)
            env.reset(seed=seed, options=options)
            data = cast("RollbotEnv", env.unwrapped).data
            rotation = np.empty(9)
            mujoco.mju_quat2Mat(rotation, data.qpos[3:7])
            azimuth = math.radians(options["uphill_deg"])
            bounds[(seed, direction)] = line_limit(
                env,
                rotation.reshape(3, 3),
                np.array([math.cos(azimuth), math.sin(azimuth)]),
                np.array(options["goal"]),
                options["duration"],
            )
    env.close()
    return bounds


# The env arguments an agent's policy was built for beyond the ground and the step: what it observes
# and how its actions map. An agent plays the study's lines with its own, the controllers without.
AGENT_KWARGS = ("history", "observe_terrain", "observe_setpoints", "base_action")


def policy_kwargs(spec: str, env_id: str) -> dict[str, Any] | None:
    """The env arguments policy ``spec`` needs on ``env_id`` beyond the plan's (:data:`AGENT_KWARGS`
    from an agent's sidecar; none for a controller), or None for an agent of another robot."""
    parsed = PolicySpec.parse(spec)
    if parsed.kind != "sb3":
        return {}
    sidecar = read_sidecar(sidecar_path(parsed.argument))
    if sidecar["env_id"] != env_id:
        return None
    return {key: value for key, value in sidecar["env_kwargs"].items() if key in AGENT_KWARGS}


def run(plan: Plan = Plan(), progress: Callable[[Row], object] | None = None) -> Study:
    """Play the plan: for each robot and policy, every grade's lines in one batch, then the reliefs;
    an agent of another robot is left out."""
    rows, limits = [], {}
    seeds = list(plan.seeds)
    for env_id in plan.env_ids:
        reference = gym.make(env_id, **plan.env_kwargs)
        limits[env_id] = grade_limits(reference)
        bounds = _line_bounds(env_id, plan.env_kwargs, seeds)
        core = cast("RollbotEnv", reference.unwrapped)
        weight = core.params.total_mass * float(np.linalg.norm(core.model.opt.gravity))
        reference.close()
        for spec in plan.policies:
            extra = policy_kwargs(spec, env_id)
            if extra is None:
                continue
            kwargs = {**plan.env_kwargs, **extra}
            single = gym.make(env_id, **kwargs)
            venv = _env(env_id, kwargs, len(seeds) * len(DIRECTIONS))
            rough_venv = _env(env_id, kwargs, len(seeds))
            policy = load_policy(spec, single)
            for grade in plan.grades:
                lines = [(seed, direction) for direction in DIRECTIONS for seed in seeds]
                options = [line_options(seed, direction, grade) for seed, direction in lines]
                episodes = run_batch(venv, policy, [seed for seed, _ in lines], options)
                for direction in DIRECTIONS:
                    picked = [k for k, (_, d) in enumerate(lines) if d == direction]
                    row = Row(
                        env_id,
                        spec,
                        grade,
                        direction,
                        0.0,
                        [episode_metrics(episodes[k]) for k in picked],
                        float(np.mean([bounds[lines[k]] >= grade for k in picked])),
                        weight * math.sin(math.radians(grade)) if direction == "uphill" else 0.0,
                    )
                    rows.append(row)
                    if progress:
                        progress(row)
            for roughness in plan.roughness:
                options = [{**line_options(seed, "uphill", 0.0), "roughness": roughness} for seed in seeds]
                episodes = run_batch(rough_venv, policy, seeds, options)
                row = Row(env_id, spec, 0.0, "random", roughness, [episode_metrics(e) for e in episodes], math.nan, 0.0)
                rows.append(row)
                if progress:
                    progress(row)
            single.close()
    return Study(rows, limits, plan)


def progress_line(row: Row) -> str:
    ground = (
        f"{row.grade_deg:.1f} deg {row.direction}" if row.direction != "random" else f"{row.roughness * 1e3:.0f} mm"
    )
    return (
        f"{robot_name(row.env_id):9s} {row.policy:22s} {ground:18s} success {row.success:4.0%} "
        f"RMS {row.mean('tracking_rms') * 1e3:7.2f} mm  {row.mean('energy_per_m'):7.2f} J/m"
    )


def robot_name(env_id: str) -> str:
    """``rollbot_gym/RollbotNominalTerrain-v0`` -> ``Nominal``."""
    return env_id.removeprefix("rollbot_gym/Rollbot").removesuffix("Terrain-v0")


def robot_slug(env_id: str) -> str:
    """A terrain ID's robot for section names: ``rollbot_gym/RollbotNominalTerrain-v0`` -> ``nominal``."""
    return robot_name(env_id).lower()


def row_of(rows: Sequence[Row], env_id: str, policy: str, grade: float, direction: str) -> Row | None:
    """The row of ``rows`` of that robot, policy, grade and direction, if any."""
    return next(
        (r for r in rows if (r.env_id, r.policy, r.grade_deg, r.direction) == (env_id, policy, grade, direction)), None
    )


BASELINE = "controller:slope"  # the baseline a terrain agent's energy is held against, line by line


def paired_ratio(row: list[dict[str, float]], baseline: list[dict[str, float]]) -> float:
    """Mean energy per metre of ``row``'s lines over ``baseline``'s, on the lines both pass (the two
    lists are the same lines in the same order); nan where they pass none together."""
    both = [
        (a["energy_per_m"], b["energy_per_m"])
        for a, b in zip(row, baseline, strict=True)
        if a["success"] and b["success"]
    ]
    if not both:
        return math.nan
    mine, theirs = np.array(both).T
    return float(mine.mean() / theirs.mean())


def relief_grade(roughness: float, wavelength: float = 1.0, percentile: float = 99.0, draws: int = 10) -> float:
    """The local grade (deg) of a relief of RMS height ``roughness`` (m) that ``percentile`` per cent of
    its surface stays under, over ``draws`` draws (seeded: the same every call), away from the start's pad."""
    config = TerrainConfig.from_arguments(0.0, None, roughness, wavelength, False)
    rng = np.random.default_rng(0)
    axis = np.linspace(-6.0, 6.0, 601)
    grid = np.stack(np.meshgrid(axis, axis), axis=-1)
    far = np.linalg.norm(grid, axis=-1) > PAD_RADII[1]
    grades = []
    for _ in range(draws):
        z = config.draw(rng, 1.0).height(grid)
        gy, gx = np.gradient(z, axis[1] - axis[0])
        grades.append(np.degrees(np.arctan(np.hypot(gx, gy)[far])))
    return float(np.percentile(np.concatenate(grades), percentile))


CSV_METRICS = (
    "success",
    "physics_error",
    "tracking_rms",
    "tracking_max",
    "tracking_max_path",
    "final_error",
    "distance",
    "energy",
    "energy_per_m",
    "peak_force",
)


def write_csv(study: Study, path: str | Path) -> Path:
    """Every episode's :data:`CSV_METRICS`, one line each, with its row's ground."""
    import csv

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = CSV_METRICS
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["env_id", "policy", "grade_deg", "direction", "roughness", *keys])
        for row in study.rows:
            for m in row.metrics:
                ground = [row.env_id, row.policy, row.grade_deg, row.direction, row.roughness]
                writer.writerow([*ground, *(f"{m[key]:.6g}" for key in keys)])
    return path
