"""Wrapper entries as rl-zoo3's files and the sidecars write them: dotted class names with their
keyword arguments, turned into classes and applied to an env or a ``VecEnv``.

A hyperparameter file's ``env_wrapper`` and ``vec_env_wrapper`` (``"module.Class"``,
``{"module.Class": kwargs}`` or a list of them) and a sidecar's ``wrapper`` (``{class, kwargs}``
or a list of them) name their classes by module path; files of 0.2 and 0.3 name the paths that
moved since, which :func:`rollbot_gym._moved.current_path` maps to where they are now.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any, TypeVar

import gymnasium as gym

from rollbot_gym._moved import current_path

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv

_EnvT = TypeVar("_EnvT", "gym.Env", "VecEnv")  # an env, or SB3's vector env (rl-zoo3's vec_env_wrapper)
WrapperEntries = list[tuple[type, dict[str, Any]]]


def env_wrappers(entry: Any) -> WrapperEntries:
    """rl-zoo3's ``env_wrapper`` (``"module.Class"``, ``{"module.Class": kwargs}`` or a list of them)
    as ``(class, kwargs)`` pairs, in the order they wrap the env."""
    items = entry if isinstance(entry, list) else [entry]
    pairs = []
    for item in items:
        name, kwargs = (item, {}) if isinstance(item, str) else next(iter(item.items()))
        module, _, cls = current_path(name).rpartition(".")  # files of 0.2 and 0.3 name moved paths
        pairs.append((getattr(importlib.import_module(module), cls), dict(kwargs or {})))
    return pairs


def apply_wrappers(env: _EnvT, entries: WrapperEntries) -> _EnvT:
    """``env`` inside each ``(class, kwargs)`` wrapper of :func:`env_wrappers`, innermost first."""
    for cls, kwargs in entries:
        env = cls(env, **kwargs)
    return env


def sidecar_wrappers(wrapper: Any) -> WrapperEntries:
    """A sidecar's ``wrapper`` (null, one ``{class, kwargs}`` or a list of them) as ``(class, kwargs)`` pairs."""
    if not wrapper:
        return []
    items = wrapper if isinstance(wrapper, list) else [wrapper]
    return env_wrappers([{item["class"]: item.get("kwargs") or {}} for item in items])


def wrapper_entry(entries: WrapperEntries) -> Any:
    """``(class, kwargs)`` pairs as a sidecar's ``wrapper``: null, one ``{class, kwargs}``, or a list of them."""
    if not entries:
        return None
    items = [{"class": f"{cls.__module__}.{cls.__qualname__}", "kwargs": kwargs} for cls, kwargs in entries]
    return items[0] if len(items) == 1 else items
