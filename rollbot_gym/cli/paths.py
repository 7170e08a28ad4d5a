"""Where the commands find their inputs when none is named: the working directory, then the package.

Nothing here looks into a repository checkout: a wheel installed into another project finds the
hyperparameter files it ships (``rollbot_gym/hyperparams/``, copies of ``baselines/*.yml`` made by
the build, ``pyproject.toml``), and the agents of the folder it is run from.
"""

from __future__ import annotations

from pathlib import Path

from rollbot_gym.policies import AGENTS_DIR

BASELINES = Path("baselines")  # relative: the working directory's
AGENTS = AGENTS_DIR  # baselines/agents, relative: the working directory's
SHIPPED_HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams"


def hyperparameter_file(algo: str) -> Path:
    """``baselines/<algo>.yml`` of the working directory where it exists, else the package's copy."""
    local = BASELINES / f"{algo}.yml"
    if local.is_file():
        return local
    shipped = SHIPPED_HYPERPARAMS / f"{algo}.yml"
    if shipped.is_file():
        return shipped
    raise FileNotFoundError(f"no hyperparameter file {local} in {Path.cwd()}, nor {shipped} in the package; "
                            "name one with --conf FILE")


def agents_folder() -> Path | None:
    """``baselines/agents`` of the working directory, where it exists (agents are not in the wheel)."""
    return AGENTS if AGENTS.is_dir() else None
