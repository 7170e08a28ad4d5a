"""The two ways an agent or a policy spec fails: it cannot serve this env (skip it), or its files
cannot be used at all (say which file, and what is wrong, in one line)."""

from __future__ import annotations

from pathlib import Path


class PolicyUnavailable(RuntimeError):
    """A policy cannot be built for this environment here (missing file, module or matching spaces)."""


class AgentFileError(ValueError):
    """An agent's files cannot be used: the message is one line, ``"PATH: what is wrong"``."""

    def __init__(self, path: str | Path, problem: str):
        self.path, self.problem = Path(path), " ".join(str(problem).split())  # one line
        super().__init__(f"{self.path}: {self.problem}")
