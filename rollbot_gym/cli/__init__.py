"""The ``rollbot-gym`` command (also ``python -m rollbot_gym``): one subcommand a module.

Each module of this package is one subcommand with a ``main(argv=None) -> int`` that tests call
directly. Ctrl-C ends any of them with one line and exit status 130 (a command that keeps what it
had done, such as ``benchmark``, says where). A module is
imported only when its subcommand runs, so ``rollbot-gym list`` needs no torch, and a subcommand
whose extra is not installed says which one to install. These modules import the environments,
never the other way round.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NamedTuple

from rollbot_gym.tools.interrupts import plain_interrupts


class Command(NamedTuple):
    module: str
    extra: str | None  # the pip extra its optional imports come from
    summary: str  # what it does, and what it writes where


COMMANDS = {
    "list": Command(
        "rollbot_gym.cli.listing",
        None,
        "the registered env IDs, robots, tasks and the agents of --agents DIR (default "
        "baselines/agents here); writes nothing",
    ),
    "validate": Command(
        "rollbot_gym.cli.validate",
        "plots",
        "the report's ch. 4: the analytic model against MuJoCo; abridged table on stdout, the "
        "full one and figures in outputs/validation/",
    ),
    "ch5": Command(
        "rollbot_gym.cli.ch5",
        "plots",
        "the report's ch. 5 controller experiments; table on stdout, figures in outputs/ch5/",
    ),
    "energy-study": Command(
        "rollbot_gym.cli.energy_study",
        "plots",
        "springs, stiffness, base drives and speed; tables on stdout, CSVs and figures in "
        "outputs/energy_study/ (about 45 min; --quick for minutes)",
    ),
    "train": Command(
        "rollbot_gym.cli.train",
        "train",
        "train an SB3 agent from rl-zoo3-style hyperparameters (rl-zoo3's flag names); run folder "
        "outputs/train/<algo>_<robot>_<task>/",
    ),
    "train-rllib": Command(
        "rollbot_gym.cli.train_rllib",
        "rllib",
        "train PPO with RLlib; checkpoints and logs in outputs/rllib/<robot>-<task>-seed<seed>/",
    ),
    "benchmark": Command(
        "rollbot_gym.cli.benchmark",
        None,
        "score policies on the same seeded episodes of every robot and task; table on stdout, "
        "CSVs, JSON and figures in outputs/benchmark/",
    ),
    "record": Command(
        "rollbot_gym.cli.record",
        "video",
        "one seeded episode of a policy as a video with the task drawn: the file --out names",
    ),
    "view": Command("rollbot_gym.cli.view", None, "MuJoCo's live viewer with a policy driving; writes nothing"),
    "bench-speed": Command(
        "rollbot_gym.cli.bench_speed",
        "train",
        "steps per second of the envs and vector envs, and the ratios; tables on stdout",
    ),
    "bench-learning": Command(
        "rollbot_gym.cli.bench_learning",
        "train",
        "time to a trained agent: train from scratch until the evaluations reach "
        "--threshold success, timed, per seed; table on stdout, results in "
        "outputs/bench_learning/<algo>_<robot>_<task>/",
    ),
    "spring-bases": Command(
        "rollbot_gym.cli.spring_bases",
        "plots",
        "where policies put the VSS spring bases against the load-carrying position, one "
        "seeded episode each; numbers on stdout, the figure --out names",
    ),
    "tracking-floor": Command(
        "rollbot_gym.cli.tracking_floor",
        None,
        "policies' maximum tracking error on the line task beside the least any "
        "controller can reach there, line by line; table on stdout",
    ),
    "controller-targets": Command(
        "rollbot_gym.cli.controller_targets",
        None,
        "the default controller against its targets on validation lines (randomised and nominal "
        "robots); table on stdout, exit status 1 where a target is missed",
    ),
    "clone": Command(
        "rollbot_gym.cli.clone",
        "train",
        "clone the controller into a PPO agent (behaviour cloning with DAgger) for train --resume to "
        "fine-tune; model, statistics and sidecar in --out",
    ),
    "terrain-study": Command(
        "rollbot_gym.cli.terrain_study",
        "plots",
        "the controllers on slopes (grade x uphill, downhill, across) and rough ground, beside the "
        "statics bound; tables on stdout, CSV and figure in outputs/terrain/ (about 15 min)",
    ),
    "curves": Command(
        "rollbot_gym.cli.curves",
        "train",
        "'curves table': the tables of training runs from their curves (stdout); 'curves plot': "
        "learning-curve figures, the file --out names",
    ),
}


def parser() -> argparse.ArgumentParser:
    width = max(map(len, COMMANDS))
    listing = "\n".join(f"  {name:<{width}}  {command.summary}" for name, command in COMMANDS.items())
    p = argparse.ArgumentParser(
        prog="rollbot-gym",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Tools of the rollbot_gym environments. Outputs go under the working directory; "
        "--readme FILE rewrites a Markdown file's generated tables (docs/results/) only when it is given.",
        epilog=f"commands:\n{listing}\n\n'rollbot-gym COMMAND --help' says what each takes.",
    )
    p.add_argument("command", choices=COMMANDS, metavar="COMMAND", help="one of the commands below")
    p.add_argument("arguments", nargs=argparse.REMAINDER, help="the command's own arguments")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv[:1])  # the command's arguments are its own parser's to read
    command = COMMANDS[args.command]
    try:
        module = importlib.import_module(command.module)
        with plain_interrupts():
            return int(module.main(argv[1:]) or 0)
    except KeyboardInterrupt:  # Ctrl-C where the command does not say more itself: one line, no traceback
        print(f"rollbot-gym {args.command}: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:
        if command.extra is None or (exc.name or "").split(".")[0] == "rollbot_gym":
            raise
        print(
            f"rollbot-gym {args.command} needs the {command.extra!r} extra ({exc}): "
            f"pip install 'rollbot-gym[{command.extra}]'",
            file=sys.stderr,
        )
        return 2
