"""Potential-based shaping of the holding power: a training aid for learning to use the springs.

Holding the masses against their spokes' loads is almost all the energy this robot spends (energy
study, ``docs/results/energy.md``), and on the VSS robot a spring base placed at
``q_s = q - l_s + G / k`` takes that load off the mass motor. A policy that explores with noise on
its setpoints pays far more for the noise than the springs can save (``docs/results/learning.md``,
"Why the energy alone does not teach it", measures it), so the energy term alone tells it to move
less, not to load the springs. Shaping with the potential

    Phi(s) = -energy_weight * horizon * P_hold(s)

pays a policy at once for each watt of holding power that an action removes, as much as holding
for ``horizon`` seconds would cost, and takes it back when the watt returns. ``P_hold`` is the
copper loss of the motors that hold their points still on the spokes in state ``s``:
``sum_i F_i^2 / K_m^2`` with the static load of eq. 3.21, ::

    F_i = m (g (p_i . up) - q_i (|omega|^2 - (p_i . omega)^2)) + k (q_i - q_s,i - l_s),

(:func:`~rollbot_gym.model.analytic.spoke_loads` without the centre's acceleration), plus the spring-base
motors' ``F_s,i = m_s (...) - k (q_i - q_s,i - l_s)`` (eq. 3.22) where they are direct drives; a
self-locking base holds for free. The shaping term ``gamma Phi(s') - Phi(s)`` is potential-based
(Ng, Harada and Russell 1999): with the learner's ``gamma`` it leaves the optimal policies of the
env's own reward unchanged, so the agent is still judged, and evaluated, on the env's energy.

:class:`VecHoldingShaping` adds it to a Stable-Baselines3 ``VecEnv`` of rollbot envs (under
``VecNormalize``), as rl-zoo3's ``vec_env_wrapper`` entry of a hyperparameter file. It reads the
nominal parameters; on a randomised robot the potential is an estimate, which shaping allows.

Measured (``docs/results/learning.md``, "Learning to use the springs"): shaping does not help here. The
springs' saving is a property of the current action, which the next action can undo, so the
potential's reward for it is taken back one step later and PPO's advantages see no more of it than
of the energy itself. What does help is charging the holding power once more,
:class:`VecHoldingCost` (and :class:`HoldingCost` for one env): ``-weight * P_hold(s') * dt`` per
step, not potential-based, a dense and smooth signal in the state where the charged energy of an
exploring policy is dominated by the cost of its own noise.

Requires stable-baselines3 (the ``train`` extra) for the ``VecEnv`` wrappers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from rollbot_gym.model.analytic import spoke_loads
from rollbot_gym.sim.observation import ANGULAR_VELOCITY_SCALE

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv

# What the potential reads of an env (a RollbotEnv's attributes, or its vector env's, by name).
ATTRIBUTES = ("params", "servo", "observation_structure", "motor_constant", "base_drive", "energy_weight")


class HoldingPotential:
    """``Phi`` of observations ``(n, size)`` of one robot configuration (module docstring).

    ``attributes``: the env's ``params``, ``servo``, ``observation_structure``, ``motor_constant``,
    ``base_drive`` and ``energy_weight`` (a ``RollbotEnv`` or its vector env's, by name).
    """

    def __init__(self, attributes: dict[str, Any], horizon: float):
        if not np.isfinite(horizon) or horizon < 0:
            raise ValueError(f"horizon must be a finite number of seconds >= 0, got {horizon!r}")
        self.params = attributes["params"]
        servo = attributes["servo"]
        self.blocks = dict(attributes["observation_structure"])
        self.home, self.span = servo.home, servo.span
        self.scale = -float(attributes["energy_weight"]) * horizon / float(attributes["motor_constant"]) ** 2
        self.moving_bases = "spring_base_position" in self.blocks
        self.base_motors = self.moving_bases and attributes["base_drive"] == "direct"

    def holding_power(self, observation: np.ndarray) -> np.ndarray:
        """``P_hold * K_m^2`` (N^2): the squared holding forces summed, ``(n,)``."""
        params, block = self.params, self.blocks
        up = -observation[:, block["gravity"]]
        omega = observation[:, block["angular_velocity"]] * ANGULAR_VELOCITY_SCALE
        specific_force = -params.gravity[2] * up  # a_c - g in {C} for a centre at rest
        q = self.home[:4] + self.span[:4] * observation[:, block["mass_position"]]
        force = spoke_loads(params.mass, specific_force, omega, q)
        if not params.has_springs:
            return np.sum(force * force, axis=1)
        if self.moving_bases:
            base = self.home[4:] + self.span[4:] * observation[:, block["spring_base_position"]]
        else:
            base = np.full_like(q, params.spring_base_home)
        spring = params.spring_stiffness * (q - base - params.spring_free_length)
        total = np.sum((force + spring) ** 2, axis=1)
        if self.base_motors:
            base_force = spoke_loads(params.spring_base_mass, specific_force, omega, base) - spring
            total += np.sum(base_force * base_force, axis=1)
        return total

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.scale * self.holding_power(np.asarray(observation, dtype=np.float64))


def next_observations(observation: np.ndarray, done: np.ndarray, infos: list[dict]) -> np.ndarray:
    """Each robot's state after its step: the observation, or where the episode ended (and SB3 has
    already reset it) its last one, ``info["terminal_observation"]``."""
    following = observation.copy()
    for i in np.flatnonzero(done):
        following[i] = infos[i]["terminal_observation"]
    return following


class VecHoldingShaping(VecEnvWrapper):
    """Adds ``gamma Phi(s') - Phi(s)`` (:class:`HoldingPotential`) to every robot's reward.

    ``horizon`` (s) sizes the potential; ``gamma`` must be the learner's discount. At the end of an
    episode ``s'`` is the last observation (``info["terminal_observation"]``), and ``Phi(s') = 0``
    where the episode terminated rather than being truncated. Each step's term is in
    ``info["reward_shaping"]``; the monitor below this wrapper logs the env's own reward.
    """

    def __init__(self, venv: VecEnv, horizon: float = 1.0, gamma: float = 0.99):
        super().__init__(venv)
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must lie in [0, 1], got {gamma!r}")
        self.potential = HoldingPotential({name: venv.get_attr(name, [0])[0] for name in ATTRIBUTES}, horizon)
        self.gamma = gamma
        self._last = np.zeros(venv.num_envs)

    def reset(self):
        observation = self.venv.reset()
        self._last = self.potential(cast(np.ndarray, observation))  # (a Box's: SB3 types any space's)
        return observation

    def step_wait(self):
        observation, reward, done, infos = self.venv.step_wait()
        observation = cast(np.ndarray, observation)  # (a Box's: SB3 types any space's)
        after = self.potential(next_observations(observation, done, infos))
        following = after.copy()  # Phi of the next step's start: a new episode's first observation where one ended
        if done.any():
            following[done] = self.potential(observation[done])
        terminated = done & ~np.array([info.get("TimeLimit.truncated", False) for info in infos])
        after[terminated] = 0.0
        shaping = self.gamma * after - self._last
        for info, value in zip(infos, shaping, strict=True):
            info["reward_shaping"] = float(value)
        self._last = following
        return observation, (reward + shaping).astype(reward.dtype), done, infos


def holding_cost_potential(attributes: dict[str, Any], weight: float, dt: float) -> HoldingPotential:
    """The potential whose value is the holding cost of one control step, ``-weight * P_hold * dt``."""
    if not np.isfinite(weight) or weight < 0:
        raise ValueError(f"weight must be a finite number >= 0 (1/J), got {weight!r}")
    return HoldingPotential({**attributes, "energy_weight": weight}, horizon=dt)


class HoldingCost(gym.Wrapper):
    """:class:`VecHoldingCost` for one env (``gymnasium`` API): ``-weight * P_hold(s') * dt`` added
    to each step's reward, the term in ``info["reward_holding"]``."""

    def __init__(self, env: gym.Env, weight: float = 10.0):
        super().__init__(env)
        core = cast("RollbotEnv", env.unwrapped)
        self.potential = holding_cost_potential({name: getattr(core, name) for name in ATTRIBUTES}, weight, core.dt)

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        cost = float(self.potential(np.asarray(observation)[None])[0])
        return observation, float(reward) + cost, terminated, truncated, {**info, "reward_holding": cost}


class VecHoldingCost(VecEnvWrapper):
    """Charges the holding power once more, ``-weight * P_hold(s') * dt``, on top of the env's reward.

    Not potential-based: it weighs the copper loss of holding (which the springs can take off the
    mass motors) more than the rest of the energy, with ``weight`` in 1/J. Its optimum is close to
    the env's, since holding is nearly all of this robot's energy, and it is dense and smooth in the
    state, where the charged energy of an exploring policy is dominated by the noise's own cost.
    Each step's term is in ``info["reward_holding"]``.
    """

    def __init__(self, venv: VecEnv, weight: float = 10.0):
        super().__init__(venv)
        attributes = {name: venv.get_attr(name, [0])[0] for name in ATTRIBUTES}
        self.potential = holding_cost_potential(attributes, weight, venv.get_attr("dt", [0])[0])

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        observation, reward, done, infos = self.venv.step_wait()
        cost = self.potential(next_observations(cast(np.ndarray, observation), done, infos))
        for info, value in zip(infos, cost, strict=True):
            info["reward_holding"] = float(value)
        return observation, (reward + cost).astype(reward.dtype), done, infos


class VecTrackingKernel(VecEnvWrapper):
    """A second, narrow tracking kernel for training: ``weight * exp(-(e / scale)^2)`` per step on top
    of the env's reward, ``e`` the step's ``info["tracking_error"]`` (m).

    The env's own kernel (0.05 m wide on ``line``) is flat within a centimetre: at 7 mm it still
    pays 98 % of its peak, so a policy that passes the 1 cm success test gains almost nothing by
    tracking closer. A 5 mm kernel pays 14 % at 7 mm and 85 % at 2 mm. Like :class:`VecHoldingCost`
    it changes the training reward only: the agent is evaluated, and scored, on the env's. Each
    step's term is in ``info["reward_precision"]``.
    """

    def __init__(self, venv: VecEnv, weight: float = 1.0, scale: float = 0.005):
        super().__init__(venv)
        if not np.isfinite(weight) or weight < 0:
            raise ValueError(f"weight must be a finite number >= 0 (per step), got {weight!r}")
        if not np.isfinite(scale) or scale <= 0:
            raise ValueError(f"scale must be a finite width > 0 (m), got {scale!r}")
        self.weight, self.scale = float(weight), float(scale)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        observation, reward, done, infos = self.venv.step_wait()
        error = np.array([info["tracking_error"] for info in infos])
        bonus = self.weight * np.exp(-((error / self.scale) ** 2))
        for info, value in zip(infos, bonus, strict=True):
            info["reward_precision"] = float(value)
        return observation, (reward + bonus).astype(reward.dtype), done, infos
