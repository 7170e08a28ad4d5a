"""The page of :mod:`rollbot_gym.studies.controller_targets`: its checks as the Markdown section
``controller-targets`` of ``docs/results/controller.md``."""

from __future__ import annotations

from collections.abc import Sequence

from rollbot_gym.studies.controller_targets import Check
from rollbot_gym.tools.tables import made_by, markdown_table, seed_text

README_SECTION = "controller-targets"


def table(checks: Sequence[Check]) -> str:
    """The Markdown table of ``checks``, a row each."""
    return markdown_table(
        ["robot", "target", "measured", "on", "met"],
        [[c.robot, c.target, c.measured, c.against, "yes" if c.met else "**no**"] for c in checks],
    )


def report(checks: Sequence[Check], seeds: Sequence[int], env_label: str, command: str) -> str:
    """The section of ``docs/results/controller.md``: how it was made, then :func:`table`."""
    how = (
        f": the default controller on {env_label}, the line task, validation seeds {seed_text(seeds)} (never the "
        "benchmark's), randomised (`randomize=True`) and with nominal parameters. Every ratio's two sides are "
        "measured on the same lines and env arguments."
    )
    return f"{made_by(command, how)}\n\n{table(checks)}\n"
