"""Sections of a Markdown file that a script regenerates: the text between two HTML comments,
``<!-- NAME:start -->`` and ``<!-- NAME:end -->``, which Markdown renders as nothing.

The commands that measure (``rollbot-gym validate``, ``ch5``, ``energy-study``, ``benchmark``,
``tracking-floor``, ``bench-speed``, ``bench-learning``) or read committed learning curves
(``rollbot-gym curves table``) rewrite their sections with ``--readme FILE``, the pages of
``docs/results/`` (and ``benchmark --headline`` the README's); ``tests/studies/test_numbers.py``
reads them back to check that the committed numbers still hold.
"""

from __future__ import annotations

import os
from pathlib import Path


def markers(name: str) -> tuple[str, str]:
    """The start and end comments of section ``name``."""
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def _split(path: Path, name: str) -> tuple[str, str, str]:
    """``path``'s text as (before the start marker, between the markers, from the end marker on)."""
    start, end = markers(name)
    head, found_start, rest = path.read_text().partition(start)
    body, found_end, tail = rest.partition(end)
    if not found_start or not found_end:
        raise ValueError(f"{path} lacks the markers {start} ... {end}")
    return head, body, end + tail


def read_section(path: Path, name: str) -> str:
    """What lies between the markers of section ``name`` in ``path``."""
    return _split(path, name)[1]


def write_section(path: Path, name: str, body: str) -> None:
    """Replace what lies between the markers of section ``name`` in ``path`` with ``body`` (one
    newline after the start marker, ``body`` ending in one before the end marker)."""
    head, _, tail = _split(path, name)
    start, _ = markers(name)
    body = body.rstrip("\n")
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # whole or not at all: an interrupt
    temporary.write_text(f"{head}{start}\n{body}\n{tail}")  # leaves the page as it was
    os.replace(temporary, path)


def read_tables(path: Path, name: str) -> list[list[dict[str, str]]]:
    """The Markdown tables of section ``name`` in ``path``, in order: each a list of rows, a row a
    dict of its cells by column header (what the tests and the site's substitutions read back)."""
    return [rows for _, rows in captioned_tables(path, name)]


def captioned_tables(path: Path, name: str) -> list[tuple[str, list[dict[str, str]]]]:
    """:func:`read_tables`, each table with its caption: the last line of text above it ("" if none)."""
    return captioned_tables_in(read_section(path, name))


def captioned_tables_in(text: str) -> list[tuple[str, list[dict[str, str]]]]:
    """The Markdown tables of ``text`` (a section's, or what a study writes into one), in order, each
    with its caption and its rows as dicts of cells by column header."""
    found: list[tuple[str, list[list[str]]]] = []
    previous, caption = "", ""
    for line in text.splitlines():
        if line.startswith("|"):
            if not previous.startswith("|"):
                found.append((caption, []))
            found[-1][1].append([cell.strip() for cell in line.strip().strip("|").split("|")])
        elif line.strip():
            caption = line.strip()
        previous = line
    return [(text, [dict(zip(rows[0], row, strict=True)) for row in rows[2:]]) for text, rows in found]
