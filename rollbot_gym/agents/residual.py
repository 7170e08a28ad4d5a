"""Wrappers for learning on the rolling robot.

:class:`ResidualOnController` turns the env's action into a correction of the COM-shift
controller's: the robot receives ``clip(controller(obs) + scale * action, -1, 1)``. A policy that
outputs zeros is the controller, so learning starts from a robot that already tracks and only has
to find what the controller leaves on the table (e.g. how to use the VSS spring bases). A tuning
with memory (``"adaptive"``) keeps it across the episode's steps: the wrapper clears it at reset.
:class:`rollbot_gym.training.envs.VecResidualOnController` is the same over the batched env's robots,
for training there.
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import numpy as np

from rollbot_gym.control.controllers import ComShiftController


class ResidualOnController(gym.Wrapper):
    """Actions as residuals on :class:`~rollbot_gym.control.controllers.ComShiftController`.

    ``mass_scale`` and ``base_scale`` are the residual's reach in action units (the spoke's setpoint
    span) for the masses and the VSS spring bases; ``tuning``, ``spring_bases`` (its base schedule:
    ``"home"``, ``"share"`` or ``"support"``) and ``support_fraction`` (the share of each spoke's load
    the ``"support"`` schedule puts on the spring) and ``spring_feedforward`` are the controller's; the
    defaults are the controller's of 0.2 (``improved``, bases at home, measured feed-forward), which
    the shipped residual agents were trained on. The action and observation
    spaces are the env's.
    """

    def __init__(
        self,
        env: gym.Env,
        mass_scale: float = 0.1,
        base_scale: float = 1.0,
        tuning: str | None = "improved",
        spring_bases: str | None = "home",
        support_fraction: float = 1.0,
        spring_feedforward: str | None = "measured",
    ):
        super().__init__(env)
        for name, value in (("mass_scale", mass_scale), ("base_scale", base_scale)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        self.controller = ComShiftController(
            env,
            tuning=tuning,
            spring_bases=spring_bases,
            support_fraction=support_fraction,
            spring_feedforward=spring_feedforward,
        )
        n = cast(gym.spaces.Box, env.action_space).shape[0]
        self.scale = np.where(np.arange(n) < 4, mass_scale, base_scale)
        self._observation: np.ndarray | None = None
        self._memory: np.ndarray | None = None  # the controller's, over the episode

    def combine(self, observation: np.ndarray, residual: np.ndarray, memory: np.ndarray | None = None) -> np.ndarray:
        """The action the robot receives for ``observation`` and the policy's ``residual``, with the
        controller's ``memory`` (``None``: an episode's first step)."""
        return self.combined(observation, residual, memory)[0]

    def combined(
        self,
        observation: np.ndarray,
        residual: np.ndarray,
        memory: np.ndarray | None = None,
        episode_start: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`combine`'s action, and the controller's memory after it (cleared first where
        ``episode_start``, as :meth:`ComShiftController.predict` does)."""
        base, memory = self.controller.predict(np.asarray(observation, dtype=np.float64), memory, episode_start)
        action = np.clip(base + self.scale * np.asarray(residual, dtype=np.float64), -1.0, 1.0).astype(np.float32)
        return action, memory

    def reset(self, **kwargs: Any):
        observation, info = self.env.reset(**kwargs)
        self._observation, self._memory = observation, None
        return observation, info

    def step(self, action):
        if self._observation is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape or not np.isfinite(action).all():
            raise ValueError(f"action must be a finite array of shape {self.action_space.shape}, got {action!r}")
        combined, self._memory = self.combined(self._observation, action, self._memory)
        observation, reward, terminated, truncated, info = self.env.step(combined)
        self._observation = observation
        return observation, reward, terminated, truncated, info


class ResidualPolicy:
    """A policy trained through :class:`ResidualOnController`, acting on the bare env (SB3's ``predict``).

    Its ``state`` is the residual policy's; with a controller tuning that has memory, the pair
    ``(residual policy's state, controller's memory)``.
    """

    def __init__(self, residual_policy: Any, wrapper: ResidualOnController):
        self.residual_policy = residual_policy
        self.wrapper = wrapper

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        controller = self.wrapper.controller
        if not controller.has_memory:
            residual, state = self.residual_policy.predict(observation, state, episode_start, deterministic)
            return self.wrapper.combine(observation, residual), state
        inner, memory = state if state is not None else (None, None)
        residual, inner = self.residual_policy.predict(observation, inner, episode_start, deterministic)
        action, memory = self.wrapper.combined(observation, residual, memory, episode_start)
        return action, (inner, memory)
