"""The report's centre-of-mass-shift steering controller (ch. 5) as a baseline policy.

The chain of the report's Figs. 5.5 and 5.1, evaluated from the observation alone:

    outer_loop (5.11) -> offset_for_acceleration (5.6-5.7) -> steering_law (5.4-5.5) -> setpoints

Every vector of the observation is expressed in the shell frame {C}. The outer loop is linear, so
it can be evaluated in {C} directly; its output is horizontal in the world because its inputs are,
and so is the offset of the masses' centre it asks for. The steering law in closed form then only
needs the spokes' shell-frame axes: no Euler angles and no world frame at run time.

The laws are :mod:`rollbot_gym.control.laws`; the tunings (:data:`~rollbot_gym.control.tunings.TUNINGS`:
``report``, ``improved``, ``adaptive``, the default on flat ground, and ``slope``) are
:mod:`rollbot_gym.control.tunings`; the spring-base schedules (``home``, ``share``, ``support``) are
:mod:`rollbot_gym.control.schedules`; what the controller reads from an observation, and its memory's
bias and grade estimates, are :mod:`rollbot_gym.control.sensing`. They and the spring feed-forward on
target are derived, with what each was measured to do, in the documentation's theory page of the
controller (``docs/theory/controller.md``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

from rollbot_gym.control.allocation import allocate
from rollbot_gym.control.laws import (
    acceleration_for_offset,
    masses_centre,
    offset_for_acceleration,
    outer_loop,
    preview_fit,
    reaction_free_errors,
    reference_derivatives,
    steering_law,
)
from rollbot_gym.control.schedules import (
    SPRING_BASE_SCHEDULES,
    SPRING_FEEDFORWARDS,
    default_spring_bases,
    load_sharing_bases,
    supporting_bases,
)
from rollbot_gym.control.sensing import STATE, STATE_SIZE, Observation, estimate, horizontal, read_observation
from rollbot_gym.control.tunings import TUNINGS, Tuning, default_tuning
from rollbot_gym.model.analytic import SPOKE_AXES, contact_inertia
from rollbot_gym.model.params import RobotParams
from rollbot_gym.sim.checks import choice, number

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


# The share of the actuators' force limit the slope tuning's reach leaves to the mass motors, for the
# servo's tracking on top of the static load.
REACH_FORCE_SHARE = 0.8


class ComShiftController:
    """Centre-of-mass-shift steering (report ch. 5) with Stable-Baselines3's ``predict``.

    ``ComShiftController(env)`` reads from ``env.unwrapped`` the robot's
    parameters, the control period, the action map of its servo and the observation layout, and
    from then on acts on observations alone. ``tuning``: a name in :data:`TUNINGS` or a
    :class:`Tuning`. On a task with a fixed reference point (``goal``: no reference acceleration
    and no preview in the observation) the reference's acceleration and derivatives are zero.

    Defaults fit the robot: ``tuning="adaptive"``, the spring-base schedule of
    :func:`default_spring_bases`, and ``spring_feedforward="target"`` where the bases are scheduled
    (``"measured"`` at home). ``adaptive`` keeps memory over an episode: pass ``predict``'s
    ``state`` and ``episode_start`` as SB3 does, or call ``predict(obs)`` alone in a loop over one
    env or one batch, and the controller keeps the memory itself, cleared at each reset (it reads
    the observation's ``time_remaining``, full at a reset and falling every step). Concurrent
    episodes in separate loops need their own controller or their own ``state``. The options as
    0.2 defaulted them: ``tuning="improved", spring_bases="home", spring_feedforward="measured"``.
    """

    def __init__(
        self,
        env: gym.Env,
        tuning: str | Tuning | None = None,
        spring_bases: str | None = None,
        support_fraction: float = 1.0,
        spring_feedforward: str | None = None,
    ):
        base = cast("RollbotEnv", env.unwrapped)
        if tuning is None:
            tuning = default_tuning(base)
        if spring_bases is None:
            spring_bases = default_spring_bases(base)
        if spring_feedforward is None:
            spring_feedforward = "measured" if spring_bases == "home" else "target"
        self.spring_feedforward = choice("spring_feedforward", spring_feedforward, SPRING_FEEDFORWARDS)
        if self.spring_feedforward == "target" and spring_bases == "home":
            raise ValueError("spring_feedforward='target' applies to the 'share' and 'support' schedules")
        self.support_fraction = number("support_fraction", support_fraction, 0.0, 1.0, open_low=True)
        if self.support_fraction != 1.0 and spring_bases != "support":
            raise ValueError(f"support_fraction applies to spring_bases='support', not {spring_bases!r}")
        if spring_bases not in SPRING_BASE_SCHEDULES:
            raise ValueError(f"unknown spring_bases {spring_bases!r}; expected one of {SPRING_BASE_SCHEDULES}")
        if spring_bases != "home" and not (base.params.moving_spring_bases and base.params.spring_stiffness > 0):
            raise ValueError(f"spring_bases={spring_bases!r} needs the VSS robot with a positive spring_stiffness")
        self.spring_bases = spring_bases
        if isinstance(tuning, str):
            self.tuning = TUNINGS[choice("tuning", tuning, TUNINGS)]
            self.tuning_name = tuning
        elif isinstance(tuning, Tuning):
            self.tuning = tuning
            self.tuning_name = next((name for name, known in TUNINGS.items() if known == tuning), "custom")
        else:
            raise TypeError(f"tuning must be a name in {tuple(TUNINGS)} or a Tuning, got {tuning!r}")
        self.params: RobotParams = base.params
        self.inertia = contact_inertia(self.params)
        self.structure = dict(base.observation_structure)
        self._observation_size = base.observation_space.shape[0]
        self.dt = float(base.dt)  # s, the control period the integral steps by
        self.horizons = np.array(base.task.preview_steps, dtype=float) * base.dt
        if self.tuning.reaction and len(self.horizons) == 1:
            raise ValueError("reaction compensation fits jerk and snap to the preview: it needs two horizons")
        self._preview_fit = preview_fit(self.horizons) if len(self.horizons) else None
        self._servo = base.servo
        self._mass_home = base.servo.home[:4].copy()
        self._mass_span = base.servo.span[:4].copy()
        self._other_setpoints = base.servo.home[4:].copy()  # spring bases held at home
        self._base_low, self._base_high = base.servo.setpoint_low[4:], base.servo.setpoint_high[4:]
        self._mass_low, self._mass_high = base.servo.setpoint_low[:4], base.servo.setpoint_high[:4]
        self._force_limit = float(np.min(np.abs(base.servo.force_limit[:4])))
        self.lag = float(np.mean(base.servo.kv[:4] / base.servo.kp[:4])) + base.dt / 2.0  # s
        self.max_offset = float(np.min(self._mass_span)) / 3.0  # m: keeps every |q_i - q_init| in span
        self._time_left = self.structure["time_remaining"]
        # The memory of calls without a state (a plain predict(obs) loop), and their time left.
        self._memory: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def description(self) -> str:
        """What this controller runs, for tables: ``"adaptive, support (target feed-forward)"``."""
        bases = self.spring_bases
        if bases == "support" and self.support_fraction != 1.0:
            bases = f"support at {self.support_fraction:g}"
        return f"{self.tuning_name}, bases {bases}" + (
            f" ({self.spring_feedforward} feed-forward)" if self.spring_bases != "home" else ""
        )

    # -- SB3 interface ------------------------------------------------------------------------------
    def predict(
        self,
        observation: np.ndarray,
        state: np.ndarray | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Actions for an observation ``(n,)`` or a batch ``(k, n)``: float32 in ``[-1, 1]``; and the
        memory to pass back with the next observation, as SB3's recurrent policies do (a tuning
        without memory, :attr:`has_memory`, returns ``state`` as given).

        ``state``: what the last call returned, or ``None`` at the start of an episode (:meth:`initial_state`);
        ``episode_start``: ``(k,)`` bools (``(1,)`` for one observation), ``True`` where an episode
        starts with this observation, whose memory is then cleared. An observation of another size,
        or with NaN or inf in it, or a state that is not this controller's for that batch, raises
        ``ValueError``.
        """
        observation = np.asarray(observation, dtype=np.float64)
        if observation.ndim not in (1, 2) or observation.shape[-1] != self._observation_size:
            raise ValueError(
                f"observation must have shape ({self._observation_size},) or (k, "
                f"{self._observation_size}), got {observation.shape}"
            )
        if not np.isfinite(observation).all():
            raise ValueError(f"observation must be finite, got NaN or inf in {observation}")
        if not self.has_memory:  # the state is the caller's, returned as given
            return self.act(observation), state
        if state is None:  # a loop that passes no state: the controller keeps it (:meth:`_remembered`)
            action, state = self.respond(observation, self._remembered(observation, episode_start))
            self._memory = (state.copy(), observation[..., self._time_left].copy())
            return action, state
        return self.respond(observation, self._started(observation.shape[:-1], state, episode_start))

    def _remembered(self, observation: np.ndarray, episode_start: Any) -> np.ndarray:
        """The memory for a call without ``state``: the last such call's, cleared for every robot
        whose episode started since. An episode's observed time left falls every step and is full
        at its reset, so a time left that did not fall marks a new episode; ``episode_start``
        clears the memory too, and a batch of another shape starts afresh."""
        batch = observation.shape[:-1]
        if self._memory is None or self._memory[0].shape != batch + (STATE_SIZE,):
            return self._started(batch, None, None)
        state, time_left = self._memory
        state = self._started(batch, state, episode_start)
        state[np.all(observation[..., self._time_left] >= time_left - 1e-9, axis=-1)] = 0.0
        return state

    @property
    def has_memory(self) -> bool:
        """Whether the tuning keeps memory between calls (then callers pass ``state`` back)."""
        return self.tuning.bias_time > 0.0

    def initial_state(self, batch: tuple[int, ...] = ()) -> np.ndarray:
        """The memory at an episode's start, for observations of leading shape ``batch``:
        :data:`~rollbot_gym.control.sensing.STATE_SIZE` zeros each (no bias estimated, no observation before,
        :data:`~rollbot_gym.control.sensing.STATE`)."""
        return np.zeros(tuple(batch) + (STATE_SIZE,))

    def _started(self, batch: tuple[int, ...], state: Any, episode_start: Any) -> np.ndarray:
        """``state`` checked against the batch, as a new array, cleared where ``episode_start``."""
        if state is None:
            return self.initial_state(batch)
        state = np.array(state, dtype=np.float64)
        if state.shape != batch + (STATE_SIZE,) or not np.isfinite(state).all():
            raise ValueError(
                f"state must be a finite array of shape {batch + (STATE_SIZE,)} (what predict "
                f"returned for this batch, or None), got {state.shape}"
            )
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if start.size != int(np.prod(batch)):
                raise ValueError(
                    f"episode_start must hold one flag per observation ({int(np.prod(batch))}), got {start.size}"
                )
            state[start.reshape(batch)] = 0.0
        return state

    # -- the chain -------------------------------------------------------------------------------------
    def act(self, observation: np.ndarray) -> np.ndarray:
        """Actions for observations of shape ``(..., n)`` with the memory of an episode's start (no
        integral yet): the stateless chain. :meth:`respond` carries the memory."""
        return self.respond(observation, self.initial_state(np.shape(observation)[:-1]))[0]

    def read(self, observation: np.ndarray) -> Observation:
        """The blocks of observations ``(..., n)`` this controller reads, in SI and {C}
        (:func:`~rollbot_gym.control.sensing.read_observation` with this env's layout and servo)."""
        return read_observation(observation, self.structure, self._servo, self.params.spring_free_length)

    def respond(self, observation: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Actions for observations ``(..., n)`` and the memory ``state`` ``(..., STATE_SIZE)`` (from
        :meth:`initial_state` or the last call), and the memory after this control step."""
        obs = self.read(observation)
        seen = state[..., STATE["seen"], None]
        offset, offset_rate, state = self._offset(obs, state)
        action = self.action_for_offset(offset, offset_rate, obs.up, obs.omega, obs.extension)
        if self.tuning.bias_hold == 0.0:
            return action, state
        start = np.where(seen > 0.0, state[..., STATE["start"]], obs.q)
        state[..., STATE["start"]] = start
        held = action.copy()  # the masses where they started, the spring bases as scheduled
        held[..., :4] = np.clip((start - self._mass_home) / self._mass_span, -1.0, 1.0)  # the servo's action_of
        if self._servo.extension_span:  # base actions are relative to their masses' setpoints: keep the bases'
            setpoints = self._servo.setpoints(action.astype(np.float64))
            setpoints[..., :4] = start
            held = self._servo.action_of(setpoints).astype(np.float32)
        return np.where(seen * self.dt < self.tuning.bias_hold - 1e-9, held, action), state

    def action_for_offset(
        self,
        offset: np.ndarray,
        offset_rate: np.ndarray,
        up: np.ndarray | None = None,
        omega: np.ndarray | None = None,
        extension: np.ndarray | None = None,
    ) -> np.ndarray:
        """Actions that put the masses' centre at ``offset`` (m, {C}), moving at ``offset_rate`` (m/s, {C}).

        Steering law (5.4-5.5), led by the servo's lag when the tuning asks for it. Spring bases
        at home, where :func:`load_sharing_bases` (``"share"``) or :func:`supporting_bases`
        (``"support"``) puts them; those need ``up`` (the world's vertical in {C}), and
        ``"support"`` the shell's angular velocity ``omega`` (rad/s, {C}); with
        ``spring_feedforward="target"``, also the springs' measured ``extension`` ``q - q_s - l_s``
        (m, ``(..., 4)``), see :meth:`_on_target_extension`. Also the entry point of scripted manoeuvres (the constant
        moment of sec. 5.2.1).
        """
        target = offset + self.lag * offset_rate if self.tuning.lead else offset
        q = self._positions(target, up)
        if self.spring_bases == "home":
            others = np.broadcast_to(self._other_setpoints, q.shape[:-1] + self._other_setpoints.shape)
            return self._servo.action_of(np.concatenate([q, others], axis=-1)).astype(np.float32)
        # Where the masses are (the lead is for their servo, 63 ms behind; the bases' lags 20 ms).
        at = self._positions(offset, up)
        assert up is not None, f"the {self.spring_bases!r} schedule needs up, the world's vertical in {{C}}"
        if self.spring_bases == "share":
            others = load_sharing_bases(q, up, self.params)
        else:  # "support": accelerating as their offset makes the centre (5.6-5.7)
            assert omega is not None, "the 'support' schedule needs the shell's angular velocity omega"
            specific_force = acceleration_for_offset(offset, self.inertia, self.params) - self.params.gravity[2] * up
            others = supporting_bases(
                at, specific_force, omega, self.params, self._base_low, self._base_high, self.support_fraction
            )
        if self.spring_feedforward == "target":
            if extension is None:
                raise ValueError("spring_feedforward='target' needs the springs' measured extension")
            q, others = self._on_target_extension(q, others, at - others - self.params.spring_free_length, extension)
        return self._servo.action_of(np.concatenate([q, others], axis=-1)).astype(np.float32)

    def _positions(self, offset: np.ndarray, up: np.ndarray | None) -> np.ndarray:
        """Mass positions (m) for the masses' centre at ``offset`` ({C}): the steering law (5.4-5.5),
        or with the tuning's ``reach`` the whole range the masses can hold, preferring where their
        springs carry them (:func:`allocate` within :meth:`mass_ranges`)."""
        if not self.tuning.reach:
            return steering_law(offset, self.params.mass_home)
        assert up is not None, "the reach allocation needs up, the world's vertical in {C}"
        low, high, preferred = self.mass_ranges(up)
        return allocate(horizontal(offset, up), up, low, high, self.params.mass_home, preferred)[0]

    def mass_ranges(self, up: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """``(low, high, preferred)``: each mass's range (m, ``(..., 4)``) at rest with the world's
        vertical ``up`` ({C}), and where springs tie the masses to bases, the ranges where a spring
        carries its mass's whole load (``None`` without springs: there every position costs the same).

        The range is the setpoint range, and where a spring ties the mass to a base, the positions
        whose spring force its motor holds within :data:`REACH_FORCE_SHARE` of its force limit with
        the base anywhere in the schedule's range (at home for ``"home"``). Statics only: the mass
        motor carries ``G_i + k (q_i - q_s,i - l_s)``, ``G_i = m g (p_i . up)`` (eq. 3.21), which is
        zero at ``q_i = q_s,i + l_s - G_i / k``.
        """
        shape = np.shape(up)[:-1] + (4,)
        low, high = np.broadcast_to(self._mass_low, shape), np.broadcast_to(self._mass_high, shape)
        params = self.params
        if not params.has_springs or params.spring_stiffness == 0.0:
            return low, high, None
        if params.moving_spring_bases and self.spring_bases != "home":
            base_low, base_high = self._base_low, self._base_high
        else:
            base_low = base_high = np.full(4, params.spring_base_home)
        load = params.mass * -params.gravity[2] * (np.asarray(up) @ SPOKE_AXES.T)
        force = REACH_FORCE_SHARE * self._force_limit
        k, free = params.spring_stiffness, params.spring_free_length
        low = np.maximum(low, base_low + free - (force + load) / k)
        high = np.maximum(low, np.minimum(high, base_high + free + (force - load) / k))
        carried = (np.clip(base_low + free - load / k, low, high), np.clip(base_high + free - load / k, low, high))
        return low, high, carried

    def _on_target_extension(self, q: np.ndarray, bases: np.ndarray, target: np.ndarray, measured: np.ndarray):
        """Mass and base setpoints (m) shifted so that the servo's spring feed-forward acts on the
        ``target`` extension instead of the ``measured`` one (both ``(..., 4)``, m).

        The servo adds ``k x`` with its nominal ``k`` and the measured ``x`` to the mass's force and
        takes it from the base's (eq. 5.1). When the true stiffness is ``k + dk``, the ``dk x`` left
        over pushes the mass and the base apart and so stretches ``x`` further: the extension grows
        by ``1 / (1 - dk (1/kp_mass + 1/kp_base))`` and the motors fight through the spring (loop
        gain 0.96 at 1600 N/m and -20 %). Shifting the setpoints by ``k (x_t - x) / kp`` turns the
        feed-forward into ``k x_t`` of the extension the schedule asks for: no loop through the
        measured extension is left, and the servos settle at ``x = x_t (1 + k L) / (1 + (k + dk) L)``
        with ``L = 1/kp_mass + 1/kp_base`` (within 4 % of the spring force asked for at 1600 N/m, 10 %
        at 400 N/m, for a stiffness within +-20 %).
        """
        if self.tuning.target_band is not None:
            # Within the band of the measured extension: a spring still unloaded (the bases travelling
            # from home at an episode's start) gets no feed-forward it does not yet push with, and one
            # that overshot its target no feed-forward that yanks its mass back.
            band = self.tuning.target_band * np.abs(measured)
            target = np.clip(target, measured - band, measured + band)
        shift = self.params.spring_stiffness * (target - measured)
        return q + shift / self._servo.kp[:4], bases - shift / self._servo.kp[4:]

    def _offset(self, obs: Observation, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired offset of the masses' centre and its rate, {C}: eqs. 5.11 then 5.6-5.7, less the
        bias estimate; and the memory after this step (:func:`~rollbot_gym.control.sensing.estimate`)."""
        t, params = self.tuning, self.params
        if not (t.reaction or t.lead):
            a_d = outer_loop(obs.reference_acceleration, obs.velocity_error, obs.position_error, t.kp, t.kd)
            offset = self._limited(offset_for_acceleration(a_d, self.inertia, params))
            return offset, np.zeros_like(offset), state
        if len(self.horizons):
            reference_velocity = obs.velocity_error + obs.velocity
            jerk, snap = reference_derivatives(
                obs.position_error,
                reference_velocity,
                obs.reference_acceleration,
                obs.preview,
                self.horizons,
                self._preview_fit,
            )
        else:  # a fixed reference point
            jerk = snap = np.zeros_like(obs.position_error)
        actual, actual_rate = (horizontal(x, obs.up) for x in self._centre(obs))
        state = estimate(state, obs, actual, actual_rate, self.tuning, params, self.inertia, self.dt)
        bias = horizontal(state[..., STATE["bias"]], obs.up)
        grade = horizontal(state[..., STATE["grade"]], obs.up)  # world-fixed; zero without grade_time
        position_error, velocity_error, a_ref = obs.position_error, obs.velocity_error, obs.reference_acceleration
        if t.reaction:  # about the masses' true centre, bias included (fixed in {C}, it turns with omega),
            # from where they balance a grade (fixed in the world): at rest on it the centre is then on its reference
            position_error, velocity_error = reaction_free_errors(
                position_error,
                velocity_error,
                a_ref,
                jerk,
                actual + bias + grade,
                actual_rate + horizontal(np.cross(obs.omega, bias), obs.up),
                self.inertia,
                params,
            )
            a_ref = a_ref + params.shell_radius / -params.gravity[2] * snap
        a_d = outer_loop(a_ref, velocity_error, position_error, t.kp, t.kd)
        # Rate of a_d: the reference's jerk, and the errors' rates with the acceleration the masses give now.
        a_now = acceleration_for_offset(actual + bias + grade, self.inertia, params)
        a_d_rate = jerk + t.kd * (a_ref - a_now) + t.kp * velocity_error
        wanted = offset_for_acceleration(a_d, self.inertia, params)
        # The reach allocation shortens what the masses cannot reach itself, along its direction.
        offset = wanted - bias - grade if t.reach else self._limited(wanted - bias - grade)
        # d/dt of a world-fixed direction seen in {C} rotates with -omega; the bias is fixed in {C}, the
        # grade's pull in the world.
        offset_rate = offset_for_acceleration(a_d_rate, self.inertia, params) - np.cross(obs.omega, offset + bias)
        return offset, offset_rate, state

    def _centre(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """The masses' centre and its rate (:func:`masses_centre`), with the VSS robot's spring bases
        counted at their weight against a mass's (``m_s / m``): they move with the ``share`` and
        ``support`` schedules, and their momentum moves the shell as the masses' does."""
        offset, rate = masses_centre(obs.q, obs.qdot, obs.omega)
        if obs.bases is None or self.params.spring_base_mass == 0.0:
            return offset, rate
        ratio = self.params.spring_base_mass / self.params.mass
        assert obs.bases_rate is not None  # (for type checkers: observed with the bases)
        base_offset, base_rate = masses_centre(obs.bases, obs.bases_rate, obs.omega)
        return offset + ratio * base_offset, rate + ratio * base_rate

    def _limited(self, offset: np.ndarray) -> np.ndarray:
        """``offset`` shortened, direction kept, to at most :attr:`max_offset`."""
        norm = np.linalg.norm(offset, axis=-1, keepdims=True)
        return offset * np.minimum(1.0, self.max_offset / np.maximum(norm, 1e-12))
