"""An asymmetric actor-critic: the critic reads privileged observations that the actor never sees.

With ``observe_terrain=True`` the env appends the privileged ``terrain`` block (the ground's normals
and the heights around the contact, :mod:`rollbot_gym.sim.terrain`) to every observation. A critic
that reads it judges the return of a state better, while the deployed policy, the actor, acts on
what the robot senses alone (Pinto et al. 2018's asymmetric actor-critic; the privileged-critic of
legged_gym's successors). SB3's ``ActorCriticPolicy`` builds its actor and critic on one input
width, so the actor's features are the observation with its privileged tail multiplied by zero:
the actor's output provably does not depend on it (its weights there never get a gradient, and
``tests/training/test_asymmetric.py`` perturbs the block and checks the actions stay the same).

A hyperparameter file names it as its ``policy``: ``rollbot_gym.training.asymmetric.AsymmetricActorCriticPolicy``,
with ``policy_kwargs`` ``privileged`` (the tail's width; default the terrain block's).
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from rollbot_gym.sim.observation import TERRAIN_SIZE


class WithoutPrivileged(BaseFeaturesExtractor):
    """The observation, flat, with its last ``privileged`` entries zeroed."""

    def __init__(self, observation_space: gym.spaces.Box, privileged: int = TERRAIN_SIZE):
        size = int(observation_space.shape[0])
        if not 0 < privileged < size:
            raise ValueError(f"privileged must leave some of the {size} observation entries, got {privileged}")
        super().__init__(observation_space, size)
        mask = th.ones(size)
        mask[size - privileged :] = 0.0
        self.mask: th.Tensor
        self.register_buffer("mask", mask)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return observations.flatten(1) * self.mask


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` with separate actor and critic inputs: the actor's :class:`WithoutPrivileged`,
    the critic's the whole observation."""

    def __init__(self, *args: Any, privileged: int = TERRAIN_SIZE, **kwargs: Any):
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)
        self.privileged = privileged
        # (SB3 built both extractors alike; the actor's has no parameters, so the optimiser is unchanged.)
        space = cast(gym.spaces.Box, self.observation_space)
        self.pi_features_extractor = self.features_extractor = WithoutPrivileged(space, privileged)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "privileged": self.privileged}
