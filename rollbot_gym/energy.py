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

:data:`MOTOR_CONSTANT` is representative of a small DC motor (0.1 N m/sqrt(W)) on a 10 mm
pulley: holding a 1 kg mass against gravity (9.81 N) costs about 1 W of copper loss.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MOTOR_CONSTANT = 10.0  # N/sqrt(W)
ENERGY_MODELS = ("positive_work", "absolute_work", "electrical")


@dataclass(frozen=True)
class StepEnergy:
    """Energy figures of one control step (J), summed over actuators and physics steps.

    Each field has the leading (batch) shape of the inputs of :func:`step_energy`.
    """

    work_net: np.ndarray  # signed mechanical work
    work_positive: np.ndarray  # sum of max(P, 0) dt
    work_absolute: np.ndarray  # sum of |P| dt
    joule_loss: np.ndarray  # sum of F^2 / K_m^2 dt
    electrical: np.ndarray  # sum of max(P + F^2/K_m^2, 0) dt

    def charged(self, model: str) -> np.ndarray:
        """The energy an energy model charges for this step (see :data:`ENERGY_MODELS`)."""
        if model == "positive_work":
            return self.work_positive
        if model == "absolute_work":
            return self.work_absolute
        if model == "electrical":
            return self.electrical
        raise ValueError(f"unknown energy model {model!r}; expected one of {ENERGY_MODELS}")


def step_power(force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Average power of each physics step, ``F_k (qdot_k + qdot_k+1) / 2``, shape ``(n, nu)``.

    ``force``: ``(n, nu)``, the force applied during each of ``n`` physics steps; ``velocity``:
    ``(n + 1, nu)``, the joint speeds at the start of the first step and the end of each step.
    """
    return force * 0.5 * (velocity[..., :-1, :] + velocity[..., 1:, :])


def step_energy(
    force: np.ndarray, velocity: np.ndarray, timestep: float, motor_constant: float = MOTOR_CONSTANT
) -> StepEnergy:
    """Energy of one control step from its physics steps' forces and speeds (as :func:`step_power`).

    Inputs may carry leading batch dimensions, ``(..., n, nu)`` and ``(..., n + 1, nu)``.
    """
    power = step_power(force, velocity)
    joule = force * force * (1.0 / motor_constant**2)
    axes = (-2, -1)
    net = power.sum(axis=axes) * timestep
    positive = np.maximum(power, 0.0).sum(axis=axes) * timestep
    return StepEnergy(
        work_net=net,
        work_positive=positive,
        work_absolute=2.0 * positive - net,  # |P| = 2 max(P, 0) - P
        joule_loss=joule.sum(axis=axes) * timestep,
        electrical=np.maximum(power + joule, 0.0).sum(axis=axes) * timestep,
    )
