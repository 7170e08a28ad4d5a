"""The writer of every generated Markdown table: its rows of cells, its "Made by" line, and how
steps and seeds are written in them.

A study computes its rows as data; its page turns them into cells (strings) and hands them here,
so that every table of ``docs/results/`` has one layout: a header row, a ``|---|`` rule, a row per
line, and above it the line that names the command which made it (``tests/studies/test_numbers.py``
reads both back).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """The Markdown table of ``headers`` and ``rows`` of cells (no newline at its end). Headers are
    unique, so that a table read back by header (:func:`rollbot_gym.tools.readme.read_tables`) loses
    no column; a repeated one raises ``ValueError``."""
    repeated = sorted({header for header in headers if list(headers).count(header) > 1})
    if repeated:
        raise ValueError(f"repeated table headers: {', '.join(repeated)}")
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cells) + " |" for cells in rows]
    return "\n".join(lines)


def made_by(command: str, how: str = "") -> str:
    """``Made by `COMMAND```, then ``how`` (``": the line task, ..."``): the line above a generated table."""
    return f"Made by `{command}`{how}"


def steps_text(steps: float, digits: int = 3) -> str:
    """``2500000`` -> ``"2.5 M"``, ``250000`` -> ``"250 k"`` (``digits`` significant digits)."""
    if steps >= 1e6:
        return f"{steps / 1e6:.{digits}g} M"
    return f"{steps / 1e3:.{digits}g} k"


def seed_text(seeds: Sequence[int]) -> str:
    """``[0, 1, 2, 3]`` -> ``"0..3"``; a list that is not such a range as it is."""
    seeds = list(seeds)
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(map(str, seeds))
