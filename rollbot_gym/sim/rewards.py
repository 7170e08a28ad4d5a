"""The reward: tracking of the task's reference against the energy the actuators draw.

Every term is a weight times a physical quantity, so the weights carry the units and the terms
add up to the reward. Each works elementwise on arrays (a batch of robots) or on floats:

====================  ====================================================  ==========
``reward_tracking``   ``tracking_weight * exp(-(e / s)^2)``, ``e`` the       1
                      centre's distance from the reference (m), ``s`` the
                      task's kernel width: precise, but flat past ~2 s
``reward_distance``   ``-distance_weight * e``: a slope everywhere, which    1/m
                      tells a robot a metre off which way to go
``reward_velocity``   ``-velocity_weight * |v_ref - v|``, the centre's       s/m
                      planar velocity error (m/s): rolling with the
                      reference before the position error builds up
``reward_energy``     ``-energy_weight * E``, the energy (J) the env's       1/J
                      energy model charged this control step
====================  ====================================================  ==========

:data:`REWARD_V0` is the first release's reward (kernel and energy alone); :data:`REWARD_V1`
the one standard algorithms learn from (``docs/results/learning.md`` has the comparison).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

REWARD_TERMS = ("reward_tracking", "reward_distance", "reward_velocity", "reward_energy")


@dataclass(frozen=True)
class RewardWeights:
    """The weights of :func:`reward_terms`, each ``>= 0``."""

    tracking: float  # of the kernel, per step
    distance: float  # per metre of tracking error, per step
    velocity: float  # per m/s of velocity error, per step
    energy: float  # per joule

    def __post_init__(self):
        for name in ("tracking", "distance", "velocity", "energy"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.integer, np.floating)) or not np.isfinite(value) or value < 0:
                raise ValueError(f"{name}_weight must be a finite number >= 0, got {value!r}")


REWARD_V0 = {"tracking_weight": 1.0, "distance_weight": 0.0, "velocity_weight": 0.0, "energy_weight": 10.0}
REWARD_V1 = {"tracking_weight": 1.0, "distance_weight": 2.0, "velocity_weight": 1.0, "energy_weight": 1.0}


def reward_terms(
    error: np.ndarray, velocity_error: np.ndarray, energy: np.ndarray, scale: float, weights: RewardWeights
) -> dict[str, np.ndarray]:
    """The reward's terms (see the module table) for tracking error ``error`` (m), velocity error
    ``velocity_error`` (m/s), step energy ``energy`` (J) and kernel width ``scale`` (m)."""
    values = term_values(
        error, velocity_error, energy, scale, weights.tracking, weights.distance, weights.velocity, weights.energy
    )
    return dict(zip(REWARD_TERMS, values, strict=True))


@numba.njit(cache=True)
def term_values(error, velocity_error, energy, scale, tracking, distance, velocity, energy_weight):
    """:func:`reward_terms` as a tuple in :data:`REWARD_TERMS` order, on floats or arrays alike
    (compiled: the envs' step calls it per robot from compiled code)."""
    return (
        tracking * np.exp(error * error * (-1.0 / scale**2)),
        -distance * error,
        -velocity * velocity_error,
        -energy_weight * energy,
    )
