"""Whom a benchmark row is judged against: an agent's reference controller and its targets
(:func:`reference_row`, :func:`targets_met`), and the nominal robot's controller that the headline
divides by (:func:`nominal_controller`). Functions of the rows of :func:`rollbot_gym.studies.benchmark.benchmark`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

import gymnasium as gym

from rollbot_gym import ROBOT_IDS
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.control.schedules import default_spring_bases
from rollbot_gym.studies.benchmark import (
    HOME_SCHEDULE,
    LINE_TARGETS,
    OTHER_SUCCESS_TARGET,
    Row,
    env_key,
    physics_kwargs,
    schedules_for,
)

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

# Agents on springs stiff enough to carry the spokes' loads have the energy-learning issue's targets
# instead: per base drive, the robot whose controller is the reference (None: the agent's own env)
# and the ratio of its energy per metre to reach; the same success and RMS.
SPRING_TARGETS = {"self_locking": ("nominal", 0.25), "direct": (None, 0.7)}


def carrying_drive(env: gym.Env) -> str | None:
    """The spring-base drive of a VSS robot whose springs can carry its loads (a key of
    :data:`SPRING_TARGETS`), or None for the other robots."""
    return cast("RollbotEnv", env.unwrapped).base_drive if default_spring_bases(env) != "home" else None


def targets_met(
    task: str,
    agent: dict[str, dict[str, float]],
    controller: dict[str, dict[str, float]],
    energy_ratio: float = LINE_TARGETS["energy_ratio"],
) -> str:
    """Which of the targets (:data:`LINE_TARGETS`, :data:`OTHER_SUCCESS_TARGET`) an agent's summary
    meets; ``energy_ratio`` of the reference controller's energy per metre (:data:`SPRING_TARGETS`)."""
    success = agent["success"]["mean"]
    if task != "line":
        return f"{'met' if success >= OTHER_SUCCESS_TARGET else 'missed'} (success >= {OTHER_SUCCESS_TARGET:.0%})"
    met = [
        success >= LINE_TARGETS["success"],
        agent["tracking_rms"]["mean"] <= LINE_TARGETS["tracking_rms"],
        agent["energy_per_m"]["mean"] <= energy_ratio * controller["energy_per_m"]["mean"],
    ]
    if all(met):
        return "all met"
    if not any(met):
        return "all missed"
    names = ("success", "RMS", "energy")
    return "missed: " + ", ".join(name for name, ok in zip(names, met, strict=True) if not ok)


def reference_row(
    results: Sequence[Row], row: Row, controller: str | PolicySpec = HOME_SCHEDULE
) -> tuple[Row | None, float, str]:
    """The controller row an agent's ``row`` is judged against, its energy target ratio and whose it is:
    the schedule ``controller`` (default: bases at home, the controller of the learning targets) on
    the same env, or for load-carrying springs on :data:`SPRING_TARGETS`' robot with the same kwargs
    (a reward version does not change what the controller spends, so the ID's version is not matched)."""
    with gym.make(row.env_id, **row.env_kwargs) as env:
        drive = carrying_drive(env)
        controller = schedules_for(env, [PolicySpec.parse(controller)])[0]  # the ground's tuning
    default: tuple[str | None, float] = (None, LINE_TARGETS["energy_ratio"])
    robot, ratio = SPRING_TARGETS.get(drive, default) if drive is not None else default
    for other in results:
        if other.schedule != controller or other.task != row.task or other.randomised_pass != row.randomised_pass:
            continue
        if robot is None and env_key(other.env_id, other.env_kwargs) == env_key(row.env_id, row.env_kwargs):
            return other, ratio, "its controller, bases at home"
        if (
            robot is not None
            and other.robot == robot
            and physics_kwargs(other.env_id, other.env_kwargs) == physics_kwargs(row.env_id, row.env_kwargs)
        ):
            return other, ratio, f"{robot} robot's controller"
    return None, ratio, ""


def nominal_controller(rows: Sequence[Row], like: Row) -> Row | None:
    """The nominal robot's controller (its bases at home, its one schedule) on ``like``'s task and
    seeds, with the same arguments beyond the two IDs' own: the headline's denominator."""
    extra = physics_kwargs(like.env_id, like.env_kwargs)
    found = [
        r
        for r in rows
        if r.robot == "nominal"
        and r.schedule == HOME_SCHEDULE
        and r.task == like.task
        and r.seeds == like.seeds
        and not r.randomised_pass
        and physics_kwargs(r.env_id, r.env_kwargs) == extra
    ]
    return min(found, key=lambda r: r.env_id != ROBOT_IDS["nominal"], default=None)  # the latest ID first
