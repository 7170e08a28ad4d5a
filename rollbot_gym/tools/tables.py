"""How the generated tables write steps and seeds."""

from __future__ import annotations

from collections.abc import Sequence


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
