"""The ``random`` kind of policy spec: uniform actions from a seeded generator (``random:SEED``)."""

from __future__ import annotations

from typing import cast

import gymnasium as gym
import numpy as np

from rollbot_gym.agents.spec import PolicySpec, register_loader


class RandomPolicy:
    """Uniform actions over a Box action space, from its own seeded generator."""

    def __init__(self, action_space: gym.spaces.Box, seed: int = 0):
        self.low, self.high = action_space.low, action_space.high
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batch = np.shape(observation)[:-1]
        action = self.rng.uniform(self.low, self.high, batch + self.low.shape).astype(self.low.dtype)
        return action, state


def random_fields(argument: str) -> tuple[str, ...]:
    """``SEED`` (an integer) or nothing; ``ValueError`` for anything else."""
    if argument:
        try:
            int(argument)
        except ValueError:
            raise ValueError(f"the random spec takes an integer seed, random:SEED, got {argument!r}") from None
    return (argument,) if argument else ()


def load_random(spec: PolicySpec, env: gym.Env) -> RandomPolicy:
    """``random`` or ``random:SEED``."""
    return RandomPolicy(cast(gym.spaces.Box, env.action_space), int(spec.argument) if spec.argument else 0)


register_loader("random", load_random, random_fields)
