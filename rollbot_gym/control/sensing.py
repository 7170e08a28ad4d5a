"""What the centre-of-mass-shift controller reads from an observation, and what it estimates over an episode.

:func:`read_observation` turns the env's scaled observation blocks back into SI quantities in the
shell frame {C}. :func:`estimate` is the controller's memory from one control step to the next
(:data:`STATE`): the bias of the masses' centre that the robot's true masses give, and on terrain a
grade's pull. A sphere's orientation alone does not show the grade it stands on, so both are
measured from how the shell accelerates under the offset the masses make.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rollbot_gym.control.laws import offset_for_acceleration
from rollbot_gym.sim.observation import (
    ACCELERATION_SCALE,
    ANGULAR_VELOCITY_SCALE,
    POSITION_SCALE,
    SPOKE_SPEED_SCALE,
    VELOCITY_SCALE,
)

if TYPE_CHECKING:
    from rollbot_gym.control.tunings import Tuning
    from rollbot_gym.model.params import RobotParams
    from rollbot_gym.sim.servo import SetpointServo

# The controller's memory per robot, in {C}: the bias estimate (m), and from the last observation
# the reaction-free point's velocity (m/s), the masses' centre (m), the angular velocity (rad/s), the
# number of observations before this one in the episode (0: it starts), the masses' first positions (m)
# and the estimate of a grade's pull as the offset that balances it (m, fixed in the world).
STATE: dict[str, slice | int] = {
    "bias": slice(0, 3),
    "velocity": slice(3, 6),
    "offset": slice(6, 9),
    "omega": slice(9, 12),
    "seen": 12,
    "start": slice(13, 17),
    "grade": slice(17, 20),
}
STATE_SIZE = 20
MAX_BIAS = 0.015  # m: the bias estimate is held to this (the masses' +-10 % give up to about 8 mm)
MAX_GRADE_OFFSET = 0.1  # m: the grade estimate's offset is held to this (about 8.6 deg; no robot holds half)


def horizontal(vector: np.ndarray, up: np.ndarray) -> np.ndarray:
    """``vector`` without its component along the unit vector ``up``, shape ``(..., 3)``."""
    return vector - np.sum(vector * up, axis=-1, keepdims=True) * up


def _turned(vector: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """A world-fixed ``vector`` in {C}, ``dt`` later, the shell turning at ``omega`` (rad/s, {C}) meanwhile:
    rotated by ``-omega dt`` (Rodrigues), shapes ``(..., 3)``."""
    angle = np.linalg.norm(omega, axis=-1, keepdims=True) * dt
    axis = -omega / np.maximum(np.linalg.norm(omega, axis=-1, keepdims=True), 1e-12)
    along = np.sum(axis * vector, axis=-1, keepdims=True)
    return vector * np.cos(angle) + np.cross(axis, vector) * np.sin(angle) + axis * along * (1.0 - np.cos(angle))


def _capped(vector: np.ndarray, most: float) -> np.ndarray:
    """``vector`` ``(..., 3)`` shortened, direction kept, to at most ``most``."""
    norm = np.linalg.norm(vector, axis=-1, keepdims=True)
    return vector * np.minimum(1.0, most / np.maximum(norm, 1e-12))


@dataclass(frozen=True)
class Observation:
    """The observation blocks the controller reads, unscaled to SI, in {C}."""

    up: np.ndarray
    omega: np.ndarray
    velocity: np.ndarray  # horizontal part of the centre's velocity
    q: np.ndarray
    qdot: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    reference_acceleration: np.ndarray
    preview: np.ndarray  # (..., n, 3); n = 0 for a fixed reference point
    extension: np.ndarray | None  # (..., 4) the springs' q - q_s - l_s, VSS robot only
    bases: np.ndarray | None = None  # (..., 4) spring-base positions q_s (m), VSS robot only
    bases_rate: np.ndarray | None = None  # (..., 4) their speeds (m/s)


def read_observation(
    observation: np.ndarray, structure: dict[str, slice], servo: SetpointServo, spring_free_length: float
) -> Observation:
    """The blocks of ``observation`` ``(..., n)``, laid out as ``structure`` (the env's
    ``observation_structure``), in SI; positions from ``servo``'s home and span."""
    block = {name: observation[..., sl] for name, sl in structure.items()}
    lead = observation.shape[:-1]
    up = -block["gravity"]
    q = servo.home[:4] + servo.span[:4] * block["mass_position"]
    moving = "spring_base_position" in block
    bases = servo.home[4:] + servo.span[4:] * block["spring_base_position"] if moving else None
    return Observation(
        up=up,
        omega=block["angular_velocity"] * ANGULAR_VELOCITY_SCALE,
        velocity=horizontal(block["centre_velocity"] * VELOCITY_SCALE, up),
        q=q,
        qdot=block["mass_velocity"] * SPOKE_SPEED_SCALE,
        position_error=block["position_error"] * POSITION_SCALE,
        velocity_error=block["velocity_error"] * VELOCITY_SCALE,
        reference_acceleration=block["reference_acceleration"] * ACCELERATION_SCALE
        if "reference_acceleration" in block
        else np.zeros(lead + (3,)),
        preview=(block["preview"] * POSITION_SCALE).reshape(lead + (-1, 3))
        if "preview" in block
        else np.zeros(lead + (0, 3)),
        extension=q - bases - spring_free_length if moving else None,
        bases=bases,
        bases_rate=block["spring_base_velocity"] * SPOKE_SPEED_SCALE if moving else None,
    )


def estimate(
    state: np.ndarray,
    obs: Observation,
    offset: np.ndarray,
    offset_rate: np.ndarray,
    tuning: Tuning,
    params: RobotParams,
    inertia: float,
    dt: float,
) -> np.ndarray:
    """The memory after this observation: the bias of the masses' centre, estimated from the
    reaction-free point's acceleration over the last control step (``dt``, s), and this step's numbers.

    ``offset``, ``offset_rate``: the masses' centre and its rate now (m, m/s, horizontal, {C});
    ``inertia``: the contact inertia (kg m^2, eq. 5.6). In the model of
    :func:`~rollbot_gym.control.laws.reaction_free_errors`, ``x~'' = (d + b) / k`` with ``b`` what the
    masses' centre is off the one their nominal masses give (fixed in the shell, like the masses).
    The velocity of ``x~`` at the last observation, turned into this one's frame, gives the
    step's mean ``x~''``; less the mean offset ``d``, it measures ``b``. The steps of the first
    ``bias_settle`` are left out, those up to ``bias_hold`` averaged, and a first-order filter of
    ``bias_time`` follows the later ones in {C}. Its horizontal part is what the step measured.

    With ``grade_time`` the measurement is split between that bias and a grade's pull, the offset
    ``g`` that the shell's weight on a grade is worth (``M R sin(theta) / 4 m`` downhill), which is
    fixed in the world: ``x~'' = (d + b + g) / k``. ``g`` is turned with the shell between steps,
    takes the held measurement (a robot at rest cannot tell the two apart, and on terrain the grade
    is the larger) and follows the innovation over ``grade_time``; ``b`` follows it over the slower
    ``bias_time``, so that what turns with the shell ends in ``b`` and what stays in the world in ``g``.
    """
    t = tuning
    if t.bias_time == 0.0:
        return state
    c = 4.0 * params.mass * params.shell_radius**2 / inertia
    velocity = obs.velocity + c * offset_rate
    omega = (obs.omega + state[..., STATE["omega"]]) / 2.0
    before = _turned(state[..., STATE["velocity"]], omega, dt)
    mean_offset = (offset + _turned(state[..., STATE["offset"]], omega, dt)) / 2.0
    measured = offset_for_acceleration((velocity - before) / dt, inertia, params) - mean_offset
    bias = state[..., STATE["bias"]]
    grade = _turned(state[..., STATE["grade"]], omega, dt) if t.grade_time else state[..., STATE["grade"]]
    count = state[..., STATE["seen"], None] - round(t.bias_settle / dt)  # this measurement's number, from 1
    held = count * dt <= t.bias_hold - t.bias_settle + 1e-9
    mean = np.where(held, 1.0 / np.maximum(count, 1.0), 0.0)
    innovation = horizontal(measured - bias - grade, obs.up)
    if t.grade_time:
        grade = grade + np.where(count >= 1.0, np.maximum(dt / (t.grade_time + dt), mean), 0.0) * innovation
        bias = bias + np.where((count >= 1.0) & ~held, dt / (t.bias_time + dt), 0.0) * innovation
    else:
        bias = bias + np.where(count >= 1.0, np.maximum(dt / (t.bias_time + dt), mean), 0.0) * innovation
    new = np.empty_like(state)
    new[..., STATE["bias"]] = _capped(bias, MAX_BIAS)
    new[..., STATE["velocity"]] = velocity
    new[..., STATE["offset"]] = offset
    new[..., STATE["omega"]] = obs.omega
    new[..., STATE["seen"]] = state[..., STATE["seen"]] + 1.0
    new[..., STATE["start"]] = state[..., STATE["start"]]
    new[..., STATE["grade"]] = _capped(grade, MAX_GRADE_OFFSET)
    return new
