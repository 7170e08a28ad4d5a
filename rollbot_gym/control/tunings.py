"""The controller's tunings: its gains and options (:class:`Tuning`) and the named sets of them
(:data:`TUNINGS`), with which of them suits a robot's ground (:func:`default_tuning`). How each was
tuned, and what it was measured to do: ``docs/theory/controller.md``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


@dataclass(frozen=True)
class Tuning:
    """Gains and options of the controller (:class:`~rollbot_gym.control.controllers.ComShiftController`)."""

    kp: float  # s^-2, position gain of eq. 5.11
    kd: float  # s^-1, velocity gain of eq. 5.11
    reaction: bool  # outer loop on the reaction-free point x + c d, jerk and snap from the preview
    lead: bool  # lead the setpoints by the servo's lag
    bias_time: float = 0.0  # s, time constant of the estimate of the masses' centre bias; 0: none
    bias_settle: float = 0.0  # s, measurements ignored at an episode's start (the shell settling on the floor)
    # s, the masses held where they start; the estimate is the mean of what it measured till then
    bias_hold: float = 0.0
    grade_time: float = 0.0  # s, time constant of the estimate of a grade's pull (fixed in the world); 0: none
    reach: bool = False  # the masses' whole reach (control.allocation), not the steering law's sphere
    # The target feed-forward's extension held within this share of the measured one; None: as asked.
    target_band: float | None = None


# The slope tuning's band on the target feed-forward's extension, relative to the measured one (the
# servos settle within 20 % of the target for a stiffness 20 % off, inside it). The flat tunings have
# none: on the validation lines the band raised the randomised robot's worst line and largest error
# (docs/theory/controller.md).
TARGET_BAND = 0.25

TUNINGS = {
    "report": Tuning(kp=1.0, kd=2.0, reaction=False, lead=False),
    "improved": Tuning(kp=9.0, kd=6.0, reaction=True, lead=True),
    "adaptive": Tuning(kp=9.0, kd=6.0, reaction=True, lead=True, bias_time=0.3, bias_settle=0.02, bias_hold=0.04),
    "slope": Tuning(
        kp=9.0,
        kd=6.0,
        reaction=True,
        lead=True,
        bias_time=2.0,
        bias_settle=0.02,
        bias_hold=0.04,
        grade_time=0.3,
        reach=True,
        target_band=TARGET_BAND,
    ),
}


def default_tuning(env: Any) -> str:
    """The tuning that suits the ground of ``env`` (a rollbot env, unwrapped or not): ``slope`` on a
    terrain env (:mod:`rollbot_gym.sim.terrain`), ``adaptive`` on flat ground."""
    return "adaptive" if cast("RollbotEnv", env.unwrapped).terrain.flat else "slope"
