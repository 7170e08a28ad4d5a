"""The figures the site's prose quotes, each read at build time from the generated table that measured it.

A page writes ``{{ name }}`` (a MyST substitution, ``conf.py`` passes :func:`substitutions`); the
value is a cell of a table between the markers a command rewrites (:mod:`rollbot_gym.tools.readme`),
so it is never typed by hand and moves when the table is regenerated. ``tests/docs/test_prose_numbers.py``
fails on a measured figure in the prose that comes from no such table.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from rollbot_gym.tools.readme import read_tables

ROOT = Path(__file__).resolve().parents[2]
NUMBER = re.compile(r"[-+−]?\d[\d,]*(?:\.\d+)?")


@dataclass(frozen=True)
class Figure:
    """A cell's leading number: the ``table``-th table of ``section`` in ``page`` (from the repository
    root), the row whose cells start with ``row``'s values, its ``column``."""

    page: str
    section: str
    row: tuple[tuple[str, str], ...]
    column: str
    table: int = 0

    def read(self, root: Path = ROOT) -> str:
        rows = read_tables(root / self.page, self.section)[self.table]
        found = [r for r in rows if all(r[header].startswith(value) for header, value in self.row)]
        if len(found) != 1:
            raise LookupError(f"{self.page} {self.section}: {len(found)} rows match {dict(self.row)}")
        number = NUMBER.search(found[0][self.column])
        if number is None:
            raise LookupError(f"{self.page} {self.section}: no number in {self.column!r} of {dict(self.row)}")
        return number.group()


_CONTROLLER = (("robot", "recommended"), ("what", "its default controller"))
_NOMINAL = (("robot", "nominal"),)
_RATIO = "× the nominal robot's controller on the same 20 lines"
_CH5 = "docs/results/controller.md"
FIGURES = {
    # the README's headline (rollbot-gym benchmark --headline README.md)
    "recommended_energy": Figure("README.md", "headline", _CONTROLLER, "energy/m (J/m)"),
    "recommended_ratio": Figure("README.md", "headline", _CONTROLLER, _RATIO),
    "nominal_energy": Figure("README.md", "headline", _NOMINAL, "energy/m (J/m)"),
    # the ch. 5 table (rollbot-gym ch5 --readme docs/results/controller.md), the nominal robot
    "ch5_report_max_error": Figure(_CH5, "ch5-table", (("manoeuvre", "same, `report` tuning"),), "nominal"),
    "ch5_improved_max_error": Figure(_CH5, "ch5-table", (("manoeuvre", "1 m line in 10 s"),), "nominal"),
}


def substitutions(root: Path = ROOT) -> dict[str, str]:
    """Every figure of :data:`FIGURES` by name, as its table writes it."""
    return {name: figure.read(root) for name, figure in FIGURES.items()}
