"""SBX learners (``sbx-rl``: Stable-Baselines3's algorithms jit-compiled with JAX, the same API) for
``rollbot-gym bench-learning --algo sbx-ppo|sbx-sac|sbx-crossq``.

They train on the same ``VecEnv`` stack as SB3's (``RollbotSb3VecEnv``, ``VecNormalize``) and read the
same hyperparameter files (``sbx-ppo`` reads ``ppo.yml``). Two differences a file does not show: the
files name torch activations (``nn.Tanh``), which :func:`jax_policy_kwargs` turns into flax's
functions (``flax.linen.tanh``); and SBX's PPO does not initialise its layers orthogonally as SB3's
does by default. JAX compiles each update on its first call (seconds, counted in a timing). CrossQ
takes no ``tau`` (it has no target network): it needs a file of its own (``crossq.yml``, or --conf).

Requires the ``sbx`` extra (``pip install 'rollbot-gym[sbx]'``).
"""

from __future__ import annotations

from typing import Any

SBX_ALGOS = {"sbx-ppo": "PPO", "sbx-sac": "SAC", "sbx-crossq": "CrossQ"}


def sbx_algorithm(name: str) -> type:
    """The SBX class of ``--algo name``; a clear error when the extra is missing."""
    try:
        import sbx
    except ImportError as exc:
        raise ImportError(f"--algo {name} needs the 'sbx' extra ({exc}): pip install 'rollbot-gym[sbx]'") from exc
    return getattr(sbx, SBX_ALGOS[name])


def hyperparameter_stem(name: str) -> str:
    """The file an algorithm reads: ``sbx-ppo`` reads ``ppo.yml`` (the same arguments)."""
    return name.removeprefix("sbx-")


def jax_policy_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``policy_kwargs`` with a torch activation class (``nn.Tanh``) replaced by flax's function of
    the same name (``flax.linen.tanh``), which SBX's networks call."""
    activation = kwargs.get("activation_fn")
    if not isinstance(activation, type):
        return kwargs
    import flax.linen

    function = getattr(flax.linen, activation.__name__.lower(), None)
    if function is None:
        raise ValueError(f"activation_fn {activation.__name__}: flax.linen has no {activation.__name__.lower()!r}")
    return {**kwargs, "activation_fn": function}
