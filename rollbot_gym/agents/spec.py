"""Policy specs: a string such as ``controller:adaptive,support,,target`` parsed once into a
:class:`PolicySpec`, and the registry of the kinds that load them.

A spec names a kind and, after a colon, its argument; an alias (``ppo``, ``sac``) stands for a
whole spec. Each backend registers its own kind (:func:`register_loader`): ``sb3`` and the
aliases (:mod:`rollbot_gym.agents.sb3`, whose loader also replays SBX agents), ``controller``
(:mod:`rollbot_gym.agents.controller`), ``random`` (:mod:`rollbot_gym.agents.random_policy`) and
``rllib`` (:mod:`rollbot_gym.agents.rllib`); importing :mod:`rollbot_gym.agents` imports them all,
and none of them imports a learner at import time. A kind's ``parse`` checks its argument when the
spec is parsed, so a spec that cannot mean anything is refused on the command line, before any
episode runs; its ``load`` builds the policy for an env.

A loader that cannot serve an environment (no agent file for that robot and task, an optional
module missing, a file without a sidecar whose spaces do not match) raises
:class:`PolicyUnavailable`, which callers may treat as "skip" rather than as a failure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np


class Policy(Protocol):
    """What the benchmark needs of a policy: Stable-Baselines3's ``predict``."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class Kind:
    """A registered kind of spec: ``load(spec, env)`` builds its policy; ``parse(argument)`` checks
    the argument (raising ``ValueError``) and returns its fields."""

    load: Callable[[PolicySpec, gym.Env], Policy]
    parse: Callable[[str], tuple[str, ...]] = lambda argument: (argument,) if argument else ()


KINDS: dict[str, Kind] = {}
ALIASES: dict[str, str] = {}


def register_loader(
    kind: str,
    loader: Callable[[PolicySpec, gym.Env], Policy],
    parse: Callable[[str], tuple[str, ...]] | None = None,
) -> None:
    """Make ``kind`` or ``kind:ARGUMENT`` a spec that :meth:`PolicySpec.parse` understands."""
    KINDS[kind] = Kind(loader, parse) if parse is not None else Kind(loader)


def register_alias(alias: str, spec: str) -> None:
    """Make ``alias`` stand for the spec ``spec`` (``ppo`` for ``sb3:baselines/agents/ppo_{robot}_{task}.zip``)."""
    ALIASES[alias] = spec


@dataclass(frozen=True, eq=False)
class PolicySpec:
    """A policy spec, parsed: its kind, its argument as written, and the argument's fields as the
    kind reads them (``controller:adaptive,support`` has the fields ``("adaptive", "support")``).

    ``str(spec)`` is the spec as written (an alias stays its alias), and a spec equals its string
    (``SCHEDULES[0] == "controller:adaptive,home"``), so that rows read back from files compare with
    rows scored; :attr:`label` is its short name for tables.
    """

    kind: str
    argument: str = ""
    fields: tuple[str, ...] = ()
    alias: str | None = None

    @classmethod
    def parse(cls, text: str | PolicySpec) -> PolicySpec:
        """``"kind:argument"`` (or an alias of one) as a spec; a spec as it is. ``ValueError`` for an
        unknown kind or an argument its kind refuses."""
        if isinstance(text, PolicySpec):
            return text
        kind, _, argument = ALIASES.get(text, text).partition(":")
        if kind not in KINDS:
            raise ValueError(f"unknown policy {text!r}; kinds are {sorted(KINDS)}, aliases {sorted(ALIASES)}")
        return cls(kind, argument, KINDS[kind].parse(argument), text if text in ALIASES else None)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (PolicySpec, str)):
            return str(self) == str(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(str(self))

    def __str__(self) -> str:
        if self.alias is not None:
            return self.alias
        return f"{self.kind}:{self.argument}" if self.argument else self.kind

    @property
    def label(self) -> str:
        """A short name for tables: the alias or kind, or an agent file's stem without the placeholders."""
        if self.alias is not None or not self.argument:
            return str(self)
        if self.kind == "sb3":
            stem = Path(self.argument).name.removesuffix(".zip")
            return stem.replace("_{robot}", "").replace("_{task}", "")
        return str(self)

    @property
    def schedule_name(self) -> str:
        """``controller:improved,support,0.9`` -> ``support 0.9``: a controller's spring-base schedule
        in a cell (the fields after its tuning); the spec itself where it names none."""
        return " ".join(self.fields[1:]) or str(self)

    def load(self, env: gym.Env) -> Policy:
        """The policy built for ``env`` (raises :class:`PolicyUnavailable` to mean skip)."""
        return KINDS[self.kind].load(self, env)


def load_policy(spec: str | PolicySpec, env: gym.Env) -> Policy:
    """The policy a spec names, built for ``env`` (raises :class:`PolicyUnavailable` to mean skip)."""
    return PolicySpec.parse(spec).load(env)


def unique_labels(specs: list[PolicySpec]) -> dict[PolicySpec, str]:
    """Short table names of the specs; a name that two specs would share is replaced by the specs."""
    short = {spec: spec.label for spec in specs}
    names = list(short.values())
    return {spec: label if names.count(label) == 1 else str(spec) for spec, label in short.items()}
