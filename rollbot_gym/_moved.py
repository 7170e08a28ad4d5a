"""The package's old module paths, kept importable after the moves: the flat paths of 0.2 (moved into
layers in 0.3.0) and the modules of 0.3 that moved into :mod:`rollbot_gym.agents` (0.4.0).

``import rollbot_gym.shaping`` (or a sidecar or hyperparameter file naming
``rollbot_gym.shaping.VecHoldingCost``) still works: the old name is an alias of the module at its
new path, the same module object, with a ``DeprecationWarning``. :func:`current_path` maps a dotted
name the way a sidecar loader needs it, without the warning. The files this repository ships name
the current paths (``tests/agents/test_shipped_sidecars.py`` loads them with this module disabled);
the aliases go in 0.5.0 (CHANGELOG.md).

``rollbot_gym.policies`` and ``rollbot_gym.training.policies`` have no alias: their names went to
several modules of :mod:`rollbot_gym.agents`.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from types import ModuleType

# old module name (under rollbot_gym.) -> the layer it moved to
LAYERS = {
    "params": "model",
    "analytic": "model",
    "robots": "model",
    "checks": "sim",
    "tasks": "sim",
    "rewards": "sim",
    "energy": "sim",
    "servo": "sim",
    "observation": "sim",
    "config": "sim",
    "core": "sim",
    "markers": "envs",
    "controllers": "control",
    "tracking_floor": "control",
    "metrics": "training",
    "callbacks": "training",
    "shaping": "training",
    "wrappers": "training",
    "sbx_algos": "training",
    "rllib": "training",
    "video": "tools",
    "viewer": "tools",
    "readme": "tools",
    "validation": "studies",
    "validation_plots": "studies",
}
# modules of 0.3 -> where 0.4 put them
MOVED_AGAIN = {
    "rollbot_gym.training.metrics": "rollbot_gym.agents.episodes",
    "rollbot_gym.training.wrappers": "rollbot_gym.agents.residual",
}
MOVED = {
    f"rollbot_gym.{name}": MOVED_AGAIN.get(f"rollbot_gym.{layer}.{name}", f"rollbot_gym.{layer}.{name}")
    for name, layer in LAYERS.items()
} | MOVED_AGAIN


def current_path(dotted: str) -> str:
    """``"rollbot_gym.shaping.VecHoldingCost"`` -> ``"rollbot_gym.training.shaping.VecHoldingCost"``,
    ``"rollbot_gym.training.wrappers.ResidualOnController"`` ->
    ``"rollbot_gym.agents.residual.ResidualOnController"``; any other name as given."""
    parts = dotted.split(".")
    for end in range(len(parts), 0, -1):  # the longest module path that moved
        old = ".".join(parts[:end])
        if old in MOVED:
            return ".".join([MOVED[old], *parts[end:]])
    return dotted


class _Aliases(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module name and loads it as the module at its new path."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        warnings.warn(
            f"{spec.name} moved to {MOVED[spec.name]}; the old name is an alias that a later release may drop",
            DeprecationWarning,
            stacklevel=2,
        )
        return importlib.import_module(MOVED[spec.name])

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the module at the new path is already imported."""


def install() -> None:
    """Put the alias finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, _Aliases) for finder in sys.meta_path):
        sys.meta_path.append(_Aliases())
