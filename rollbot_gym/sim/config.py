"""The configuration of a robot environment: its constructor's arguments, checked once.

:class:`~rollbot_gym.envs.RollbotEnv` and :class:`~rollbot_gym.envs.vector.RollbotVectorEnv` take the
same arguments; each builds one :class:`EnvConfig`, and from it a :class:`~rollbot_gym.sim.core.RobotCore`.

:meth:`EnvConfig.from_arguments` coerces or refuses every argument (:mod:`rollbot_gym.sim.checks`)
before anything is built, so a bad value fails with its name and never as a numpy or MuJoCo error
later; :meth:`EnvConfig.check_model` adds the checks that need the compiled model. The physical
parameters' ranges (and which robot takes which) are checked where they are applied,
:func:`rollbot_gym.model.robots.load_spec`. Reset options are the task's:
:meth:`rollbot_gym.sim.tasks.Task.check_options`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from rollbot_gym.model.robots import OVERRIDES, ROBOTS
from rollbot_gym.sim.checks import choice, flag, integer, number
from rollbot_gym.sim.energy import BASE_DRIVES, BASE_EFFICIENCY, ENERGY_MODELS, MOTOR_CONSTANT
from rollbot_gym.sim.rewards import REWARD_V1, RewardWeights
from rollbot_gym.sim.servo import BASE_ACTIONS
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.sim.terrain import TerrainConfig

RENDER_MODES = ("human", "rgb_array", "depth_array")
# Every constructor argument's default (RollbotEnv's signature shows the same; a test keeps them equal).
DEFAULTS: dict[str, Any] = {
    "robot": "nominal",
    "task": "line",
    "frame_skip": 10,
    "timestep": None,
    "energy_model": "electrical",
    **REWARD_V1,
    "motor_constant": MOTOR_CONSTANT,
    "base_drive": "direct",
    "base_efficiency": BASE_EFFICIENCY,
    "base_action": "position",
    "observe_setpoints": False,
    "history": 1,
    "randomize": False,
    "reset_noise_scale": 0.002,
    "grade_deg": 0.0,
    "uphill_deg": None,
    "roughness": 0.0,
    "roughness_wavelength": 1.0,
    "observe_terrain": False,
    "render_mode": None,
    "width": 640,
    "height": 480,
    "camera_name": "track",
    "render_reference": True,
}
MAX_HISTORY = 64  # observations a history may hold: 1.3 s at the 20 ms control step
MIN_TIMESTEP = 1e-4  # s: a finer physics step resolves nothing of this robot and costs 20x the default's


@dataclass(frozen=True)
class EnvConfig:
    """Every constructor argument of :class:`~rollbot_gym.envs.RollbotEnv`, in canonical types."""

    robot: str
    task: str
    frame_skip: int
    timestep: float | None  # None: the MJCF file's
    energy_model: str
    weights: RewardWeights
    motor_constant: float  # N/sqrt(W)
    base_drive: str
    base_efficiency: float  # range checked by EnergyMeter, for the drive that reads it
    base_action: str  # what a spring-base action sets: its position, or the spring's extension
    observe_setpoints: bool  # the servo's setpoints as a last observation block
    history: int  # observations per observation: this step's and the history - 1 before it
    randomize: bool
    reset_noise_scale: float  # m
    terrain: TerrainConfig  # the ground's grade and relief (flat on the flat IDs)
    render_mode: str | None
    width: int
    height: int
    camera_name: str | None  # None: the free camera
    render_reference: bool
    physical: tuple[tuple[str, float], ...]  # (name, value) overrides of the MJCF's parameters

    @classmethod
    def from_kwargs(cls, caller: str = "RollbotEnv", own: tuple[str, ...] = (), /, **kwargs: Any) -> EnvConfig:
        """The checked configuration of ``RollbotEnv(**kwargs)``: :data:`DEFAULTS` for what is not
        given, the rest physical parameters (``caller`` and ``own``: as :meth:`from_arguments`)."""
        arguments = {name: kwargs.pop(name, default) for name, default in DEFAULTS.items()}
        return cls.from_arguments(**arguments, physical=kwargs, caller=caller, own=own)

    @classmethod
    def from_arguments(
        cls,
        *,
        robot: Any,
        task: Any,
        frame_skip: Any,
        timestep: Any,
        energy_model: Any,
        energy_weight: Any,
        tracking_weight: Any,
        distance_weight: Any,
        velocity_weight: Any,
        motor_constant: Any,
        base_drive: Any,
        base_efficiency: Any,
        randomize: Any,
        base_action: Any = "position",
        observe_setpoints: Any = False,
        history: Any = 1,
        reset_noise_scale: Any,
        grade_deg: Any = 0.0,
        uphill_deg: Any = None,
        roughness: Any = 0.0,
        roughness_wavelength: Any = 1.0,
        observe_terrain: Any = False,
        render_mode: Any,
        width: Any,
        height: Any,
        camera_name: Any,
        render_reference: Any,
        physical: Mapping[str, Any],
        caller: str = "RollbotEnv",
        own: tuple[str, ...] = (),
    ) -> EnvConfig:
        """The checked configuration; raises ``TypeError``/``ValueError`` naming the first bad argument
        (``RuntimeError`` for ``render_mode="human"`` where no display can be opened).

        A name that is neither an argument nor a physical parameter is refused in Python's own words
        for ``caller``'s constructor (libraries such as TorchRL read them to drop an argument the env
        does not take), followed by the valid names: :data:`DEFAULTS`, ``own`` (the caller's own
        arguments) and the physical parameters.
        """
        unknown = [name for name in physical if name not in OVERRIDES]
        if unknown:
            raise TypeError(
                f"{caller}.__init__() got an unexpected keyword argument {unknown[0]!r}; its arguments are "
                f"{sorted((*DEFAULTS, *own))} and the physical parameters {sorted(OVERRIDES)}"
            )
        if render_mode is not None:
            choice("render_mode", render_mode, RENDER_MODES)
        if camera_name is not None and not isinstance(camera_name, str):
            raise TypeError(f"camera_name must be a camera's name or None, got {camera_name!r}")
        config = cls(
            robot=choice("robot", robot, ROBOTS),
            task=choice("task", task, TASKS),
            frame_skip=integer("frame_skip", frame_skip, low=1),
            timestep=None if timestep is None else _timestep(timestep),
            energy_model=choice("energy_model", energy_model, ENERGY_MODELS),
            weights=RewardWeights(
                tracking=number("tracking_weight", tracking_weight, 0.0),
                distance=number("distance_weight", distance_weight, 0.0),
                velocity=number("velocity_weight", velocity_weight, 0.0),
                energy=number("energy_weight", energy_weight, 0.0),
            ),
            motor_constant=number("motor_constant", motor_constant, 0.0, open_low=True),
            base_drive=choice("base_drive", base_drive, BASE_DRIVES),
            base_efficiency=number("base_efficiency", base_efficiency),
            base_action=choice("base_action", base_action, BASE_ACTIONS),
            observe_setpoints=flag("observe_setpoints", observe_setpoints),
            history=integer("history", history, low=1, high=MAX_HISTORY),
            randomize=flag("randomize", randomize),
            reset_noise_scale=number("reset_noise_scale", reset_noise_scale, 0.0),
            terrain=TerrainConfig.from_arguments(
                grade_deg, uphill_deg, roughness, roughness_wavelength, observe_terrain
            ),
            render_mode=render_mode,
            width=integer("width", width, low=1),
            height=integer("height", height, low=1),
            camera_name=camera_name,
            render_reference=flag("render_reference", render_reference),
            physical=tuple((name, number(name, value)) for name, value in physical.items()),
        )
        if config.base_drive == "self_locking" and config.robot != "vss":
            raise ValueError("base_drive='self_locking' needs the VSS robot, the one with driven spring bases")
        if config.base_action == "extension" and config.robot != "vss":
            raise ValueError("base_action='extension' needs the VSS robot, the one with driven spring bases")
        if render_mode == "human":
            check_display()
        return config

    def check_model(self, model: mujoco.MjModel, setpoint_span: np.ndarray) -> None:
        """The checks that need the compiled model: the camera exists, the reset noise keeps
        every initial position inside the setpoint range (``setpoint_span``: the servo's, m), and
        the relief is smoother than the shell (:meth:`~rollbot_gym.sim.terrain.TerrainConfig.check_radius`)."""
        self.terrain.check_radius(float(model.geom("shell").size[0]))
        cameras = [model.camera(i).name for i in range(model.ncam)]
        if self.camera_name is not None and self.camera_name not in cameras:
            raise ValueError(
                f"unknown camera_name {self.camera_name!r}; the model's cameras are {cameras} (None: the free camera)"
            )
        limit = float(np.min(setpoint_span))
        if self.reset_noise_scale > limit:
            raise ValueError(
                f"reset_noise_scale must be <= {limit:.4g} m, the smallest setpoint half-range "
                f"(larger noise starts masses where the servo cannot command them), "
                f"got {self.reset_noise_scale!r}"
            )


def _timestep(value: Any) -> float:
    """A physics step (s): positive, and at least :data:`MIN_TIMESTEP` (its upper bound, set by the
    contact, is checked where the model is built)."""
    number("timestep", value, 0.0, open_low=True)
    return number("timestep", value, MIN_TIMESTEP)


def check_display() -> None:
    """Raise ``RuntimeError`` unless GLFW (Gymnasium's ``human`` viewer) can open a display.

    Without this, the viewer's first frame aborts the whole process on a headless machine (a C
    assertion inside GLFW, not an exception).
    """
    import glfw  # installed with mujoco; only the human viewer needs it

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        opened = glfw.init()
    if not opened:
        reasons = "; ".join(str(w.message) for w in caught) or "glfw.init() failed"
        raise RuntimeError(
            f"render_mode='human' needs a display and GLFW cannot open one ({reasons}); "
            f"use render_mode='rgb_array' on a headless machine"
        )
