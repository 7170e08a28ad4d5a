"""VecTrackingKernel: a narrow tracking kernel for training, on top of the env's reward."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="VecEnv wrappers need the train extra")

from rollbot_gym.envs.sb3 import RollbotSb3VecEnv  # noqa: E402  (after the importorskip above)
from rollbot_gym.training.shaping import VecTrackingKernel  # noqa: E402  (the same)


def test_the_kernel_adds_its_term_to_the_envs_reward_and_says_it():
    plain, wrapped = RollbotSb3VecEnv(3, robot="vss"), VecTrackingKernel(RollbotSb3VecEnv(3, robot="vss"), 2.0, 0.004)
    plain.seed(4), wrapped.seed(4)
    plain.reset(), wrapped.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-0.2, 0.2, (3, 8)).astype(np.float32)
        _, reward, _, infos = plain.step(action)
        _, kernel_reward, _, kernel_infos = wrapped.step(action)
        error = np.array([info["tracking_error"] for info in infos])
        bonus = 2.0 * np.exp(-((error / 0.004) ** 2))
        np.testing.assert_allclose(kernel_reward, reward + bonus, rtol=1e-6)
        np.testing.assert_allclose([info["reward_precision"] for info in kernel_infos], bonus)
    assert 0.0 < bonus.max() <= 2.0


@pytest.mark.parametrize("weight, scale", [(-1.0, 0.005), (1.0, 0.0), (np.nan, 0.005)])
def test_a_bad_weight_or_width_is_refused(weight, scale):
    with pytest.raises(ValueError, match="weight|scale"):
        VecTrackingKernel(RollbotSb3VecEnv(1), weight, scale)
