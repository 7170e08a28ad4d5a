"""The centre-of-mass-shift controller of ch. 5: its equations, its SB3 interface and its bars."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="evaluate_policy comes from stable-baselines3 (the train extra)")
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import rollbot_gym  # noqa: F401  (registers the environments)
from rollbot_gym.control import sensing
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.laws import acceleration_for_offset, offset_for_acceleration, steering_law, steering_law_report
from rollbot_gym.control.tunings import TARGET_BAND, TUNINGS
from rollbot_gym.model import analytic
from rollbot_gym.model.analytic import contact_inertia

NOMINAL = "rollbot_gym/RollbotNominal-v1"
VSS = "rollbot_gym/RollbotVSS-v1"
Q_INIT = 0.14


def _zyx(alpha: float, beta: float, gamma: float) -> np.ndarray:
    """The report's convention, R = Rz(alpha) Ry(beta) Rx(gamma)."""
    ca, sa, cb, sb, cg, sg = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cg, -sg], [0.0, sg, cg]])
    return rz @ ry @ rx


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    quat = rng.normal(size=4)
    w, x, y, z = quat / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_euler_helper_inverts_the_packages_angles():
    angles = (0.4, -0.9, 2.1)
    assert np.allclose(analytic.euler_zyx(_zyx(*angles)), angles)


@pytest.mark.parametrize("line", range(4))
def test_closed_form_steering_law_equals_each_report_expression(line):
    rng = np.random.default_rng(line)
    for _ in range(200):
        alpha, beta, gamma = rng.uniform(-np.pi, np.pi, 3)
        x, y = rng.uniform(-0.05, 0.05, 2)
        rotation = _zyx(alpha, beta, gamma)
        # World form q_i = q_init + 3 (B_p_i . (x, y, 0)), B_p_i = R C_p_i, evaluated in the shell frame.
        closed = steering_law(rotation.T @ np.array([x, y, 0.0]), Q_INIT)
        world = Q_INIT + 3.0 * (rotation @ analytic.SPOKE_AXES[line]) @ np.array([x, y, 0.0])
        report = steering_law_report(x, y, alpha, beta, gamma, Q_INIT)
        assert closed[line] == pytest.approx(world, abs=1e-12)
        assert report[line] == pytest.approx(closed[line], abs=1e-12)


def test_steering_law_puts_the_masses_centre_on_the_offset():
    rng = np.random.default_rng(1)
    for _ in range(50):
        rotation = _random_rotation(rng)
        centre = np.array([*rng.uniform(-1, 1, 2), 0.29])
        offset_world = np.array([*rng.uniform(-0.03, 0.03, 2), 0.0])
        q = steering_law(rotation.T @ offset_world, Q_INIT)
        masses = analytic.point_positions(centre, rotation, q)
        assert np.allclose(masses.mean(axis=0) - centre, offset_world, atol=1e-12)  # height stays at the centre
        assert np.sum(q) == pytest.approx(4 * Q_INIT, abs=1e-12)


def test_steering_law_broadcasts_over_leading_dimensions():
    offsets = np.random.default_rng(2).uniform(-0.02, 0.02, (5, 7, 3))
    q = steering_law(offsets, Q_INIT)
    assert q.shape == (5, 7, 4)
    assert np.allclose(q[2, 3], steering_law(offsets[2, 3], Q_INIT))


def test_contact_inertia_is_the_same_about_every_horizontal_axis():
    """Sum over the actual point masses at home, for random shell orientations and axes."""
    params = gym.make(VSS).unwrapped.params
    radius, expected = params.shell_radius, contact_inertia(params)
    rng = np.random.default_rng(3)
    for _ in range(20):
        rotation = _random_rotation(rng)
        heading = rng.uniform(0, 2 * np.pi)
        axis = np.array([np.cos(heading), np.sin(heading), 0.0])
        centre = np.array([0.0, 0.0, radius])  # contact point at the origin
        inertia = params.shell_inertia + params.shell_mass * radius**2
        for mass, q in ((params.mass, params.mass_home), (params.spring_base_mass, params.spring_base_home)):
            points = analytic.point_positions(centre, rotation, np.full(4, q))
            inertia += mass * np.sum(np.linalg.norm(np.cross(axis, points), axis=1) ** 2)
        assert inertia == pytest.approx(expected, rel=1e-12)


def test_offset_for_acceleration_inverts_the_constant_moment_prediction():
    params = gym.make(NOMINAL).unwrapped.params
    inertia = contact_inertia(params)
    r, m, g = params.shell_radius, params.mass, 9.81
    assert inertia == pytest.approx(5 / 3 * params.shell_mass * r**2 + 4 * m * (r**2 + 2 / 3 * Q_INIT**2))
    offset = np.array([0.010, 0.0, 0.0])
    predicted = acceleration_for_offset(offset, inertia, params)
    assert predicted[0] == pytest.approx(4 * m * g * 0.010 * r / inertia)
    assert predicted[0] == pytest.approx(0.1044, abs=2e-4)  # the report's 10 mm manoeuvre
    accelerations = np.random.default_rng(4).normal(scale=0.1, size=(10, 3))
    back = acceleration_for_offset(offset_for_acceleration(accelerations, inertia, params), inertia, params)
    assert np.allclose(back, accelerations)


@pytest.mark.parametrize("env_id", [NOMINAL, VSS])
@pytest.mark.parametrize("tuning", sorted(TUNINGS))
def test_predict_single_and_batched(env_id, tuning):
    env = gym.make(env_id)
    controller = ComShiftController(env, tuning)
    obs, _ = env.reset(seed=0, options={"goal": (0.5, 0.2), "duration": 5.0})
    batch = [obs]
    for _ in range(10):
        action, state = controller.predict(obs)
        assert state.shape == (sensing.STATE_SIZE,) if controller.has_memory else state is None
        assert action.shape == env.action_space.shape and action.dtype == np.float32
        assert env.action_space.contains(action)
        obs, *_ = env.step(action)
        batch.append(obs)
    batch = np.stack(batch)
    actions, _ = controller.predict(batch, state=None, episode_start=np.zeros(len(batch), bool))
    assert actions.shape == (len(batch),) + env.action_space.shape and actions.dtype == np.float32
    assert np.allclose(actions[-1], controller.predict(batch[-1])[0])
    wild = np.random.default_rng(5).normal(scale=50.0, size=batch.shape)  # far outside any real state
    actions, _ = controller.predict(wild)
    assert np.all(np.abs(actions) <= 1.0) and np.all(np.isfinite(actions))
    if env_id == VSS:
        assert np.all(actions[:, 4:] == 0.0)  # spring bases held at home


def test_observation_scales_match_the_environment():
    """The controller unscales observation blocks with its own constants: check them against the state."""
    env = gym.make(VSS)
    base = env.unwrapped
    obs, _ = env.reset(seed=1, options={"goal": (0.6, -0.4), "duration": 5.0})
    rng = np.random.default_rng(6)
    for _ in range(40):
        obs, *_ = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape).astype(np.float32))
    to_shell, data, block = base.layout.shell_rotation(base.data).T, base.data, base.observation_structure
    reference = base.reference()

    def planar(v):
        return to_shell @ np.array([v[0], v[1], 0.0])

    checks = {
        "angular_velocity": (sensing.ANGULAR_VELOCITY_SCALE, data.qvel[3:6]),
        "centre_velocity": (sensing.VELOCITY_SCALE, to_shell @ data.qvel[0:3]),
        "mass_velocity": (sensing.SPOKE_SPEED_SCALE, data.qvel[base.layout.mass_qvel]),
        "position_error": (sensing.POSITION_SCALE, planar(reference["position"] - data.qpos[0:2])),
        "velocity_error": (sensing.VELOCITY_SCALE, planar(reference["velocity"] - data.qvel[0:2])),
        "reference_acceleration": (sensing.ACCELERATION_SCALE, planar(reference["acceleration"])),
    }
    for name, (scale, value) in checks.items():
        assert np.allclose(obs[block[name]] * scale, value, atol=1e-9), name
    assert np.allclose(
        base.servo.home[:4] + base.servo.span[:4] * obs[block["mass_position"]], data.qpos[base.layout.mass_qpos]
    )


def test_works_with_evaluate_policy():
    venv = DummyVecEnv([lambda: Monitor(gym.make(NOMINAL))])
    venv.seed(0)
    venv.set_options({"goal": (0.3, 0.1), "duration": 2.0})
    controller = ComShiftController(venv.envs[0])
    returns, lengths = evaluate_policy(controller, venv, n_eval_episodes=1, return_episode_rewards=True)
    assert lengths == [250]  # 2 s of travel + 3 s of settling at 50 Hz
    assert np.isfinite(returns[0]) and returns[0] > 0


def test_straight_line_bar():
    """1 m at 150 degrees in 10 s (+3 s settling): max error <= 2 mm (0.2 %), final <= 1 mm."""
    env = gym.make(VSS)
    controller = ComShiftController(env)
    heading = np.radians(150.0)
    obs, _ = env.reset(seed=0, options={"goal": (np.cos(heading), np.sin(heading)), "duration": 10.0})
    errors = []
    while True:
        obs, _, terminated, truncated, info = env.step(controller.predict(obs)[0])
        assert not terminated, info.get("physics_error")
        errors.append(info["tracking_error"])
        if truncated:
            break
    assert len(errors) == 650
    assert max(errors) <= 2e-3
    assert errors[-1] <= 1e-3
    assert info["is_success"]


def test_constant_moment_bar():
    """10 mm along world +x held for 4 s: the centre accelerates at 4 m g d R / I_c within 2 %."""
    env = gym.make(NOMINAL)
    base = env.unwrapped
    controller = ComShiftController(env)
    obs, _ = env.reset(seed=0, options={"goal": (1.0, 0.0), "duration": 10.0})
    offset_world, omega_block = np.array([0.010, 0.0, 0.0]), base.observation_structure["angular_velocity"]
    time, x = [], []
    for _ in range(200):
        offset = base.layout.shell_rotation(base.data).T @ offset_world  # scripted manoeuvre: reads the rotation
        obs, *_ = env.step(controller.action_for_offset(offset, -np.cross(obs[omega_block], offset)))
        time.append(base.data.time)
        x.append(base.data.qpos[0])
    time, x = np.array(time), np.array(x)
    fit = time >= 0.5
    measured = np.polyfit(time[fit], x[fit], 2)[0] * 2
    predicted = acceleration_for_offset(0.010, contact_inertia(base.params), base.params)
    assert measured == pytest.approx(predicted, rel=0.02)


def _line_energy(env_id: str, spring_bases: str = "home", **kwargs) -> tuple[float, float]:
    env = gym.make(env_id, **kwargs)
    controller = ComShiftController(env, spring_bases=spring_bases)
    obs, _ = env.reset(seed=3, options={"goal": (0.6, -0.6), "duration": 8.0})
    energy, worst, done = 0.0, 0.0, False
    while not done:
        action, _ = controller.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        energy += info["energy"]
        worst = max(worst, info["tracking_error"])
        done = terminated or truncated
    return energy, worst


def test_load_sharing_spring_bases_cut_the_electrical_energy():
    """Two motors sharing a spoke's weight halve its copper loss (Sum F^2): the VSS robot with
    stiff springs and the 'share' schedule spends far less than the nominal robot, tracking alike."""
    nominal, nominal_error = _line_energy("rollbot_gym/RollbotNominal-v1")
    shared, shared_error = _line_energy("rollbot_gym/RollbotVSS-v1", "share", spring_stiffness=200.0)
    held, _ = _line_energy("rollbot_gym/RollbotVSS-v1", spring_stiffness=200.0)
    assert shared <= 0.7 * nominal
    assert held > nominal  # stiff springs with bases at home only fight the masses
    assert nominal_error <= 2e-3 and shared_error <= 2e-3


def test_support_schedule_on_self_locking_bases_spends_under_a_third():
    """Springs that carry the spokes' loads on bases that hold for free: the issue's target of at most
    0.3 x the nominal robot's energy, tracking within 1 % of the path; on direct-drive bases the same
    schedule saves nothing (the base motors' copper loss replaces the masses')."""
    nominal, _ = _line_energy("rollbot_gym/RollbotNominal-v1")
    locking, error = _line_energy(VSS, "support", spring_stiffness=400.0, base_drive="self_locking")
    direct, _ = _line_energy(VSS, "support", spring_stiffness=400.0)
    assert locking <= 0.3 * nominal
    assert error <= 0.01 * np.hypot(0.6, 0.6)
    assert direct >= 0.9 * nominal


def test_load_sharing_needs_the_vss_robot():
    with pytest.raises(ValueError, match="VSS"):
        ComShiftController(gym.make("rollbot_gym/RollbotSpring-v1"), spring_bases="share")
    with pytest.raises(ValueError, match="unknown spring_bases"):
        ComShiftController(gym.make("rollbot_gym/RollbotVSS-v1"), spring_bases="sometimes")


@pytest.mark.parametrize("robot", ["nominal", "vss"])
def test_a_5_ms_physics_step_keeps_the_line_run(robot):
    """The coarser physics step the README offers for speed (5 ms x 4, the same 20 ms control
    step) leaves the controller's line run as the default 2 ms x 10 gives it."""
    env_id = f"rollbot_gym/Rollbot{'VSS' if robot == 'vss' else 'Nominal'}-v0"
    fine, fine_error = _line_energy(env_id)
    coarse, coarse_error = _line_energy(env_id, timestep=0.005, frame_skip=4)
    assert coarse == pytest.approx(fine, rel=0.005)
    assert abs(coarse_error - fine_error) <= 0.1e-3 and coarse_error <= 2e-3


def test_timestep_must_resolve_the_contact():
    env = gym.make("rollbot_gym/RollbotNominal-v1", timestep=0.005, frame_skip=4).unwrapped
    assert env.model.opt.timestep == 0.005 and env.dt == pytest.approx(0.02)
    with pytest.raises(ValueError, match="contact time constant"):
        gym.make("rollbot_gym/RollbotNominal-v1", timestep=0.02, frame_skip=1)
    with pytest.raises(ValueError, match="timestep must be > 0"):
        gym.make("rollbot_gym/RollbotNominal-v1", timestep=-0.001)


def _randomised_line(tuning: str, seed: int) -> tuple[float, float, float]:
    """Success, max tracking error and max error after the first second (fractions of the path) of
    one random line, randomize=True."""
    from rollbot_gym.agents.episodes import episode_metrics, path_length, run_episode

    env = gym.make(NOMINAL, randomize=True, timestep=0.005, frame_skip=4)
    episode = run_episode(env, ComShiftController(env, tuning), seed)
    metrics, length = episode_metrics(episode), path_length(episode.reference_path)
    later = episode.series("tracking_error")[round(1.0 / env.unwrapped.dt) :].max()
    return metrics["success"], metrics["tracking_max"] / length, later / length


@pytest.mark.parametrize("seed", [4, 13])
def test_adaptive_tuning_holds_the_line_on_randomised_robots(seed):
    """Randomised masses put the masses' centre off the shell centre: `improved` leaves it as a
    standing error (about 1.9 % of these paths); `adaptive` estimates the bias and tracks within 1 %,
    and within the issue's 0.3 % once the first second, when it takes the bias out, is past."""
    _, improved, _ = _randomised_line("improved", seed)
    success, adaptive, later = _randomised_line("adaptive", seed)
    assert success == 1.0
    assert adaptive <= 0.01 and later <= 0.003
    assert adaptive <= 0.6 * improved


def test_memory_goes_through_predict_state_and_episode_start():
    env = gym.make(NOMINAL, randomize=True, timestep=0.005, frame_skip=4)
    controller = ComShiftController(env, "adaptive")
    assert controller.has_memory and not ComShiftController(env, "improved").has_memory
    obs, _ = env.reset(seed=2)
    single, batch = None, None
    for step in range(30):
        action, single = controller.predict(obs, single, np.array([step == 0]))
        actions, batch = controller.predict(np.stack([obs, obs]), batch, np.array([step == 0, True]))
        np.testing.assert_allclose(actions[0], action, atol=1e-6)  # a batch row is the single robot
        np.testing.assert_allclose(actions[1], controller.act(obs), atol=1e-6)  # cleared every step
        obs, *_ = env.step(action)
    assert np.linalg.norm(single[sensing.STATE["bias"]]) > 1e-4  # it has estimated something
    np.testing.assert_array_equal(controller.predict(obs, single, np.array([True]))[0], controller.act(obs))
    with pytest.raises(ValueError, match="state must be"):
        controller.predict(obs, np.zeros(2))
    with pytest.raises(ValueError, match="episode_start"):
        controller.predict(np.stack([obs, obs]), batch, np.array([True]))


def test_residual_wrapper_keeps_the_adaptive_controllers_memory():
    from rollbot_gym.agents.residual import ResidualOnController, ResidualPolicy

    env = gym.make(NOMINAL, randomize=True, timestep=0.005, frame_skip=4)
    wrapper = ResidualOnController(env, tuning="adaptive")
    controller = ComShiftController(env, "adaptive")
    obs, _ = wrapper.reset(seed=5)
    memory = None
    for _ in range(20):
        replayed, _ = ResidualPolicy(_ZeroResidual(), wrapper).predict(obs, None if memory is None else (None, memory))
        expected, memory = controller.predict(obs, memory)
        np.testing.assert_allclose(replayed, expected, atol=1e-6)
        obs, *_ = wrapper.step(np.zeros(4))
    assert np.isfinite(memory).all()
    np.testing.assert_allclose(wrapper._memory, memory, atol=1e-12)  # zero residual: the controller alone


def test_only_the_slope_tuning_bands_the_target_feedforward():
    """The flat tunings move the servo's spring term onto the target extension as asked; the slope
    tuning holds that extension within TARGET_BAND of the measured one."""
    env = gym.make(VSS, spring_stiffness=1600.0, base_drive="self_locking")
    q, bases = np.full(4, 0.01), np.full(4, -0.01)
    measured, target = np.full(4, 0.004), np.array([0.004, 0.0045, 0.010, -0.002])
    for tuning in ("adaptive", "slope"):
        controller = ComShiftController(env, tuning, spring_bases="support")
        kp = controller._servo.kp
        moved, _ = controller._on_target_extension(q, bases, target, measured)
        assumed = measured + (moved - q) * kp[:4] / 1600.0  # the extension the shifted setpoint stands for
        if tuning == "slope":
            band = TARGET_BAND * measured
            np.testing.assert_allclose(assumed, np.clip(target, measured - band, measured + band), atol=1e-12)
        else:
            np.testing.assert_allclose(assumed, target, atol=1e-12)


class _ZeroResidual:
    def predict(self, observation, state, episode_start, deterministic):
        return np.zeros(4), state


@pytest.mark.parametrize("feedforward", ["measured", "target"])
def test_spring_feedforward_with_the_stiffness_20_percent_off(feedforward):
    """1600 N/m springs that are really 1280 N/m under the support schedule: with the servo's
    feed-forward on the measured extension the mass and base push apart (loop gain 0.96) and the
    extension runs far past what the load needs; on the target extension it stays near G / k."""
    env = gym.make(VSS, spring_stiffness=1600.0, base_drive="self_locking")
    controller = ComShiftController(env, spring_bases="support", spring_feedforward=feedforward)
    obs, _ = env.reset(seed=0, options={"goal": (0.2, 0.0), "duration": 3.0})
    base = env.unwrapped
    base.model.tendon_stiffness[:] = 0.8 * 1600.0
    extension = []
    for _ in range(200):
        obs, _, terminated, _, info = env.step(controller.predict(obs)[0])
        assert not terminated
        qpos = base.data.qpos
        extension.append(qpos[base.layout.mass_qpos] - qpos[base.layout.base_qpos] - base.params.spring_free_length)
    extension = np.abs(np.array(extension))
    most = 1.2 * 9.81 / 1600.0 / 0.8  # m: a whole weight on the weaker spring, with 20 % to spare
    if feedforward == "target":
        assert extension.max() <= most
        assert extension[150:].max() <= extension[50:100].max() + 1e-3  # not growing
    else:
        assert extension.max() > 2 * most


def test_policy_specs_name_the_tuning_schedule_fraction_and_feedforward():
    from rollbot_gym.agents.spec import load_policy

    vss = gym.make(VSS, spring_stiffness=400.0)
    policy = load_policy("controller:adaptive,support,0.9,target", vss)
    assert (policy.tuning, policy.spring_bases, policy.support_fraction, policy.spring_feedforward) == (
        TUNINGS["adaptive"],
        "support",
        0.9,
        "target",
    )
    policy = load_policy("controller:improved,share,,target", vss)  # an empty field takes its default
    assert (policy.spring_bases, policy.support_fraction, policy.spring_feedforward) == ("share", 1.0, "target")
    old = load_policy("controller:report,support,0.8", vss)  # three fields: the feed-forward defaults
    assert (old.tuning.kp, old.support_fraction, old.spring_feedforward) == (1.0, 0.8, "target")
    assert load_policy("controller:report,support,0.8,measured", vss).spring_feedforward == "measured"
    with pytest.raises(ValueError, match="at most"):
        load_policy("controller:improved,support,0.9,target,x", vss)
    with pytest.raises(ValueError, match="spring_feedforward"):
        load_policy("controller:improved,support,0.9,guess", vss)


def test_adaptive_tuning_measures_the_bias_with_the_masses_held_at_their_start():
    """The first steps of a randomised robot: the masses stay where the reset put them until
    bias_hold, and the one measurement made then is already most of what the filter holds three
    seconds later (the estimate before it is zero)."""
    env = gym.make(NOMINAL, randomize=True, timestep=0.005, frame_skip=4)
    controller = ComShiftController(env, "adaptive")
    tuning, servo = controller.tuning, env.unwrapped.servo
    obs, _ = env.reset(seed=4)
    start = env.unwrapped.data.qpos[env.unwrapped.layout.mass_qpos].copy()
    state, estimates = None, []
    for step in range(150):
        action, state = controller.predict(obs, state, np.array([step == 0]))
        if step * controller.dt < tuning.bias_hold - 1e-9:
            np.testing.assert_allclose(servo.setpoints(np.clip(action, -1, 1))[:4], start, atol=1e-6)
        else:
            assert np.abs(servo.setpoints(np.clip(action, -1, 1))[:4] - start).max() > 1e-4  # released
        estimates.append(state[sensing.STATE["bias"]].copy())
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
    first = round(tuning.bias_hold / controller.dt)  # the step whose estimate is the held measurement
    assert np.linalg.norm(estimates[first - 1]) == 0.0 and np.linalg.norm(estimates[-1]) > 2e-3
    along = np.dot(estimates[first], estimates[-1]) / np.dot(estimates[-1], estimates[-1])
    assert 0.5 < along < 1.5


def test_the_adaptive_support_schedule_counts_the_spring_bases_in_the_masses_centre():
    """Randomised VSS robot, 800 N/m on self-locking bases, the support schedule with the target
    feed-forward: with the bases' 50 g each left out of the masses' centre, the bias estimate read
    their motion as bias and the masses and bases rang (20.6 J/m on this line); counted, 4.1 J/m,
    against 4.0 J/m for the `improved` tuning, which estimates nothing."""
    from rollbot_gym.agents.episodes import episode_metrics, run_episode

    env = gym.make(VSS, spring_stiffness=800.0, base_drive="self_locking", base_efficiency=0.3, randomize=True)
    spend = {}
    for tuning in ("improved", "adaptive"):
        controller = ComShiftController(env, tuning, spring_bases="support", spring_feedforward="target")
        spend[tuning] = episode_metrics(run_episode(env, controller, 508))["energy_per_m"]
    assert spend["adaptive"] <= 1.2 * spend["improved"]


@pytest.mark.parametrize(
    "env_id, kwargs, bases, feedforward",
    [
        (NOMINAL, {}, "home", "measured"),
        ("rollbot_gym/RollbotVSS-v1", {}, "home", "measured"),  # the report's 7.5 N/m carry nothing
        ("rollbot_gym/RollbotVSS-v1", {"spring_stiffness": 200.0}, "share", "target"),
        ("rollbot_gym/RollbotVSSLocking-v2", {}, "support", "target"),
        ("rollbot_gym/RollbotVSSLocking-v1", {}, "support", "target"),
    ],
)
def test_the_defaults_fit_the_robot(env_id, kwargs, bases, feedforward):
    """Adaptive tuning everywhere; the base schedule from the robot's drive and stiffness; and an
    explicit option as it was."""
    env = gym.make(env_id, **kwargs)
    controller = ComShiftController(env)
    assert (controller.tuning_name, controller.spring_bases, controller.spring_feedforward) == (
        "adaptive",
        bases,
        feedforward,
    )
    assert controller.tuning == TUNINGS["adaptive"] and controller.has_memory
    assert bases in controller.description and "adaptive" in controller.description
    explicit = ComShiftController(env, "improved", spring_bases="home")
    assert (explicit.tuning, explicit.spring_bases, explicit.spring_feedforward) == (
        TUNINGS["improved"],
        "home",
        "measured",
    )


def test_a_loop_without_state_runs_as_one_that_passes_it():
    """``predict(obs)`` alone over two episodes in a row gives the actions of the SB3-style loop,
    the memory cleared at the reset; a controller that forgot the reset (state carried over)
    acts otherwise on the second episode."""
    env = gym.make("rollbot_gym/RollbotVSSLocking-v2", randomize=True, timestep=0.005, frame_skip=4)
    plain, passing = ComShiftController(env), ComShiftController(env)
    carried = None
    for seed in (3, 4):
        obs, _ = env.reset(seed=seed)
        state, start, differs = None, np.array([True]), False
        for _ in range(60):
            action = plain.predict(obs)[0]
            expected, state = passing.predict(obs, state, start)
            np.testing.assert_array_equal(action, expected)
            if carried is not None:
                stale, carried = passing.predict(obs, carried, np.array([False]))
                differs |= not np.allclose(stale, expected, atol=1e-6)
            start = np.array([False])
            obs, *_ = env.step(action)
        if seed == 4:
            assert differs
        carried = state


def test_the_reach_allocation_gives_the_offset_within_the_ranges_and_no_more_can_be_had():
    """control.allocation: the positions give the horizontal offset asked for (shortened only where the
    ranges cannot), stay in the ranges, are the steering law's wherever it fits, and a 1 % longer
    offset than the one given is out of every choice's reach (brute force over the two free numbers)."""
    from rollbot_gym.control.allocation import allocate
    from rollbot_gym.model.analytic import SPOKE_AXES

    rng = np.random.default_rng(1)
    n = 400
    up = rng.normal(size=(n, 3))
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    offset = rng.normal(size=(n, 3))
    offset -= (offset * up).sum(1, keepdims=True) * up
    offset *= rng.uniform(0, 0.08, (n, 1)) / np.linalg.norm(offset, axis=1, keepdims=True)
    low, high = np.full((n, 4), 0.04), np.full((n, 4), 0.24)
    q, scale = allocate(offset, up, low, high, 0.14)
    centre = q @ SPOKE_AXES / 4
    np.testing.assert_allclose(centre - (centre * up).sum(1, keepdims=True) * up, scale[:, None] * offset, atol=1e-12)
    assert np.all(q >= low - 1e-12) and np.all(q <= high + 1e-12)
    steering = 0.14 + 3 * offset @ SPOKE_AXES.T
    fits = np.all((steering >= 0.04) & (steering <= 0.24), axis=1)
    np.testing.assert_allclose(q[fits], steering[fits], atol=1e-12)
    c, z = np.meshgrid(np.linspace(-0.2, 0.5, 351), np.linspace(-0.2, 0.2, 201))
    for k in np.flatnonzero(scale < 0.999)[:40]:
        longer = 3 * SPOKE_AXES @ (1.01 * scale[k] * offset[k])
        trial = c[..., None] + longer + z[..., None] * (3 * SPOKE_AXES @ up[k])
        assert not np.all((trial >= 0.04) & (trial <= 0.24), axis=-1).any()
    assert (scale < 1).mean() > 0.2  # the draws do reach past the steering law's sphere
