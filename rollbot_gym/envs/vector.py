"""A native vector environment: N robots stepped together by MuJoCo's batch API, a loop over
:class:`~rollbot_gym.sim.core.RobotCore` with a batch of N.

``gym.make_vec("rollbot_gym/RollbotVSS-v1", num_envs=64, vectorization_mode="vector_entry_point")``
builds :class:`RollbotVectorEnv`. It gives the observations, rewards and ``info`` of N
:class:`~rollbot_gym.envs.RollbotEnv` seeded ``seed, seed + 1, ...`` (the tests check they
match), but steps the physics of all robots in one call to ``mujoco.batch.Batch.rollout`` on
MuJoCo's own threads, and computes servo commands, energy, observations and rewards with numpy over
the batch. The per-physics-step actuator forces and speeds that the energy accounting integrates
are recorded by the rollout itself. A robot whose simulation MuJoCo stops (its instability
warnings rose, or it raised) ends its episode with ``info["physics_error"]``, as the single env's
(the key is there only in a step where a robot failed; ``info["_physics_error"]`` marks which).

Every autoreset mode of Gymnasium's vector API, with ``SyncVectorEnv``'s observations, rewards, flags
and ``info`` (keys, ``_key`` masks and the values they mark) in each (the tests check them step by step):

- ``NEXT_STEP`` (the default): the step after an episode ends resets that robot and returns its
  first observation, reward 0, not done, and its reset's ``info`` keys;
- ``SAME_STEP`` (used by :class:`rollbot_gym.envs.sb3.RollbotSb3VecEnv`): the robot is reset in
  the step that ends its episode; the step returns the new episode's observation and reset
  ``info``, the last observation in ``info["final_obs"]`` and the step's ``info`` in
  ``info["final_info"]``;
- ``DISABLED``: nothing resets by itself; ``reset(options={"reset_mask": mask})`` resets the robots
  of ``mask`` and leaves the others as they are, and ``step`` refuses to run while a robot whose
  episode ended has not been reset.

Rendering is not supported here; use the single env.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco import batch as mjbatch

from rollbot_gym.sim.checks import integer
from rollbot_gym.sim.config import EnvConfig
from rollbot_gym.sim.core import FAILED_STEP_FIELDS, RANDOMIZED_FIELDS, RobotCore, instability
from rollbot_gym.sim.kernels import STEP_FIELDS
from rollbot_gym.sim.observation import reference_rows
from rollbot_gym.sim.rewards import REWARD_TERMS
from rollbot_gym.sim.terrain import N_MODES, Ground

_ALL_WARNINGS = tuple(w for w in mujoco.mjtWarning.__members__.values() if w != mujoco.mjtWarning.mjNWARNING)
# The constructor's arguments beside RollbotEnv's (named in the refusal of an unknown one).
_OWN_ARGUMENTS = ("num_envs", "nthread", "autoreset_mode", "max_episode_steps")


class RollbotVectorEnv(VectorEnv):
    """``num_envs`` robots stepped in one MuJoCo batch; arguments as :class:`RollbotEnv`.

    Extra arguments: ``nthread`` (MuJoCo threads, 0: all CPUs), ``autoreset_mode``
    (``AutoresetMode.NEXT_STEP``, the default, ``SAME_STEP`` or ``DISABLED``, or their values;
    see the module docstring; ``metadata["autoreset_mode"]`` says which), ``max_episode_steps``
    (``None``, the registered IDs' default: each episode ends with its task, as the single env's;
    a number cuts episodes there too, as ``gym.make(..., max_episode_steps=N)`` does to a single
    env). ``gym.make_vec(id, num_envs, autoreset_mode=...)`` passes them on (Gymnasium refuses
    ``vector_kwargs`` for a custom vector env). An unknown argument raises ``TypeError`` in
    Python's words, as :class:`RollbotEnv` does.

    Reset options: the task's (:meth:`RollbotEnv.reset`), for every robot reset, and

    - ``reset_mask``: bool array ``(num_envs,)``, the robots to reset (all if absent; the first
      reset must reset all, since the others have no state to go on from). The others keep their
      state, and their entries of the returned observation are their last ones; the ``info`` masks
      mark only the robots reset. In every mode; in ``DISABLED`` it is how ended episodes restart;
    - ``robot_options``: a sequence of ``num_envs`` dicts (or None), each robot's own task
      options, over the shared ones.

    Everything is checked before any robot changes: a reset that raises changes nothing, and
    ``step`` then raises ``RuntimeError`` until a reset succeeds.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    if TYPE_CHECKING:  # for type checkers only: what __init__ builds (the batched spaces are Boxes)
        action_space: spaces.Box
        observation_space: spaces.Box

    def __init__(
        self,
        num_envs: int,
        nthread: int = 0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ):
        num_envs = integer("num_envs", num_envs, low=1)
        nthread = integer("nthread", nthread, low=0)
        if max_episode_steps is not None:
            max_episode_steps = integer("max_episode_steps", max_episode_steps, low=1)
        if render_mode is not None:
            raise ValueError("RollbotVectorEnv does not render; use RollbotEnv for render_mode")
        try:
            autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            modes = [mode.value for mode in AutoresetMode]
            raise ValueError(f"unknown autoreset_mode {autoreset_mode!r}; expected one of {modes}") from None
        self.core = core = RobotCore(EnvConfig.from_kwargs("RollbotVectorEnv", _OWN_ARGUMENTS, **env_kwargs))
        self.num_envs = int(num_envs)
        self.metadata = {**self.metadata, "autoreset_mode": autoreset_mode}
        self.autoreset_mode = autoreset_mode
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (core.observer.size,), dtype=np.float64)
        self.single_action_space = spaces.Box(-1.0, 1.0, (core.n_actuators,), dtype=np.float32)
        self.observation_space = cast(spaces.Box, batch_space(self.single_observation_space, self.num_envs))
        self.action_space = cast(spaces.Box, batch_space(self.single_action_space, self.num_envs))
        self.observation_structure = core.observation_structure

        self.model, self.layout, self.servo = core.model, core.layout, core.servo
        self.frame_skip, self.dt = core.frame_skip, core.dt
        self.batch = mjbatch.Batch(self.model, self.num_envs, nthread=nthread, persistent=True)
        self.qpos, self.qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self.qacc, self.ctrl = self.batch.bind("qacc"), self.batch.bind("ctrl")
        self.time = self.batch.bind("time")
        if core.randomize:
            self._model_fields = {name: self.batch.expand(name) for name in RANDOMIZED_FIELDS}
        self._body_mass = self._model_fields["body_mass"] if core.randomize else self.model.body_mass[None]
        n = self.num_envs
        self._potential_start = np.zeros(n)
        # Each robot's ground (sim.terrain): its floor plane posed in its own world, tangent under its shell.
        self.grounds: list[Ground | None] = [None] * n
        self._slopes, self._modes = np.zeros((n, 3)), np.zeros((n, N_MODES, 4))
        self._relief = np.zeros(n, dtype=bool)
        self._ground_options: list[dict[str, float]] = [{} for _ in range(n)]  # set_ground_options'
        self._planes: np.ndarray | None = None
        if not core.terrain.flat:
            self._floor_pos, self._floor_quat = self.batch.expand("geom_pos"), self.batch.expand("geom_quat")
            self._planes = np.tile([0.0, 0.0, 1.0, 0.0], (n, 1))

        n, nu = self.num_envs, core.n_actuators
        self._actuators = core.actuators
        self._dofs = core.spoke_dofs
        self._robots = np.arange(n)
        self.tasks = [core.make_task() for _ in range(n)]
        self._rngs = [seeding.np_random()[0] for _ in range(n)]
        self._steps = np.zeros(n, dtype=int)
        self._horizons = np.zeros(n, dtype=int)
        self._episode_energy = np.zeros(n)
        self._setpoints = np.tile(self.servo.home, (n, 1))
        self._last_obs = np.zeros((n, self.single_observation_space.shape[0]))
        self._ended = np.zeros(n, dtype=bool)
        self._references: np.ndarray | None = None  # (n, L, n_rows, 2): each task's reference_rows, held past its end
        self._lengths = np.zeros(n, dtype=int)
        self._success_time = np.zeros(n)
        self._velocity = np.zeros((n, self.frame_skip + 1, nu))
        # What the rollout records after each physics step, into these buffers when all robots step.
        self._record = {
            "actuator_force": np.empty((n, self.frame_skip, self.model.nu)),
            "qvel": np.empty((n, self.frame_skip, self.model.nv)),
        }
        self._started = False
        self._step_refusal = "call reset() before step()"  # why step() must not run now; "" when it may

    # -- reset ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset the robots of ``options["reset_mask"]`` (all by default); see the class docstring."""
        try:  # all that can refuse the call, before any robot changes
            ids, seeds, robot_options = self._checked_reset(seed, options)
        except Exception as exc:
            self._step_refusal = (
                f"the last reset() failed ({type(exc).__name__}: {exc}) and changed nothing; "
                f"call reset() with valid arguments before step()"
            )
            raise
        self._step_refusal = "the last reset() did not finish; call reset() before step()"  # until it has
        for i in ids:
            if seeds[i] is not None or not self._started:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_envs(ids, robot_options)
        self._started = True
        self._step_refusal = ""
        return self._last_obs.copy(), self._reset_info(ids)

    def _checked_reset(self, seed, options) -> tuple[np.ndarray, list[int | None], dict[int, tuple[dict, dict]]]:
        """The robots to reset, every robot's seed and each reset robot's checked task and ground options."""
        n = self.num_envs
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict or None, got {options!r}")
        shared = dict(options or {})
        given = shared.pop("reset_mask", None)
        mask = np.ones(n, dtype=bool) if given is None else np.asarray(given)
        if mask.shape != (n,) or mask.dtype != bool:
            raise ValueError(f"reset_mask must be a bool array of shape ({n},), got {given!r}")
        if not self._started and not mask.all():
            raise ValueError(
                "the first reset must reset every robot (reset_mask all True, or absent): "
                f"robots {np.flatnonzero(~mask).tolist()} have no state to go on from"
            )
        own = shared.pop("robot_options", None)
        if own is None:
            own = [None] * n
        elif isinstance(own, (str, Mapping)) or not isinstance(own, Sequence) or len(own) != n:
            raise ValueError(f"robot_options must be a sequence of {n} dicts (or None), one per robot, got {own!r}")
        ids = np.flatnonzero(mask)
        robot_options = {}
        for i in ids:
            if own[i] is not None and not isinstance(own[i], Mapping):
                raise TypeError(f"robot_options[{i}] must be a dict or None, got {own[i]!r}")
            robot_options[int(i)] = self.core.check_options(self.tasks[i], {**shared, **(own[i] or {})})
        return ids, self._seeds(seed), robot_options

    def _seeds(self, seed) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, (Sequence, np.ndarray)) and len(seed) == self.num_envs:
            seeds = list(seed)
        else:
            raise ValueError(f"seed must be None, an integer or a list of {self.num_envs} seeds, got {seed!r}")
        return [None if s is None else integer("seed", s, low=0) for s in seeds]

    def _reset_envs(self, ids: np.ndarray, options: dict[int, tuple[dict, dict]] | None) -> None:
        """Reset robots ``ids``, each with its checked task and ground options ``options[i]`` (None: none)."""
        if len(ids) == 0:
            return
        core = self.core
        if core.randomize:  # first, as in RollbotEnv.reset
            for i in ids:
                fields = core.randomized_fields(self._rngs[i])
                for name, value in fields.items():
                    self._model_fields[name][i] = value
            self.batch.set_const()
        self.batch.reset(ids=ids, keyframe=core.home_key, stage=0)
        for i in ids:  # task, initial state, then ground, as in RollbotEnv.reset
            task = self.tasks[i]
            task_options, ground_options = options[i] if options else (None, None)
            task.reset(self._rngs[i], self.qpos[i, 0:2].copy(), task_options)
            self._store_reference(i, task)
            self._horizons[i] = task.horizon_steps
            self._success_time[i] = task.success_time
            core.draw_initial_state(self._rngs[i], self.qpos[i])
            if not core.terrain.flat:
                ground_options = {**self._ground_options[i], **(ground_options or {})}
                ground = self.grounds[i] = core.draw_ground(self._rngs[i], ground_options)
                self._slopes[i], self._modes[i] = ground.slope, 0.0
                self._modes[i, : len(ground.modes)] = ground.modes
                self._relief[i] = ground.roughness > 0.0
        if not core.terrain.flat:
            self._pose_floors(ids)
        self.batch.forward(ids=ids)
        self._steps[ids] = 0
        self._episode_energy[ids] = 0.0
        self._ended[ids] = False
        home = np.zeros((len(ids), core.n_actuators))  # action 0: every setpoint at home
        self._setpoints[ids], self.ctrl[ids, self._actuators] = core.commands(
            home, self.qpos[ids], self.qvel[ids], self.qacc[ids]
        )
        self.batch.forward(ids=ids)  # forces and accelerations under the first command
        self._potential_start[ids] = core.potential_energy(self.qpos[ids], self.body_masses(ids))
        self._last_obs[ids] = self._observe(ids, self._reference_rows(ids), fresh=True)

    def _store_reference(self, i: int, task) -> None:
        table = reference_rows(task.reference, task.moving_reference, task.preview_steps)
        length = len(table)
        if self._references is None or length > self._references.shape[1]:
            grown = np.zeros((self.num_envs, length) + table.shape[1:])
            if self._references is not None:
                old = self._references.shape[1]
                grown[:, :old] = self._references
                grown[:, old:] = self._references[:, -1:]
            self._references = grown
        self._references[i, :length] = table
        self._references[i, length:] = table[-1]  # held past the end, as the single env does
        self._lengths[i] = length

    # -- step -----------------------------------------------------------------------------------------
    def step(self, actions):
        if self._step_refusal:
            raise RuntimeError(self._step_refusal)
        actions = self.core.checked_actions(actions, self.action_space.shape, "actions")

        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._ended.any():
            raise RuntimeError(
                f"the episodes of robots {np.flatnonzero(self._ended).tolist()} ended and autoreset_mode "
                f"is DISABLED: reset them with reset(options={{'reset_mask': mask}}) before step()"
            )

        n = self.num_envs
        rewards, terminated, truncated = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        info: dict[str, Any] = _empty_step_info(n, len(self.servo.actuators))  # (final_info, a dict, joins it)
        restart = self._ended & (mode == AutoresetMode.NEXT_STEP)
        if restart.any():  # robots reset this step do not step; their info is the reset's
            ids = np.flatnonzero(restart)
            self._reset_envs(ids, None)
            active = np.flatnonzero(~restart)
            if len(active):
                self._step_active(active, actions, rewards, terminated, truncated, info)
            info.update({f"_{k}": ~restart for k in _STEP_KEYS})  # (no physics_error yet: only steps fail)
            self._put_reset_info(info, ids)
        else:
            self._step_active(slice(None), actions, rewards, terminated, truncated, info)
        obs = self._last_obs.copy()
        done = terminated | truncated
        self._ended = done.copy()  # (resets clear their robots' entries)
        if mode == AutoresetMode.SAME_STEP and done.any():
            ended = np.flatnonzero(done)
            final_obs = np.full(n, None, dtype=object)
            for i in ended:
                final_obs[i] = obs[i].copy()
            # As SyncVectorEnv: the step's info moves to final_info, the reset's takes its place.
            keys = [key for key in info if not key.startswith("_")]
            final_info = {key: info[key].copy() for key in keys}
            final_info.update({f"_{key}": info[f"_{key}"] & done for key in keys})
            self._reset_envs(ended, None)
            obs[ended] = self._last_obs[ended]
            for key in keys:
                info[f"_{key}"] &= ~done
            # Every robot that failed has ended: its error lives on in final_info only.
            info.pop("physics_error", None)
            info.pop("_physics_error", None)
            self._put_reset_info(info, ended)
            info.update(final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy())
        return obs, rewards, terminated, truncated, info

    def _step_active(self, ids, actions, rewards, terminated, truncated, info) -> None:
        """Step the robots ``ids`` (an index array, or ``slice(None)`` for all, which keeps views)."""
        core, timestep = self.core, self.core.timestep
        self._setpoints[ids], self.ctrl[ids, self._actuators] = core.commands(
            actions[ids], self.qpos[ids], self.qvel[ids], self.qacc[ids]
        )
        robots = self._robots[ids]
        velocity = self._velocity[: len(robots)]
        velocity[:, 0] = self.qvel[ids, self._dofs]
        start = self.time[ids].copy()
        every = len(robots) == self.num_envs
        record = (
            self._record
            if every
            else {name: np.empty((len(robots),) + buffer.shape[1:]) for name, buffer in self._record.items()}
        )
        try:
            self.batch.rollout(self.frame_skip, record=tuple(record), ids=None if every else robots, out=record)
        except mjbatch.SimulationError:  # those robots kept their state; ``stopped`` below catches them
            pass
        force = record["actuator_force"][:, :, self._actuators]
        velocity[:, 1:] = record["qvel"][:, :, self._dofs]
        self._steps[ids] += 1

        stopped = ran_short(self.time[ids] - start, self.frame_skip, timestep)
        planes = None if self._planes is None else self._planes[ids]
        failed = stopped | core.diverged(self.qpos[ids], self.qvel[ids], planes)
        any_failed = failed.any()
        if any_failed:  # the key only where a robot failed, as SyncVectorEnv gathers RollbotEnv's
            errors = info.setdefault("physics_error", np.full(self.num_envs, None, dtype=object))
            error_mask = info.setdefault("_physics_error", np.zeros(self.num_envs, dtype=bool))
            for j in np.flatnonzero(failed):
                errors[robots[j]] = self._failure(robots[j], stopped[j])
                error_mask[robots[j]] = True
        good = robots[~failed] if any_failed else ids
        info["actuator_force"][ids] = force[:, -1]
        if any_failed:
            force, velocity = force[~failed], velocity[~failed]
            for name, value in FAILED_STEP_FIELDS.items():
                info[name][robots[failed]] = value
        if self._relief.any():
            stepped = robots[~failed] if any_failed else robots
            self._pose_floors(stepped[self._relief[stepped]])  # tangent to each relief where its shell now touches it
        rows = self._reference_rows(good)
        potential = core.potential_energy(self.qpos[good], self.body_masses(good)) - self._potential_start[good]
        fields, speed = core.evaluate(
            self.qpos[good], self.qvel[good], rows, force, velocity, self._stiffness(good), potential
        )
        for name, value in zip(STEP_FIELDS, fields, strict=True):
            info[name][good] = value
        self._last_obs[good] = self._observe(good, rows)
        info["is_success"][good] = core.succeeded(self._steps[good], fields[0], speed, self._success_time[good])
        self._episode_energy[ids] += info["energy"][ids]
        info["episode_energy"][ids] = self._episode_energy[ids]
        rewards[ids] = sum(info[name][ids] for name in REWARD_TERMS)
        terminated[ids] = failed
        limit = self._horizons[ids]
        if self.max_episode_steps is not None:
            limit = np.minimum(limit, self.max_episode_steps)
        truncated[ids] = ~failed & (self._steps[ids] >= limit)

    def _failure(self, i: int, stopped: bool) -> str:
        """What went wrong with robot ``i`` this step (as :meth:`RollbotEnv.step` reports it)."""
        if stopped:  # MuJoCo raised (error), or a warning rose: the batch stops at any of them
            counts, time = self.batch.get_data(i).warning.number, float(self.time[i])
            reported = self.batch.error(i) or instability(counts, time, _ALL_WARNINGS)
            return reported or f"MuJoCo stopped the simulation at t={time:.3f} s"
        plane = None if self._planes is None else self._planes[i]
        return self.core.divergence(self.qpos[i], self.qvel[i], float(self.time[i]), plane)

    def set_ground_options(self, ids: Sequence[int], options: Sequence[dict[str, float]]) -> None:
        """Fix the ground of robot ``ids[k]``'s next episodes with ``options[k]`` (the terrain reset
        options ``grade_deg``, ``uphill_deg``, ``roughness``; ``{}`` draws from the env's ranges
        again), at every reset of it, its autoresets included, under any a reset passes. A terrain
        curriculum sets each robot's level this way; ``ValueError`` for a bad option, before any is set."""
        if len(ids) != len(options):
            raise ValueError(f"one options dict per robot: {len(ids)} robots, {len(options)} dicts")
        checked = [self.core.check_options(self.tasks[int(i)], dict(o))[1] for i, o in zip(ids, options, strict=True)]
        for i, ground in zip(ids, checked, strict=True):
            self._ground_options[int(i)] = ground

    # -- per-robot views, as the single env's ------------------------------------------------------------
    def setpoint(self, i: int) -> np.ndarray:
        """Robot ``i``'s servo setpoints (m), as :attr:`RollbotEnv.setpoint`."""
        return self._setpoints[i].copy()

    def reference(self, i: int) -> dict[str, Any]:
        """Robot ``i``'s reference at its current step, as :meth:`RollbotEnv.reference`."""
        reference = self.tasks[i].reference
        assert reference is not None, "call reset() first"  # (the task draws its reference at reset)
        p, v, a = reference.at(int(self._steps[i]))
        return {"position": p.copy(), "velocity": v.copy(), "acceleration": a.copy()}

    # -- the parts ----------------------------------------------------------------------------------------
    def _reference_rows(self, ids) -> np.ndarray:
        """Each robot's reference rows (:func:`~rollbot_gym.sim.observation.reference_rows`) at its step."""
        robots = self._robots[ids]
        assert self._references is not None  # (for type checkers: the first reset tabulates them)
        return self._references[robots, np.minimum(self._steps[robots], self._lengths[robots] - 1)]

    def _observe(self, ids, rows: np.ndarray, fresh: bool = False) -> np.ndarray:
        """Robots ``ids``'s observations; ``fresh``: just reset (no earlier observation for a ``history``)."""
        remaining = np.maximum(0.0, 1.0 - self._steps[ids] / self._horizons[ids])
        ground = None
        if self.core.terrain.observe_terrain:
            assert self._planes is not None  # (for type checkers: a terrain env poses its floors)
            floor = self.core.floor
            ground = (self._floor_pos[ids, floor], self._planes[ids, :3], self._slopes[ids], self._modes[ids])
        previous = None if fresh else self._last_obs[ids]
        return self.core.observe(
            self.qpos[ids], self.qvel[ids], rows, remaining, self._setpoints[ids], ground, previous
        )

    def _pose_floors(self, ids) -> None:
        """Each robot's floor plane tangent to its ground under its shell (:mod:`rollbot_gym.sim.terrain`)."""
        assert self._planes is not None  # (for type checkers: only a terrain env poses its floors)
        points, quats, self._planes[ids] = self.core.ground_contact(
            self.qpos[ids], self._slopes[ids], self._modes[ids], self.qvel[ids]
        )
        floor = self.core.floor
        self._floor_pos[ids, floor], self._floor_quat[ids, floor] = points, quats

    def body_masses(self, ids) -> np.ndarray:
        """The body masses of robots ``ids`` (one row for all where the robots are not randomised)."""
        return self._body_mass[ids] if self.core.randomize else self._body_mass

    def _stiffness(self, ids) -> float | np.ndarray:
        """The springs' stiffness of robots ``ids`` (per robot when randomised)."""
        if not self.model.ntendon:
            return 0.0
        if self.core.randomize:
            return self._model_fields["tendon_stiffness"][ids, 0]
        return float(self.model.tendon_stiffness[0])

    def _reset_info(self, ids: np.ndarray) -> dict[str, Any]:
        """The ``info`` of a reset of robots ``ids``, as ``reset`` returns it."""
        n = self.num_envs
        info = {
            "tracking_error": np.zeros(n),
            "actuator_force": np.zeros((n, self.core.n_actuators)),
            "spring_energy": np.zeros(n),
            "potential_energy": np.zeros(n),
            "episode_energy": np.zeros(n),
            "is_success": np.zeros(n, dtype=bool),
        }
        info.update({f"_{k}": np.zeros(n, dtype=bool) for k in list(info)})
        self._put_reset_info(info, ids)
        return info

    def _put_reset_info(self, info: dict[str, Any], ids: np.ndarray) -> None:
        """Write the reset ``info`` of the robots ``ids``, just reset, into ``info`` and mark it
        present (a reset's keys are step keys too: RollbotEnv.reset's are a subset of its step's)."""
        values = {
            "tracking_error": self.core.tracking_error(self.qpos[ids], self._reference_rows(ids)),
            "actuator_force": self.batch.bind("actuator_force")[ids, self._actuators],
            "spring_energy": self.core.spring_energy(self.qpos[ids], self._stiffness(ids)),
            "potential_energy": 0.0,
            "episode_energy": 0.0,
            "is_success": False,
        }
        for key, value in values.items():
            info[key][ids] = value
            info[f"_{key}"][ids] = True


_STEP_KEYS = (*STEP_FIELDS, "actuator_force", "episode_energy", "is_success")  # and physics_error where one failed


def ran_short(elapsed: np.ndarray, substeps: int, timestep: float) -> np.ndarray:
    """Which robots' clocks advanced by fewer than ``substeps`` physics steps in a rollout.

    MuJoCo's batch stops a simulation whose warnings rise (or that raised), and resets one whose
    state went bad: either way its clock falls short. Half a step of margin absorbs the rounding of
    the clock's sum, so a robot stopped in the last-but-one substep is still caught.
    """
    return elapsed < (substeps - 0.5) * timestep


def _empty_step_info(n: int, nu: int) -> dict[str, np.ndarray]:
    """A step's info arrays, zeros, with all-True ``_key`` masks (rows of two blocks: fewer allocations)."""
    floats = np.zeros((len(_STEP_KEYS), n))
    info: dict[str, np.ndarray] = dict(zip(_STEP_KEYS, floats, strict=True))
    info["actuator_force"] = np.zeros((n, nu))
    info["is_success"] = np.zeros(n, dtype=bool)
    info.update(zip([f"_{key}" for key in _STEP_KEYS], np.ones((len(_STEP_KEYS), n), dtype=bool), strict=True))
    return info
