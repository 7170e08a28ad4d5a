"""The three robots as MuJoCo models: locate the MJCF, override parameters, index the state.

``build_model("vss", spring_stiffness=200.0)`` loads ``envs_assets/vss.xml`` with MuJoCo's model
editing (``MjSpec``), applies the overrides and compiles; parameters not named keep the file's
values. :func:`robot_params` reads the physical parameters back from any compiled robot model and
:class:`RobotLayout` holds the addresses of its joints and actuators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from rollbot_gym.model.analytic import quat_to_rotation
from rollbot_gym.model.params import RobotParams

ROBOTS = ("nominal", "spring", "vss")
SPOKES = range(1, 5)

# Parameters build_model() accepts, with the robots they apply to.
OVERRIDES = {
    "shell_radius": ROBOTS,
    "shell_mass": ROBOTS,
    "mass": ROBOTS,
    "mass_home": ROBOTS,
    "friction": ROBOTS,
    "spring_stiffness": ("spring", "vss"),
    "spring_free_length": ("spring", "vss"),
    "spring_base_home": ("spring", "vss"),
    "spring_base_mass": ("vss",),
}


def assets_dir() -> Path:
    """Folder of the MJCF files: inside the installed package, or ``envs_assets/`` of a checkout."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "envs_assets", package.parent / "envs_assets"):
        if (candidate / "nominal.xml").is_file():
            return candidate
    raise FileNotFoundError(f"robot MJCF files not found in or beside {package}")


def _check_robot(robot: str) -> None:
    if robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}; expected one of {ROBOTS}")


def asset_path(robot: str) -> Path:
    """Absolute path of a robot's MJCF file."""
    _check_robot(robot)
    return assets_dir() / f"{robot}.xml"


def _check_value(name: str, value: float, low: float = 0.0, allow_zero: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if value < low or (value == low and not allow_zero):
        bound = ">=" if allow_zero else ">"
        raise ValueError(f"{name} must be {bound} {low}, got {value}")
    return value


def load_spec(robot: str, timestep: float | None = None, **overrides: float) -> mujoco.MjSpec:
    """The robot's ``MjSpec`` with ``overrides`` (names in :data:`OVERRIDES`, SI units) applied.

    ``timestep`` (s) replaces the file's physics step (2 ms); it must resolve the floor contact,
    so it may be at most half the contact's time constant (solref, 0.02 s): MuJoCo would
    otherwise stiffen the contact silently.
    """
    spec = mujoco.MjSpec.from_file(str(asset_path(robot)))
    if timestep is not None:
        limit = 0.5 * spec.geom("shell").solref[0]
        timestep = _check_value("timestep", timestep)
        if timestep > limit:
            raise ValueError(f"timestep must be <= {limit} s (half the contact time constant), got {timestep}")
        spec.option.timestep = timestep
    for name in overrides:
        if name not in OVERRIDES:
            raise ValueError(f"unknown robot parameter {name!r}; expected one of {sorted(OVERRIDES)}")
        if robot not in OVERRIDES[name]:
            raise ValueError(f"parameter {name!r} does not apply to the {robot!r} robot")
    if overrides:
        _apply_overrides(spec, robot, overrides)
    return spec


def build_model(robot: str, timestep: float | None = None, **overrides: float) -> mujoco.MjModel:
    """Compile a robot with parameter overrides (see :data:`OVERRIDES`) and physics ``timestep``
    (see :func:`load_spec`)."""
    return load_spec(robot, timestep, **overrides).compile()


def _apply_overrides(spec: mujoco.MjSpec, robot: str, overrides: dict) -> None:
    current = robot_params(spec.compile(), robot)  # the values before the overrides
    p = {k: getattr(current, k) for k in OVERRIDES if robot in OVERRIDES[k]}
    for name, value in overrides.items():
        allow_zero = name in ("spring_stiffness", "spring_base_home", "friction")
        p[name] = _check_value(name, value, allow_zero=allow_zero)
    home = spec.key("home")

    scale = p["shell_radius"] / current.shell_radius
    if scale != 1.0:
        # Everything inside the shell scales with it: joint ranges, spokes, camera distance.
        spec.geom("shell").size[0] = p["shell_radius"]
        spec.body("shell").pos[2] = p["shell_radius"]
        home.qpos[2] = p["shell_radius"]
        for joint in spec.joints:
            if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
                joint.range = [r * scale for r in joint.range]
        for i in SPOKES:
            spec.geom(f"spoke{i}").fromto = [c * scale for c in spec.geom(f"spoke{i}").fromto]
        spec.camera("track").pos = [c * scale for c in spec.camera("track").pos]

    spec.geom("shell").mass = p["shell_mass"]
    for geom in ("shell", "floor"):
        spec.geom(geom).friction[0] = p["friction"]
    for i in SPOKES:
        spec.body(f"mass{i}").mass = p["mass"]

    low, high = spec.joint("mass1").range
    if not low <= p["mass_home"] <= high:
        raise ValueError(f"mass_home={p['mass_home']} is outside the mass joint range [{low}, {high}]")
    qpos = list(home.qpos)
    ctrl = list(home.ctrl)
    for i in SPOKES:
        qpos[6 + i] = p["mass_home"]
        ctrl[i - 1] = p["mass_home"]

    if robot in ("spring", "vss"):
        axes = {i: np.asarray(spec.joint(f"mass{i}").axis) for i in SPOKES}
        for i in SPOKES:
            tendon = spec.tendon(f"spring{i}")
            tendon.stiffness[0] = p["spring_stiffness"]
            if robot == "spring":
                # Fixed base: the tendon measures q_i, so its rest length is q_s + l_s.
                rest = p["spring_base_home"] + p["spring_free_length"]
                spec.site(f"spring_base{i}").pos = p["spring_base_home"] * axes[i] / np.linalg.norm(axes[i])
            else:
                rest = p["spring_free_length"]
            tendon.springlength = [rest, rest]
    if robot == "vss":
        low, high = spec.joint("spring_base1").range
        if not low <= p["spring_base_home"] <= high:
            raise ValueError(
                f"spring_base_home={p['spring_base_home']} is outside the spring-base range [{low}, {high}]"
            )
        for i in SPOKES:
            spec.body(f"spring_base{i}").mass = p["spring_base_mass"]
            qpos[10 + i] = p["spring_base_home"]
            ctrl[3 + i] = p["spring_base_home"]
    home.qpos = qpos
    home.ctrl = ctrl


def _robot_name(model: mujoco.MjModel) -> str:
    name = model.names[: model.names.index(b"\0")].decode()
    robot = name.removeprefix("rollbot_")
    _check_robot(robot)
    return robot


def robot_params(model: mujoco.MjModel, robot: str | None = None) -> RobotParams:
    """Physical parameters of a compiled robot model (see :class:`RobotParams`)."""
    robot = robot or _robot_name(model)
    _check_robot(robot)
    shell = model.body("shell").id
    masses = [model.body_mass[model.body(f"mass{i}").id] for i in SPOKES]
    if not np.allclose(masses, masses[0]):
        raise ValueError(f"the four moving masses differ: {masses}")
    home = model.key("home").qpos
    kwargs: dict[str, Any] = dict(
        robot=robot,
        shell_radius=float(model.geom("shell").size[0]),
        shell_mass=float(model.body_mass[shell]),
        shell_inertia=float(model.body_inertia[shell][0]),
        mass=float(masses[0]),
        mass_home=float(home[7]),
        friction=float(max(model.geom("shell").friction[0], model.geom("floor").friction[0])),
        gravity=tuple(float(g) for g in model.opt.gravity),
    )
    if robot != "nominal":
        tendon = model.tendon("spring1").id
        rest = float(model.tendon_lengthspring[tendon, 0])
        if robot == "spring":
            base = float(np.linalg.norm(model.site("spring_base1").pos))
            free_length = rest - base
        else:
            base = float(home[11])
            free_length = rest
            kwargs["spring_base_mass"] = float(model.body_mass[model.body("spring_base1").id])
        kwargs.update(
            spring_stiffness=float(model.tendon_stiffness[tendon]),
            spring_free_length=free_length,
            spring_base_home=base,
        )
    return RobotParams(**kwargs)


@dataclass(frozen=True)
class RobotLayout:
    """Addresses of a robot's state in ``qpos``/``qvel`` and its actuators in ``ctrl``."""

    shell_body: int
    shell_qpos: slice  # free joint: position (3), quaternion (4)
    shell_qvel: slice  # free joint: linear velocity, world (3); angular velocity, local (3)
    mass_bodies: np.ndarray
    mass_qpos: np.ndarray
    mass_qvel: np.ndarray
    mass_actuators: np.ndarray
    base_bodies: np.ndarray  # empty unless the spring bases move
    base_qpos: np.ndarray
    base_qvel: np.ndarray
    base_actuators: np.ndarray
    nq: int  # size of qpos

    # Everything on the spokes, masses first then spring bases: the order of actions and actuators.
    # (Computed once: index arrays read in every step.)
    @cached_property
    def spoke_qpos(self) -> np.ndarray:
        return np.concatenate([self.mass_qpos, self.base_qpos])

    @cached_property
    def spoke_qvel(self) -> np.ndarray:
        return np.concatenate([self.mass_qvel, self.base_qvel])

    @cached_property
    def actuators(self) -> np.ndarray:
        return np.concatenate([self.mass_actuators, self.base_actuators])

    @property
    def shell_quat(self) -> slice:
        return slice(self.shell_qpos.start + 3, self.shell_qpos.stop)

    @property
    def shell_linear_velocity(self) -> slice:
        """World frame."""
        return slice(self.shell_qvel.start, self.shell_qvel.start + 3)

    @property
    def shell_angular_velocity(self) -> slice:
        """Shell frame (MuJoCo's free joint)."""
        return slice(self.shell_qvel.start + 3, self.shell_qvel.stop)

    def shell_rotation(self, data: mujoco.MjData) -> np.ndarray:
        """Shell orientation matrix (shell frame -> world) from ``qpos``.

        Read from ``qpos`` rather than ``xmat``, which lags one physics step behind after ``mj_step``.
        """
        return quat_to_rotation(data.qpos[self.shell_quat])

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> RobotLayout:
        def joints(prefix):
            names = [f"{prefix}{i}" for i in SPOKES]
            if prefix == "spring_base" and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, names[0]) < 0:
                return [], [], [], []
            ids = [model.joint(n).id for n in names]
            return (
                [model.body(n).id for n in names],
                [model.jnt_qposadr[j] for j in ids],
                [model.jnt_dofadr[j] for j in ids],
                [model.actuator(n).id for n in names],
            )

        shell_joint = model.joint("shell")
        qadr, vadr = shell_joint.qposadr[0], shell_joint.dofadr[0]
        mass_bodies, mass_qpos, mass_qvel, mass_actuators = (np.array(x, dtype=int) for x in joints("mass"))
        base_bodies, base_qpos, base_qvel, base_actuators = (np.array(x, dtype=int) for x in joints("spring_base"))
        return cls(
            model.body("shell").id,
            slice(qadr, qadr + 7),
            slice(vadr, vadr + 6),
            mass_bodies,
            mass_qpos,
            mass_qvel,
            mass_actuators,
            base_bodies,
            base_qpos,
            base_qvel,
            base_actuators,
            model.nq,
        )
