"""How close policies track to the least error any controller can reach, line by line.

For every seed and robot, :func:`measure` resets the line task, takes the floor of that episode
(:func:`rollbot_gym.control.tracking_floor.tracking_floor`: what the masses' moment at the start
and the line's start at rest cost any controller), then runs each policy on the same episode and
keeps its maximum tracking error beside the floor, both as fractions of the reference's path.
:func:`table` writes them as Markdown, with a line per robot of the largest of each and the
policies' ratios to the floor; :func:`report` adds the line that says how it was made.

    >>> from rollbot_gym.studies.tracking_floor import measure, table
    >>> results = {"nominal": measure("nominal", ["controller:adaptive"], [0, 1], {"randomize": True})}
    >>> print(table(results, ["controller:adaptive"], [0, 1], bar=0.003))  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.agents.episodes import episode_metrics, path_length, run_episode
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.control.tracking_floor import tracking_floor
from rollbot_gym.tools.tables import made_by, markdown_table, seed_text

ISSUE_BAR = 0.003  # issue 23's maximum error, a fraction of the path: 0.3 %


def measure(
    robot: str, policies: Sequence[str | PolicySpec], seeds: Sequence[int], env_kwargs: dict[str, Any]
) -> np.ndarray:
    """Per seed: the path (m), the floor and each policy's maximum error (fractions of the path),
    shape ``(len(seeds), 2 + len(policies))``. ``robot`` is a robot (its latest env ID) or an env ID."""
    env_id = robot if "/" in robot else rollbot_gym.ROBOT_IDS[robot]
    env = gym.make(env_id, **{**env_kwargs, "task": "line"})
    loaded = [PolicySpec.parse(spec).load(env) for spec in policies]
    rows = []
    for seed in seeds:
        env.reset(seed=seed)
        floor = tracking_floor(env)
        episodes = [run_episode(env, policy, seed) for policy in loaded]
        path = path_length(episodes[0].reference_path)
        rows.append([path, floor / path] + [episode_metrics(e)["tracking_max_path"] for e in episodes])
    env.close()
    return np.array(rows)


def table(
    results: dict[str, np.ndarray], policies: Sequence[str | PolicySpec], seeds: Sequence[int], bar: float = ISSUE_BAR
) -> str:
    """Markdown: a row per seed (path, then per robot the floor and each policy, in %), and a line
    per robot with the largest of each and the policies' ratios to the floor."""
    labels = [PolicySpec.parse(spec).label for spec in policies]
    head = ["line (seed)", "path (m)"] + [f"{robot}: {name}" for robot in results for name in ["floor", *labels]]
    first = next(iter(results.values()))
    cells = [
        [
            str(seed),
            f"{first[i, 0]:.3f}",
            *(f"{100 * value:.3f} %" for rows in results.values() for value in rows[i, 1:]),
        ]
        for i, seed in enumerate(seeds)
    ]
    lines = [markdown_table(head, cells), ""]
    for robot, rows in results.items():
        floor = rows[:, 1]
        parts = [
            f"floor up to {100 * floor.max():.3f} % (line {seeds[int(floor.argmax())]}), above "
            f"{100 * bar:g} % on {int((floor > bar).sum())} of {len(seeds)} lines"
        ]
        for j, label in enumerate(labels):
            ratio = rows[:, 2 + j] / floor
            parts.append(
                f"{label} up to {100 * rows[:, 2 + j].max():.3f} %, above {100 * bar:g} % on "
                f"{int((rows[:, 2 + j] > bar).sum())}, {ratio.min():.2f}-{ratio.max():.2f} x its line's floor"
            )
        lines.append(f"- {robot}: " + "; ".join(parts) + ".")
    return "\n".join(lines) + "\n"


def report(
    results: dict[str, np.ndarray],
    policies: Sequence[str | PolicySpec],
    seeds: Sequence[int],
    env_arguments: Sequence[str],
    command: str,
    bar: float = ISSUE_BAR,
) -> str:
    """The results section: the line that says how it was made (``env_arguments`` as given), then :func:`table`."""
    how = (
        f": the line task, seeds {seed_text(seeds)}, env arguments {', '.join(env_arguments) or 'none'}; "
        "maximum tracking error in % of each line's path."
    )
    return f"{made_by(command, how)}\n\n" + table(results, policies, seeds, bar)
