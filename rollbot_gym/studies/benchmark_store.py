"""The benchmark's scored rows kept as it goes, so that an interrupted run resumes where it stopped.

Each row, once its episodes are scored, is written whole (:mod:`rollbot_gym.training.atomic`) as one
JSON file of :class:`RowStore`'s folder: its per-episode metrics and the paths of its first episode
(for the trajectory figure). A rerun with the same
arguments reads a row back instead of scoring it again where the file's key matches: the env and
its arguments, the row's name and spec, the seeds, the package's version and, for an agent, its
model file's size and modification time. The command clears the folder once its outputs are
written. What the key cannot see, a change to the code between the two runs, is the user's to
clear: delete the folder to score every row again.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import rollbot_gym
from rollbot_gym.agents.episodes import Episode
from rollbot_gym.training import atomic


@dataclass
class Stored:
    """What a kept row holds: its episodes' metrics and its first episode."""

    metrics: list[dict[str, float]]
    example: Episode


def row_key(env_key: str, label: str, spec: str, agent: str | None, seeds: list[int]) -> str:
    """The hash that names a row's file: what decides its episodes (module docstring)."""
    model = None
    if agent is not None:
        stat = Path(agent).stat()
        model = [str(Path(agent).resolve()), stat.st_size, stat.st_mtime_ns]
    text = json.dumps([env_key, label, spec, model, seeds, rollbot_gym.__version__], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


class RowStore:
    """The folder of kept rows, one ``<key>.json`` each."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)

    def __len__(self) -> int:
        return len(list(self.folder.glob("*.json"))) if self.folder.is_dir() else 0

    def load(self, key: str) -> Stored | None:
        """The row kept under ``key``, or None (none kept, or a file that does not read)."""
        path = self.folder / f"{key}.json"
        try:
            document = json.loads(path.read_text())
            example = Episode(
                document["seed"],
                document["total_mass"],
                document["gravity"],
                document["energy_model"],
                positions=[np.asarray(p) for p in document["positions"]],
                references=[np.asarray(p) for p in document["references"]],
            )
            metrics = [{k: (np.nan if v is None else v) for k, v in m.items()} for m in document["metrics"]]
            return Stored(metrics, example)
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def save(self, key: str, stored: Stored) -> None:
        example = stored.example
        document = {
            "metrics": [{k: (v if np.isfinite(v) else None) for k, v in m.items()} for m in stored.metrics],
            "seed": example.seed,
            "total_mass": example.total_mass,
            "gravity": example.gravity,
            "energy_model": example.energy_model,
            "positions": np.asarray(example.positions).tolist(),
            "references": np.asarray(example.references).tolist(),
        }
        atomic.write_text(self.folder / f"{key}.json", json.dumps(document, default=float))

    def clear(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)
