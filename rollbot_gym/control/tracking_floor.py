"""The least tracking error any controller can reach from an episode's first state.

The masses steer the shell by the moment of their weight about the contact point, and push it
back as they move. Linearised about rest, rolling without slip on a level floor, the angular
momentum about the contact point (the report's 5.6 with the masses' own motion, see
:func:`rollbot_gym.control.laws.reaction_free_errors`) gives for the shell centre's horizontal
position ``x``

    I_c x'' = g R M - R^2 M'',

with ``M`` the horizontal first moment about the shell centre of everything inside the shell
(``sum m_b (r_b - r_shell)``, the masses and, on the VSS robot, the spring bases), ``R`` the shell's
radius and ``I_c`` the robot's inertia about the horizontal axis through the contact point. With
``u = (R^2 / I_c) M`` and ``tau = sqrt(R / g)`` (0.17 s: the non-minimum-phase zero), the point
``x~ = x + u`` obeys ``x~'' = u / tau^2``.

The floor. Let ``e = x - x_ref`` be the tracking error and ``z = (e + u) + tau (e + u)'``. Then
``z' = (z - e) / tau - tau a_ref``, an unstable mode that any run ending at rest on its reference
must cancel, so

    z(0) - tau int_0^inf exp(-s/tau) a_ref(s) ds = int_0^inf exp(-s/tau) e(s) ds / tau,

and the right side is at most ``max |e|``. Whatever the controller does, the tracking error
reaches the norm of the left side, :func:`tracking_floor`. An episode that starts at rest on its
reference has ``z(0) = u(0)``: a robot whose masses' moment is off centre at the start
(randomised masses, ``randomize=True``; the reset noise) must let the shell stray by about
``(R^2 / I_c) |M(0)|``, and no controller can hide it. The reference's own term is the price of
starting the line at rest: the shell cannot lean into the line before it starts.

What it holds against, line by line and beside the ``adaptive`` controller's error, is the table of
``rollbot-gym tracking-floor`` in ``docs/results/controller.md`` ("The least any controller can
do"); ``tests/control/test_tracking_floor.py`` checks that the controller told the true bias from
the first step lies between the floor and a bounded multiple of it. The bound is reached only by an
error that jumps to it at the start and stays there; the masses' servos, which lag their setpoints,
cannot shift their moment that fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import gymnasium as gym
import mujoco
import numpy as np

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


def internal_moment(model: mujoco.MjModel, data: mujoco.MjData, shell_body: int) -> np.ndarray:
    """``sum m_b (r_b - r_shell)`` (kg m, world axes, ``(3,)``) over every body but the world and the
    shell: the first moment of the masses (and spring bases) about the shell's centre of mass."""
    inside = np.array([b for b in range(1, model.nbody) if b != shell_body])
    return model.body_mass[inside] @ (data.xipos[inside] - data.xipos[shell_body])


def contact_inertia_about(model: mujoco.MjModel, data: mujoco.MjData, point: np.ndarray, axis: np.ndarray) -> float:
    """The whole robot's moment of inertia (kg m^2) about the line through ``point`` along the unit
    vector ``axis`` (world axes), from each body's inertia and centre of mass as MuJoCo holds them."""
    total = 0.0
    for body in range(1, model.nbody):
        frame = data.ximat[body].reshape(3, 3)
        along = frame.T @ axis  # the axis in the body's principal frame
        arm = data.xipos[body] - point
        total += along @ (model.body_inertia[body] * along) + model.body_mass[body] * (arm @ arm - (arm @ axis) ** 2)
    return float(total)


def reaction_shift(env: gym.Env) -> np.ndarray:
    """``u = (R^2 / I_c) M`` (m, world axes, ``(2,)``) in ``env``'s present state: how far ``x~ = x + u``
    is ahead of the shell centre, with ``I_c`` about the horizontal axis normal to ``M``."""
    core = cast("RollbotEnv", env.unwrapped)
    model, data, shell = core.model, core.data, core.layout.shell_body
    radius = float(core.params.shell_radius)
    moment = internal_moment(model, data, shell)[:2]
    axis = np.zeros(3)
    if moment.any():  # the axis the moment's weight turns the robot about: horizontal, normal to M
        axis[:2] = np.array([-moment[1], moment[0]]) / np.linalg.norm(moment)
    else:
        axis[0] = 1.0
    contact = data.xipos[shell] - np.array([0.0, 0.0, radius])
    return radius**2 * moment / contact_inertia_about(model, data, contact, axis)


def tracking_floor(env: gym.Env) -> float:
    """The least maximum tracking error (m) any controller can reach in the episode ``env`` has just
    begun (call it right after ``reset``, the robot at rest), from the bound of the module docstring:
    ``|u(0) + e(0) + tau e'(0) - tau int exp(-s/tau) a_ref(s) ds|`` with the reference's acceleration
    as the task tabulates it (trapezoid rule over its control steps)."""
    core = cast("RollbotEnv", env.unwrapped)
    data, reference = core.data, core.task.reference
    if reference is None:
        raise ValueError("tracking_floor needs an episode: call env.reset() first")
    if np.abs(data.qvel).max() > 1e-9:
        raise ValueError("tracking_floor needs the robot at rest, as reset() leaves it: call it before step()")
    tau = np.sqrt(core.params.shell_radius / -core.model.opt.gravity[2])
    error = data.xipos[core.layout.shell_body][:2] - reference.position[0]
    error_rate = -reference.velocity[0]  # the robot at rest
    time = np.arange(len(reference.acceleration)) * reference.dt
    lead = tau * np.trapezoid(np.exp(-time / tau)[:, None] * reference.acceleration, time, axis=0)
    return float(np.linalg.norm(reaction_shift(env) + error + tau * error_rate - lead))
