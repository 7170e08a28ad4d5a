"""The reward: each term is its weight times the physical quantity it names, and the terms sum to it."""

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym  # noqa: F401  (registers the IDs)
from rollbot_gym.sim.rewards import REWARD_TERMS, REWARD_V0, REWARD_V1, RewardWeights, reward_terms


def _roll(env_id: str, steps: int, seed: int = 3, **kwargs):
    """Steps of a seeded episode under a fixed push of the masses, with the centre's velocity and the
    reference read from the env after each step."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    core, records = env.unwrapped, []
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    for _ in range(steps):
        _, reward, _, _, info = env.step(action)
        reference = core.reference()
        records.append((reward, info, core.data.qvel[0:2].copy(), reference["velocity"]))
    return core, records


@pytest.mark.parametrize("env_id", ["rollbot_gym/RollbotNominal-v1", "rollbot_gym/RollbotVSS-v1"])
def test_each_term_is_its_weight_times_its_quantity(env_id):
    weights = {"tracking_weight": 0.7, "distance_weight": 3.0, "velocity_weight": 1.5, "energy_weight": 2.0}
    core, records = _roll(env_id, 60, **weights)
    scale = core.task.tracking_scale
    for reward, info, velocity, reference_velocity in records:
        error = info["tracking_error"]
        assert info["reward_tracking"] == pytest.approx(0.7 * np.exp(-((error / scale) ** 2)), rel=1e-12)
        assert info["reward_distance"] == pytest.approx(-3.0 * error, rel=1e-12)
        assert info["reward_velocity"] == pytest.approx(-1.5 * np.linalg.norm(reference_velocity - velocity), rel=1e-9)
        assert info["reward_energy"] == pytest.approx(-2.0 * info["energy"], rel=1e-12)
        assert reward == pytest.approx(sum(info[name] for name in REWARD_TERMS), rel=1e-12)
    # The push rolls the robot off its line: the long-range terms grow with the error.
    errors = [info["tracking_error"] for _, info, _, _ in records]
    assert errors[-1] > 5 * errors[0] and records[-1][1]["reward_distance"] < records[0][1]["reward_distance"]


def test_v1_is_the_default_and_v0_keeps_the_first_reward():
    v1 = gym.make("rollbot_gym/RollbotNominal-v1").unwrapped
    assert v1.weights == RewardWeights(**{k.removesuffix("_weight"): v for k, v in REWARD_V1.items()})
    assert gym.spec("rollbot_gym/RollbotNominal-v0").kwargs == {"robot": "nominal", **REWARD_V0}
    _, records = _roll("rollbot_gym/RollbotNominal-v0", 20)
    for reward, info, _, _ in records:
        assert info["reward_distance"] == 0.0 and info["reward_velocity"] == 0.0
        assert info["reward_energy"] == pytest.approx(-10.0 * info["energy"], rel=1e-12)
        assert reward == pytest.approx(info["reward_tracking"] + info["reward_energy"], rel=1e-12)


def test_the_distance_term_has_a_slope_where_the_kernel_is_flat():
    far, farther = np.array([1.0]), np.array([1.1])  # m, twenty kernel widths off
    terms = [reward_terms(e, np.zeros(1), np.zeros(1), 0.05, RewardWeights(1.0, 2.0, 1.0, 1.0)) for e in (far, farther)]
    assert terms[0]["reward_tracking"] == pytest.approx(terms[1]["reward_tracking"], abs=1e-100)
    assert terms[1]["reward_distance"] - terms[0]["reward_distance"] == pytest.approx(-0.2)


@pytest.mark.parametrize("field, value", [("distance", -1.0), ("velocity", float("nan")), ("energy", "1e-3")])
def test_weights_are_checked(field, value):
    values = {"tracking": 1.0, "distance": 1.0, "velocity": 1.0, "energy": 1.0, field: value}
    with pytest.raises(ValueError, match=f"{field}_weight"):
        RewardWeights(**values)
