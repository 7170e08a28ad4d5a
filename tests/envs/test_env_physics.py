"""The environment's physics: setpoint tracking, energy accounting, tasks, divergence, randomisation."""

import mujoco
import numpy as np
import pytest

from rollbot_gym.envs import RollbotEnv
from rollbot_gym.model.robots import ROBOTS
from rollbot_gym.sim.energy import EnergyMeter
from rollbot_gym.sim.tasks import LineTask


def _gravity_energy(env):
    return -np.sum(env.model.body_mass[:, None] * env.data.xipos, axis=0) @ env.model.opt.gravity


def _mujoco_energy(env):
    """MuJoCo's kinetic + potential (gravity + springs) energy of the current state."""
    mujoco.mj_forward(env.model, env.data)
    return float(env.data.energy.sum())


@pytest.mark.parametrize("robot", ROBOTS)
def test_held_setpoints_are_tracked_within_half_a_millimetre(robot):
    env = RollbotEnv(robot=robot)
    env.reset(seed=3)
    action = np.random.default_rng(0).uniform(-0.3, 0.3, env.action_space.shape)
    for _ in range(60):  # 1.2 s: the shell rolls and tilts under the shifted masses
        env.step(action)
    joints = np.concatenate([env.layout.mass_qpos, env.layout.base_qpos])
    error = np.abs(env.data.qpos[joints] - env.setpoint)
    assert np.max(error) <= 0.5e-3
    assert np.linalg.norm(env.data.qvel[0:2]) > 0.01  # it really rolled


@pytest.mark.parametrize("robot", ROBOTS)
def test_episode_work_equals_the_change_of_mechanical_energy(robot):
    """Summed over an episode, work_net = change of kinetic + gravitational + spring energy."""
    env = (
        RollbotEnv(robot=robot, task="velocity", energy_model="absolute_work", spring_stiffness=50.0)
        if robot != "nominal"
        else RollbotEnv(robot=robot, task="velocity", energy_model="absolute_work")
    )
    env.reset(seed=5)
    start = _mujoco_energy(env)
    rng = np.random.default_rng(1)
    work = gross = 0.0
    action = np.zeros(env.action_space.shape)
    for _ in range(150):
        action = np.clip(action + rng.normal(scale=0.1, size=action.shape), -1, 1)  # smooth random setpoints
        _, _, terminated, truncated, info = env.step(action)
        work += info["work_net"]
        gross += info["energy"]  # absolute work
        assert not terminated
    change = _mujoco_energy(env) - start
    assert gross > 0.5  # the actuators did real work
    assert abs(work - change) <= 0.01 * gross


def test_energy_measures_are_consistent():
    env = RollbotEnv(robot="vss", energy_model="electrical")
    env.reset(seed=2)
    rng = np.random.default_rng(3)
    total = 0.0
    for _ in range(40):
        _, _, _, _, info = env.step(rng.uniform(-0.5, 0.5, 8))
        total += info["energy"]
        assert info["work_positive"] >= max(info["work_net"], 0.0) - 1e-12
        assert info["joule_loss"] > 0
        # electrical = sum max(P + J, 0) dt: at least the net, at most positive work plus Joule loss
        assert (
            info["work_net"] + info["joule_loss"] - 1e-12
            <= info["energy"]
            <= info["work_positive"] + info["joule_loss"] + 1e-12
        )
        assert info["episode_energy"] == pytest.approx(total, rel=1e-12)
    positive = RollbotEnv(robot="vss", energy_model="positive_work")
    positive.reset(seed=2)
    _, _, _, _, info = positive.step(np.full(8, 0.5))
    assert info["energy"] == info["work_positive"]


def test_the_energy_models_integrate_every_physics_step():
    force = np.array([[2.0, -1.0], [4.0, 3.0]])  # N, two physics steps, two (mass) actuators
    velocity = np.array([[0.0, 1.0], [1.0, 1.0], [3.0, -1.0]])  # m/s at the step boundaries
    # mean powers: step 1: (2*0.5, -1*1) = (1, -1); step 2: (4*2, 3*0) = (8, 0); copper F^2/4
    joule = np.array([[1.0, 0.25], [4.0, 2.25]])
    expected = {
        "positive_work": (1 + 8) * 0.5,
        "absolute_work": (1 + 1 + 8) * 0.5,
        "electrical": (2 + 0 + 12 + 2.25) * 0.5,
    }
    for model, charged in expected.items():
        e = EnergyMeter(model, motor_constant=2.0)(force, velocity, 0.5)
        assert e.work_net == pytest.approx((1 - 1 + 8 + 0) * 0.5)
        assert e.work_positive == pytest.approx((1 + 8) * 0.5)
        assert e.joule_loss == pytest.approx(joule.sum() * 0.5)
        assert e.masses == pytest.approx(charged) and e.bases == 0.0 and e.total == e.masses, model
    # A batch of control steps gives each step's numbers.
    batch = EnergyMeter("electrical", motor_constant=2.0)(np.stack([force, -force]), np.stack([velocity] * 2), 0.5)
    assert batch.masses[0] == pytest.approx(expected["electrical"])
    assert batch.work_net[1] == pytest.approx(-(1 - 1 + 8 + 0) * 0.5)


def test_step_power_is_force_times_mean_speed_and_sums_to_the_meters_work():
    """The ch. 4 validation's rule, F_k (qdot_k + qdot_k+1) / 2, on the numbers above; summed over
    steps and actuators it is the meter's signed work, also for a batch of control steps."""
    from rollbot_gym.sim.energy import step_power

    force = np.array([[2.0, -1.0], [4.0, 3.0]])
    velocity = np.array([[0.0, 1.0], [1.0, 1.0], [3.0, -1.0]])
    np.testing.assert_allclose(step_power(force, velocity), [[1.0, -1.0], [8.0, 0.0]], rtol=0, atol=1e-15)
    batch = step_power(np.stack([force, -2 * force]), np.stack([velocity, velocity]))
    np.testing.assert_allclose(batch, [[[1.0, -1.0], [8.0, 0.0]], [[-2.0, 2.0], [-16.0, 0.0]]], rtol=0, atol=1e-15)
    assert step_power(force, velocity).sum() * 0.5 == pytest.approx(EnergyMeter()(force, velocity, 0.5).work_net)


def test_the_meter_names_the_speeds_shape_it_needs():
    """Speeds at the step boundaries: one more row than forces. Any other shape is refused with the
    shape wanted (batch included), not integrated."""
    meter = EnergyMeter()
    with pytest.raises(ValueError, match=r"velocity must have shape \(4, 2\) for forces \(3, 2\), got \(3, 2\)"):
        meter(np.zeros((3, 2)), np.zeros((3, 2)), 0.5)
    with pytest.raises(ValueError, match=r"velocity must have shape \(5, 4, 2\) .*got \(5, 3, 2\)"):
        meter(np.zeros((5, 3, 2)), np.zeros((5, 3, 2)), 0.5)


@pytest.mark.parametrize("robot", ROBOTS)
def test_info_is_consistent_with_the_state(robot):
    env = RollbotEnv(robot=robot, **({} if robot == "nominal" else {"spring_stiffness": 80.0}))
    env.reset(seed=4)
    mujoco.mj_forward(env.model, env.data)
    gravity_at_reset = _gravity_energy(env)
    for _ in range(20):
        _, _, _, _, info = env.step(np.full(env.action_space.shape, 0.4))
    np.testing.assert_array_equal(info["actuator_force"], env.data.actuator_force[env.servo.actuators])
    reference = env.reference()["position"]
    assert info["tracking_error"] == pytest.approx(np.linalg.norm(env.data.qpos[0:2] - reference), rel=1e-12)
    mujoco.mj_forward(env.model, env.data)
    assert info["spring_energy"] == pytest.approx(env.data.energy[0] - _gravity_energy(env), abs=1e-9)
    # The potential energy gained: MuJoCo's gravitational energy now less at the reset (the masses moved out).
    assert info["potential_energy"] == pytest.approx(_gravity_energy(env) - gravity_at_reset, abs=1e-9)
    assert abs(info["potential_energy"]) > 1e-3
    if robot != "nominal":
        assert info["spring_energy"] > 1e-4


def test_line_task_follows_the_options():
    env = RollbotEnv(task="line")
    _, info = env.reset(seed=0, options={"goal": (0.0, 1.0), "duration": 10.0})
    start = env.data.qpos[0:2].copy()
    ref = env.task.reference
    np.testing.assert_allclose(ref.position[0], start)
    k_end = int(round(10.0 / env.dt))
    np.testing.assert_allclose(ref.position[k_end], start + [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(ref.velocity[[0, k_end]], 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.acceleration[[0, k_end]], 0.0, atol=1e-12)
    # Peak speed of the rest-to-rest quintic is 15/8 L/T (eq. 5.10).
    assert np.max(np.linalg.norm(ref.velocity, axis=1)) == pytest.approx(1.875 * 1.0 / 10.0, rel=1e-3)
    steps = 0
    truncated = False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(4))
        steps += 1
        assert not terminated
    assert steps == int(round((10.0 + LineTask.settle_time) / env.dt))
    assert not info["is_success"]  # standing still never reaches a goal 1 m away


def test_random_tasks_draw_within_their_ranges():
    env = RollbotEnv(task="line")
    lengths, durations, angles = [], [], []
    for seed in range(20):
        env.reset(seed=seed)
        lengths.append(np.linalg.norm(env.task.goal))
        durations.append(env.task.travel_time)
        angles.append(np.arctan2(env.task.goal[1], env.task.goal[0]))
    assert LineTask.length_range[0] <= min(lengths) and max(lengths) <= LineTask.length_range[1]
    assert LineTask.duration_range[0] <= min(durations) and max(durations) <= LineTask.duration_range[1]
    assert np.ptp(angles) > np.pi  # directions spread around the circle

    goal = RollbotEnv(task="goal")
    goal.reset(seed=1, options={"goal": (0.3, -0.4)})
    np.testing.assert_allclose(
        goal.task.reference.position - goal.data.qpos[0:2],
        [[0.3, -0.4]] * len(goal.task.reference.position),
        atol=1e-12,
    )

    velocity = RollbotEnv(task="velocity")
    velocity.reset(seed=1, options={"commands": [(0.1, 0.0), (0.0, -0.1)]})
    ref = velocity.task.reference
    k = int(round(3.0 / velocity.dt))  # inside the first segment, after its blend
    np.testing.assert_allclose(ref.velocity[k], [0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(ref.position[k] - ref.position[k - 1], ref.velocity[k] * velocity.dt, atol=1e-12)


@pytest.mark.parametrize(
    "task, options, message",
    [
        ("line", {"goal": (1.0, float("nan"))}, "goal must be a finite"),
        ("line", {"goal": (1.0, 2.0, 3.0)}, "goal must be a finite"),
        ("line", {"duration": -1.0}, "duration must be a positive"),
        ("line", {"goal": (0.0, 0.0)}, "goal must differ"),
        ("velocity", {"commands": [1.0, 2.0]}, "commands must be"),
    ],
)
def test_bad_reset_options_raise(task, options, message):
    env = RollbotEnv(task=task)
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)


def test_observation_does_not_depend_on_the_heading():
    """Turning the world about the vertical (shell and goal together) leaves the observation unchanged."""
    yaw = 1.1
    turn = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    a, b = RollbotEnv(robot="vss"), RollbotEnv(robot="vss")
    a.reset(seed=0, options={"goal": (0.6, 0.2), "duration": 9.0})
    b.reset(seed=0, options={"goal": tuple(turn[:2, :2] @ [0.6, 0.2]), "duration": 9.0})
    for _ in range(10):
        a.step(np.full(8, 0.3))
    # Put b in a's state turned by the yaw: centre, orientation, velocities, masses.
    rotation = turn @ a.layout.shell_rotation(a.data)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    b.data.qpos[:] = a.data.qpos
    b.data.qvel[:] = a.data.qvel
    b.data.qpos[0:3] = turn @ a.data.qpos[0:3]
    b.data.qpos[3:7] = quat
    b.data.qvel[0:3] = turn @ a.data.qvel[0:3]  # angular velocity is in the shell frame: unchanged
    b._step = a._step
    mujoco.mj_forward(b.model, b.data)
    np.testing.assert_allclose(b._get_obs(), a._get_obs(), atol=1e-12)


def test_a_diverging_simulation_ends_the_episode_with_a_physics_error():
    env = RollbotEnv(robot="spring")
    obs, _ = env.reset(seed=0)
    env.data.qvel[env.layout.mass_qvel] = 1e6  # an exploding state
    obs, reward, terminated, truncated, info = env.step(np.zeros(4))
    assert terminated and not truncated
    assert info["physics_error"]
    assert np.all(np.isfinite(obs))
    # No energy charged and no reward; no tracking error or spring energy from the invalid state.
    assert reward == 0.0 and info["energy"] == info["work_net"] == info["joule_loss"] == 0.0
    assert np.isnan(info["tracking_error"]) and np.isnan(info["spring_energy"]) and np.isnan(info["potential_energy"])
    assert info["is_success"] is False  # a failed step never succeeds
    with pytest.raises(RuntimeError, match="physics error"):
        env.step(np.zeros(4))
    env.reset(seed=1)  # reset recovers
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert not terminated and "physics_error" not in info


def test_domain_randomisation_is_off_by_default_and_seeded_when_on():
    plain = RollbotEnv(robot="spring")
    masses = plain.model.body_mass.copy()
    for seed in range(3):
        plain.reset(seed=seed)
        np.testing.assert_array_equal(plain.model.body_mass, masses)

    env = RollbotEnv(robot="spring", randomize=True)
    draws = []
    for seed in (0, 1, 0):
        env.reset(seed=seed)
        draws.append(
            (env.model.body_mass.copy(), env.model.geom_friction[:, 0].copy(), env.model.tendon_stiffness.copy())
        )
    np.testing.assert_array_equal(draws[0][0], draws[2][0])  # same seed, same physics
    assert not np.array_equal(draws[0][0], draws[1][0])
    mass_ids = env.layout.mass_bodies
    for body_mass, friction, stiffness in draws:
        assert np.all((0.9 <= body_mass[mass_ids]) & (body_mass[mass_ids] <= 1.1))
        assert 0.25 <= friction[env.model.geom("shell").id] <= 0.6
        assert np.all((0.8 * 7.5 <= stiffness) & (stiffness <= 1.2 * 7.5))


def test_the_same_seed_draws_the_same_task_on_every_robot():
    """Benchmarks compare robots on the same episodes: the task is drawn before robot-specific noise."""
    for task in ("line", "goal", "velocity"):
        references = []
        for robot in ROBOTS:
            env = RollbotEnv(robot=robot, task=task)
            env.reset(seed=12)
            references.append(env.task.reference.position - env.task.reference.position[0])
        for other in references[1:]:
            np.testing.assert_array_equal(other, references[0])
