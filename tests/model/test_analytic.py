"""The analytic model of ch. 3 against its own identities and against MuJoCo at random states."""

import mujoco
import numpy as np
import pytest

from rollbot_gym.model import analytic
from rollbot_gym.model.robots import ROBOTS, RobotLayout, build_model, robot_params
from rollbot_gym.studies.validation import _shell_state


def test_spoke_axes_match_the_physics_notes():
    expected = np.array([[0, 0, 1], [0.9428, 0, -0.3333], [-0.4714, 0.8165, -0.3333], [-0.4714, -0.8165, -0.3333]])
    np.testing.assert_allclose(analytic.SPOKE_AXES, expected, atol=1e-4)


def test_spoke_axes_identities():
    p = analytic.SPOKE_AXES
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(p.sum(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(p.T @ p, 4.0 / 3.0 * np.eye(3), atol=1e-15)
    gram = p @ p.T
    np.testing.assert_allclose(gram[~np.eye(4, dtype=bool)], -1.0 / 3.0, atol=1e-15)


@pytest.mark.parametrize("robot", ROBOTS)
def test_mjcf_spokes_are_eq_3_3(robot):
    model = build_model(robot)
    lay = RobotLayout.from_model(model)
    for joints in (lay.mass_qvel, lay.base_qvel):
        axes = model.jnt_axis[model.dof_jntid[joints]]
        np.testing.assert_allclose(axes, analytic.SPOKE_AXES[: len(joints)], atol=1e-12)


def test_functions_vectorise_over_time_samples():
    rng = np.random.default_rng(0)
    rotation = np.stack([_random_rotation(rng) for _ in range(6)]).reshape(2, 3, 3, 3)
    q = rng.uniform(0.05, 0.25, (2, 3, 4))
    centre = rng.normal(size=(2, 3, 3))
    batch = analytic.point_positions(centre, rotation, q)
    assert batch.shape == (2, 3, 4, 3)
    np.testing.assert_allclose(batch[1, 2], analytic.point_positions(centre[1, 2], rotation[1, 2], q[1, 2]))


def _random_rotation(rng):
    quat = rng.normal(size=4)
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat / np.linalg.norm(quat))
    return mat.reshape(3, 3)


def _random_state(robot, seed):
    """A compiled robot in a random state with random servo commands, after mj_forward."""
    rng = np.random.default_rng(seed)
    model = build_model(robot)
    data = mujoco.MjData(model)
    lay = RobotLayout.from_model(model)
    quat = rng.normal(size=4)
    data.qpos[lay.shell_qpos] = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat)])
    data.qpos[2] = 2.0  # in the air: no contact, the shell's motion is free
    data.qvel[:] = rng.normal(scale=2.0, size=model.nv)
    data.qpos[lay.mass_qpos] = rng.uniform(0.05, 0.25, 4)
    data.qpos[lay.base_qpos] = rng.uniform(0.02, 0.1, lay.base_qpos.size)
    data.ctrl[:] = data.qpos[lay.spoke_qpos] + rng.normal(scale=0.01, size=model.nu)
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)
    return model, data, lay, robot_params(model, robot)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("seed", range(3))
def test_kinematics_and_forces_equal_mujoco_at_random_states(robot, seed):
    model, data, lay, p = _random_state(robot, seed)
    centre, rotation, v_c, omega, a_c, omega_dot = _shell_state(data.qpos, data.qvel, data.qacc, lay)
    q, qd, qdd = data.qpos[lay.mass_qpos], data.qvel[lay.mass_qvel], data.qacc[lay.mass_qvel]
    pos = analytic.point_positions(centre, rotation, q)
    vel = analytic.point_velocities(v_c, omega, rotation, q, qd)
    acc = analytic.point_accelerations(a_c, omega, omega_dot, rotation, q, qd, qdd)
    res = np.zeros(6)
    for i, body in enumerate(lay.mass_bodies):
        np.testing.assert_allclose(pos[i], data.xpos[body], atol=1e-12)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, res, 0)
        np.testing.assert_allclose(vel[i], res[3:], atol=1e-11)
        mujoco.mj_objectAcceleration(model, data, mujoco.mjtObj.mjOBJ_BODY, body, res, 0)
        np.testing.assert_allclose(acc[i], res[3:] + model.opt.gravity, atol=1e-10)

    base = data.qpos[lay.base_qpos] if lay.base_qpos.size else p.spring_base_home
    force = analytic.actuator_forces(
        p.mass, acc, rotation, p.gravity, q, base, p.spring_stiffness, p.spring_free_length
    )
    sim = data.actuator_force[lay.mass_actuators]
    assert np.max(np.abs(force - sim)) <= 1e-9 * max(1.0, np.max(np.abs(sim)))
    if lay.base_qpos.size:
        b_acc = analytic.point_accelerations(
            a_c, omega, omega_dot, rotation, base, data.qvel[lay.base_qvel], data.qacc[lay.base_qvel]
        )
        b_force = analytic.spring_base_forces(
            p.spring_base_mass, b_acc, rotation, p.gravity, q, base, p.spring_stiffness, p.spring_free_length
        )
        b_sim = data.actuator_force[lay.base_actuators]
        assert np.max(np.abs(b_force - b_sim)) <= 1e-9 * max(1.0, np.max(np.abs(b_sim)))


@pytest.mark.parametrize("robot", ["spring", "vss"])
def test_spring_energy_equals_mujoco(robot):
    model, data, lay, p = _random_state(robot, 7)
    q = data.qpos[lay.mass_qpos]
    base = data.qpos[lay.base_qpos] if lay.base_qpos.size else p.spring_base_home
    energy = analytic.spring_energy(q, base, p.spring_stiffness, p.spring_free_length).sum()
    # MuJoCo's potential energy is gravity plus springs: remove gravity to isolate the springs.
    gravity_energy = -np.sum(model.body_mass[:, None] * data.xipos, axis=0) @ model.opt.gravity
    assert energy == pytest.approx(data.energy[0] - gravity_energy, rel=1e-9, abs=1e-12)


def _motion(q, qdot=None, qddot=None):
    z = np.zeros(4)
    return analytic.SpokeMotion(np.ones(4), np.arange(4), q, z if qdot is None else qdot, z if qddot is None else qddot)


def test_forward_models_roll_toward_the_centre_of_mass():
    p = robot_params(build_model("nominal"))
    # Shift the masses' centre 10 mm along +x with the steering law's closed form (physics notes).
    q = p.mass_home + 3 * analytic.SPOKE_AXES @ np.array([0.01, 0.0, 0.0])
    for fn in (analytic.shell_angular_acceleration_exact, analytic.shell_angular_acceleration_simplified):
        omega_dot = fn(p, np.eye(3), np.zeros(3), _motion(q))
        # omega_y > 0 rolls the centre towards +x: v = omega x (R e_z) = (R omega_y, -R omega_x, 0).
        assert omega_dot[1] > 0 and abs(omega_dot[0]) < 1e-12 and abs(omega_dot[2]) < 1e-12


def test_exact_forward_model_matches_the_constant_moment_prediction():
    """At rest, a COM offset d gives I_c omega_dot = 4 m g d (eq. 5.3, 5.6), I_c about the contact."""
    p = robot_params(build_model("nominal"))
    d = 0.01
    q = p.mass_home + 3 * analytic.SPOKE_AXES @ np.array([d, 0.0, 0.0])
    omega_dot = analytic.shell_angular_acceleration_exact(p, np.eye(3), np.zeros(3), _motion(q))
    r = analytic.point_positions(np.array([0, 0, p.shell_radius]), np.eye(3), q)
    inertia_y = p.shell_inertia + p.shell_mass * p.shell_radius**2 + p.mass * np.sum(r[:, 0] ** 2 + r[:, 2] ** 2)
    assert omega_dot[1] == pytest.approx(4 * p.mass * 9.81 * d / inertia_y, rel=1e-12)


def test_euler_angles_invert_the_zyx_rotation():
    alpha, beta, gamma = 0.3, -0.4, 1.1
    c, s = np.cos, np.sin
    rz = np.array([[c(alpha), -s(alpha), 0], [s(alpha), c(alpha), 0], [0, 0, 1]])
    ry = np.array([[c(beta), 0, s(beta)], [0, 1, 0], [-s(beta), 0, c(beta)]])
    rx = np.array([[1, 0, 0], [0, c(gamma), -s(gamma)], [0, s(gamma), c(gamma)]])
    np.testing.assert_allclose(analytic.euler_zyx(rz @ ry @ rx), [alpha, beta, gamma], atol=1e-14)


@pytest.mark.parametrize("seed", range(3))
def test_spoke_loads_equal_the_full_actuator_force_of_a_point_held_still(seed):
    rng = np.random.default_rng(seed)
    rotation = _random_rotation(rng)
    a_c, omega, omega_dot, g = rng.normal(size=(4, 3))
    q, qdot = rng.uniform(0.05, 0.25, 4), rng.normal(size=4)
    acc = analytic.point_accelerations(a_c, omega, omega_dot, rotation, q, qdot, np.zeros(4))
    full = analytic.actuator_forces(1.3, acc, rotation, g, q)
    loads = analytic.spoke_loads(1.3, rotation.T @ (a_c - g), rotation.T @ omega, q)
    np.testing.assert_allclose(loads, full, atol=1e-12)


def test_quat_to_rotation_matches_mujoco_single_and_batched():
    rng = np.random.default_rng(4)
    quats = rng.normal(size=(5, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    batched = analytic.quat_to_rotation(quats)
    for quat, rotation in zip(quats, batched, strict=True):
        expected = np.empty(9)
        mujoco.mju_quat2Mat(expected, quat)
        np.testing.assert_allclose(rotation, expected.reshape(3, 3), atol=1e-15)
        np.testing.assert_allclose(analytic.quat_to_rotation(quat), expected.reshape(3, 3), atol=0)
