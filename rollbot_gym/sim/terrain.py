"""The ground under the robot: a grade and a relief, drawn per episode, and the floor's contact with it.

The ground is the surface ``z = h(x, y)`` over the world's horizontal plane::

    h(x, y) = tan(theta) (u . (x, y)) + z0 + f(r) sum_k a_k sin(k_k . (x, y) + phi_k)

- **grade** ``theta`` (``grade_deg``, degrees) rising along the horizontal unit vector ``u`` at azimuth
  ``uphill_deg`` from the world's x axis; ``z0`` puts the start's contact under the shell centre's
  start ``(0, 0, R)``;
- **relief**: :data:`OCTAVES` octaves of :data:`DIRECTIONS` sinusoids each, wavelengths
  ``roughness_wavelength / 2^j``, amplitudes falling by :data:`OCTAVE_GAIN` per octave, directions
  and phases drawn per episode: a smooth fractal relief of RMS height ``roughness`` (m), faded in by
  ``f(r)``, a smoothstep from :data:`PAD_RADII`, so that every episode starts on the mean plane.

Each of ``grade_deg`` and ``roughness`` is a number or a ``(low, high)`` range drawn uniformly per
episode; ``uphill_deg=None`` draws the uphill direction uniformly. :class:`TerrainConfig` checks them,
:meth:`TerrainConfig.draw` draws an episode's :class:`Ground` from the episode's generator, after the task
(so a flat configuration draws nothing and leaves every flat ID's episodes as they were).

Contact. The shell is a sphere and the relief is smoother than it (:meth:`TerrainConfig.check_radius`:
its curvature stays below ``1 / R``), so the shell touches the ground at one point, where the ground's
normal passes through the shell centre. The model's floor plane is set tangent to the ground at that
point (:func:`contact_planes`, :data:`CONTACT_ITERATIONS` fixed-point steps) at every control step, for
where the shell will touch it half a step on (:meth:`~rollbot_gym.sim.core.RobotCore.ground_contact`),
and MuJoCo resolves the contact with that plane. On a grade alone the plane never moves: the ground is
an exact inclined plane. Over a relief the plane stands off the ground by ``kappa s^2 / 8`` at most within
a step (``s`` the step's roll, ``kappa`` the relief's curvature): micrometres, a small share of the
contact's penetration at rest (the contact model: ``docs/theory/validation.md``).
``tests/sim/test_terrain.py`` checks a roll over a relief against the plane posed at every physics
step and against MuJoCo's own height-field contact on the same ground. Renders show the relief as a
height field sampled from the same function (:func:`heights`), and the plane where there is no relief.

Everything that reads the ground takes per-robot arrays, so the single env (a batch of one) and the
vector env (one ground per robot) share it: ``slopes`` ``(n, 3)`` the grade vector ``tan(theta) u``
and ``z0``; ``modes`` ``(n, K, 4)``: each mode's wave vector, amplitude and phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from rollbot_gym.model.analytic import rotation_into
from rollbot_gym.sim.checks import flag, number

OCTAVES = 3
DIRECTIONS = 6  # sinusoids per octave, at evenly spaced directions turned by a random angle
OCTAVE_GAIN = 0.35  # amplitude of an octave over the one before it
N_MODES = OCTAVES * DIRECTIONS
PAD_RADII = (0.1, 0.4)  # m from the start: the relief is 0 inside the first, whole beyond the second
MAX_GRADE_DEG = 15.0  # above the friction's hold (tan 15 deg = 0.27 < mu = 0.3) every robot slides
MAX_ROUGHNESS = 0.05  # m RMS
WAVELENGTH_RANGE = (0.3, 20.0)  # m, the relief's longest wavelength
TERRAIN_ARGUMENTS = ("grade_deg", "uphill_deg", "roughness", "roughness_wavelength", "observe_terrain")
RING_POINTS = 8  # the privileged observation's ground samples around the contact point
RING_RADIUS = 0.25  # m
CONTACT_ITERATIONS = 4


def _range(name: str, value: Any, high: float) -> tuple[float, float]:
    """A number or a ``(low, high)`` pair as a checked ``(low, high)`` within ``[0, high]``."""
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise ValueError(f"{name} must be a number or a (low, high) pair, got {value!r}")
        low, top = (number(name, v, 0.0, high) for v in value)
        if low > top:
            raise ValueError(f"{name} must be a (low, high) pair with low <= high, got {value!r}")
        return low, top
    fixed = number(name, value, 0.0, high)
    return fixed, fixed


@dataclass(frozen=True)
class TerrainConfig:
    """The terrain arguments of an env, checked (module docstring); :attr:`flat` when there is none."""

    grade_deg: tuple[float, float] = (0.0, 0.0)
    uphill_deg: float | None = None  # None: drawn uniformly per episode
    roughness: tuple[float, float] = (0.0, 0.0)  # m, RMS height of the relief
    roughness_wavelength: float = 1.0  # m, its longest wavelength
    observe_terrain: bool = False  # the privileged terrain block in the observation

    @classmethod
    def from_arguments(
        cls, grade_deg: Any, uphill_deg: Any, roughness: Any, roughness_wavelength: Any, observe_terrain: Any
    ) -> TerrainConfig:
        """The checked configuration; ``TypeError``/``ValueError`` naming the first bad argument."""
        return cls(
            grade_deg=_range("grade_deg", grade_deg, MAX_GRADE_DEG),
            uphill_deg=None if uphill_deg is None else number("uphill_deg", uphill_deg, -360.0, 360.0),
            roughness=_range("roughness", roughness, MAX_ROUGHNESS),
            roughness_wavelength=number("roughness_wavelength", roughness_wavelength, *WAVELENGTH_RANGE),
            observe_terrain=flag("observe_terrain", observe_terrain),
        )

    @property
    def flat(self) -> bool:
        """No grade, no relief and no terrain observation: the flat ground of the flat IDs."""
        return self.grade_deg == (0.0, 0.0) and self.roughness == (0.0, 0.0) and not self.observe_terrain

    def check_radius(self, shell_radius: float, roughness: float | None = None) -> None:
        """Refuse a relief (the largest of the configuration's, or ``roughness``) whose curvature can
        reach the shell's, ``1 / R``: the shell would then bridge a dip and touch the ground at two
        points, which one tangent plane cannot represent."""
        roughness = self.roughness[1] if roughness is None else roughness
        bound = curvature_bound(roughness, self.roughness_wavelength)
        if bound * shell_radius >= 1.0:
            most = roughness / (bound * shell_radius)
            raise ValueError(
                f"roughness={roughness:g} m at roughness_wavelength={self.roughness_wavelength:g} m "
                f"curves the ground up to {bound:.3g} 1/m, beyond the shell's 1/R = {1.0 / shell_radius:.3g} "
                f"1/m (the shell would touch it at two points); at this wavelength roughness must be "
                f"< {most:.3g} m, or use a longer wavelength"
            )

    def draw(self, rng: np.random.Generator, shell_radius: float, options: dict | None = None) -> Ground:
        """An episode's ground from ``rng`` (``options``: the reset options ``grade_deg``,
        ``uphill_deg``, ``roughness`` fix the draw, already checked by :func:`check_options`)."""
        options = options or {}
        grade = options.get("grade_deg", _drawn(rng, self.grade_deg))
        if "uphill_deg" in options:
            uphill = options["uphill_deg"]
        elif self.uphill_deg is not None:
            uphill = self.uphill_deg
        else:
            uphill = float(np.degrees(rng.uniform(0.0, 2.0 * np.pi))) if grade > 0.0 else 0.0
        roughness = options.get("roughness", _drawn(rng, self.roughness))
        modes = relief_modes(rng, roughness, self.roughness_wavelength) if roughness > 0.0 else np.zeros((0, 4))
        return Ground.of(grade, uphill, roughness, modes, shell_radius)


def _drawn(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    """A value of ``bounds``: the fixed one, or uniform in the range (drawing only for a range)."""
    return bounds[0] if bounds[0] == bounds[1] else float(rng.uniform(*bounds))


TERRAIN_OPTIONS = ("grade_deg", "uphill_deg", "roughness")


def check_options(options: dict, config: TerrainConfig, shell_radius: float) -> dict:
    """The terrain reset options of ``options`` (``grade_deg``, ``uphill_deg``, ``roughness``), checked:
    numbers within the arguments' bounds, a relief within the shell's curvature; ``ValueError`` for
    any of them on flat ground (``config.flat``: the env has no terrain)."""
    given = [key for key in TERRAIN_OPTIONS if key in options]
    if given and config.flat:
        raise ValueError(
            f"reset options {given} need a terrain env: make it with grade_deg, roughness or "
            f"observe_terrain (a rollbot_gym/Rollbot*Terrain ID)"
        )
    checked = {}
    if "grade_deg" in options:
        checked["grade_deg"] = number("grade_deg", options["grade_deg"], 0.0, MAX_GRADE_DEG)
    if "uphill_deg" in options:
        checked["uphill_deg"] = number("uphill_deg", options["uphill_deg"], -360.0, 360.0)
    if "roughness" in options:
        checked["roughness"] = number("roughness", options["roughness"], 0.0, MAX_ROUGHNESS)
        config.check_radius(shell_radius, checked["roughness"])
    return checked


def curvature_bound(roughness: float, wavelength: float) -> float:
    """An upper bound of the relief's curvature (1/m): every mode's ``a k^2`` added, as if all
    crested at one point (the fade's own curvature is a few per cent of it and is left out)."""
    gains, wavenumbers = _octaves(wavelength)
    amplitude = roughness / math.sqrt(DIRECTIONS * float(np.sum(gains**2)) / 2.0)
    return float(DIRECTIONS * amplitude * np.sum(gains * wavenumbers**2))


def _octaves(wavelength: float) -> tuple[np.ndarray, np.ndarray]:
    """Each octave's relative amplitude and wavenumber (1/m)."""
    j = np.arange(OCTAVES)
    return OCTAVE_GAIN**j, 2.0 * np.pi * 2.0**j / wavelength


def relief_modes(rng: np.random.Generator, roughness: float, wavelength: float) -> np.ndarray:
    """The relief's modes, ``(N_MODES, 4)``: wave vector (1/m), amplitude (m), phase (rad); directions
    and phases from ``rng``, amplitudes scaled so that the relief's RMS height is ``roughness``."""
    gains, wavenumbers = _octaves(wavelength)
    amplitude = roughness / math.sqrt(DIRECTIONS * float(np.sum(gains**2)) / 2.0)
    modes = np.empty((N_MODES, 4))
    for j in range(OCTAVES):
        angles = rng.uniform(0.0, np.pi) + np.pi * np.arange(DIRECTIONS) / DIRECTIONS
        rows = slice(j * DIRECTIONS, (j + 1) * DIRECTIONS)
        modes[rows, 0] = wavenumbers[j] * np.cos(angles)
        modes[rows, 1] = wavenumbers[j] * np.sin(angles)
        modes[rows, 2] = amplitude * gains[j]
        modes[rows, 3] = rng.uniform(0.0, 2.0 * np.pi, DIRECTIONS)
    return modes


@dataclass(frozen=True, eq=False)  # (arrays: compare the fields)
class Ground:
    """One episode's ground (module docstring): grade (deg), uphill azimuth (deg), relief RMS (m),
    modes ``(K, 4)``, and the slope row ``(tan(theta) u_x, tan(theta) u_y, z0)``."""

    grade_deg: float
    uphill_deg: float
    roughness: float
    modes: np.ndarray
    slope: np.ndarray

    @classmethod
    def of(cls, grade_deg: float, uphill_deg: float, roughness: float, modes: np.ndarray, radius: float) -> Ground:
        theta, psi = math.radians(grade_deg), math.radians(uphill_deg)
        # z0: the plane's height at the origin that leaves the start's centre (0, 0, R) at R from it.
        z0 = radius * (1.0 - 1.0 / math.cos(theta))
        slope = np.array([math.tan(theta) * math.cos(psi), math.tan(theta) * math.sin(psi), z0])
        return cls(float(grade_deg), float(uphill_deg), float(roughness), modes, slope)

    @property
    def uphill(self) -> np.ndarray:
        """The horizontal unit vector the ground rises along (world)."""
        psi = math.radians(self.uphill_deg)
        return np.array([math.cos(psi), math.sin(psi)])

    @property
    def normal(self) -> np.ndarray:
        """The mean plane's unit normal (world)."""
        n = np.array([-self.slope[0], -self.slope[1], 1.0])
        return n / np.linalg.norm(n)

    def height(self, xy: np.ndarray) -> np.ndarray:
        """Ground height (m) at points ``xy`` ``(..., 2)``."""
        return heights(xy, self.slope, self.modes)


def stack(grounds: list[Ground]) -> tuple[np.ndarray, np.ndarray]:
    """``(slopes (n, 3), modes (n, N_MODES, 4))`` of a batch of grounds (zero modes where flat)."""
    slopes = np.array([g.slope for g in grounds])
    modes = np.zeros((len(grounds), N_MODES, 4))
    for i, g in enumerate(grounds):
        modes[i, : len(g.modes)] = g.modes
    return slopes, modes


def heights(xy: np.ndarray, slope: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """:meth:`Ground.height` in numpy, for drawing: points ``(..., 2)``, one ground's ``slope`` and ``modes``."""
    xy = np.asarray(xy, dtype=float)
    plane = xy @ slope[:2] + slope[2]
    if not len(modes):
        return plane
    phase = xy @ modes[:, :2].T + modes[:, 3]
    return plane + _fade(np.linalg.norm(xy, axis=-1)) * (np.sin(phase) @ modes[:, 2])


def _fade(r: np.ndarray) -> np.ndarray:
    t = np.clip((r - PAD_RADII[0]) / (PAD_RADII[1] - PAD_RADII[0]), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


@numba.njit(cache=True)
def _surface(x, y, slope, modes):
    """Height and gradient of one ground at ``(x, y)``: ``(h, h_x, h_y)``."""
    h, hx, hy = slope[0] * x + slope[1] * y + slope[2], slope[0], slope[1]
    if modes[0, 2] == 0.0:  # no relief (modes are all zero then)
        return h, hx, hy
    relief, rx, ry = 0.0, 0.0, 0.0
    for k in range(modes.shape[0]):
        phase = modes[k, 0] * x + modes[k, 1] * y + modes[k, 3]
        s, c = math.sin(phase), math.cos(phase)
        relief += modes[k, 2] * s
        rx += modes[k, 2] * modes[k, 0] * c
        ry += modes[k, 2] * modes[k, 1] * c
    r = math.sqrt(x * x + y * y)
    t = min(max((r - PAD_RADII[0]) / (PAD_RADII[1] - PAD_RADII[0]), 0.0), 1.0)
    fade = t * t * (3.0 - 2.0 * t)
    dfade = 6.0 * t * (1.0 - t) / (PAD_RADII[1] - PAD_RADII[0]) / r if 0.0 < t < 1.0 else 0.0  # d fade / dr / r
    return h + fade * relief, hx + fade * rx + dfade * x * relief, hy + fade * ry + dfade * y * relief


@numba.njit(cache=True)
def contact_planes(centres, slopes, modes):
    """The planes tangent to each robot's ground where it touches the shell: ``(points, normals)``,
    ``(n, 3)`` each, for shell centres ``centres`` ``(n, 3)``.

    The contact point is where the ground's normal passes through the centre. From the point below
    the centre, each step projects the centre onto the tangent plane there and moves to the ground
    below that projection: a fixed-point iteration that contracts while the ground's curvature stays
    below the shell's (``R kappa < 1``, :meth:`TerrainConfig.check_radius`).
    """
    n = len(centres)
    points, normals = np.empty((n, 3)), np.empty((n, 3))
    for robot in range(n):
        px, py, pz = centres[robot, 0], centres[robot, 1], centres[robot, 2]
        x, y = px, py
        for _ in range(CONTACT_ITERATIONS):
            h, hx, hy = _surface(x, y, slopes[robot], modes[robot])
            norm = math.sqrt(hx * hx + hy * hy + 1.0)
            nx, ny, nz = -hx / norm, -hy / norm, 1.0 / norm
            distance = nx * (px - x) + ny * (py - y) + nz * (pz - h)
            x, y = px - distance * nx, py - distance * ny
        h, hx, hy = _surface(x, y, slopes[robot], modes[robot])
        norm = math.sqrt(hx * hx + hy * hy + 1.0)
        points[robot, 0], points[robot, 1], points[robot, 2] = x, y, h
        normals[robot, 0], normals[robot, 1], normals[robot, 2] = -hx / norm, -hy / norm, 1.0 / norm
    return points, normals


@numba.njit(cache=True)
def floor_poses(qpos, qvel, lead, slopes, modes, points, quats, planes):
    """The floor planes of a control step, in place: for each robot the plane tangent to its ground
    where its shell touches it, the centre moved on by ``lead`` (s) at its velocity
    (:func:`contact_planes` of ``qpos[:, :3] + lead qvel[:, :3]``): ``points`` ``(n, 3)`` and ``quats``
    ``(n, 4)`` its pose (:func:`plane_quaternions`), ``planes`` ``(n, 4)`` its unit normal and offset.
    One compiled pass: the single env poses its floor every step, where numpy's per-call cost dominates."""
    n = len(qpos)
    centres = np.empty((n, 3))
    for robot in range(n):
        for j in range(3):
            centres[robot, j] = qpos[robot, j] + lead * qvel[robot, j]
    found, normals = contact_planes(centres, slopes, modes)
    quats[:] = plane_quaternions(normals)
    for robot in range(n):
        for j in range(3):
            points[robot, j] = found[robot, j]
            planes[robot, j] = normals[robot, j]
        planes[robot, 3] = (
            normals[robot, 0] * found[robot, 0]
            + normals[robot, 1] * found[robot, 1]
            + normals[robot, 2] * found[robot, 2]
        )


@numba.njit(cache=True)
def plane_quaternions(normals):
    """Unit quaternions ``(n, 4)`` that turn the z axis onto each unit normal ``(n, 3)`` (the
    shortest turn, about ``z x n``): the floor plane's ``geom_quat``."""
    n = len(normals)
    out = np.empty((n, 4))
    for i in range(n):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        # q = (1 + z.n, z x n) normalised: half the angle between z and n.
        w, x, y = 1.0 + nz, -ny, nx
        norm = math.sqrt(w * w + x * x + y * y)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = w / norm, x / norm, y / norm, 0.0
    return out


@numba.njit(cache=True)
def terrain_observation(qpos, quat, points, normals, slopes, modes, out):
    """The privileged terrain block into ``out`` ``(n, 6 + 3 * RING_POINTS)``, in the shell frame {C}:
    the ground's normal at the contact point, the mean plane's normal, then :data:`RING_POINTS` ground
    points around the contact (:data:`RING_RADIUS`, at world azimuths ``2 pi j / RING_POINTS``), each
    from the contact point, over :data:`RING_RADIUS`."""
    rotation = np.empty((3, 3))
    vector = np.empty(3)
    for robot in range(len(qpos)):
        rotation_into(qpos[robot, quat : quat + 4], rotation)  # shell frame -> world
        sx, sy = slopes[robot, 0], slopes[robot, 1]
        norm = math.sqrt(sx * sx + sy * sy + 1.0)
        for block in range(2 + RING_POINTS):
            if block == 0:
                vector[0], vector[1], vector[2] = normals[robot, 0], normals[robot, 1], normals[robot, 2]
            elif block == 1:
                vector[0], vector[1], vector[2] = -sx / norm, -sy / norm, 1.0 / norm
            else:
                angle = 2.0 * math.pi * (block - 2) / RING_POINTS
                gx = points[robot, 0] + RING_RADIUS * math.cos(angle)
                gy = points[robot, 1] + RING_RADIUS * math.sin(angle)
                h = _surface(gx, gy, slopes[robot], modes[robot])[0]
                vector[0] = (gx - points[robot, 0]) / RING_RADIUS
                vector[1] = (gy - points[robot, 1]) / RING_RADIUS
                vector[2] = (h - points[robot, 2]) / RING_RADIUS
            for j in range(3):  # into {C}: R^T v
                out[robot, 3 * block + j] = (
                    rotation[0, j] * vector[0] + rotation[1, j] * vector[1] + rotation[2, j] * vector[2]
                )
