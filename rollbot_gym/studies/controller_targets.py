"""The default controller against its targets, on validation lines (:data:`rollbot_gym.seeds.VALIDATION_SEEDS`).

Controller and schedule changes are tuned and checked here, never on the benchmark's lines. On the
recommended robot (:data:`rollbot_gym.RECOMMENDED_ID`, the env's own step) its default controller
(``controller``: the ``adaptive`` tuning, the ``support`` schedule, the target feed-forward) must meet

- on randomised robots (``randomize=True``, :data:`RANDOMISED_TARGETS`): success on every line, the
  largest error within 0.6 % of the path, at most 0.15 x the energy per metre of the nominal robot's
  controller on the same randomised lines, and no line above 3 x the median line's energy per metre
  (a mean hides one line that spends five times the others);
- with the robot's nominal parameters (:data:`FLAT_TARGETS`): at most 1.1 x the energy per metre of
  the best of the analytic schedules on the same lines, and the largest error within 0.12 % of the path.

:func:`measure` scores the rows with :func:`rollbot_gym.studies.benchmark.benchmark` and :func:`judge`
turns them into one :class:`Check` per target; :mod:`rollbot_gym.studies.controller_targets_pages`
writes them for ``docs/results/controller.md``.

    >>> from rollbot_gym.studies.controller_targets import judge, measure
    >>> checks = judge(*measure(seeds=[500, 501]))  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

import rollbot_gym
from rollbot_gym.seeds import VALIDATION_SEEDS
from rollbot_gym.studies.benchmark import Results, Row, benchmark
from rollbot_gym.studies.benchmark_targets import nominal_controller

SEEDS = tuple(VALIDATION_SEEDS[:20])
# Fractions and ratios: success, the largest error over the path, energy over the nominal robot's
# controller on the same lines, the worst line's energy over the median line's.
RANDOMISED_TARGETS = {"success": 1.0, "max_error": 0.006, "vs_nominal": 0.15, "worst_vs_median": 3.0}
# Energy over the best analytic schedule's on the same lines, the largest error over the path.
FLAT_TARGETS = {"vs_best": 1.1, "max_error": 0.0012}


@dataclass(frozen=True)
class Check:
    """One target: on which robot, what it asks, what was measured, against what, and whether it holds."""

    robot: str  # "randomised" or "nominal parameters"
    target: str
    measured: str  # the one figure judged
    against: str  # where it was measured, or the ratio's two sides
    met: bool


def measure(
    seeds: Sequence[int] = SEEDS,
    env_id: str = rollbot_gym.RECOMMENDED_ID,
    env_kwargs: dict[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[Results, Results]:
    """The benchmark's rows of the line task on ``seeds``: randomised, the default controller on
    ``env_id`` and the nominal robot's controller; with nominal parameters, the default controller
    and the analytic schedules on ``env_id``."""
    kwargs = {k: v for k, v in (env_kwargs or {}).items() if k != "randomize"}

    def score(env: str, schedules: bool, **extra: Any) -> Results:
        return benchmark(
            ["controller"],
            env_ids=[env],
            tasks=["line"],
            seeds=seeds,
            env_kwargs={**kwargs, **extra},
            schedules=schedules,
            progress=progress,
        )

    # The nominal robot's one schedule is its controller's (bases at home), which then stands for it.
    nominal = score(rollbot_gym.ROBOT_IDS["nominal"], True, randomize=True)
    return Results([*score(env_id, False, randomize=True), *nominal]), score(env_id, True)


def _worst(row: Row, metric: str) -> tuple[float, int]:
    values = np.array([m[metric] for m in row.metrics])
    return float(values.max()), row.seeds[int(values.argmax())]


def _controller(rows: Sequence[Row], env_id: str) -> Row:
    found = next((r for r in rows if r.env_id == env_id and str(r.spec) == "controller"), None)
    if found is None:
        raise ValueError(f"no row of the default controller on {env_id}")
    return found


def judge(randomised: Sequence[Row], flat: Sequence[Row], env_id: str = rollbot_gym.RECOMMENDED_ID) -> list[Check]:
    """One :class:`Check` per target of :data:`RANDOMISED_TARGETS` and :data:`FLAT_TARGETS` (module
    docstring), from the rows of :func:`measure`."""
    return _randomised_checks(randomised, env_id) + _flat_checks(flat, env_id)


def _randomised_checks(rows: Sequence[Row], env_id: str) -> list[Check]:
    mine, target, robot = _controller(rows, env_id), RANDOMISED_TARGETS, "randomised"
    nominal = nominal_controller(rows, mine)
    if nominal is None:
        raise ValueError("no row of the nominal robot's controller on the same randomised lines")
    lines, energy = len(mine.seeds), mine.mean("energy_per_m")
    ratio = energy / nominal.mean("energy_per_m")
    error, error_line = _worst(mine, "tracking_max_path")
    costliest, costly_line = _worst(mine, "energy_per_m")
    median = float(np.median([m["energy_per_m"] for m in mine.metrics]))
    return [
        Check(
            robot,
            "success: every line",
            f"{mine.mean('success'):.0%}",
            f"{lines} lines",
            mine.mean("success") >= target["success"],
        ),
        Check(
            robot,
            f"largest error <= {target['max_error']:.1%} of the path",
            f"{error:.3%}",
            f"line {error_line}",
            error <= target["max_error"],
        ),
        Check(
            robot,
            f"energy/m <= {target['vs_nominal']:g} x the nominal robot's controller's",
            f"{ratio:.3f} x",
            f"{energy:.2f} J/m ÷ {nominal.mean('energy_per_m'):.2f} J/m, the nominal robot's controller on the "
            f"same {lines} randomised lines",
            ratio <= target["vs_nominal"],
        ),
        Check(
            robot,
            f"no line above {target['worst_vs_median']:g} x the median line's energy/m",
            f"{costliest / median:.2f} x",
            f"line {costly_line}: {costliest:.2f} J/m ÷ {median:.2f} J/m, the median line",
            costliest <= target["worst_vs_median"] * median,
        ),
    ]


def _flat_checks(rows: Sequence[Row], env_id: str) -> list[Check]:
    mine, target, robot = _controller(rows, env_id), FLAT_TARGETS, "nominal parameters"
    schedule = mine.best_schedule
    best = next((r for r in rows if schedule is not None and r.schedule == schedule), None)
    if schedule is None or best is None or not math.isfinite(mine.energy_vs_best):
        raise ValueError("no analytic schedule succeeded on the lines with nominal parameters")
    error, error_line = _worst(mine, "tracking_max_path")
    return [
        Check(
            robot,
            f"energy/m <= {target['vs_best']:g} x the best analytic schedule's",
            f"{mine.energy_vs_best:.3f} x",
            f"{mine.mean('energy_per_m'):.2f} J/m ÷ {best.mean('energy_per_m'):.2f} J/m, "
            f"{schedule.schedule_name} on the same {len(mine.seeds)} lines",
            mine.energy_vs_best <= target["vs_best"],
        ),
        Check(
            robot,
            f"largest error <= {target['max_error']:.2%} of the path",
            f"{error:.3%}",
            f"line {error_line}",
            error <= target["max_error"],
        ),
    ]
