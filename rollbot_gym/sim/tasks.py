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
:meth:`Task.check_options` validates the options before anything is drawn: a key the task does not
read is refused (naming the task that reads it), and so are values out of these bounds:

=====================  ===========================================================================
``goal``               a finite ``(x, y)`` within :data:`MAX_DISTANCE` of the start (on ``line``,
                       not the start itself)
``duration``           from one control step to :data:`MAX_DURATION`
``commands``           1 to :attr:`VelocityTask.n_segments` rows of finite ``(vx, vy)``, each at
                       most :data:`MAX_SPEED`; the last one holds if they run out
=====================  ===========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rollbot_gym.sim.checks import keys, number, planar

TASKS = ("line", "goal", "velocity")
MAX_DISTANCE = 100.0  # m, the farthest goal an option may set
MAX_DURATION = 60.0  # s, the longest travel time an option may set (the random draw is 8-15 s)
MAX_SPEED = 1.0  # m/s, the fastest velocity command an option may set (the random draw is 0-0.2 m/s)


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
    ``success_radius`` (m) of the reference, no faster than ``success_speed`` (m/s)."""
    return (elapsed >= success_time) & (error <= success_radius) & (speed <= success_speed)


def _random_direction(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0.0, 2.0 * np.pi)
    return np.array([np.cos(angle), np.sin(angle)])


def _goal(options: dict, rng: np.random.Generator, distance_range: tuple[float, float]) -> np.ndarray:
    """``options["goal"]`` (checked) if given, else a point at a random direction and distance."""
    if "goal" in options:
        return options["goal"]
    return rng.uniform(*distance_range) * _random_direction(rng)


class Task:
    """Base class: ``reset`` draws an episode's reference; the rest reads it."""

    name: str
    tracking_scale: float  # m, width of the tracking reward kernel
    # Success: within success_radius of the reference, no faster than success_speed, from success_time on.
    success_radius: float  # m
    success_speed = math.inf  # m/s
    success_time = 0.0  # s; the line task sets its travel time at reset
    moving_reference = True  # False: a fixed point, whose acceleration and preview say nothing
    options: tuple[str, ...] = ()  # the reset options the task reads

    def __init__(self, dt: float, preview: tuple[float, ...]):
        self.dt = dt
        self.preview_steps = tuple(int(round(p / dt)) for p in preview) if self.moving_reference else ()
        self.duration = 0.0
        self.reference: Reference | None = None

    @property
    def horizon_steps(self) -> int:
        """Control steps in an episode of this task."""
        return int(round(self.duration / self.dt))

    def check_options(self, options: dict | None) -> dict:
        """``options`` validated and in canonical types (see the module docstring); raises
        ``TypeError`` or ``ValueError`` naming the option, and changes nothing."""
        owners = {key: f"the {cls.name!r} task" for cls in TASK_CLASSES.values() for key in cls.options}
        checked = keys(f"reset option of the {self.name!r} task", options, self.options, owners)
        if "goal" in checked:
            checked["goal"] = planar("goal", checked["goal"], MAX_DISTANCE)
        return self._checked(checked)

    def _checked(self, options: dict) -> dict:
        """The task's own checks of its options (the goal is checked already)."""
        return options

    def reset(self, rng: np.random.Generator, start: np.ndarray, options: dict | None) -> None:
        """Draw an episode's reference from ``rng``, the centre starting at ``start``; ``options``
        as :meth:`check_options` accepts (checked here again, before anything is drawn)."""
        self._reset(rng, start, self.check_options(options))

    def _reset(self, rng: np.random.Generator, start: np.ndarray, options: dict) -> None:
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
    options = ("goal", "duration")

    def _checked(self, options):
        if "goal" in options and not options["goal"].any():
            raise ValueError("goal must differ from the start")
        if "duration" in options:
            duration = number("duration", options["duration"])
            if not self.dt <= duration <= MAX_DURATION:
                raise ValueError(
                    f"duration must be a positive number of seconds from one control step "
                    f"({self.dt:g} s) to {MAX_DURATION:g} s, got {options['duration']!r}"
                )
            options["duration"] = duration
        return options

    def _reset(self, rng, start, options):
        goal = _goal(options, rng, self.length_range)
        travel = options["duration"] if "duration" in options else float(rng.uniform(*self.duration_range))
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
    options = ("goal",)

    def _reset(self, rng, start, options):
        goal = _goal(options, rng, self.distance_range)
        self.goal = goal
        self.duration = self.episode_time
        self._tabulate(
            start, lambda t: (np.broadcast_to(goal, (len(t), 2)), np.zeros((len(t), 2)), np.zeros((len(t), 2)))
        )


class VelocityTask(Task):
    """Follow a planar velocity command that changes every few seconds."""

    name = "velocity"
    tracking_scale = 0.05
    success_radius = 0.05
    speed_range = (0.0, 0.2)  # m/s
    segment_time = 4.0  # s per command
    blend_time = 1.0  # s to blend from one command to the next
    episode_time = 20.0
    options = ("commands",)

    @property
    def n_segments(self) -> int:
        """Commands an episode uses, the preview's included (later ones would never be read)."""
        return int(np.ceil(self.episode_time / self.segment_time)) + 1

    def _checked(self, options):
        if "commands" in options:
            value = options["commands"]
            try:
                commands = np.array(value, dtype=float)
            except (TypeError, ValueError):
                commands = np.empty(0)
            if (
                commands.ndim != 2
                or commands.shape[1] != 2
                or not 1 <= len(commands) <= self.n_segments
                or not np.all(np.isfinite(commands))
                or np.hypot(*commands.T).max() > MAX_SPEED
            ):
                raise ValueError(
                    f"commands must be a finite (n, 2) array of velocities in m/s, 1 <= n <= "
                    f"{self.n_segments}, each at most {MAX_SPEED:g} m/s, got {value!r}"
                )
            options["commands"] = commands
        return options

    def _reset(self, rng, start, options):
        if "commands" in options:
            commands = options["commands"]
        else:
            commands = np.stack(
                [rng.uniform(*self.speed_range) * _random_direction(rng) for _ in range(self.n_segments)]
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
            position = np.concatenate(
                [[np.zeros(2)], np.cumsum(0.5 * (velocity[1:] + velocity[:-1]), axis=0) * self.dt]
            )
            return position, velocity, acceleration

        self._tabulate(start, fn)


TASK_CLASSES = {cls.name: cls for cls in (LineTask, GoalTask, VelocityTask)}


def make_task(name: str, dt: float, preview: tuple[float, ...] = (0.5, 1.0)) -> Task:
    if name not in TASK_CLASSES:
        raise ValueError(f"unknown task {name!r}; expected one of {TASKS}")
    return TASK_CLASSES[name](dt, preview)
