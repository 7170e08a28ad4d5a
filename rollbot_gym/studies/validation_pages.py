"""The validation study's pages (:mod:`rollbot_gym.studies.validation`): of its comparisons, :func:`table`
(every column of :data:`COLUMNS`), :func:`short_table` and :func:`readme_table` (the abridged
:data:`README_COLUMNS`, the results page's), :func:`write_csv` and :func:`legend`."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from string import Formatter

from rollbot_gym.studies.validation import TOLERANCES, Comparison, failures
from rollbot_gym.tools.tables import markdown_table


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
"""Every column of the full table (``validation.csv``, ``--full``)."""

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


def table(comparisons: list[Comparison]) -> str:
    """The Markdown table of the results, every column of :data:`COLUMNS`, one row per run."""
    headers = ["robot", "experiment", *(col.header for col in COLUMNS), "result"]
    rows = [
        [c.robot, c.experiment, *(col.cell(c) for col in COLUMNS), "FAIL" if failures(c) else "pass"]
        for c in comparisons
    ]
    return markdown_table(headers, rows)


def short_table(comparisons: list[Comparison]) -> str:
    """The abridged columns of :data:`README_COLUMNS` with the result: what fits a terminal."""
    headers = ["robot", "exp.", *README_COLUMNS, "result"]
    rows = [[c.robot, c.experiment, *readme_cells(c).values(), "FAIL" if failures(c) else "pass"] for c in comparisons]
    return markdown_table(headers, rows)


def write_csv(comparisons: list[Comparison], path: Path) -> Path:
    """Every column of :data:`COLUMNS` in its unit, one row per run, with the result."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["robot", "experiment", *(col.header for col in COLUMNS), "result"])
        for c in comparisons:
            writer.writerow(
                [
                    c.robot,
                    c.experiment,
                    *(getattr(c, col.key) * col.scale for col in COLUMNS),
                    "FAIL" if failures(c) else "pass",
                ]
            )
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
    return markdown_table(headers, [[c.robot, c.experiment, *readme_cells(c).values()] for c in comparisons]) + "\n"


def legend() -> str:
    """One line with the tolerances behind the result column, in the table's units."""
    by_key = {col.key: col for col in COLUMNS}
    parts = []
    for key, limit in TOLERANCES.items():
        col = by_key.get(key)
        parts.append(f"{col.label} ≤ {limit * col.scale:g} {col.unit}" if col else f"{key} ≤ {limit:g}")
    return "Asserted: " + "; ".join(parts) + ". Other columns are reported only."
