"""How close policies track to the least error any controller can reach, line by line.

    rollbot-gym tracking-floor --policies controller:adaptive --seeds 0..19 \\
        --env-kwargs randomize=True --readme docs/results/controller.md

For every seed and robot it resets the line task, takes the floor of that episode (what the
masses' moment at the start and the line's start at rest cost any controller; see
rollbot_gym.control.tracking_floor), then runs each policy on the same episode and prints its
maximum tracking error beside the floor, both in % of the reference's path. Writes nothing, but
--readme FILE rewrites FILE's section --section with the table. In Python:
rollbot_gym.studies.tracking_floor.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import rollbot_gym
from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import command_parser, parse_seeds
from rollbot_gym.seeds import BENCHMARK_SEEDS
from rollbot_gym.studies.tracking_floor import ISSUE_BAR, measure, report
from rollbot_gym.tools.readme import write_section
from rollbot_gym.tools.tables import seed_text
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "tracking-floor"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument(
        "--policies",
        nargs="+",
        default=["controller:adaptive"],
        metavar="SPEC",
        help="policy specs, as the benchmark's (default %(default)s)",
    )
    p.add_argument(
        "--robots",
        nargs="+",
        choices=list(rollbot_gym.ROBOT_IDS),
        default=list(rollbot_gym.ROBOT_IDS),
        help="robots, each on its latest env ID (default: all)",
    )
    p.add_argument(
        "--seeds",
        nargs="+",
        default=[seed_text(BENCHMARK_SEEDS)],
        metavar="SEED",
        help=f"integers and inclusive ranges A..B, one line each (default {seed_text(BENCHMARK_SEEDS)}: the "
        "benchmark's)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=["randomize=True"],
        metavar="KEY=VALUE",
        help="env arguments (default randomize=True)",
    )
    p.add_argument(
        "--bar",
        type=float,
        default=ISSUE_BAR,
        help="maximum error asked for, a fraction of the path (default 0.003: issue 23's 0.3 %%)",
    )
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose section --section gets the table")
    p.add_argument("--section", default="tracking-floor", help="the --readme section (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    try:  # the arguments: a seed, an env argument or a spec that does not parse
        seeds, env_kwargs = parse_seeds(args.seeds), parse_env_kwargs(args.env_kwargs)
        policies = [PolicySpec.parse(spec) for spec in args.policies]
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    try:
        results = {robot: measure(robot, policies, seeds, env_kwargs) for robot in args.robots}
    except (AgentFileError, PolicyUnavailable) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    command = "rollbot-gym tracking-floor " + shlex.join(argv)
    text = report(results, policies, seeds, args.env_kwargs, command, args.bar)
    print(text)
    if args.readme:
        write_section(args.readme, args.section, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
