"""The package's layers import only downwards: each module of a layer imports the package root and
the layers below its own (inside functions too), never one above it, so a layer can be read, used
and tested without those above it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rollbot_gym"
# Lowest first. agents/ sits between the controller and learning: what plays and scores an episode.
LAYERS = ("model", "sim", "envs", "control", "agents", "tools", "training", "studies", "cli")
MODULES = sorted(path for path in PACKAGE.rglob("*.py") if path.relative_to(PACKAGE).parts[0] in LAYERS)


def imported(path: Path) -> set[str]:
    """The ``rollbot_gym`` modules ``path`` imports, absolute, wherever in the file."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return {name for name in names if name.startswith("rollbot_gym.")}


def test_every_module_belongs_to_a_layer():
    tops = {  # folders of modules; a folder of data (the hyperparameter files) holds none
        path.relative_to(PACKAGE).parts[0]
        for path in PACKAGE.iterdir()
        if path.is_dir() and path.name != "__pycache__" and any(path.rglob("*.py"))
    }
    assert tops <= set(LAYERS), sorted(tops - set(LAYERS))
    assert not any((PACKAGE / "hyperparams").rglob("*.py")) and any((PACKAGE / "hyperparams").glob("*.yml"))
    assert len(MODULES) > 60


@pytest.mark.parametrize("path", MODULES, ids=[str(path.relative_to(PACKAGE)) for path in MODULES])
def test_no_import_runs_up_a_layer(path):
    own = LAYERS.index(path.relative_to(PACKAGE).parts[0])
    upward = sorted(
        name for name in imported(path) if name.split(".")[1] in LAYERS and LAYERS.index(name.split(".")[1]) > own
    )
    assert not upward, f"{path.relative_to(PACKAGE)} imports from a layer above its own: {upward}"
