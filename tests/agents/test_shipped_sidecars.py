"""The files this repository ships name the current module paths: every agent replays, and every
wrapper entry of a sidecar or hyperparameter file resolves, with the old paths' aliases
(rollbot_gym/_moved.py) switched off, as they will be once 0.5.0 removes them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from rollbot_gym import _moved
from rollbot_gym.agents.sb3 import load_agent
from rollbot_gym.agents.sidecar import find_agents
from rollbot_gym.agents.wrapping import env_wrappers, sidecar_wrappers

ROOT = Path(__file__).resolve().parents[2]
BASELINES = ROOT / "baselines"
AGENTS = find_agents(BASELINES / "agents")


@pytest.fixture
def no_aliases(monkeypatch):
    """The old paths unknown: no alias finder, no mapping, no alias module already imported."""
    monkeypatch.setattr(sys, "meta_path", [f for f in sys.meta_path if not isinstance(f, _moved._Aliases)])
    for old in _moved.MOVED:
        monkeypatch.delitem(sys.modules, old, raising=False)
    monkeypatch.setattr(_moved, "MOVED", {})


def test_the_aliases_are_off_in_the_fixture(no_aliases):
    with pytest.raises(ModuleNotFoundError):
        env_wrappers("rollbot_gym.shaping.VecHoldingCost")


@pytest.mark.parametrize("model", AGENTS, ids=[path.stem for path in AGENTS])
def test_every_shipped_agent_replays_without_the_aliases(model, no_aliases):
    env, policy = load_agent(model)
    observation, _ = env.reset(seed=0)
    action, _ = policy.predict(observation, deterministic=True)
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    env.close()


def _entries(document: dict) -> list[tuple[str, object]]:
    """Every wrapper entry of a sidecar (its own, in the sidecar's form, and its hyperparameters') or
    of a hyperparameter file's sections (rl-zoo3's form)."""
    if "algo" in document:  # a sidecar
        sections = [document.get("hyperparameters") or {}]
        found = [("sidecar", document[key]) for key in ("wrapper", "vec_env_wrapper") if document.get(key)]
    else:
        sections, found = [section for section in document.values() if isinstance(section, dict)], []
    for section in sections:
        found += [("file", section[key]) for key in ("env_wrapper", "vec_env_wrapper") if section.get(key)]
    return found


FILES = sorted(BASELINES.rglob("*.yml"))


def test_the_shipped_files_hold_wrapper_entries():
    assert sum(bool(_entries(yaml.safe_load(path.read_text()) or {})) for path in FILES) >= 10


@pytest.mark.parametrize("path", FILES, ids=[str(path.relative_to(BASELINES)) for path in FILES])
def test_every_wrapper_entry_of_the_shipped_files_resolves_without_the_aliases(path, no_aliases):
    for kind, entry in _entries(yaml.safe_load(path.read_text()) or {}):
        assert sidecar_wrappers(entry) if kind == "sidecar" else env_wrappers(entry), entry
