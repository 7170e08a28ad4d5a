"""The package's old flat module paths, kept importable after the move into layers (0.3.0).

``import rollbot_gym.shaping`` (or a sidecar or hyperparameter file naming
``rollbot_gym.shaping.VecHoldingCost``) still works: the old name is an alias of the module at its
new path, the same module object, with a ``DeprecationWarning``. :func:`current_path` maps a dotted
name the way a sidecar loader needs it, without the warning.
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
    "policies": "training",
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
MOVED = {f"rollbot_gym.{name}": f"rollbot_gym.{layer}.{name}" for name, layer in LAYERS.items()}


def current_path(dotted: str) -> str:
    """``"rollbot_gym.shaping.VecHoldingCost"`` -> ``"rollbot_gym.training.shaping.VecHoldingCost"``;
    any other name as given."""
    module, _, rest = dotted.partition(".")
    if module != "rollbot_gym" or not rest:
        return dotted
    name, _, tail = rest.partition(".")
    old = f"rollbot_gym.{name}"
    return f"{MOVED[old]}.{tail}".rstrip(".") if old in MOVED else dotted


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
