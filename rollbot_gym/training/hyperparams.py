"""Hyperparameter files in rl-zoo3's layout: where they are, their sections, and what each entry feeds.

The package holds the files, one copy that a checkout and a wheel read alike (``rollbot_gym/hyperparams/``:
``<algo>.yml`` for each learner and the recipes such as ``ppo_residual.yml``; :func:`hyperparameter_file`).
A file holds a top-level key per env ID (or
``default``) with ``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` (a Python
expression in a string; ``nn`` is ``torch.nn``), optionally ``env_kwargs``, ``env_wrapper`` and
``vec_env_wrapper``, and the algorithm's own arguments; ``lin_<x>`` for ``learning_rate`` or
``clip_range`` is a linear decay from x to 0. The same file works with ``python -m rl_zoo3.train``.

:func:`read_section` picks an env's section, :func:`parse_section` splits it into
:class:`Hyperparameters` (the envs', the normaliser's and the algorithm's parts), and
:func:`algorithm` names the learner class of an ``algo`` (SB3's ``ppo``/``sac`` or SBX's ``sbx-...``).

Importing this module needs neither torch nor Stable-Baselines3 nor PyYAML (``rollbot-gym list``
resolves files without them); the functions that read or evaluate entries import them.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import rollbot_gym
from rollbot_gym.agents.sbx import SBX_ALGOS, sbx_algorithm
from rollbot_gym.training.sbx_algos import hyperparameter_stem, jax_policy_kwargs

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

HYPERPARAMS = Path(rollbot_gym.__file__).resolve().parent / "hyperparams"
TRAINED_SB3_ALGOS = (
    "ppo",
    "sac",
)  # the Stable-Baselines3 learners a run trains (agents.saved.READABLE_SB3_ALGOS: those it replays)
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
EVALUATED = ("policy_kwargs", "replay_buffer_kwargs")  # Python expressions in strings, as in rl-zoo3
# Arguments that shape the saved networks or buffers: a resumed model keeps its own.
FIXED_ON_RESUME = {
    "policy",
    "policy_kwargs",
    "buffer_size",
    "replay_buffer_class",
    "replay_buffer_kwargs",
    "ent_coef",
    "n_envs",
    "normalize",
    "env_kwargs",
    "env_wrapper",
    "n_timesteps",
}


@dataclass
class Hyperparameters:
    """One section of a hyperparameter file, split by who consumes it."""

    n_timesteps: int
    n_envs: int
    normalize: dict[str, Any] | None  # VecNormalize keyword arguments, or None for no normalisation
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]  # for the algorithm's constructor, policy included
    env_wrapper: Any = None  # rl-zoo3's env_wrapper entry, as written in the file (see agents.wrapping.env_wrappers)
    vec_env_wrapper: Any = None  # rl-zoo3's vec_env_wrapper entry: VecEnv wrappers of training only


def shipped_files() -> list[str]:
    """The names of the package's hyperparameter files: ``["ppo", "ppo_residual", ..., "sac"]``."""
    return sorted(path.stem for path in HYPERPARAMS.glob("*.yml"))


def hyperparameter_file(name: str) -> Path:
    """The package's file ``<name>.yml`` (``ppo``, ``sac``, a recipe such as ``ppo_residual``): the
    same file whatever the working directory, in a checkout and in a wheel."""
    shipped = HYPERPARAMS / f"{name}.yml"
    if not shipped.is_file():
        raise FileNotFoundError(f"no hyperparameter file {name!r} in the package: {', '.join(shipped_files())}")
    return shipped


def conf_file(conf: str | Path) -> Path:
    """A ``--conf``: a file's path, or the name of one of the package's files (``ppo_residual``)."""
    path = Path(conf)
    if path.is_file():
        return path
    if path.name == str(conf) and (HYPERPARAMS / f"{conf}.yml").is_file():
        return HYPERPARAMS / f"{conf}.yml"
    raise FileNotFoundError(
        f"no hyperparameter file {conf}: neither a file nor one of the package's ({', '.join(shipped_files())})"
    )


def _sb3_learner(name: str) -> type[BaseAlgorithm]:
    import stable_baselines3

    return getattr(stable_baselines3, name.upper())


# ``--algo`` name -> what imports its class when a run needs it (so that naming one imports nothing);
# another learner (sb3-contrib's, say) is one more entry, registered with register_learner.
LEARNERS: dict[str, Callable[[], type[BaseAlgorithm]]] = {
    **{name: functools.partial(_sb3_learner, name) for name in TRAINED_SB3_ALGOS},
    **{name: functools.partial(sbx_algorithm, name) for name in SBX_ALGOS},
}


def register_learner(name: str, load: Callable[[], type[BaseAlgorithm]]) -> None:
    """Make ``name`` an ``algo`` of the experiments, ``load()`` returning its class."""
    LEARNERS[name] = load


def algorithm(name: str) -> type[BaseAlgorithm]:
    """The learner class of ``algo`` (:data:`LEARNERS`): SB3's ``ppo`` or ``sac``, or SBX's
    ``sbx-...`` (the ``sbx`` extra)."""
    if name not in LEARNERS:
        raise ValueError(f"algo {name!r}: one of {', '.join(LEARNERS)}")
    return LEARNERS[name]()


def bare_env_id(env_id: str) -> str:
    """``"module:ns/Name-v0"`` -> ``"ns/Name-v0"``: the ID as registered and as keyed in the files."""
    return env_id.rpartition(":")[2]


def read_section(path: str | Path, env_id: str) -> dict[str, Any]:
    """The section of a hyperparameter file for ``env_id`` (falling back on ``default``)."""
    import yaml

    with open(path) as file:
        sections = yaml.safe_load(file) or {}
    key = bare_env_id(env_id)
    if key in sections:
        return dict(sections[key])
    if "default" in sections:
        return dict(sections["default"])
    raise KeyError(f"{path} has no section {key!r} (nor 'default'); it has {sorted(sections)}")


def expression_names() -> dict[str, Any]:
    """The names the files' Python expressions may use: ``dict``, ``list``, ``tuple``, ``nn``, ``th``."""
    import torch

    return {"dict": dict, "list": list, "tuple": tuple, "nn": torch.nn, "th": torch}


def _evaluate(text: str) -> Any:
    return eval(text, {"__builtins__": {}}, expression_names())


def _schedule(key: str, value: Any) -> Any:
    if not isinstance(value, str):
        return value
    kind, _, start = value.partition("_")
    if kind != "lin":
        raise ValueError(f"{key}: {value!r} is not a schedule; use a number or 'lin_<initial value>'")
    from stable_baselines3.common.utils import LinearSchedule

    return LinearSchedule(float(start), 0.0, 1.0)


def _normalize_kwargs(value: Any, gamma: float | None) -> dict[str, Any] | None:
    """rl-zoo3's ``normalize``: false, true, a dict or a string holding one -> VecNormalize kwargs."""
    if not value:
        return None
    if isinstance(value, str):
        value = _evaluate(value)
    kwargs = dict(value) if isinstance(value, dict) else {}
    if gamma is not None:
        kwargs.setdefault("gamma", gamma)
    return kwargs


def parse_section(section: dict[str, Any]) -> Hyperparameters:
    """Split a file section into the parts that the envs, the normaliser and the algorithm take."""
    section = dict(section)
    n_timesteps = int(section.pop("n_timesteps"))
    n_envs = int(section.pop("n_envs", 1))
    normalize = _normalize_kwargs(section.pop("normalize", False), section.get("gamma"))
    env_kwargs = dict(section.pop("env_kwargs", None) or {})
    env_wrapper = section.pop("env_wrapper", None)
    vec_env_wrapper = section.pop("vec_env_wrapper", None)
    for key in EVALUATED:
        if isinstance(section.get(key), str):
            section[key] = _evaluate(section[key])
    if "." in str(section.get("policy", "")):  # a policy class by its path (SB3's own are named, "MlpPolicy")
        module, _, name = section["policy"].rpartition(".")
        section["policy"] = getattr(importlib.import_module(module), name)
    for key in SCHEDULED:
        if key in section:
            section[key] = _schedule(key, section[key])
    if isinstance(section.get("train_freq"), list):
        section["train_freq"] = tuple(section["train_freq"])
    return Hyperparameters(n_timesteps, n_envs, normalize, env_kwargs, section, env_wrapper, vec_env_wrapper)


def learner_hyperparameters(algo: str, hyper: Hyperparameters) -> Hyperparameters:
    """``hyper`` as ``algo`` takes it: SBX's policies get flax activations and SB3's PPO
    initialisation (:func:`rollbot_gym.training.sbx_algos.jax_policy_kwargs`)."""
    if algo in SBX_ALGOS:
        hyper.algo_kwargs["policy_kwargs"] = jax_policy_kwargs(hyper.algo_kwargs.get("policy_kwargs", {}), algo)
    return hyper


def parse_overrides(overrides: dict[str, Any] | Sequence[str] | None) -> dict[str, Any]:
    """Overrides of a section's entries: a dict, or rl-zoo3's ``KEY=VALUE`` strings
    (:func:`parse_env_kwargs`)."""
    if not overrides:
        return {}
    if isinstance(overrides, dict):
        return dict(overrides)
    return parse_env_kwargs(list(overrides))


def load_section(
    algo: str,
    env_id: str,
    hyperparams: str | Path | dict[str, Any] | None = None,
    overrides: dict[str, Any] | Sequence[str] | None = None,
) -> tuple[Path | None, dict[str, Any]]:
    """The section a run of ``algo`` on ``env_id`` trains with, and the file it came from.

    ``hyperparams``: None for the package's file of ``algo`` (:func:`hyperparameter_file`), a file's
    path or the name of one of the package's files (``"ppo_residual"``, :func:`conf_file`), or a
    section itself (a dict as one key of a file holds it; the file is then None). ``overrides``
    replace entries, as rl-zoo3's ``--hyperparams`` does (values as the file would write them; a
    dict or ``KEY=VALUE`` strings).
    """
    if isinstance(hyperparams, dict):
        conf, section = None, dict(hyperparams)
    else:
        conf = conf_file(hyperparams) if hyperparams is not None else hyperparameter_file(hyperparameter_stem(algo))
        section = read_section(conf, env_id)
    return conf, {**section, **parse_overrides(overrides)}


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    """The commands' ``--env-kwargs key=value ...`` -> dict.

    A value that Python reads as a number is that number (``1e-3`` included, which YAML 1.1 reads as
    a string); any other is read as YAML (booleans, lists, ``null``), and what YAML leaves a string
    stays one (``robot=vss``).
    """
    kwargs = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--env-kwargs takes key=value pairs, got {item!r}")
        number = _number(value)
        if number is None:
            import yaml  # in the "train" extra: needed only for values that are not numbers

            kwargs[key] = yaml.safe_load(value)
        else:
            kwargs[key] = number
    return kwargs


def _number(text: str) -> int | float | None:
    """``text`` as an int or a finite float, or None if it is not one."""
    for kind in (int, float):
        try:
            number = kind(text)
        except ValueError:
            continue
        return number if np.isfinite(number) else None
    return None
