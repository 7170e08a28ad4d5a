"""Task markers in renders: the reference, the goal, the commanded direction and the shell's trail.

Markers are visual geoms added to a render scene for one frame (``mjv_initGeom``), never bodies of
the model, so drawing them changes no state. A :class:`SceneMarkers` per view keeps the trail; each
call gives the markers of an env's present state as dicts of ``type, size, pos, mat, rgba``: the
arguments of Gymnasium's ``add_marker`` and of :func:`add_to_scene` (MuJoCo's viewer's ``user_scn``).

============  ==================================================================================
``line``      the reference path, capsules on the floor, and the current reference point
``goal``      the goal: a disc on the floor and a pole as high as the shell centre (where it must be)
``velocity``  the commanded velocity, an arrow from the current reference point, and the point
every task    the trail of the shell centre on the floor over the last :data:`TRAIL_DURATION`, fading
============  ==================================================================================

The task's markers are :data:`MARKER_RGBA` (magenta, a colour the model has nowhere), the trail
:data:`TRAIL_RGB`. What lies on the floor is drawn under the points it stands for (the reference's,
the shell centre's ``(x, y)``), so a centre on its reference draws its trail along the path; on
terrain the floor is the ground's surface (:class:`~rollbot_gym.sim.terrain.Ground`), slope and relief.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv
    from rollbot_gym.sim.terrain import Ground

Marker = dict[str, Any]
"""A geom for one frame: ``type`` (``mjtGeom``), ``size`` (as ``mjv_initGeom`` reads it: a model's
``geom_size``), ``pos``, ``mat`` (9, row-major), ``rgba``."""

MARKER_RGBA = np.array([1.0, 0.0, 0.8, 1.0], dtype=np.float32)
TRAIL_RGB = np.array([1.0, 0.9, 0.0], dtype=np.float32)
FLOOR_HEIGHT = 0.002  # m above the floor plane z = 0: clear of it, so the two do not flicker
LINE_RADIUS = 0.005  # m: path capsules
TRAIL_RADIUS = 0.007  # m: wider than the path, so a centre on track paints the path it has covered
POINT_RADIUS = 0.015  # m: the current reference point
GOAL_RADIUS = 0.05  # m: the disc on the floor at the goal
MAX_PATH_SEGMENTS = 50  # the path is drawn through at most this many + 1 of its tabulated points
TRAIL_DURATION = 5.0  # s of trail shown
TRAIL_SPACING = 0.1  # s between the trail's points, so its geom count does not grow with the frame rate
ARROW_SCALE = 4.0  # s: the arrow's length (its connector's span) per m/s of commanded speed

_IDENTITY = np.eye(3).ravel()


def _floor(xy: np.ndarray, height: float = FLOOR_HEIGHT, ground: Ground | None = None) -> np.ndarray:
    """The point ``height`` (m) above the floor under the planar ``xy``: the plane ``z = 0``, or on
    terrain the ground's surface."""
    base = 0.0 if ground is None else float(ground.height(np.asarray(xy[:2], dtype=float)))
    return np.array([xy[0], xy[1], base + height], dtype=float)


def sphere(centre: np.ndarray, radius: float, rgba: np.ndarray) -> Marker:
    """A sphere marker at a 3-D point (m)."""
    return {
        "type": mujoco.mjtGeom.mjGEOM_SPHERE,
        "size": np.full(3, radius),
        "pos": np.asarray(centre, float),
        "mat": _IDENTITY,
        "rgba": np.asarray(rgba, np.float32),
    }


def connector(kind: mujoco.mjtGeom, radius: float, start: np.ndarray, end: np.ndarray, rgba: np.ndarray) -> Marker:
    """A capsule, cylinder or arrow marker from ``start`` to ``end`` (3-D, m), placed by ``mjv_connector``."""
    geom = mujoco.MjvGeom()
    rgba = np.asarray(rgba, np.float32)
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), _IDENTITY, rgba)
    mujoco.mjv_connector(geom, kind, radius, np.asarray(start, float), np.asarray(end, float))
    size = geom.size.copy()
    if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        size = np.array([size[0], size[2], 0.0])  # mjv_initGeom reads (radius, half-length), as a model's geom_size
    return {"type": kind, "size": size, "pos": geom.pos.copy(), "mat": geom.mat.ravel().copy(), "rgba": rgba}


def polyline(points: np.ndarray, radius: float, rgba: np.ndarray) -> list[Marker]:
    """Capsules joining consecutive 3-D ``points`` ``(n, 3)``; ``rgba`` one colour or one per segment
    ``(n - 1, 4)``. Segments of zero length (a reference at rest) are left out."""
    colours = np.broadcast_to(np.asarray(rgba, np.float32), (max(len(points) - 1, 0), 4))
    return [
        connector(mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a, b, colour)
        for a, b, colour in zip(points[:-1], points[1:], colours, strict=True)
        if np.linalg.norm(b - a) > 1e-9
    ]


def path_markers(positions: np.ndarray, ground: Ground | None = None) -> list[Marker]:
    """A planar path ``(n, 2)`` on the floor (on ``ground``, where given), through at most
    :data:`MAX_PATH_SEGMENTS` + 1 of its points, and only those where it turns: a straight line is one
    capsule (each costs render time). Over a relief every point stays, so the path follows the ground."""
    index = np.unique(np.linspace(0, len(positions) - 1, MAX_PATH_SEGMENTS + 1).round().astype(int))
    points = positions[index]
    points = points[np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]]  # no repeats (at rest)
    if len(points) > 2 and (ground is None or ground.roughness == 0.0):  # ends and every turn
        step = np.diff(points, axis=0)
        step /= np.linalg.norm(step, axis=1, keepdims=True)
        a, b = step[:-1], step[1:]
        straight = (np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) < 1e-6) & ((a * b).sum(axis=1) > 0)
        points = points[np.r_[True, ~straight, True]]
    return polyline(np.array([_floor(p, ground=ground) for p in points]), LINE_RADIUS, MARKER_RGBA)


def goal_markers(goal: np.ndarray, height: float, ground: Ground | None = None) -> list[Marker]:
    """A disc on the floor at the planar ``goal`` and a pole from it up to ``height`` (m)."""
    low, top = _floor(goal, 0.0, ground), _floor(goal, ground=ground)
    disc = connector(mujoco.mjtGeom.mjGEOM_CYLINDER, GOAL_RADIUS, low, top, MARKER_RGBA)
    pole = connector(mujoco.mjtGeom.mjGEOM_CYLINDER, LINE_RADIUS, top, _floor(goal, height, ground), MARKER_RGBA)
    return [disc, pole]


def velocity_markers(point: np.ndarray, velocity: np.ndarray, ground: Ground | None = None) -> list[Marker]:
    """The commanded planar velocity (m/s) as an arrow on the floor from ``point``, its length
    growing with the speed (:data:`ARROW_SCALE`); none at rest."""
    step = ARROW_SCALE * np.asarray(velocity, float)
    if np.linalg.norm(step) < 1e-3:
        return []
    start, end = _floor(point, ground=ground), _floor(point + step, ground=ground)
    return [connector(mujoco.mjtGeom.mjGEOM_ARROW, 2 * LINE_RADIUS, start, end, MARKER_RGBA)]


class Trail:
    """The shell centre's recent planar positions, one every :data:`TRAIL_SPACING` of sim time,
    for the last :data:`TRAIL_DURATION`; it records what it is shown, so it is as fine as the renders."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.points: list[np.ndarray] = []

    def update(self, time: float, centre: np.ndarray) -> None:
        """Record the centre at sim time ``time`` (s) if the last point is :data:`TRAIL_SPACING` old."""
        if not self.times or time - self.times[-1] >= TRAIL_SPACING:
            self.times.append(time)
            self.points.append(np.array(centre[:2], dtype=float))
        while time - self.times[0] > TRAIL_DURATION:
            del self.times[0], self.points[0]

    def markers(self, time: float, centre: np.ndarray, ground: Ground | None = None) -> list[Marker]:
        """Capsules from the oldest point to ``centre``, each fading with its age at ``time`` (slowly
        at first: the opacity is ``1 - (age / TRAIL_DURATION)^2``), on ``ground`` where given."""
        points = np.array([_floor(p, ground=ground) for p in [*self.points, centre[:2]]])
        ages = time - np.array(self.times)  # age of each segment's older end
        rgba = np.column_stack([np.broadcast_to(TRAIL_RGB, (len(ages), 3)), 1.0 - (ages / TRAIL_DURATION) ** 2])
        return polyline(points, TRAIL_RADIUS, rgba)


class SceneMarkers:
    """The markers of one view of an env: call it with the (unwrapped) env before each frame.

    It keeps the trail, which starts again when the task draws a new reference (every reset).
    """

    def __init__(self) -> None:
        self.trail = Trail()
        self._reference: object | None = None

    def __call__(self, env: RollbotEnv) -> list[Marker]:
        task = env.task
        if task.reference is None:  # before the first reset
            return []
        if task.reference is not self._reference:
            self.trail, self._reference = Trail(), task.reference
        centre, time, ground = env.data.qpos[0:2], float(env.data.time), env.ground
        self.trail.update(time, centre)
        reference = env.reference()
        point = reference["position"]
        trail = self.trail.markers(time, centre, ground)
        if task.name == "goal":
            return goal_markers(point, env.params.shell_radius, ground) + trail
        if task.name == "line":
            markers = path_markers(task.reference.position, ground)
        else:  # velocity, or any other moving reference: where it heads
            markers = velocity_markers(point, reference["velocity"], ground)
        return [*markers, sphere(_floor(point, ground=ground), POINT_RADIUS, MARKER_RGBA), *trail]


def add_to_scene(scene: mujoco.MjvScene, markers: list[Marker]) -> int:
    """Append ``markers`` to ``scene``'s geoms, as many as it has room for; returns how many it took."""
    room = min(len(markers), scene.maxgeom - scene.ngeom)
    for marker in markers[:room]:
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], **marker)
        scene.ngeom += 1
    return room
