"""The report's validation experiments (sec. 4.3) as data: each imposes cosine profiles on the masses
(and the spring bases) of the robots it applies to (:data:`EXPERIMENTS`); :func:`reference` is the
profiles' position, velocity and acceleration at a time. :mod:`rollbot_gym.studies.validation` runs them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CosineProfile:
    """Acceleration ``A cos(2 pi t / T)`` from rest at ``q0``: ``q = q0 + A/w^2 (1 - cos w t)``."""

    amplitude: float  # A, m/s^2
    period: float  # T, s

    def __call__(self, t: np.ndarray, q0: float):
        w = 2.0 * np.pi / self.period
        return (
            q0 + self.amplitude / w**2 * (1.0 - np.cos(w * t)),
            self.amplitude / w * np.sin(w * t),
            self.amplitude * np.cos(w * t),
        )


@dataclass(frozen=True)
class Experiment:
    """One of the report's experiments: profiles per spoke (0-based) for masses and spring bases."""

    name: str
    robots: tuple[str, ...]
    masses: dict[int, CosineProfile]
    bases: dict[int, CosineProfile] = field(default_factory=dict)
    description: str = ""


# Sec. 4.3 in SI (the report's accelerations are in mm/s^2: 40 -> 0.04 m/s^2 and so on).
_EXP1 = {1: CosineProfile(0.04, 5.0)}
_EXP2 = {
    1: CosineProfile(0.04, 5.0),
    2: CosineProfile(0.04, 5.0),
    0: CosineProfile(0.02, 10.0),
    3: CosineProfile(0.02, 10.0),
}
EXPERIMENTS = {
    "exp1": Experiment("exp1", ("nominal", "spring"), _EXP1, description="mass 2: 0.04 cos(2 pi t/5)"),
    "exp2": Experiment(
        "exp2",
        ("nominal", "spring"),
        _EXP2,
        description="masses 2, 3: 0.04 cos(2 pi t/5); masses 1, 4: 0.02 cos(2 pi t/10)",
    ),
    "vss1": Experiment(
        "vss1",
        ("vss",),
        _EXP1,
        {1: CosineProfile(-0.005, 10.0)},
        description="exp1 + spring base 2: -0.005 cos(2 pi t/10)",
    ),
    "vss2": Experiment(
        "vss2",
        ("vss",),
        _EXP2,
        {
            0: CosineProfile(-0.005, 10.0),
            1: CosineProfile(-0.005, 10.0),
            3: CosineProfile(-0.005, 10.0),
            2: CosineProfile(0.005, 5.0),
        },
        description="exp2 + spring bases 1, 2, 4: -0.005 cos(2 pi t/10); base 3: 0.005 cos(2 pi t/5)",
    ),
}


def reference(profiles: dict[int, CosineProfile], home: float, t: np.ndarray | float):
    """Reference q, qdot, qddot of the four spokes at times ``t``, shape ``t.shape + (4,)``."""
    t = np.asarray(t, dtype=float)
    out = [np.full(t.shape + (4,), home), np.zeros(t.shape + (4,)), np.zeros(t.shape + (4,))]
    for spoke, profile in profiles.items():
        for series, value in zip(out, profile(t, home), strict=True):
            series[..., spoke] = value
    return out
