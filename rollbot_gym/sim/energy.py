"""Energy accounting of the actuators, integrated over every physics step.

The actuators are linear motors driving the masses (and, on the VSS robot, the spring bases)
through an ideal transmission. Per actuator, with force ``F`` (N) and joint speed ``qdot`` (m/s):

=====================  ==============================================================
mechanical power       ``P = F qdot`` (W), signed
positive work          ``max(P, 0)``: what a drive without regeneration supplies
Joule (copper) loss    ``F^2 / K_m^2`` with motor constant ``K_m`` (N/sqrt(W))
electrical power       ``max(P + F^2 / K_m^2, 0)``: mechanical plus copper loss drawn from the
                       battery, no regeneration
=====================  ==============================================================

The force of a physics step is held over the step while the velocity changes, so each step's
work is ``F_k (qdot_k + qdot_k+1) / 2 dt`` (the rule that closes MuJoCo's own energy balance);
the clipped measures clip that step's average power per actuator.

An energy model (:data:`ENERGY_MODELS`) charges the mass motors ``max(P, 0)``
(``positive_work``), ``|P|`` (``absolute_work``) or the electrical power (``electrical``). The
spring bases of the VSS robot have one of two drives (:data:`BASE_DRIVES`):

``direct``
    motors like the mass motors, charged by the same energy model: holding a base against its
    spring costs copper loss.
``self_locking``
    a lead screw or worm of efficiency ``eta`` that holds its load without power. Per physics
    step and base, with ``P = F qdot`` on the base's actuator:

    ====================================  ========================
    against the load, ``P > 0``           ``P / eta``
    with the load, ``P < 0``              ``|P| (1/eta - 2)``
    holding, ``P = 0``                    ``0``
    ====================================  ========================

    Nothing is regenerated. For a screw of lead angle ``lambda`` and friction angle ``phi``,
    ``eta = tan(lambda) / tan(lambda + phi)``; lowering with the load still takes
    ``|P| tan(phi - lambda) / tan(lambda)``, which is ``|P| (1/eta - 2)`` to first order in the
    angles. It is positive, and the load cannot back-drive the screw, exactly when
    ``phi > lambda``, i.e. ``eta < 1/2``. This input work is what every energy model charges
    (it is never negative, so regeneration does not arise); the copper loss of the motor
    behind the screw is neglected: through a 2 mm lead at ``eta = 0.3``, 10 N takes 0.011 N m,
    0.01 W of copper loss at a motor constant of 0.1 N m/sqrt(W), and only while the base moves.

The physics is the same under both drives (MuJoCo holds every base with its position servo);
only the accounting differs. Per control step, :class:`EnergyMeter` returns the energy charged
to each group (mass motors, base drives) beside the mechanical work of all actuators.

:data:`MOTOR_CONSTANT` is representative of a small DC motor (0.1 N m/sqrt(W)) on a 10 mm
pulley: holding a 1 kg mass against gravity (9.81 N) costs about 1 W of copper loss.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

MOTOR_CONSTANT = 10.0  # N/sqrt(W)
ENERGY_MODELS = ("positive_work", "absolute_work", "electrical")
BASE_DRIVES = ("direct", "self_locking")
BASE_EFFICIENCY = 0.3  # a typical self-locking lead screw (0.2-0.4)
MASS_ACTUATORS = 4  # actuators 0-3 drive the masses; any after them, the spring bases


def step_power(force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Average power of each physics step, ``F_k (qdot_k + qdot_k+1) / 2``, shape ``(n, nu)``.

    ``force``: ``(n, nu)``, the force applied during each of ``n`` physics steps; ``velocity``:
    ``(n + 1, nu)``, the joint speeds at the start of the first step and the end of each step.
    """
    return force * 0.5 * (velocity[..., :-1, :] + velocity[..., 1:, :])


@numba.njit(cache=True)
def self_locking_energy(
    work_positive: np.ndarray | float, work_net: np.ndarray | float, efficiency: float
) -> np.ndarray | float:
    """Input work (J) of self-locking drives from their mechanical work (see the module docstring).

    ``W+ / eta + W- (1/eta - 2)``, with ``W+`` the work done against the load (``work_positive``)
    and ``W- = W+ - W_net`` the work the load does (``sum max(-P, 0) dt``): each physics step's
    ``P / eta`` or ``|P| (1/eta - 2)`` is linear in its own sign's part, so the sums suffice.
    """
    return work_positive / efficiency + (work_positive - work_net) * (1.0 / efficiency - 2.0)


@dataclass(frozen=True)
class ChargedEnergy:
    """What :class:`EnergyMeter` makes of one control step (J), leading (batch) shape of its inputs."""

    work_net: np.ndarray  # signed mechanical work of all actuators
    work_positive: np.ndarray  # sum of max(P, 0) dt over all actuators
    joule_loss: np.ndarray  # copper loss of the direct-drive motors (the masses', and direct bases')
    masses: np.ndarray  # charged to the mass motors
    bases: np.ndarray  # charged to the spring-base drives (0 without moving bases)

    @property
    def total(self) -> np.ndarray:
        """Everything charged: what the reward's energy term weighs."""
        return self.masses + self.bases


@dataclass(frozen=True)
class EnergyMeter:
    """The energy an energy model and a base drive charge (see the module docstring).

    Actuators ``0 .. MASS_ACTUATORS - 1`` are the mass motors, any others spring-base drives.
    ``base_efficiency`` is read for ``self_locking`` only, and must then lie in ``(0, 0.5)``.
    """

    model: str = "electrical"
    base_drive: str = "direct"
    base_efficiency: float = BASE_EFFICIENCY
    motor_constant: float = MOTOR_CONSTANT

    def __post_init__(self):
        if self.model not in ENERGY_MODELS:
            raise ValueError(f"unknown energy model {self.model!r}; expected one of {ENERGY_MODELS}")
        if self.base_drive not in BASE_DRIVES:
            raise ValueError(f"unknown base_drive {self.base_drive!r}; expected one of {BASE_DRIVES}")
        if self.base_drive == "self_locking" and not 0.0 < self.base_efficiency < 0.5:
            raise ValueError(
                f"base_efficiency of a self-locking drive must lie in (0, 0.5), got {self.base_efficiency!r}"
            )

    def __call__(self, force: np.ndarray, velocity: np.ndarray, timestep: float) -> ChargedEnergy:
        """One control step from its physics steps' forces and speeds (as :func:`step_power`),
        ``(..., n, nu)`` and ``(..., n + 1, nu)``."""
        force, velocity = np.asarray(force, dtype=float), np.asarray(velocity, dtype=float)
        lead, (steps, nu) = force.shape[:-2], force.shape[-2:]
        if velocity.shape != lead + (steps + 1, nu):
            raise ValueError(
                f"velocity must have shape {lead + (steps + 1, nu)} for forces {force.shape}, got {velocity.shape}"
            )
        rows = self.rows(force.reshape(-1, steps, nu), velocity.reshape(-1, steps + 1, nu), timestep)
        return ChargedEnergy(*rows.reshape((5,) + lead))

    def rows(self, force: np.ndarray, velocity: np.ndarray, timestep: float) -> np.ndarray:
        """:meth:`__call__` of a flat batch, ``(n, steps, nu)`` and ``(n, steps + 1, nu)``, as one
        ``(5, n)`` array in :class:`ChargedEnergy`'s field order (the envs' hot path)."""
        return _charge(
            force,
            velocity,
            timestep,
            ENERGY_MODELS.index(self.model),
            self.base_drive == "self_locking",
            self.base_efficiency,
            self.motor_constant,
        )


@numba.njit(cache=True)
def _charge(force, velocity, timestep, model, self_locking, efficiency, motor_constant):
    """The energy of every robot of a batch, rows ``(work_net, work_positive, joule_loss, masses,
    bases)``: one pass over its physics steps and actuators (compiled: a control step has a few
    dozen numbers, and numpy's per-call cost would dominate)."""
    n, steps, nu = force.shape
    out = np.empty((5, n))
    copper_per_force2 = 1.0 / motor_constant**2
    for robot in range(n):
        # Per group (masses, bases): the sums over steps of 2 P, max(2 P, 0), F^2 and max(P + F^2 / K_m^2, 0).
        net = [0.0, 0.0]
        positive = [0.0, 0.0]
        copper = [0.0, 0.0]
        electrical = [0.0, 0.0]
        for k in range(steps):
            for a in range(nu):
                group = 0 if a < MASS_ACTUATORS else 1
                f = force[robot, k, a]
                power2 = f * (velocity[robot, k, a] + velocity[robot, k + 1, a])
                joule = f * f
                net[group] += power2
                positive[group] += max(power2, 0.0)
                copper[group] += joule
                electrical[group] += max(power2 * 0.5 + joule * copper_per_force2, 0.0)
        charged = [0.0, 0.0]
        for group in range(2):
            net[group] *= 0.5 * timestep
            positive[group] *= 0.5 * timestep
            copper[group] *= timestep * copper_per_force2
            electrical[group] *= timestep
            if model == 0:  # positive_work
                charged[group] = positive[group]
            elif model == 1:  # absolute_work: |P| = 2 max(P, 0) - P, summed per group
                charged[group] = 2.0 * positive[group] - net[group]
            else:  # electrical
                charged[group] = electrical[group]
        out[0, robot] = net[0] + net[1]
        out[1, robot] = positive[0] + positive[1]
        out[3, robot] = charged[0]
        if self_locking:
            out[2, robot] = copper[0]  # the screws' motors are not charged copper loss
            out[4, robot] = self_locking_energy(positive[1], net[1], efficiency)
        else:
            out[2, robot] = copper[0] + copper[1]
            out[4, robot] = charged[1]
    return out
