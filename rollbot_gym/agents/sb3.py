"""Stable-Baselines3 and SBX agents: the ``sb3`` kind of policy spec, and agents loaded from their sidecar.

========================================  ==========================================================
``sb3:PATH.zip``                          an SB3 or SBX agent. Its sidecar ``PATH.yml``
                                          (:func:`~rollbot_gym.agents.sidecar.read_sidecar`) names its
                                          ``VecNormalize`` statistics and its wrapper; without one,
                                          ``PATH_vecnormalize.pkl`` or rl-zoo3's
                                          ``PATH/vecnormalize.pkl`` normalise its observations.
                                          ``{robot}`` and ``{task}`` in PATH are filled in from the
                                          environment, so one spec covers every robot and task
``ppo``, ``sac``                          ``sb3:baselines/agents/<algo>_{robot}_{task}.zip``
========================================  ==========================================================

The class that loads a zip is the algorithm that saved it (:func:`~rollbot_gym.agents.saved.sb3_algorithm`:
SB3's, or SBX's with the ``sbx`` extra). An agent trained through the residual wrapper acts on the
bare env through the same wrapper (:class:`~rollbot_gym.agents.residual.ResidualPolicy`).
**Load only agents you trust**: a zip and its statistics are pickles.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.residual import ResidualOnController, ResidualPolicy
from rollbot_gym.agents.saved import first_line, load_vecnormalize, sb3_algorithm, vecnormalize_path
from rollbot_gym.agents.sidecar import AGENTS_DIR, agent_env, beside, check_agent, sidecar_path, trained_on
from rollbot_gym.agents.spec import Policy, PolicySpec, register_alias, register_loader
from rollbot_gym.agents.wrapping import sidecar_wrappers

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


class SB3Policy:
    """An SB3 model whose observations go through frozen ``VecNormalize`` statistics first."""

    def __init__(self, model: Any, normalizer: Any | None):
        self.model = model
        self.normalizer = normalizer

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        return self.model.predict(observation, state, episode_start, deterministic)


def fill_placeholders(argument: str, env: gym.Env) -> Path:
    """A path with ``{robot}`` and ``{task}`` replaced by the environment's."""
    core = cast("RollbotEnv", env.unwrapped)
    return Path(argument.format(robot=core.robot, task=core.task.name))


def load_sb3(spec: PolicySpec, env: gym.Env) -> SB3Policy | ResidualPolicy:
    """``sb3:PATH.zip``, PATH possibly holding ``{robot}`` and ``{task}``."""
    path = fill_placeholders(spec.argument, env)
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
            path, f"{algorithm.__name__}.load fails: {type(exc).__name__}: {first_line(exc)}"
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
    if [cls for cls, _ in wrappers] != [ResidualOnController]:
        raise PolicyUnavailable(f"{path}: the benchmark replays only ResidualOnController, not {wrappers}")
    return ResidualPolicy(policy, ResidualOnController(env, **wrappers[0][1]))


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
        return env, load_sb3(PolicySpec("sb3", str(model), (str(model),)), env)
    except BaseException:
        env.close()
        raise


def _sb3_fields(argument: str) -> tuple[str, ...]:
    if not argument:
        raise ValueError("the sb3 spec needs a path: sb3:path/to/model.zip")
    return (argument,)


register_loader("sb3", load_sb3, _sb3_fields)
for _algo in ("ppo", "sac"):
    register_alias(_algo, f"sb3:{AGENTS_DIR}/{_algo}_{{robot}}_{{task}}.zip")
