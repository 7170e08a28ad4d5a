"""Policies by name: one registry that turns a spec string into an object with SB3's ``predict``.

Every policy the benchmark scores answers
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
for one environment's observation, as Stable-Baselines3 models do. A spec names a loader and,
after a colon, its argument:

========================================  ==========================================================
``sb3:PATH.zip``                          an SB3 agent. Its sidecar ``PATH.yml`` (:func:`read_sidecar`)
                                          names its ``VecNormalize`` statistics and its wrapper;
                                          without one, ``PATH_vecnormalize.pkl`` or rl-zoo3's
                                          ``PATH/vecnormalize.pkl`` normalise its observations.
                                          ``{robot}`` and ``{task}`` in PATH are filled in from the
                                          environment, so one spec covers every robot and task
``ppo``, ``sac``                          ``sb3:baselines/agents/<algo>_{robot}_{task}.zip``
``controller``                            ``rollbot_gym.control.controllers.ComShiftController`` (imported
                                          when asked for)
``random``, ``random:SEED``               uniform random actions from a seeded generator
``rllib:CHECKPOINT``                      ``rollbot_gym.training.rllib.RllibPolicy.from_checkpoint`` (imported
                                          when asked for; placeholders as for ``sb3``)
========================================  ==========================================================

**Load only agents you trust.** An SB3 ``.zip`` holds pickled objects and a ``VecNormalize``
``.pkl`` is a pickle: loading one runs whatever code its author put in it, as ``pickle`` does. A
sidecar names only files beside it: :func:`read_sidecar` refuses a ``vecnormalize`` or ``curve``
entry that resolves outside the sidecar's folder (an absolute path, ``..``, a link out of it).

:func:`register_loader` adds kinds. A loader that cannot serve an environment (no agent file for
that robot and task, an optional module missing, a file without a sidecar whose spaces do not
match) raises :class:`PolicyUnavailable`, which callers may treat as "skip" rather than as a
failure. An agent file that cannot be used at all raises :class:`AgentFileError`, a ``ValueError``
whose message is one line: the file's path and what is wrong with it (not a zip file, a sidecar of
invalid YAML or an unknown env ID, its statistics file missing, a missing or unknown algorithm, an
observation shape that its own env does not have). :func:`check_agent` finds all but the last
without loading a pickle.
"""

from __future__ import annotations

import importlib
import json
import pickle
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, cast

import gymnasium as gym
import numpy as np

from rollbot_gym._moved import current_path

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

    from rollbot_gym.envs.rollbot import RollbotEnv
    from rollbot_gym.training.wrappers import ResidualPolicy

_EnvT = TypeVar("_EnvT", "gym.Env", "VecEnv")  # an env, or SB3's vector env (rl-zoo3's vec_env_wrapper)

AGENTS_DIR = Path("baselines/agents")
VECNORMALIZE_SUFFIX = "_vecnormalize.pkl"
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


class Policy(Protocol):
    """What the benchmark needs of a policy: Stable-Baselines3's ``predict``."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


PolicyLoader = Callable[[str, gym.Env], Policy]
"""Builds a policy for an environment from the part of the spec after the colon ("" if none)."""


class PolicyUnavailable(RuntimeError):
    """A policy cannot be built for this environment here (missing file, module or matching spaces)."""


class AgentFileError(ValueError):
    """An agent's files cannot be used: the message is one line, ``"PATH: what is wrong"``."""

    def __init__(self, path: str | Path, problem: str):
        self.path, self.problem = Path(path), " ".join(str(problem).split())  # one line
        super().__init__(f"{self.path}: {self.problem}")


# The algorithms a sidecar may name: Stable-Baselines3's and SBX's (rollbot_gym.training.sbx_algos).
SB3_ALGOS = ("a2c", "ddpg", "dqn", "ppo", "sac", "td3")


# -- the random policy -----------------------------------------------------------------------------
class RandomPolicy:
    """Uniform actions over a Box action space, from its own seeded generator."""

    def __init__(self, action_space: gym.spaces.Box, seed: int = 0):
        self.low, self.high = action_space.low, action_space.high
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batch = np.shape(observation)[:-1]
        action = self.rng.uniform(self.low, self.high, batch + self.low.shape).astype(self.low.dtype)
        return action, state


def load_random(argument: str, env: gym.Env) -> RandomPolicy:
    """``random`` or ``random:SEED``."""
    return RandomPolicy(cast(gym.spaces.Box, env.action_space), int(argument) if argument else 0)


# -- Stable-Baselines3 agents -----------------------------------------------------------------------
class SB3Policy:
    """An SB3 model whose observations go through frozen ``VecNormalize`` statistics first."""

    def __init__(self, model: Any, normalizer: Any | None):
        self.model = model
        self.normalizer = normalizer

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        return self.model.predict(observation, state, episode_start, deterministic)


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


def check_algorithm(path: str | Path, algo: Any) -> None:
    """A sidecar's ``algo``: one of :data:`SB3_ALGOS` or SBX's; else :class:`AgentFileError`."""
    from rollbot_gym.training.sbx_algos import SBX_ALGOS

    known = (*SB3_ALGOS, *SBX_ALGOS)
    if not algo:
        raise AgentFileError(path, f"the sidecar names no algorithm (algo: {algo!r}); known: {', '.join(known)}")
    if str(algo).lower() not in known:
        raise AgentFileError(path, f"unknown algorithm {algo!r}; known: {', '.join(known)}")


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


def sidecar_wrappers(wrapper: Any) -> list[tuple[type, dict[str, Any]]]:
    """A sidecar's ``wrapper`` (null, one ``{class, kwargs}`` or a list of them) as ``(class, kwargs)`` pairs."""
    if not wrapper:
        return []
    items = wrapper if isinstance(wrapper, list) else [wrapper]
    return env_wrappers([{item["class"]: item.get("kwargs") or {}} for item in items])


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


def load_agent(path: str | Path, **overrides: Any) -> tuple[gym.Env, Policy]:
    """An agent and its env from a model ``.zip`` or its sidecar ``.yml`` alone.

    The model and its ``VecNormalize`` statistics are pickles, which can run any code as they load:
    load only agents you trust. The statistics must lie in the sidecar's folder (:func:`read_sidecar`).
    Files that cannot be used raise :class:`AgentFileError` (:func:`check_agent`), as does an env
    that does not take the sidecar's ``env_kwargs`` (with ``overrides``).
    """
    model = Path(path).with_suffix(".zip")
    sidecar = check_agent(model)
    try:
        env = agent_env(sidecar, **overrides)
    except (TypeError, ValueError) as exc:
        raise AgentFileError(
            sidecar_path(model),
            f"its env {sidecar['env_id']} does not take its env_kwargs {sidecar['env_kwargs']}: {exc}",
        ) from None
    try:
        return env, load_sb3(str(model), env)
    except BaseException:
        env.close()
        raise


def env_wrappers(entry: Any) -> list[tuple[type, dict[str, Any]]]:
    """rl-zoo3's ``env_wrapper`` (``"module.Class"``, ``{"module.Class": kwargs}`` or a list of them)
    as ``(class, kwargs)`` pairs, in the order they wrap the env."""
    items = entry if isinstance(entry, list) else [entry]
    pairs = []
    for item in items:
        name, kwargs = (item, {}) if isinstance(item, str) else next(iter(item.items()))
        module, _, cls = current_path(name).rpartition(".")  # files of 0.2 name the flat paths
        pairs.append((getattr(importlib.import_module(module), cls), dict(kwargs or {})))
    return pairs


def apply_wrappers(env: _EnvT, entries: list[tuple[type, dict[str, Any]]]) -> _EnvT:
    """``env`` inside each ``(class, kwargs)`` wrapper of :func:`env_wrappers`, innermost first."""
    for cls, kwargs in entries:
        env = cls(env, **kwargs)
    return env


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
    of :data:`SB3_ALGOS` or SBX's), read from the zip's ``data`` without importing Stable-Baselines3.

    Off-policy algorithms have policies of their own module (``stable_baselines3.sac.policies``);
    PPO and A2C share ``stable_baselines3.common.policies`` and differ by PPO's ``clip_range``.
    SBX's have theirs (``sbx.ppo.policies``; ``rollbot-gym bench-learning --algo sbx-ppo`` saves
    such agents). A file that is no such zip, or names no algorithm or an unknown one, raises
    :class:`AgentFileError`.
    """
    from rollbot_gym.training.sbx_algos import SBX_ALGOS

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
    if module[1] not in SB3_ALGOS:
        raise AgentFileError(
            model_path,
            f"unknown algorithm {module[1]!r} (its policy is from {module_name}); known: {', '.join(SB3_ALGOS)}",
        )
    return module[1]


def sb3_algorithm(model_path: str | Path) -> type[BaseAlgorithm]:
    """The SB3 (or SBX, with the ``sbx`` extra) algorithm class that saved ``model_path``
    (:func:`saved_algorithm`)."""
    name = saved_algorithm(model_path)
    if name.startswith("sbx-"):
        from rollbot_gym.training.sbx_algos import sbx_algorithm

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
            path, f"the statistics (VecNormalize) do not unpickle: {type(exc).__name__}: {_first_line(exc)}"
        ) from None
    if not hasattr(normalizer, "normalize_obs"):
        raise AgentFileError(path, f"not VecNormalize statistics: it holds a {type(normalizer).__name__}")
    normalizer.training = False
    normalizer.norm_reward = False
    return normalizer


def fill_placeholders(argument: str, env: gym.Env) -> Path:
    """A path with ``{robot}`` and ``{task}`` replaced by the environment's."""
    core = cast("RollbotEnv", env.unwrapped)
    return Path(argument.format(robot=core.robot, task=core.task.name))


def load_sb3(argument: str, env: gym.Env) -> SB3Policy | ResidualPolicy:
    """``sb3:PATH.zip``, PATH possibly holding ``{robot}`` and ``{task}``."""
    if not argument:
        raise ValueError("the sb3 spec needs a path: sb3:path/to/model.zip")
    path = fill_placeholders(argument, env)
    if not path.is_file():
        raise PolicyUnavailable(f"no agent file {path}")
    sidecar = check_agent(path) if sidecar_path(path).is_file() else None
    if sidecar is not None:
        _check_trained_for(path, sidecar, env)
    algorithm = sb3_algorithm(path)
    try:
        model = algorithm.load(path, device="cpu")
    except Exception as exc:  # a zip whose entries are damaged or not a model's
        raise AgentFileError(
            path, f"{algorithm.__name__}.load fails: {type(exc).__name__}: {_first_line(exc)}"
        ) from None
    for kind, ours, theirs in (
        ("observation", env.observation_space, model.observation_space),
        ("action", env.action_space, model.action_space),
    ):
        if ours.shape != theirs.shape:
            message = f"trained with {kind} shape {theirs.shape}; this env has {ours.shape}"
            if sidecar is None:  # no sidecar names its env: another robot's agent, perhaps
                raise PolicyUnavailable(f"{path} was {message}")
            raise AgentFileError(path, f"{message} ({sidecar['env_id']}, the env its sidecar names)")
    policy = SB3Policy(model, _normalizer(path, sidecar))
    wrappers = sidecar_wrappers(sidecar["wrapper"]) if sidecar else []
    if not wrappers:
        return policy
    # Trained through a residual wrapper: act on the bare env through the same wrapper's combine().
    from rollbot_gym.training.wrappers import ResidualOnController, ResidualPolicy

    if [cls for cls, _ in wrappers] != [ResidualOnController]:
        raise PolicyUnavailable(f"{path}: the benchmark replays only ResidualOnController, not {wrappers}")
    return ResidualPolicy(policy, ResidualOnController(env, **wrappers[0][1]))


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else ""


def trained_on(sidecar: dict[str, Any]) -> tuple[str | None, str]:
    """The robot and task an agent was trained on, from its sidecar."""
    return gym.spec(sidecar["env_id"]).kwargs.get("robot"), sidecar["env_kwargs"].get("task", "line")


def _check_trained_for(path: Path, sidecar: dict[str, Any], env: gym.Env) -> None:
    """An agent serves only the robot and task it was trained on."""
    trained = trained_on(sidecar)
    core = cast("RollbotEnv", env.unwrapped)
    here = (core.robot, core.task.name)
    if trained != here:
        raise PolicyUnavailable(f"{path} was trained on robot/task {'/'.join(map(str, trained))}, not {'/'.join(here)}")


def _normalizer(path: Path, sidecar: dict[str, Any] | None) -> Any | None:
    """The agent's frozen ``VecNormalize``: the sidecar's file; without a sidecar, ours beside the
    model or rl-zoo3's layout (``<log>/<env>.zip`` with ``<log>/<env>/vecnormalize.pkl``)."""
    if sidecar is not None:
        stats = sidecar["vecnormalize"]
        return load_vecnormalize(beside(sidecar_path(path), "vecnormalize", stats)) if stats else None
    candidates = (vecnormalize_path(path), path.with_suffix("") / "vecnormalize.pkl")
    stats = next((c for c in candidates if c.is_file()), None)
    if stats is None:
        warnings.warn(f"no VecNormalize statistics {candidates[0]}: {path} gets raw observations", stacklevel=3)
    return load_vecnormalize(stats) if stats else None


# -- policies from modules that may be absent ------------------------------------------------------
def load_controller(argument: str, env: gym.Env) -> Policy:
    """``controller[:TUNING[,BASES[,FRACTION[,FEEDFORWARD]]]]``: the centre-of-mass-shift controller of
    :mod:`rollbot_gym.control.controllers`.

    ``TUNING`` is ``adaptive`` (default), ``improved`` or ``report``; ``BASES`` the VSS spring-base
    schedule, ``home``, ``share`` or ``support`` (the last two unavailable on robots without
    moving, stiff spring bases; default: the one that suits the robot,
    :func:`~rollbot_gym.control.controllers.default_spring_bases`); ``FRACTION`` the
    ``support_fraction`` of ``support`` (default 1); ``FEEDFORWARD`` the ``spring_feedforward``,
    ``measured`` or ``target`` (default: ``target`` where the bases are scheduled). A field left
    out or empty takes ``ComShiftController``'s default: ``controller:adaptive,share,,target``;
    plain ``controller`` is ``ComShiftController(env)``, every default for the env it runs on.
    What a built controller runs is its ``tuning_name`` and ``spring_bases``
    (:func:`controller_settings`).
    """
    try:
        from rollbot_gym.control.controllers import ComShiftController
    except ImportError as exc:
        raise PolicyUnavailable(f"rollbot_gym.control.controllers.ComShiftController does not import: {exc}") from exc
    fields = argument.split(",") if argument else []
    if len(fields) > 4:
        raise ValueError(f"the controller spec takes at most TUNING,BASES,FRACTION,FEEDFORWARD, got {argument!r}")
    tuning, bases, fraction, feedforward = fields + [""] * (4 - len(fields))
    params = cast("RollbotEnv", env.unwrapped).params
    if bases in ("share", "support") and not (params.moving_spring_bases and params.spring_stiffness > 0):
        raise PolicyUnavailable(f"the {bases!r} spring-base schedule needs the VSS robot with stiff springs")
    kwargs: dict[str, Any] = {}
    if tuning:
        kwargs["tuning"] = tuning
    if bases:
        kwargs["spring_bases"] = bases
    if fraction:
        try:
            kwargs["support_fraction"] = float(fraction)
        except ValueError:
            raise ValueError(f"the controller's support fraction must be a number, got {fraction!r}") from None
    if feedforward:
        kwargs["spring_feedforward"] = feedforward
    return ComShiftController(env, **kwargs)


def controller_settings(policy: Any) -> dict[str, Any] | None:
    """What a controller policy runs, where it says: ``{"tuning": ..., "spring_bases": ...}`` (a
    value None where the policy does not name it); None for a policy that is no controller."""
    bases = getattr(policy, "spring_bases", None)
    tuning = getattr(policy, "tuning_name", None)
    if bases is None and tuning is None:
        return None
    return {"tuning": tuning, "spring_bases": bases}


def load_rllib(argument: str, env: gym.Env) -> Policy:
    """``rllib:CHECKPOINT``: an RLlib policy behind the adapter of :mod:`rollbot_gym.training.rllib`."""
    if not argument:
        raise ValueError("the rllib spec needs a checkpoint: rllib:path/to/checkpoint")
    path = fill_placeholders(argument, env)
    if not path.exists():
        raise PolicyUnavailable(f"no checkpoint {path}")
    try:
        from rollbot_gym.training.rllib import RllibPolicy

        return RllibPolicy.from_checkpoint(path)  # imports ray
    except ImportError as exc:
        raise PolicyUnavailable(f"RLlib policies need rollbot_gym.training.rllib and ray: {exc}") from exc


# -- the registry ----------------------------------------------------------------------------------
LOADERS: dict[str, PolicyLoader] = {
    "sb3": load_sb3,
    "random": load_random,
    "controller": load_controller,
    "rllib": load_rllib,
}
ALIASES: dict[str, str] = {algo: f"sb3:{AGENTS_DIR}/{algo}_{{robot}}_{{task}}.zip" for algo in ("ppo", "sac")}


def register_loader(kind: str, loader: PolicyLoader) -> None:
    """Make ``kind`` or ``kind:ARGUMENT`` a spec that :func:`load_policy` understands."""
    LOADERS[kind] = loader


def split_spec(spec: str) -> tuple[str, str]:
    """``"kind:argument"`` -> ``(kind, argument)``, after expanding :data:`ALIASES`."""
    kind, _, argument = ALIASES.get(spec, spec).partition(":")
    if kind not in LOADERS:
        raise ValueError(f"unknown policy {spec!r}; kinds are {sorted(LOADERS)}, aliases {sorted(ALIASES)}")
    return kind, argument


def policy_label(spec: str) -> str:
    """A short name for tables: the alias or kind, or an agent file's stem without the placeholders."""
    kind, argument = split_spec(spec)
    if spec in ALIASES or not argument:
        return spec
    if kind == "sb3":
        stem = Path(argument).name.removesuffix(".zip")
        return stem.replace("_{robot}", "").replace("_{task}", "")
    return spec


def load_policy(spec: str, env: gym.Env) -> Policy:
    """The policy a spec names, built for ``env`` (raises :class:`PolicyUnavailable` to mean skip)."""
    kind, argument = split_spec(spec)
    return LOADERS[kind](argument, env)


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    """The scripts' ``--env-kwargs key=value ...`` -> dict.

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
