"""Clone the analytic controller into a PPO agent (behaviour cloning with DAgger), for PPO to fine-tune.

    rollbot-gym clone --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 --conf ppo_terrain \\
        --out outputs/clone/vsslocking_terrain
    rollbot-gym train --algo ppo --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 --conf ppo_terrain \\
        --vec-env batched --resume outputs/clone/vsslocking_terrain/cloned.zip --timesteps 5000000

Builds the run's training envs from the file's ppo section (the batched env under its VecEnv
wrappers and VecNormalize) and a PPO model of its networks, then for --rounds rounds plays --steps
control steps of every robot, the expert's action with probability 0.5^round and the model's
otherwise, labels each observation with the expert's action, and fits the model's actor to the
labels and its critic to the returns (rollbot_gym.training.cloning). Writes OUT/<name>.zip, its
statistics and its sidecar (from_scratch: false; the rounds' losses and the behaviour's success
under start); prints a line per round. In Python: rollbot_gym.training.cloning.clone.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import DEFAULT_ENV_ID, add_env_id, command_parser
from rollbot_gym.tools.interrupts import plain_interrupts
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "clone"


def parser():
    from rollbot_gym.training.cloning import CloningPlan

    default = CloningPlan()
    p = command_parser(NAME, __doc__)
    add_env_id(p, DEFAULT_ENV_ID)
    p.add_argument(
        "--conf",
        metavar="FILE",
        help="hyperparameter file, or the name of one of the package's (ppo_terrain, ...); default ppo.yml",
    )
    p.add_argument(
        "--hyperparams", nargs="*", default=[], metavar="KEY=VALUE", help="entries of the section to replace"
    )
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="env arguments over the section's")
    p.add_argument("--expert", default=default.expert, metavar="SPEC", help="the policy to clone (default %(default)s)")
    p.add_argument("--rounds", type=int, default=default.rounds, help="DAgger rounds (default %(default)s)")
    p.add_argument(
        "--steps", type=int, default=default.steps, help="control steps per robot a round (default %(default)s)"
    )
    p.add_argument(
        "--epochs", type=int, default=default.epochs, help="passes over the data after each round (default %(default)s)"
    )
    p.add_argument("--n-envs", type=int, help="robots of the batch (default: the section's n_envs)")
    p.add_argument("--seed", type=int, default=0, help="robot i of the batch is seeded seed + i (default %(default)s)")
    p.add_argument("--nthread", type=int, default=1, help="MuJoCo threads of the batch (default 1)")
    p.add_argument(
        "--out", type=Path, default=Path("outputs/clone"), help="folder of the model, statistics and sidecar"
    )
    p.add_argument("--name", default="cloned", help="file stem (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    from rollbot_gym.training.cloning import CloningPlan, clone
    from rollbot_gym.training.experiment import Experiment

    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        PolicySpec.parse(args.expert)
        env_kwargs, overrides = parse_env_kwargs(args.env_kwargs), parse_env_kwargs(args.hyperparams)
        if args.rounds < 1 or args.steps < 1 or args.epochs < 1:
            raise ValueError("--rounds, --steps and --epochs must be at least 1")
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    plan = CloningPlan(expert=args.expert, rounds=args.rounds, steps=args.steps, epochs=args.epochs)

    def report(record):
        print(
            f"round {record['round']}: beta {record['beta']:.3f}, {record['samples']} samples, "
            f"behaviour success {record['success']:.0%} over {record['episodes']} episodes, "
            f"actor MSE {record['actor_mse']:.4g}, value MSE {record['value_mse']:.4g}",
            flush=True,
        )

    try:
        experiment = Experiment(
            args.env_id,
            algo="ppo",
            hyperparams=args.conf,
            overrides=overrides,
            env_kwargs=env_kwargs,
            seed=args.seed,
            n_envs=args.n_envs,
            vec_env="batched",
            nthread=args.nthread,
            out=args.out,
            name=args.name,
        )
        with plain_interrupts():
            done = clone(experiment, plan, progress=report)
    except (AgentFileError, PolicyUnavailable, FileNotFoundError, KeyError, ValueError) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"rollbot-gym {NAME}: interrupted; nothing written", file=sys.stderr)
        return 130
    print(f"wrote {done.model_path} and its sidecar ({done.sidecar['wall_time_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
