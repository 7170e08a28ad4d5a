"""Coercion of public inputs: each function returns a value in its canonical type or refuses it.

Every public argument and reset option goes through one of these (:mod:`rollbot_gym.sim.config` for the
constructor's arguments, :mod:`rollbot_gym.sim.tasks` for reset options). A value of the wrong kind
raises ``TypeError``, one out of its range ``ValueError``; both messages name the argument and quote
the bad value. Numbers are never parsed from strings here: command lines parse them
(:func:`rollbot_gym.training.hyperparams.parse_env_kwargs`), so a string where a number goes is a caller's bug.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from typing import Any

import numpy as np


def _described(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def number(name: str, value: Any, low: float = -math.inf, high: float = math.inf, *, open_low: bool = False) -> float:
    """``value`` as a finite float in ``[low, high]`` (``(low, high]`` with ``open_low``).

    Accepts Python and numpy integers and floats (and 0-d numeric arrays); refuses booleans and strings.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {_described(value)}")
    result = float(value)
    if not math.isfinite(result):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if (result <= low if open_low else result < low) or result > high:
        bounds = [f"{'>' if open_low else '>='} {low:g}"] if math.isfinite(low) else []
        bounds += [f"<= {high:g}"] if math.isfinite(high) else []
        raise ValueError(f"{name} must be {' and '.join(bounds)}, got {value!r}")
    return result


def integer(name: str, value: Any, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``; a float is accepted only if it is a whole number."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be an integer, got {_described(value)}")
    if not float(value).is_integer():
        raise ValueError(f"{name} must be an integer, got {value!r}")
    result = int(value)
    if (low is not None and result < low) or (high is not None and result > high):
        bounds = " and ".join(f"{op} {bound}" for op, bound in ((">=", low), ("<=", high)) if bound is not None)
        raise ValueError(f"{name} must be an integer {bounds}, got {value!r}")
    return result


def flag(name: str, value: Any) -> bool:
    """``value`` as a bool: only ``True``/``False`` (numpy's too); ``"no"`` is not ``False``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {_described(value)}")
    return bool(value)


def choice(name: str, value: Any, options: Collection[str]) -> str:
    """``value`` if it is one of the strings ``options``."""
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"unknown {name} {value!r}; expected one of {tuple(options)}")
    return str(value)


def planar(name: str, value: Any, max_norm: float) -> np.ndarray:
    """``value`` as a finite ``(2,)`` float array no longer than ``max_norm``."""
    try:
        vector = np.array(value, dtype=float)  # a copy: the caller may reuse its array
    except (TypeError, ValueError):
        vector = None
    if vector is None or vector.shape != (2,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be a finite (x, y) pair in metres, got {value!r}")
    if np.hypot(*vector) > max_norm:
        raise ValueError(f"{name} must be within {max_norm:g} m of the start, got {value!r}")
    return vector


def keys(name: str, mapping: Any, allowed: Collection[str], elsewhere: Mapping[str, str] | None = None) -> dict:
    """``mapping`` (``None``: empty) as a dict whose keys are all in ``allowed``.

    ``elsewhere`` maps keys that belong to another owner (e.g. another task) to that owner's name,
    for a message that says where the key would have been understood.
    """
    if mapping is None:
        return {}
    if not isinstance(mapping, Mapping):
        raise TypeError(f"{name} must be a dict or None, got {_described(mapping)}")
    unknown = [key for key in mapping if key not in allowed]
    if unknown:
        where = [f"{key!r} is an option of {elsewhere[key]}" for key in unknown if elsewhere and key in elsewhere]
        hint = f" ({'; '.join(where)})" if where else ""
        raise ValueError(f"unknown {name} {sorted(map(str, unknown))}{hint}; expected keys among {sorted(allowed)}")
    return dict(mapping)
