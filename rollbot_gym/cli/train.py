"""Train a Stable-Baselines3 agent on a rollbot_gym environment, from an rl-zoo3-style YAML file.

    rollbot-gym train --algo ppo --env-id rollbot_gym/RollbotVSSLocking-v2 --task line \\
        --vec-env batched --seed 1000 --out outputs/train/ppo_vsslocking_v2_line

(From Python, rollbot_gym.training.train(Experiment(...)) is the same run: these options are the
fields of rollbot_gym.training.experiment.Experiment, and their defaults are its own.) The
hyperparameter file (default: the package's <algo>.yml, the same from any folder; --conf names a
file, or another of the package's by name, e.g. --conf ppo_residual) has rl-zoo3's layout: a
top-level key per env ID (or default) holding n_timesteps, policy, n_envs, normalize,
policy_kwargs (a Python expression in a string; nn is torch.nn), optionally env_kwargs, and the
algorithm's own arguments; lin_<x> for learning_rate or clip_range is a linear decay from x
to 0. The same file therefore works with python -m rl_zoo3.train --gym-packages rollbot_gym --algo
ppo --env rollbot_gym/RollbotVSS-v1 --conf-file <the file>, and this command takes rl-zoo3's
flag names beside its own: --env, --conf-file, -n/--n-timesteps, -i/--trained-agent, --save-freq,
--hyperparams, --eval-freq, --eval-episodes, --seed, --vec-env.

The n_envs copies of the env run in this process (--vec-env dummy), one process each (subproc), or
all in one MuJoCo batch (batched). Observations and rewards are normalised by VecNormalize when the
file says normalize; a separate env, its normalisation frozen and synced from training, is
evaluated every --eval-freq steps on the same seeded episodes.

The run folder --out (default outputs/train/<algo>_<robot>_<task>, from the working directory)
receives:

- <name>.zip, <name>_vecnormalize.pkl, <name>.yml and <name>_curve.csv: the final model, its
  normalisation statistics, its sidecar and its learning curve;
- best_model.zip (+ best_model_vecnormalize.pkl): the best model of the periodic evaluations,
  whose results are in eval/evaluations.npz and eval/metrics.csv;
- checkpoints/: models, statistics and sidecars every --checkpoint-freq steps;
- tb/: TensorBoard logs (tensorboard --logdir <out>/tb); monitor/: episode logs;
- run.yml: what was run (arguments, hyperparameters, versions) and how fast.

Files are written whole or not at all (a temporary file, then a rename). Ctrl-C (SIGINT) or SIGTERM
stops the run at the next step: it saves the agent, its statistics, the curve and a sidecar saying
interrupted: true, and exits with status 130 (SIGINT) or 143 (SIGTERM). A second Ctrl-C stops at
once, saving nothing more.

--resume MODEL.zip loads a model and the statistics beside it and trains on: by default until the
file's n_timesteps are done, or --timesteps more; a checkpoint's sidecar carries the earlier wall
time on. SAC resumes with an empty replay buffer (buffers are not saved: they reach hundreds of MB).
--hyperparams KEY=VALUE ... overrides entries of the file; on a resume those it names (a learning
rate, gradient_steps, target_entropy, not the networks' shapes) replace the saved model's.
"""

from __future__ import annotations

import argparse
import signal
import sys

from rollbot_gym.cli.common import add_env_id, command_parser, experiment
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.training.experiment import VEC_ENVS, Experiment
from rollbot_gym.training.hyperparams import LEARNERS, parse_env_kwargs
from rollbot_gym.training.interrupt import SecondSignal
from rollbot_gym.training.run import train


def parser() -> argparse.ArgumentParser:
    p = command_parser("train", __doc__)
    p.add_argument(
        "--algo",
        choices=list(LEARNERS),
        default=Experiment.algo,
        help="SB3's PPO or SAC (default %(default)s), or SBX's jit-compiled PPO, SAC or CrossQ (the 'sbx' "
        "extra; sbx-ppo reads ppo.yml, sbx-sac sac.yml, sbx-crossq crossq.yml)",
    )
    add_env_id(p, Experiment.env_id, "--env")
    p.add_argument("--task", choices=TASKS, help="the env's task (default: the file's env_kwargs, else line)")
    p.add_argument(
        "--timesteps",
        "-n",
        "--n-timesteps",
        type=int,
        help="env steps to train (default: the file's n_timesteps, or what is left of them when resuming)",
    )
    p.add_argument("--n-envs", type=int, help="parallel envs (default: the file's n_envs)")
    p.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default=Experiment.vec_env,
        help="all envs in this process, one process each (SubprocVecEnv), or all robots in one MuJoCo "
        "batch (RollbotSb3VecEnv; no env_wrapper). Which is fastest at which size is "
        "docs/results/speed.md's vector-env table (default %(default)s: with few envs on few cores "
        "the pipes of subproc cost more than its parallel stepping gains)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=Experiment.seed,
        help="training seed: robot i is seeded seed + i, evaluation env i seed + 10000 + i (default %(default)s)",
    )
    p.add_argument("--out", help="run folder (default outputs/train/<name>)")
    p.add_argument(
        "--name",
        help="stem of the saved agent's files (default <algo>_<robot>_<task>, e.g. for a "
        "second agent of one robot and task on other env kwargs)",
    )
    p.add_argument(
        "--conf",
        "--conf-file",
        "-conf",
        help="hyperparameter file, or the name of one of the package's (ppo_residual, ...); default "
        "the package's <algo>.yml",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments, e.g. energy_weight=5 energy_model=positive_work",
    )
    p.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="override the file's entries, as rl-zoo3's --hyperparams does, e.g. learning_rate=1e-4 "
        "gradient_steps=4; with --resume, these (and only these) change the loaded model",
    )
    p.add_argument(
        "--resume",
        "-i",
        "--trained-agent",
        help="model .zip to continue training (its VecNormalize stats are loaded too)",
    )
    p.add_argument("--export", help="also copy the final model and stats here, e.g. baselines/agents")
    p.add_argument(
        "--eval-freq",
        type=int,
        default=Experiment.eval_freq,
        help="env steps between evaluations (default %(default)s)",
    )
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=Experiment.eval_episodes,
        help="fixed episodes of each evaluation (default %(default)s)",
    )
    p.add_argument(
        "--eval-envs",
        type=int,
        default=Experiment.eval_envs,
        help="envs the evaluation plays its episodes in, side by side (default %(default)s: one after "
        "the other; env i is seeded seed + 10000 + i, so another number plays other episodes)",
    )
    p.add_argument(
        "--checkpoint-freq",
        "--save-freq",
        type=int,
        default=Experiment.checkpoint_freq,
        help="env steps between checkpoints (default %(default)s)",
    )
    p.add_argument(
        "--nthread",
        type=int,
        default=Experiment.nthread,
        help="MuJoCo threads of --vec-env batched (default %(default)s: two runs side by side on 2 cores "
        "each keep one; 0 takes every core)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=Experiment.torch_threads,
        help="torch threads in this process (default %(default)s)",
    )
    p.add_argument(
        "--no-progress-bar", dest="progress_bar", action="store_false", help="no progress bar (for logs and tests)"
    )
    p.add_argument("--verbose", type=int, default=0, help="SB3's verbosity: 0, 1 or 2 (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    run_of = experiment(
        args,
        overrides=parse_env_kwargs(args.hyperparams),
        n_timesteps=args.timesteps,
        seed=args.seed,
        checkpoint_freq=args.checkpoint_freq,
        name=args.name,
    )
    try:
        run_of.check()
    except ValueError as exc:
        p.error(str(exc))
    try:
        run = train(
            run_of,
            resume=args.resume,
            export=args.export,
            progress_bar=args.progress_bar,
            verbose=args.verbose,
        )
    except SecondSignal as exc:
        print(f"rollbot-gym train: {exc}; files being written were left as they were", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("rollbot-gym train: interrupted before training started; nothing saved", file=sys.stderr)
        return 130
    summary = run.summary
    if run.signal is not None:
        what = (
            f"stopped at {run.timesteps} steps and saved {run.model_path} (sidecar: interrupted: true; "
            f"--resume {run.model_path} trains on)"
            if run.interrupted
            else f"saved {run.model_path}"
        )
        print(f"rollbot-gym train: {signal.Signals(run.signal).name}: {what}", file=sys.stderr)
        return 128 + run.signal
    print(
        f"{summary['steps_this_run']} steps in {summary['wall_seconds']} s "
        f"({summary['steps_per_second']} steps/s, {summary['cpu_minutes']} CPU-min); "
        f"saved {', '.join(summary['files'])}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
