"""One training run: a Stable-Baselines3 (or SBX) agent from an rl-zoo3-style hyperparameter section.

:func:`train` builds the envs (:mod:`rollbot_gym.training.envs`) from an
:class:`~rollbot_gym.training.experiment.Experiment` (a section of a hyperparameter file,
:mod:`rollbot_gym.training.hyperparams`, and the run's settings), trains, evaluates every ``eval_freq`` steps on the
same seeded episodes, checkpoints every ``checkpoint_freq`` steps, and saves the agent with its
sidecar; it returns a :class:`TrainingRun`. ``rollbot-gym train`` is this function behind argparse.

Example (a few thousand steps, a minute on two cores)::

    from rollbot_gym.agents.episodes import episode_metrics, run_episode
    from rollbot_gym.training import Experiment, train

    run = train(Experiment("rollbot_gym/RollbotNominal-v1", algo="ppo", seed=1000, n_timesteps=2048,
                           hyperparams={"n_timesteps": 2048, "policy": "MlpPolicy", "n_envs": 4, "normalize": True,
                                        "n_steps": 256, "batch_size": 256, "n_epochs": 1,
                                        "policy_kwargs": "dict(net_arch=[32, 32])"},
                           out="outputs/train/example", vec_env="batched", eval_freq=1024, eval_episodes=1))
    print(run.model_path, run.sidecar["timesteps"], run.sidecar["wall_time_s"])
    print(run.curve["success"])  # one value per evaluation
    env, policy = run.load_agent()  # from the sidecar alone, as the benchmark loads agents
    print(episode_metrics(run_episode(env, policy, seed=0))["tracking_rms"])

The run folder ``out`` (default ``outputs/train/<algo>_<robot>_<task>`` of the working directory)
receives:

- ``<name>.zip`` and ``<name>_vecnormalize.pkl``: the final model and its observation/reward
  normalisation statistics; ``<name>.yml``: its sidecar, the experiment and what the run measured
  (:func:`rollbot_gym.agents.sidecar.read_sidecar`); ``<name>_curve.csv``: the learning curve;
- ``best_model.zip`` (+ ``best_model_vecnormalize.pkl``): the best model of the periodic
  evaluations, whose results are in ``eval/evaluations.npz`` and ``eval/metrics.csv``;
- ``checkpoints/``: models, statistics and sidecars (the run's ledger: steps, wall time so far)
  every ``checkpoint_freq`` steps;
- ``tb/``: TensorBoard logs; ``monitor/``: episode logs;
- ``run.yml``: what was run (arguments, hyperparameters, versions) and how fast.

Models, statistics and sidecars are written atomically (:mod:`rollbot_gym.training.atomic`). On
``SIGINT`` or ``SIGTERM`` (``stop_signals``) the run stops at the next step and saves as at its end,
its sidecar saying ``interrupted: true``; a second signal stops it at once
(:mod:`rollbot_gym.training.interrupt`); the previous handlers are back when :func:`train` returns.

``resume=MODEL.zip`` loads a model and the statistics beside it and trains on: until the section's
``n_timesteps`` are done, or ``n_timesteps`` more. Its sidecar (a checkpoint's included) carries the
earlier wall time on. SAC resumes with an empty replay buffer (buffers are not saved: they reach
hundreds of MB). ``overrides`` replace entries of the section; on a resume those it names (a
learning rate, ``gradient_steps``, ``target_entropy``, not the networks' shapes) replace the saved
model's.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

import rollbot_gym
from rollbot_gym.agents.saved import sb3_algorithm, vecnormalize_path
from rollbot_gym.agents.sb3 import load_agent
from rollbot_gym.agents.sbx import SBX_ALGOS
from rollbot_gym.agents.sidecar import SIDECAR_KEYS, sidecar_path
from rollbot_gym.seeds import EVAL_SEED_OFFSET
from rollbot_gym.training import atomic, set_torch_threads
from rollbot_gym.training.callbacks import MetricsEvalCallback, RunCheckpoint, SaveBest, read_curve
from rollbot_gym.training.envs import recipe_eval_envs, training_envs
from rollbot_gym.training.experiment import Experiment, Recipe
from rollbot_gym.training.hyperparams import FIXED_ON_RESUME, algorithm, bare_env_id
from rollbot_gym.training.interrupt import STOP_SIGNALS, StopOnFlag, stop_on_signals


@dataclass
class TrainingRun:
    """What :func:`train` made: the agent's files, its sidecar, and the run's summary (``run.yml``)."""

    out: Path  # the run folder
    name: str  # the stem of the agent's files
    model_path: Path
    vecnormalize_path: Path | None  # None without normalisation
    sidecar_path: Path
    curve_path: Path | None  # None where no evaluation ran
    sidecar: dict[str, Any]
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)  # everything saved, exported copies included
    interrupted: bool = False  # stopped early by a signal (the sidecar says so too)
    signal: int | None = None  # the stop signal received, if any

    @property
    def timesteps(self) -> int:
        """Env steps the agent has trained, earlier runs of a resume included."""
        return int(self.sidecar["timesteps"])

    @property
    def curve(self) -> dict[str, np.ndarray] | None:
        """The learning curve (:func:`rollbot_gym.training.callbacks.read_curve`), or None."""
        return read_curve(self.curve_path) if self.curve_path is not None else None

    def load_agent(self, **overrides: Any) -> tuple[gym.Env, Any]:
        """The agent and its env, from the sidecar (:func:`rollbot_gym.agents.sb3.load_agent`)."""
        return load_agent(self.sidecar_path, **overrides)


# -- pieces the run and the learning benchmark share --------------------------------------------------
def check_resume(resume: str | Path, algo: str) -> None:
    """A model to resume must exist and come from ``algo``."""
    if not Path(resume).is_file():
        raise FileNotFoundError(f"--resume {resume}: no such model")
    saved_by = sb3_algorithm(resume)
    if saved_by is not algorithm(algo):
        raise ValueError(f"--resume {resume} was saved by {saved_by.__name__}, not {algo}")


def own_cpu_seconds() -> float:
    """User + system CPU time of this process so far."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def worker_cpu_seconds(venv: VecEnv) -> float:
    """User + system CPU time of the ``SubprocVecEnv`` workers so far (from Linux's /proc; 0 elsewhere).

    The workers are the forkserver's children, not this process's, so ``RUSAGE_CHILDREN`` misses them.
    """
    total = 0.0
    for process in getattr(venv.unwrapped, "processes", []):
        stat = Path(f"/proc/{process.pid}/stat")
        if stat.exists():
            fields = stat.read_text().rpartition(")")[2].split()  # fields from the 3rd (state) on
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime
    return total


def versions(algo: str = "ppo") -> dict[str, str]:
    """Versions of the packages that shape a run of ``algo`` (SBX's and JAX's for ``sbx-...``)."""
    import mujoco
    import stable_baselines3
    import torch

    modules = {
        "rollbot_gym": rollbot_gym,
        "gymnasium": gym,
        "mujoco": mujoco,
        "stable_baselines3": stable_baselines3,
        "torch": torch,
    }
    if algo in SBX_ALGOS:
        import jax
        import sbx

        modules |= {"sbx": sbx, "jax": jax}
    return {"python": sys.version.split()[0], **{name: str(module.__version__) for name, module in modules.items()}}


def save_final(model: BaseAlgorithm, out: Path, name: str, export: Path | None, sidecar: dict[str, Any]) -> list[Path]:
    """``<name>.zip``, ``<name>_vecnormalize.pkl``, the learning curve ``<name>_curve.csv`` and the
    sidecar ``<name>.yml`` (``sidecar`` plus those files' names) in ``out`` (and copies in
    ``export``), each written atomically: what it takes to run the agent again, and how it learned.
    The sidecar comes last: where it names files, they are whole."""
    files = [atomic.save_model(model, out / f"{name}.zip")]
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        files.append(atomic.save_vecnormalize(normalizer, vecnormalize_path(files[0])))
    curve = out / "eval" / "metrics.csv"
    if curve.is_file():  # the learning curve, beside the agent for the README's figures
        files.append(atomic.copy(curve, out / f"{name}_curve.csv"))
    sidecar = {
        **sidecar,
        "vecnormalize": files[1].name if normalizer is not None else None,
        "curve": files[-1].name if curve.is_file() else None,
    }
    files.append(atomic.write_yaml(sidecar_path(files[0]), {key: sidecar[key] for key in SIDECAR_KEYS} | sidecar))
    if export is not None:
        export.mkdir(parents=True, exist_ok=True)
        files += [atomic.copy(file, export / file.name) for file in files]
    return files


# -- the run ------------------------------------------------------------------------------------------
def resumed_sidecar(resume: str | Path | None) -> dict[str, Any]:
    """The sidecar of the model being resumed, a checkpoint's ledger included (empty for a new run,
    or a model without one)."""
    if not resume or not sidecar_path(resume).is_file():
        return {}
    return yaml.safe_load(sidecar_path(resume).read_text()) or {}


def trained_hyperparameters(
    resumed: dict[str, Any], section: dict[str, Any], overrides: dict[str, Any]
) -> dict[str, Any]:
    """What the model was trained with: the section (overrides included) for a new run; for a
    resume, the resumed model's record with the overrides it changed (the file's networks and the
    like do not apply to it)."""
    recorded = resumed.get("hyperparameters")
    if recorded is None:
        return section
    return {**recorded, **overrides}


def build_model(recipe: Recipe, venv: VecEnv, resume: str | Path | None, verbose: int = 0) -> BaseAlgorithm:
    """A new model from the hyperparameters, or the one being resumed on the new envs."""
    cls, hyper, overrides, out, seed = (
        algorithm(recipe.algo),
        recipe.hyper,
        recipe.overrides(),
        recipe.out,
        recipe.experiment.seed,
    )
    if resume:
        # Only what the overrides name changes on a resume; the rest is the saved model's.
        frozen = sorted(set(overrides) & FIXED_ON_RESUME)
        if frozen:
            raise ValueError(f"--hyperparams {', '.join(frozen)}: fixed by the model being resumed")
        # vec_env_wrapper wraps the envs, not the model
        changed = {key: hyper.algo_kwargs[key] for key in overrides if key != "vec_env_wrapper"}
        model = cls.load(resume, env=venv, device="cpu", tensorboard_log=str(out / "tb"), **changed)
        model.set_random_seed(seed)
        return model
    return cls(env=venv, seed=seed, device="cpu", tensorboard_log=str(out / "tb"), verbose=verbose, **hyper.algo_kwargs)


def run_callbacks(recipe: Recipe, eval_env: VecEnv, ledger: Any = None) -> list[BaseCallback]:
    """Periodic evaluation on the same seeded episodes each time (keeping the best model, and the
    learning curve in ``eval/metrics.csv``) and checkpoints with their ledgers; frequencies in total
    env steps."""
    experiment, out, name, n_envs = recipe.experiment, recipe.out, recipe.name, recipe.n_envs
    evaluation = MetricsEvalCallback(
        eval_env,
        experiment.seed + EVAL_SEED_OFFSET,
        n_eval_episodes=experiment.eval_episodes,
        eval_freq=max(experiment.eval_freq // n_envs, 1),
        best_model_save_path=None,
        log_path=str(out / "eval"),
        deterministic=True,
        callback_on_new_best=SaveBest(out),  # best_model.zip and its statistics, atomically
    )
    checkpoints = RunCheckpoint(
        max(experiment.checkpoint_freq // n_envs, 1), out / "checkpoints", name_prefix=name, ledger=ledger
    )
    return [evaluation, checkpoints]


def train(
    experiment: Experiment,
    *,
    resume: str | Path | None = None,
    export: str | Path | None = None,
    progress_bar: bool = False,
    verbose: int = 0,
    stop_signals: Sequence[int] = STOP_SIGNALS,
) -> TrainingRun:
    """Train the agent of ``experiment``; returns its files, sidecar and summary (also written to
    ``<out>/run.yml``).

    ``resume``: a model to train on (its statistics beside it): until the section's ``n_timesteps``
    are done, or the experiment's ``n_timesteps`` more. ``export``: a folder that also receives the
    final agent's files. ``stop_signals``: the signals that stop the run cleanly (empty: none are
    handled). Raises ``ValueError``, ``KeyError`` or ``FileNotFoundError`` before training for an
    experiment it cannot run.
    """
    experiment.check()
    if resume:
        check_resume(resume, experiment.algo)
    recipe = experiment.resolve()
    algo, hyper, name, out, seed = recipe.algo, recipe.hyper, recipe.name, recipe.out, experiment.seed
    out.mkdir(parents=True, exist_ok=True)
    set_torch_threads(experiment.torch_threads)
    resumed = resumed_sidecar(resume)
    earlier_wall = float(resumed.get("wall_time_s") or 0.0)
    resume_stats = vecnormalize_path(resume) if resume and hyper.normalize is not None else None
    entries = recipe.sidecar_entries(trained_hyperparameters(resumed, recipe.section, recipe.overrides()))
    if resumed.get("from_scratch") is False:  # a model cloned from a controller stays one (rollbot-gym clone)
        entries["from_scratch"] = False
        entries["start"] = resumed.get("start")

    with stop_on_signals(stop_signals) as flag:
        venv = training_envs(recipe, seed, out / "monitor", resume_stats)
        eval_env = None
        try:
            eval_env = recipe_eval_envs(recipe, seed)
            model = build_model(recipe, venv, resume, verbose)
            budget = experiment.n_timesteps
            steps = budget if budget is not None else max(hyper.n_timesteps - model.num_timesteps, 0)
            start_steps, started, cpu = model.num_timesteps, time.perf_counter(), own_cpu_seconds()

            def ledger() -> dict[str, Any]:  # the sidecar's entries as of now, for a checkpoint
                return {
                    **entries,
                    "timesteps": int(model.num_timesteps),
                    "wall_time_s": round(time.perf_counter() - started + earlier_wall, 1),
                }

            if steps > 0 and not flag:
                callbacks = [
                    StopOnFlag(flag),
                    *run_callbacks(recipe, eval_env, ledger),
                ]
                model.learn(
                    steps,
                    callback=callbacks,
                    tb_log_name=name,
                    reset_num_timesteps=not resume,
                    progress_bar=progress_bar,
                )
            wall = time.perf_counter() - started
            cpu = own_cpu_seconds() - cpu + worker_cpu_seconds(venv)
            interrupted = bool(flag)
            trained = model.num_timesteps - start_steps
            sidecar = {**entries, "timesteps": int(model.num_timesteps), "wall_time_s": round(wall + earlier_wall, 1)}
            if interrupted:
                sidecar["interrupted"] = True
            files = save_final(model, out, name, Path(export) if export else None, sidecar)
        finally:
            venv.close()
            if eval_env is not None:
                eval_env.close()
    summary = {
        "algo": algo,
        "env_id": bare_env_id(recipe.env_id),
        "env_kwargs": recipe.env_kwargs,
        "seed": seed,
        "n_envs": recipe.n_envs,
        "vec_env": experiment.vec_env,
        "conf": str(recipe.conf) if recipe.conf else None,
        "hyperparameters": recipe.section,
        "resumed_from": str(resume) if resume else None,
        "total_timesteps": int(model.num_timesteps),
        "steps_this_run": int(trained),
        "wall_seconds": round(wall, 2),
        "steps_per_second": round(trained / wall, 1) if wall > 0 else None,
        "cpu_minutes": round(cpu / 60, 2),
        "files": [str(f) for f in files],
        "versions": entries["versions"],
        "interrupted": interrupted,
    }
    atomic.write_yaml(out / "run.yml", summary)
    model_path = out / f"{name}.zip"
    written = yaml.safe_load(sidecar_path(model_path).read_text())
    return TrainingRun(
        out=out,
        name=name,
        model_path=model_path,
        vecnormalize_path=vecnormalize_path(model_path) if written["vecnormalize"] else None,
        sidecar_path=sidecar_path(model_path),
        curve_path=out / written["curve"] if written["curve"] else None,
        sidecar=written,
        summary=summary,
        files=files,
        interrupted=interrupted,
        signal=flag.signum,
    )
