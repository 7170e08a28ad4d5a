"""The compiled arithmetic of a control step that :class:`~rollbot_gym.sim.core.RobotCore` runs.

A robot's step has a few dozen numbers, where numpy's cost per call, not the arithmetic, would set
the speed (``docs/results/speed.md``); so these run under numba (``cache=True``: compiled once per
machine, then loaded). Each loops over the batch's leading axis, so N robots in one batch and N
batches of one compute the same operations in the same order.
"""

from __future__ import annotations

import numba
import numpy as np

from rollbot_gym.sim.rewards import REWARD_TERMS, term_values

# The per-step numbers of info, in the rows of step_numbers' array (RobotCore.evaluate's).
STEP_FIELDS = (
    "tracking_error",
    "work_net",
    "work_positive",
    "joule_loss",
    "energy",
    "energy_masses",
    "energy_bases",
    "spring_energy",
    "potential_energy",
    *REWARD_TERMS,
)


@numba.njit(cache=True)
def clipped(actions):
    """``(actions clipped to [-1, 1], all finite)`` of a flat array."""
    out = np.empty_like(actions)
    finite = True
    for i in range(len(actions)):
        a = actions[i]
        finite &= np.isfinite(a)
        out[i] = min(max(a, -1.0), 1.0)
    return out, finite


NO_PLANES = np.zeros((0, 4))  # flat ground: the centre's height is qpos's z


@numba.njit(cache=True)
def diverged(qpos, qvel, spin, spoke_dofs, bounds, planes):
    """:meth:`~rollbot_gym.sim.core.RobotCore.diverged`; ``bounds`` the squared angular speed, spoke speed and height
    bounds; ``planes`` ``(n, 4)`` the ground's tangent planes, or none on flat ground. Each test is
    written as what a fine state satisfies, so that a NaN fails it."""
    n = len(qpos)
    out = np.empty(n, dtype=np.bool_)
    for robot in range(n):
        w = qvel[robot, spin : spin + 3]
        fine = w[0] * w[0] + w[1] * w[1] + w[2] * w[2] < bounds[0]
        for dof in spoke_dofs:
            fine &= abs(qvel[robot, dof]) < bounds[1]
        height = qpos[robot, 2]
        if len(planes):
            plane = planes[robot]
            height = plane[0] * qpos[robot, 0] + plane[1] * qpos[robot, 1] + plane[2] * height - plane[3]
        out[robot] = not (fine and height > bounds[2] and height < bounds[3])
    return out


@numba.njit(cache=True)
def mass_heights(qpos, body_mass, quat, points, bodies, axes):
    """``sum m_b z_b`` (kg m) of each robot: the shell at its centre, each point (mass or spring base)
    ``q`` along its spoke's axis ``axes`` from it; ``body_mass`` one row per robot, or one for all."""
    n = len(qpos)
    out = np.empty(n)
    for robot in range(n):
        masses = body_mass[robot if len(body_mass) > 1 else 0]
        w, x, y, z = qpos[robot, quat], qpos[robot, quat + 1], qpos[robot, quat + 2], qpos[robot, quat + 3]
        row = (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))  # R's z row
        centre = qpos[robot, 2]
        total = 0.0
        for b in range(1, len(masses)):  # every body but the world: the shell's and the points'
            total += masses[b]
        moment = total * centre
        for k in range(len(points)):
            along = row[0] * axes[k, 0] + row[1] * axes[k, 1] + row[2] * axes[k, 2]
            moment += masses[bodies[k]] * qpos[robot, points[k]] * along
        out[robot] = moment
    return out


@numba.njit(cache=True)
def _stored_energy(qpos, robot, stiffness, springs, spring_constants):
    """Robot ``robot``'s spring energy, eq. 3.19's potential ``k (q - q_s - l_s)^2 / 2`` summed over
    its springs. ``springs``: the masses' then the bases' ``qpos`` addresses (-1 for a fixed base;
    empty without springs); ``spring_constants``: the fixed base position and the free length;
    ``stiffness`` one per robot, or one for all."""
    k = stiffness[robot if len(stiffness) > 1 else 0]
    stored = 0.0
    for i in range(len(springs) // 2):
        base = qpos[robot, springs[4 + i]] if springs[4 + i] >= 0 else spring_constants[0]
        extension = qpos[robot, springs[i]] - base - spring_constants[1]
        stored += 0.5 * k * extension * extension
    return stored


@numba.njit(cache=True)
def spring_energies(qpos, stiffness, springs, spring_constants):
    """:meth:`~rollbot_gym.sim.core.RobotCore.spring_energy` of a batch (:func:`_stored_energy` per robot)."""
    out = np.empty(len(qpos))
    for robot in range(len(qpos)):
        out[robot] = _stored_energy(qpos, robot, stiffness, springs, spring_constants)
    return out


@numba.njit(cache=True)
def step_numbers(qpos, qvel, rows, energy, stiffness, springs, spring_constants, reward, potential):
    """:meth:`~rollbot_gym.sim.core.RobotCore.evaluate`'s ``(fields, speed)`` from the energy rows of
    :meth:`~rollbot_gym.sim.energy.EnergyMeter.rows`; the springs as :func:`_stored_energy` reads them; ``reward``: the
    kernel width and the four weights; ``potential`` each robot's potential energy gained (J)."""
    n = len(qpos)
    fields = np.empty((len(STEP_FIELDS), n))
    speed = np.empty(n)
    for robot in range(n):
        ex, ey = qpos[robot, 0] - rows[robot, 0, 0], qpos[robot, 1] - rows[robot, 0, 1]
        vx, vy = qvel[robot, 0], qvel[robot, 1]
        ux, uy = rows[robot, 1, 0] - vx, rows[robot, 1, 1] - vy
        error, velocity_error = np.sqrt(ex * ex + ey * ey), np.sqrt(ux * ux + uy * uy)
        speed[robot] = np.sqrt(vx * vx + vy * vy)
        stored = _stored_energy(qpos, robot, stiffness, springs, spring_constants)
        charged = energy[3, robot] + energy[4, robot]
        terms = term_values(error, velocity_error, charged, reward[0], reward[1], reward[2], reward[3], reward[4])
        column = (
            error,
            energy[0, robot],
            energy[1, robot],
            energy[2, robot],
            charged,
            energy[3, robot],
            energy[4, robot],
            stored,
            potential[robot],
            terms[0],
            terms[1],
            terms[2],
            terms[3],
        )
        for row in range(len(column)):
            fields[row, robot] = column[row]
    return fields, speed
