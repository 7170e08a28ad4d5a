"""Train a Stable-Baselines3 agent on a rollbot_gym environment, from an rl-zoo3-style YAML file.

    rollbot-gym train --algo ppo --env-id rollbot_gym/RollbotVSS-v1 --task line \\
        --seed 0 --out outputs/train/ppo_vss_line --export baselines/agents

(``python scripts/train.py`` in a checkout is the same command.) The hyperparameter file (default
``baselines/<algo>.yml`` of the working directory where it exists, else the copy the package ships)
has rl-zoo3's layout: a top-level key per env id (or ``default``) holding ``n_timesteps``,
``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` (a Python expression in a string; ``nn`` is ``torch.nn``), optionally
``env_kwargs``, and the algorithm's own arguments; ``lin_<x>`` for ``learning_rate`` or
``clip_range`` is a linear decay from x to 0. The same file therefore works with
``python -m rl_zoo3.train --gym-packages rollbot_gym --algo ppo --env rollbot_gym/RollbotVSS-v1
--conf-file baselines/ppo.yml``, and this command takes rl-zoo3's flag names beside its own:
``--env``, ``--conf-file``, ``-n``/``--n-timesteps``, ``-i``/``--trained-agent``, ``--save-freq``,
``--hyperparams``, ``--eval-freq``, ``--eval-episodes``, ``--seed``, ``--vec-env``.

``n_envs`` copies of the env run in this process (``DummyVecEnv``), or one process each with
``--vec-env subproc`` (``SubprocVecEnv``, built from the ``"rollbot_gym:..."`` id spelling so
that forkserver workers register the envs themselves), or all in one MuJoCo batch with
``--vec-env batched`` (``rollbot_gym.envs.sb3.RollbotSb3VecEnv``). Observations and rewards are normalised
by ``VecNormalize`` when the file says ``normalize``; a separate env, its normalisation frozen
(``training=False``, ``norm_reward=False``) and synced from training, is evaluated every
``--eval-freq`` steps.

The run folder ``--out`` (default ``outputs/train/<algo>_<robot>_<task>``, from the working
directory) receives:

- ``<algo>_<robot>_<task>.zip`` and ``<algo>_<robot>_<task>_vecnormalize.pkl``: the final model
  and its observation/reward normalisation statistics;
- ``best_model.zip`` (+ ``best_model_vecnormalize.pkl``): the best model of the periodic
  evaluations, whose results are in ``eval/evaluations.npz``;
- ``checkpoints/``: models and statistics every ``--checkpoint-freq`` steps;
- ``tb/``: TensorBoard logs (``tensorboard --logdir <out>/tb``); ``monitor/``: episode logs;
- ``run.yml``: what was run (arguments, hyperparameters, versions) and how fast.

``--resume MODEL.zip`` loads a model and the statistics beside it and trains on: by default
until the file's ``n_timesteps`` are done, or ``--timesteps`` more. SAC resumes with an empty
replay buffer (buffers are not saved: they reach hundreds of MB). ``--hyperparams KEY=VALUE ...``
overrides entries of the file; on a resume those it names (a learning rate, ``gradient_steps``,
``target_entropy``, not the networks' shapes) replace the saved model's.
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import os
import resource
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import (DummyVecEnv, SubprocVecEnv, VecEnv, VecEnvWrapper, VecMonitor,
                                              VecNormalize)

import rollbot_gym
from rollbot_gym.training.callbacks import MetricsEvalCallback
from rollbot_gym.cli.common import hyperparameter_file
from rollbot_gym.training.metrics import EpisodeMetrics
from rollbot_gym.training.policies import (
    apply_wrappers,
    env_wrappers,
    parse_env_kwargs,
    sb3_algorithm,
    SIDECAR_KEYS,
    sidecar_path,
    vecnormalize_path,
)
from rollbot_gym.training.sbx_algos import SBX_ALGOS, hyperparameter_stem, jax_policy_kwargs, sbx_algorithm
from rollbot_gym.sim.tasks import TASKS

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
EVALUATED = ("policy_kwargs", "replay_buffer_kwargs")  # Python expressions in strings, as in rl-zoo3
EXPRESSION_NAMES = {"dict": dict, "list": list, "tuple": tuple, "nn": torch.nn, "th": torch}
MONITOR_KEYS = ("is_success", "episode_energy")  # last-step values: the outcome and the episode total
EVAL_SEED_OFFSET = 10_000
# Arguments that shape the saved networks or buffers: a resumed model keeps its own.
FIXED_ON_RESUME = {"policy", "policy_kwargs", "buffer_size", "replay_buffer_class", "replay_buffer_kwargs",
                   "ent_coef", "n_envs", "normalize", "env_kwargs", "env_wrapper", "n_timesteps"}


# -- hyperparameters ---------------------------------------------------------------------------------
@dataclass
class Hyperparameters:
    """One section of a hyperparameter file, split by who consumes it."""

    n_timesteps: int
    n_envs: int
    normalize: dict[str, Any] | None  # VecNormalize keyword arguments, or None for no normalisation
    env_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]  # for the algorithm's constructor, policy included
    env_wrapper: Any = None  # rl-zoo3's env_wrapper entry, as written in the file (see env_wrappers)
    vec_env_wrapper: Any = None  # rl-zoo3's vec_env_wrapper entry: VecEnv wrappers of training only


def bare_env_id(env_id: str) -> str:
    """``"module:ns/Name-v0"`` -> ``"ns/Name-v0"``: the id as registered and as keyed in the files."""
    return env_id.rpartition(":")[2]


def importable_env_id(env_id: str) -> str:
    """The ``"module:ns/Name-v0"`` spelling, so that subprocess workers import the namespace's package."""
    if ":" in env_id or "/" not in env_id:
        return env_id
    namespace = env_id.split("/")[0]
    return f"{namespace}:{env_id}" if importlib.util.find_spec(namespace) else env_id


def read_section(path: Path, env_id: str) -> dict[str, Any]:
    """The section of a hyperparameter file for ``env_id`` (falling back on ``default``)."""
    with open(path) as file:
        sections = yaml.safe_load(file) or {}
    key = bare_env_id(env_id)
    if key in sections:
        return dict(sections[key])
    if "default" in sections:
        return dict(sections["default"])
    raise KeyError(f"{path} has no section {key!r} (nor 'default'); it has {sorted(sections)}")


def _schedule(key: str, value: Any) -> Any:
    if not isinstance(value, str):
        return value
    kind, _, start = value.partition("_")
    if kind != "lin":
        raise ValueError(f"{key}: {value!r} is not a schedule; use a number or 'lin_<initial value>'")
    return LinearSchedule(float(start), 0.0, 1.0)


def _normalize_kwargs(value: Any, gamma: float | None) -> dict[str, Any] | None:
    """rl-zoo3's ``normalize``: false, true, a dict or a string holding one -> VecNormalize kwargs."""
    if not value:
        return None
    if isinstance(value, str):
        value = eval(value, {"__builtins__": {}}, EXPRESSION_NAMES)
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
            section[key] = eval(section[key], {"__builtins__": {}}, EXPRESSION_NAMES)
    for key in SCHEDULED:
        if key in section:
            section[key] = _schedule(key, section[key])
    if isinstance(section.get("train_freq"), list):
        section["train_freq"] = tuple(section["train_freq"])
    return Hyperparameters(n_timesteps, n_envs, normalize, env_kwargs, section, env_wrapper, vec_env_wrapper)


# -- environments ------------------------------------------------------------------------------------
def robot_name(env_id: str) -> str:
    """The robot an env id names, for file names: ``RollbotVSS-v1`` gives ``vss``,
    ``RollbotVSSLocking-v1`` gives ``vsslocking``."""
    return gym.spec(bare_env_id(env_id)).name.removeprefix("Rollbot").lower()


def run_name(algo: str, env_id: str, task: str, residual: bool = False) -> str:
    """``<algo>_<robot>_<task>``, the stem of the saved model; ``<algo>_residual_<robot>_<task>``
    for an agent trained through an env wrapper."""
    return f"{algo}{'_residual' if residual else ''}_{robot_name(env_id)}_{task}"


def make_envs(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], vec_env: str = "dummy",
              monitor_dir: Path | None = None, env_wrapper: Any = None, nthread: int = 1) -> VecEnv:
    """``n_envs`` monitored copies: ``DummyVecEnv``, ``SubprocVecEnv`` (one process each; not for one
    env), or ``"batched"``: the robots in one MuJoCo batch (``RollbotSb3VecEnv``), seeded as
    ``make_vec_env`` seeds its copies, on ``nthread`` MuJoCo threads."""
    if vec_env == "batched":
        return batched_envs(env_id, n_envs, seed, env_kwargs, monitor_dir, env_wrapper, nthread)
    cls = SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv
    return make_vec_env(
        importable_env_id(env_id), n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, vec_env_cls=cls,
        monitor_dir=str(monitor_dir) if monitor_dir else None, monitor_kwargs={"info_keywords": MONITOR_KEYS},
        wrapper_class=functools.partial(apply_wrappers, entries=env_wrappers(env_wrapper)) if env_wrapper else None,
    )


def batched_envs(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], monitor_dir: Path | None,
                 env_wrapper: Any, nthread: int = 1) -> VecEnv:
    """The native batched env behind SB3's ``VecEnv``, with ``VecMonitor`` logging one file."""
    from rollbot_gym.envs.sb3 import RollbotSb3VecEnv

    if env_wrapper:
        raise ValueError("--vec-env batched steps the bare robots in one MuJoCo batch; the file's env_wrapper "
                         "needs --vec-env dummy or subproc")
    spec = gym.spec(bare_env_id(env_id))
    venv = RollbotSb3VecEnv(n_envs, nthread=nthread, max_episode_steps=spec.max_episode_steps,
                            **{**spec.kwargs, **env_kwargs})
    venv.seed(seed)  # robot i gets seed + i, as with make_vec_env
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    filename = str(monitor_dir / "batched") if monitor_dir else None
    return VecMonitor(venv, filename=filename, info_keywords=MONITOR_KEYS)


def normalized(venv: VecEnv, normalize: dict[str, Any] | None, resume_stats: Path | None) -> VecEnv:
    """Wrap in ``VecNormalize``: fresh, or the statistics of a run being resumed (and updated on)."""
    if resume_stats is not None:
        venv = VecNormalize.load(str(resume_stats), venv)
        venv.training = True
        return venv
    return VecNormalize(venv, **normalize) if normalize is not None else venv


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


def eval_envs(env_id: str, seed: int, env_kwargs: dict[str, Any], normalize: bool, env_wrapper: Any = None,
              vec_env: str = "dummy", vec_env_wrapper: Any = None, n_envs: int = 1) -> VecEnv:
    """The envs of evaluation (``n_envs`` in one ``DummyVecEnv``, env ``i`` seeded ``seed + 10000 + i``;
    SB3's ``evaluate_policy`` gives env ``i`` ``(episodes + i) // n_envs`` of the episodes), each
    reporting its episodes' metrics (``EpisodeMetrics``); its ``VecNormalize`` is frozen and the
    callback copies the training stats in. Its wrappers mirror the training env's (``VecMonitor``
    under batched training), as SB3's stats sync requires; each env is monitored once
    (``make_vec_env``'s ``Monitor``, or the ``VecMonitor`` alone)."""
    entries = env_wrappers(env_wrapper) if env_wrapper else []
    if vec_env == "batched":
        make = functools.partial(_eval_env, importable_env_id(env_id), env_kwargs, entries)
        venv = VecMonitor(DummyVecEnv([make] * n_envs))
        venv.seed(seed + EVAL_SEED_OFFSET)
    else:
        venv = make_vec_env(importable_env_id(env_id), n_envs=n_envs, seed=seed + EVAL_SEED_OFFSET,
                            env_kwargs=env_kwargs, vec_env_cls=DummyVecEnv,
                            wrapper_class=functools.partial(_metered, entries=entries))
    for _ in env_wrappers(vec_env_wrapper) if vec_env_wrapper else []:
        venv = PassThrough(venv)
    return VecNormalize(venv, training=False, norm_reward=False) if normalize else venv


# -- callbacks ---------------------------------------------------------------------------------------
class SaveVecNormalize(BaseCallback):
    """Saves the training env's ``VecNormalize`` statistics (run as EvalCallback's on-new-best hook)."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        normalizer = self.model.get_vec_normalize_env()
        if normalizer is not None:
            normalizer.save(str(self.path))
        return True


def callbacks(out: Path, name: str, eval_env: VecEnv, eval_seed: int, n_envs: int, eval_freq: int,
              eval_episodes: int, checkpoint_freq: int) -> list[BaseCallback]:
    """Periodic evaluation on the same seeded episodes each time (keeping the best model, and the
    learning curve in ``eval/metrics.csv``) and checkpoints; frequencies in total env steps."""
    evaluation = MetricsEvalCallback(
        eval_env, eval_seed, n_eval_episodes=eval_episodes, eval_freq=max(eval_freq // n_envs, 1),
        best_model_save_path=str(out), log_path=str(out / "eval"), deterministic=True,
        callback_on_new_best=SaveVecNormalize(vecnormalize_path(out / "best_model.zip")),
    )
    checkpoints = CheckpointCallback(max(checkpoint_freq // n_envs, 1), str(out / "checkpoints"), name_prefix=name,
                                     save_vecnormalize=True)
    return [evaluation, checkpoints]


# -- the run -----------------------------------------------------------------------------------------
def algorithm(name: str) -> type:
    """The class of ``--algo``: SB3's, or SBX's for ``sbx-...`` (the ``sbx`` extra)."""
    return sbx_algorithm(name) if name in SBX_ALGOS else ALGOS[name]


def build_model(args: argparse.Namespace, hyper: Hyperparameters, venv: VecEnv, out: Path) -> BaseAlgorithm:
    """A new model from the hyperparameters, or the one being resumed on the new envs."""
    algo = algorithm(args.algo)
    if args.resume:
        # Only what --hyperparams names changes on a resume; the rest is the saved model's.
        named = parse_env_kwargs(args.hyperparams)
        frozen = sorted(set(named) & FIXED_ON_RESUME)
        if frozen:
            raise ValueError(f"--hyperparams {', '.join(frozen)}: fixed by the model being resumed")
        overrides = {key: hyper.algo_kwargs[key] for key in named if key != "vec_env_wrapper"}  # that one wraps the envs
        model = algo.load(args.resume, env=venv, device="cpu", tensorboard_log=str(out / "tb"), **overrides)
        model.set_random_seed(args.seed)
        return model
    return algo(env=venv, seed=args.seed, device="cpu", tensorboard_log=str(out / "tb"), verbose=args.verbose,
                **hyper.algo_kwargs)


def steps_to_run(args: argparse.Namespace, hyper: Hyperparameters, model: BaseAlgorithm) -> int:
    """``--timesteps``, or what is left of the file's ``n_timesteps`` (all of it for a new run)."""
    if args.timesteps is not None:
        return args.timesteps
    return max(hyper.n_timesteps - model.num_timesteps, 0)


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
    """Versions of the packages that shape a run of ``--algo algo`` (SBX's and JAX's for ``sbx-...``)."""
    import mujoco
    import stable_baselines3

    modules = {"rollbot_gym": rollbot_gym, "gymnasium": gym, "mujoco": mujoco, "stable_baselines3": stable_baselines3,
               "torch": torch}
    if algo in SBX_ALGOS:
        import jax
        import sbx

        modules |= {"sbx": sbx, "jax": jax}
    return {"python": sys.version.split()[0], **{name: str(module.__version__) for name, module in modules.items()}}


def learner_hyperparameters(name: str, hyper: Hyperparameters) -> Hyperparameters:
    """``hyper`` as ``--algo name`` takes it: SBX's policies get flax activations and SB3's PPO
    initialisation (:func:`rollbot_gym.training.sbx_algos.jax_policy_kwargs`)."""
    if name in SBX_ALGOS:
        hyper.algo_kwargs["policy_kwargs"] = jax_policy_kwargs(hyper.algo_kwargs.get("policy_kwargs", {}), name)
    return hyper


def sidecar_wrapper(env_wrapper: Any) -> Any:
    """rl-zoo3's ``env_wrapper`` entry as the sidecar's ``wrapper``: null, or ``{class, kwargs}`` (a list
    of them for several)."""
    if not env_wrapper:
        return None
    items = [{"class": f"{cls.__module__}.{cls.__qualname__}", "kwargs": kwargs} for cls, kwargs in env_wrappers(env_wrapper)]
    return items[0] if len(items) == 1 else items


def save_final(model: BaseAlgorithm, out: Path, name: str, export: Path | None, sidecar: dict[str, Any]) -> list[Path]:
    """``<name>.zip``, ``<name>_vecnormalize.pkl``, the learning curve ``<name>_curve.csv`` and the
    sidecar ``<name>.yml`` (``sidecar`` plus those files' names) in ``out`` (and copies in
    ``export``): what it takes to run the agent again, and how it learned."""
    files = [out / f"{name}.zip"]
    model.save(files[0])
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        files.append(vecnormalize_path(files[0]))
        normalizer.save(str(files[-1]))
    curve = out / "eval" / "metrics.csv"
    if curve.is_file():  # the learning curve, beside the agent for the README's figures
        files.append(Path(shutil.copy2(curve, out / f"{name}_curve.csv")))
    sidecar = {**sidecar, "vecnormalize": files[1].name if normalizer is not None else None,
               "curve": files[-1].name if curve.is_file() else None}
    files.append(sidecar_path(files[0]))
    files[-1].write_text(yaml.safe_dump({key: sidecar[key] for key in SIDECAR_KEYS} | sidecar, sort_keys=False))
    if export is not None:
        export.mkdir(parents=True, exist_ok=True)
        files += [Path(shutil.copy2(file, export / file.name)) for file in files]
    return files


def resumed_sidecar(args: argparse.Namespace) -> dict[str, Any]:
    """The sidecar of the model being resumed (empty for a new run, or a model without one)."""
    if not args.resume or not sidecar_path(args.resume).is_file():
        return {}
    return yaml.safe_load(sidecar_path(args.resume).read_text()) or {}


def previous_wall_time(args: argparse.Namespace) -> float:
    """Training wall time (s) already in the sidecar of the model being resumed (0 for a new run)."""
    return float(resumed_sidecar(args).get("wall_time_s") or 0.0)


def trained_hyperparameters(args: argparse.Namespace, section: dict[str, Any]) -> dict[str, Any]:
    """What the model was trained with: the file's section (and ``--hyperparams``) for a new run; for a
    resume, the resumed model's record with the ``--hyperparams`` it changed (the file's networks and
    the like do not apply to it)."""
    recorded = resumed_sidecar(args).get("hyperparameters")
    if recorded is None:
        return section
    return {**recorded, **parse_env_kwargs(args.hyperparams)}


def env_arguments(args: argparse.Namespace, hyper: Hyperparameters) -> dict[str, Any]:
    """The file's ``env_kwargs``, then ``--env-kwargs``, then ``--task`` (the task defaults to line)."""
    kwargs = {"task": "line", **hyper.env_kwargs, **parse_env_kwargs(args.env_kwargs)}
    if args.task:
        kwargs["task"] = args.task
    return kwargs


def check_resume(args: argparse.Namespace) -> None:
    """A model to resume must exist and come from ``--algo``."""
    if not Path(args.resume).is_file():
        raise FileNotFoundError(f"--resume {args.resume}: no such model")
    saved_by = sb3_algorithm(args.resume)
    if saved_by is not algorithm(args.algo):
        raise ValueError(f"--resume {args.resume} was saved by {saved_by.__name__}, not {args.algo}")


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Run one training; returns the summary also written to ``<out>/run.yml``."""
    if args.resume:
        check_resume(args)
    conf = Path(args.conf) if args.conf else hyperparameter_file(hyperparameter_stem(args.algo))
    section = {**read_section(conf, args.env_id), **parse_env_kwargs(args.hyperparams)}
    hyper = learner_hyperparameters(args.algo, parse_section(section))
    n_envs = args.n_envs or hyper.n_envs
    env_kwargs = env_arguments(args, hyper)
    name = args.name or run_name(args.algo, args.env_id, env_kwargs["task"], residual=bool(hyper.env_wrapper))
    out = Path(args.out) if args.out else Path("outputs/train") / name
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(args.torch_threads)

    resume_stats = vecnormalize_path(args.resume) if args.resume and hyper.normalize is not None else None
    venv = make_envs(args.env_id, n_envs, args.seed, env_kwargs, args.vec_env, out / "monitor", hyper.env_wrapper,
                     args.nthread)
    # Training-only VecEnv wrappers (reward shaping) sit under the normaliser; evaluation sees the bare env.
    venv = normalized(apply_wrappers(venv, env_wrappers(hyper.vec_env_wrapper)) if hyper.vec_env_wrapper else venv,
                      hyper.normalize, resume_stats)
    eval_env = eval_envs(args.env_id, args.seed, env_kwargs, hyper.normalize is not None, hyper.env_wrapper,
                         args.vec_env, hyper.vec_env_wrapper, args.eval_envs)
    try:
        model = build_model(args, hyper, venv, out)
        steps = steps_to_run(args, hyper, model)
        start_steps, wall, cpu = model.num_timesteps, time.perf_counter(), own_cpu_seconds()
        if steps > 0:
            evaluation = callbacks(out, name, eval_env, args.seed + EVAL_SEED_OFFSET, n_envs, args.eval_freq,
                                   args.eval_episodes, args.checkpoint_freq)
            model.learn(steps, callback=evaluation, tb_log_name=name, reset_num_timesteps=not args.resume,
                        progress_bar=args.progress_bar)
        wall = time.perf_counter() - wall
        cpu = own_cpu_seconds() - cpu + worker_cpu_seconds(venv)
        trained = model.num_timesteps - start_steps
        sidecar = {
            "algo": args.algo, "env_id": bare_env_id(args.env_id), "env_kwargs": env_kwargs, "vecnormalize": None,
            "wrapper": sidecar_wrapper(hyper.env_wrapper), "from_scratch": not hyper.env_wrapper,
            "vec_env_wrapper": sidecar_wrapper(hyper.vec_env_wrapper),
            "timesteps": int(model.num_timesteps), "seed": args.seed,
            "wall_time_s": round(wall + previous_wall_time(args), 1),
            "n_envs": n_envs, "vec_env": args.vec_env, "eval_envs": args.eval_envs,
            "hyperparameters": trained_hyperparameters(args, section),
            "versions": versions(args.algo),
        }
        files = save_final(model, out, name, Path(args.export) if args.export else None, sidecar)
    finally:
        venv.close()
        eval_env.close()
    summary = {
        "algo": args.algo, "env_id": bare_env_id(args.env_id), "env_kwargs": env_kwargs, "seed": args.seed,
        "n_envs": n_envs, "vec_env": args.vec_env, "conf": str(conf), "hyperparameters": section,
        "resumed_from": str(args.resume) if args.resume else None, "total_timesteps": int(model.num_timesteps),
        "steps_this_run": int(trained), "wall_seconds": round(wall, 2),
        "steps_per_second": round(trained / wall, 1) if wall > 0 else None,
        "cpu_minutes": round(cpu / 60, 2), "files": [str(f) for f in files], "versions": versions(args.algo),
    }
    with open(out / "run.yml", "w") as file:
        yaml.safe_dump(summary, file, sort_keys=False)
    return summary


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym train", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=[*sorted(ALGOS), *SBX_ALGOS], default="ppo",
                   help="SB3's PPO or SAC (default %(default)s), or SBX's jit-compiled PPO, SAC or CrossQ (the 'sbx' "
                        "extra; sbx-ppo reads ppo.yml, sbx-sac sac.yml, sbx-crossq crossq.yml)")
    p.add_argument("--env-id", "--env", default="rollbot_gym/RollbotNominal-v1",
                   help=f"a registered id, e.g. {', '.join(rollbot_gym.ENV_IDS)} (default %(default)s)")
    p.add_argument("--task", choices=TASKS, help="the env's task (default: the file's env_kwargs, else line)")
    p.add_argument("--timesteps", "-n", "--n-timesteps", type=int, help="env steps to train (default: the file's n_timesteps, or what is "
                   "left of them when resuming)")
    p.add_argument("--n-envs", type=int, help="parallel envs (default: the file's n_envs)")
    p.add_argument("--vec-env", choices=("dummy", "subproc", "batched"), default="dummy",
                   help="all envs in this process, one process each (SubprocVecEnv), or all robots in one MuJoCo "
                        "batch (RollbotSb3VecEnv: fastest from about 8 envs, see the README's Speed; no "
                        "env_wrapper). Default %(default)s: on 2 cores with 2 envs the pipes cost more than the "
                        "parallel stepping gains (measured: PPO 1315 vs 941 steps/s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="run folder (default outputs/train/<name>)")
    p.add_argument("--name", help="stem of the saved agent's files (default <algo>_<robot>_<task>, e.g. for a "
                   "second agent of one robot and task on other env kwargs)")
    p.add_argument("--conf", "--conf-file", "-conf", help="hyperparameter file (default baselines/<algo>.yml here, else the package's copy)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="environment arguments, e.g. energy_weight=5 energy_model=positive_work")
    p.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override the file's entries, as rl-zoo3's --hyperparams does, e.g. learning_rate=1e-4 "
                        "gradient_steps=4; with --resume, these (and only these) change the loaded model")
    p.add_argument("--resume", "-i", "--trained-agent", help="model .zip to continue training (its VecNormalize stats are loaded too)")
    p.add_argument("--export", help="also copy the final model and stats here, e.g. baselines/agents")
    p.add_argument("--eval-freq", type=int, default=25_000, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument("--eval-envs", type=int, default=1,
                   help="envs the evaluation plays its episodes in, side by side (default %(default)s: one after "
                        "the other; env i is seeded seed + 10000 + i, so another number plays other episodes)")
    p.add_argument("--checkpoint-freq", "--save-freq", type=int, default=100_000, help="env steps between checkpoints")
    p.add_argument("--nthread", type=int, default=1,
                   help="MuJoCo threads of --vec-env batched (default %(default)s: two runs side by side on 2 cores "
                        "each keep one; 0 takes every core)")
    p.add_argument("--torch-threads", type=int, default=1, help="torch threads in this process (default %(default)s)")
    p.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    p.add_argument("--verbose", type=int, default=0)
    return p


def check_eval_envs(p: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``--eval-envs`` between one and ``--eval-episodes`` (an env without an episode would only step)."""
    if not 1 <= args.eval_envs <= args.eval_episodes:
        p.error(f"--eval-envs {args.eval_envs}: between 1 and --eval-episodes ({args.eval_episodes})")


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    check_eval_envs(p, args)
    summary = train(args)
    print(f"{summary['steps_this_run']} steps in {summary['wall_seconds']} s "
          f"({summary['steps_per_second']} steps/s, {summary['cpu_minutes']} CPU-min); "
          f"saved {', '.join(summary['files'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
