"""The terrain study's pages: its tables (through :mod:`rollbot_gym.tools.tables`) and its figure.

:func:`grade_table` (one robot's grades), :func:`roughness_table` (the reliefs) and :func:`limits_table`
(the holding and climbing limits) turn a :class:`~rollbot_gym.studies.terrain.Study` into the Markdown
of ``docs/results/terrain.md`` and ``docs/theory/terrain.md``; :func:`plot` draws success and uphill
energy against grade. ``rollbot-gym terrain-study`` writes them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.sim.limits import GradeLimits
from rollbot_gym.studies.terrain import (
    BASELINE,
    DIRECTIONS,
    Row,
    Study,
    paired_ratio,
    relief_grade,
    robot_name,
    row_of,
)
from rollbot_gym.tools.tables import markdown_table

# A robot's grade rows are two tables, so that each fits the page: success, then tracking and energy.
GRADE_HEADERS = (
    "grade",
    "policy",
    "success: all",
    "uphill",
    "downhill",
    "across",
    "held without spin (statics)",
)
GRADE_ENERGY_HEADERS = (
    "grade",
    "policy",
    "RMS (mm)",
    "max (% of path)",
    "J/m",
    "uphill J/m ÷ M g sin θ",
    f"J/m ÷ `{BASELINE}`'s, lines both pass",
)
GRADE_CAPTIONS = (
    "Success, all lines and by direction, beside the share of lines statics holds without spin:",
    "Tracking (all three directions) and energy per metre:",
)
ROUGHNESS_HEADERS = (
    "robot",
    "relief RMS (mm)",
    "local grade, 99th percentile",
    "policy",
    "success",
    "RMS (mm)",
    "max (% of path)",
    "J/m",
)
LIMITS_HEADERS = (
    "robot",
    "mass (kg)",
    "hold: every orientation",
    "hold: median",
    "hold: best orientation",
    "climb at the line's peak acceleration: every orientation",
    "climb: best orientation",
    "floor, J/m per degree uphill",
)


def _number(value: float, form: str) -> str:
    return "–" if not math.isfinite(value) else format(value, form)


def _tracking_cells(row: Row) -> tuple[str, str, str]:
    """A row's RMS error (mm), its worst line's largest error (% of path) and its J/m."""
    return (
        _number(row.mean("tracking_rms") * 1e3, ".2f"),
        _number(row.most("tracking_max_path") * 100, ".2f"),
        _number(row.mean("energy_per_m"), ".2f"),
    )


def grade_table(study: Study, env_id: str) -> str:
    """One robot's grade rows, as two captioned tables (:data:`GRADE_CAPTIONS`): per grade and policy,
    success by direction and the share of lines held without spin; then RMS and worst error over all
    three directions, J/m, uphill J/m over its floor, and J/m over
    :data:`~rollbot_gym.studies.terrain.BASELINE`'s on the lines both pass."""
    rows = []
    for grade in study.plan.grades:
        baseline = [row_of(study.rows, env_id, BASELINE, grade, d) for d in DIRECTIONS]
        for policy in study.plan.policies:
            cells = [row_of(study.rows, env_id, policy, grade, d) for d in DIRECTIONS]
            up, down, across = cells
            if up is None or down is None or across is None:
                continue
            pooled = up.metrics + down.metrics + across.metrics
            every = Row(env_id, policy, grade, "all", 0.0, pooled, math.nan, 0.0)
            ratio = up.mean("energy_per_m") / up.floor_per_m if up.floor_per_m > 0 else math.nan
            against = math.nan
            if policy != BASELINE and all(b is not None for b in baseline):
                against = paired_ratio(pooled, [m for b in baseline if b is not None for m in b.metrics])
            rows.append(
                (
                    f"{grade:.1f}°",
                    f"`{PolicySpec.parse(policy).label}`",
                    f"{every.success:.0%}",
                    f"{up.success:.0%}",
                    f"{down.success:.0%}",
                    f"{across.success:.0%}",
                    f"{np.mean([c.feasible for c in (up, down, across)]):.0%}",
                    *_tracking_cells(every),
                    _number(ratio, ".1f"),
                    _number(against, ".2f"),
                )
            )
    success = markdown_table(GRADE_HEADERS, [row[: len(GRADE_HEADERS)] for row in rows])
    energy = markdown_table(GRADE_ENERGY_HEADERS, [row[:2] + row[len(GRADE_HEADERS) :] for row in rows])
    return f"{GRADE_CAPTIONS[0]}\n\n{success}\n\n{GRADE_CAPTIONS[1]}\n\n{energy}"


def roughness_table(study: Study) -> str:
    """The relief rows: per robot, relief and policy, the relief's local grade, success, RMS, worst
    error and J/m."""
    grades = {roughness: relief_grade(roughness) for roughness in study.plan.roughness}
    rows = []
    for env_id in study.plan.env_ids:
        for roughness in study.plan.roughness:
            for policy in study.plan.policies:
                found = [
                    r
                    for r in study.rows
                    if (r.env_id, r.policy, r.direction, r.roughness) == (env_id, policy, "random", roughness)
                ]
                if not found:
                    continue
                row = found[0]
                rows.append(
                    (
                        robot_name(env_id),
                        f"{roughness * 1e3:.0f}",
                        f"{grades[roughness]:.2f}°",
                        f"`{PolicySpec.parse(policy).label}`",
                        f"{row.success:.0%}",
                        *_tracking_cells(row),
                    )
                )
    return markdown_table(ROUGHNESS_HEADERS, rows)


def limits_table(limits: dict[str, GradeLimits]) -> str:
    """Each robot's holding and climbing limits (deg) and its uphill energy floor (J/m per degree)."""
    rows = []
    for env_id, limit in limits.items():
        floor = limit.robot_mass * 9.81 * math.sin(math.radians(1.0))
        rows.append(
            (
                robot_name(env_id),
                f"{limit.robot_mass:.2f}",
                f"{limit.hold_least:.2f}°",
                f"{limit.hold_median:.2f}°",
                f"{limit.hold_most:.2f}°",
                f"{limit.climb_least:.2f}°",
                f"{limit.climb_most:.2f}°",
                f"{floor:.2f}",
            )
        )
    return markdown_table(LIMITS_HEADERS, rows)


def plot(study: Study, path: str | Path) -> Path:
    """Success (all directions) and uphill J/m against grade, one column per robot, a line per policy,
    with the share of lines held without spin, the holding limits and the uphill floor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env_ids = study.plan.env_ids
    figure, axes = plt.subplots(2, len(env_ids), figsize=(5.5 * len(env_ids), 7), squeeze=False, sharex=True)
    grades = np.array(study.plan.grades)
    for column, env_id in enumerate(env_ids):
        top, bottom = axes[0, column], axes[1, column]
        for policy in study.plan.policies:
            success, energy = [], []
            for grade in grades:
                cells = [row_of(study.rows, env_id, policy, grade, d) for d in DIRECTIONS]
                pooled = [m for c in cells if c is not None for m in c.metrics]
                success.append(np.mean([m["success"] for m in pooled]) if pooled else np.nan)
                up = cells[0]
                energy.append(up.mean("energy_per_m") if up is not None else np.nan)
            if not np.isfinite(np.array(success, dtype=float)).any():
                continue  # an agent of the other robot
            label = PolicySpec.parse(policy).label
            top.plot(grades, 100 * np.array(success), marker="o", label=label)
            bottom.plot(grades, energy, marker="o", label=label)
        first = [row_of(study.rows, env_id, study.plan.policies[0], g, d) for g in grades for d in DIRECTIONS]
        bound = np.array([c.feasible if c is not None else np.nan for c in first]).reshape(len(grades), -1).mean(1)
        top.plot(grades, 100 * bound, color="k", linestyle=":", label="held without spin (statics)")
        limit = study.limits[env_id]
        for value, style, name in (
            (limit.hold_least, "--", "hold, every orientation"),
            (limit.hold_most, "-.", "hold, best orientation"),
        ):
            top.axvline(value, color="grey", linestyle=style, label=name)
        bottom.plot(
            grades, limit.robot_mass * 9.81 * np.sin(np.radians(grades)), color="k", linestyle=":", label="M g sin θ"
        )
        top.set_title(robot_name(env_id))
        top.set_ylabel("success, all directions (%)")
        bottom.set_ylabel("uphill lines: energy (J/m)")
        bottom.set_yscale("log")
        bottom.set_xlabel("grade (deg)")
        top.legend(fontsize=7)
        bottom.legend(fontsize=7)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
