"""The Gymnasium environment of the rolling robot: the loop that ties physics, servo, energy and task."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from rollbot_gym import analytic
from rollbot_gym.config import RENDER_MODES, EnvConfig
from rollbot_gym.energy import BASE_EFFICIENCY, MOTOR_CONSTANT, EnergyMeter
from rollbot_gym.envs.observation import Observer, reference_rows
from rollbot_gym.markers import SceneMarkers
from rollbot_gym.params import RobotParams
from rollbot_gym.rewards import REWARD_TERMS, REWARD_V1, reward_terms
from rollbot_gym.robots import RobotLayout, asset_path, build_model, robot_params
from rollbot_gym.servo import SetpointServo
from rollbot_gym.tasks import make_task

# Domain randomisation: multiplicative ranges around the env's own values (the files' or the ones
# given to the constructor). Friction's gives 0.25-0.6 around the files' 0.3.
RANDOMIZATION = {
    "mass": (0.9, 1.1), "shell_mass": (0.9, 1.1), "spring_stiffness": (0.8, 1.2), "friction": (0.25 / 0.3, 0.6 / 0.3)
}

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
    friction[contact_geoms, 0] *= rng.uniform(*RANDOMIZATION["friction"])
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
    ``reward = reward_tracking + reward_distance + reward_velocity + reward_energy``, each term in
    ``info`` (:mod:`rollbot_gym.rewards`); ``e`` is the centre's distance from the reference
    (``info["tracking_error"]``, m), ``v_ref - v`` the centre's planar velocity error (m/s):

    | Term            | Formula                                  | Weight (default, v1) | Unit of the weight |
    |-----------------|------------------------------------------|----------------------|--------------------|
    | reward_tracking | ``tracking_weight * exp(-(e / s)^2)``    | 1.0                  | per step           |
    | reward_distance | ``-distance_weight * e``                 | 2.0                  | 1/m per step       |
    | reward_velocity | ``-velocity_weight * abs(v_ref - v)``    | 1.0                  | s/m per step       |
    | reward_energy   | ``-energy_weight * info["energy"]``      | 1.0                  | 1/J                |

    ``s`` is the task's kernel width (0.05 m for ``line`` and ``velocity``, 0.25 m for ``goal``):
    the kernel rewards precision but is flat beyond about ``2 s``, so on its own a robot a metre
    off learns nothing about which way to roll. The distance term gives that slope everywhere, and
    the velocity term rewards rolling with the reference before a position error has built up.
    Why these weights: ``baselines/README.md`` compares the designs by training runs. The energy
    is what the ``energy_model`` charged this step: ``"electrical"`` (default: mechanical power
    plus motor copper loss, no regeneration), ``"positive_work"`` or ``"absolute_work"``. Holding
    the masses against gravity costs about 1.3 W whatever the policy does (``baselines/README.md``),
    so at 1/J the energy term is 0.026 per step of holding: it prices wasted motion without
    drowning the tracking terms.

    ## Version history
    - v1: the reward above: a linear distance term and a velocity-error term beside the kernel,
      energy weight 1/J. Observation, action, dynamics and episode end as in v0.
    - v0: first release: ``reward_tracking + reward_energy`` only, ``energy_weight = 10``
      (:data:`rollbot_gym.rewards.REWARD_V0`). Plain PPO learned to hold still on it. Still
      registered; ``RollbotEnv(**REWARD_V0)`` gives the same reward.

    ## Episode end
    Truncated when the task's duration ends (``line``: travel time plus 3 s settling; ``goal``:
    15 s; ``velocity``: 20 s), after ``env.unwrapped.task.horizon_steps = round(duration / dt)``
    control steps whatever ``frame_skip``, ``timestep`` or the ``duration`` option; ``time_remaining``
    reaches 0 on that step. The env keeps this limit itself: the registered IDs add no ``TimeLimit``
    (their ``max_episode_steps`` is None), and ``gym.make(..., max_episode_steps=N)`` adds one that
    may cut episodes short. Terminated if the simulation diverges (non-finite or exploding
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
    | joule_loss          | copper loss F^2 / K_m^2 of the direct-drive motors integrated this step |
    | energy              | what the energy model charged this step: energy_masses + energy_bases   |
    | energy_masses       | the part charged to the four mass motors                                |
    | energy_bases        | the part charged to the spring-base drives (0 without moving bases)     |
    | spring_energy       | energy stored in the springs at the end of the step                     |
    | episode_energy      | running total of ``energy`` this episode                                |
    | is_success          | bool: the task's success test (line: after the travel time, within 1 cm) |
    | physics_error       | str: empty, or what went wrong in the simulation                        |
    | reward_tracking     | kernel term of the reward (see Rewards)                                 |
    | reward_distance     | distance term of the reward (negative)                                  |
    | reward_velocity     | velocity-error term of the reward (negative)                            |
    | reward_energy       | energy term of the reward (negative)                                    |

    ``reset`` returns the same keys except the per-step ones (work, energy, reward terms).

    ## Arguments
    | Argument            | Default          | Meaning                                                   |
    |---------------------|------------------|-----------------------------------------------------------|
    | robot               | ``"nominal"``    | ``"nominal"``, ``"spring"`` or ``"vss"``                  |
    | task                | ``"line"``       | ``"line"``, ``"goal"`` or ``"velocity"`` (:mod:`rollbot_gym.tasks`) |
    | frame_skip          | 10               | physics steps per control step                            |
    | timestep            | None             | physics step, s; None: the file's 2 ms. From 0.0001 to 0.01 (half the contact time constant); ``timestep=0.005, frame_skip=4`` keeps the 20 ms control step at less than half the physics cost (see the README) |
    | energy_model        | ``"electrical"`` | see Rewards                                               |
    | energy_weight, tracking_weight, distance_weight, velocity_weight | :data:`~rollbot_gym.rewards.REWARD_V1` | see Rewards; each ``>= 0`` |
    | motor_constant      | 10.0             | K_m, N/sqrt(W), for the copper loss                       |
    | base_drive          | ``"direct"``     | the VSS spring bases' drive (:mod:`rollbot_gym.energy`): ``"direct"``, motors charged as the mass motors; ``"self_locking"``, a lead screw that holds for free and costs P/eta moving against the load (P = F qdot > 0), -P (1/eta - 2) moving with it; VSS only |
    | base_efficiency     | 0.3              | eta of the ``"self_locking"`` drive, in (0, 0.5)          |
    | spring_stiffness, spring_free_length, spring_base_home, spring_base_mass, shell_radius, shell_mass, mass, mass_home, friction | file values | physical parameters (SI), see :data:`rollbot_gym.robots.OVERRIDES` |
    | randomize           | False            | domain randomisation at every reset, multiplicative around the values above (:data:`RANDOMIZATION`) |
    | reset_noise_scale   | 0.002            | m, uniform noise on the masses' (and bases') initial positions; at most the smallest setpoint half-range (0.1 m, 0.05 m on VSS by default) |
    | render_mode         | None             | ``"rgb_array"``, ``"depth_array"`` or ``"human"`` (``RuntimeError`` where GLFW cannot open a display) |
    | width, height       | 640, 480         | rendered image size, pixels, ``>= 1``                     |
    | camera_name         | ``"track"``      | the camera following the shell; None: the free camera; any other name must be a camera of the model |
    | render_reference    | True             | draw the task (reference path and point, goal, commanded direction) and the shell's trail in ``rgb_array`` and ``human`` renders (:mod:`rollbot_gym.markers`); never in ``depth_array`` |

    Every argument is checked once, at construction (:class:`rollbot_gym.config.EnvConfig`): a
    value of the wrong type raises ``TypeError`` (numbers are never read from strings, ``randomize``
    and ``render_reference`` must be bools), one out of range ``ValueError``, both naming the argument.

    ``shell_radius`` scales, by ``R / 0.29 m``, the shell, its height above the floor, the slide
    joints' ranges, the spokes and the camera's distance. It does **not** scale ``mass_home``,
    ``spring_free_length`` or ``spring_base_home`` (give them too), nor the servo's margins
    (:mod:`rollbot_gym.servo`: 0.02 m to the mass joints' limits, 0.01 m to the bases', 0.02 m
    minimum spring length): below about ``R = 0.18 m`` the default homes leave no setpoint range
    and the constructor raises ``ValueError``.

    Reset options: ``{"goal": (x, y), "duration": T}`` on ``line``, ``{"goal": (x, y)}`` on
    ``goal``, ``{"commands": [(vx, vy), ...]}`` on ``velocity``; goals in metres from the start,
    within 100 m; ``T`` from one control step to 60 s; 1 to 6 commands of at most 1 m/s
    (:mod:`rollbot_gym.tasks`). A key the task does not read raises ``ValueError``. A reset that
    raises changes nothing, and ``step`` then raises ``RuntimeError`` until a reset succeeds.
    """

    metadata = {"render_modes": list(RENDER_MODES)}

    def __init__(
        self,
        robot: str = "nominal",
        task: str = "line",
        frame_skip: int = 10,
        timestep: float | None = None,
        energy_model: str = "electrical",
        energy_weight: float = REWARD_V1["energy_weight"],
        tracking_weight: float = REWARD_V1["tracking_weight"],
        distance_weight: float = REWARD_V1["distance_weight"],
        velocity_weight: float = REWARD_V1["velocity_weight"],
        motor_constant: float = MOTOR_CONSTANT,
        base_drive: str = "direct",
        base_efficiency: float = BASE_EFFICIENCY,
        randomize: bool = False,
        reset_noise_scale: float = 0.002,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str = "track",
        render_reference: bool = True,
        **physical: float,
    ):
        utils.EzPickle.__init__(
            self, robot, task, frame_skip, timestep, energy_model, energy_weight, tracking_weight, distance_weight,
            velocity_weight, motor_constant, base_drive, base_efficiency, randomize, reset_noise_scale, render_mode,
            width, height, camera_name,
            render_reference=render_reference, **physical,
        )
        self.config = config = EnvConfig.from_arguments(
            robot=robot, task=task, frame_skip=frame_skip, timestep=timestep, energy_model=energy_model,
            energy_weight=energy_weight, tracking_weight=tracking_weight, distance_weight=distance_weight,
            velocity_weight=velocity_weight, motor_constant=motor_constant, base_drive=base_drive,
            base_efficiency=base_efficiency, randomize=randomize, reset_noise_scale=reset_noise_scale,
            render_mode=render_mode, width=width, height=height, camera_name=camera_name,
            render_reference=render_reference, physical=physical,
        )
        self.weights = config.weights
        self.energy_meter = EnergyMeter(config.energy_model, config.base_drive, config.base_efficiency,
                                        config.motor_constant)
        self.robot = config.robot
        self.energy_model = config.energy_model
        self.energy_weight = config.weights.energy
        self.tracking_weight = config.weights.tracking
        self.distance_weight = config.weights.distance
        self.velocity_weight = config.weights.velocity
        self.motor_constant = config.motor_constant
        self.base_drive = config.base_drive
        self.base_efficiency = config.base_efficiency
        self.randomize = config.randomize
        self.reset_noise_scale = config.reset_noise_scale
        self.render_reference = config.render_reference
        self._scene_markers = SceneMarkers()
        self._built = build_model(config.robot, config.timestep, **dict(config.physical))
        self.params = robot_params(self._built, config.robot)
        control_step = self._built.opt.timestep * config.frame_skip
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / control_step))}

        MujocoEnv.__init__(
            self, str(asset_path(config.robot)), config.frame_skip, observation_space=None,
            render_mode=config.render_mode, width=config.width, height=config.height, camera_name=config.camera_name,
            # camera_name=None means the free camera; Gymnasium < 1.4 would pick the "track" camera.
            camera_id=-1 if config.camera_name is None else None,
        )
        self.layout = RobotLayout.from_model(self.model)
        self.servo = SetpointServo(self.model, self.params, self.layout)
        config.check_model(self.model, self.servo.span)
        self.task = make_task(config.task, self.dt)
        n_act = len(self.servo.actuators)
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self._force = np.zeros((config.frame_skip, n_act))
        self._velocity = np.zeros((config.frame_skip + 1, n_act))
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
        self._step_refusal = "call reset() before step()"  # why step() must not run now; "" when it may
        self._last_obs = None
        self._reference_rows = None
        # Views into MjData (its buffers never move), read after every physics step.
        self._force_view = self.data.actuator_force[consecutive(self.servo.actuators)]
        self._speed_view = self.data.qvel[consecutive(self.layout.spoke_qvel)]
        warnings = consecutive(np.array(sorted(int(w) for w in _INSTABILITY_WARNINGS)))
        self._warning_view = self.data.warning.number[warnings]

    # -- MujocoEnv hooks --------------------------------------------------------------------------
    def render(self):
        # The markers join the viewer's scene for this frame only: the model, and so the physics, never sees them.
        if self.render_reference and self.render_mode in ("rgb_array", "human"):
            viewer = self.mujoco_renderer._get_viewer(self.render_mode)  # Gymnasium has no public way to the viewer
            for marker in self._scene_markers(self):
                viewer.add_marker(**marker)
        return super().render()

    def _initialize_simulation(self):
        model = self._built
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # All that can refuse the call runs before any state changes: a refused reset changes
        # nothing (not even the generator), and step() refuses to go on until a reset succeeds.
        try:
            options = self.task.check_options(options)
            super(MujocoEnv, self).reset(seed=seed)
        except Exception as exc:
            self._step_refusal = (f"the last reset() failed ({type(exc).__name__}: {exc}) and changed nothing; "
                                  f"call reset() with valid arguments before step()")
            raise
        self._step_refusal = "the last reset() did not finish; call reset() before step()"  # until it has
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
        self._step_refusal = ""
        error, _, _ = self._tracking()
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
        if self._step_refusal:
            raise RuntimeError(self._step_refusal)
        if self._physics_error:
            raise RuntimeError(f"the episode ended with a physics error ({self._physics_error}); call reset()")
        action = self._checked_action(action)
        self._setpoint = self.servo.setpoints(action)
        self._command()
        self._simulate()
        self._step += 1
        self._physics_error = self._check_physics()

        if self._physics_error:
            work_net = work_positive = joule_loss = energy_masses = energy_bases = charged = 0.0
            obs, error, success, spring_energy = self._last_obs.copy(), float("nan"), False, float("nan")
            rewards = dict.fromkeys(REWARD_TERMS, 0.0)
        else:
            energy = self.energy_meter(self._force, self._velocity, self.model.opt.timestep)
            work_net, work_positive = float(energy.work_net), float(energy.work_positive)
            joule_loss, energy_masses, energy_bases = float(energy.joule_loss), float(energy.masses), float(energy.bases)
            charged = energy_masses + energy_bases
            obs = self._get_obs()
            error, velocity, velocity_error = self._tracking()
            rewards = {name: float(value) for name, value in reward_terms(
                error, velocity_error, charged, self.task.tracking_scale, self.weights).items()}
            success = bool(self.task.success(self._step, error, velocity))
            spring_energy = self._spring_energy()
        self._last_obs = obs
        self._episode_energy += charged
        info = {
            "tracking_error": error,
            "actuator_force": self._force[-1].copy(),
            "work_net": work_net,
            "work_positive": work_positive,
            "joule_loss": joule_loss,
            "energy": charged,
            "energy_masses": energy_masses,
            "energy_bases": energy_bases,
            "spring_energy": spring_energy,
            "episode_energy": self._episode_energy,
            "is_success": success,
            "physics_error": self._physics_error,
            **rewards,
        }
        terminated = bool(self._physics_error)
        truncated = not terminated and self._step >= self._horizon
        if self.render_mode == "human":
            self.render()
        return obs, sum(rewards.values()), terminated, truncated, info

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

    def _tracking(self) -> tuple[float, np.ndarray, float]:
        """The centre's distance from the reference point (m), its planar velocity and the norm of
        its velocity error ``v_ref - v`` (m/s)."""
        row = self._reference_row()
        error = self.data.qpos[0:2] - row[0]
        velocity = self.data.qvel[0:2].copy()
        velocity_error = row[1] - velocity
        return math.sqrt(error @ error), velocity, math.sqrt(velocity_error @ velocity_error)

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
