"""The Gymnasium environment of the rolling robot: the loop that ties physics, servo, energy and task."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from rollbot_gym import analytic
from rollbot_gym.energy import ENERGY_MODELS, MOTOR_CONSTANT, step_energy
from rollbot_gym.envs.observation import Observer, reference_rows
from rollbot_gym.params import RobotParams
from rollbot_gym.robots import OVERRIDES, ROBOTS, RobotLayout, asset_path, build_model, robot_params
from rollbot_gym.servo import SetpointServo
from rollbot_gym.tasks import TASKS, make_task

# Domain randomisation: multiplicative ranges on the nominal values, friction drawn directly.
RANDOMIZATION = {"mass": (0.9, 1.1), "shell_mass": (0.9, 1.1), "spring_stiffness": (0.8, 1.2), "friction": (0.25, 0.6)}

# Divergence: a state past these bounds ends the episode with info["physics_error"].
_MAX_ANGULAR_SPEED = 50.0  # rad/s
_MAX_SPOKE_SPEED = 20.0  # m/s
_INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)


def _state_tests(qpos: np.ndarray, qvel: np.ndarray, layout: RobotLayout, shell_radius: float):
    """The divergence tests of states ``(..., nq)``, ``(..., nv)``: ``(value, passed)`` per test
    of :func:`diverged`, in its order. Comparisons are written so that NaN fails them."""
    omega = qvel[..., layout.shell_angular_velocity]
    omega = np.sqrt((omega * omega).sum(axis=-1))
    spoke_speed = np.abs(qvel[..., layout.spoke_qvel]).max(axis=-1)
    height = qpos[..., 2] * (1.0 / shell_radius)
    return (
        (omega, omega < _MAX_ANGULAR_SPEED),
        (spoke_speed, spoke_speed < _MAX_SPOKE_SPEED),
        (height, (0.9 < height) & (height < 1.5)),
        (None, np.isfinite(qpos).all(axis=-1)),
    )


def diverged(qpos: np.ndarray, qvel: np.ndarray, layout: RobotLayout, shell_radius: float) -> np.ndarray:
    """Whether each state has diverged, ``(...)`` bools: the shell's angular speed past
    :data:`_MAX_ANGULAR_SPEED`, a spoke speed past :data:`_MAX_SPOKE_SPEED`, the shell centre
    outside 0.9-1.5 radii above the floor, or a non-finite position. :func:`divergence` says which."""
    (_, spinning), (_, sliding), (_, on_floor), (_, finite) = _state_tests(qpos, qvel, layout, shell_radius)
    return ~(spinning & sliding & on_floor & finite)


def divergence(qpos: np.ndarray, qvel: np.ndarray, layout: RobotLayout, shell_radius: float, time: float) -> str:
    """What is wrong with one robot's state (see :func:`diverged`), or ``""`` if nothing is."""
    (omega, spinning), (spoke_speed, sliding), (height, on_floor), (_, finite) = _state_tests(
        qpos, qvel, layout, shell_radius
    )
    if not spinning:
        return f"shell angular speed {omega:.4g} rad/s exceeds {_MAX_ANGULAR_SPEED} rad/s at t={time:.3f} s"
    if not sliding:
        return f"spoke speed {spoke_speed:.4g} m/s exceeds {_MAX_SPOKE_SPEED} m/s at t={time:.3f} s"
    if not on_floor:
        return f"shell centre at {height:.4g} R above the floor at t={time:.3f} s: it left or sank into the floor"
    if not finite:
        return f"non-finite state at t={time:.3f} s"
    return ""


RANDOMIZED_FIELDS = ("body_mass", "body_inertia", "geom_friction", "tendon_stiffness")


def randomized_fields(
    rng: np.random.Generator, nominal: dict[str, np.ndarray], layout: RobotLayout, contact_geoms: np.ndarray
) -> dict[str, np.ndarray]:
    """New values of :data:`RANDOMIZED_FIELDS`, drawn from :data:`RANDOMIZATION` around ``nominal``."""
    scale = np.ones(len(nominal["body_mass"]))
    scale[layout.mass_bodies] = rng.uniform(*RANDOMIZATION["mass"], 4)
    scale[layout.shell_body] = rng.uniform(*RANDOMIZATION["shell_mass"])
    friction = nominal["geom_friction"].copy()
    friction[contact_geoms, 0] = rng.uniform(*RANDOMIZATION["friction"])
    return {
        "body_mass": nominal["body_mass"] * scale,
        "body_inertia": nominal["body_inertia"] * scale[:, None],
        "geom_friction": friction,
        "tendon_stiffness": nominal["tendon_stiffness"] * rng.uniform(*RANDOMIZATION["spring_stiffness"]),
    }


def draw_initial_state(rng: np.random.Generator, qpos: np.ndarray, layout: RobotLayout, noise_scale: float) -> None:
    """Turn a home ``qpos`` into a random initial state, in place: a uniformly random orientation
    (any orientation is an equilibrium with the masses at home, since the spokes sum to zero) and
    uniform noise of ``noise_scale`` on the masses' (and spring bases') positions."""
    quat = rng.normal(size=4)
    qpos[layout.shell_quat] = quat / np.linalg.norm(quat)
    joints = layout.spoke_qpos
    qpos[joints] += rng.uniform(-noise_scale, noise_scale, len(joints))


def stored_spring_energy(
    params: RobotParams, layout: RobotLayout, qpos: np.ndarray, stiffness: float | np.ndarray
) -> np.ndarray:
    """Energy stored in the four springs, ``(...)`` for ``qpos`` of shape ``(..., nq)``.

    ``stiffness`` is the springs' actual stiffness (randomised or not), scalar or ``(...)``; zero
    on the nominal robot.
    """
    if not params.has_springs:
        return np.zeros(qpos.shape[:-1])
    base = qpos[..., layout.base_qpos] if layout.base_qpos.size else params.spring_base_home
    stiffness = np.asarray(stiffness, dtype=float)[..., None]
    return analytic.spring_energy(qpos[..., layout.mass_qpos], base, stiffness, params.spring_free_length).sum(axis=-1)


def tracking_reward(error: np.ndarray, scale: float, weight: float) -> np.ndarray:
    """``weight * exp(-(error / scale)^2)``: the tracking term of the reward."""
    return weight * np.exp(-((error / scale) ** 2))


def consecutive(index: np.ndarray) -> slice:
    """The slice of an index of consecutive addresses (the robots' layout), which gives views."""
    if not np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        raise ValueError(f"expected consecutive addresses, got {index}")
    return slice(int(index[0]), int(index[0]) + len(index))


def instability(warning_counts: np.ndarray, time: float, warnings=_INSTABILITY_WARNINGS) -> str:
    """What MuJoCo's ``warnings`` say, from an ``MjData.warning.number``, or ``""`` if none rose."""
    names = [w.name for w in warnings if warning_counts[w] > 0]
    return f"MuJoCo reported {', '.join(names)} (simulation unstable) by t={time:.3f} s" if names else ""


class RollbotEnv(MujocoEnv, utils.EzPickle):
    """A spherical shell rolled by four masses sliding on a tetrahedral frame (report ch. 3, 5).

    ## Description
    MuJoCo integrates the robot of ``envs_assets/<robot>.xml``: a 0.29 m, 5 kg thin shell on the
    floor with four 1 kg masses on spokes (eq. 3.3); on ``"spring"`` a spring of stiffness ``k``
    in parallel with each mass actuator (eq. 3.19); on ``"vss"`` the spring bases are actuated
    too (eqs. 3.20-3.22). Moving the masses shifts the centre of mass and the shell rolls toward
    it. The agent commands setpoints of the masses (and spring bases); an inner PD loop with
    model feed-forward tracks them (:mod:`rollbot_gym.servo`). The reward trades tracking of the
    task's reference against the energy the actuators draw (:mod:`rollbot_gym.energy`).

    ## Action space
    ``Box(-1, 1, (4,), float32)`` on ``"nominal"`` and ``"spring"``, ``(8,)`` on ``"vss"``. Each
    element maps affinely onto a setpoint along its spoke, ``q_set = home + span * a``:

    | Num | Action                      | a = -1   | a = 0 (home) | a = +1  | Unit |
    |-----|-----------------------------|----------|--------------|---------|------|
    | 0-3 | setpoint of masses 1-4      | 0.04     | 0.14         | 0.24    | m    |
    | 4-7 | setpoint of spring bases 1-4 (VSS) | 0.02 | 0.07      | 0.12    | m    |

    (values for the default parameters; ``env.unwrapped.servo.setpoint_low/high`` give them for
    any). A spring-base setpoint is kept ``0.02 m`` below its mass's setpoint. Actions outside
    ``[-1, 1]`` are clipped; an action of the wrong shape, or containing NaN or inf, raises
    ``ValueError`` and never reaches the physics.

    Actuators: linear motors, force limit +-50 N, ideal transmission; inner loop
    ``F = F_model + kp (q_set - q) - kv qdot`` with ``kp = 1000 N/m, kv = 63 N s/m`` (masses) and
    ``kp = 500 N/m, kv = 10 N s/m`` (spring bases), in the MJCF.

    ## Observation space
    ``Box(-inf, inf, (n,), float64)``, ``n = 33`` (nominal, spring) or ``41`` (VSS) on ``line`` and
    ``velocity``; 9 fewer on ``goal``, whose reference is a fixed point (no acceleration, no
    preview). Vectors are
    expressed in the shell frame {C}, so the observation does not depend on the world heading;
    ``observation_structure`` gives the slices.

    | Block                   | Size | Meaning                                                    | Scale      |
    |-------------------------|------|------------------------------------------------------------|------------|
    | gravity                 | 3    | unit vector of gravity in {C} (the shell's tilt)           | 1          |
    | angular_velocity        | 3    | shell angular velocity in {C}                              | 1 rad/s    |
    | centre_velocity         | 3    | shell centre velocity in {C}                               | 0.2 m/s    |
    | mass_position           | 4    | (q - home) / span of the masses                            | span       |
    | mass_velocity           | 4    | qdot of the masses                                         | 0.5 m/s    |
    | spring_base_position    | 4    | (q_s - home) / span (VSS only)                             | span       |
    | spring_base_velocity    | 4    | qdot_s (VSS only)                                          | 0.5 m/s    |
    | position_error          | 3    | p_ref - p of the centre, in {C}                            | 0.5 m      |
    | velocity_error          | 3    | v_ref - v of the centre, in {C}                            | 0.2 m/s    |
    | reference_acceleration  | 3    | a_ref, in {C} (not on ``goal``)                            | 0.1 m/s^2  |
    | preview                 | 6    | p_ref(t + 0.5 s) - p and p_ref(t + 1 s) - p, in {C} (not on ``goal``) | 0.5 m |
    | time_remaining          | 1    | fraction of the task's duration left                       | 1          |

    ## Rewards
    ``reward = reward_tracking + reward_energy``, both in ``info``:

    - ``reward_tracking = tracking_weight * exp(-(e / s)^2)``, ``e`` the centre's distance from
      the reference (``info["tracking_error"]``), ``s`` the task's kernel width (0.05 m for
      ``line`` and ``velocity``, 0.25 m for ``goal``);
    - ``reward_energy = -energy_weight * info["energy"]``, the energy (J) the ``energy_model``
      charged this step: ``"electrical"`` (default: mechanical power plus motor copper loss,
      no regeneration), ``"positive_work"`` or ``"absolute_work"``.

    ## Episode end
    Truncated when the task's duration ends (``line``: travel time plus 3 s settling; ``goal``:
    15 s; ``velocity``: 20 s). Terminated if the simulation diverges (non-finite or exploding
    state, MuJoCo instability warning, the shell leaving the floor): ``info["physics_error"]``
    then says what happened and the observation is the last valid one.

    ## Info
    Every step (J, N, m; floats unless said):

    | Key                 | Meaning                                                                 |
    |---------------------|-------------------------------------------------------------------------|
    | tracking_error      | distance of the centre from the reference point, m                      |
    | actuator_force      | array, N: force of each actuator in action order, last physics step     |
    | work_net            | signed mechanical work of all actuators this step                       |
    | work_positive       | sum over actuators and physics steps of max(F qdot, 0) dt               |
    | joule_loss          | motor copper loss F^2 / K_m^2 integrated this step                      |
    | energy              | what the energy model charged this step                                 |
    | spring_energy       | energy stored in the springs at the end of the step                     |
    | episode_energy      | running total of ``energy`` this episode                                |
    | is_success          | bool: the task's success test (line: after the travel time, within 1 cm) |
    | physics_error       | str: empty, or what went wrong in the simulation                        |
    | reward_tracking     | tracking term of the reward                                             |
    | reward_energy       | energy term of the reward (negative)                                    |

    ``reset`` returns the same keys except the per-step ones (work, energy, reward terms).

    ## Arguments
    | Argument            | Default          | Meaning                                                   |
    |---------------------|------------------|-----------------------------------------------------------|
    | robot               | ``"nominal"``    | ``"nominal"``, ``"spring"`` or ``"vss"``                  |
    | task                | ``"line"``       | ``"line"``, ``"goal"`` or ``"velocity"`` (:mod:`rollbot_gym.tasks`) |
    | frame_skip          | 10               | physics steps per control step                            |
    | timestep            | None             | physics step, s; None: the file's 2 ms. At most 0.01 (half the contact time constant); ``timestep=0.005, frame_skip=4`` keeps the 20 ms control step at less than half the physics cost (see the README) |
    | energy_model        | ``"electrical"`` | see Rewards                                               |
    | energy_weight       | 10.0             | 1/J                                                       |
    | tracking_weight     | 1.0              |                                                           |
    | motor_constant      | 10.0             | K_m, N/sqrt(W), for the copper loss                       |
    | spring_stiffness, spring_free_length, spring_base_home, spring_base_mass, shell_radius, shell_mass, mass, mass_home, friction | file values | physical parameters (SI), see :data:`rollbot_gym.robots.OVERRIDES` |
    | randomize           | False            | domain randomisation at every reset (:data:`RANDOMIZATION`) |
    | reset_noise_scale   | 0.002            | m, uniform noise on the masses' initial positions         |
    | render_mode         | None             | ``"rgb_array"``, ``"depth_array"`` or ``"human"``         |
    | width, height       | 640, 480         | rendered image size                                       |
    | camera_name         | ``"track"``      | the camera following the shell                            |

    Reset options: ``{"goal": (x, y), "duration": T}`` on ``line``, ``{"goal": (x, y)}`` on
    ``goal``, ``{"commands": [(vx, vy), ...]}`` on ``velocity``; goals in metres from the start.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"]}

    def __init__(
        self,
        robot: str = "nominal",
        task: str = "line",
        frame_skip: int = 10,
        timestep: float | None = None,
        energy_model: str = "electrical",
        energy_weight: float = 10.0,
        tracking_weight: float = 1.0,
        motor_constant: float = MOTOR_CONSTANT,
        randomize: bool = False,
        reset_noise_scale: float = 0.002,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str = "track",
        **physical: float,
    ):
        utils.EzPickle.__init__(
            self, robot, task, frame_skip, timestep, energy_model, energy_weight, tracking_weight, motor_constant,
            randomize, reset_noise_scale, render_mode, width, height, camera_name, **physical,
        )
        if robot not in ROBOTS:
            raise ValueError(f"unknown robot {robot!r}; expected one of {ROBOTS}")
        if task not in TASKS:
            raise ValueError(f"unknown task {task!r}; expected one of {TASKS}")
        if energy_model not in ENERGY_MODELS:
            raise ValueError(f"unknown energy_model {energy_model!r}; expected one of {ENERGY_MODELS}")
        if not isinstance(frame_skip, (int, np.integer)) or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        for name, value in (("energy_weight", energy_weight), ("tracking_weight", tracking_weight),
                            ("reset_noise_scale", reset_noise_scale)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if not np.isfinite(motor_constant) or motor_constant <= 0:
            raise ValueError(f"motor_constant must be a finite number > 0, got {motor_constant!r}")
        unknown = set(physical) - set(OVERRIDES)
        if unknown:
            raise TypeError(f"unexpected arguments {sorted(unknown)}; physical parameters are {sorted(OVERRIDES)}")

        self.robot = robot
        self.energy_model = energy_model
        self.energy_weight = float(energy_weight)
        self.tracking_weight = float(tracking_weight)
        self.motor_constant = float(motor_constant)
        self.randomize = bool(randomize)
        self.reset_noise_scale = float(reset_noise_scale)
        self._built = build_model(robot, timestep, **physical)
        self.params = robot_params(self._built, robot)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / (self._built.opt.timestep * frame_skip)))}

        MujocoEnv.__init__(
            self, str(asset_path(robot)), frame_skip, observation_space=None, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name,
            # camera_name=None means the free camera; Gymnasium < 1.4 would pick the "track" camera.
            camera_id=-1 if camera_name is None else None,
        )
        self.layout = RobotLayout.from_model(self.model)
        self.servo = SetpointServo(self.model, self.params, self.layout)
        self.task = make_task(task, self.dt)
        n_act = len(self.servo.actuators)
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self._force = np.zeros((frame_skip, n_act))
        self._velocity = np.zeros((frame_skip + 1, n_act))
        self._nominal = {name: getattr(self.model, name).copy() for name in RANDOMIZED_FIELDS}
        self._contact_geoms = np.array([self.model.geom("shell").id, self.model.geom("floor").id])
        self.observer = Observer(
            self.layout, self.servo.home, self.servo.span, self.task.moving_reference, len(self.task.preview_steps)
        )
        self.observation_structure = self.observer.blocks
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.observer.size,), dtype=np.float64)
        self._step = 0
        self._episode_energy = 0.0
        self._physics_error = ""
        self._last_obs = None
        self._reference_rows = None
        # Views into MjData (its buffers never move), read after every physics step.
        self._force_view = self.data.actuator_force[consecutive(self.servo.actuators)]
        self._speed_view = self.data.qvel[consecutive(self.layout.spoke_qvel)]
        warnings = consecutive(np.array(sorted(int(w) for w in _INSTABILITY_WARNINGS)))
        self._warning_view = self.data.warning.number[warnings]

    # -- MujocoEnv hooks --------------------------------------------------------------------------
    def _initialize_simulation(self):
        model = self._built
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super(MujocoEnv, self).reset(seed=seed)
        if self.randomize:  # first: mj_setConst overwrites the state with qpos0
            self._randomize_physics()
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        rng = self.np_random
        # The task first: every robot then draws the same task from the same seed.
        self.task.reset(rng, self.data.qpos[0:2].copy(), options)
        self._reference_rows = reference_rows(self.task.reference, self.task.moving_reference, self.task.preview_steps)
        draw_initial_state(rng, self.data.qpos, self.layout, self.reset_noise_scale)
        mujoco.mj_forward(self.model, self.data)
        self._horizon = self.task.horizon_steps
        self._setpoint = self.servo.home.copy()
        self._command()
        mujoco.mj_forward(self.model, self.data)  # forces and accelerations under the first command
        self._step = 0
        self._episode_energy = 0.0
        self._physics_error = ""
        obs = self._get_obs()
        self._last_obs = obs
        error, _ = self._tracking()
        info = {
            "tracking_error": error,
            "actuator_force": self.data.actuator_force[self.servo.actuators].copy(),
            "spring_energy": self._spring_energy(),
            "episode_energy": 0.0,
            "is_success": False,
            "physics_error": "",
        }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        if self._physics_error:
            raise RuntimeError(f"the episode ended with a physics error ({self._physics_error}); call reset()")
        action = self._checked_action(action)
        self._setpoint = self.servo.setpoints(action)
        self._command()
        self._simulate()
        self._step += 1
        self._physics_error = self._check_physics()

        if self._physics_error:
            work_net = work_positive = joule_loss = charged = reward_tracking = 0.0
            obs, error, success, spring_energy = self._last_obs.copy(), float("nan"), False, float("nan")
        else:
            energy = step_energy(self._force, self._velocity, self.model.opt.timestep, self.motor_constant)
            work_net, work_positive = float(energy.work_net), float(energy.work_positive)
            joule_loss = float(energy.joule_loss)
            charged = float(energy.charged(self.energy_model))
            obs = self._get_obs()
            error, velocity = self._tracking()
            reward_tracking = float(tracking_reward(error, self.task.tracking_scale, self.tracking_weight))
            success = bool(self.task.success(self._step, error, velocity))
            spring_energy = self._spring_energy()
        self._last_obs = obs
        self._episode_energy += charged
        reward_energy = -self.energy_weight * charged
        info = {
            "tracking_error": error,
            "actuator_force": self._force[-1].copy(),
            "work_net": work_net,
            "work_positive": work_positive,
            "joule_loss": joule_loss,
            "energy": charged,
            "spring_energy": spring_energy,
            "episode_energy": self._episode_energy,
            "is_success": success,
            "physics_error": self._physics_error,
            "reward_tracking": reward_tracking,
            "reward_energy": reward_energy,
        }
        terminated = bool(self._physics_error)
        truncated = not terminated and self._step >= self._horizon
        if self.render_mode == "human":
            self.render()
        return obs, reward_tracking + reward_energy, terminated, truncated, info

    # -- the loop's parts ---------------------------------------------------------------------------
    def _checked_action(self, action) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action must be finite, got {action} (NaN or inf)")
        return action.clip(-1.0, 1.0)

    def _simulate(self) -> None:
        """Run the control step's physics steps, recording each one's forces and speeds."""
        model, data, force, speed = self.model, self.data, self._force_view, self._speed_view
        self._velocity[0] = speed
        for k in range(self.frame_skip):
            mujoco.mj_step(model, data)
            self._force[k] = force
            self._velocity[k + 1] = speed

    def _command(self) -> None:
        data = self.data
        data.ctrl[self.servo.actuators] = self.servo.ctrl(self._setpoint, data.qpos, data.qvel, data.qacc)

    def _check_physics(self) -> str:
        data = self.data
        if self._warning_view.any():
            return instability(data.warning.number, data.time)
        if diverged(data.qpos, data.qvel, self.layout, self.params.shell_radius):
            return divergence(data.qpos, data.qvel, self.layout, self.params.shell_radius, data.time)
        return ""

    def _reference_row(self) -> np.ndarray:
        """The reference rows (see :func:`~rollbot_gym.envs.observation.reference_rows`) at this step."""
        return self._reference_rows[min(self._step, len(self._reference_rows) - 1)]

    def _tracking(self):
        error = self.data.qpos[0:2] - self._reference_row()[0]
        return math.sqrt(error @ error), self.data.qvel[0:2].copy()

    def _spring_energy(self) -> float:
        stiffness = self.model.tendon_stiffness[0] if self.model.ntendon else 0.0
        return float(stored_spring_energy(self.params, self.layout, self.data.qpos, stiffness))

    def _get_obs(self) -> np.ndarray:
        remaining = max(0.0, 1.0 - self._step / self._horizon)
        return self.observer(self.data.qpos, self.data.qvel, self._reference_row(), remaining)

    def _randomize_physics(self) -> None:
        """Draw masses, friction and stiffness from :data:`RANDOMIZATION` (the servo keeps nominal values)."""
        for name, value in self.randomized_fields(self.np_random).items():
            getattr(self.model, name)[:] = value
        mujoco.mj_setConst(self.model, self.data)

    def randomized_fields(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """A draw of the randomised model fields (:data:`RANDOMIZED_FIELDS`) around this env's
        nominal model, from ``rng``; the batched env draws each robot's with this too."""
        return randomized_fields(rng, self._nominal, self.layout, self._contact_geoms)

    # -- conveniences ----------------------------------------------------------------------------------
    @property
    def setpoint(self) -> np.ndarray:
        """The setpoints (m) the servo is tracking, in action order."""
        return self._setpoint.copy()

    def reference(self) -> dict[str, Any]:
        """The task's reference at the current step: position, velocity, acceleration (world, m)."""
        p, v, a = self.task.reference.at(self._step)
        return {"position": p.copy(), "velocity": v.copy(), "acceleration": a.copy()}
