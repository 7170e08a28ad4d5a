"""The VSS options of 0.3: spring-base actions as extensions, the servo's setpoints observed, and
the first command after a reset."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.tunings import TARGET_BAND, TUNINGS
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.sim.servo import EXTENSION_LOAD, MIN_SPRING_LENGTH

V2 = rollbot_gym.RECOMMENDED_ID


def test_an_extension_action_sets_the_springs_extension_from_its_masss_setpoint():
    env = gym.make(V2, base_action="extension")
    servo, params = env.unwrapped.servo, env.unwrapped.params
    span = servo.extension_span
    assert span == pytest.approx(EXTENSION_LOAD * params.mass / params.spring_stiffness)  # 12.3 mm at 1600 N/m
    action = np.array([[0.2, -0.1, 0.0, 0.3, 0.5, -0.5, 0.0, 1.0]])
    setpoint = servo.setpoints(action.copy())
    masses = servo.home[:4] + servo.span[:4] * action[0, :4]
    np.testing.assert_allclose(setpoint[0, :4], masses)
    np.testing.assert_allclose(setpoint[0, 4:], masses - params.spring_free_length - span * action[0, 4:])
    np.testing.assert_allclose(servo.action_of(setpoint), action, atol=1e-12)  # its inverse
    # The compiled step sets the same setpoints as the Python map.
    core = env.unwrapped.core
    data = env.unwrapped.data
    env.reset(seed=0)
    compiled, _ = core.commands(action, data.qpos[None], data.qvel[None], data.qacc[None])
    np.testing.assert_allclose(compiled, setpoint)


def test_an_extension_is_held_within_the_bases_range_and_below_its_mass():
    env = gym.make("rollbot_gym/RollbotVSSLocking-v1", base_action="extension")  # 400 N/m: a 49 mm span
    servo = env.unwrapped.servo
    setpoint = servo.setpoints(np.array([[-1.0, 1.0, 0.0, 0.0, -1.0, 1.0, -1.0, 0.0]]))[0]
    assert np.all(setpoint[4:] >= servo.setpoint_low[4:] - 1e-12)
    assert np.all(setpoint[4:] <= setpoint[:4] - MIN_SPRING_LENGTH + 1e-12)


def test_the_controller_gives_the_same_setpoints_whatever_the_base_action():
    """The controller writes setpoints through the servo's inverse map, so an episode is the same in
    both action spaces where the extension stays within its span: the target feed-forward's band (the
    slope tuning's) keeps it there as the bases leave home, which the flat tunings' unbanded shift
    does not."""
    tuning = dataclasses.replace(TUNINGS["adaptive"], target_band=TARGET_BAND)
    traces = {}
    for mode in ("position", "extension"):
        env = gym.make(V2, base_action=mode, timestep=0.005, frame_skip=4)
        controller = ComShiftController(env, tuning)
        obs, _ = env.reset(seed=1)
        positions = []
        for _ in range(50):
            obs, *_ = env.step(controller.predict(obs)[0])
            positions.append(env.unwrapped.data.qpos.copy())
        traces[mode] = np.array(positions)
    np.testing.assert_allclose(traces["extension"], traces["position"], atol=1e-6)


def test_base_action_is_checked():
    with pytest.raises(ValueError, match="base_action"):
        gym.make(V2, base_action="force")
    with pytest.raises(ValueError, match="VSS"):
        gym.make("rollbot_gym/RollbotNominal-v1", base_action="extension")


@pytest.mark.parametrize("env_id", ["rollbot_gym/RollbotNominal-v1", V2])
def test_observed_setpoints_are_the_servos_last_step_after_the_default_observation(env_id):
    plain, observed = gym.make(env_id), gym.make(env_id, observe_setpoints=True)
    n = plain.action_space.shape[0]
    blocks = observed.unwrapped.observation_structure
    assert blocks["setpoint"] == slice(plain.observation_space.shape[0], plain.observation_space.shape[0] + n)
    assert "setpoint" not in plain.unwrapped.observation_structure
    first, _ = observed.reset(seed=2)
    np.testing.assert_array_equal(first[blocks["setpoint"]], np.zeros(n))  # action 0 until the first step
    np.testing.assert_array_equal(first[:-n], plain.reset(seed=2)[0])
    servo = observed.unwrapped.servo
    np.testing.assert_array_equal(observed.unwrapped._setpoint[0], servo.home)
    rng = np.random.default_rng(0)
    for _ in range(5):
        action = rng.uniform(-1.2, 1.2, n).astype(np.float32)  # some beyond the range: clipped
        obs, *_ = observed.step(action)
        expected = (servo.setpoints(np.clip(action, -1, 1)[None].astype(float)) - servo.home) / servo.span
        np.testing.assert_allclose(obs[blocks["setpoint"]], expected[0])
        np.testing.assert_array_equal(obs[:-n], plain.step(action)[0])


def test_the_batched_env_observes_the_same_setpoints():
    single = gym.make(V2, observe_setpoints=True)
    batched = gym.make_vec(V2, num_envs=2, observe_setpoints=True)
    obs, _ = batched.reset(seed=5)
    np.testing.assert_array_equal(obs[0], single.reset(seed=5)[0])
    action = single.action_space.sample()
    obs, *_ = batched.step(np.stack([action, action]))
    np.testing.assert_array_equal(obs[0], single.step(action)[0])


def test_a_history_holds_the_last_observations_latest_first():
    """history=N: this step's blocks as without it, then the N - 1 observations before it, latest first;
    at a reset the first observation stands for the steps before it; the controller reads it unchanged."""
    from rollbot_gym.control.controllers import ComShiftController

    plain, stacked = RollbotEnv(robot="vss"), RollbotEnv(robot="vss", history=3)
    frame = plain.observation_space.shape[0]
    assert stacked.observation_space.shape == (3 * frame,)
    assert stacked.observation_structure["history"] == slice(frame, 3 * frame)
    obs, _ = stacked.reset(seed=4)
    plain_obs, _ = plain.reset(seed=4)
    np.testing.assert_array_equal(obs, np.tile(plain_obs, 3))
    controllers = ComShiftController(plain), ComShiftController(stacked)
    seen = [plain_obs] * 3  # the reset stands for the steps before it
    for _ in range(5):
        action = controllers[0].predict(plain_obs)[0]
        np.testing.assert_array_equal(controllers[1].predict(obs)[0], action)
        plain_obs = plain.step(action)[0]
        obs = stacked.step(action)[0]
        seen.insert(0, plain_obs)
        np.testing.assert_array_equal(obs, np.concatenate(seen[:3]))
    with pytest.raises(ValueError, match="history"):
        RollbotEnv(history=0)


def test_the_batched_env_keeps_the_same_history():
    from rollbot_gym.envs.vector import RollbotVectorEnv

    venv = RollbotVectorEnv(2, robot="nominal", history=4)
    singles = [RollbotEnv(robot="nominal", history=4) for _ in range(2)]
    obs, _ = venv.reset(seed=7)
    np.testing.assert_array_equal(obs, np.stack([env.reset(seed=7 + i)[0] for i, env in enumerate(singles)]))
    actions = np.random.default_rng(1).uniform(-0.5, 0.5, (6, 2, 4))
    for action in actions:
        obs = venv.step(action)[0]
        np.testing.assert_array_equal(obs, np.stack([env.step(a)[0] for env, a in zip(singles, action, strict=True)]))
