"""SBX learners (``sbx-rl``: Stable-Baselines3's algorithms jit-compiled with JAX, the same API) for
``rollbot-gym bench-learning --algo sbx-ppo|sbx-sac|sbx-crossq``.

They train on the same ``VecEnv`` stack as SB3's (``RollbotSb3VecEnv``, ``VecNormalize``) and read the
same hyperparameter files (``sbx-ppo`` reads ``ppo.yml``). :func:`jax_policy_kwargs` mends two
differences a file does not show: the files name torch activations (``nn.Tanh``), which it turns
into flax's functions (``flax.linen.tanh``); and SB3's PPO initialises its layers orthogonally by
default (``ortho_init=True``, the action layer scaled by 0.01, so the first actions are near zero)
while SBX's does not, so it turns SBX's ``ortho_init`` (the action layer's 0.01) on where a file
leaves it unsaid: without it the first policy's mean actions are O(1), and PPO learns to track
far more slowly. JAX compiles each update on its first call (seconds, counted in a timing). CrossQ
takes no ``tau`` (it has no target network): it needs a file of its own (``crossq.yml``, or --conf).

Requires the ``sbx`` extra (``pip install 'rollbot-gym[sbx]'``). The names and classes are
:mod:`rollbot_gym.agents.sbx`'s, which replays the agents.
"""

from __future__ import annotations

from typing import Any


def hyperparameter_stem(name: str) -> str:
    """The file an algorithm reads: ``sbx-ppo`` reads ``ppo.yml`` (the same arguments)."""
    return name.removeprefix("sbx-")


def jax_policy_kwargs(kwargs: dict[str, Any], name: str) -> dict[str, Any]:
    """``policy_kwargs`` of ``--algo name`` with a torch activation class (``nn.Tanh``) replaced by
    flax's function of the same name (``flax.linen.tanh``), which SBX's networks call, and for
    ``sbx-ppo`` SB3's default ``ortho_init=True`` where the file does not set it."""
    if name == "sbx-ppo":
        kwargs = {"ortho_init": True, **kwargs}
    activation = kwargs.get("activation_fn")
    if not isinstance(activation, type):
        return kwargs
    import flax.linen

    function = getattr(flax.linen, activation.__name__.lower(), None)
    if function is None:
        raise ValueError(f"activation_fn {activation.__name__}: flax.linen has no {activation.__name__.lower()!r}")
    return {**kwargs, "activation_fn": function}
