"""What every command shares: how its parser is built, the env-ID and seed arguments, and where
defaults resolve (the working directory, then the package; never a repository checkout).

This is the only module of :mod:`rollbot_gym.cli` that the others import.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import rollbot_gym
from rollbot_gym.agents.sidecar import AGENTS_DIR
from rollbot_gym.training.experiment import Experiment
from rollbot_gym.training.hyperparams import (
    hyperparameter_file,  # noqa: F401  (the commands' --conf default)
    parse_env_kwargs,
)

DEFAULT_ENV_ID = rollbot_gym.RECOMMENDED_ID  # every command's --env-id default
AGENTS = AGENTS_DIR  # baselines/agents, relative: the working directory's


def command_parser(name: str, description: str | None) -> argparse.ArgumentParser:
    """The parser of ``rollbot-gym NAME``, its help text as written (plain text, no reflow)."""
    return argparse.ArgumentParser(
        prog=f"rollbot-gym {name}", description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )


def env_ids_text() -> str:
    """The registered IDs for help texts, the recommended one first and marked."""
    others = [
        env_id for env_id in (*rollbot_gym.ENV_IDS, *rollbot_gym.LOCKING_IDS) if env_id != rollbot_gym.RECOMMENDED_ID
    ]
    return f"{rollbot_gym.RECOMMENDED_ID} (recommended: least energy), " + ", ".join(others)


def add_env_id(p: argparse.ArgumentParser, default: str = DEFAULT_ENV_ID, *aliases: str) -> None:
    """``--env-id`` (and ``aliases``, e.g. rl-zoo3's ``--env``): a registered ID."""
    p.add_argument(
        "--env-id",
        *aliases,
        default=default,
        metavar="ID",
        help=f"a registered env ID: {env_ids_text()} (default {default})",
    )


def parse_seeds(items: list[str]) -> list[int]:
    """Seeds from integers and inclusive ranges: ``["0..4", "10"]`` -> ``[0, 1, 2, 3, 4, 10]``."""
    seeds: list[int] = []
    for item in items:
        first, sep, last = item.partition("..")
        seeds += list(range(int(first), int(last) + 1)) if sep else [int(item)]
    if not seeds:
        raise ValueError("no seeds")
    return seeds


def agents_folder() -> Path | None:
    """``baselines/agents`` of the working directory, where it exists (agents are not in the wheel)."""
    return AGENTS if AGENTS.is_dir() else None


def experiment(args: argparse.Namespace, **fields: Any) -> Experiment:
    """The :class:`~rollbot_gym.training.experiment.Experiment` of a training command's options
    (``train``'s and ``bench-learning``'s share these), with the command's own ``fields``."""
    return Experiment(
        args.env_id,
        algo=args.algo,
        hyperparams=args.conf,
        env_kwargs=parse_env_kwargs(args.env_kwargs),
        task=args.task,
        n_envs=args.n_envs,
        vec_env=args.vec_env,
        nthread=args.nthread,
        torch_threads=args.torch_threads,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        eval_envs=args.eval_envs,
        out=args.out,
        **fields,
    )
