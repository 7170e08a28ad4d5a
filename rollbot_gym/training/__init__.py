"""Learning: policies by spec and agents by sidecar, episode metrics, SB3 callbacks, training
wrappers and reward aids, SBX and RLlib integrations, and the training run itself.

Modules that need the ``train`` extra import Stable-Baselines3 themselves; importing this package
does not.
"""


def set_torch_threads(count: int) -> None:
    """``torch.set_num_threads(count)`` where torch is installed (only SB3 agents need it)."""
    try:
        import torch
    except ModuleNotFoundError:
        return
    torch.set_num_threads(count)
