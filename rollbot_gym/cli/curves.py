"""``rollbot-gym curves table|plot``: the tables of training runs and the learning-curve figures.

``table`` (:mod:`rollbot_gym.cli.curve_table`) prints the tables of ``baselines/curve_tables.yml``
read off committed curves, and rewrites a README's sections only with ``--readme``; ``plot``
(:mod:`rollbot_gym.cli.plot_curves`) draws curve CSVs into the one image ``--out`` names.
"""

from __future__ import annotations

import argparse
import sys

from rollbot_gym.cli import curve_table, plot_curves

PARTS = {"table": curve_table.main, "plot": plot_curves.main}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="rollbot-gym curves", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("part", choices=PARTS, help="table or plot ('rollbot-gym curves PART --help')")
    p.add_argument("arguments", nargs=argparse.REMAINDER, help="the part's own arguments")
    argv = sys.argv[1:] if argv is None else list(argv)
    args = p.parse_args(argv[:1])
    return PARTS[args.part](argv[1:])
