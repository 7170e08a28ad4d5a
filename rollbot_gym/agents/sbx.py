"""SBX's algorithms (``sbx-rl``: Stable-Baselines3's learners jit-compiled with JAX), by the names
``rollbot-gym`` gives them: their saved agents replay through the SB3 loader
(:mod:`rollbot_gym.agents.sb3`), which finds the class here. Training them is
:mod:`rollbot_gym.training.sbx_algos`. Requires the ``sbx`` extra (``pip install 'rollbot-gym[sbx]'``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

SBX_ALGOS = {"sbx-ppo": "PPO", "sbx-sac": "SAC", "sbx-crossq": "CrossQ"}


def sbx_algorithm(name: str) -> type[BaseAlgorithm]:
    """The SBX class of ``--algo name``; a clear error when the extra is missing."""
    try:
        import sbx
    except ImportError as exc:
        raise ImportError(f"--algo {name} needs the 'sbx' extra ({exc}): pip install 'rollbot-gym[sbx]'") from exc
    return getattr(sbx, SBX_ALGOS[name])
