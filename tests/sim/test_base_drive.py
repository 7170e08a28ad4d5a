"""Spring-base drives and the 'support' schedule: the self-locking accounting against hand
computations, the work-energy balance under both drives, the schedule's equations and savings, and
the recommended ID in the single and batched envs."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.schedules import supporting_bases
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.model import analytic
from rollbot_gym.sim.energy import MASS_ACTUATORS, EnergyMeter
from rollbot_gym.sim.servo import MIN_SPRING_LENGTH

VSS = "rollbot_gym/RollbotVSS-v1"
STIFF = 400.0  # N/m: the springs can carry a whole weight within the bases' travel


def test_the_meter_charges_as_a_hand_computation():
    """Two physics steps, four mass motors and two bases; every number below worked out by hand."""
    force = np.array([[2.0, 0, 0, 0, 4.0, -3.0], [0, 0, 0, 0, 4.0, 2.0]])  # N
    velocity = np.array([[1.0, 0, 0, 0, 0.5, 1.0], [1.0, 0, 0, 0, 1.5, 1.0], [0, 0, 0, 0, -1.0, -1.0]])  # m/s
    # Mean powers (W): step 1: mass 2, bases 4 and -3; step 2: bases 1 and 0. Copper loss F^2/4: 1; 4, 2.25; 4, 1.
    locking = EnergyMeter("electrical", "self_locking", base_efficiency=0.25, motor_constant=2.0)(force, velocity, 0.5)
    assert locking.masses == pytest.approx((2 + 1) * 0.5)  # max(P + J, 0)
    assert locking.bases == pytest.approx((4 / 0.25 + 3 * (4 - 2) + 1 / 0.25 + 0) * 0.5)  # P/eta, |P| (1/eta - 2)
    assert locking.joule_loss == pytest.approx(1 * 0.5)  # the screw's motor is not charged copper loss
    assert locking.work_net == pytest.approx((2 + 4 - 3 + 1) * 0.5)
    assert locking.work_positive == pytest.approx((2 + 4 + 1) * 0.5)
    assert locking.total == pytest.approx(locking.masses + locking.bases)
    direct = EnergyMeter("electrical", "direct", motor_constant=2.0)(force, velocity, 0.5)
    assert direct.bases == pytest.approx((4 + 4 + 0 + 1 + 4 + 0 + 1) * 0.5)  # max(-3 + 2.25, 0) = 0
    assert direct.joule_loss == pytest.approx((1 + 4 + 2.25 + 4 + 1) * 0.5)
    for model in ("positive_work", "absolute_work"):  # the screw's input work is the same under every model
        assert EnergyMeter(model, "self_locking", 0.25)(force, velocity, 0.5).bases == pytest.approx(locking.bases)
    assert EnergyMeter("positive_work", "direct")(force, velocity, 0.5).bases == pytest.approx((4 + 1) * 0.5)
    assert EnergyMeter("absolute_work", "direct")(force, velocity, 0.5).bases == pytest.approx((4 + 3 + 1) * 0.5)


def _hand_charge(force: np.ndarray, velocity: np.ndarray, dt: float, eta: float, k_m: float) -> tuple[float, float]:
    """Mass motors (electrical) and self-locking bases, one physics step and actuator at a time."""
    masses = bases = 0.0
    for k in range(force.shape[0]):
        for j in range(force.shape[1]):
            power = force[k, j] * (velocity[k, j] + velocity[k + 1, j]) / 2
            if j < MASS_ACTUATORS:
                masses += max(power + force[k, j] ** 2 / k_m**2, 0.0) * dt
            elif power > 0:
                bases += power / eta * dt
            else:
                bases += -power * (1 / eta - 2) * dt
    return masses, bases


def test_the_env_charges_its_recorded_forces_and_speeds_as_by_hand():
    env = RollbotEnv(robot="vss", spring_stiffness=STIFF, base_drive="self_locking", base_efficiency=0.35)
    controller = ComShiftController(env, spring_bases="support")
    obs, _ = env.reset(seed=2, options={"goal": (0.4, 0.4), "duration": 5.0})
    charged_bases = 0.0
    for _ in range(60):
        obs, _, _, _, info = env.step(controller.predict(obs)[0])
        masses, bases = _hand_charge(
            env.substep_force[0], env.substep_velocity[0], env.model.opt.timestep, 0.35, env.motor_constant
        )
        assert info["energy_masses"] == pytest.approx(masses, rel=1e-9, abs=1e-12)
        assert info["energy_bases"] == pytest.approx(bases, rel=1e-9, abs=1e-12)
        assert info["energy"] == info["energy_masses"] + info["energy_bases"]
        assert info["reward_energy"] == pytest.approx(-env.weights.energy * info["energy"])
        charged_bases += bases
    assert charged_bases > 0.01  # the bases did move


def test_work_energy_balance_closes_under_both_drives(contact_work):
    """Actuator work + contact work = change of kinetic + gravitational + spring energy, within 1 % of
    the actuators' gross work, with the bases moving (the support schedule); the drive changes the
    accounting, not the physics."""
    contact = contact_work
    final, charged = {}, {}
    for drive in ("direct", "self_locking"):
        env = RollbotEnv(robot="vss", spring_stiffness=STIFF, base_drive=drive)
        controller = ComShiftController(env, spring_bases="support")
        obs, _ = env.reset(seed=1, options={"goal": (0.5, 0.3), "duration": 6.0})
        mujoco.mj_forward(env.model, env.data)
        start = float(env.data.energy.sum())
        contact[0] = work = gross = charged[drive] = 0.0
        for _ in range(250):
            obs, _, terminated, _, info = env.step(controller.predict(obs)[0])
            work += info["work_net"]
            gross += 2 * info["work_positive"] - info["work_net"]  # sum |P| dt of all actuators
            charged[drive] += info["energy"]
            assert not terminated
        final[drive] = env.data.qpos.copy()
        mujoco.mj_forward(env.model, env.data)
        change = float(env.data.energy.sum()) - start
        assert gross > 0.5
        assert abs(work + contact[0] - change) <= 0.01 * gross, drive
    np.testing.assert_array_equal(final["direct"], final["self_locking"])
    assert charged["self_locking"] < 0.5 * charged["direct"]  # the bases hold their springs' loads for free


def test_base_drive_arguments_are_checked():
    for eta in (0.0, 0.5, 0.7, -0.1, float("nan")):
        with pytest.raises(ValueError, match="base_efficiency"):
            RollbotEnv(robot="vss", base_drive="self_locking", base_efficiency=eta)
    with pytest.raises(ValueError, match="unknown base_drive"):
        RollbotEnv(robot="vss", base_drive="hydraulic")
    for robot in ("nominal", "spring"):
        with pytest.raises(ValueError, match="VSS"):
            RollbotEnv(robot=robot, base_drive="self_locking")
    assert RollbotEnv(robot="vss", base_efficiency=0.9).base_drive == "direct"  # eta is a self-locking drive's only


def test_robots_without_driven_bases_charge_the_masses_alone():
    env = RollbotEnv(robot="spring", spring_stiffness=50.0)
    env.reset(seed=0)
    for _ in range(10):
        _, _, _, _, info = env.step(np.full(4, 0.3))
        assert info["energy_bases"] == 0.0 and info["energy"] == info["energy_masses"] > 0


def test_supporting_bases_cancel_the_mass_motors_load():
    env = RollbotEnv(robot="vss", spring_stiffness=STIFF)
    params, servo = env.params, env.servo
    low, high = servo.setpoint_low[4:], servo.setpoint_high[4:]
    rng = np.random.default_rng(0)
    up = rng.normal(size=(200, 3))
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    specific_force = 9.81 * up + rng.normal(scale=0.2, size=(200, 3))
    omega = rng.normal(scale=1.0, size=(200, 3))
    q = params.mass_home + rng.uniform(-0.03, 0.03, (200, 4))
    bases = supporting_bases(q, specific_force, omega, params, low, high)
    load = analytic.spoke_loads(params.mass, specific_force, omega, q)
    mass_motor = load + STIFF * analytic.spring_extension(q, bases, params.spring_free_length)  # eq. 3.21
    inside = (bases > low + 1e-12) & (bases < np.minimum(high, q - MIN_SPRING_LENGTH) - 1e-12)
    assert inside.mean() > 0.8
    np.testing.assert_allclose(mass_motor[inside], 0.0, atol=1e-9)
    assert np.all(bases >= low - 1e-12) and np.all(bases <= high + 1e-12)
    assert np.all(bases <= q - MIN_SPRING_LENGTH + 1e-12)


def test_the_recommended_id_steps_alike_in_the_single_and_batched_envs():
    kwargs = rollbot_gym.RECOMMENDED_KWARGS
    single = gym.make(rollbot_gym.RECOMMENDED_ID).unwrapped
    assert (single.base_drive, single.params.spring_stiffness) == (kwargs["base_drive"], kwargs["spring_stiffness"])
    venv = gym.make_vec(rollbot_gym.RECOMMENDED_ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv, RollbotVectorEnv) and venv.core.base_drive == "self_locking"
    controller = ComShiftController(single, spring_bases="support")
    v_obs, _ = venv.reset(seed=4)
    single.reset(seed=4)
    masses = bases = 0.0
    for _ in range(30):
        actions = controller.predict(v_obs)[0]
        v_obs, _, _, _, v_info = venv.step(actions)
        _, _, _, _, info = single.step(actions[0])
        for key in ("energy", "energy_masses", "energy_bases", "joule_loss", "work_net"):
            assert v_info[key][0] == pytest.approx(info[key], abs=1e-9), key
        masses, bases = masses + info["energy_masses"], bases + info["energy_bases"]
    assert 0 < masses < bases  # the springs carry the loads: the mass motors hardly draw


def test_a_partial_support_fraction_spends_less_than_the_whole_load():
    """Below the whole load, the screws' work falls as f and the copper loss rises as (1 - f)^2:
    f = 0.9 costs less than f = 1 on the same line, and f = 0.5 more, tracking alike."""
    env = gym.make(rollbot_gym.RECOMMENDED_ID, timestep=0.005, frame_skip=4)
    energy, error = {}, {}
    for fraction in (1.0, 0.9, 0.5):
        policy = ComShiftController(env, spring_bases="support", support_fraction=fraction)
        obs, _ = env.reset(seed=4, options={"goal": (0.6, 0.2), "duration": 6.0})
        done, worst = False, 0.0
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            worst, done = max(worst, info["tracking_error"]), terminated or truncated
        energy[fraction], error[fraction] = info["episode_energy"], worst
    assert energy[0.9] < 0.97 * energy[1.0] and energy[0.5] > energy[1.0]
    assert max(error.values()) < 0.01 * np.hypot(0.6, 0.2)
    with pytest.raises(ValueError, match="support_fraction"):
        ComShiftController(env, spring_bases="support", support_fraction=1.5)
    with pytest.raises(ValueError, match="support_fraction applies"):
        ComShiftController(env, spring_bases="share", support_fraction=0.9)
