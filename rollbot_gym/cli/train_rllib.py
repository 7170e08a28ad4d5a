"""Train PPO with RLlib (new API stack) on a rollbot_gym env, on this machine or on a Ray cluster.

    rollbot-gym train-rllib                                    # nominal robot, line task, local
    rollbot-gym train-rllib --env-id rollbot_gym/RollbotVSS-v1 --task goal --iterations 200
    rollbot-gym train-rllib --address auto --num-env-runners 32 --num-envs-per-env-runner 4

(From Python, rollbot_gym.training.rllib.train_rllib is the same run.) It needs the rllib extra, in an environment
of its own (Ray pins its Gymnasium): pip install 'rollbot-gym[rllib]'.

Without --address a local Ray instance is started with --num-cpus CPUs (2); with it the command
joins an existing cluster (auto: the one ray start set up on this node) and the env runners spread
over its nodes. Each node needs rollbot-gym[rllib] installed with the same Ray and Python versions;
the env itself is unchanged: RLlib's env runners create it as
gymnasium.make_vec("rollbot_gym:rollbot_gym/...", task=...), and the rollbot_gym: prefix makes each
worker import (and so register) the package.

Every iteration prints one line: the mean return, the env's episode metrics (energy, tracking
error, success), the env steps sampled and the time. The full results go to TensorBoard (--logdir,
default <checkpoint-dir>/tensorboard; the episode metrics sit beside
env_runners/episode_return_mean) and, as one JSON object a line, to <checkpoint-dir>/progress.jsonl
(default outputs/rllib/<robot>-<task>-seed<seed> of the working directory). Checkpoints are written
every --checkpoint-every iterations and at the end to <checkpoint-dir>/iter_NNNNNN; load one for
scoring with rollbot_gym.agents.rllib.RllibPolicy.from_checkpoint(path), or resume training with
--restore path.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

from rollbot_gym.cli.common import command_parser, env_ids_text
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.training.rllib import DEFAULT_ENV_ID, rllib_env_id, train_rllib

RLLIB_MISSING = (
    "rollbot-gym train-rllib needs the rllib extra, in an environment of its own (Ray pins its "
    "Gymnasium): pip install 'rollbot-gym[rllib]', or bash scripts/test_rllib.sh in a checkout"
)


def parser() -> argparse.ArgumentParser:
    """The command line; defaults are sized for a 2-core machine (as the package's ppo.yml is)."""
    p = command_parser("train-rllib", __doc__)
    p.add_argument(
        "--env-id",
        default=DEFAULT_ENV_ID,
        metavar="ID",
        help=f"a registered env ID, with or without the 'rollbot_gym:' prefix: {env_ids_text()} (default %(default)s)",
    )
    p.add_argument("--task", default="line", choices=TASKS, help="the env's task (default %(default)s)")
    p.add_argument(
        "--env-kwargs",
        type=json.loads,
        default={},
        help='more env arguments as JSON, e.g. \'{"energy_weight": 5.0, "randomize": true}\'',
    )
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help="cut episodes shorter than the task (gymnasium's TimeLimit); default: the task's length",
    )
    p.add_argument(
        "--num-env-runners",
        type=int,
        default=2,
        help="remote env runners (1 CPU each); 0 samples in the driver process (default %(default)s)",
    )
    p.add_argument(
        "--num-envs-per-env-runner", type=int, default=2, help="envs each env runner steps (default %(default)s)"
    )
    p.add_argument(
        "--num-learners", type=int, default=0, help="remote learners; 0 learns in the driver (default %(default)s)"
    )
    p.add_argument("--num-gpus-per-learner", type=float, default=0.0, help="GPUs of each learner (default %(default)s)")
    p.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="torch threads of this process, where the learner runs with --num-learners 0 (0: torch's "
        "default); more than 1 pays only on an idle machine with cores to spare (default %(default)s)",
    )
    p.add_argument("--iterations", type=int, default=10, help="training iterations (default %(default)s)")
    p.add_argument(
        "--train-batch-size", type=int, default=2048, help="env steps per iteration, per learner (default %(default)s)"
    )
    p.add_argument("--minibatch-size", type=int, default=128, help="PPO's minibatch (default %(default)s)")
    p.add_argument("--num-epochs", type=int, default=10, help="PPO's epochs per iteration (default %(default)s)")
    p.add_argument("--lr", type=float, default=3e-4, help="learning rate (default %(default)s)")
    p.add_argument("--gamma", type=float, default=0.99, help="discount (default %(default)s)")
    p.add_argument("--lambda", dest="lambda_", type=float, default=0.95, help="GAE's lambda (default %(default)s)")
    p.add_argument("--clip-param", type=float, default=0.2, help="PPO's clip (default %(default)s)")
    p.add_argument("--entropy-coeff", type=float, default=0.0, help="entropy bonus (default %(default)s)")
    p.add_argument(
        "--hidden", default="128,128", help="hidden layer sizes of the policy and value MLPs (default %(default)s)"
    )
    p.add_argument(
        "--checkpoint-dir",
        type=Path,
        default=None,
        help="where checkpoints and logs go; default outputs/rllib/<robot>-<task>-seed<seed>",
    )
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=10,
        help="iterations between checkpoints, and one at the end (default %(default)s)",
    )
    p.add_argument("--logdir", type=Path, default=None, help="TensorBoard folder; default <checkpoint-dir>/tensorboard")
    p.add_argument("--restore", type=Path, default=None, help="resume from this algorithm checkpoint")
    p.add_argument(
        "--address", default=None, help="Ray cluster to join ('auto' or host:port); default: start a local instance"
    )
    p.add_argument(
        "--num-cpus",
        type=int,
        default=2,
        help="CPUs of the local Ray instance, without --address (default %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="the algorithm's seed (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    try:
        rllib_env_id(args.env_id)
        hidden = [int(h) for h in str(args.hidden).split(",") if h.strip()]
    except ValueError as exc:
        p.error(str(exc))
    if importlib.util.find_spec("ray") is None:
        print(f"{RLLIB_MISSING} (no module named 'ray')", file=sys.stderr)
        return 2
    run = train_rllib(
        args.env_id,
        task=args.task,
        env_kwargs=args.env_kwargs,
        max_episode_steps=args.max_episode_steps,
        num_env_runners=args.num_env_runners,
        num_envs_per_env_runner=args.num_envs_per_env_runner,
        num_learners=args.num_learners,
        num_gpus_per_learner=args.num_gpus_per_learner,
        torch_threads=args.torch_threads,
        iterations=args.iterations,
        train_batch_size=args.train_batch_size,
        minibatch_size=args.minibatch_size,
        num_epochs=args.num_epochs,
        lr=args.lr,
        gamma=args.gamma,
        lambda_=args.lambda_,
        clip_param=args.clip_param,
        entropy_coeff=args.entropy_coeff,
        hidden=hidden,
        checkpoint_dir=args.checkpoint_dir,
        checkpoint_every=args.checkpoint_every,
        logdir=args.logdir,
        restore=args.restore,
        address=args.address,
        num_cpus=args.num_cpus,
        seed=args.seed,
        log=lambda line: print(line, flush=True),
    )
    if run.checkpoint is not None:
        print(
            f"score it with: rollbot_gym.agents.rllib.RllibPolicy.from_checkpoint({str(run.checkpoint)!r}).predict(obs)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
