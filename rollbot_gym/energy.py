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


def self_locking_energy(work_positive: np.ndarray, work_net: np.ndarray, efficiency: float) -> np.ndarray:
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
        # Per physics step and actuator: 2 P (the sum of the step's end speeds), and F^2. Each measure
        # is then summed over the physics steps, and over each group of actuators (masses, bases) at
        # once by one product with the group matrix: few, whole-array numpy calls, since a control
        # step has only a few dozen numbers and each call costs about a microsecond.
        power2 = force * (velocity[..., :-1, :] + velocity[..., 1:, :])
        joule = force * force
        measures = [power2, np.maximum(power2, 0.0), joule]
        scales = [0.5 * timestep, 0.5 * timestep, timestep / self.motor_constant**2]
        if self.model == "electrical":
            measures.append(np.maximum(power2 * 0.5 + joule * (1.0 / self.motor_constant**2), 0.0))
            scales.append(timestep)
        groups = _GROUPS[: force.shape[-1]]
        # (measure, ..., group): group 0 the masses, 1 the bases, 2 all actuators. (np.array, not
        # np.stack: the same array at a fraction of the call's cost.)
        sums = np.array(measures).sum(axis=-2) @ groups
        sums *= np.array(scales).reshape((-1,) + (1,) * (sums.ndim - 1))
        net, positive, copper = sums[0], sums[1], sums[2]
        if self.model == "positive_work":
            charged = positive
        elif self.model == "absolute_work":
            charged = 2.0 * positive - net  # |P| = 2 max(P, 0) - P, summed per group
        else:
            charged = sums[3]
        if self.base_drive == "self_locking":
            bases = self_locking_energy(positive[..., 1], net[..., 1], self.base_efficiency)
            joule_loss = copper[..., 0]  # the screws' motors are not charged copper loss
        else:
            bases = charged[..., 1]
            joule_loss = copper[..., 2]
        return ChargedEnergy(
            work_net=net[..., 2],
            work_positive=positive[..., 2],
            joule_loss=joule_loss,
            masses=charged[..., 0],
            bases=bases,
        )


# Columns: the mass motors, the spring-base drives, all actuators; a row per actuator (at most 8).
_GROUPS = np.array([[1.0, 0.0, 1.0]] * MASS_ACTUATORS + [[0.0, 1.0, 1.0]] * MASS_ACTUATORS)
