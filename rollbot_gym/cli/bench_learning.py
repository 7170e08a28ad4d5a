"""Time to a trained agent: train from scratch until the evaluations meet a stop rule, and time it.

    rollbot-gym bench-learning --algo ppo --env-id rollbot_gym/RollbotNominal-v1 --task line \\
        --seeds 1000 2000 3000 --budget 3000000 --readme docs/results/learning.md

Each seed is one run, one after the other, built as rollbot-gym train builds it (the same
hyperparameter file and --hyperparams overrides, the same envs, VecNormalize, and evaluations on
the fixed episodes seeded seed + 10000), without checkpoints or TensorBoard. Every --eval-freq steps
it evaluates, and the run ends at the first evaluation that meets the stop rule, or at --budget
steps:

- --stop success (the default): the evaluation's success reaches --threshold (default 0.9);
- --stop optimum: the evaluation's episodes meet the optimum targets: every episode a
  success, mean RMS tracking error at most --max-rms (default 0.003 m), no episode's largest error
  above --max-path-pct of its path (default 1 %), and mean energy per metre at most --energy-ratio
  (default 1.25) times the --reference policy's on the same episodes (default: the controller, with
  the support schedule on self-locking spring bases, share on direct-drive ones), which is simulated
  once per seed before its run.

Per run it measures:

- the wall time and steps to that evaluation (evaluations included; their share is its own column);
- steps per second, and CPU use: user + system seconds of this process (and of SubprocVecEnv
  workers) over the wall seconds, i.e. the cores kept busy;
- the env alone: random actions through the same vector env (a fresh copy, normalised alike) for
  --env-seconds before the run, the most steps per second any learner could reach on it.

--algo sbx-ppo, sbx-sac or sbx-crossq trains SBX's jit-compiled learner (JAX; the sbx extra) on the
same envs and files instead of SB3's.

It is a timing: run it alone on the machine, never in the test suite. --out (default
outputs/bench_learning/<algo>_<robot>_<task>) receives results.csv and results.json (every number,
the stop rule and its thresholds, the hyperparameters, the command) and a folder seed<seed>/ per run
holding its curve (eval/metrics.csv, copied to <algo>_<robot>_<task>_curve.csv) and the agent as it
was at the stop, with its sidecar (saved after the timing), for rollbot-gym benchmark. A seed's
folder is emptied before its run. --readme FILE rewrites FILE's section --section (default
learning-<algo>-<robot>-<task>) with the table and a "Made by" line that holds this command. From
Python: rollbot_gym.studies.bench_learning.bench_learning(Experiment(...)).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from rollbot_gym.agents.errors import PolicyUnavailable
from rollbot_gym.cli.common import DEFAULT_ENV_ID, add_env_id, command_parser, experiment, parse_seeds
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.studies.bench_learning import (
    STOP_RULES,
    StopRule,
    bench_learning,
    check,
    default_section,
    reference_spec,
)
from rollbot_gym.tools.readme import read_section, write_section
from rollbot_gym.training.callbacks import OptimumTargets
from rollbot_gym.training.experiment import VEC_ENVS
from rollbot_gym.training.hyperparams import LEARNERS, algorithm

TARGET_OPTIONS = ("max_rms", "max_path_pct", "energy_ratio", "reference")


def parser() -> argparse.ArgumentParser:
    p = command_parser("bench-learning", __doc__)
    p.add_argument(
        "--algo",
        choices=list(LEARNERS),
        default="ppo",
        help="SB3's PPO or SAC, or SBX's (JAX; the 'sbx' extra) PPO, SAC or CrossQ; sbx-ppo reads "
        "ppo.yml, sbx-sac sac.yml, sbx-crossq crossq.yml (default %(default)s)",
    )
    add_env_id(p, DEFAULT_ENV_ID, "--env")
    p.add_argument("--task", choices=TASKS, help="the env's task (default: the file's env_kwargs, else line)")
    p.add_argument(
        "--seeds",
        nargs="+",
        default=["0"],
        help="training seeds, one run each, in turn: integers and ranges such as 1000 2000 3000 or 0..2 (default 0)",
    )
    p.add_argument(
        "--stop",
        choices=STOP_RULES,
        default="success",
        help="what ends a run before its budget: success (the evaluation's success reaches --threshold) "
        "or targets (its episodes meet the optimum targets below); default %(default)s",
    )
    p.add_argument(
        "--threshold", type=float, help="with --stop success: the success rate that ends a run (default 0.9)"
    )
    p.add_argument(
        "--max-rms",
        type=float,
        help="with --stop optimum: the largest mean RMS tracking error, in "
        f"metres (default {OptimumTargets.max_rms:g}, i.e. 3 mm)",
    )
    p.add_argument(
        "--max-path-pct",
        type=float,
        help="with --stop optimum: the largest error any episode may "
        f"reach, in percent of its path's length (default {OptimumTargets.max_path * 100:g})",
    )
    p.add_argument(
        "--energy-ratio",
        type=float,
        help="with --stop optimum: the most energy per metre, as a "
        f"multiple of the reference policy's on the same episodes (default {OptimumTargets.energy_ratio:g})",
    )
    p.add_argument(
        "--reference",
        metavar="POLICY_SPEC",
        help="with --stop optimum: the policy whose energy per metre the targets compare against, "
        "e.g. controller:improved,support (default: the controller, with the support schedule on "
        "self-locking spring bases, share on direct-drive ones)",
    )
    p.add_argument("--budget", type=int, help="most env steps of a run (default: the file's n_timesteps)")
    p.add_argument("--eval-freq", type=int, default=50_000, help="env steps between evaluations (default %(default)s)")
    p.add_argument("--eval-episodes", type=int, default=10, help="fixed evaluation episodes (default %(default)s)")
    p.add_argument(
        "--eval-envs",
        type=int,
        default=1,
        help="envs that play the evaluation episodes side by side, as for rollbot-gym train (default "
        "%(default)s; env i is seeded seed + 10000 + i)",
    )
    p.add_argument(
        "--env-seconds",
        type=float,
        default=5.0,
        help="seconds of random actions through the vector env alone, per run (default %(default)s)",
    )
    p.add_argument(
        "--conf",
        "--conf-file",
        help="hyperparameter file, or the name of one of the package's; default the package's <algo>.yml",
    )
    p.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="override the file's entries, as for rollbot-gym train, e.g. n_epochs=5 batch_size=512",
    )
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="environment arguments")
    p.add_argument("--n-envs", type=int, help="parallel envs (default: the file's n_envs)")
    p.add_argument(
        "--vec-env", choices=VEC_ENVS, default="batched", help="as for rollbot-gym train (default %(default)s)"
    )
    p.add_argument(
        "--nthread",
        type=int,
        default=1,
        help="MuJoCo threads of --vec-env batched (default %(default)s; 0 takes every core)",
    )
    p.add_argument("--torch-threads", type=int, default=1, help="torch threads (default %(default)s)")
    p.add_argument("--out", type=Path, help="results folder (default outputs/bench_learning/<algo>_<robot>_<task>)")
    p.add_argument("--readme", type=Path, help="Markdown file whose section --section to rewrite with the table")
    p.add_argument("--section", help="the README section's name (default learning-<algo>-<robot>-<task>)")
    p.add_argument("--verbose", type=int, default=0, help="SB3's verbosity: 0, 1 or 2 (default %(default)s)")
    return p


def stop_rule(p: argparse.ArgumentParser, args: argparse.Namespace) -> StopRule:
    """The --stop rule with its thresholds; refuses a threshold of the other rule."""
    given = [f"--{name.replace('_', '-')}" for name in TARGET_OPTIONS if getattr(args, name) is not None]
    if args.stop == "success" and given:
        p.error(f"{', '.join(given)}: options of --stop optimum, not of --stop success")
    if args.stop == "optimum" and args.threshold is not None:
        p.error("--threshold: the success rate of --stop success; --stop optimum requires 100 % success")
    for name in ("max_rms", "max_path_pct", "energy_ratio"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            p.error(f"--{name.replace('_', '-')} {value:g}: must be positive")
    defaults = OptimumTargets()
    targets = OptimumTargets(
        max_rms=args.max_rms if args.max_rms is not None else defaults.max_rms,
        max_path=args.max_path_pct / 100 if args.max_path_pct is not None else defaults.max_path,
        energy_ratio=args.energy_ratio if args.energy_ratio is not None else defaults.energy_ratio,
    )
    try:
        return StopRule(args.stop, args.threshold if args.threshold is not None else 0.9, targets, args.reference)
    except ValueError as exc:
        p.error(str(exc))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = parser()
    args = p.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        p.error(f"--seeds {' '.join(args.seeds)}: {exc}")
    stop = stop_rule(p, args)
    run_of = experiment(args, overrides=args.hyperparams, n_timesteps=args.budget)
    try:
        algorithm(args.algo)
        rec = run_of.resolve()
    except (ImportError, FileNotFoundError, KeyError) as exc:
        p.error(str(exc.args[0] if isinstance(exc, KeyError) else exc))
    budget = args.budget if args.budget is not None else rec.hyper.n_timesteps
    try:  # what bench_learning would refuse, refused here before anything is written
        check(run_of, budget, args.env_seconds, seeds)
        reference_spec(rec, stop)
    except (ValueError, PolicyUnavailable) as exc:
        p.error(str(exc))
    if args.section and not args.readme:
        p.error("--section names a section of the --readme file: give --readme too")
    section = args.section or default_section(rec.name)
    if args.readme:
        try:
            read_section(args.readme, section)
        except (OSError, ValueError) as exc:
            p.error(f"--readme {args.readme}: {exc}")
    goal = f"{stop.threshold:.0%}" if stop.rule == "success" else "the optimum targets"

    def report(row: dict) -> None:
        outcome = f"reached {goal}" if row["reached"] else f"{goal} not reached"
        missed = f" (missed: {row['missed']})" if row.get("missed") else ""
        print(
            f"seed {row['seed']}: {outcome}{missed} after {row['steps']} steps, {row['wall_s']:.1f} s "
            f"({row['steps_per_s']:.0f} steps/s, {row['cpu_cores']:.2f} cores; env alone "
            f"{row['env_steps_per_s']:.0f} steps/s)",
            flush=True,
        )

    result = bench_learning(
        run_of,
        seeds=seeds,
        stop=stop,
        env_seconds=args.env_seconds,
        command=f"rollbot-gym bench-learning {shlex.join(argv)}".strip(),
        verbose=args.verbose,
        on_seed=report,
    )
    text = result.table
    print(f"\n{text}")
    if args.readme:
        write_section(args.readme, section, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
