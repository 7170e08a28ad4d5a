"""One training run: a Stable-Baselines3 (or SBX) agent from an rl-zoo3-style hyperparameter section.

:func:`train` builds the envs (:mod:`rollbot_gym.training.envs`) from a section of a hyperparameter
file (:mod:`rollbot_gym.training.hyperparams`), trains, evaluates every ``eval_freq`` steps on the
same seeded episodes, checkpoints every ``checkpoint_freq`` steps, and saves the agent with its
sidecar; it returns a :class:`TrainingRun`. ``rollbot-gym train`` is this function behind argparse.

Example (a few thousand steps, a minute on two cores)::

    from rollbot_gym.training import train
    from rollbot_gym.training.metrics import episode_metrics, run_episode

    run = train("rollbot_gym/RollbotNominal-v1", algo="ppo", seed=1000, n_timesteps=2048,
                hyperparams={"n_timesteps": 2048, "policy": "MlpPolicy", "n_envs": 4, "normalize": True,
                             "n_steps": 256, "batch_size": 256, "n_epochs": 1,
                             "policy_kwargs": "dict(net_arch=[32, 32])"},
                out="outputs/train/example", vec_env="batched", eval_freq=1024, eval_episodes=1)
    print(run.model_path, run.sidecar["timesteps"], run.sidecar["wall_time_s"])
    print(run.curve["success"])  # one value per evaluation
    env, policy = run.load_agent()  # from the sidecar alone, as the benchmark loads agents
    print(episode_metrics(run_episode(env, policy, seed=0))["tracking_rms"])

The run folder ``out`` (default ``outputs/train/<algo>_<robot>_<task>`` of the working directory)
receives:

- ``<name>.zip`` and ``<name>_vecnormalize.pkl``: the final model and its observation/reward
  normalisation statistics; ``<name>.yml``: its sidecar
  (:func:`rollbot_gym.training.policies.read_sidecar`); ``<name>_curve.csv``: the learning curve;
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
from rollbot_gym.training import atomic, set_torch_threads
from rollbot_gym.training.callbacks import MetricsEvalCallback, RunCheckpoint, SaveBest, read_curve
from rollbot_gym.training.envs import EVAL_SEED_OFFSET, run_name, training_envs
from rollbot_gym.training.envs import eval_envs as make_eval_envs
from rollbot_gym.training.hyperparams import (
    FIXED_ON_RESUME,
    Hyperparameters,
    algorithm,
    bare_env_id,
    learner_hyperparameters,
    load_section,
    parse_overrides,
    parse_section,
)
from rollbot_gym.training.interrupt import STOP_SIGNALS, StopOnFlag, stop_on_signals
from rollbot_gym.training.policies import (
    SIDECAR_KEYS,
    env_wrappers,
    load_agent,
    sb3_algorithm,
    sidecar_path,
    vecnormalize_path,
)
from rollbot_gym.training.sbx_algos import SBX_ALGOS

DEFAULT_ENV_ID = rollbot_gym.ROBOT_IDS["nominal"]
TRAIN_FOLDER = Path("outputs/train")  # relative: the working directory's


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
        """The agent and its env, from the sidecar (:func:`rollbot_gym.training.policies.load_agent`)."""
        return load_agent(self.sidecar_path, **overrides)


# -- pieces the run and the learning benchmark share --------------------------------------------------
def env_arguments(
    hyper: Hyperparameters, env_kwargs: dict[str, Any] | None = None, task: str | None = None
) -> dict[str, Any]:
    """The section's ``env_kwargs``, then ``env_kwargs``, then ``task`` (the task defaults to line)."""
    kwargs = {"task": "line", **hyper.env_kwargs, **(env_kwargs or {})}
    if task:
        kwargs["task"] = task
    return kwargs


def check_eval_envs(eval_envs: int, eval_episodes: int) -> None:
    """Between one env and one per episode (an env without an episode would only step)."""
    if not 1 <= eval_envs <= eval_episodes:
        raise ValueError(f"--eval-envs {eval_envs}: between 1 and --eval-episodes ({eval_episodes})")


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


def sidecar_wrapper(env_wrapper: Any) -> Any:
    """rl-zoo3's ``env_wrapper`` entry as the sidecar's ``wrapper``: null, or ``{class, kwargs}`` (a list
    of them for several)."""
    if not env_wrapper:
        return None
    items = [
        {"class": f"{cls.__module__}.{cls.__qualname__}", "kwargs": kwargs} for cls, kwargs in env_wrappers(env_wrapper)
    ]
    return items[0] if len(items) == 1 else items


def sidecar_entries(
    algo: str,
    env_id: str,
    env_kwargs: dict[str, Any],
    hyper: Hyperparameters,
    seed: int,
    n_envs: int,
    vec_env: str,
    eval_envs: int,
    hyperparameters: dict[str, Any],
) -> dict[str, Any]:
    """A sidecar's entries that do not change as the run goes on (``timesteps`` and ``wall_time_s``
    are filled in when it is written; ``vecnormalize`` and ``curve`` by :func:`save_final`)."""
    return {
        "algo": algo,
        "env_id": bare_env_id(env_id),
        "env_kwargs": env_kwargs,
        "vecnormalize": None,
        "wrapper": sidecar_wrapper(hyper.env_wrapper),
        "from_scratch": not hyper.env_wrapper,
        "vec_env_wrapper": sidecar_wrapper(hyper.vec_env_wrapper),
        "timesteps": 0,
        "seed": seed,
        "wall_time_s": 0.0,
        "n_envs": n_envs,
        "vec_env": vec_env,
        "eval_envs": eval_envs,
        "hyperparameters": hyperparameters,
        "versions": versions(algo),
    }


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


def build_model(
    algo: str,
    hyper: Hyperparameters,
    venv: VecEnv,
    out: Path,
    seed: int,
    resume: str | Path | None,
    overrides: dict[str, Any],
    verbose: int = 0,
) -> BaseAlgorithm:
    """A new model from the hyperparameters, or the one being resumed on the new envs."""
    cls = algorithm(algo)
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


def run_callbacks(
    out: Path,
    name: str,
    eval_env: VecEnv,
    eval_seed: int,
    n_envs: int,
    eval_freq: int,
    eval_episodes: int,
    checkpoint_freq: int,
    ledger: Any = None,
) -> list[BaseCallback]:
    """Periodic evaluation on the same seeded episodes each time (keeping the best model, and the
    learning curve in ``eval/metrics.csv``) and checkpoints with their ledgers; frequencies in total
    env steps."""
    evaluation = MetricsEvalCallback(
        eval_env,
        eval_seed,
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_freq // n_envs, 1),
        best_model_save_path=None,
        log_path=str(out / "eval"),
        deterministic=True,
        callback_on_new_best=SaveBest(out),  # best_model.zip and its statistics, atomically
    )
    checkpoints = RunCheckpoint(max(checkpoint_freq // n_envs, 1), out / "checkpoints", name_prefix=name, ledger=ledger)
    return [evaluation, checkpoints]


def train(
    env_id: str = DEFAULT_ENV_ID,
    *,
    algo: str = "ppo",
    hyperparams: str | Path | dict[str, Any] | None = None,
    overrides: dict[str, Any] | Sequence[str] | None = None,
    seed: int = 0,
    n_timesteps: int | None = None,
    out: str | Path | None = None,
    name: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    task: str | None = None,
    n_envs: int | None = None,
    vec_env: str = "dummy",
    eval_freq: int = 25_000,
    eval_episodes: int = 5,
    eval_envs: int = 1,
    checkpoint_freq: int = 100_000,
    nthread: int = 1,
    torch_threads: int = 1,
    resume: str | Path | None = None,
    export: str | Path | None = None,
    progress_bar: bool = False,
    verbose: int = 0,
    stop_signals: Sequence[int] = STOP_SIGNALS,
) -> TrainingRun:
    """Train one agent; returns its files, sidecar and summary (also written to ``<out>/run.yml``).

    ``hyperparams``: None for ``baselines/<algo>.yml`` (or the package's copy), a file's path, or a
    section as a dict (what one env ID's key of a file holds); the env's section is taken from a
    file. ``overrides`` replace its entries (rl-zoo3's ``--hyperparams``: a dict, or ``KEY=VALUE``
    strings). ``n_timesteps``: env steps
    to train (default: the section's, or what is left of them on a resume). ``env_kwargs`` go over the
    section's; ``task`` over both (default line). ``n_envs``: default the section's. ``vec_env``:
    ``"dummy"``, ``"subproc"`` or ``"batched"`` (on ``nthread`` MuJoCo threads). Evaluation every
    ``eval_freq`` env steps, ``eval_episodes`` fixed episodes in ``eval_envs`` envs side by side.
    ``export``: a folder that also receives the final agent's files. ``stop_signals``: the signals
    that stop the run cleanly (empty: none are handled). Raises ``ValueError``, ``KeyError`` or
    ``FileNotFoundError`` before training for arguments it cannot run with.
    """
    overrides = parse_overrides(overrides)
    check_eval_envs(eval_envs, eval_episodes)
    algorithm(algo)  # the sbx extra's absence, before anything is built
    if resume:
        check_resume(resume, algo)
    conf, section = load_section(algo, env_id, hyperparams, overrides)
    hyper = learner_hyperparameters(algo, parse_section(section))
    n_envs = n_envs or hyper.n_envs
    env_kwargs = env_arguments(hyper, env_kwargs, task)
    name = name or run_name(algo, env_id, env_kwargs["task"], residual=bool(hyper.env_wrapper))
    out = Path(out) if out else TRAIN_FOLDER / name
    out.mkdir(parents=True, exist_ok=True)
    set_torch_threads(torch_threads)
    resumed = resumed_sidecar(resume)
    earlier_wall = float(resumed.get("wall_time_s") or 0.0)
    resume_stats = vecnormalize_path(resume) if resume and hyper.normalize is not None else None
    entries = sidecar_entries(
        algo,
        env_id,
        env_kwargs,
        hyper,
        seed,
        n_envs,
        vec_env,
        eval_envs,
        trained_hyperparameters(resumed, section, overrides),
    )

    with stop_on_signals(stop_signals) as flag:
        venv = training_envs(
            env_id,
            n_envs,
            seed,
            env_kwargs,
            vec_env,
            out / "monitor",
            hyper.env_wrapper,
            hyper.vec_env_wrapper,
            hyper.normalize,
            resume_stats,
            nthread,
        )
        eval_env = None
        try:
            eval_env = make_eval_envs(
                env_id,
                seed,
                env_kwargs,
                hyper.normalize is not None,
                hyper.env_wrapper,
                vec_env,
                hyper.vec_env_wrapper,
                eval_envs,
            )
            model = build_model(algo, hyper, venv, out, seed, resume, overrides, verbose)
            steps = n_timesteps if n_timesteps is not None else max(hyper.n_timesteps - model.num_timesteps, 0)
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
                    *run_callbacks(
                        out,
                        name,
                        eval_env,
                        seed + EVAL_SEED_OFFSET,
                        n_envs,
                        eval_freq,
                        eval_episodes,
                        checkpoint_freq,
                        ledger,
                    ),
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
        "env_id": bare_env_id(env_id),
        "env_kwargs": env_kwargs,
        "seed": seed,
        "n_envs": n_envs,
        "vec_env": vec_env,
        "conf": str(conf) if conf else None,
        "hyperparameters": section,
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
