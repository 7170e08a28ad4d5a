"""RLlib's trained policies: the ``rllib:CHECKPOINT`` kind of policy spec, and :class:`RllibPolicy`,
which puts a trained RLModule behind the ``predict`` of stable-baselines3, so that a benchmark
written for SB3 models scores an RLlib checkpoint unchanged.

Loading one needs the ``rllib`` extra (``pip install "rollbot-gym[rllib]"``), importing this module
does not: Ray and torch are imported inside the functions that use them. Training is
:mod:`rollbot_gym.training.rllib`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from rollbot_gym.agents.errors import PolicyUnavailable
from rollbot_gym.agents.sb3 import fill_placeholders
from rollbot_gym.agents.spec import PolicySpec, register_loader


def _module_checkpoint(path: Path, module_id: str) -> Path:
    """Find the RLModule folder in an algorithm, learner-group, learner or MultiRLModule checkpoint."""
    candidates = [
        path / "learner_group" / "learner" / "rl_module" / module_id,  # Algorithm.save_to_path
        path / "learner" / "rl_module" / module_id,  # LearnerGroup
        path / "rl_module" / module_id,  # Learner
        path / module_id,  # MultiRLModule
        path,  # the RLModule itself
    ]
    for candidate in candidates:  # deepest first: a MultiRLModule folder holds the same files
        if (candidate / "class_and_ctor_args.pkl").is_file() and any(candidate.glob("module_state*")):
            return candidate
    raise FileNotFoundError(f"no RLModule {module_id!r} found in the checkpoint {path}")


class RllibPolicy:
    """A trained RLlib RLModule behind the ``predict`` of stable-baselines3.

    ``predict`` runs the module's inference forward pass (``deterministic=True``: the mean of the
    action distribution) or its exploration pass (``False``: a sample), then maps the action onto
    the env's bounds as RLlib's default module-to-env connector does (``normalize_actions``: from
    [-1, 1] to ``[low, high]``, clipped; the identity on ``rollbot_gym``'s ``Box(-1, 1)``).

    Observations are cast to float32, as RLlib's env-to-module connector does. Connectors added to
    the training config (an observation filter, frame stacking, ...) are not replayed here: the
    module must take the env's raw observation, as with RLlib's defaults.
    """

    def __init__(self, module: Any, normalize_actions: bool = True, clip_actions: bool = False):
        if module.is_stateful():
            raise ValueError("RllibPolicy supports stateless RLModules only (no LSTM/attention)")
        self.module = module
        self.module.eval()
        self.observation_space = module.observation_space
        self.action_space = module.action_space
        self.normalize_actions = normalize_actions
        self.clip_actions = clip_actions

    @classmethod
    def from_checkpoint(cls, path: str | Path, module_id: str | None = None, **kwargs: Any) -> RllibPolicy:
        """Load the policy from a checkpoint written by ``Algorithm.save_to_path`` (or an RLModule's).

        ``module_id`` defaults to RLlib's ``default_policy``; ``kwargs`` go to the constructor.
        """
        from ray.rllib.core import DEFAULT_MODULE_ID
        from ray.rllib.core.rl_module.rl_module import RLModule

        folder = _module_checkpoint(Path(path).expanduser().resolve(), module_id or DEFAULT_MODULE_ID)
        return cls(RLModule.from_checkpoint(folder), **kwargs)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for one observation, or a batch of them, and ``None`` for the (absent) state."""
        import torch
        from ray.rllib.core.columns import Columns
        from ray.rllib.utils.spaces.space_utils import clip_action, unsquash_action

        obs = np.asarray(observation, dtype=np.float32)
        shape = self.observation_space.shape
        single = obs.shape == shape
        if not single and obs.shape[1:] != shape:
            raise ValueError(f"observation must have shape {shape} or (n, *{shape}), got {obs.shape}")
        batch = {Columns.OBS: torch.from_numpy(obs[None] if single else obs)}
        with torch.no_grad():
            if deterministic:
                out = self.module.forward_inference(batch)
                dist_cls = self.module.get_inference_action_dist_cls()
            else:
                out = self.module.forward_exploration(batch)
                dist_cls = self.module.get_exploration_action_dist_cls()
            if Columns.ACTIONS in out:
                action = out[Columns.ACTIONS]
            else:
                dist = dist_cls.from_logits(out[Columns.ACTION_DIST_INPUTS])
                action = (dist.to_deterministic() if deterministic else dist).sample()
        action = action.cpu().numpy()
        if self.normalize_actions:
            action = unsquash_action(action, self.action_space)
        elif self.clip_actions:
            action = clip_action(action, self.action_space)
        dtype = getattr(self.action_space, "dtype", None)
        action = np.asarray(action, dtype=dtype)
        return (action[0] if single else action), None


def _rllib_fields(argument: str) -> tuple[str, ...]:
    if not argument:
        raise ValueError("the rllib spec needs a checkpoint: rllib:path/to/checkpoint")
    return (argument,)


def load_rllib(spec: PolicySpec, env: gym.Env) -> RllibPolicy:
    """``rllib:CHECKPOINT`` (placeholders as for ``sb3``): the checkpoint's policy behind :class:`RllibPolicy`."""
    path = fill_placeholders(spec.argument, env)
    if not path.exists():
        raise PolicyUnavailable(f"no checkpoint {path}")
    try:
        return RllibPolicy.from_checkpoint(path)  # imports ray
    except ImportError as exc:
        raise PolicyUnavailable(f"RLlib policies need ray: {exc}") from exc


register_loader("rllib", load_rllib, _rllib_fields)
