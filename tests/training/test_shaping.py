"""The holding-power potential against the servo's model, and the shaping wrapper's contract."""

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym  # noqa: F401  (registers the ids)
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.envs.sb3 import RollbotSb3VecEnv
from rollbot_gym.training.shaping import HoldingCost, HoldingPotential, VecHoldingCost, VecHoldingShaping

ATTRIBUTES = ("params", "servo", "observation_structure", "motor_constant", "base_drive", "energy_weight")
CONFIGURATIONS = [
    {"robot": "nominal"},
    {"robot": "spring"},
    {"robot": "vss", "spring_stiffness": 200.0},
    {"robot": "vss", "spring_stiffness": 400.0, "base_drive": "self_locking"},
]


def potential_of(env: RollbotEnv, horizon: float = 1.0) -> HoldingPotential:
    return HoldingPotential({name: getattr(env, name) for name in ATTRIBUTES}, horizon)


@pytest.mark.parametrize("kwargs", CONFIGURATIONS, ids=lambda k: "-".join(map(str, k.values())))
def test_the_holding_power_is_the_servos_feed_forward_at_rest(kwargs):
    """The potential's forces are eqs. 3.21/3.22 as the servo evaluates them with no centre
    acceleration: the mass motors', and the bases' where they are direct drives."""
    env = RollbotEnv(**kwargs)
    observation, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(15):  # a rolling, spinning state with loaded springs
        observation, *_ = env.step(rng.uniform(-0.4, 0.4, env.action_space.shape))
    feedforward = env.servo.feedforward(env.data.qpos, env.data.qvel, np.zeros(env.model.nv))
    held = 8 if kwargs.get("robot") == "vss" and kwargs.get("base_drive", "direct") == "direct" else 4
    potential = potential_of(env, horizon=0.5)
    np.testing.assert_allclose(
        potential.holding_power(observation[None]), [np.sum(feedforward[:held] ** 2)], rtol=1e-10
    )
    # Phi = -energy_weight * horizon * P_hold, with P_hold the copper loss in W.
    np.testing.assert_allclose(
        potential(observation[None]), -env.energy_weight * 0.5 * np.sum(feedforward[:held] ** 2) / env.motor_constant**2
    )


def test_the_nominal_robots_holding_power_does_not_depend_on_its_orientation():
    """Sum p_i p_i^T = 4/3 I: at rest with the masses at home, sum F_i^2 = 4/3 (m g)^2 (the energy study's 1.28 W)."""
    env = RollbotEnv()
    potential = potential_of(env)
    values = []
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        observation[env.observation_structure["angular_velocity"]] = 0.0
        observation[env.observation_structure["mass_position"]] = 0.0
        values.append(potential.holding_power(observation[None])[0])
    np.testing.assert_allclose(values, 4.0 / 3.0 * (env.params.mass * 9.81) ** 2, rtol=1e-9)


def test_the_support_schedule_takes_the_holding_off_the_mass_motors():
    """What the shaping rewards is what the analytic schedule does: on the self-locking robot the
    support schedule's states hold with a small fraction of the power that bases at home need."""
    power = {}
    for schedule in ("home", "support"):
        env = gym.make("rollbot_gym/RollbotVSSLocking-v1")
        controller = ComShiftController(env, spring_bases=schedule)
        potential = potential_of(env.unwrapped)
        observation, _ = env.reset(seed=7)
        samples = []
        for _ in range(200):
            observation, *_ = env.step(controller.predict(observation)[0])
            samples.append(potential.holding_power(observation[None])[0] / env.unwrapped.motor_constant**2)
        power[schedule] = np.mean(samples[50:])
    assert 1.0 < power["home"] < 2.0  # W, about the nominal robot's 1.28 W plus the springs' pull
    assert power["support"] < 0.05 * power["home"]


def test_the_shaping_telescopes_and_ends_with_the_episode():
    """With gamma = 1 the terms of an episode add up to Phi(last) - Phi(first); a truncated
    episode keeps Phi of its last observation, and the next starts from its own first."""
    venv = RollbotSb3VecEnv(2, robot="vss", spring_stiffness=200.0, max_episode_steps=30)
    venv.seed(5)
    shaped = VecHoldingShaping(venv, horizon=0.3, gamma=1.0)
    potential = shaped.potential
    first = shaped.reset()
    start = potential(first)
    total = np.zeros(2)
    rng = np.random.default_rng(1)
    for _ in range(30):
        observation, reward, done, infos = shaped.step(rng.uniform(-0.5, 0.5, (2, 8)).astype(np.float32))
        total += [info["reward_shaping"] for info in infos]
    assert done.all() and all(info["TimeLimit.truncated"] for info in infos)
    last = potential(np.stack([info["terminal_observation"] for info in infos]))
    np.testing.assert_allclose(total, last - start, rtol=1e-9, atol=1e-12)
    assert not np.allclose(last, start)  # the springs' load changed, so the check has something to add up
    # The next episode's first term is measured from its own first observation.
    np.testing.assert_allclose(shaped._last, potential(observation))


def test_the_shaped_reward_is_the_envs_plus_the_term():
    plain = RollbotSb3VecEnv(2, robot="vss", spring_stiffness=400.0, base_drive="self_locking")
    shaped = VecHoldingShaping(
        RollbotSb3VecEnv(2, robot="vss", spring_stiffness=400.0, base_drive="self_locking"), horizon=1.0, gamma=0.99
    )
    plain.seed(3)
    shaped.venv.seed(3)
    plain.reset()
    shaped.reset()
    actions = np.full((2, 8), 0.2, dtype=np.float32)
    _, reward, _, _ = plain.step(actions)
    _, shaped_reward, _, infos = shaped.step(actions)
    terms = np.array([info["reward_shaping"] for info in infos])
    assert np.all(terms != 0.0)
    np.testing.assert_allclose(shaped_reward, reward + terms, rtol=1e-6)


def test_the_holding_cost_charges_the_next_states_holding_power_over_the_control_step():
    kwargs = {"robot": "vss", "spring_stiffness": 400.0, "base_drive": "self_locking", "max_episode_steps": 3}
    plain, charged = RollbotSb3VecEnv(2, **kwargs), VecHoldingCost(RollbotSb3VecEnv(2, **kwargs), weight=10.0)
    plain.seed(4)
    charged.venv.seed(4)
    plain.reset()
    charged.reset()
    env = RollbotEnv(robot="vss", spring_stiffness=400.0, base_drive="self_locking")
    power = potential_of(env).holding_power  # N^2; over K_m^2 in W
    for step in range(3):  # the last step ends the episodes: its cost is of the last observation
        actions = np.full((2, 8), 0.1 * step, dtype=np.float32)
        observation, reward, done, _ = plain.step(actions)
        _, charged_reward, charged_done, infos = charged.step(actions)
        after = np.stack([info["terminal_observation"] for info in infos]) if done.all() else observation
        expected = -10.0 * power(after) / env.motor_constant**2 * env.dt
        np.testing.assert_allclose([info["reward_holding"] for info in infos], expected, rtol=1e-9)
        np.testing.assert_allclose(charged_reward, reward + expected, rtol=1e-5)
    assert charged_done.all()


def test_the_shaping_refuses_bad_arguments():
    venv = RollbotSb3VecEnv(1)
    with pytest.raises(ValueError, match="horizon"):
        VecHoldingShaping(venv, horizon=-1.0)
    with pytest.raises(ValueError, match="horizon"):
        VecHoldingShaping(venv, horizon=float("nan"))
    with pytest.raises(ValueError, match="gamma"):
        VecHoldingShaping(venv, gamma=1.5)
    with pytest.raises(ValueError, match="weight"):
        VecHoldingCost(venv, weight=-1.0)


def test_the_single_env_holding_cost_is_the_vector_ones():
    kwargs = {"robot": "vss", "spring_stiffness": 400.0, "base_drive": "self_locking"}
    env = HoldingCost(RollbotEnv(**kwargs), weight=10.0)
    venv = VecHoldingCost(RollbotSb3VecEnv(1, **kwargs), weight=10.0)
    venv.venv.seed(6)
    venv.reset()
    env.reset(seed=6)
    for step in range(4):
        action = np.full(8, 0.05 * step, dtype=np.float32)
        _, reward, _, _, info = env.step(action)
        _, vec_reward, _, vec_infos = venv.step(action[None])
        assert info["reward_holding"] == pytest.approx(vec_infos[0]["reward_holding"], rel=1e-12)
        assert reward == pytest.approx(float(vec_reward[0]), rel=1e-6)
        assert info["reward_holding"] < 0
