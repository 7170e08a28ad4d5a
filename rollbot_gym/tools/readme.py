"""Sections of a Markdown file that a script regenerates: the text between two HTML comments,
``<!-- NAME:start -->`` and ``<!-- NAME:end -->``, which Markdown renders as nothing.

The commands that measure (``rollbot-gym validate``, ``ch5``, ``energy-study``, ``benchmark``,
``tracking-floor``, ``bench-speed``, ``bench-learning``) or read committed learning curves
(``rollbot-gym curves table``) rewrite their sections with ``--readme FILE``, the pages of
``docs/results/`` (and ``benchmark --headline`` the README's); ``tests/studies/test_numbers.py``
reads them back to check that the committed numbers still hold.
"""

from __future__ import annotations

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
    path.write_text(f"{head}{start}\n{body}\n{tail}")
