"""The grade limits from statics (rollbot_gym.sim.limits), checked against brute force and in simulation."""

import math

import mujoco
import numpy as np
import pytest

from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.model.analytic import SPOKE_AXES
from rollbot_gym.sim.limits import SpokeLimits, grade_limits, random_rotations, reach

ROBOTS = {
    "nominal": {"robot": "nominal"},
    "vss1600": {"robot": "vss", "spring_stiffness": 1600.0, "base_drive": "self_locking"},
}
FAST = {"timestep": 0.005, "frame_skip": 4}


@pytest.mark.parametrize("name", list(ROBOTS))
def test_the_reach_is_the_most_any_feasible_configuration_gives(name):
    """No configuration sampled within every spoke's limits gives more moment than the programme's
    optimum, and the optimum's configuration satisfies them and gives its value."""
    env = RollbotEnv(**ROBOTS[name])
    limits = SpokeLimits.of(env.params, env.servo)
    rng = np.random.default_rng(1)
    rotations = random_rotations(40, rng)
    azimuth = rng.uniform(0, 2 * np.pi, 40)
    uphill = np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros(40)], axis=1)
    moment, configuration = reach(limits, rotations, uphill)
    for k in range(40):
        along = rotations[k].T @ uphill[k] @ SPOKE_AXES.T
        load = 9.81 * rotations[k][2] @ SPOKE_AXES.T
        value = 0.0
        for i in range(4):
            a, b = limits.constraints(np.array([load[i]]))
            assert np.all(a @ configuration[k, i] <= b[0] + 1e-9)
            value += along[i] * (limits.mass * configuration[k, i, 0] + limits.base_mass * configuration[k, i, 1])
            samples = np.column_stack([rng.uniform(0.0, 0.3, 20_000), rng.uniform(0.0, 0.15, 20_000)])
            if not np.isfinite(limits.min_length):  # a fixed base
                samples[:, 1] = limits.base_range[0]
            feasible = samples[np.all(samples @ a.T <= b[0], axis=1)]
            best = along[i] * (feasible @ np.array([limits.mass, limits.base_mass]))
            assert best.max() <= along[i] * (configuration[k, i] @ np.array([limits.mass, limits.base_mass])) + 1e-9
        assert value == pytest.approx(moment[k], abs=1e-12)


def test_the_limits_in_degrees():
    """The recommended robot's springs tie its masses to bases of half their travel: it holds less."""
    nominal = grade_limits(RollbotEnv(**ROBOTS["nominal"]))
    stiff = grade_limits(RollbotEnv(**ROBOTS["vss1600"]))
    assert 3.4 < nominal.hold_least < 3.8 and 4.9 < nominal.hold_most < 5.3
    assert 2.7 < stiff.hold_least < 3.1 and stiff.hold_most < nominal.hold_most
    assert nominal.climb_least < nominal.hold_least and stiff.climb_least < stiff.hold_least
    # The uphill floor: the potential energy per metre, M g sin(theta).
    assert nominal.robot_mass == pytest.approx(9.0) and stiff.robot_mass == pytest.approx(9.2)


def _hold(env, controller, rotation, grade, uphill):
    """Hold the start (the goal task) from rest in ``rotation`` on ``grade`` (deg) rising along ``uphill``:
    ``(final error, worst error)`` in m."""
    options = {"grade_deg": grade, "uphill_deg": math.degrees(uphill), "goal": (0.0, 1e-3)}
    obs, _ = env.reset(seed=0, options=options)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    env.data.qpos[3:7] = quat
    env.unwrapped._lay_ground(env.unwrapped.ground)  # the floor under the shell as it now stands
    mujoco.mj_forward(env.model, env.data)
    obs = env.unwrapped._get_obs()
    state, start, worst = None, np.array([True]), 0.0
    for _ in range(env.task.horizon_steps):
        action, state = controller.predict(obs, state=state, episode_start=start)
        start = np.array([False])
        obs, _, terminated, truncated, info = env.step(action)
        worst = max(worst, info["tracking_error"])
        if terminated or truncated:
            break
    return info["tracking_error"], worst


@pytest.mark.parametrize("name", list(ROBOTS))
def test_a_hold_just_under_the_limit_succeeds_and_just_over_it_fails(name):
    """In the orientation that holds least, the slope controller holds 95 % of that orientation's limit
    (within the goal's 2 cm, from rest with its masses at home) and not 105 % of it; and past the best
    orientation's limit the robot rolls away."""
    env = RollbotEnv(**ROBOTS[name], task="goal", grade_deg=1.0, **FAST)
    controller = ComShiftController(env)
    limits = SpokeLimits.of(env.params, env.servo)
    rng = np.random.default_rng(0)
    rotations = random_rotations(4000, rng)
    azimuth = rng.uniform(0.0, 2 * np.pi, 4000)
    moment, _ = reach(limits, rotations, np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros(4000)], axis=1))
    scale = env.params.total_mass * env.params.shell_radius
    least, most = int(np.argmin(moment)), int(np.argmax(moment))
    limit = math.degrees(math.asin(moment[least] / scale))
    final, worst = _hold(env, controller, rotations[least], 0.95 * limit, azimuth[least])
    assert final < 0.01 and worst < 0.05, (final, worst)
    final, worst = _hold(env, controller, rotations[least], 1.05 * limit, azimuth[least])
    assert final > 0.01 or worst > 0.05, (final, worst)
    best = math.degrees(math.asin(moment[most] / scale))
    final, _ = _hold(env, controller, rotations[most], 1.05 * best, azimuth[most])
    assert final > 1.0
