"""The Gymnasium environment of one rolling robot: a loop over :class:`~rollbot_gym.sim.core.RobotCore`.

The core holds the model and every piece of the control step (servo, divergence, energy,
reward, observation) on batch-shaped arrays; this env owns one ``MjData``, the episode's task and
counters, rendering, and calls the core with a batch of one (views of ``MjData``'s arrays).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from rollbot_gym.envs.ground_scene import GroundScene
from rollbot_gym.envs.markers import SceneMarkers
from rollbot_gym.model.robots import asset_path
from rollbot_gym.sim.config import DEFAULTS, RENDER_MODES, EnvConfig
from rollbot_gym.sim.core import (
    FAILED_STEP_FIELDS,
    INSTABILITY_WARNINGS,
    SHARED_ATTRIBUTES,
    RobotCore,
    consecutive,
    instability,
)
from rollbot_gym.sim.kernels import STEP_FIELDS
from rollbot_gym.sim.observation import reference_rows
from rollbot_gym.sim.terrain import N_MODES, Ground, stack

if TYPE_CHECKING:
    from rollbot_gym.model.params import RobotParams
    from rollbot_gym.model.robots import RobotLayout
    from rollbot_gym.sim.energy import EnergyMeter
    from rollbot_gym.sim.observation import Observer
    from rollbot_gym.sim.rewards import RewardWeights
    from rollbot_gym.sim.servo import SetpointServo
    from rollbot_gym.sim.terrain import TerrainConfig

_D = DEFAULTS


class RollbotEnv(MujocoEnv, utils.EzPickle):
    """A spherical shell rolled by four masses sliding on a tetrahedral frame (report ch. 3, 5).

    ## Description
    MuJoCo integrates the robot of ``envs_assets/<robot>.xml``: a 0.29 m, 5 kg thin shell on the
    floor with four 1 kg masses on spokes (eq. 3.3); on ``"spring"`` a spring of stiffness ``k``
    in parallel with each mass actuator (eq. 3.19); on ``"vss"`` the spring bases are actuated
    too (eqs. 3.20-3.22). Moving the masses shifts the centre of mass and the shell rolls toward
    it. The agent commands setpoints of the masses (and spring bases); an inner PD loop with
    model feed-forward tracks them (:mod:`rollbot_gym.sim.servo`). The reward trades tracking of the
    task's reference against the energy the actuators draw (:mod:`rollbot_gym.sim.energy`). On
    terrain (``grade_deg``, ``roughness``; the ``Rollbot*Terrain`` IDs) the floor is an inclined plane
    with a fractal relief, drawn per episode (:mod:`rollbot_gym.sim.terrain`); the task's reference
    follows the ground: its ``(x, y)`` is the task's, on the world's horizontal map, its height the
    ground's, and tracking is measured on that map.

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
    | setpoint                | 4/8  | (q_set - home) / span of the setpoints the servo tracks (only with ``observe_setpoints``) | span |
    | terrain                 | 30   | privileged, only with ``observe_terrain``: the ground's normal at the contact and its mean plane's, then 8 ground points 0.25 m around the contact, each from it, in {C} | 1, 0.25 m |

    Without ``observe_terrain`` the observation holds what the robot senses: its shell's tilt
    (``gravity``) does not show the grade under it, which a policy must infer from how it moves.

    ## Rewards
    ``reward = reward_tracking + reward_distance + reward_velocity + reward_energy``, each term in
    ``info`` (:mod:`rollbot_gym.sim.rewards`); ``e`` is the centre's distance from the reference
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
    Why these weights: ``docs/results/learning.md`` compares the designs by training runs. The energy
    is what the ``energy_model`` charged this step: ``"electrical"`` (default: mechanical power
    plus motor copper loss, no regeneration), ``"positive_work"`` or ``"absolute_work"``. Holding
    the masses against gravity costs about 1.3 W whatever the policy does (``docs/results/energy.md``),
    so at 1/J the energy term is 0.026 per step of holding: it prices wasted motion without
    drowning the tracking terms.

    ## Starting state
    Every reset puts the shell at rest on the floor at the origin, in a uniformly random
    orientation (any orientation is an equilibrium with the masses at home, since the spokes sum to
    zero; on a grade it is not, and the robot starts to roll down), with the masses (and spring
    bases) at home plus uniform noise of ``reset_noise_scale`` on each. On terrain the ground is drawn
    last (so a flat ID's draws are as they were): its grade, uphill direction and relief. The task is drawn from the same seed (:mod:`rollbot_gym.sim.tasks`): on ``line`` a
    goal 0.5-1.2 m away in a random direction, reached in 8-15 s; on ``goal`` a point 0.3-1.0 m
    away; on ``velocity`` a planar velocity command of 0-0.2 m/s, changing every 4 s. With
    ``randomize=True`` the physical parameters are drawn first. Reset options fix the task
    (end of Arguments).

    ## Version history
    - Terrain IDs (``RollbotNominalTerrain-v0``, ``RollbotVSSLockingTerrain-v0``), v0: the v1 reward on
      ground drawn from :data:`rollbot_gym.TERRAIN_KWARGS` (a grade of 0-3 degrees uphill in a random
      direction, a relief of 0-3 mm RMS at a 1 m wavelength), the nominal robot and the
      recommended one (RollbotVSSLocking-v2's). ``info["potential_energy"]`` joined every ID then; no
      other ID changed.
    - v1: the reward above: a linear distance term and a velocity-error term beside the kernel,
      energy weight 1/J. Observation, action, dynamics and episode end as in v0.
    - v0: first release: ``reward_tracking + reward_energy`` only, ``energy_weight = 10``
      (:data:`rollbot_gym.sim.rewards.REWARD_V0`). Plain PPO learned to hold still on it. Still
      registered; ``RollbotEnv(**REWARD_V0)`` gives the same reward.

    ``RollbotVSSLocking`` is a configuration of the VSS robot, versioned apart, both on the v1
    reward (:data:`rollbot_gym.LOCKING_VERSIONS`): v2 has 1600 N/m springs, the energy study's pick
    once the controller held on the randomised robot; v1 has 400 N/m, the first study's pick.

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
    | potential_energy    | gravitational potential energy gained since the reset (J; a grade's lift)|
    | episode_energy      | running total of ``energy`` this episode                                |
    | is_success          | bool: the task's success test (line: after the travel time, within 1 cm) |
    | physics_error       | str, only on the step whose simulation failed: what went wrong          |
    | reward_tracking     | kernel term of the reward (see Rewards)                                 |
    | reward_distance     | distance term of the reward (negative)                                  |
    | reward_velocity     | velocity-error term of the reward (negative)                            |
    | reward_energy       | energy term of the reward (negative)                                    |

    ``reset`` returns the same keys except the per-step ones (work, energy, reward terms) and
    ``physics_error``. Every key but ``physics_error`` holds a number (or numbers): a string in every
    ``info`` breaks consumers that turn infos into tensors (TorchRL's batched envs), and a vector
    env's ``info["_physics_error"]`` marks the robots that failed.

    ## Arguments
    | Argument            | Default          | Meaning                                                   |
    |---------------------|------------------|-----------------------------------------------------------|
    | robot               | ``"nominal"``    | ``"nominal"``, ``"spring"`` or ``"vss"``                  |
    | task                | ``"line"``       | ``"line"``, ``"goal"`` or ``"velocity"`` (:mod:`rollbot_gym.sim.tasks`) |
    | frame_skip          | 10               | physics steps per control step                            |
    | timestep            | None             | physics step, s; None: the file's 2 ms. From 0.0001 to 0.01 (half the contact time constant); ``timestep=0.005, frame_skip=4`` keeps the 20 ms control step at less than half the physics cost (``docs/results/speed.md``) |
    | energy_model        | ``"electrical"`` | see Rewards                                               |
    | energy_weight, tracking_weight, distance_weight, velocity_weight | :data:`~rollbot_gym.sim.rewards.REWARD_V1` | see Rewards; each ``>= 0`` |
    | motor_constant      | 10.0             | K_m, N/sqrt(W), for the copper loss                       |
    | base_drive          | ``"direct"``     | the VSS spring bases' drive (:mod:`rollbot_gym.sim.energy`): ``"direct"``, motors charged as the mass motors; ``"self_locking"``, a lead screw that holds for free and costs P/eta moving against the load (P = F qdot > 0), -P (1/eta - 2) moving with it; VSS only |
    | base_efficiency     | 0.3              | eta of the ``"self_locking"`` drive, in (0, 0.5)          |
    | base_action         | ``"position"``   | what a spring-base action sets (VSS only): ``"position"``, ``q_s = home + span * a``; ``"extension"``, the spring's extension from its mass's setpoint, ``q_s = q_set - l_s - span_x * a`` with ``span_x = 2 m g / k`` (:mod:`rollbot_gym.sim.servo`) |
    | spring_stiffness, spring_free_length, spring_base_home, spring_base_mass, shell_radius, shell_mass, mass, mass_home, friction | file values | physical parameters (SI), see :data:`rollbot_gym.model.robots.OVERRIDES` |
    | observe_setpoints   | False            | add the servo's setpoints as the last observation block: beside the positions they show the servo's lag under load, which tells a policy the robot's true masses and stiffness as a real robot's would |
    | randomize           | False            | domain randomisation at every reset, multiplicative around the values above (:data:`rollbot_gym.sim.core.RANDOMIZATION`) |
    | reset_noise_scale   | 0.002            | m, uniform noise on the masses' (and bases') initial positions; at most the smallest setpoint half-range (0.1 m, 0.05 m on VSS by default) |
    | render_mode         | None             | ``"rgb_array"``, ``"depth_array"`` or ``"human"`` (``RuntimeError`` where GLFW cannot open a display) |
    | width, height       | 640, 480         | rendered image size, pixels, ``>= 1``                     |
    | camera_name         | ``"track"``      | the camera following the shell; None: the free camera; any other name must be a camera of the model |
    | render_reference    | True             | draw the task (reference path and point, goal, commanded direction) and the shell's trail in ``rgb_array`` and ``human`` renders (:mod:`rollbot_gym.envs.markers`); never in ``depth_array`` |
    | grade_deg           | 0.0              | the ground's grade, degrees: a number, or ``(low, high)`` drawn uniformly per episode; 0 to 15 (:mod:`rollbot_gym.sim.terrain`) |
    | uphill_deg          | None             | the azimuth the ground rises along, degrees from the world's x axis; None: drawn uniformly per episode |
    | roughness           | 0.0              | RMS height of the relief, m: a number or ``(low, high)``; its curvature must stay below the shell's (about 6 mm at the default wavelength) |
    | roughness_wavelength | 1.0             | the relief's longest wavelength, m (three octaves down from it) |
    | observe_terrain     | False            | add the privileged ``terrain`` block (Observation space): for critics and studies, not for deployed policies |

    Every argument is checked once, at construction (:class:`rollbot_gym.sim.config.EnvConfig`): a
    value of the wrong type raises ``TypeError`` (numbers are never read from strings, ``randomize``
    and ``render_reference`` must be bools), one out of range ``ValueError``, both naming the argument.

    ``shell_radius`` scales, by ``R / 0.29 m``, the shell, its height above the floor, the slide
    joints' ranges, the spokes and the camera's distance. It does **not** scale ``mass_home``,
    ``spring_free_length`` or ``spring_base_home`` (give them too), nor the servo's margins
    (:mod:`rollbot_gym.sim.servo`: 0.02 m to the mass joints' limits, 0.01 m to the bases', 0.02 m
    minimum spring length): below about ``R = 0.18 m`` the default homes leave no setpoint range
    and the constructor raises ``ValueError``.

    Reset options: ``{"goal": (x, y), "duration": T}`` on ``line``, ``{"goal": (x, y)}`` on
    ``goal``, ``{"commands": [(vx, vy), ...]}`` on ``velocity``; goals in metres from the start,
    within 100 m; ``T`` from one control step to 60 s; 1 to 6 commands of at most 1 m/s
    (:mod:`rollbot_gym.sim.tasks`). On terrain also ``grade_deg``, ``uphill_deg`` and ``roughness``,
    which fix the episode's ground. A key the task does not read raises ``ValueError``. A reset that
    raises changes nothing, and ``step`` then raises ``RuntimeError`` until a reset succeeds.
    """  # noqa: E501  (the Markdown tables of the env's page: one row a line)

    metadata = {"render_modes": list(RENDER_MODES)}

    if TYPE_CHECKING:  # for type checkers only: the core's attributes __init__ copies (SHARED_ATTRIBUTES)
        config: EnvConfig
        robot: str
        energy_model: str
        weights: RewardWeights
        energy_weight: float
        tracking_weight: float
        distance_weight: float
        velocity_weight: float
        motor_constant: float
        base_drive: str
        base_efficiency: float
        energy_meter: EnergyMeter
        randomize: bool
        reset_noise_scale: float
        terrain: TerrainConfig
        render_reference: bool
        params: RobotParams
        layout: RobotLayout
        servo: SetpointServo
        observer: Observer
        observation_structure: dict[str, slice]
        action_space: spaces.Box
        observation_space: spaces.Box

    def __init__(
        self,
        robot: str = _D["robot"],
        task: str = _D["task"],
        frame_skip: int = _D["frame_skip"],
        timestep: float | None = _D["timestep"],
        energy_model: str = _D["energy_model"],
        energy_weight: float = _D["energy_weight"],
        tracking_weight: float = _D["tracking_weight"],
        distance_weight: float = _D["distance_weight"],
        velocity_weight: float = _D["velocity_weight"],
        motor_constant: float = _D["motor_constant"],
        base_drive: str = _D["base_drive"],
        base_efficiency: float = _D["base_efficiency"],
        base_action: str = _D["base_action"],
        observe_setpoints: bool = _D["observe_setpoints"],
        history: int = _D["history"],
        randomize: bool = _D["randomize"],
        reset_noise_scale: float = _D["reset_noise_scale"],
        grade_deg: float | tuple[float, float] = _D["grade_deg"],
        uphill_deg: float | None = _D["uphill_deg"],
        roughness: float | tuple[float, float] = _D["roughness"],
        roughness_wavelength: float = _D["roughness_wavelength"],
        observe_terrain: bool = _D["observe_terrain"],
        render_mode: str | None = _D["render_mode"],
        width: int = _D["width"],
        height: int = _D["height"],
        camera_name: str | None = _D["camera_name"],
        render_reference: bool = _D["render_reference"],
        **physical: float,
    ):
        # The constructor's arguments, once: pickled by EzPickle and read into the configuration. Every
        # one has its default in DEFAULTS (tests/sim/test_core.py holds the signature to it).
        given = locals()
        arguments: dict[str, Any] = {name: given[name] for name in _D}
        utils.EzPickle.__init__(self, **arguments, **physical)
        config = EnvConfig.from_arguments(**arguments, physical=physical)
        self.core = core = RobotCore(config)
        for name in SHARED_ATTRIBUTES:
            setattr(self, name, getattr(core, name))
        self._scene_markers = SceneMarkers()
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / core.dt))}
        MujocoEnv.__init__(
            self,
            str(asset_path(config.robot)),
            config.frame_skip,
            observation_space=None,
            render_mode=config.render_mode,
            width=config.width,
            height=config.height,
            camera_name=config.camera_name,
            # camera_name=None means the free camera; Gymnasium < 1.4 would pick the "track" camera.
            camera_id=-1 if config.camera_name is None else None,
        )
        self.task = core.make_task()
        self.action_space = spaces.Box(-1.0, 1.0, (core.n_actuators,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (core.observer.size,), dtype=np.float64)
        # The control step's physics-step record, (1, frame_skip, nu) forces and (1, frame_skip + 1, nu) speeds.
        self.substep_force = np.zeros((1, config.frame_skip, core.n_actuators))
        self.substep_velocity = np.zeros((1, config.frame_skip + 1, core.n_actuators))
        self._step = 0
        self._horizon = 1
        self._episode_energy = 0.0
        self._physics_error = ""
        self._step_refusal = "call reset() before step()"  # why step() must not run now; "" when it may
        self._last_obs: np.ndarray | None = None  # None until the first reset
        self._reference_rows: np.ndarray | None = None
        self._setpoint = core.servo.home[None].copy()
        # Views into MjData (its buffers never move): the state as a batch of one, and what the
        # physics steps record.
        data = self.data
        self._qpos, self._qvel, self._qacc = data.qpos[None], data.qvel[None], data.qacc[None]
        self._ctrl = data.ctrl[None, core.actuators]
        self._force_view = data.actuator_force[core.actuators]
        self._speed_view = data.qvel[core.spoke_dofs]
        warnings = consecutive(np.array(sorted(int(w) for w in INSTABILITY_WARNINGS)))
        self._warning_view = data.warning.number[warnings]
        self._stiffness_view = self.model.tendon_stiffness[:1] if self.model.ntendon else np.zeros(1)
        self._body_mass = self.model.body_mass[None]  # a view: randomisation rewrites the masses in place
        self._potential_start = 0.0  # J: the potential energy at the episode's reset
        # The episode's ground (sim.terrain; None on flat ground) and its arrays as the core reads them.
        self.ground: Ground | None = None
        self._slopes, self._modes = np.zeros((1, 3)), np.zeros((1, N_MODES, 4))
        self._planes: np.ndarray | None = None  # (1, 4): the floor's tangent plane under the shell
        self._scene = GroundScene(self.model, core.floor, core.relief)

    # -- MujocoEnv hooks --------------------------------------------------------------------------
    def render(self):
        # The markers join the viewer's scene for this frame only: the model, and so the physics, never sees them.
        if self.render_reference and self.render_mode in ("rgb_array", "human"):
            viewer = self.mujoco_renderer._get_viewer(self.render_mode)  # Gymnasium has no public way to the viewer
            for marker in self._scene_markers(self):
                viewer.add_marker(**marker)
        return super().render()

    def _initialize_simulation(self):
        model = self.core.model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # All that can refuse the call runs before any state changes: a refused reset changes
        # nothing (not even the generator), and step() refuses to go on until a reset succeeds.
        try:
            options, ground_options = self.core.check_options(self.task, options)
            super(MujocoEnv, self).reset(seed=seed)
        except Exception as exc:
            self._step_refusal = (
                f"the last reset() failed ({type(exc).__name__}: {exc}) and changed nothing; "
                f"call reset() with valid arguments before step()"
            )
            raise
        self._step_refusal = "the last reset() did not finish; call reset() before step()"  # until it has
        core, model, data = self.core, self.model, self.data
        if self.randomize:  # first: mj_setConst overwrites the state with qpos0
            for name, value in core.randomized_fields(self.np_random).items():
                getattr(model, name)[:] = value
            mujoco.mj_setConst(model, data)
        mujoco.mj_resetDataKeyframe(model, data, core.home_key)
        rng = self.np_random
        # The task first: every robot then draws the same task from the same seed.
        self.task.reset(rng, data.qpos[0:2].copy(), options)
        assert self.task.reference is not None  # (for type checkers: the task's reset draws it)
        self._reference_rows = reference_rows(self.task.reference, self.task.moving_reference, self.task.preview_steps)
        core.draw_initial_state(rng, data.qpos)
        if not core.terrain.flat:  # after the task and the start: a flat ID's draws stay as they were
            self._lay_ground(core.draw_ground(rng, ground_options))
        mujoco.mj_forward(model, data)
        self._horizon = self.task.horizon_steps
        # Action 0: every setpoint at home until the first step commands another.
        self._setpoint, self._ctrl[:] = core.commands(
            np.zeros((1, core.n_actuators)), self._qpos, self._qvel, self._qacc
        )
        mujoco.mj_forward(model, data)  # forces and accelerations under the first command
        self._step = 0
        self._episode_energy = 0.0
        self._physics_error = ""
        self._potential_start = float(core.potential_energy(self._qpos, self._body_mass)[0])
        rows = self._rows()
        obs = self._get_obs(rows)
        self._last_obs = obs
        self._step_refusal = ""
        info = {
            "tracking_error": float(core.tracking_error(self._qpos, rows)[0]),
            "actuator_force": self._force_view.copy(),
            "spring_energy": float(core.spring_energy(self._qpos, self._stiffness())[0]),
            "potential_energy": 0.0,
            "episode_energy": 0.0,
            "is_success": False,
        }
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if self._step_refusal:
            raise RuntimeError(self._step_refusal)
        if self._physics_error:
            raise RuntimeError(f"the episode ended with a physics error ({self._physics_error}); call reset()")
        core = self.core
        action = core.checked_actions(action, self.action_space.shape)
        self._setpoint, self._ctrl[:] = core.commands(action[None], self._qpos, self._qvel, self._qacc)
        self._simulate()
        self._step += 1
        self._physics_error = error = self._check_physics()

        info: dict[str, Any]
        if error:
            assert self._last_obs is not None  # (for type checkers: the reset step() needs sets it)
            info, success, obs = dict(FAILED_STEP_FIELDS), False, self._last_obs.copy()
        else:
            if self.ground is not None and self.ground.roughness > 0.0:
                self._pose_floor()  # tangent to the relief where the shell now touches it
            rows = self._rows()
            potential = core.potential_energy(self._qpos, self._body_mass) - self._potential_start
            fields, speed = core.evaluate(
                self._qpos, self._qvel, rows, self.substep_force, self.substep_velocity, self._stiffness(), potential
            )
            info = dict(zip(STEP_FIELDS, fields[:, 0].tolist(), strict=True))
            success = bool(core.succeeded(self._step, info["tracking_error"], float(speed[0]), self.task.success_time))
            obs = self._get_obs(rows, self._last_obs)
        self._last_obs = obs
        self._episode_energy += info["energy"]
        reward = info["reward_tracking"] + info["reward_distance"] + info["reward_velocity"] + info["reward_energy"]
        info.update(
            actuator_force=self.substep_force[0, -1].copy(), episode_energy=self._episode_energy, is_success=success
        )
        if error:
            info["physics_error"] = error
        terminated = bool(error)
        truncated = not terminated and self._step >= self._horizon
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    # -- the loop's parts ---------------------------------------------------------------------------
    def _simulate(self) -> None:
        """Run the control step's physics steps, recording each one's forces and speeds."""
        model, data, force, speed = self.model, self.data, self._force_view, self._speed_view
        forces, speeds = self.substep_force[0], self.substep_velocity[0]
        speeds[0] = speed
        for k in range(self.frame_skip):
            mujoco.mj_step(model, data)
            forces[k] = force
            speeds[k + 1] = speed

    def _check_physics(self) -> str:
        data = self.data
        if any(self._warning_view.tolist()):  # (tolist: a tenth of the cost of ndarray.any on 3 numbers)
            return instability(data.warning.number, data.time)
        if self.core.diverged(self._qpos, self._qvel, self._planes)[0]:
            plane = None if self._planes is None else self._planes[0]
            return self.core.divergence(data.qpos, data.qvel, data.time, plane)
        return ""

    def _lay_ground(self, ground: Ground) -> None:
        """Make ``ground`` this episode's: the floor plane on it under the shell, the relief drawn."""
        self.ground = ground
        self._slopes, self._modes = stack([ground])
        self._pose_floor()
        # Gymnasium has no public way to its viewers' contexts, which hold the relief's upload.
        self._scene.lay(ground, [viewer.con for viewer in self.mujoco_renderer._viewers.values()])

    def _pose_floor(self) -> None:
        """The floor plane tangent to the ground where the shell touches it over the coming step
        (:meth:`~rollbot_gym.sim.core.RobotCore.ground_contact`, :mod:`rollbot_gym.sim.terrain`)."""
        points, quats, self._planes = self.core.ground_contact(self._qpos, self._slopes, self._modes, self._qvel)
        self.model.geom_pos[self.core.floor] = points[0]
        self.model.geom_quat[self.core.floor] = quats[0]

    def _rows(self) -> np.ndarray:
        """The reference rows (:func:`~rollbot_gym.sim.observation.reference_rows`) at this step, ``(1, n_rows, 2)``."""
        table = self._reference_rows
        assert table is not None  # (for type checkers: reset() tabulates it)
        return table[None, min(self._step, len(table) - 1)]

    def _get_obs(self, rows: np.ndarray | None = None, previous: np.ndarray | None = None) -> np.ndarray:
        """This step's observation (``previous``: the last one, which a ``history`` reads; None at a reset)."""
        remaining = max(0.0, 1.0 - self._step / self._horizon)
        ground = None
        if self.core.terrain.observe_terrain:
            assert self._planes is not None  # (for type checkers: a terrain env's reset lays the ground)
            points = self.model.geom_pos[self.core.floor][None]
            ground = (points, self._planes[:, :3], self._slopes, self._modes)
        return self.core.observe(
            self._qpos,
            self._qvel,
            self._rows() if rows is None else rows,
            np.array([remaining]),
            self._setpoint,
            ground,
            None if previous is None else previous[None],
        )[0]

    def _stiffness(self) -> np.ndarray:
        """The springs' stiffness, ``(1,)``: a view of the model's, which randomisation rewrites in place."""
        return self._stiffness_view

    # -- conveniences ----------------------------------------------------------------------------------
    @property
    def setpoint(self) -> np.ndarray:
        """The setpoints (m) the servo is tracking, in action order."""
        return self._setpoint[0].copy()

    def reference(self) -> dict[str, Any]:
        """The task's reference at the current step: position, velocity, acceleration (world, m)."""
        reference = self.task.reference
        assert reference is not None, "call reset() first"  # (the task draws its reference at reset)
        p, v, a = reference.at(self._step)
        return {"position": p.copy(), "velocity": v.copy(), "acceleration": a.copy()}
