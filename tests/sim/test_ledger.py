"""The energy ledger: every energy model and base drive charged from one run, and the springs' store."""

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.sim.energy import BASE_DRIVES, ENERGY_MODELS
from rollbot_gym.sim.ledger import PARTS, Ledger, per_metre


def run(env: Ledger, steps: int = 40, seed: int = 0) -> None:
    """``steps`` seeded random actions from a seeded reset."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(steps):
        env.step(env.action_space.sample())


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"base_drive": "self_locking"},
        {"energy_model": "positive_work"},
        {"energy_model": "absolute_work", "base_drive": "self_locking"},
    ],
)
def test_the_ledger_charges_what_the_env_charged_under_its_own_model_and_drive(kwargs):
    env = Ledger(gym.make(rollbot_gym.ROBOT_IDS["vss"], **kwargs))
    run(env)
    env.check()
    assert env.totals["charged_by_env"] > 0.0
    env.totals["charged_by_env"] *= 1.01
    with pytest.raises(RuntimeError, match="the ledger charged"):
        env.check()
    env.close()


def test_the_parts_add_up_to_the_electrical_energy_and_the_models_are_ordered():
    env = Ledger(gym.make(rollbot_gym.ROBOT_IDS["vss"]))
    run(env)
    row = per_metre(env.totals, 2.0)
    assert set(row) == {f"{model}_{drive}_per_m" for model in ENERGY_MODELS for drive in BASE_DRIVES} | {
        f"{part}_{drive}_per_m" for part in PARTS for drive in BASE_DRIVES
    } | {"stored_per_m", "released_per_m"}
    assert row["electrical_direct_per_m"] == pytest.approx(2 * env.totals["electrical_direct"] / 4)
    for drive in BASE_DRIVES:
        parts = sum(row[f"{part}_{drive}_per_m"] for part in PARTS)
        assert parts == pytest.approx(row[f"electrical_{drive}_per_m"], rel=1e-9)
        assert 0.0 <= row[f"positive_work_{drive}_per_m"] <= row[f"absolute_work_{drive}_per_m"]
        assert row[f"positive_work_{drive}_per_m"] <= row[f"electrical_{drive}_per_m"]
    # a self-locking screw holds for free: only the mass motors' copper loss is left
    assert row["copper_self_locking_per_m"] < row["copper_direct_per_m"]
    env.close()


def test_the_springs_store_and_release_what_their_energy_changed_by():
    """Store less release telescopes to the springs' energy at the end less at the reset; the end's
    is the env's own figure (``info["spring_energy"]``, computed apart from the ledger's)."""
    env = Ledger(gym.make(rollbot_gym.ROBOT_IDS["spring"], spring_stiffness=400.0))
    env.reset(seed=0)
    initial = float(np.sum(env._spring_energies()))
    env.action_space.seed(0)
    for _ in range(60):
        spring_energy = env.step(env.action_space.sample())[4]["spring_energy"]
    assert env.totals["stored"] > 0.0 and env.totals["released"] > 0.0
    assert env.totals["stored"] - env.totals["released"] == pytest.approx(spring_energy - initial, abs=1e-9)
    env.close()


def test_without_driven_bases_both_drives_charge_the_same_and_a_reset_clears_the_totals():
    env = Ledger(gym.make(rollbot_gym.ROBOT_IDS["nominal"]))
    run(env)
    for model in ENERGY_MODELS:
        assert env.totals[f"{model}_direct"] == pytest.approx(env.totals[f"{model}_self_locking"], rel=1e-12)
    assert env.totals["stored"] == env.totals["released"] == 0.0
    assert env.totals["bases_direct"] == env.totals["bases_self_locking"] == 0.0
    env.reset(seed=1)
    assert not any(env.totals.values())
    env.close()
