"""The ``controller`` kind of policy spec: the centre-of-mass-shift controller of
:mod:`rollbot_gym.control.controllers`, with its settings read from the spec."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym

from rollbot_gym.agents.errors import PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec, register_loader
from rollbot_gym.control.controllers import ComShiftController

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

FIELDS = ("tuning", "spring_bases", "support_fraction", "spring_feedforward")  # ComShiftController's, in order


def controller_fields(argument: str) -> tuple[str, ...]:
    """``TUNING[,BASES[,FRACTION[,FEEDFORWARD]]]`` as its fields, as written (an empty one takes the
    default); ``ValueError`` for more fields or a fraction that is no number."""
    fields = argument.split(",") if argument else []
    if len(fields) > len(FIELDS):
        raise ValueError(f"the controller spec takes at most TUNING,BASES,FRACTION,FEEDFORWARD, got {argument!r}")
    if len(fields) > 2 and fields[2]:
        try:
            float(fields[2])
        except ValueError:
            raise ValueError(f"the controller's support fraction must be a number, got {fields[2]!r}") from None
    return tuple(fields)


def load_controller(spec: PolicySpec, env: gym.Env) -> ComShiftController:
    """``controller[:TUNING[,BASES[,FRACTION[,FEEDFORWARD]]]]``: the centre-of-mass-shift controller.

    ``TUNING`` is ``adaptive`` (default), ``improved`` or ``report``; ``BASES`` the VSS spring-base
    schedule, ``home``, ``share`` or ``support`` (the last two unavailable on robots without
    moving, stiff spring bases; default: the one that suits the robot,
    :func:`~rollbot_gym.control.schedules.default_spring_bases`); ``FRACTION`` the
    ``support_fraction`` of ``support`` (default 1); ``FEEDFORWARD`` the ``spring_feedforward``,
    ``measured`` or ``target`` (default: ``target`` where the bases are scheduled). A field left
    out or empty takes ``ComShiftController``'s default: ``controller:adaptive,share,,target``;
    plain ``controller`` is ``ComShiftController(env)``, every default for the env it runs on.
    What a built controller runs is its ``tuning_name`` and ``spring_bases``
    (:func:`controller_settings`).
    """
    tuning, bases, fraction, feedforward = spec.fields + ("",) * (len(FIELDS) - len(spec.fields))
    params = cast("RollbotEnv", env.unwrapped).params
    if bases in ("share", "support") and not (params.moving_spring_bases and params.spring_stiffness > 0):
        raise PolicyUnavailable(f"the {bases!r} spring-base schedule needs the VSS robot with stiff springs")
    kwargs: dict[str, Any] = {name: value for name, value in zip(FIELDS, spec.fields, strict=False) if value}
    if fraction:
        kwargs["support_fraction"] = float(fraction)
    return ComShiftController(env, **kwargs)


def controller_settings(policy: Any) -> dict[str, Any] | None:
    """What a controller policy runs, where it says: ``{"tuning": ..., "spring_bases": ...}`` (a
    value None where the policy does not name it); None for a policy that is no controller."""
    bases = getattr(policy, "spring_bases", None)
    tuning = getattr(policy, "tuning_name", None)
    if bases is None and tuning is None:
        return None
    return {"tuning": tuning, "spring_bases": bases}


def same_controller(a: Any, b: Any) -> bool:
    """Whether two policies are the same controller (type, tuning, schedule, fraction, feed-forward)."""
    names = ("tuning", "tuning_name", "spring_bases", "support_fraction", "spring_feedforward")
    return (
        type(a) is type(b)
        and controller_settings(a) is not None
        and all(getattr(a, name, None) == getattr(b, name, None) for name in names)
    )


register_loader("controller", load_controller, controller_fields)
