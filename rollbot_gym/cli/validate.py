"""Check the analytic model of ch. 3 against MuJoCo on the report's validation experiments (sec. 4.3).

Usage::

    rollbot-gym validate                       # every experiment on every robot
    rollbot-gym validate --robots vss --no-plots
    rollbot-gym validate --experiments exp1 --duration 5 --out /tmp/validation
    rollbot-gym validate --no-plots --readme README.md   # rewrite the README's table

(``python scripts/validate_model.py`` in a checkout is the same command.)

Each (robot, experiment) pair of :data:`rollbot_gym.studies.validation.EXPERIMENTS` is run in MuJoCo with
the experiment's mass (and spring-base) accelerations imposed; the analytic model is then evaluated
on the recorded state and compared with the simulator:

- tracking: how closely the masses (and spring bases) follow the experiment's reference;
- kinematics: positions, velocities and accelerations of the masses (eqs. 3.5, 3.7, 3.9);
- dynamics: the actuator forces (eqs. 3.12, 3.19, 3.21) and spring-base forces (eq. 3.22);
- forward models: the shell centre's path predicted from the reference motion alone, by the exact
  moment balance and by the simplified one of eq. 3.18 (the latter reported, not asserted);
- energy: actuator work against MuJoCo's change of energy, with the contact's work beside it.

The results go to stdout as a Markdown table of the abridged columns (:data:`README_COLUMNS`, all
of them with ``--full``), followed by the asserted tolerances
(:data:`rollbot_gym.studies.validation.TOLERANCES`) and any failures; progress goes to stderr. The full
table, every column of :data:`COLUMNS`, is written to ``<out>/validation.csv`` (``--out``,
default ``outputs/validation`` of the working directory). Unless ``--no-plots`` is given, five
PNGs per run are written there too (see :mod:`rollbot_gym.studies.validation_plots`; where matplotlib,
the ``plots`` extra, is installed). ``--readme FILE`` rewrites FILE's abridged table (between the
``validation-table`` markers, :data:`README_COLUMNS`), which ``tests/studies/test_numbers.py`` checks. The
exit status is 1 if any run misses a tolerance, else 0.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from string import Formatter

from rollbot_gym.tools.readme import write_section
from rollbot_gym.model.robots import ROBOTS, build_model
from rollbot_gym.studies.validation import (
    EXPERIMENTS, TOLERANCES, Comparison, Series, compare, failures, run_experiment, series,
)

SaveFigures = Callable[[Series, str, str], object]
"""Writes the figures of one run, given its series, robot and experiment."""


@dataclass(frozen=True)
class Column:
    """One numeric column of the table: a :class:`Comparison` attribute shown as ``value * scale``."""

    key: str
    label: str
    unit: str
    fmt: str
    scale: float = 1.0

    @property
    def header(self) -> str:
        return f"{self.label} ({self.unit})"

    def cell(self, c: Comparison) -> str:
        value = getattr(c, self.key)
        return "—" if math.isnan(value) else format(value * self.scale, self.fmt)


COLUMNS = (
    Column("tracking", "tracking max err", "mm", ".3f", 1e3),
    Column("position", "position max err", "m", ".1e"),
    Column("velocity", "velocity max err", "m/s", ".1e"),
    Column("acceleration", "acceleration max err", "m/s²", ".1e"),
    Column("force", "actuator force err", "rel.", ".1e"),
    Column("base_force", "spring-base force err", "rel.", ".1e"),
    Column("forward_exact", "exact forward model centre err", "% of path", ".3g", 100.0),
    Column("forward_simplified", "simplified model (3.18) centre err", "% of path", ".3g", 100.0),
    Column("path_length", "path length", "m", ".4g"),
    Column("work_actuators", "actuator work", "J", ".4g"),
    Column("energy_change", "energy change", "J", ".4g"),
    Column("work_contact", "contact work", "J", ".3g"),
    Column("slip_speed", "max slip speed", "mm/s", ".2g", 1e3),
    Column("sinking", "max contact penetration", "mm", ".2g", 1e3),
    Column("work_energy", "work–energy residual at end", "% of gross work", ".3g", 100.0),
    Column("work_energy_max", "work–energy residual, max over run", "% of gross work", ".3g", 100.0),
)

README_SECTION = "validation-table"
README_COLUMNS = {  # header -> cell template over the COLUMNS' keys, each in its COLUMNS unit
    "tracking (mm)": "{tracking:.3f}",
    "kinematics pos / vel / acc": "{position:.1e} / {velocity:.1e} / {acceleration:.1e}",
    "force err": "{force:.1e}",
    "base force err": "{base_force:.1e}",
    "exact fwd (% path)": "{forward_exact:.3f}",
    "3.18 fwd (% path)": "{forward_simplified:.1f}",
    "path (m)": "{path_length:.3f}",
    "contact slip (mm/s) / sinking (mm)": "{slip_speed:.2f} / {sinking:.2f}",
    "work–energy end / max (%)": "{work_energy:.4f} / {work_energy_max:.3f}",
}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rollbot-gym validate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS), help="robots to run")
    parser.add_argument(
        "--experiments", nargs="+", choices=list(EXPERIMENTS), default=list(EXPERIMENTS),
        help="experiments to run (each on the robots it applies to)",
    )
    parser.add_argument("--duration", type=float, default=10.0, help="length of each run, s (default 10)")
    parser.add_argument(
        "--out", type=Path, default=Path("outputs/validation"),
        help="folder for validation.csv (the full table) and the PNG figures (default %(default)s)",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--full", action="store_true", help="print every column, not the abridged table")
    parser.add_argument(
        "--timestep", type=float, default=None,
        help="physics step, s (default: the MJCF's 2 ms); e.g. 0.005 for the env's coarser option",
    )
    parser.add_argument("--readme", type=Path, help="Markdown file whose validation table to rewrite")
    args = parser.parse_args(argv)
    if not args.duration > 0.0:
        parser.error("--duration must be positive")
    if not runs(args.robots, args.experiments):
        parser.error("none of the chosen experiments applies to the chosen robots")
    everything = runs(args.robots, args.experiments) == runs(list(ROBOTS), list(EXPERIMENTS))
    if args.readme and not (everything and args.duration == 10.0 and args.timestep is None):
        parser.error("--readme quotes the default runs: every robot and experiment, 10 s, the MJCF's time step")
    return args


def runs(robots: list[str], experiments: list[str]) -> list[tuple[str, str]]:
    """The (robot, experiment) pairs to run, in table order: robots first, then experiments."""
    return [
        (r, e) for r in ROBOTS if r in robots
        for e in EXPERIMENTS if e in experiments and r in EXPERIMENTS[e].robots
    ]


def figure_writer(out: Path) -> SaveFigures:
    """``save_figures`` bound to ``out``, with matplotlib imported (headless) only when plots are wanted."""
    import matplotlib

    matplotlib.use("Agg")
    from rollbot_gym.studies.validation_plots import save_figures

    return lambda s, robot, experiment: save_figures(s, robot, experiment, out)


def run_one(
    robot: str, experiment: str, duration: float, save: SaveFigures | None, timestep: float | None = None
) -> Comparison:
    """Run, compare and (optionally) plot one pair."""
    record = run_experiment(robot, experiment, duration=duration, model=build_model(robot, timestep))
    s = series(record)
    if save is not None:
        save(s, robot, experiment)
    return compare(record, s)


def table(comparisons: list[Comparison]) -> str:
    """The Markdown table of the results, one row per run."""
    headers = ["robot", "experiment", *(col.header for col in COLUMNS), "result"]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for c in comparisons:
        cells = [c.robot, c.experiment, *(col.cell(c) for col in COLUMNS), "FAIL" if failures(c) else "pass"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def short_table(comparisons: list[Comparison]) -> str:
    """The abridged columns of :data:`README_COLUMNS` with the result: what fits a terminal."""
    headers = ["robot", "exp.", *README_COLUMNS, "result"]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for c in comparisons:
        cells = [c.robot, c.experiment, *readme_cells(c).values(), "FAIL" if failures(c) else "pass"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(comparisons: list[Comparison], path: Path) -> Path:
    """Every column of :data:`COLUMNS` in its unit, one row per run, with the result."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["robot", "experiment", *(col.header for col in COLUMNS), "result"])
        for c in comparisons:
            writer.writerow([c.robot, c.experiment, *(getattr(c, col.key) * col.scale for col in COLUMNS),
                             "FAIL" if failures(c) else "pass"])
    return path


def readme_cells(c: Comparison) -> dict[str, str]:
    """The cells of :data:`README_COLUMNS` for one run; "—" where a value does not apply (NaN)."""
    values = {col.key: getattr(c, col.key) * col.scale for col in COLUMNS}
    cells = {}
    for header, template in README_COLUMNS.items():
        keys = [key for _, key, _, _ in Formatter().parse(template) if key]
        cells[header] = "—" if any(math.isnan(values[key]) for key in keys) else template.format(**values)
    return cells


def readme_table(comparisons: list[Comparison]) -> str:
    """The abridged Markdown table of the README, one row per run."""
    headers = ["robot", "exp.", *README_COLUMNS]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for c in comparisons:
        lines.append("| " + " | ".join([c.robot, c.experiment, *readme_cells(c).values()]) + " |")
    return "\n".join(lines) + "\n"


def legend() -> str:
    """One line with the tolerances behind the result column, in the table's units."""
    by_key = {col.key: col for col in COLUMNS}
    parts = []
    for key, limit in TOLERANCES.items():
        col = by_key.get(key)
        parts.append(f"{col.label} ≤ {limit * col.scale:g} {col.unit}" if col else f"{key} ≤ {limit:g}")
    return "Asserted: " + "; ".join(parts) + ". Other columns are reported only."


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    plots = not args.no_plots and importlib.util.find_spec("matplotlib") is not None
    if not args.no_plots and not plots:
        print("no figures: matplotlib is not installed (pip install 'rollbot-gym[plots]')", file=sys.stderr)
    save = figure_writer(args.out) if plots else None
    pairs = runs(args.robots, args.experiments)
    comparisons = []
    for n, (robot, experiment) in enumerate(pairs, start=1):
        start = time.perf_counter()
        print(f"[{n}/{len(pairs)}] {robot} {experiment} ...", end=" ", file=sys.stderr, flush=True)
        comparisons.append(run_one(robot, experiment, args.duration, save, args.timestep))
        verdict = "FAIL" if failures(comparisons[-1]) else "pass"
        print(f"{verdict} ({time.perf_counter() - start:.1f} s)", file=sys.stderr, flush=True)
    if save is not None:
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
