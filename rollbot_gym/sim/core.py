"""One robot model, and every piece of its control step, on arrays with a leading batch axis.

dm_control's suite splits an environment into a Physics (the model and what derives from it), a
Task (observation, reward, termination) and the Environment (the loop). :class:`RobotCore` holds
the first two for one configuration (:class:`~rollbot_gym.sim.config.EnvConfig`), built once. The two
environments are loops over it: :class:`~rollbot_gym.envs.RollbotEnv` steps one ``MjData`` and
calls it with a batch of one (views of its arrays), :class:`~rollbot_gym.envs.vector.RollbotVectorEnv`
steps N worlds in one MuJoCo batch and calls it with N. Neither knows the other.

====================================  =================================================================
piece of a control step               where
====================================  =================================================================
actions -> setpoints -> servo ctrl    :meth:`RobotCore.checked_actions`, :meth:`RobotCore.commands`
                                      (:mod:`rollbot_gym.sim.servo`, eq. 5.1)
divergence                            :meth:`RobotCore.diverged`, :meth:`RobotCore.divergence`,
                                      :func:`instability` (MuJoCo's own warnings)
initial state, randomisation          :meth:`RobotCore.draw_initial_state`, :meth:`RobotCore.randomized_fields`
energy, spring energy, tracking,      :meth:`RobotCore.evaluate` (:mod:`rollbot_gym.sim.energy`,
reward terms                          :mod:`rollbot_gym.sim.rewards`), one ``(len(STEP_FIELDS), n)`` array
success                               :meth:`RobotCore.succeeded` (:mod:`rollbot_gym.sim.tasks`)
observation                           :meth:`RobotCore.observe` (:mod:`rollbot_gym.sim.observation`)
====================================  =================================================================

The arithmetic of a step runs compiled (numba): the servo's (:func:`rollbot_gym.sim.servo._commands`),
the energy's (:func:`rollbot_gym.sim.energy._charge`), the observation's
(:func:`rollbot_gym.sim.observation._observe`), and the divergence, tracking, spring-energy and
reward numbers of :mod:`rollbot_gym.sim.kernels`, whose docstring says why.

What stays in the envs is what a loop owns: the ``MjData`` (or the batch), the step counters, each
episode's task and reference table, autoreset and Gymnasium's API.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from rollbot_gym.model.analytic import SPOKE_AXES
from rollbot_gym.model.ground import RELIEF_NAME, add_relief_view, free_pose
from rollbot_gym.model.robots import RobotLayout, load_spec, robot_params
from rollbot_gym.sim import kernels
from rollbot_gym.sim.config import EnvConfig
from rollbot_gym.sim.energy import EnergyMeter
from rollbot_gym.sim.observation import Observer
from rollbot_gym.sim.servo import SetpointServo
from rollbot_gym.sim.tasks import Task, make_task, succeeded
from rollbot_gym.sim.terrain import TERRAIN_OPTIONS, Ground, floor_poses
from rollbot_gym.sim.terrain import check_options as check_ground_options

# Domain randomisation: multiplicative ranges around the env's own values (the files' or the ones
# given to the constructor). Friction's gives 0.25-0.6 around the files' 0.3.
RANDOMIZATION = {
    "mass": (0.9, 1.1),
    "shell_mass": (0.9, 1.1),
    "spring_stiffness": (0.8, 1.2),
    "friction": (0.25 / 0.3, 0.6 / 0.3),
}
RANDOMIZED_FIELDS = ("body_mass", "body_inertia", "geom_friction", "tendon_stiffness")

# Divergence: a state past these bounds ends the episode with info["physics_error"].
MAX_ANGULAR_SPEED = 50.0  # rad/s
MAX_SPOKE_SPEED = 20.0  # m/s
HEIGHT_RANGE = (0.9, 1.5)  # shell radii: the centre's height above the floor
# Non-finite or huge (> 1e10) states are MuJoCo's to catch: it raises these warnings and resets.
INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)

# What a step whose simulation diverged reports: no energy charged, no reward, and no tracking
# error or spring energy (the state they would be read from is not valid).
FAILED_STEP_FIELDS = dict.fromkeys(kernels.STEP_FIELDS, 0.0) | {
    "tracking_error": float("nan"),
    "spring_energy": float("nan"),
    "potential_energy": float("nan"),
}

# Attributes of a RobotCore that both envs expose under the same names (and the SB3 adapter answers).
SHARED_ATTRIBUTES = (
    "config",
    "robot",
    "energy_model",
    "weights",
    "energy_weight",
    "tracking_weight",
    "distance_weight",
    "velocity_weight",
    "motor_constant",
    "base_drive",
    "base_efficiency",
    "energy_meter",
    "randomize",
    "reset_noise_scale",
    "terrain",
    "render_reference",
    "params",
    "layout",
    "servo",
    "observer",
    "observation_structure",
)


def consecutive(index: np.ndarray) -> slice:
    """The slice of an index of consecutive addresses (the robots' layout), which gives views."""
    if not np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        raise ValueError(f"expected consecutive addresses, got {index}")
    return slice(int(index[0]), int(index[0]) + len(index))


def instability(warning_counts: np.ndarray, time: float, warnings=INSTABILITY_WARNINGS) -> str:
    """What MuJoCo's ``warnings`` say, from an ``MjData.warning.number``, or ``""`` if none rose."""
    names = [w.name for w in warnings if warning_counts[w] > 0]
    return f"MuJoCo reported {', '.join(names)} (simulation unstable) by t={time:.3f} s" if names else ""


class RobotCore:
    """The model, its derived quantities and the batch-shaped pieces of a control step (module docstring).

    Built once from a checked :class:`~rollbot_gym.sim.config.EnvConfig`; holds no per-robot state, so
    one core serves any number of robots. State arrays are ``(n, nq)``/``(n, nv)``, per-robot
    reference rows ``(n, n_rows, 2)`` (:func:`~rollbot_gym.sim.observation.reference_rows`), the
    control step's physics-step record ``(n, frame_skip, nu)`` forces and ``(n, frame_skip + 1, nu)``
    speeds.
    """

    def __init__(self, config: EnvConfig):
        self.config = config
        spec = load_spec(config.robot, config.timestep, **dict(config.physical))
        if not config.terrain.flat:
            add_relief_view(spec)
        self.model = model = spec.compile()
        # On terrain the floor plane is posed on the ground at run time (sim.terrain) and a height field
        # draws the relief; the flat IDs' model is the file's.
        self.floor = free_pose(model, "floor") if not config.terrain.flat else -1
        self.relief = free_pose(model, RELIEF_NAME) if not config.terrain.flat else -1
        self.params = robot_params(model, config.robot)
        self.layout = layout = RobotLayout.from_model(model)
        self.servo = SetpointServo(model, self.params, layout, config.base_action)
        config.check_model(model, self.servo.span)
        self.energy_meter = EnergyMeter(
            config.energy_model, config.base_drive, config.base_efficiency, config.motor_constant
        )
        self.weights = config.weights
        self.frame_skip = config.frame_skip
        self.timestep = float(model.opt.timestep)
        self.dt = self.timestep * config.frame_skip
        task = self.make_task()
        self.task_type = type(task)
        self.observer = Observer(
            layout,
            self.servo.home,
            self.servo.span,
            task.moving_reference,
            len(task.preview_steps),
            config.observe_setpoints,
            config.terrain.observe_terrain,
            config.history,
        )
        self.observation_structure = self.observer.blocks
        self.n_actuators = len(self.servo.actuators)
        self.actuators = consecutive(self.servo.actuators)  # ctrl and actuator_force columns
        self.spoke_dofs = consecutive(layout.spoke_qvel)  # qvel columns the energy integrates
        self.home_key = model.key("home").id
        self._nominal = {name: getattr(model, name).copy() for name in RANDOMIZED_FIELDS}
        self._contact_geoms = np.array([model.geom("shell").id, model.geom("floor").id])
        radius = self.params.shell_radius
        self._height_range = (HEIGHT_RANGE[0] * radius, HEIGHT_RANGE[1] * radius)
        self._spin = consecutive(np.arange(layout.shell_angular_velocity.start, layout.shell_angular_velocity.stop))
        # What the compiled pieces read (sim.kernels: diverged, step_numbers).
        self._spin_start = self._spin.start
        self._spoke_dofs = np.ascontiguousarray(layout.spoke_qvel, dtype=np.int64)
        self._bounds = np.array([MAX_ANGULAR_SPEED**2, MAX_SPOKE_SPEED, *self._height_range])
        params = self.params
        bases = layout.base_qpos if layout.base_qpos.size else np.full(4, -1)  # -1: the base is fixed
        self._springs = (
            np.concatenate([layout.mass_qpos, bases]).astype(np.int64)
            if params.has_springs
            else np.zeros(0, dtype=np.int64)
        )
        self._spring_constants = np.array([params.spring_base_home, params.spring_free_length])
        # The points whose height the potential energy reads: each spoke's masses, then its bases.
        self._points_qpos = np.ascontiguousarray(layout.spoke_qpos, dtype=np.int64)
        self._point_bodies = np.concatenate([layout.mass_bodies, layout.base_bodies]).astype(np.int64)
        self._point_axes = np.ascontiguousarray(np.concatenate([SPOKE_AXES, SPOKE_AXES[: layout.base_bodies.size]]))
        self._gravity = float(np.linalg.norm(model.opt.gravity))
        weights = config.weights
        self._reward = np.array(
            [self.task_type.tracking_scale, weights.tracking, weights.distance, weights.velocity, weights.energy]
        )

    # -- the configuration, under the envs' attribute names ----------------------------------------
    robot = property(lambda self: self.config.robot)
    energy_model = property(lambda self: self.config.energy_model)
    energy_weight = property(lambda self: self.config.weights.energy)
    tracking_weight = property(lambda self: self.config.weights.tracking)
    distance_weight = property(lambda self: self.config.weights.distance)
    velocity_weight = property(lambda self: self.config.weights.velocity)
    motor_constant = property(lambda self: self.config.motor_constant)
    base_drive = property(lambda self: self.config.base_drive)
    base_efficiency = property(lambda self: self.config.base_efficiency)
    randomize = property(lambda self: self.config.randomize)
    reset_noise_scale = property(lambda self: self.config.reset_noise_scale)
    terrain = property(lambda self: self.config.terrain)
    render_reference = property(lambda self: self.config.render_reference)

    def make_task(self) -> Task:
        """A new task of the configured kind on this control step (one per robot: it holds the episode)."""
        return make_task(self.config.task, self.dt)

    def check_options(self, task: Task, options: dict | None) -> tuple[dict, dict]:
        """A reset's ``options`` split and checked: ``(the task's, the ground's)``
        (:meth:`~rollbot_gym.sim.tasks.Task.check_options`, :func:`~rollbot_gym.sim.terrain.check_options`);
        raises naming the bad option, and changes nothing."""
        options = dict(options) if isinstance(options, dict) else options
        ground = {}
        if isinstance(options, dict):
            ground = check_ground_options(options, self.terrain, self.params.shell_radius)
            for key in TERRAIN_OPTIONS:
                options.pop(key, None)
        return task.check_options(options), ground

    # -- actions and servo -------------------------------------------------------------------------------
    def checked_actions(self, actions: Any, shape: tuple[int, ...], name: str = "action") -> np.ndarray:
        """``actions`` as floats of ``shape``, clipped to ``[-1, 1]``; ``ValueError`` for a wrong
        shape or a NaN/inf, before anything reaches the physics."""
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {actions.shape}")
        clipped, finite = kernels.clipped(actions.reshape(-1))
        if not finite:
            raise ValueError(f"{name} must be finite, got {actions} (NaN or inf)")
        return clipped.reshape(shape)

    def commands(self, actions: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray):
        """``(setpoints, ctrl)`` of checked ``actions`` ``(n, nu)`` in states ``(n, ...)``: the
        servo's setpoints (m) and its commands with feed-forward (eq. 5.1)."""
        return self.servo.commands(actions, qpos, qvel, qacc)

    # -- divergence ----------------------------------------------------------------------------------------
    def diverged(self, qpos: np.ndarray, qvel: np.ndarray, normals: np.ndarray | None = None) -> np.ndarray:
        """``(n,)`` bools: the shell spins faster than :data:`MAX_ANGULAR_SPEED`, a spoke moves faster
        than :data:`MAX_SPOKE_SPEED`, or the centre left :data:`HEIGHT_RANGE` above the ground (the
        floor's height ``z`` on flat ground; on terrain the distance from the tangent planes of
        :meth:`ground_contact`, ``normals`` ``(n, 4)``: unit normal and offset). Written so that a NaN
        fails; non-finite states are also MuJoCo's :data:`INSTABILITY_WARNINGS`, checked before this."""
        planes = kernels.NO_PLANES if normals is None else normals
        return kernels.diverged(qpos, qvel, self._spin_start, self._spoke_dofs, self._bounds, planes)

    def divergence(self, qpos: np.ndarray, qvel: np.ndarray, time: float, plane: np.ndarray | None = None) -> str:
        """What is wrong with one robot's state ``(nq,)``, ``(nv,)`` (see :meth:`diverged`; ``plane``
        ``(4,)`` its ground's tangent plane on terrain), or ``""``."""
        omega = float(np.sqrt(np.sum(qvel[self._spin] ** 2)))
        spoke_speed = float(np.abs(qvel[self.spoke_dofs]).max())
        above = qpos[2] if plane is None else float(plane[:3] @ qpos[:3] - plane[3])
        height = float(above / self.params.shell_radius)
        if not omega < MAX_ANGULAR_SPEED:
            return f"shell angular speed {omega:.4g} rad/s exceeds {MAX_ANGULAR_SPEED} rad/s at t={time:.3f} s"
        if not spoke_speed < MAX_SPOKE_SPEED:
            return f"spoke speed {spoke_speed:.4g} m/s exceeds {MAX_SPOKE_SPEED} m/s at t={time:.3f} s"
        if not HEIGHT_RANGE[0] < height < HEIGHT_RANGE[1]:
            return f"shell centre at {height:.4g} R above the floor at t={time:.3f} s: it left or sank into the floor"
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            return f"non-finite state at t={time:.3f} s"
        return ""

    # -- the ground ----------------------------------------------------------------------------------------
    def draw_ground(self, rng: np.random.Generator, options: dict | None = None) -> Ground:
        """An episode's ground (:meth:`~rollbot_gym.sim.terrain.TerrainConfig.draw`); nothing is drawn
        from ``rng`` on flat ground."""
        return self.terrain.draw(rng, self.params.shell_radius, options)

    def ground_contact(self, qpos: np.ndarray, slopes: np.ndarray, modes: np.ndarray, qvel: np.ndarray | None = None):
        """``(floor_pos, floor_quat, planes)`` of robots in states ``qpos`` ``(n, nq)`` on grounds
        ``slopes``, ``modes`` (:func:`~rollbot_gym.sim.terrain.stack`): the floor plane's pose tangent
        to each ground under its shell, and those planes as ``(n, 4)`` unit normal and offset.

        With ``qvel`` the plane is the one for the coming control step: tangent where the shell will
        touch half a step on (the centre moved on by ``v dt / 2``), so that over the step it lies off
        the ground's slope by half the turn it makes, either way, not the whole of it behind.
        """
        n = len(qpos)
        points, quats, planes = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 4))
        velocity, lead = (qpos, 0.0) if qvel is None else (qvel, 0.5 * self.dt)
        floor_poses(qpos, velocity, lead, slopes, modes, points, quats, planes)
        return points, quats, planes

    def potential_energy(self, qpos: np.ndarray, body_mass: np.ndarray) -> np.ndarray:
        """Gravitational potential energy of each robot's bodies, ``g sum m_b z_b`` (J) at states
        ``qpos`` ``(n, nq)``, with body masses ``body_mass`` ``(n, nbody)`` or ``(1, nbody)`` (a
        randomised robot's own). The envs report its change since the episode's reset."""
        return self._gravity * kernels.mass_heights(
            qpos, body_mass, self.layout.shell_quat.start, self._points_qpos, self._point_bodies, self._point_axes
        )

    # -- reset ---------------------------------------------------------------------------------------------
    def randomized_fields(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """New values of :data:`RANDOMIZED_FIELDS` for one robot, drawn from :data:`RANDOMIZATION`
        around the configured model."""
        nominal, layout = self._nominal, self.layout
        scale = np.ones(len(nominal["body_mass"]))
        scale[layout.mass_bodies] = rng.uniform(*RANDOMIZATION["mass"], 4)
        scale[layout.shell_body] = rng.uniform(*RANDOMIZATION["shell_mass"])
        friction = nominal["geom_friction"].copy()
        friction[self._contact_geoms, 0] *= rng.uniform(*RANDOMIZATION["friction"])
        return {
            "body_mass": nominal["body_mass"] * scale,
            "body_inertia": nominal["body_inertia"] * scale[:, None],
            "geom_friction": friction,
            "tendon_stiffness": nominal["tendon_stiffness"] * rng.uniform(*RANDOMIZATION["spring_stiffness"]),
        }

    def draw_initial_state(self, rng: np.random.Generator, qpos: np.ndarray) -> None:
        """Turn one robot's home ``qpos`` ``(nq,)`` into a random initial state, in place: a uniformly
        random orientation (any orientation is an equilibrium with the masses at home, since the
        spokes sum to zero) and uniform noise of ``reset_noise_scale`` on the spoke positions."""
        quat = rng.normal(size=4)
        qpos[self.layout.shell_quat] = quat / np.linalg.norm(quat)
        joints = self.layout.spoke_qpos
        noise = self.config.reset_noise_scale
        qpos[joints] += rng.uniform(-noise, noise, len(joints))

    # -- the step's numbers -----------------------------------------------------------------------------
    def tracking_error(self, qpos: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """The centre's distance from its reference point (m, row 0 of ``rows``), ``(n,)``: what
        :meth:`evaluate` reports as ``tracking_error``, for a state with no step behind it (a reset)."""
        offset = qpos[:, 0:2] - rows[:, 0]
        return np.sqrt((offset * offset).sum(axis=1))

    def spring_energy(self, qpos: np.ndarray, stiffness: float | np.ndarray) -> np.ndarray:
        """Energy stored in the four springs (eq. 3.19's potential), ``(n,)`` for ``qpos`` ``(n, nq)``;
        ``stiffness`` the springs' actual stiffness, scalar or ``(n,)`` (zero on the nominal robot)."""
        return kernels.spring_energies(qpos, _per_robot(stiffness, len(qpos)), self._springs, self._spring_constants)

    def evaluate(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        rows: np.ndarray,
        force: np.ndarray,
        velocity: np.ndarray,
        stiffness: float | np.ndarray,
        potential: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The step's numbers after its physics: ``(fields, speed)``.

        ``fields`` is ``(len(STEP_FIELDS), n)``, a row per name of
        :data:`~rollbot_gym.sim.kernels.STEP_FIELDS`: tracking error
        (m, from row 0 of ``rows``), the energy of ``force``/``velocity`` (:class:`EnergyMeter`),
        the springs' energy, ``potential`` (the potential energy gained since the reset, J, ``(n,)``;
        none given, zeros)
        and the reward terms (:func:`~rollbot_gym.sim.rewards.reward_terms`); ``speed`` is the
        centre's planar speed (m/s), for :meth:`succeeded`.
        """
        # The kernels read n robots from each argument, and one more speed than forces per robot.
        n = len(qpos)
        if not (
            len(qvel) == len(rows) == n
            and force.ndim == 3
            and len(force) == n
            and velocity.shape == (n, force.shape[1] + 1, force.shape[2])
        ):
            raise ValueError(
                f"qpos, qvel, rows, force and velocity must hold the same robots, and velocity one "
                f"more step than force: got {n}, {len(qvel)}, {len(rows)}, {force.shape} and {velocity.shape}"
            )
        energy = self.energy_meter.rows(force, velocity, self.timestep)
        potential = np.zeros(n) if potential is None else np.asarray(potential, dtype=float)
        return kernels.step_numbers(
            qpos,
            qvel,
            rows,
            energy,
            _per_robot(stiffness, n),
            self._springs,
            self._spring_constants,
            self._reward,
            potential,
        )

    def succeeded(
        self,
        steps: np.ndarray | int,
        error: np.ndarray | float,
        speed: np.ndarray | float,
        success_time: np.ndarray | float,
    ) -> np.ndarray | np.bool_:
        """The task's success test per robot at control steps ``steps`` (:func:`~rollbot_gym.sim.tasks.succeeded`)."""
        task = self.task_type
        return succeeded(steps * self.dt, error, speed, success_time, task.success_radius, task.success_speed)

    def observe(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        rows: np.ndarray,
        remaining: np.ndarray,
        setpoints: np.ndarray | None = None,
        ground: tuple[np.ndarray, ...] | None = None,
        previous: np.ndarray | None = None,
    ) -> np.ndarray:
        """Observations ``(n, size)`` (the env docstring's table); ``remaining`` the fraction of each
        task's duration left, ``(n,)``; ``setpoints`` the servo's, ``(n, nu)`` (read with
        ``observe_setpoints``); ``ground`` the contact points, normals, slopes and modes (read with
        ``observe_terrain``); ``previous`` the robots' last observations, None at a reset (read with
        ``history``)."""
        return self.observer(qpos, qvel, rows, remaining, setpoints, ground, previous)


def _per_robot(stiffness: float | np.ndarray, n: int) -> np.ndarray:
    """A stiffness for all ``n`` robots, or one each, as the compiled pieces read it: ``(1,)`` or ``(n,)``."""
    stiffness = np.asarray(stiffness, dtype=float).reshape(-1)
    if len(stiffness) not in (1, n):
        raise ValueError(f"stiffness must be a number or one per robot ({n}), got {len(stiffness)}")
    return stiffness
