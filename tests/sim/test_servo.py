"""The servo's action map and gains as documented, and the residual wrapper's contract."""

import numpy as np
import pytest

from rollbot_gym.agents.residual import ResidualOnController
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.sim.servo import MIN_SPRING_LENGTH


def test_the_action_map_is_the_documented_one():
    """The env docstring's table: masses 0.04 / 0.14 / 0.24 m, VSS bases 0.02 / 0.07 / 0.12 m at a = -1 / 0 / 1."""
    servo = RollbotEnv(robot="vss").servo
    np.testing.assert_allclose(servo.setpoint_low, [0.04] * 4 + [0.02] * 4, atol=1e-12)
    np.testing.assert_allclose(servo.home, [0.14] * 4 + [0.07] * 4, atol=1e-12)
    np.testing.assert_allclose(servo.setpoint_high, [0.24] * 4 + [0.12] * 4, atol=1e-12)
    np.testing.assert_allclose(servo.kp, [1000.0] * 4 + [500.0] * 4)
    np.testing.assert_allclose(servo.kv, [63.0] * 4 + [10.0] * 4)


def test_action_of_inverts_setpoints_and_keeps_the_spring_length():
    servo = RollbotEnv(robot="vss").servo
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (50, 8))
    actions[:, 4:] = np.minimum(actions[:, 4:], actions[:, :4])  # bases below their masses
    setpoints = servo.setpoints(actions)
    assert np.all(setpoints[:, 4:] <= setpoints[:, :4] - MIN_SPRING_LENGTH + 1e-12)
    kept = setpoints[:, 4:] < setpoints[:, :4] - MIN_SPRING_LENGTH - 1e-9  # not moved by the spring-length rule
    np.testing.assert_allclose(servo.action_of(setpoints)[:, :4], actions[:, :4], atol=1e-12)
    np.testing.assert_allclose(servo.action_of(setpoints)[:, 4:][kept], actions[:, 4:][kept], atol=1e-12)
    np.testing.assert_array_equal(servo.action_of(servo.home + 10.0), np.ones(8))
    np.testing.assert_array_equal(servo.action_of(servo.home - 10.0), -np.ones(8))


def test_the_residual_wrapper_checks_its_inputs():
    env = RollbotEnv()
    wrapper = ResidualOnController(env)
    np.testing.assert_array_equal(wrapper.scale, [0.1] * 4)  # the documented default reach
    # On the VSS robot the spring bases get a reach of their own, by default the whole span.
    np.testing.assert_array_equal(ResidualOnController(RollbotEnv(robot="vss")).scale, [0.1] * 4 + [1.0] * 4)
    with pytest.raises(RuntimeError, match="reset"):
        wrapper.step(np.zeros(4))
    wrapper.reset(seed=0)
    for bad in (np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(3)):
        with pytest.raises(ValueError, match="finite array of shape"):
            wrapper.step(bad)
    for kwargs in ({"mass_scale": -0.1}, {"mass_scale": np.inf}, {"base_scale": np.nan}):
        with pytest.raises(ValueError, match="finite number >= 0"):
            ResidualOnController(env, **kwargs)


def test_the_residual_adds_its_scaled_action_to_the_controllers():
    env = RollbotEnv(robot="vss", spring_stiffness=200.0)
    wrapper = ResidualOnController(env, mass_scale=0.1, base_scale=0.5)
    obs, _ = wrapper.reset(seed=0)
    base = wrapper.controller.act(obs)
    residual = np.array([0.5, -0.5, 0.0, 20.0, -0.2, 0.2, 0.0, -20.0])
    expected = np.clip(base + np.array([0.1] * 4 + [0.5] * 4) * residual, -1.0, 1.0)
    np.testing.assert_allclose(wrapper.combine(obs, residual), expected, atol=1e-7)
    assert wrapper.combine(obs, residual)[3] == 1.0 and wrapper.combine(obs, residual)[7] == -1.0
    np.testing.assert_array_equal(
        ResidualOnController(env, mass_scale=0.0).combine(obs, np.ones(8))[:4], base[:4].astype(np.float32)
    )  # zero reach: the controller alone


def test_the_residual_policy_acts_deterministically_unless_told_otherwise():
    """A trained residual replays on the bare env as controller + scale * residual; by default it
    asks its policy for the deterministic action (evaluation), and passes the recurrent state on."""
    from rollbot_gym.agents.residual import ResidualPolicy

    class Recorder:  # stands in for an SB3 model: a fixed residual, and the arguments it was given
        def __init__(self):
            self.calls: list[tuple] = []

        def predict(self, observation, state, episode_start, deterministic):
            self.calls.append((state, episode_start, deterministic))
            return np.full(4, 0.5), "next state"

    env = RollbotEnv()
    wrapper, recorder = ResidualOnController(env, mass_scale=0.1), Recorder()
    policy = ResidualPolicy(recorder, wrapper)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    expected = np.clip(wrapper.controller.act(obs) + 0.1 * 0.5, -1.0, 1.0)
    np.testing.assert_allclose(action, expected, atol=1e-7)
    assert state == "next state" and recorder.calls == [(None, None, True)]
    policy.predict(obs, "state", np.array([True]), deterministic=False)
    assert recorder.calls[-1][0] == "state" and recorder.calls[-1][2] is False


def test_a_base_setpoint_stays_two_centimetres_below_its_mass():
    servo = RollbotEnv(robot="vss").servo
    setpoint = servo.setpoints(np.array([-1.0] * 4 + [1.0] * 4))  # masses low, bases high
    np.testing.assert_allclose(setpoint[:4], 0.04, atol=1e-12)
    np.testing.assert_allclose(setpoint[4:], 0.02, atol=1e-12)  # 0.04 - 0.02 m, not the asked 0.12


@pytest.mark.parametrize("robot, stiffness", [("nominal", None), ("spring", 150.0), ("vss", 300.0)])
def test_the_feed_forward_holds_every_point_still_on_its_spoke(robot, stiffness):
    """With the setpoints where the points are, only F_model acts (eqs. 3.19/3.21/3.22): it must
    cancel gravity, the springs and the shell's motion along each spoke, so MuJoCo's spoke
    accelerations vanish, in any orientation and while the shell rolls."""
    import mujoco

    env = RollbotEnv(robot=robot, **({} if stiffness is None else {"spring_stiffness": stiffness}))
    env.reset(seed=3)
    core, data = env.core, env.data
    data.qvel[env.layout.shell_angular_velocity] = [0.4, -0.3, 0.2]  # rolling and spinning
    q = data.qpos[env.layout.spoke_qpos].copy()
    # F_model reads the shell's acceleration, which depends on the forces: iterate to the fixed point.
    for _ in range(20):
        mujoco.mj_forward(env.model, data)
        _, ctrl = core.commands(core.servo.action_of(q)[None], data.qpos[None], data.qvel[None], data.qacc[None])
        data.ctrl[core.actuators] = ctrl[0] - core.servo.setpoints(core.servo.action_of(q)[None])[0] + q
    mujoco.mj_forward(env.model, data)
    assert np.abs(data.qacc[env.layout.spoke_qvel]).max() < 1e-6


@pytest.mark.parametrize(
    "robot, overrides, gravity",
    [
        ("nominal", {}, None),
        ("spring", {}, None),
        ("vss", {}, None),
        # a free length other than the base's home, and a tilted gravity (each component is read)
        ("spring", {"spring_free_length": 0.05, "spring_stiffness": 150.0}, (0.8, -1.5, -9.6)),
    ],
)
def test_the_feed_forward_is_the_analytic_spoke_load_and_the_springs(robot, overrides, gravity):
    """The compiled servo step against the analytic model it implements (eqs. 3.19/3.21/3.22), on a
    batch of random states: spoke loads of analytic.spoke_loads plus the springs' pull, setpoints as
    ``setpoints`` gives them, and ``ctrl = q_set + F_model / kp``."""
    from rollbot_gym.model import analytic
    from rollbot_gym.model.robots import RobotLayout, build_model, robot_params
    from rollbot_gym.sim.servo import SetpointServo

    model = build_model(robot, **overrides)
    if gravity is not None:
        model.opt.gravity[:] = gravity
    params, layout = robot_params(model, robot), RobotLayout.from_model(model)
    servo, rng = SetpointServo(model, params, layout), np.random.default_rng(4)
    n = 5
    qpos = np.tile(model.key("home").qpos, (n, 1))
    quat = rng.normal(size=(n, 4))
    qpos[:, layout.shell_quat] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qpos[:, layout.spoke_qpos] += rng.uniform(-0.03, 0.03, (n, layout.spoke_qpos.size))
    qvel, qacc = rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))
    actions = rng.uniform(-1, 1, (n, len(servo.home)))

    rotation = analytic.quat_to_rotation(qpos[:, layout.shell_quat])
    specific_force = np.einsum("ni,nij->nj", qacc[:, layout.shell_linear_velocity] - np.array(params.gravity), rotation)
    n_bases = layout.base_qpos.size
    axes = np.concatenate([analytic.SPOKE_AXES, analytic.SPOKE_AXES[:n_bases]])
    q = qpos[:, layout.spoke_qpos]
    expected = analytic.spoke_loads(
        np.array([params.mass] * 4 + [params.spring_base_mass] * n_bases),
        specific_force,
        qvel[:, layout.shell_angular_velocity],
        q,
        axes,
    )
    if params.has_springs:
        base = q[:, 4:] if n_bases else params.spring_base_home
        spring = params.spring_stiffness * analytic.spring_extension(q[:, :4], base, params.spring_free_length)
        expected[:, :4] += spring
        if n_bases:
            expected[:, 4:] -= spring
    np.testing.assert_allclose(servo.feedforward(qpos, qvel, qacc), expected, rtol=1e-12, atol=1e-12)
    setpoints, ctrl = servo.commands(actions, qpos, qvel, qacc)
    np.testing.assert_array_equal(setpoints, servo.setpoints(actions))
    np.testing.assert_allclose(ctrl, setpoints + expected / servo.kp, rtol=1e-12, atol=1e-12)


def test_the_feed_forward_keeps_the_states_leading_shape():
    """``feedforward`` takes states of shape ``(..., nq)``: one state gives ``(nu,)``, a ``(2, 3)``
    batch ``(2, 3, nu)``, each the flat batch's row for that state."""
    env = RollbotEnv(robot="vss", spring_stiffness=200.0)
    servo, layout, rng = env.servo, env.layout, np.random.default_rng(5)
    qpos = np.tile(env.data.qpos, (6, 1))
    quat = rng.normal(size=(6, 4))
    qpos[:, layout.shell_quat] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qpos[:, layout.spoke_qpos] += rng.uniform(-0.03, 0.03, (6, layout.spoke_qpos.size))
    qvel, qacc = rng.normal(size=(6, env.model.nv)), rng.normal(size=(6, env.model.nv))
    flat = servo.feedforward(qpos, qvel, qacc)
    assert flat.shape == (6, 8) and np.unique(flat[:, 0]).size == 6
    np.testing.assert_array_equal(servo.feedforward(qpos[2], qvel[2], qacc[2]), flat[2])
    nested = servo.feedforward(*(x.reshape(2, 3, -1) for x in (qpos, qvel, qacc)))
    np.testing.assert_array_equal(nested, flat.reshape(2, 3, 8))


def test_the_residual_passes_the_support_fraction_to_its_controller():
    """A zero residual on the support schedule at f = 0.9 is that schedule's action; f = 1 is another."""
    from rollbot_gym.control.controllers import ComShiftController

    env = RollbotEnv(robot="vss", spring_stiffness=400.0, base_drive="self_locking")
    obs, _ = env.reset(seed=2)
    wrapper = ResidualOnController(env, base_scale=0.2, spring_bases="support", support_fraction=0.9)
    assert wrapper.controller.support_fraction == 0.9
    expected = ComShiftController(
        env, "improved", spring_bases="support", support_fraction=0.9, spring_feedforward="measured"
    ).act(obs)
    np.testing.assert_array_equal(wrapper.combine(obs, np.zeros(8)), expected.astype(np.float32))
    whole = ComShiftController(env, "improved", spring_bases="support", spring_feedforward="measured").act(obs)
    assert not np.allclose(expected[4:], whole[4:])
    with pytest.raises(ValueError, match="support_fraction"):
        ResidualOnController(env, support_fraction=0.9)  # the home schedule has no fraction


@pytest.mark.parametrize("actuator", [2, 6])  # one mass, one spring base
def test_one_actuator_without_a_setpoint_range_is_refused(actuator: int):
    """Every actuator needs room around its home, not just some: narrowing one joint's range to end
    at its home (the others untouched) must be refused, not give that actuator a span <= 0."""
    from rollbot_gym.model.robots import RobotLayout, build_model, robot_params
    from rollbot_gym.sim.servo import SetpointServo

    model = build_model("vss")
    params, layout = robot_params(model, "vss"), RobotLayout.from_model(model)
    assert np.all(SetpointServo(model, params, layout).span > 0)  # the unedited model is fine
    joint = model.actuator_trnid[layout.actuators[actuator], 0]
    home = params.mass_home if actuator < 4 else params.spring_base_home
    model.jnt_range[joint, 1] = home  # no room above home: span = -margin here, > 0 elsewhere
    with pytest.raises(ValueError, match="no setpoint range"):
        SetpointServo(model, params, layout)
