"""Train PPO with RLlib (new API stack) on a rollbot_gym env, on this machine or on a Ray cluster.

Usage::

    rollbot-gym train-rllib                                    # nominal robot, line task, local
    rollbot-gym train-rllib --env-id rollbot_gym/RollbotVSS-v1 --task goal --iterations 200
    rollbot-gym train-rllib --address auto --num-env-runners 32 --num-envs-per-env-runner 4

(``python scripts/train_rllib.py`` in a checkout is the same command.) It needs the ``rllib``
extra, in an environment of its own (Ray pins its Gymnasium): ``pip install 'rollbot-gym[rllib]'``.

Without ``--address`` a local Ray instance is started with ``--num-cpus`` CPUs (2); with it the
script joins an existing cluster (``auto``: the one ``ray start`` set up on this node) and the
env runners spread over its nodes. Each node needs ``rollbot-gym[rllib]`` installed with the
same Ray and Python versions; the env itself is unchanged: RLlib's env runners create it as
``gymnasium.make_vec("rollbot_gym:rollbot_gym/...", task=...)``, and the ``rollbot_gym:`` prefix
makes each worker import (and so register) the package.

Every iteration prints one line: the mean return, the env's episode metrics (energy, tracking
error, success; :data:`rollbot_gym.training.rllib.EPISODE_METRICS`), the env steps sampled and the time.
The full results go to TensorBoard (``--logdir``, default ``<checkpoint-dir>/tensorboard``; the
episode metrics sit beside ``env_runners/episode_return_mean``) and, as one JSON object a line, to
``<checkpoint-dir>/progress.jsonl`` (default ``outputs/rllib/<robot>-<task>-seed<seed>`` of the
working directory). Checkpoints (``Algorithm.save_to_path``) are written every
``--checkpoint-every`` iterations and at the end to ``<checkpoint-dir>/iter_NNNNNN``; load one
for scoring with ``rollbot_gym.training.rllib.RllibPolicy.from_checkpoint(path)``, or resume training with
``--restore path``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import numbers
import os
import sys
from pathlib import Path
from typing import Any

from rollbot_gym import ENV_IDS
from rollbot_gym.training.rllib import EPISODE_METRICS, rllib_env_id
from rollbot_gym.sim.tasks import TASKS

RLLIB_MISSING = ("rollbot-gym train-rllib needs the rllib extra, in an environment of its own (Ray pins its "
                 "Gymnasium): pip install 'rollbot-gym[rllib]', or bash scripts/test_rllib.sh in a checkout")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line; defaults are sized for a 2-core machine (see baselines/ppo.yml)."""
    p = argparse.ArgumentParser(prog="rollbot-gym train-rllib", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--env-id", default="rollbot_gym/RollbotNominal-v1",
                   help=f"registered env, with or without the 'rollbot_gym:' prefix: {', '.join(ENV_IDS)}")
    p.add_argument("--task", default="line", choices=TASKS)
    p.add_argument("--env-kwargs", type=json.loads, default={},
                   help='more env arguments as JSON, e.g. \'{"energy_weight": 5.0, "randomize": true}\'')
    p.add_argument("--max-episode-steps", type=int, default=None,
                   help="cut episodes shorter than the task (gymnasium's TimeLimit); default: the task's length")
    p.add_argument("--num-env-runners", type=int, default=2,
                   help="remote env runners (1 CPU each); 0 samples in the driver process")
    p.add_argument("--num-envs-per-env-runner", type=int, default=2)
    p.add_argument("--num-learners", type=int, default=0, help="remote learners; 0 learns in the driver")
    p.add_argument("--num-gpus-per-learner", type=float, default=0.0)
    p.add_argument("--torch-threads", type=int, default=1,
                   help="torch threads of this process, where the learner runs with --num-learners 0 (0: torch's "
                        "default); more than 1 pays only on an idle machine with cores to spare")
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--train-batch-size", type=int, default=2048, help="env steps per iteration (per learner)")
    p.add_argument("--minibatch-size", type=int, default=128)
    p.add_argument("--num-epochs", type=int, default=10)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--lambda", dest="lambda_", type=float, default=0.95)
    p.add_argument("--clip-param", type=float, default=0.2)
    p.add_argument("--entropy-coeff", type=float, default=0.0)
    p.add_argument("--hidden", default="128,128", help="hidden layer sizes of the policy and value MLPs")
    p.add_argument("--checkpoint-dir", type=Path, default=None,
                   help="where checkpoints and logs go; default outputs/rllib/<robot>-<task>-seed<seed>")
    p.add_argument("--checkpoint-every", type=int, default=10, help="iterations between checkpoints (and at the end)")
    p.add_argument("--logdir", type=Path, default=None, help="TensorBoard folder; default <checkpoint-dir>/tensorboard")
    p.add_argument("--restore", type=Path, default=None, help="resume from this algorithm checkpoint")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join ('auto' or host:port); default: start a local instance")
    p.add_argument("--num-cpus", type=int, default=2, help="CPUs of the local Ray instance (without --address)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    args.env_id = rllib_env_id(args.env_id)
    if args.checkpoint_dir is None:
        robot = ENV_IDS[args.env_id.split(":", 1)[1]]
        args.checkpoint_dir = Path("outputs") / "rllib" / f"{robot}-{args.task}-seed{args.seed}"
    if args.logdir is None:
        args.logdir = args.checkpoint_dir / "tensorboard"
    return args


def build_config(args: argparse.Namespace) -> Any:
    """The PPO config of the new API stack (RLModule/Learner, EnvRunner/ConnectorV2) for ``args``."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from rollbot_gym.training.rllib import RollbotMetricsCallback

    env_config = {"task": args.task, **args.env_kwargs}
    if args.max_episode_steps is not None:
        env_config["max_episode_steps"] = args.max_episode_steps
    hidden = [int(h) for h in str(args.hidden).split(",") if h.strip()]
    return (
        PPOConfig()
        .api_stack(enable_rl_module_and_learner=True, enable_env_runner_and_connector_v2=True)
        .environment(args.env_id, env_config=env_config)
        .env_runners(
            num_env_runners=args.num_env_runners,
            num_envs_per_env_runner=args.num_envs_per_env_runner,
            rollout_fragment_length="auto",
        )
        .learners(num_learners=args.num_learners, num_gpus_per_learner=args.num_gpus_per_learner)
        .training(
            train_batch_size_per_learner=args.train_batch_size,
            minibatch_size=args.minibatch_size,
            num_epochs=args.num_epochs,
            lr=args.lr,
            gamma=args.gamma,
            lambda_=args.lambda_,
            clip_param=args.clip_param,
            entropy_coeff=args.entropy_coeff,
            vf_loss_coeff=0.5,
            vf_clip_param=1e6,  # returns reach hundreds (energy term): RLlib's default clip of 10 would bite
            grad_clip=0.5,
            grad_clip_by="global_norm",
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=hidden, fcnet_activation="tanh"))
        .callbacks(RollbotMetricsCallback)
        .debugging(seed=args.seed)
    )


def _scalars(tree: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """The finite numbers of a nested result dict, keyed by their '/'-joined path."""
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if key == "config":
            continue
        if isinstance(value, dict):
            out.update(_scalars(value, name + "/"))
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
    return (f"iter {row['iteration']:4d} | return {row['episode_return_mean']:9.2f} | "
            f"energy {row['episode_energy']:8.3f} J | tracking {row['tracking_error']:.4f} m | "
            f"success {row['is_success']:.2f} | episodes {row['num_episodes']:3d} | "
            f"steps {row['env_steps']:6d} ({row['env_steps_total']:8d}) | "
            f"{row['time_s']:6.1f} s ({row['env_steps_per_s']:6.0f} steps/s)")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if importlib.util.find_spec("ray") is None:
        print(f"{RLLIB_MISSING} (no module named 'ray')", file=sys.stderr)
        return 2
    # A local instance sends no usage statistics (on a cluster, `ray start` on the head decides).
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray
    import torch
    from tensorboardX import SummaryWriter

    if args.torch_threads > 0:
        # On a busy 2-core machine two spinning torch threads made each update 6x slower than one.
        torch.set_num_threads(args.torch_threads)

    if args.address is None:
        ray.init(num_cpus=args.num_cpus, include_dashboard=False)
    else:
        ray.init(address=args.address)
    print(f"Ray {ray.__version__}: cluster resources {ray.cluster_resources()}", flush=True)

    args.checkpoint_dir.mkdir(parents=True, exist_ok=True)
    algo = build_config(args).build_algo()
    if args.restore is not None:
        algo.restore_from_path(args.restore.expanduser().resolve())
        print(f"resumed from {args.restore}", flush=True)
    writer = SummaryWriter(str(args.logdir))
    progress = (args.checkpoint_dir / "progress.jsonl").open("a")
    print(f"PPO on {args.env_id} (task {args.task}): {args.num_env_runners} env runners x "
          f"{args.num_envs_per_env_runner} envs, {args.train_batch_size} steps per iteration; "
          f"checkpoints in {args.checkpoint_dir}, TensorBoard in {args.logdir}", flush=True)
    checkpoint = None
    try:
        for i in range(1, args.iterations + 1):
            result = algo.train()
            step = int(result.get("num_env_steps_sampled_lifetime", i))
            for name, value in _scalars(result).items():
                writer.add_scalar(name, value, step)
            writer.flush()
            row = summarize(result)
            progress.write(json.dumps(row) + "\n")
            progress.flush()
            print(format_row(row), flush=True)
            if i % args.checkpoint_every == 0 or i == args.iterations:
                checkpoint = algo.save_to_path((args.checkpoint_dir / f"iter_{row['iteration']:06d}").resolve())
                print(f"checkpoint: {checkpoint}", flush=True)
    finally:
        writer.close()
        progress.close()
        algo.stop()
        ray.shutdown()
    if checkpoint is not None:
        print(f"score it with: rollbot_gym.training.rllib.RllibPolicy.from_checkpoint({str(checkpoint)!r}).predict(obs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
