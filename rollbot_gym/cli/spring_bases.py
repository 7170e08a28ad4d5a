"""Where a policy puts the VSS robot's spring bases, against where the springs would carry the load.

    rollbot-gym spring-bases --policies sb3:baselines/agents/ppo_vsslocking_line.zip \\
        "controller:improved,support,0.9" --env-id rollbot_gym/RollbotVSSLocking-v1 \\
        --env-kwargs timestep=0.005 frame_skip=4 --seed 0 --out baselines/curves/spring_bases.png

Runs one seeded episode per policy and plots, per spoke, the base's position q_s and the position
at which its spring would carry the spoke's whole load in the policy's own state, q - l_s + G/k
(the support schedule's target, with the static and centripetal load and no clipping). It prints
each policy's energy charged to the mass motors and to the base drives, and how far its bases were
from that target (RMS, mm). Writes only the image --out names, and with --readme FILE the numbers as
a table in FILE's section --section. In Python:
rollbot_gym.studies.spring_bases.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import DEFAULT_ENV_ID, command_parser, env_ids_text
from rollbot_gym.studies.spring_bases import plot, spring_bases, summary_line, table
from rollbot_gym.tools.readme import read_section, write_section
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "spring-bases"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument("--policies", nargs="+", required=True, metavar="SPEC", help="policy specs, as the benchmark's")
    p.add_argument(
        "--env-id",
        default=DEFAULT_ENV_ID,
        metavar="ID",
        help=f"a registered env ID whose robot has moving, stiff spring bases: {env_ids_text()} (default %(default)s)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments, e.g. timestep=0.005 frame_skip=4",
    )
    p.add_argument("--seed", type=int, default=0, help="the episode's reset seed (default %(default)s)")
    p.add_argument("--title", default="", help="the figure's title (default none)")
    p.add_argument("--out", type=Path, metavar="FILE", help="image file to write (default: print the numbers only)")
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose section --section gets the numbers")
    p.add_argument("--section", default=NAME, help="the --readme section (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        policies = [PolicySpec.parse(spec) for spec in args.policies]
        if args.readme:
            read_section(args.readme, args.section)  # the section is there before the run
    except (ValueError, OSError) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    try:
        records = spring_bases(policies, args.env_id, env_kwargs, args.seed)
    except (AgentFileError, PolicyUnavailable, ValueError) as exc:  # ValueError: an env without spring bases
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    for label, record in records.items():
        print(summary_line(label, record))
    if args.out:
        print(plot(records, args.out, args.title))
    if args.readme:
        write_section(args.readme, args.section, table(records, shlex.join(["rollbot-gym", NAME, *argv])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
