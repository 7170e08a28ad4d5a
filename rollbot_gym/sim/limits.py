"""The grades a robot can hold and climb, from statics over every orientation of its frame.

On a grade ``theta`` the shell touches the ground ``R sin(theta)`` uphill of its centre (horizontally),
and a robot at rest must have its centre of mass on the vertical through that point. The shell's own
mass sits at its centre, so the masses (and the VSS robot's spring bases) must carry the whole moment::

    sum_j m_j r_j . u  =  M R sin(theta)          (M the robot's mass, u the horizontal uphill direction)

with ``r_j`` each point's position from the centre. The points slide on their spokes, so their
*reach* along ``u``, the most of ``sum_j m_j r_j . u`` in a given orientation, is a linear programme
that splits by spoke (:func:`spoke_reach`): each mass within its setpoint range, and where a spring
ties it to a base, the base within its range, the spring no shorter than the servo's minimum and
both motors' static forces (eqs. 3.21, 3.22 with ``qddot = 0``) within their limits. The holding limit
in that orientation is ``asin(reach / (M R))``.

Rolling at the line task's pace asks for more: accelerating at ``a`` up the grade (or braking at ``a``
coming down it) adds ``I_c a / (g R)`` (eqs. 5.6-5.7, ``I_c`` about the contact point), so the climbing
limit at the task's peak acceleration is ``asin((reach - I_c a / (g R)) / (M R))``. A line passes
through the orientations of a whole turn of the shell, so a robot can follow *every* line up to the
least of these over all orientations; the best orientation bounds what any line can do.

:func:`grade_limits` samples orientations and returns :class:`GradeLimits`; the holding check in
simulation (``tests/sim/test_limits.py``) holds the masses at the computed configuration just under
and just over the limit of one orientation.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from rollbot_gym.model.analytic import SPOKE_AXES, contact_inertia
from rollbot_gym.model.params import RobotParams
from rollbot_gym.sim.servo import MIN_SPRING_LENGTH, SetpointServo
from rollbot_gym.sim.tasks import LineTask

# The line task's peak acceleration: the quintic's 10 / sqrt(3) L / T^2 at its longest, fastest draw.
LINE_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0) * LineTask.length_range[1] / LineTask.duration_range[0] ** 2


@dataclass(frozen=True)
class SpokeLimits:
    """What bounds one spoke's points (m, N): the mass's and the base's ranges (equal bounds: a fixed
    base), the spring (stiffness, free length, shortest length), the motors' force limits."""

    mass: float
    base_mass: float
    mass_range: tuple[float, float]
    base_range: tuple[float, float]
    stiffness: float
    free_length: float
    min_length: float
    mass_force: float
    base_force: float

    @classmethod
    def of(cls, params: RobotParams, servo: SetpointServo) -> SpokeLimits:
        """The limits of a robot's spokes: its servo's setpoint ranges and force limits."""
        low, high = servo.setpoint_low, servo.setpoint_high
        force = np.abs(servo.force_limit).min(axis=1)
        moving = params.moving_spring_bases
        base = (float(low[4]), float(high[4])) if moving else (params.spring_base_home,) * 2
        return cls(
            mass=params.mass,
            base_mass=params.spring_base_mass,
            mass_range=(float(low[0]), float(high[0])),
            base_range=base,
            stiffness=params.spring_stiffness if params.has_springs else 0.0,
            free_length=params.spring_free_length,
            min_length=MIN_SPRING_LENGTH if moving else -np.inf,
            mass_force=float(force[0]),
            base_force=float(force[4]) if moving else np.inf,
        )

    def constraints(self, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``A x <= b`` over ``x = (q, q_s)`` for spokes whose weight along them is ``load``
        (``m g (p . up)`` per unit mass, m/s^2, ``(n,)``): ``A`` ``(J, 2)``, ``b`` ``(n, J)``."""
        ones = np.ones_like(load)
        rows = [((1.0, 0.0), self.mass_range[1] * ones), ((-1.0, 0.0), -self.mass_range[0] * ones)]
        rows += [((0.0, 1.0), self.base_range[1] * ones), ((0.0, -1.0), -self.base_range[0] * ones)]
        if np.isfinite(self.min_length):
            rows.append(((-1.0, 1.0), -self.min_length * ones))  # q_s <= q - min_length
        k, free = self.stiffness, self.free_length
        if k > 0.0:
            # The mass motor's m g (p . up) + k (q - q_s - l_s) within +-F; the base motor's
            # m_s g (p . up) - k (q - q_s - l_s) within +-F_s.
            weight, base_weight = self.mass * load, self.base_mass * load
            rows += [((k, -k), self.mass_force - weight + k * free), ((-k, k), self.mass_force + weight - k * free)]
            if np.isfinite(self.base_force):
                rows += [((-k, k), self.base_force - base_weight - k * free)]
                rows += [((k, -k), self.base_force + base_weight + k * free)]
        return np.array([row[0] for row in rows]), np.stack([row[1] for row in rows], axis=-1)


def spoke_reach(limits: SpokeLimits, along: np.ndarray, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(reach, points)``: the most of ``along (m q + m_s q_s)`` (kg m) over one spoke's feasible
    ``(q, q_s)``, and where it is reached, ``(n, 2)``, for spokes at ``along = p . u`` and weight
    ``load = g (p . up)``, ``(n,)`` each: the two-variable programme solved at its vertices."""
    a, b = limits.constraints(load)
    reach = np.full(len(along), -np.inf)
    points = np.full((len(along), 2), np.nan)
    weights = np.array([limits.mass, limits.base_mass])
    for i, j in itertools.combinations(range(len(a)), 2):
        pair = a[[i, j]]
        if abs(np.linalg.det(pair)) < 1e-12:
            continue
        vertex = np.linalg.solve(pair, b[:, [i, j]].T).T  # (n, 2)
        feasible = np.all(vertex @ a.T <= b + 1e-9, axis=1)
        value = along * (vertex @ weights)
        better = feasible & (value > reach)
        reach = np.where(better, value, reach)
        points[better] = vertex[better]
    return reach, points


def reach(limits: SpokeLimits, rotations: np.ndarray, uphill: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(reach, configuration)``: the points' most moment along the horizontal unit ``uphill``
    ``(n, 3)`` (world) for shells at ``rotations`` ``(n, 3, 3)`` (shell frame -> world), kg m, and the
    ``(q, q_s)`` of each spoke that reaches it, ``(n, 4, 2)``."""
    along = np.einsum("nji,nj->ni", rotations, uphill) @ SPOKE_AXES.T  # p_i . u, (n, 4)
    load = 9.81 * rotations[:, 2, :] @ SPOKE_AXES.T  # g p_i . up
    total = np.zeros(len(rotations))
    configuration = np.empty((len(rotations), 4, 2))
    for i in range(4):
        value, configuration[:, i] = spoke_reach(limits, along[:, i], load[:, i])
        total += value
    return total, configuration


def random_rotations(count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` rotation matrices uniform over SO(3) (normalised Gaussian quaternions), ``(count, 3, 3)``."""
    quat = rng.normal(size=(count, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    out = np.empty((count, 9))
    for k in range(count):
        mujoco.mju_quat2Mat(out[k], quat[k])
    return out.reshape(count, 3, 3)


@dataclass(frozen=True)
class GradeLimits:
    """A robot's limits in degrees, over the sampled orientations: holding at rest (least, median,
    most) and climbing at the line task's peak acceleration (least, most), with the reach behind them."""

    robot_mass: float  # kg
    shell_radius: float  # m
    reach_least: float  # kg m
    reach_median: float
    reach_most: float
    line_acceleration: float  # m/s^2
    acceleration_moment: float  # kg m: I_c a / (g R)

    def grade(self, moment: float) -> float:
        """The grade (deg) whose holding takes ``moment`` (kg m) of the points."""
        return math.degrees(math.asin(min(1.0, max(-1.0, moment / (self.robot_mass * self.shell_radius)))))

    @property
    def hold_least(self) -> float:
        """Held in every orientation: what a robot rolling any line can hold throughout."""
        return self.grade(self.reach_least)

    @property
    def hold_median(self) -> float:
        return self.grade(self.reach_median)

    @property
    def hold_most(self) -> float:
        """Held in the best orientation: no orientation holds more."""
        return self.grade(self.reach_most)

    @property
    def climb_least(self) -> float:
        """Climbed (or descended and braked) at the line's peak acceleration in every orientation."""
        return self.grade(self.reach_least - self.acceleration_moment)

    @property
    def climb_most(self) -> float:
        return self.grade(self.reach_most - self.acceleration_moment)


def grade_limits(env: Any, orientations: int = 20_000, seed: int = 0) -> GradeLimits:
    """The grade limits of the robot of ``env`` (a rollbot env, unwrapped or not), over ``orientations``
    uniformly random orientations and uphill directions (drawn from ``seed``)."""
    base = env.unwrapped
    params: RobotParams = base.params
    limits = SpokeLimits.of(params, base.servo)
    rng = np.random.default_rng(seed)
    rotations = random_rotations(orientations, rng)
    azimuth = rng.uniform(0.0, 2.0 * np.pi, orientations)
    uphill = np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros(orientations)], axis=1)
    moment, _ = reach(limits, rotations, uphill)
    gravity = float(np.linalg.norm(base.model.opt.gravity))
    return GradeLimits(
        robot_mass=params.total_mass,
        shell_radius=params.shell_radius,
        reach_least=float(moment.min()),
        reach_median=float(np.median(moment)),
        reach_most=float(moment.max()),
        line_acceleration=LINE_PEAK_ACCELERATION,
        acceleration_moment=contact_inertia(params) * LINE_PEAK_ACCELERATION / (gravity * params.shell_radius),
    )


DIRECTIONS = 72  # horizontal directions in which a line's check compares the moment asked for with the reach


def line_limit(
    env: Any, rotation: np.ndarray, uphill: np.ndarray, goal: np.ndarray, duration: float, samples: int = 60
) -> float:
    """The steepest grade (deg) on which one line of the line task can be followed, by statics.

    The shell starts at ``rotation`` (shell frame -> world) and rolls without slipping to ``goal``
    (m, from the start, horizontal) on the task's quintic in ``duration`` (s), on a ground rising
    along the horizontal unit ``uphill``. At each of ``samples`` instants the points must give the
    moment ``M R sin(theta) u + I_c a(t) / (g R)`` (``a`` the reference's acceleration): it must lie
    in the set of horizontal moments they reach in that instant's orientation, tested against the
    reach in :data:`DIRECTIONS` directions. The moment is linear in ``sin(theta)``, so the limit is
    the least, over instants and directions, of what each leaves for the grade. Quasi-static: the
    feedback that keeps the shell on the reference asks for more on top.
    """
    base = env.unwrapped
    params: RobotParams = base.params
    limits = SpokeLimits.of(params, base.servo)
    radius, gravity = params.shell_radius, float(np.linalg.norm(base.model.opt.gravity))
    length = float(np.linalg.norm(goal))
    heading = np.append(np.asarray(goal, dtype=float) / length, 0.0)
    tau = np.linspace(0.0, 1.0, samples)
    travelled = length * (tau**3 * (10 - 15 * tau + 6 * tau**2))
    acceleration = length / duration**2 * 60 * tau * (1 - tau) * (1 - 2 * tau)
    # Rolling on: the shell turns about the horizontal z x heading by the distance over R.
    axis = np.cross([0.0, 0.0, 1.0], heading)
    turns = np.empty((samples, 3, 3))
    for k, angle in enumerate(travelled / radius):
        quat = np.empty(4)
        mujoco.mju_axisAngle2Quat(quat, axis, angle)
        turn = np.empty(9)
        mujoco.mju_quat2Mat(turn, quat)
        turns[k] = turn.reshape(3, 3) @ rotation
    angles = 2.0 * np.pi * np.arange(DIRECTIONS) / DIRECTIONS
    directions = np.stack([np.cos(angles), np.sin(angles), np.zeros(DIRECTIONS)], axis=1)
    support, _ = reach(limits, np.repeat(turns, DIRECTIONS, axis=0), np.tile(directions, (samples, 1)))
    support = support.reshape(samples, DIRECTIONS)
    # Asked for: sin(theta) A + B(t), with A = M R u and B = I_c a(t) / (g R) along the heading.
    per_grade = params.total_mass * radius * (directions @ np.append(np.asarray(uphill, dtype=float)[:2], 0.0))
    inertial = contact_inertia(params) / (gravity * radius) * acceleration[:, None] * (directions @ heading)[None, :]
    room = support - inertial  # what each instant and direction leaves for the grade
    if np.any(room < 0.0):
        return 0.0  # not even the flat line
    ratios = np.where(per_grade[None, :] > 1e-12, room / np.maximum(per_grade[None, :], 1e-12), np.inf)
    return math.degrees(math.asin(min(1.0, float(ratios.min()))))
