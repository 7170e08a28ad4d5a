"""Where a policy puts the VSS robot's spring bases, against where the springs would carry the load.

    rollbot-gym spring-bases --policies sb3:baselines/agents/ppo_vsslocking_line.zip \\
        "controller:improved,support,0.9" --env-id rollbot_gym/RollbotVSSLocking-v1 \\
        --env-kwargs timestep=0.005 frame_skip=4 --seed 0 --out baselines/curves/spring_bases.png

Runs one seeded episode per policy and plots, per spoke, the base's position q_s and the position
at which its spring would carry the spoke's whole load in the policy's own state, q - l_s + G/k
(the support schedule's target, with the static and centripetal load and no clipping). It prints
each policy's energy charged to the mass motors and to the base drives, and how far its bases were
from that target (RMS, mm). Writes only the image --out names. In Python:
rollbot_gym.studies.spring_bases.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rollbot_gym.cli.common import command_parser
from rollbot_gym.studies.spring_bases import plot, spring_bases, summary_line
from rollbot_gym.training.policies import AgentFileError, PolicyUnavailable, parse_env_kwargs, split_spec

NAME = "spring-bases"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument("--policies", nargs="+", required=True, metavar="SPEC", help="policy specs, as the benchmark's")
    p.add_argument(
        "--env-id",
        default="rollbot_gym/RollbotVSSLocking-v1",
        metavar="ID",
        help="a registered env ID whose robot has moving, stiff spring bases (default %(default)s)",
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
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        for spec in args.policies:
            split_spec(spec)
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    try:
        records = spring_bases(args.policies, args.env_id, env_kwargs, args.seed)
    except (AgentFileError, PolicyUnavailable, ValueError) as exc:  # ValueError: an env without spring bases
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    for label, record in records.items():
        print(summary_line(label, record))
    if args.out:
        print(plot(records, args.out, args.title))
    return 0


if __name__ == "__main__":
    sys.exit(main())
