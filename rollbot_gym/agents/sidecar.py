"""Agents' sidecars: the YAML file beside a model that says how to replay it, and the checks that an
agent's files can be used before anything is unpickled.

**Load only agents you trust.** An SB3 ``.zip`` holds pickled objects and a ``VecNormalize``
``.pkl`` is a pickle: loading one runs whatever code its author put in it, as ``pickle`` does. A
sidecar names only files beside it: :func:`read_sidecar` refuses a ``vecnormalize`` or ``curve``
entry that resolves outside the sidecar's folder (an absolute path, ``..``, a link out of it).

An agent file that cannot be used at all raises :class:`~rollbot_gym.agents.errors.AgentFileError`,
a ``ValueError`` whose message is one line: the file's path and what is wrong with it (not a zip
file, a sidecar of invalid YAML or an unknown env ID, its statistics file missing, a missing or
unknown algorithm). :func:`check_agent` finds all of these without loading a pickle; an observation
shape that the agent's own env does not have is found when it loads
(:func:`rollbot_gym.agents.sb3.load_agent`).

A training run writes the sidecar from its experiment (:class:`rollbot_gym.training.experiment.Experiment`):
the keys of :data:`SIDECAR_KEYS` are what a replay needs, the others what reproduces the run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from rollbot_gym.agents.errors import AgentFileError
from rollbot_gym.agents.saved import check_algorithm, saved_algorithm

AGENTS_DIR = Path("baselines/agents")
SIDECAR_SUFFIX = ".yml"
SIDECAR_FILES = ("vecnormalize", "curve")  # entries that name a file beside the sidecar
SIDECAR_KEYS = (
    "algo",
    "env_id",
    "env_kwargs",
    "vecnormalize",
    "wrapper",
    "from_scratch",
    "timesteps",
    "seed",
    "wall_time_s",
)


def sidecar_path(model_path: str | Path) -> Path:
    """``NAME.zip`` -> ``NAME.yml``: the agent's sidecar (:func:`read_sidecar`)."""
    path = Path(model_path)
    return path.with_name(path.name.removesuffix(".zip") + SIDECAR_SUFFIX)


def read_sidecar(path: str | Path) -> dict[str, Any]:
    """An agent's sidecar: what it takes to replay the agent without knowing how it was trained.

    ==================  ==========================================================================
    ``algo``            ``ppo`` or ``sac``
    ``env_id``          the registered id it was trained on
    ``env_kwargs``      everything passed to ``gym.make`` besides the id (task included)
    ``vecnormalize``    file name of its ``VecNormalize`` statistics beside it, or null
    ``wrapper``         null, or ``{class: dotted.path, kwargs: {...}}`` (e.g. the residual wrapper)
    ``from_scratch``    true when no controller or demonstration was in the loop
    ``timesteps``       environment steps trained
    ``seed``            the training seed (robot ``i`` of the batch is seeded ``seed + i``)
    ``wall_time_s``     wall-clock training time on the machine that trained it
    ==================  ==========================================================================

    The files it names (``vecnormalize``, ``curve``) must resolve inside the sidecar's folder: any
    other is refused, as the statistics are a pickle. A sidecar that is missing, is not YAML, lacks a
    key, names an algorithm that is not Stable-Baselines3's or SBX's or an env ID that is not
    registered raises :class:`AgentFileError`.
    """
    import yaml  # in the "train" extra, as SB3 is

    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise AgentFileError(path, "no such sidecar file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise AgentFileError(path, f"the sidecar does not read: {exc}") from None
    try:
        sidecar = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        mark, context = getattr(exc, "problem_mark", None), getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        since = (
            f" ({exc.context} from line {context.line + 1})"
            if context is not None and getattr(exc, "context", None) and mark is not None and context.line != mark.line
            else ""
        )
        raise AgentFileError(path, f"invalid YAML{where}: {getattr(exc, 'problem', None) or exc}{since}") from None
    if not isinstance(sidecar, dict):
        raise AgentFileError(path, f"the sidecar is a YAML {type(sidecar).__name__}, not a mapping")
    missing = [key for key in SIDECAR_KEYS if key not in sidecar]
    if missing:
        raise AgentFileError(path, f"the sidecar lacks {missing}")
    if not isinstance(sidecar["env_kwargs"], dict):
        raise AgentFileError(path, f"the sidecar's env_kwargs is not a mapping: {sidecar['env_kwargs']!r}")
    check_algorithm(path, sidecar["algo"])
    check_env_id(path, sidecar["env_id"])
    for key in SIDECAR_FILES:
        if sidecar.get(key):
            beside(path, key, sidecar[key])
    return sidecar


def registered_versions(env_id: str) -> tuple[str, list[str]]:
    """The name part of ``env_id`` (``namespace/Name``) and the versions of it that Gymnasium's
    registry holds (``["v0", "v1"]``; empty where there is none of that name)."""
    from gymnasium.envs.registration import parse_env_id

    namespace, name, _ = parse_env_id(env_id)
    versions = sorted(
        spec.version
        for spec in gym.registry.values()
        if (spec.namespace, spec.name) == (namespace, name) and spec.version is not None
    )
    return (f"{namespace}/{name}" if namespace else name), [f"v{version}" for version in versions]


def check_env_id(path: str | Path, env_id: Any) -> None:
    """A sidecar's ``env_id`` must be registered (``import rollbot_gym`` registers ours); else
    :class:`AgentFileError` naming the versions of that name that are, or the names of its namespace."""
    try:
        gym.spec(str(env_id))
        return
    except gym.error.VersionNotFound:
        name, versions = registered_versions(str(env_id))
        raise AgentFileError(
            path, f"unknown env ID {env_id!r}: {name} is registered in versions {', '.join(versions) or 'none'}"
        ) from None
    except gym.error.Error as exc:  # NameNotFound, NamespaceNotFound, an ID without a version, a bad format
        namespace = str(env_id).partition("/")[0] if "/" in str(env_id) else None
        names = sorted({spec.id for spec in gym.registry.values() if spec.namespace == namespace}) if namespace else []
        known = f"; registered in {namespace}: {', '.join(names)}" if names else ""
        raise AgentFileError(path, f"unknown env ID {env_id!r} ({exc}){known}") from None


def beside(sidecar: str | Path, key: str, name: str) -> Path:
    """The file ``name`` that a sidecar's ``key`` names, in the sidecar's folder; refused (``ValueError``)
    where it resolves anywhere else: an absolute path, a ``..``, a link that leads out."""
    folder = Path(sidecar).resolve().parent
    path = (folder / str(name)).resolve()
    if not path.is_relative_to(folder):
        raise AgentFileError(
            sidecar,
            f"its {key} {name!r} resolves to {path}, outside the sidecar's folder "
            f"{folder}; refused: an agent's files are loaded only from beside its sidecar",
        )
    return path


def agent_env(sidecar: dict[str, Any], **overrides: Any) -> gym.Env:
    """The (bare) env an agent was trained on, from its sidecar; ``overrides`` change env kwargs."""
    return gym.make(sidecar["env_id"], **{**sidecar["env_kwargs"], **overrides})


def find_agents(folder: str | Path) -> list[Path]:
    """Every agent with a sidecar under ``folder``: its model files (``.zip``), in sorted order."""
    return sorted(
        p.with_suffix(".zip") for p in Path(folder).rglob(f"*{SIDECAR_SUFFIX}") if p.with_suffix(".zip").is_file()
    )


def check_agent(path: str | Path) -> dict[str, Any]:
    """An agent's sidecar, once its files are known to be usable without loading them: the model
    ``.zip`` (``path``, or beside the sidecar ``path`` names) is a Stable-Baselines3 or SBX zip, the
    sidecar reads (:func:`read_sidecar`) and the statistics file it names is there. Raises
    :class:`AgentFileError` with what is wrong; nothing is unpickled."""
    model = Path(path).with_suffix(".zip")
    if not model.is_file():
        there = (
            "its sidecar is there" if sidecar_path(model).is_file() else f"nor its sidecar {sidecar_path(model).name}"
        )
        raise AgentFileError(model, f"no such model file ({there})")
    sidecar = read_sidecar(sidecar_path(model))
    saved_algorithm(model)
    stats = sidecar["vecnormalize"]
    if stats and not beside(sidecar_path(model), "vecnormalize", stats).is_file():
        raise AgentFileError(model, f"its statistics file {stats} (VecNormalize, named by its sidecar) is missing")
    return sidecar


def trained_on(sidecar: dict[str, Any]) -> tuple[str | None, str]:
    """The robot and task an agent was trained on, from its sidecar."""
    return gym.spec(sidecar["env_id"]).kwargs.get("robot"), sidecar["env_kwargs"].get("task", "line")
