"""A saved model's files, read without Stable-Baselines3: which algorithm saved a zip, where its
``VecNormalize`` statistics lie, and the statistics themselves (a pickle: load only files you trust).

:data:`READABLE_SB3_ALGOS` are Stable-Baselines3's algorithms whose saved agents replay here (a
sidecar may name any of them); SBX's are :data:`rollbot_gym.agents.sbx.SBX_ALGOS`. The learners a
training run builds are another list, :data:`rollbot_gym.training.hyperparams.TRAINED_SB3_ALGOS`.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rollbot_gym.agents.errors import AgentFileError
from rollbot_gym.agents.sbx import SBX_ALGOS, sbx_algorithm

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

READABLE_SB3_ALGOS = ("a2c", "ddpg", "dqn", "ppo", "sac", "td3")
VECNORMALIZE_SUFFIX = "_vecnormalize.pkl"


def check_algorithm(path: str | Path, algo: Any) -> None:
    """A sidecar's ``algo``: one of :data:`READABLE_SB3_ALGOS` or SBX's; else :class:`AgentFileError`."""
    known = (*READABLE_SB3_ALGOS, *SBX_ALGOS)
    if not algo:
        raise AgentFileError(path, f"the sidecar names no algorithm (algo: {algo!r}); known: {', '.join(known)}")
    if str(algo).lower() not in known:
        raise AgentFileError(path, f"unknown algorithm {algo!r}; known: {', '.join(known)}")


def vecnormalize_path(model_path: str | Path) -> Path:
    """Where the ``VecNormalize`` statistics of a saved model live.

    ``NAME.zip`` -> ``NAME_vecnormalize.pkl``; for a checkpoint of SB3's ``CheckpointCallback``,
    ``PREFIX_<n>_steps.zip`` -> ``PREFIX_vecnormalize_<n>_steps.pkl``.
    """
    path = Path(model_path)
    stem = path.name.removesuffix(".zip")
    head, sep, steps = stem.rpartition("_")
    prefix, sep2, count = head.rpartition("_")
    if steps == "steps" and sep and sep2 and count.isdigit():
        return path.with_name(f"{prefix}_vecnormalize_{count}_steps.pkl")
    return path.with_name(stem + VECNORMALIZE_SUFFIX)


def saved_algorithm(model_path: str | Path) -> str:
    """The name of the algorithm that saved ``model_path`` (``ppo``, ``sac``, ``sbx-ppo``, ...; one
    of :data:`READABLE_SB3_ALGOS` or SBX's), read from the zip's ``data`` without importing Stable-Baselines3.

    Off-policy algorithms have policies of their own module (``stable_baselines3.sac.policies``);
    PPO and A2C share ``stable_baselines3.common.policies`` and differ by PPO's ``clip_range``.
    SBX's have theirs (``sbx.ppo.policies``; ``rollbot-gym bench-learning --algo sbx-ppo`` saves
    such agents). A file that is no such zip, or names no algorithm or an unknown one, raises
    :class:`AgentFileError`.
    """
    data = _model_data(model_path)
    policy_class = data.get("policy_class")
    module_name = policy_class.get("__module__") if isinstance(policy_class, dict) else None
    if not isinstance(module_name, str):
        raise AgentFileError(model_path, "its data names no policy class: the algorithm that saved it is missing")
    module = module_name.split(".")
    if module[0] == "sbx" and len(module) >= 3:
        if f"sbx-{module[1]}" not in SBX_ALGOS:
            raise AgentFileError(model_path, f"unknown algorithm: its policy is from {module_name}")
        return f"sbx-{module[1]}"
    if module[0] != "stable_baselines3" or len(module) < 3:
        raise AgentFileError(
            model_path, f"unknown algorithm: its policy is not from stable_baselines3 or sbx ({module_name})"
        )
    if module[1] == "common":
        return "ppo" if "clip_range" in data else "a2c"
    if module[1] not in READABLE_SB3_ALGOS:
        raise AgentFileError(
            model_path,
            f"unknown algorithm {module[1]!r} (its policy is from {module_name}); "
            f"known: {', '.join(READABLE_SB3_ALGOS)}",
        )
    return module[1]


def sb3_algorithm(model_path: str | Path) -> type[BaseAlgorithm]:
    """The SB3 (or SBX, with the ``sbx`` extra) algorithm class that saved ``model_path``
    (:func:`saved_algorithm`)."""
    name = saved_algorithm(model_path)
    if name.startswith("sbx-"):
        return sbx_algorithm(name)
    import stable_baselines3

    return getattr(stable_baselines3, name.upper())


def _model_data(model_path: str | Path) -> dict[str, Any]:
    """The ``data`` entry of a saved model's zip, as JSON; :class:`AgentFileError` where there is none."""
    try:
        with zipfile.ZipFile(model_path) as archive:
            data = json.loads(archive.read("data"))
    except FileNotFoundError:
        raise AgentFileError(model_path, "no such model file") from None
    except zipfile.BadZipFile as exc:
        raise AgentFileError(model_path, f"not a zip file ({exc}: truncated, or not a saved model)") from None
    except KeyError:
        raise AgentFileError(model_path, "a zip without the 'data' entry Stable-Baselines3 saves") from None
    except (ValueError, OSError, EOFError, zipfile.LargeZipFile) as exc:  # bad JSON, a damaged entry
        raise AgentFileError(model_path, f"its 'data' entry does not read ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise AgentFileError(model_path, "its 'data' entry is not a JSON object")
    return data


def load_vecnormalize(path: str | Path) -> Any:
    """Frozen ``VecNormalize`` statistics (no venv attached): observations only, no updates.
    A pickle: load only files you trust. A missing or damaged file raises :class:`AgentFileError`."""
    try:
        with open(path, "rb") as file:
            normalizer = pickle.load(file)
    except FileNotFoundError:
        raise AgentFileError(path, "no such statistics file (VecNormalize)") from None
    except Exception as exc:  # a truncated or foreign pickle raises whatever its bytes lead to
        raise AgentFileError(
            path, f"the statistics (VecNormalize) do not unpickle: {type(exc).__name__}: {first_line(exc)}"
        ) from None
    if not hasattr(normalizer, "normalize_obs"):
        raise AgentFileError(path, f"not VecNormalize statistics: it holds a {type(normalizer).__name__}")
    normalizer.training = False
    normalizer.norm_reward = False
    return normalizer


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message ("" for none)."""
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else ""
