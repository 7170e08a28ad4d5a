"""The inner loop: from normalised actions to setpoints, and from setpoints to actuator commands.

Each mass (and spring base) is driven by a force-limited linear motor under a PD position loop
with model feed-forward, the report's computed-torque loop of eq. 5.1:

    F = F_model + kp (q_set - q) - kv qdot,   clipped to the actuator's force range,

where ``F_model`` is the actuator force of eqs. 3.19/3.21 (3.22 for spring bases) that holds the
point still on its spoke in the shell's current motion: gravity, the spring, and the inertial load
of the shell's rotation and acceleration. The PD part runs inside MuJoCo (a ``position`` actuator
with ``kp``, ``kv`` and ``forcerange`` from the MJCF) at every physics step; ``F_model`` enters as a
shift of the servo's setpoint, ``ctrl = q_set + F_model / kp``, refreshed once per control step
from the state at its start.

Actions map affinely onto setpoints: ``q_set = home + span * a`` for ``a`` in ``[-1, 1]``, with
``span`` leaving a margin to the joint range (see :class:`SetpointServo`). On the VSS robot a
spring-base setpoint is also kept at least ``min_spring_length`` below its mass's setpoint, since
the base and the mass share the spoke. With ``base_action="extension"`` a spring-base action sets
the spring's extension instead, ``q_s = q_set,mass - l_s - span_x * a``, with
``span_x = EXTENSION_LOAD * m / k`` (at most the base's span): the spring force a base action asks
for, relative to its mass's setpoint, so that carrying a spoke's load is a function of the tilt
alone and not of the mass's own setpoint.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

from rollbot_gym.model import analytic
from rollbot_gym.model.analytic import rotation_into
from rollbot_gym.model.params import RobotParams
from rollbot_gym.model.robots import RobotLayout

MASS_MARGIN = 0.02  # m kept between the setpoint range and the mass joint's limits
BASE_MARGIN = 0.01  # m, the same for spring bases
MIN_SPRING_LENGTH = 0.02  # m
# base_action="extension": the spring-base action sets the spring's extension x = q_set - q_s - l_s,
# a = +-1 at +-EXTENSION_LOAD / k: the force of two masses' weight, so the optimum x = G / k of a
# spoke's load G lies near a = (p . up) / 2 whatever the stiffness.
BASE_ACTIONS = ("position", "extension")
EXTENSION_LOAD = 2.0 * 9.81  # N per kg of moving mass


class SetpointServo:
    """Action -> setpoint -> ``ctrl`` for one robot model (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, params: RobotParams, layout: RobotLayout, base_action: str = "position"):
        self.params = params
        self.layout = layout
        self.moving_bases = layout.base_qpos.size > 0
        self.actuators = layout.actuators
        self.kp = model.actuator_gainprm[self.actuators, 0].copy()
        self.kv = -model.actuator_biasprm[self.actuators, 2].copy()
        self.force_limit = model.actuator_forcerange[self.actuators].copy()
        homes = [params.mass_home] * 4 + [params.spring_base_home] * (4 if self.moving_bases else 0)
        self.home = np.array(homes)
        joints = model.actuator_trnid[self.actuators, 0]
        low, high = model.jnt_range[joints].T
        margin = np.where(np.arange(len(joints)) < 4, MASS_MARGIN, BASE_MARGIN)
        self.span = np.minimum(self.home - low, high - self.home) - margin
        if np.any(self.span <= 0):
            raise ValueError(
                f"home positions {self.home} leave no setpoint range inside the joint ranges {model.jnt_range[joints]}"
            )
        self.base_action = base_action
        # m of spring extension per unit of base action; 0: base actions are positions
        self.extension_span = 0.0
        if base_action == "extension":
            if not (self.moving_bases and params.spring_stiffness > 0):
                raise ValueError("base_action='extension' needs driven spring bases and springs (the VSS robot)")
            self.extension_span = float(
                min(EXTENSION_LOAD * params.mass / params.spring_stiffness, np.min(self.span[4:]))
            )
        # What the compiled step reads, packed into few arrays (each argument of a compiled call costs).
        # The points the actuators hold: the masses, then (VSS) the spring bases on the same spokes.
        n_bases = layout.base_qpos.size
        axes = np.concatenate([analytic.SPOKE_AXES, analytic.SPOKE_AXES[:n_bases]])
        point_mass = np.array([params.mass] * 4 + [params.spring_base_mass] * n_bases)
        self._points = np.ascontiguousarray(layout.spoke_qpos, dtype=np.int64)
        self._shell = np.array(
            [layout.shell_quat.start, layout.shell_linear_velocity.start, layout.shell_angular_velocity.start],
            dtype=np.int64,
        )
        self._table = np.column_stack([axes, point_mass, self.home, self.span, 1.0 / self.kp])
        self._constants = np.array(
            [
                *params.gravity,
                float(params.has_springs),
                params.spring_stiffness,
                params.spring_base_home,
                params.spring_free_length,
                MIN_SPRING_LENGTH,
                float(self.moving_bases),
                self.extension_span,
            ]
        )

    @property
    def setpoint_low(self) -> np.ndarray:
        return self.home - self.span

    @property
    def setpoint_high(self) -> np.ndarray:
        return self.home + self.span

    def setpoints(self, action: np.ndarray) -> np.ndarray:
        """Setpoints (m) of actions already checked and clipped to ``[-1, 1]``, shape ``(..., nu)``."""
        setpoint = self.home + self.span * action
        if self.moving_bases:
            if self.extension_span:
                bases = setpoint[..., :4] - self.params.spring_free_length - self.extension_span * action[..., 4:]
                setpoint[..., 4:] = np.clip(bases, self.setpoint_low[4:], self.setpoint_high[4:])
            setpoint[..., 4:] = np.minimum(setpoint[..., 4:], setpoint[..., :4] - MIN_SPRING_LENGTH)
        return setpoint

    def action_of(self, setpoint: np.ndarray) -> np.ndarray:
        """The action whose setpoints are ``setpoint`` (m), clipped to ``[-1, 1]``."""
        setpoint = np.asarray(setpoint, dtype=float)
        action = (setpoint - self.home) / self.span
        if self.extension_span:
            extension = setpoint[..., :4] - setpoint[..., 4:] - self.params.spring_free_length
            action[..., 4:] = extension / self.extension_span
        return np.clip(action, -1.0, 1.0)

    def feedforward(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """``F_model`` of every actuator, eqs. 3.19/3.21/3.22 (N), shape ``(..., nu)``.

        From the state (``qpos``, ``qvel``, shape ``(..., nq)``, ``(..., nv)``) and the shell's
        acceleration in the last physics step (``qacc``): :func:`analytic.spoke_loads` in the
        shell frame for the masses and spring bases at once, plus the springs' pull.
        """
        qpos, qvel, qacc = (np.asarray(x, dtype=float) for x in (qpos, qvel, qacc))
        lead = qpos.shape[:-1]
        q, v, a = (x.reshape(-1, x.shape[-1]) for x in (qpos, qvel, qacc))
        actions = np.zeros((len(q), len(self.home)))
        force = _commands(actions, q, v, a, self._points, self._shell, self._table, self._constants)[2]
        return force.reshape(lead + (-1,))

    def commands(self, actions: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray):
        """``(setpoints, ctrl)`` of checked actions ``(n, nu)`` in states ``(n, nq)``, ``(n, nv)``:
        :meth:`setpoints`, and the servo commands that track them with feed-forward,
        ``q_set + F_model / kp`` (:meth:`feedforward`)."""
        setpoint, ctrl, _ = _commands(
            actions, qpos, qvel, qacc, self._points, self._shell, self._table, self._constants
        )
        return setpoint, ctrl


@numba.njit(cache=True)
def _commands(actions, qpos, qvel, qacc, points, shell, table, constants):
    """Setpoints, ``ctrl`` and ``F_model`` of a batch, ``(n, nu)`` each: :meth:`SetpointServo.setpoints`
    and :meth:`SetpointServo.feedforward` in one compiled pass (a robot's step has a few dozen
    numbers, so numpy's per-call cost would dominate). ``table`` columns: spoke axis (3), point
    mass, home, span, 1/kp; ``constants``: gravity (3), has springs, stiffness, base home, spring
    free length, minimum spring length, moving bases, extension span (0: base actions are positions)."""
    n, nu = actions.shape
    quat, linear, angular = shell[0], shell[1], shell[2]
    has_springs, stiffness, base_home = constants[3] > 0.0, constants[4], constants[5]
    free_length, min_length, moving_bases = constants[6], constants[7], constants[8] > 0.0
    extension_span = constants[9]
    setpoint, ctrl, force = np.empty((n, nu)), np.empty((n, nu)), np.empty((n, nu))
    rotation = np.empty((3, 3))
    shell_force = np.empty(3)
    for robot in range(n):
        rotation_into(qpos[robot, quat : quat + 4], rotation)  # shell frame -> world
        # a_c - g in the shell frame, R^T (a_c - g); the free joint's angular velocity is in {C}.
        for j in range(3):
            shell_force[j] = (
                (qacc[robot, linear] - constants[0]) * rotation[0, j]
                + (qacc[robot, linear + 1] - constants[1]) * rotation[1, j]
                + (qacc[robot, linear + 2] - constants[2]) * rotation[2, j]
            )
        wx, wy, wz = qvel[robot, angular], qvel[robot, angular + 1], qvel[robot, angular + 2]
        speed2 = wx * wx + wy * wy + wz * wz
        for p in range(nu):  # analytic.spoke_loads: F = m (p . (a_c - g) - q (|w|^2 - (p . w)^2))
            along = shell_force[0] * table[p, 0] + shell_force[1] * table[p, 1] + shell_force[2] * table[p, 2]
            spin = wx * table[p, 0] + wy * table[p, 1] + wz * table[p, 2]
            force[robot, p] = table[p, 3] * (along - qpos[robot, points[p]] * (speed2 - spin * spin))
            setpoint[robot, p] = table[p, 4] + table[p, 5] * actions[robot, p]
        if has_springs:  # the spring pulls its mass in and (VSS) its base out: k (q - q_s - l_s)
            for i in range(4):
                base = qpos[robot, points[4 + i]] if moving_bases else base_home
                spring = stiffness * (qpos[robot, points[i]] - base - free_length)
                force[robot, i] += spring
                if moving_bases:
                    force[robot, 4 + i] -= spring
        if moving_bases:  # a base stays min_length below its mass
            for i in range(4):
                if extension_span > 0.0:  # the action is the spring's extension, within the base's range
                    base = setpoint[robot, i] - free_length - extension_span * actions[robot, 4 + i]
                    low, high = table[4 + i, 4] - table[4 + i, 5], table[4 + i, 4] + table[4 + i, 5]
                    setpoint[robot, 4 + i] = min(max(base, low), high)
                setpoint[robot, 4 + i] = min(setpoint[robot, 4 + i], setpoint[robot, i] - min_length)
        for p in range(nu):
            ctrl[robot, p] = setpoint[robot, p] + force[robot, p] * table[p, 6]
    return setpoint, ctrl, force
