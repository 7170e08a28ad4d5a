"""The default controller against its targets, on validation lines (never the benchmark's).

    rollbot-gym controller-targets --readme docs/results/controller.md

Controller and schedule changes are tuned and checked here. On the recommended robot (--env-id, the
env's own step) the default controller must, on randomised robots: succeed on every line, keep its
largest error within 0.6 % of the path, spend at most 0.15 x the energy per metre of the nominal
robot's controller on the same randomised lines, and spend on no line more than 3 x the median
line's energy per metre; with nominal parameters: spend at most 1.1 x the best analytic schedule
on the same lines, and keep its largest error within 0.12 % of the path.

Prints the table (a row per target: what was measured, on which line or against what, and whether
it holds); --readme FILE rewrites FILE's section controller-targets with it. Exits with status 1
when a target is missed. In Python: rollbot_gym.studies.controller_targets.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import gymnasium as gym

import rollbot_gym
from rollbot_gym.cli.common import add_env_id, command_parser, parse_seeds
from rollbot_gym.studies.benchmark import env_label
from rollbot_gym.studies.controller_targets import SEEDS, judge, measure
from rollbot_gym.studies.controller_targets_pages import README_SECTION, report
from rollbot_gym.tools.readme import write_section
from rollbot_gym.tools.tables import seed_text
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "controller-targets"


def parser():
    p = command_parser(NAME, __doc__)
    add_env_id(p, rollbot_gym.RECOMMENDED_ID)
    p.add_argument(
        "--seeds",
        nargs="+",
        default=[seed_text(SEEDS)],
        metavar="SEED",
        help=f"validation lines: integers and inclusive ranges A..B (default {seed_text(SEEDS)}, the first of "
        "rollbot_gym.seeds.VALIDATION_SEEDS)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="env arguments of both robots beside randomize, e.g. timestep=0.005 frame_skip=4 (default: none)",
    )
    p.add_argument(
        "--readme", type=Path, metavar="FILE", help=f"Markdown file whose section {README_SECTION} to rewrite"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    try:  # a seed, an env argument or an ID that does not parse is refused before any episode
        seeds, env_kwargs = parse_seeds(args.seeds), parse_env_kwargs(args.env_kwargs)
        gym.spec(args.env_id)
        randomised, flat = measure(seeds, args.env_id, env_kwargs, progress=lambda line: print(line, file=sys.stderr))
        checks = judge(randomised, flat, args.env_id)  # ValueError: a row it needs was not scored
    except (ValueError, gym.error.Error) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    text = report(checks, seeds, env_label(args.env_id, env_kwargs), shlex.join(["rollbot-gym", NAME, *argv]))
    print(text)
    if args.readme:
        write_section(args.readme, README_SECTION, text)
    missed = [check for check in checks if not check.met]
    for check in missed:
        print(f"rollbot-gym {NAME}: missed ({check.robot}): {check.target}: {check.measured}", file=sys.stderr)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
