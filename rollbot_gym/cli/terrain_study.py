"""The analytic baselines on slopes and rough ground, beside what statics allows.

    rollbot-gym terrain-study --readme docs/results/terrain.md --limits-page docs/theory/terrain.md

For each terrain ID and policy it plays the line task at every grade of --grades, uphill, downhill
and across (one line per seed and direction, its ground fixed by reset options), then random lines
under each relief of --roughness, in batches of robots. Prints the tables; writes every episode's
metrics to OUT/terrain.csv and success and uphill energy against grade to OUT/terrain.png.
--readme FILE rewrites FILE's sections terrain-grades-<robot> and terrain-roughness, --limits-page
FILE the section terrain-limits (the holding and climbing limits). In Python: rollbot_gym.studies.terrain.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import command_parser, parse_seeds
from rollbot_gym.studies import terrain, terrain_pages
from rollbot_gym.tools.interrupts import plain_interrupts
from rollbot_gym.tools.readme import write_section
from rollbot_gym.tools.tables import made_by
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "terrain-study"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument(
        "--env-ids", nargs="+", default=list(terrain.TERRAIN_IDS), metavar="ID", help="terrain IDs (default: both)"
    )
    p.add_argument(
        "--policies",
        nargs="+",
        default=list(terrain.POLICIES),
        metavar="SPEC",
        help="policy specs (default %(default)s)",
    )
    p.add_argument(
        "--grades",
        nargs="+",
        type=float,
        default=list(terrain.GRADES),
        metavar="DEG",
        help="grades in degrees (default 0 to 4.5 by 0.5)",
    )
    p.add_argument(
        "--roughness",
        nargs="*",
        type=float,
        default=list(terrain.ROUGHNESS),
        metavar="M",
        help="relief RMS heights in metres, on flat mean ground (default 0 to 0.006 by 0.001; none: no relief rows)",
    )
    p.add_argument(
        "--seeds",
        nargs="+",
        default=["0..19"],
        metavar="SEED",
        help="integers and inclusive ranges A..B: a line per seed and direction (default 0..19, the benchmark's)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[f"{k}={v}" for k, v in terrain.ENV_KWARGS.items()],
        metavar="KEY=VALUE",
        help="env arguments over each ID's (default timestep=0.005 frame_skip=4)",
    )
    p.add_argument("--out", type=Path, default=Path("outputs/terrain"), help="folder of the CSV and the figure")
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose terrain sections get the tables")
    p.add_argument(
        "--limits-page", type=Path, metavar="FILE", help="Markdown file whose terrain-limits section gets the limits"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(argv)
    try:
        seeds, env_kwargs = parse_seeds(args.seeds), parse_env_kwargs(args.env_kwargs)
        for spec in args.policies:
            PolicySpec.parse(spec)  # a spec that cannot mean anything is refused before any episode
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    plan = terrain.Plan(
        tuple(args.env_ids), tuple(args.policies), tuple(args.grades), tuple(args.roughness), tuple(seeds), env_kwargs
    )
    try:
        with plain_interrupts():
            study = terrain.run(plan, progress=lambda row: print(terrain.progress_line(row), flush=True))
    except (AgentFileError, PolicyUnavailable) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"rollbot-gym {NAME}: interrupted; nothing written", file=sys.stderr)
        return 130
    made = made_by(shlex.join(["rollbot-gym", NAME, *argv]))
    sections = {
        f"terrain-grades-{terrain.robot_slug(env_id)}": f"{made}.\n\n{terrain_pages.grade_table(study, env_id)}"
        for env_id in plan.env_ids
    }
    if plan.roughness:
        sections["terrain-roughness"] = f"{made}.\n\n{terrain_pages.roughness_table(study)}"
    limits = f"{made}.\n\n{terrain_pages.limits_table(study.limits)}"
    print("\n\n".join([limits, *sections.values()]))
    terrain.write_csv(study, args.out / "terrain.csv")
    figure = terrain_pages.plot(study, args.out / "terrain.png")
    print(f"wrote {args.out / 'terrain.csv'} and {figure}")
    if args.readme:
        for name, text in sections.items():
            write_section(args.readme, name, text)
    if args.limits_page:
        write_section(args.limits_page, "terrain-limits", limits)
    return 0


if __name__ == "__main__":
    sys.exit(main())
