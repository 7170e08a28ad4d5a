"""The vector envs of a training run: the training envs, their normaliser, and the evaluation envs.

``n_envs`` copies of the env run in this process (``vec_env="dummy"``, SB3's ``DummyVecEnv``), one
process each (``"subproc"``, ``SubprocVecEnv``, built from the ``"rollbot_gym:..."`` ID spelling so
that forkserver workers register the envs themselves; the workers ignore ``SIGINT``, so that a
Ctrl-C reaches the run, which stops and saves, rather than killing them), or all in one MuJoCo batch
(``"batched"``, :class:`rollbot_gym.envs.sb3.RollbotSb3VecEnv`). Observations and rewards are
normalised by ``VecNormalize`` where the hyperparameters say ``normalize`` (:func:`normalized`); the
evaluation envs (:func:`eval_envs`) mirror the training envs' wrappers with their normalisation frozen.

Requires Stable-Baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import functools
import importlib.util
import signal
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecEnvWrapper, VecMonitor, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from rollbot_gym.agents.episodes import EpisodeMetrics
from rollbot_gym.agents.wrapping import apply_wrappers, env_wrappers
from rollbot_gym.seeds import EVAL_SEED_OFFSET  # evaluation env i is seeded seed + EVAL_SEED_OFFSET + i
from rollbot_gym.training.experiment import VEC_ENVS, Recipe
from rollbot_gym.training.hyperparams import bare_env_id

if TYPE_CHECKING:
    from rollbot_gym.agents.residual import ResidualOnController

MONITOR_KEYS = ("is_success", "episode_energy")  # last-step values: the outcome and the episode total


def importable_env_id(env_id: str) -> str:
    """The ``"module:ns/Name-v0"`` spelling, so that subprocess workers import the namespace's package."""
    if ":" in env_id or "/" not in env_id:
        return env_id
    namespace = env_id.split("/")[0]
    return f"{namespace}:{env_id}" if importlib.util.find_spec(namespace) else env_id


def robot_name(env_id: str) -> str:
    """The robot an env ID names, for file names: ``RollbotVSS-v1`` gives ``vss``,
    ``RollbotVSSLocking-v1`` gives ``vsslocking``."""
    return gym.spec(bare_env_id(env_id)).name.removeprefix("Rollbot").lower()


def run_name(algo: str, env_id: str, task: str, residual: bool = False) -> str:
    """``<algo>_<robot>_<task>``, the stem of the saved model; ``<algo>_residual_<robot>_<task>``
    for an agent trained through an env wrapper."""
    return f"{algo}{'_residual' if residual else ''}_{robot_name(env_id)}_{task}"


def _worker_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gym.make`` as ``make_vec_env`` calls it, in a ``SubprocVecEnv`` worker that leaves
    ``SIGINT`` to the training process (a terminal's Ctrl-C reaches the whole process group)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return gym.make(env_id, render_mode="rgb_array", **kwargs)
    except TypeError:
        return gym.make(env_id, **kwargs)


def make_envs(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    vec_env: str = "dummy",
    monitor_dir: Path | None = None,
    env_wrapper: Any = None,
    nthread: int = 1,
) -> VecEnv:
    """``n_envs`` monitored copies: ``DummyVecEnv``, ``SubprocVecEnv`` (one process each; not for one
    env), or ``"batched"``: the robots in one MuJoCo batch (``RollbotSb3VecEnv``), seeded as
    ``make_vec_env`` seeds its copies, on ``nthread`` MuJoCo threads."""
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env {vec_env!r}: one of {', '.join(VEC_ENVS)}")
    if vec_env == "batched":
        return batched_envs(env_id, n_envs, seed, env_kwargs, monitor_dir, env_wrapper, nthread)
    subproc = vec_env == "subproc" and n_envs > 1
    make = functools.partial(_worker_env, importable_env_id(env_id)) if subproc else importable_env_id(env_id)
    return make_vec_env(
        make,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=env_kwargs,
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
        monitor_dir=str(monitor_dir) if monitor_dir else None,
        monitor_kwargs={"info_keywords": MONITOR_KEYS},
        wrapper_class=functools.partial(apply_wrappers, entries=env_wrappers(env_wrapper)) if env_wrapper else None,
    )


def batched_envs(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    monitor_dir: Path | None,
    env_wrapper: Any,
    nthread: int = 1,
) -> VecEnv:
    """The native batched env behind SB3's ``VecEnv``, with ``VecMonitor`` logging one file."""
    from rollbot_gym.agents.residual import ResidualOnController
    from rollbot_gym.envs.sb3 import RollbotSb3VecEnv

    wrappers = env_wrappers(env_wrapper) if env_wrapper else []
    if any(cls is not ResidualOnController for cls, _ in wrappers) or len(wrappers) > 1:
        raise ValueError(
            "--vec-env batched steps the bare robots in one MuJoCo batch; of env_wrapper entries it takes "
            "one ResidualOnController (run as VecResidualOnController); others need --vec-env dummy or subproc"
        )
    spec = gym.spec(bare_env_id(env_id))
    venv = RollbotSb3VecEnv(
        n_envs, nthread=nthread, max_episode_steps=spec.max_episode_steps, **{**spec.kwargs, **env_kwargs}
    )
    venv.seed(seed)  # robot i gets seed + i, as with make_vec_env
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    filename = str(monitor_dir / "batched") if monitor_dir else None
    monitored = VecMonitor(venv, filename=filename, info_keywords=MONITOR_KEYS)
    for _, kwargs in wrappers:  # the residual's controller, built on one robot of the same configuration
        return VecResidualOnController(
            monitored, ResidualOnController(gym.make(bare_env_id(env_id), **{**spec.kwargs, **env_kwargs}), **kwargs)
        )
    return monitored


def normalized(venv: VecEnv, normalize: dict[str, Any] | None, resume_stats: Path | None) -> VecEnv:
    """Wrap in ``VecNormalize``: fresh, or the statistics of a run being resumed (and updated on)."""
    if resume_stats is not None:
        venv = VecNormalize.load(str(resume_stats), venv)
        venv.training = True
        return venv
    return VecNormalize(venv, **normalize) if normalize is not None else venv


def training_envs(
    recipe: Recipe, seed: int, monitor_dir: Path | None = None, resume_stats: Path | None = None
) -> VecEnv:
    """What a run of ``recipe`` trains on, robot ``i`` seeded ``seed + i``: :func:`make_envs`, then the
    training-only VecEnv wrappers (reward shaping, rl-zoo3's ``vec_env_wrapper``) under the normaliser
    (:func:`normalized`; ``resume_stats``: the statistics of a run being resumed)."""
    experiment, hyper = recipe.experiment, recipe.hyper
    venv = make_envs(
        recipe.env_id,
        recipe.n_envs,
        seed,
        recipe.env_kwargs,
        experiment.vec_env,
        monitor_dir,
        hyper.env_wrapper,
        experiment.nthread,
    )
    if hyper.vec_env_wrapper:
        venv = apply_wrappers(venv, env_wrappers(hyper.vec_env_wrapper))
    return normalized(venv, hyper.normalize, resume_stats)


def recipe_eval_envs(recipe: Recipe, seed: int) -> VecEnv:
    """The evaluation envs of a run of ``recipe`` (:func:`eval_envs`, mirroring :func:`training_envs`)."""
    experiment, hyper = recipe.experiment, recipe.hyper
    return eval_envs(
        recipe.env_id,
        seed,
        recipe.env_kwargs,
        hyper.normalize is not None,
        hyper.env_wrapper,
        experiment.vec_env,
        hyper.vec_env_wrapper,
        experiment.eval_envs,
    )


def _metered(env: gym.Env, entries: list) -> gym.Env:
    return EpisodeMetrics(apply_wrappers(env, entries))


def _eval_env(env_id: str, env_kwargs: dict[str, Any], entries: list) -> gym.Env:
    return _metered(gym.make(env_id, **env_kwargs), entries)


class PassThrough(VecEnvWrapper):
    """A layer that changes nothing: stands in the evaluation env for each training-only VecEnv
    wrapper, so that SB3's statistics sync finds the same chain of wrappers in both."""

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        return self.venv.step_wait()


def eval_envs(
    env_id: str,
    seed: int,
    env_kwargs: dict[str, Any],
    normalize: bool,
    env_wrapper: Any = None,
    vec_env: str = "dummy",
    vec_env_wrapper: Any = None,
    n_envs: int = 1,
) -> VecEnv:
    """The envs of evaluation (``n_envs`` in one ``DummyVecEnv``, env ``i`` seeded ``seed + 10000 + i``;
    SB3's ``evaluate_policy`` gives env ``i`` ``(episodes + i) // n_envs`` of the episodes), each
    reporting its episodes' metrics (``EpisodeMetrics``); its ``VecNormalize`` is frozen and the
    callback copies the training stats in. Its wrappers mirror the training env's (``VecMonitor``
    under batched training), as SB3's stats sync requires; each env is monitored once
    (``make_vec_env``'s ``Monitor``, or the ``VecMonitor`` alone)."""
    entries = env_wrappers(env_wrapper) if env_wrapper else []
    if vec_env == "batched":
        make = functools.partial(_eval_env, importable_env_id(env_id), env_kwargs, entries)
        venv: VecEnv = VecMonitor(DummyVecEnv([make] * n_envs))
        venv.seed(seed + EVAL_SEED_OFFSET)
        for _ in entries:  # the batched training env runs its residual as a VecEnv layer (batched_envs)
            venv = PassThrough(venv)
    else:
        venv = make_vec_env(
            importable_env_id(env_id),
            n_envs=n_envs,
            seed=seed + EVAL_SEED_OFFSET,
            env_kwargs=env_kwargs,
            vec_env_cls=DummyVecEnv,
            wrapper_class=functools.partial(_metered, entries=entries),
        )
    for _ in env_wrappers(vec_env_wrapper) if vec_env_wrapper else []:
        venv = PassThrough(venv)
    return VecNormalize(venv, training=False, norm_reward=False) if normalize else venv


class VecResidualOnController(VecEnvWrapper):
    """:class:`ResidualOnController` over a batch of robots (the batched env's, under SB3's ``VecEnv``):
    robot ``i`` receives ``clip(controller(obs_i) + scale * action_i, -1, 1)``, the controller keeping
    each robot's memory across its episode. ``residual`` is a :class:`ResidualOnController` of one
    robot of the same configuration, whose controller and scales it shares: the training env is
    batched, the evaluation and the replay of the saved agent run that single-robot wrapper on the
    single env, with the same arithmetic."""

    def __init__(self, venv: VecEnv, residual: ResidualOnController):
        super().__init__(venv)
        self.controller, self.scale = residual.controller, residual.scale
        self._observation: Any = None
        self._memory: np.ndarray | None = None
        self._starts = np.ones(self.num_envs, dtype=bool)

    def reset(self) -> VecEnvObs:
        self._observation = self.venv.reset()
        self._memory, self._starts = None, np.ones(self.num_envs, dtype=bool)
        return self._observation

    def step_async(self, actions: np.ndarray) -> None:
        assert self._observation is not None, "reset() first"  # (SB3 resets before it steps)
        base, self._memory = self.controller.predict(self._observation, self._memory, self._starts)
        combined = np.clip(base + self.scale * np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        self.venv.step_async(combined.astype(np.float32))

    def step_wait(self) -> VecEnvStepReturn:
        observation, rewards, dones, infos = self.venv.step_wait()
        self._observation, self._starts = observation, np.asarray(dones, dtype=bool)
        return observation, rewards, dones, infos
