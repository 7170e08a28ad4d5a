"""Where the VSS robot's spring bases go while the masses steer: the schedules ``home`` (the
report's: bases at home), ``share`` (each spoke's static load split between its two motors) and
``support`` (the spring carries the spoke's load), and which suits a robot (:func:`default_spring_bases`).
Derived, with what each was measured to do, in ``docs/theory/controller.md``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np

from rollbot_gym.model.analytic import SPOKE_AXES, spoke_loads
from rollbot_gym.model.params import RobotParams
from rollbot_gym.sim.servo import MIN_SPRING_LENGTH

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

SPRING_BASE_SCHEDULES = ("home", "share", "support")  # VSS bases: at home (the report), share or carry loads
SPRING_FEEDFORWARDS = ("measured", "target")
# N/m: from here on a direct-drive spring carries half a spoke's weight within the bases' travel
# (the energy study's k >= 50 N/m), so the default schedule of such bases is "share".
SHARING_STIFFNESS = 50.0


def load_sharing_bases(q: np.ndarray, up: np.ndarray, params: RobotParams) -> np.ndarray:
    """Spring-base positions that split each spoke's static load equally between its two motors.

    With spring force ``s_i = k (q_i - q_s,i - l_s)`` on the VSS robot, the mass motor carries
    ``G_i + s_i`` and the base motor ``G_s,i - s_i`` (eqs. 3.21, 3.22), where ``G = m g (p_i . up)``
    is the static weight along the spoke. Copper loss grows as the square of each force, so the
    spring force ``s_i = (G_s,i - G_i) / 2`` minimises it: both motors then carry half the total,
    and the copper loss of holding falls to about half that of one motor alone. Returns
    ``q_s,i = q_i - l_s - s_i / k`` (m); the servo clips it to the bases' range. ``q``: ``(..., 4)``
    mass positions; ``up``: ``(..., 3)`` the world's vertical in the shell frame.
    """
    weight_along = -params.gravity[2] * (np.asarray(up) @ SPOKE_AXES.T)
    spring = (params.spring_base_mass - params.mass) * weight_along / 2.0
    return q - params.spring_free_length - spring / params.spring_stiffness


def supporting_bases(
    q: np.ndarray,
    specific_force: np.ndarray,
    omega: np.ndarray,
    params: RobotParams,
    low: np.ndarray,
    high: np.ndarray,
    fraction: float = 1.0,
) -> np.ndarray:
    """Spring-base positions at which each spring carries its spoke's whole load (schedule ``support``),
    or the ``fraction`` of it given.

    The mass motor carries ``F_i = G_i + k (q_i - q_s,i - l_s)`` (eq. 3.21), with the spoke's load
    on a mass held on it (eqs. 3.9, 3.12 with ``qddot = 0``, :func:`~rollbot_gym.model.analytic.spoke_loads`) ::

        G_i = m (p_i . (a_c - g) - q_i (|omega|^2 - (p_i . omega)^2)).

    ``F_i = 0`` at ``q_s,i = q_i - l_s + G_i / k``; the base actuator then carries
    ``F_s,i = G_s,i + G_i`` (eq. 3.22), which a self-locking drive holds without power. Each base
    is kept within its travel ``[low, high]`` (m) and ``MIN_SPRING_LENGTH`` below its mass, as
    the servo would; where that clips, the spring carries what it can and the mass motor the rest,
    ``k`` times the clipped distance. ``q``: ``(..., 4)`` mass positions; ``specific_force``:
    ``a_c - g`` in {C}, ``(..., 3)``; ``omega``: the shell's angular velocity in {C}, ``(..., 3)``.
    """
    load = fraction * spoke_loads(params.mass, specific_force, omega, q)
    base = q - params.spring_free_length + load / params.spring_stiffness
    return np.clip(base, low, np.minimum(high, q - MIN_SPRING_LENGTH))


def default_spring_bases(env: Any) -> str:
    """The spring-base schedule that suits the robot of ``env`` (a rollbot env, unwrapped or not):
    ``support`` on self-locking base drives, which hold a load for free; ``share`` on direct-drive
    bases whose springs can carry a load (:data:`SHARING_STIFFNESS` or stiffer); ``home`` where the
    bases do not move or the springs carry next to nothing (the report's 7.5 N/m)."""
    base = cast("RollbotEnv", env.unwrapped)
    params = base.params
    if not (params.moving_spring_bases and params.spring_stiffness > 0):
        return "home"
    if base.base_drive == "self_locking":
        return "support"
    return "share" if params.spring_stiffness >= SHARING_STIFFNESS else "home"
