"""Tasks: the reference the shell centre should follow, its reward kernel and its success test.

Every task reduces to a planar reference point ``p_ref(t)`` with velocity and acceleration,
tabulated at reset on the control grid (plus a preview horizon), so the environment only indexes
arrays during an episode:

=============  ================================================================================
``line``       the report's straight line (ch. 5.2.2): a quintic from rest to rest (eqs. 5.8-5.10)
               to a goal at random direction and length, in a random duration, then held for a
               settling time. ``reset(options={"goal": (x, y), "duration": T})`` fixes both.
``goal``       a fixed point: reach it and stop there (``options={"goal": (x, y)}``).
``velocity``   a moving point whose velocity is a commanded planar velocity that changes every few
               seconds (blended over one second); ``options={"commands": [(vx, vy), ...]}``.
=============  ================================================================================

Goals are relative to the centre's start; positions are metres in the world's horizontal plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TASKS = ("line", "goal", "velocity")


def quintic_profile(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-rest quintic ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` and its tau-derivatives.

    Eqs. 5.8-5.9 with zero boundary velocity and acceleration (eq. 5.12), normalised to
    ``s(0) = 0, s(1) = 1``; held at 1 for ``tau > 1``.
    """
    tau = np.clip(tau, 0.0, 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


@dataclass
class Reference:
    """A reference tabulated at ``k * dt``: position, velocity, acceleration, shape ``(n, 2)``."""

    dt: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def at(self, k: int):
        k = min(k, len(self.position) - 1)
        return self.position[k], self.velocity[k], self.acceleration[k]


def succeeded(elapsed, error, speed, success_time, success_radius, success_speed):
    """The success test, elementwise over arrays: from ``success_time`` (s) on, within
    ``success_radius`` (m) of the reference, slower than ``success_speed`` (m/s)."""
    return (elapsed >= success_time) & (error <= success_radius) & (speed <= success_speed)


def _vector(value, name: str) -> np.ndarray:
    vec = np.asarray(value, dtype=float)
    if vec.shape != (2,) or not np.all(np.isfinite(vec)):
        raise ValueError(f"{name} must be a finite (x, y) pair in metres, got {value!r}")
    return vec


def _random_direction(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0.0, 2.0 * np.pi)
    return np.array([np.cos(angle), np.sin(angle)])


def _goal(options: dict, rng: np.random.Generator, distance_range: tuple[float, float]) -> np.ndarray:
    """``options["goal"]`` if given, else a point at a random direction and distance."""
    if "goal" in options:
        return _vector(options["goal"], "goal")
    return rng.uniform(*distance_range) * _random_direction(rng)


class Task:
    """Base class: ``reset`` draws an episode's reference; the rest reads it."""

    name: str
    tracking_scale: float  # m, width of the tracking reward kernel
    # Success: within success_radius of the reference, slower than success_speed, from success_time on.
    success_radius: float  # m
    success_speed = math.inf  # m/s
    success_time = 0.0  # s; the line task sets its travel time at reset
    moving_reference = True  # False: a fixed point, whose acceleration and preview say nothing

    def __init__(self, dt: float, preview: tuple[float, ...]):
        self.dt = dt
        self.preview_steps = tuple(int(round(p / dt)) for p in preview) if self.moving_reference else ()
        self.duration = 0.0
        self.reference: Reference | None = None

    @property
    def horizon_steps(self) -> int:
        """Control steps in an episode of this task."""
        return int(round(self.duration / self.dt))

    def reset(self, rng: np.random.Generator, start: np.ndarray, options: dict | None) -> None:
        raise NotImplementedError

    def _tabulate(self, start: np.ndarray, fn) -> None:
        n = self.horizon_steps + max(self.preview_steps, default=0) + 1
        t = np.arange(n) * self.dt
        p, v, a = fn(t)
        self.reference = Reference(self.dt, start + p, v, a)

    def success(self, k: int, error: float, velocity: np.ndarray) -> bool:
        """The success test at control step ``k``, tracking error ``error`` (m), centre velocity ``velocity``."""
        speed = math.sqrt(velocity @ velocity)
        return bool(succeeded(k * self.dt, error, speed, self.success_time, self.success_radius, self.success_speed))


class LineTask(Task):
    """Straight quintic line from rest to rest, then hold (report ch. 5.2.2)."""

    name = "line"
    tracking_scale = 0.05
    success_radius = 0.01
    length_range = (0.5, 1.2)  # m
    duration_range = (8.0, 15.0)  # s
    settle_time = 3.0  # s held at the goal after the line ends

    def reset(self, rng, start, options):
        options = options or {}
        goal = _goal(options, rng, self.length_range)
        if np.linalg.norm(goal) == 0:
            raise ValueError("goal must differ from the start")
        travel = float(options.get("duration", rng.uniform(*self.duration_range)))
        if not np.isfinite(travel) or travel <= 0:
            raise ValueError(f"duration must be a positive number of seconds, got {travel!r}")
        self.goal, self.travel_time = goal, travel
        self.success_time = travel
        self.duration = travel + self.settle_time

        def fn(t):
            s, ds, dds = quintic_profile(t / travel)
            return s[:, None] * goal, ds[:, None] * goal / travel, dds[:, None] * goal / travel**2

        self._tabulate(start, fn)


class GoalTask(Task):
    """Reach a point and stop there: the reference is the goal itself from the first step."""

    name = "goal"
    moving_reference = False
    tracking_scale = 0.25
    success_radius = 0.02
    success_speed = 0.02  # m/s
    distance_range = (0.3, 1.0)
    episode_time = 15.0

    def reset(self, rng, start, options):
        options = options or {}
        goal = _goal(options, rng, self.distance_range)
        self.goal = goal
        self.duration = self.episode_time
        self._tabulate(start, lambda t: (np.broadcast_to(goal, (len(t), 2)), np.zeros((len(t), 2)), np.zeros((len(t), 2))))


class VelocityTask(Task):
    """Follow a planar velocity command that changes every few seconds."""

    name = "velocity"
    tracking_scale = 0.05
    success_radius = 0.05
    speed_range = (0.0, 0.2)  # m/s
    segment_time = 4.0  # s per command
    blend_time = 1.0  # s to blend from one command to the next
    episode_time = 20.0

    def reset(self, rng, start, options):
        options = options or {}
        n_segments = int(np.ceil(self.episode_time / self.segment_time)) + 1
        if "commands" in options:
            commands = np.asarray(options["commands"], dtype=float)
            if commands.ndim != 2 or commands.shape[1] != 2 or not np.all(np.isfinite(commands)):
                raise ValueError(f"commands must be a finite (n, 2) array of velocities in m/s, got {commands!r}")
        else:
            commands = np.stack(
                [rng.uniform(*self.speed_range) * _random_direction(rng) for _ in range(n_segments)]
            )
        self.commands = commands
        self.duration = self.episode_time

        def fn(t):
            # Command j holds from j*T; blend from the previous one (zero before the first).
            segment = np.minimum((t // self.segment_time).astype(int), len(commands) - 1)
            previous = np.where(segment[:, None] > 0, commands[np.maximum(segment - 1, 0)], 0.0)
            s, ds, _ = quintic_profile((t - segment * self.segment_time) / self.blend_time)
            velocity = previous + s[:, None] * (commands[segment] - previous)
            acceleration = ds[:, None] * (commands[segment] - previous) / self.blend_time
            position = np.concatenate([[np.zeros(2)], np.cumsum(0.5 * (velocity[1:] + velocity[:-1]), axis=0) * self.dt])
            return position, velocity, acceleration

        self._tabulate(start, fn)


TASK_CLASSES = {cls.name: cls for cls in (LineTask, GoalTask, VelocityTask)}


def make_task(name: str, dt: float, preview: tuple[float, ...] = (0.5, 1.0)) -> Task:
    if name not in TASK_CLASSES:
        raise ValueError(f"unknown task {name!r}; expected one of {TASKS}")
    return TASK_CLASSES[name](dt, preview)
