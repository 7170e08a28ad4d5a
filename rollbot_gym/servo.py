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
the base and the mass share the spoke.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rollbot_gym import analytic
from rollbot_gym.analytic import quat_to_rotation
from rollbot_gym.params import RobotParams
from rollbot_gym.robots import RobotLayout

MASS_MARGIN = 0.02  # m kept between the setpoint range and the mass joint's limits
BASE_MARGIN = 0.01  # m, the same for spring bases
MIN_SPRING_LENGTH = 0.02  # m


class SetpointServo:
    """Action -> setpoint -> ``ctrl`` for one robot model (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, params: RobotParams, layout: RobotLayout):
        self.params = params
        self.layout = layout
        self.moving_bases = layout.base_qpos.size > 0
        self.actuators = layout.actuators
        self.kp = model.actuator_gainprm[self.actuators, 0].copy()
        self.kv = -model.actuator_biasprm[self.actuators, 2].copy()
        self.force_limit = model.actuator_forcerange[self.actuators].copy()
        homes = [params.mass_home] * 4 + [params.spring_base_home] * (4 if self.moving_bases else 0)
        self.home = np.array(homes)
        self._gravity = np.asarray(params.gravity, dtype=float)
        self._inverse_kp = 1.0 / self.kp
        self._quat, self._linear = layout.shell_quat, layout.shell_linear_velocity
        self._angular, self._point_qpos = layout.shell_angular_velocity, layout.spoke_qpos
        # The points the actuators hold: the masses, then (VSS) the spring bases on the same spokes.
        n_bases = layout.base_qpos.size
        self._point_axes = np.concatenate([analytic.SPOKE_AXES, analytic.SPOKE_AXES[:n_bases]])
        self._point_mass = np.array([params.mass] * 4 + [params.spring_base_mass] * n_bases)
        joints = model.actuator_trnid[self.actuators, 0]
        low, high = model.jnt_range[joints].T
        margin = np.where(np.arange(len(joints)) < 4, MASS_MARGIN, BASE_MARGIN)
        self.span = np.minimum(self.home - low, high - self.home) - margin
        if np.any(self.span <= 0):
            raise ValueError(
                f"home positions {self.home} leave no setpoint range inside the joint ranges {model.jnt_range[joints]}"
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
            setpoint[..., 4:] = np.minimum(setpoint[..., 4:], setpoint[..., :4] - MIN_SPRING_LENGTH)
        return setpoint

    def action_of(self, setpoint: np.ndarray) -> np.ndarray:
        """The action whose setpoints are ``setpoint`` (m), clipped to ``[-1, 1]``."""
        return np.clip((np.asarray(setpoint) - self.home) / self.span, -1.0, 1.0)

    def feedforward(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """``F_model`` of every actuator, eqs. 3.19/3.21/3.22 (N), shape ``(..., nu)``.

        From the state (``qpos``, ``qvel``, shape ``(..., nq)``, ``(..., nv)``) and the shell's
        acceleration in the last physics step (``qacc``), with :func:`analytic.spoke_loads` in the
        shell frame for the masses and spring bases at once.
        """
        p = self.params
        rotation = quat_to_rotation(qpos[..., self._quat])  # shell frame -> world
        # a_c - g in the shell frame, R^T (a_c - g); the free joint's angular velocity is in {C}.
        specific_force = ((qacc[..., None, self._linear] - self._gravity) @ rotation)[..., 0, :]
        q = qpos[..., self._point_qpos]
        omega = qvel[..., self._angular]
        force = analytic.spoke_loads(self._point_mass, specific_force, omega, q, self._point_axes)
        if p.has_springs:
            base = q[..., 4:] if self.moving_bases else p.spring_base_home
            spring = p.spring_stiffness * analytic.spring_extension(q[..., :4], base, p.spring_free_length)
            force[..., :4] += spring
            if self.moving_bases:
                force[..., 4:] -= spring
        return force

    def ctrl(self, setpoint: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """Servo commands that track ``setpoint`` with feed-forward: ``q_set + F_model / kp``."""
        return setpoint + self.feedforward(qpos, qvel, qacc) * self._inverse_kp
