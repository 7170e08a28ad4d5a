"""RLlib helpers: env configuration, episode metrics and an SB3-style adapter for trained policies.

Everything here needs the ``rllib`` extra (``pip install "rollbot-gym[rllib]"``), but importing this
module does not: Ray, RLlib and torch are imported inside the functions that use them, so the
package (and its test suite) stays importable where Ray is absent.

- :func:`rllib_env_id` turns ``rollbot_gym/RollbotVSS-v1`` into the ``rollbot_gym:``-prefixed ID
  that RLlib's env runners hand to ``gymnasium.make_vec``; the prefix makes every worker process,
  on any node, import (and so register) the package itself.
- :func:`env_creator` and :func:`register_rllib_env` are the ``tune.register_env`` route instead,
  for a config that names the env by a short name.
- ``RollbotMetricsCallback`` (an ``RLlibCallback`` of the new API stack) logs the env's
  ``episode_energy``, ``tracking_error`` and ``is_success`` as episode metrics beside the return.
- A trained checkpoint is scored through :class:`rollbot_gym.agents.rllib.RllibPolicy` (the
  ``rllib:CHECKPOINT`` policy spec).
- :func:`train_rllib` is the training run of ``rollbot-gym train-rllib``: PPO of the new API stack
  (:func:`build_config`) on a local Ray instance or a cluster, one line of progress per iteration
  (:func:`summarize`, :func:`format_row`), TensorBoard and ``progress.jsonl`` logs, checkpoints;
  it returns an :class:`RllibRun`.
"""

from __future__ import annotations

import json
import math
import numbers
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: The episode metrics that ``RollbotMetricsCallback`` logs, each reduced as a mean over the last
#: ``metrics_num_episodes_for_smoothing`` episodes (as RLlib does for ``episode_return_mean``).
EPISODE_METRICS = {
    "episode_energy": "energy the energy model charged over the episode, J (info['episode_energy'] at its end)",
    "tracking_error": "distance of the centre from the reference, averaged over the episode's steps, m",
    "tracking_error_final": "that distance at the episode's last valid step, m",
    "is_success": "fraction of episodes whose last step passed the task's success test",
    "physics_error": "fraction of episodes that ended because the simulation diverged",
}

_PREFIX = "rollbot_gym:"


def rllib_env_id(env_id: str) -> str:
    """The ``rollbot_gym:``-prefixed form of a registered ID, which imports the package where it is made.

    Accepts ``"rollbot_gym/RollbotSpring-v1"``, ``"rollbot_gym:rollbot_gym/RollbotSpring-v1"`` or a
    short name (``"RollbotSpring-v1"``); raises ``ValueError`` for an ID the package does not register.
    """
    import rollbot_gym

    name = env_id[len(_PREFIX) :] if env_id.startswith(_PREFIX) else env_id
    if "/" not in name:
        name = f"rollbot_gym/{name}"
    if name not in rollbot_gym.REGISTERED_IDS:
        raise ValueError(f"unknown env {env_id!r}; expected one of {sorted(rollbot_gym.REGISTERED_IDS)}")
    return _PREFIX + name


def env_creator(config: dict[str, Any] | None = None):
    """Make one env from an RLlib ``env_config``: ``{"env_id": ..., **kwargs for gymnasium.make}``.

    ``env_id`` defaults to the nominal robot; every other key (``task``, ``energy_weight``,
    ``max_episode_steps``, ...) goes to ``gymnasium.make``. RLlib's ``EnvContext`` extras
    (``worker_index`` etc.) are attributes, not keys, so they do not reach the env.
    """
    import gymnasium as gym

    kwargs = dict(config or {})
    kwargs.pop("num_envs", None)  # added by RLlib for vector entry points; one env is made here
    env_id = rllib_env_id(kwargs.pop("env_id", "rollbot_gym/RollbotNominal-v1"))
    return gym.make(env_id, **kwargs)


def register_rllib_env(name: str = "rollbot") -> str:
    """Register :func:`env_creator` with Ray Tune under ``name`` (call after ``ray.init``) and return it.

    The registration is stored in the cluster, so remote env runners find it too; they still
    need ``rollbot_gym`` installed.
    """
    from ray.tune.registry import register_env

    register_env(name, env_creator)
    return name


# -- episode metrics -------------------------------------------------------------------------------

_SUM, _COUNT, _LAST = "rollbot_tracking_error_sum", "rollbot_tracking_error_count", "rollbot_tracking_error_last"


def _smoothing_window(env_runner: Any) -> int:
    """The window RLlib itself uses for episode metrics, split over the env runners."""
    config = getattr(env_runner, "config", None)
    episodes = getattr(config, "metrics_num_episodes_for_smoothing", 100)
    runners = getattr(config, "num_env_runners", 0) or 1
    return max(1, int(math.ceil(episodes / runners)))


def _record_step(episode: Any) -> None:
    info = episode.get_infos(-1) or {}
    error = info.get("tracking_error")
    if error is None or not np.isfinite(error):  # NaN on a diverged step
        return
    data = episode.custom_data
    data[_SUM] = data.get(_SUM, 0.0) + float(error)
    data[_COUNT] = data.get(_COUNT, 0) + 1
    data[_LAST] = float(error)


def _episode_metrics(episode: Any) -> dict[str, float]:
    info = episode.get_infos(-1) or {}
    data = episode.custom_data
    metrics = {}
    if "episode_energy" in info:
        metrics["episode_energy"] = float(info["episode_energy"])
    if data.get(_COUNT):
        metrics["tracking_error"] = data[_SUM] / data[_COUNT]
        metrics["tracking_error_final"] = data[_LAST]
    if "is_success" in info:  # the env's info (physics_error is there only on a failed step)
        metrics["is_success"] = float(bool(info["is_success"]))
        metrics["physics_error"] = float(bool(info.get("physics_error")))
    return metrics


def _build_metrics_callback() -> type:
    from ray.rllib.callbacks.callbacks import RLlibCallback

    class RollbotMetricsCallback(RLlibCallback):
        """Logs the env's energy, tracking error and success of every finished episode.

        ``on_episode_step`` accumulates the tracking error in ``episode.custom_data`` (which
        RLlib carries across episode chunks); ``on_episode_end`` logs the metrics of
        :data:`EPISODE_METRICS` with ``metrics_logger.log_value``. They appear in the training
        result under ``result["env_runners"]``, next to ``episode_return_mean``.
        """

        def on_episode_step(self, *, episode: Any, **kwargs: Any) -> None:
            _record_step(episode)

        def on_episode_end(
            self, *, episode: Any, env_runner: Any = None, metrics_logger: Any = None, **kwargs: Any
        ) -> None:
            if metrics_logger is None:
                return
            window = _smoothing_window(env_runner)
            for key, value in _episode_metrics(episode).items():
                metrics_logger.log_value(key, value, reduce="mean", window=window)

    RollbotMetricsCallback.__module__ = __name__
    RollbotMetricsCallback.__qualname__ = "RollbotMetricsCallback"
    return RollbotMetricsCallback


def __getattr__(name: str) -> Any:
    # The callback class subclasses RLlib's, so it is built on first use; cached in the module so
    # that pickling it by reference (Ray ships the config to its workers) finds the same object.
    if name == "RollbotMetricsCallback":
        cls = _build_metrics_callback()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# -- training ----------------------------------------------------------------------------------------

DEFAULT_ENV_ID = "rollbot_gym/RollbotVSSLocking-v2"  # rollbot_gym.RECOMMENDED_ID, without importing the package
RLLIB_FOLDER = Path("outputs") / "rllib"  # relative: the working directory's


@dataclass
class RllibRun:
    """What :func:`train_rllib` made: its folders, the last checkpoint, one summary row per iteration."""

    checkpoint_dir: Path
    logdir: Path
    checkpoint: Path | None  # the last checkpoint written (None if none was)
    rows: list[dict[str, float]] = field(default_factory=list)  # :func:`summarize` of each iteration


def default_checkpoint_dir(env_id: str, task: str, seed: int) -> Path:
    """``outputs/rllib/<robot>-<task>-seed<seed>`` of the working directory (``vsslocking`` for
    ``RollbotVSSLocking-v2``)."""
    import gymnasium as gym

    robot = gym.spec(rllib_env_id(env_id).split(":", 1)[1]).name.removeprefix("Rollbot").lower()
    return RLLIB_FOLDER / f"{robot}-{task}-seed{seed}"


def build_config(
    env_id: str = DEFAULT_ENV_ID,
    *,
    task: str = "line",
    env_kwargs: dict[str, Any] | None = None,
    max_episode_steps: int | None = None,
    num_env_runners: int = 2,
    num_envs_per_env_runner: int = 2,
    num_learners: int = 0,
    num_gpus_per_learner: float = 0.0,
    train_batch_size: int = 2048,
    minibatch_size: int = 128,
    num_epochs: int = 10,
    lr: float = 3e-4,
    gamma: float = 0.99,
    lambda_: float = 0.95,
    clip_param: float = 0.2,
    entropy_coeff: float = 0.0,
    hidden: Sequence[int] = (128, 128),
    seed: int = 0,
) -> Any:
    """The PPO config of the new API stack (RLModule/Learner, EnvRunner/ConnectorV2); defaults are
    sized for a 2-core machine (as the package's ppo.yml is)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from rollbot_gym.training.rllib import RollbotMetricsCallback

    env_config = {"task": task, **(env_kwargs or {})}
    if max_episode_steps is not None:
        env_config["max_episode_steps"] = max_episode_steps
    return (
        PPOConfig()
        .api_stack(enable_rl_module_and_learner=True, enable_env_runner_and_connector_v2=True)
        .environment(rllib_env_id(env_id), env_config=env_config)
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs_per_env_runner,
            rollout_fragment_length="auto",
        )
        .learners(num_learners=num_learners, num_gpus_per_learner=num_gpus_per_learner)
        .training(
            train_batch_size_per_learner=train_batch_size,
            minibatch_size=minibatch_size,
            num_epochs=num_epochs,
            lr=lr,
            gamma=gamma,
            lambda_=lambda_,
            clip_param=clip_param,
            entropy_coeff=entropy_coeff,
            vf_loss_coeff=0.5,
            vf_clip_param=1e6,  # returns reach hundreds (energy term): RLlib's default clip of 10 would bite
            grad_clip=0.5,
            grad_clip_by="global_norm",
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=list(hidden), fcnet_activation="tanh"))
        .callbacks(RollbotMetricsCallback)
        .debugging(seed=seed)
    )


def scalars(tree: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """The finite numbers of a nested result dict, keyed by their '/'-joined path."""
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if key == "config":
            continue
        if isinstance(value, dict):
            out.update(scalars(value, name + "/"))
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):  # numpy scalars included
            number = float(value)
            if math.isfinite(number):
                out[name] = number
    return out


def summarize(result: dict[str, Any]) -> dict[str, float]:
    """The figures of one iteration that the per-iteration line and progress.jsonl report."""
    runners = result.get("env_runners", {})
    row = {
        "iteration": int(result["training_iteration"]),
        "episode_return_mean": float(runners.get("episode_return_mean", math.nan)),
        "episode_len_mean": float(runners.get("episode_len_mean", math.nan)),
        "num_episodes": int(runners.get("num_episodes", 0)),
        **{key: float(runners.get(key, math.nan)) for key in EPISODE_METRICS},
        "env_steps": int(runners.get("num_env_steps_sampled", 0)),
        "env_steps_total": int(result.get("num_env_steps_sampled_lifetime", 0)),
        "time_s": float(result["time_this_iter_s"]),
        "time_total_s": float(result["time_total_s"]),
    }
    row["env_steps_per_s"] = row["env_steps"] / row["time_s"] if row["time_s"] > 0 else math.nan
    return row


def format_row(row: dict[str, float]) -> str:
    """One line of progress: return, energy, tracking error, success, steps, time."""
    return (
        f"iter {row['iteration']:4d} | return {row['episode_return_mean']:9.2f} | "
        f"energy {row['episode_energy']:8.3f} J | tracking {row['tracking_error']:.4f} m | "
        f"success {row['is_success']:.2f} | episodes {row['num_episodes']:3d} | "
        f"steps {row['env_steps']:6d} ({row['env_steps_total']:8d}) | "
        f"{row['time_s']:6.1f} s ({row['env_steps_per_s']:6.0f} steps/s)"
    )


def train_rllib(
    env_id: str = DEFAULT_ENV_ID,
    *,
    task: str = "line",
    torch_threads: int = 1,
    iterations: int = 10,
    checkpoint_dir: str | Path | None = None,
    checkpoint_every: int = 10,
    logdir: str | Path | None = None,
    restore: str | Path | None = None,
    address: str | None = None,
    num_cpus: int = 2,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
    **config: Any,
) -> RllibRun:
    """Train PPO with RLlib for ``iterations`` iterations; returns the folders, the last checkpoint and
    the iterations' rows.

    Without ``address`` a local Ray instance is started with ``num_cpus`` CPUs; with it the run joins
    that cluster (``"auto"``: the one ``ray start`` set up on this node). ``checkpoint_dir`` (default
    :func:`default_checkpoint_dir`) receives ``progress.jsonl`` (one row a line) and a checkpoint
    ``iter_NNNNNN`` every ``checkpoint_every`` iterations and at the end; ``logdir`` (default
    ``<checkpoint_dir>/tensorboard``) the TensorBoard logs; ``restore``: an algorithm checkpoint to
    go on from. ``config``: the keyword arguments of :func:`build_config` (the env's arguments, the
    env runners and learners, PPO's hyperparameters), with its defaults. ``torch_threads``: of this
    process, where the learner runs with ``num_learners=0`` (0: torch's default). ``log`` is given
    each line of progress (None: nothing is printed). Needs the ``rllib`` extra; Ray is shut down
    again when it returns.
    """
    # A local instance sends no usage statistics (on a cluster, `ray start` on the head decides).
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray
    from tensorboardX import SummaryWriter

    from rollbot_gym.training import set_torch_threads

    log = log or (lambda line: None)
    checkpoint_dir = Path(checkpoint_dir) if checkpoint_dir is not None else default_checkpoint_dir(env_id, task, seed)
    logdir = Path(logdir) if logdir is not None else checkpoint_dir / "tensorboard"
    if torch_threads > 0:
        # On a busy 2-core machine two spinning torch threads made each update 6x slower than one.
        set_torch_threads(torch_threads)
    if address is None:
        ray.init(num_cpus=num_cpus, include_dashboard=False)
    else:
        ray.init(address=address)
    log(f"Ray {ray.__version__}: cluster resources {ray.cluster_resources()}")

    run = RllibRun(checkpoint_dir, logdir, None)
    checkpoint_dir.mkdir(parents=True, exist_ok=True)
    algo = None
    writer = progress = None
    try:
        ppo = build_config(env_id, task=task, seed=seed, **config)
        algo = ppo.build_algo()
        if restore is not None:
            algo.restore_from_path(Path(restore).expanduser().resolve())
            log(f"resumed from {restore}")
        writer = SummaryWriter(str(logdir))
        progress = (checkpoint_dir / "progress.jsonl").open("a")
        log(
            f"PPO on {rllib_env_id(env_id)} (task {task}): {ppo.num_env_runners} env runners x "
            f"{ppo.num_envs_per_env_runner} envs, {ppo.train_batch_size_per_learner} steps per iteration; "
            f"checkpoints in {checkpoint_dir}, TensorBoard in {logdir}"
        )
        for i in range(1, iterations + 1):
            result = algo.train()
            step = int(result.get("num_env_steps_sampled_lifetime", i))
            for name, value in scalars(result).items():
                writer.add_scalar(name, value, step)
            writer.flush()
            row = summarize(result)
            run.rows.append(row)
            progress.write(json.dumps(row) + "\n")
            progress.flush()
            log(format_row(row))
            if i % checkpoint_every == 0 or i == iterations:
                run.checkpoint = Path(algo.save_to_path((checkpoint_dir / f"iter_{row['iteration']:06d}").resolve()))
                log(f"checkpoint: {run.checkpoint}")
    finally:
        if writer is not None:
            writer.close()
        if progress is not None:
            progress.close()
        if algo is not None:
            algo.stop()
        ray.shutdown()
    return run
