"""The controller experiments of the report's ch. 5 on the three robots, as functions that return their runs.

- Constant moment (sec. 5.2.1, Figs. 5.2-5.4), :func:`constant_moment`: the masses' centre held
  :data:`MOMENT_OFFSET` from the shell centre along world +x (the script reads the shell's rotation
  to hold it; the controller itself never does); the centre's measured acceleration against the
  moment/inertia prediction ``4 m g d R / I_c``.
- Straight line (sec. 5.2.2, Figs. 5.6-5.7), :func:`straight_line` and :func:`line_records`: the
  ``line`` task, :data:`LINE_LENGTH` in :data:`LINE_DURATION` s plus the task's 3 s of settling, in
  the directions of :data:`LINE_DIRECTIONS`, with
  :class:`~rollbot_gym.control.controllers.ComShiftController`; maximum and final tracking error
  and the energy spent.
- :func:`evaluate`: ``evaluate_policy`` of the controller on each robot's default task (random
  lines) over fixed seeds (Stable-Baselines3, the ``train`` extra).

The bars (:data:`MOMENT_TOLERANCE`, :data:`LINE_MAX_ERROR`, :data:`LINE_FINAL_ERROR`) apply to the
``improved`` tuning; the ``report`` tuning is run for comparison. Every controller is built with
all its options explicit (:func:`controller`), so a change of the controller's defaults does not
move these numbers. The runs are data, and :func:`summaries` their figures of the results page's
table; :mod:`rollbot_gym.studies.ch5_pages` writes that table, the command's stdout and the figures.
``rollbot-gym ch5`` (:mod:`rollbot_gym.cli.ch5`) runs them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.laws import acceleration_for_offset
from rollbot_gym.model.analytic import contact_inertia
from rollbot_gym.sim.observation import VELOCITY_SCALE

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

ROBOTS = tuple(rollbot_gym.ROBOT_IDS)  # nominal, spring, vss: each run on its latest env ID
TUNINGS = ("improved", "report")  # the bars apply to the first
SEED = 0
EPISODES = 10  # of the evaluation, by default

MOMENT_OFFSET = 0.010  # m, along world +x (sec. 5.2.1)
MOMENT_DURATION = 4.0  # s: 0.8 m of travel, 0.4 m/s at the end
MOMENT_FIT_FROM = 0.5  # s: the masses have reached the offset by then
MOMENT_TOLERANCE = 0.02  # relative

LINE_LENGTH = 1.0  # m (eq. 5.12)
LINE_DURATION = 10.0  # s of travel; the task adds 3 s of settling
LINE_DIRECTIONS = {"+y": 90.0, "+x": 0.0, "-x-y": 225.0, "150deg": 150.0}  # degrees from world +x
LINE_MAX_ERROR = 2e-3  # m: 0.2 % of the line (the report's figure)
LINE_FINAL_ERROR = 1e-3  # m
LINE_RUNS = [("improved", name) for name in LINE_DIRECTIONS] + [("report", "+y")]  # (tuning, direction)

Summary = dict[str, float]
"""One robot's figures in the README table, each in the unit its cell shows."""

ENERGY_KEYS = ("work_positive", "joule_loss", "energy", "work_net")


def controller(env: gym.Env, tuning: str) -> ComShiftController:
    """The COM-shift controller of these experiments: ``tuning``, bases held at home, the servo's own
    spring term; every option explicit."""
    return ComShiftController(env, tuning, spring_bases="home", support_fraction=1.0, spring_feedforward="measured")


@dataclass
class Record:
    """Time series of one run, world frame, SI; one row per control step, the reset state first."""

    time: list[float] = field(default_factory=list)
    position: list[np.ndarray] = field(default_factory=list)
    velocity: list[np.ndarray] = field(default_factory=list)
    reference_position: list[np.ndarray] = field(default_factory=list)
    reference_velocity: list[np.ndarray] = field(default_factory=list)
    spokes: list[np.ndarray] = field(default_factory=list)  # q of the masses (and spring bases)
    force: list[np.ndarray] = field(default_factory=list)
    tracking_error: list[float] = field(default_factory=list)
    energy: dict[str, list[float]] = field(default_factory=lambda: {key: [0.0] for key in ENERGY_KEYS})

    def add(self, env: gym.Env, info: dict) -> None:
        base = cast("RollbotEnv", env.unwrapped)
        data, layout = base.data, base.layout
        reference = base.reference()
        self.time.append(float(data.time))
        self.position.append(data.qpos[0:2].copy())
        self.velocity.append(data.qvel[0:2].copy())
        self.reference_position.append(reference["position"])
        self.reference_velocity.append(reference["velocity"])
        self.spokes.append(data.qpos[layout.spoke_qpos].copy())
        self.force.append(np.asarray(info["actuator_force"], dtype=float).copy())
        self.tracking_error.append(float(info["tracking_error"]))
        if "work_net" in info:  # a step, not the reset
            for key in ENERGY_KEYS:
                self.energy[key].append(self.energy[key][-1] + float(info[key]))

    def arrays(self) -> dict[str, np.ndarray]:
        names = (
            "time",
            "position",
            "velocity",
            "reference_position",
            "reference_velocity",
            "spokes",
            "force",
            "tracking_error",
        )
        out = {name: np.asarray(getattr(self, name)) for name in names}
        out.update({f"energy_{key}": np.asarray(values) for key, values in self.energy.items()})
        return out

    def totals(self) -> dict[str, float]:
        return {key: values[-1] for key, values in self.energy.items()}


# -- the two manoeuvres ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class MomentRun:
    """One constant-moment run: its record, and the centre's measured and predicted acceleration (m/s^2)."""

    robot: str
    tuning: str
    record: Record
    measured: float
    predicted: float

    @property
    def error(self) -> float:
        """Measured against predicted acceleration, relative."""
        return self.measured / self.predicted - 1.0

    @property
    def ok(self) -> bool:
        """Within the bar, :data:`MOMENT_TOLERANCE`."""
        return abs(self.error) <= MOMENT_TOLERANCE


def constant_moment(robot: str, tuning: str = "improved") -> MomentRun:
    """Hold the masses' centre at :data:`MOMENT_OFFSET` along world +x for :data:`MOMENT_DURATION` s;
    the acceleration is fitted from :data:`MOMENT_FIT_FROM` s on.

    >>> run = constant_moment("nominal")
    >>> run.ok, f"{100 * run.error:+.2f} %"
    (True, '+0.51 %')
    """
    env = gym.make(rollbot_gym.ROBOT_IDS[robot])
    base = cast("RollbotEnv", env.unwrapped)
    policy = controller(env, tuning)
    obs, info = env.reset(seed=SEED, options={"goal": (LINE_LENGTH, 0.0), "duration": LINE_DURATION})
    record = Record()
    record.add(env, info)
    offset_world = np.array([MOMENT_OFFSET, 0.0, 0.0])
    omega_block = base.observation_structure["angular_velocity"]
    for _ in range(int(round(MOMENT_DURATION / base.dt))):
        offset = base.layout.shell_rotation(base.data).T @ offset_world  # scripted: world +x seen in {C}
        omega = obs[omega_block]  # rad/s, {C}
        obs, _, terminated, truncated, info = env.step(policy.action_for_offset(offset, -np.cross(omega, offset)))
        record.add(env, info)
        if terminated or truncated:
            raise RuntimeError(f"constant-moment run ended early: {info.get('physics_error') or 'truncated'}")
    env.close()
    data = record.arrays()
    t, x = data["time"], data["position"][:, 0]
    fit = t >= MOMENT_FIT_FROM
    basis = np.stack([np.ones(fit.sum()), t[fit], 0.5 * t[fit] ** 2], axis=1)
    measured = float(np.linalg.lstsq(basis, x[fit], rcond=None)[0][2])
    predicted = float(acceleration_for_offset(MOMENT_OFFSET, contact_inertia(base.params), base.params))
    return MomentRun(robot, tuning, record, measured, predicted)


def constant_moments(robots: Sequence[str] = ROBOTS) -> list[MomentRun]:
    """:func:`constant_moment` of every robot under each of :data:`TUNINGS`.

    >>> [(run.robot, run.tuning, run.ok) for run in constant_moments(["vss"])]  # doctest: +SKIP
    [('vss', 'improved', True), ('vss', 'report', True)]
    """
    return [constant_moment(robot, tuning) for robot in robots for tuning in TUNINGS]


def straight_line(robot: str, tuning: str, heading_deg: float) -> Record:
    """The ``line`` task, :data:`LINE_LENGTH` along ``heading_deg`` in :data:`LINE_DURATION` s,
    driven by the controller.

    >>> errors = np.asarray(straight_line("nominal", "improved", 90.0).tracking_error)
    >>> bool(errors.max() <= LINE_MAX_ERROR and errors[-1] <= LINE_FINAL_ERROR)
    True
    """
    env = gym.make(rollbot_gym.ROBOT_IDS[robot])
    policy = controller(env, tuning)
    heading = np.radians(heading_deg)
    goal = (LINE_LENGTH * np.cos(heading), LINE_LENGTH * np.sin(heading))
    obs, info = env.reset(seed=SEED, options={"goal": goal, "duration": LINE_DURATION})
    record = Record()
    record.add(env, info)
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        record.add(env, info)
        if terminated:
            raise RuntimeError(f"line run diverged: {info['physics_error']}")
        if truncated:
            break
    env.close()
    return record


def line_ok(record: Record) -> bool:
    """A line run within the bars :data:`LINE_MAX_ERROR` and :data:`LINE_FINAL_ERROR`."""
    errors = np.asarray(record.tracking_error)
    return bool(errors.max() <= LINE_MAX_ERROR and errors[-1] <= LINE_FINAL_ERROR)


def line_records(robot: str) -> dict[tuple[str, str], Record]:
    """Every run of :data:`LINE_RUNS` on one robot, by (tuning, direction)."""
    return {(tuning, name): straight_line(robot, tuning, LINE_DIRECTIONS[name]) for tuning, name in LINE_RUNS}


def line_runs(robots: Sequence[str] = ROBOTS) -> dict[str, dict[tuple[str, str], Record]]:
    """:func:`line_records` of every robot, by robot.

    >>> lines = line_runs(["nominal"])  # doctest: +SKIP
    >>> line_summary(lines["nominal"])["line_max_mm"] < 1e3 * LINE_MAX_ERROR  # doctest: +SKIP
    True
    """
    return {robot: line_records(robot) for robot in robots}


def passed(moments: list[MomentRun], lines: dict[str, dict[tuple[str, str], Record]]) -> bool:
    """Whether every ``improved`` run meets its bar (the ``report`` runs are for comparison)."""
    return all(run.ok for run in moments if run.tuning == "improved") and all(
        line_ok(record) for records in lines.values() for (tuning, _), record in records.items() if tuning == "improved"
    )


# -- the results table's figures -------------------------------------------------------------------------------
def moment_summary(measured: float, predicted: float) -> Summary:
    """The constant moment's measured acceleration against the predicted one."""
    return {"moment_pct": 100.0 * (measured / predicted - 1.0)}


def line_summary(records: dict[tuple[str, str], Record]) -> Summary:
    """The worst of the ``improved`` lines, the ``report`` line, the energy of the ``improved`` +y line."""
    improved = [np.asarray(r.tracking_error) for (tuning, _), r in records.items() if tuning == "improved"]
    report = np.asarray(records["report", "+y"].tracking_error)
    energy = records["improved", "+y"].totals()
    return {
        "line_max_mm": 1e3 * max(e.max() for e in improved),
        "line_final_mm": 1e3 * max(e[-1] for e in improved),
        "report_max_mm": 1e3 * report.max(),
        "report_final_mm": 1e3 * report[-1],
        **{key: energy[key] for key in ("work_positive", "joule_loss", "energy")},
    }


def evaluation_summary(result: dict[str, float]) -> Summary:
    """:func:`evaluate`'s result in the table's units."""
    return {
        "success_pct": 100.0 * result["success"],
        "error_mean_mm": 1e3 * result["error_mean"],
        "error_max_mm": 1e3 * result["error_max"],
        "energy_per_m": result["energy_per_m"],
    }


def summaries(
    moments: list[MomentRun],
    lines: dict[str, dict[tuple[str, str], Record]],
    evaluation: dict[tuple[str, str], dict[str, float]] | None = None,
) -> dict[str, Summary]:
    """Each robot's figures of the README table from the ``improved`` runs (and evaluation, if given):
    the input of :func:`readme_table`, which needs all three."""
    out = {run.robot: moment_summary(run.measured, run.predicted) for run in moments if run.tuning == "improved"}
    for robot, records in lines.items():
        out[robot] = out.get(robot, {}) | line_summary(records)
    for (robot, tuning), result in (evaluation or {}).items():
        if tuning == "improved":
            out[robot] = out.get(robot, {}) | evaluation_summary(result)
    return out


# -- evaluate_policy on the default task ----------------------------------------------------------------------
@dataclass
class EpisodeStats:
    """Per-step statistics gathered by :meth:`callback` from ``evaluate_policy``'s locals."""

    velocity_block: slice
    dt: float
    errors: list[float] = field(default_factory=list)
    successes: list[bool] = field(default_factory=list)
    physics_errors: int = 0
    distance: float = 0.0  # m, path of the centre, from the observed speed
    energy: dict[str, float] = field(default_factory=lambda: dict.fromkeys(ENERGY_KEYS, 0.0))

    def callback(self, local: dict, _globals: dict) -> None:
        info, observation = local["info"], local["observations"][local["i"]]
        self.distance += float(np.linalg.norm(observation[self.velocity_block])) * VELOCITY_SCALE * self.dt
        if info.get("physics_error"):  # present only on a failed step
            self.physics_errors += 1
        else:
            self.errors.append(float(info["tracking_error"]))
        for key in ENERGY_KEYS:
            self.energy[key] += float(info[key])
        if local["done"]:
            self.successes.append(bool(info["is_success"]))


def evaluate(robot: str, tuning: str = "improved", episodes: int = EPISODES, seed: int = SEED) -> dict[str, float]:
    """``evaluate_policy`` of the controller on the robot's default task over ``episodes`` seeded
    episodes: mean return, mean and max tracking error (m), success rate, failed physics steps, the
    centre's path (m) and each of :data:`ENERGY_KEYS` per metre (Stable-Baselines3, the ``train`` extra).

    >>> result = evaluate("nominal", episodes=1)  # doctest: +SKIP
    >>> result["success"]  # doctest: +SKIP
    1.0
    """
    from stable_baselines3.common.evaluation import evaluate_policy  # SB3 for the evaluation only
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: Monitor(gym.make(rollbot_gym.ROBOT_IDS[robot]))])
    venv.seed(seed)
    base = cast("RollbotEnv", venv.envs[0].unwrapped)
    policy = controller(venv.envs[0], tuning)
    stats = EpisodeStats(base.observation_structure["centre_velocity"], base.dt)
    # SB3's PolicyPredictor protocol wants a tuple state; the controller's is one array, which evaluate_policy
    # only passes back to it.
    returns, _ = evaluate_policy(
        policy,  # type: ignore[arg-type]
        venv,
        n_eval_episodes=episodes,
        return_episode_rewards=True,
        callback=stats.callback,
    )
    venv.close()
    errors = np.asarray(stats.errors)
    return {
        "return": float(np.mean(returns)),
        "error_mean": float(errors.mean()),
        "error_max": float(errors.max()),
        "success": float(np.mean(stats.successes)),
        "physics_errors": stats.physics_errors,
        "distance": stats.distance,
        **{f"{key}_per_m": value / stats.distance for key, value in stats.energy.items()},
    }


def evaluation(
    episodes: int = EPISODES, seed: int = SEED, robots: Sequence[str] = ROBOTS
) -> dict[tuple[str, str], dict[str, float]]:
    """:func:`evaluate` of every robot under each of :data:`TUNINGS`, by (robot, tuning).

    >>> print(evaluation_text(evaluation(episodes=2), 2, SEED))  # doctest: +SKIP
    """
    return {(robot, tuning): evaluate(robot, tuning, episodes, seed) for robot in robots for tuning in TUNINGS}
