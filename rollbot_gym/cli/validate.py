"""Check the analytic model of ch. 3 against MuJoCo on the report's validation experiments (sec. 4.3).

    rollbot-gym validate                       # every experiment on every robot
    rollbot-gym validate --robots vss --no-plots
    rollbot-gym validate --experiments exp1 --duration 5 --out /tmp/validation
    rollbot-gym validate --no-plots --readme docs/results/validation.md   # rewrite the results page's table

Each (robot, experiment) pair is run in MuJoCo with the experiment's mass (and spring-base)
accelerations imposed; the analytic model is then evaluated on the recorded state and compared
with the simulator:

- tracking: how closely the masses (and spring bases) follow the experiment's reference;
- kinematics: positions, velocities and accelerations of the masses (eqs. 3.5, 3.7, 3.9);
- dynamics: the actuator forces (eqs. 3.12, 3.19, 3.21) and spring-base forces (eq. 3.22);
- forward models: the shell centre's path predicted from the reference motion alone, by the exact
  moment balance and by the simplified one of eq. 3.18 (the latter reported, not asserted);
- energy: actuator work against MuJoCo's change of energy, with the contact's work beside it.

The results go to stdout as a Markdown table of the abridged columns (all of them with --full),
followed by the asserted tolerances and any failures; progress goes to stderr. The full table,
every column, is written to <out>/validation.csv (--out, default outputs/validation of the
working directory). Unless --no-plots is given, five PNGs per run are written there too (where
matplotlib, the plots extra, is installed). --readme FILE rewrites FILE's abridged table (between
the validation-table markers), which tests/studies/test_numbers.py checks. The exit status is 1 if
any run misses a tolerance, else 0. The study itself is rollbot_gym.studies.validation.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

from rollbot_gym.cli.common import command_parser
from rollbot_gym.model.robots import ROBOTS
from rollbot_gym.studies.validation import failures, run_one, runs
from rollbot_gym.studies.validation_experiments import EXPERIMENTS
from rollbot_gym.studies.validation_pages import (
    COLUMNS,
    README_COLUMNS,
    README_SECTION,
    legend,
    readme_table,
    short_table,
    table,
    write_csv,
)
from rollbot_gym.tools.readme import write_section


def parser() -> argparse.ArgumentParser:
    p = command_parser("validate", __doc__)
    p.add_argument("--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS), help="robots to run")
    p.add_argument(
        "--experiments",
        nargs="+",
        choices=list(EXPERIMENTS),
        default=list(EXPERIMENTS),
        help="experiments to run (each on the robots it applies to)",
    )
    p.add_argument("--duration", type=float, default=10.0, help="length of each run, s (default 10)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/validation"),
        help="folder for validation.csv (the full table) and the PNG figures (default %(default)s)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument(
        "--full",
        action="store_true",
        help=f"print every column ({len(COLUMNS)}), not the abridged table ({len(README_COLUMNS)})",
    )
    p.add_argument(
        "--timestep",
        type=float,
        default=None,
        help="physics step, s (default: the MJCF's 2 ms); e.g. 0.005 for the env's coarser option",
    )
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose validation table to rewrite")
    return p


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = parser()
    args = p.parse_args(argv)
    if not args.duration > 0.0:
        p.error("--duration must be positive")
    if not runs(args.robots, args.experiments):
        p.error("none of the chosen experiments applies to the chosen robots")
    everything = runs(args.robots, args.experiments) == runs()
    if args.readme and not (everything and args.duration == 10.0 and args.timestep is None):
        p.error("--readme quotes the default runs: every robot and experiment, 10 s, the MJCF's time step")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    plots = not args.no_plots and importlib.util.find_spec("matplotlib") is not None
    if not args.no_plots and not plots:
        print("no figures: matplotlib is not installed (pip install 'rollbot-gym[plots]')", file=sys.stderr)
    figures = args.out if plots else None
    pairs = runs(args.robots, args.experiments)
    comparisons = []
    for n, (robot, experiment) in enumerate(pairs, start=1):
        start = time.perf_counter()
        print(f"[{n}/{len(pairs)}] {robot} {experiment} ...", end=" ", file=sys.stderr, flush=True)
        comparisons.append(run_one(robot, experiment, args.duration, args.timestep, figures))
        verdict = "FAIL" if failures(comparisons[-1]) else "pass"
        print(f"{verdict} ({time.perf_counter() - start:.1f} s)", file=sys.stderr, flush=True)
    if figures is not None:
        print(f"figures in {args.out}", file=sys.stderr)

    print(table(comparisons) if args.full else short_table(comparisons))
    print(f"\nthe full table: {write_csv(comparisons, args.out / 'validation.csv')}", file=sys.stderr)
    print()
    print(legend())
    missed = [f"- {c.robot} {c.experiment}: {', '.join(failures(c))}" for c in comparisons if failures(c)]
    if missed:
        print("\nFailures:\n" + "\n".join(missed))
    if args.readme:
        write_section(args.readme, README_SECTION, readme_table(comparisons))
        print(f"\nrewrote the validation table of {args.readme}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
