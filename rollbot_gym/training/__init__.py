"""Learning: the run's configuration, SB3 callbacks, reward aids, SBX and RLlib integrations, and the
training run itself. Policies, agents and their episodes are :mod:`rollbot_gym.agents`'.

``rollbot_gym.training.train`` (:func:`rollbot_gym.training.run.train`) trains the agent of an
:class:`~rollbot_gym.training.experiment.Experiment` (an rl-zoo3-style hyperparameter section and
the run's settings) and returns a :class:`~rollbot_gym.training.run.TrainingRun`;
``rollbot-gym train`` builds the experiment from its options. Its pieces: :mod:`~rollbot_gym.training.hyperparams`
(the files and their sections), :mod:`~rollbot_gym.training.envs` (the vector envs),
:mod:`~rollbot_gym.training.callbacks` (evaluation, checkpoints, stop rules),
:mod:`~rollbot_gym.training.interrupt` (stopping on a signal) and :mod:`~rollbot_gym.training.atomic`
(files written whole or not at all).

Modules that need the ``train`` extra import Stable-Baselines3 themselves; importing this package
does not (``train``, ``TrainingRun`` and ``Experiment`` are imported on first use).
"""

from typing import Any

__all__ = ["Experiment", "TrainingRun", "set_torch_threads", "train"]


def set_torch_threads(count: int) -> None:
    """``torch.set_num_threads(count)`` where torch is installed (only SB3 agents need it)."""
    try:
        import torch
    except ModuleNotFoundError:
        return
    torch.set_num_threads(count)


def __getattr__(name: str) -> Any:
    if name in ("train", "TrainingRun"):
        from rollbot_gym.training import run

        return getattr(run, name)
    if name == "Experiment":
        from rollbot_gym.training.experiment import Experiment

        return Experiment
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
