"""Terrain in the envs: the ground drawn per episode and seeded, the floor posed on it, single and
batched envs alike, energy on a grade, the privileged view, and the flat IDs unchanged."""

import dataclasses
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.tunings import TARGET_BAND, TUNINGS
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.sim.terrain import MAX_GRADE_DEG, TerrainConfig, contact_planes, curvature_bound, heights

FAST = {"timestep": 0.005, "frame_skip": 4}
ROUGH = {"grade_deg": (0.0, 3.0), "roughness": (0.0, 0.004), **FAST}


def _roll(env, steps, action=None, seed=0, options=None):
    obs, info = env.reset(seed=seed, options=options)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(
            np.full(env.action_space.shape, 0.3) if action is None else action
        )
        out.append(obs)
        assert not terminated, info.get("physics_error")
    return np.array(out), info


def test_the_ground_is_drawn_per_episode_and_seeded():
    env = RollbotEnv(robot="nominal", **ROUGH)
    first, _ = _roll(env, 30, seed=5)
    ground = env.ground
    again, _ = _roll(env, 30, seed=5)
    np.testing.assert_array_equal(first, again)
    assert env.ground.grade_deg == ground.grade_deg and env.ground.uphill_deg == ground.uphill_deg
    np.testing.assert_array_equal(env.ground.modes, ground.modes)
    _roll(env, 1, seed=6)
    assert env.ground.grade_deg != ground.grade_deg and not np.array_equal(env.ground.modes, ground.modes)
    assert 0.0 <= env.ground.grade_deg <= 3.0 and 0.0 <= env.ground.roughness <= 0.004


def test_the_relief_has_the_rms_height_asked_for_and_starts_flat():
    config = TerrainConfig.from_arguments(0.0, None, 0.004, 1.0, False)
    rng = np.random.default_rng(0)
    grid = np.stack(np.meshgrid(np.linspace(-8, 8, 401), np.linspace(-8, 8, 401)), axis=-1)
    rms = []
    for _ in range(20):
        ground = config.draw(rng, 0.29)
        z = ground.height(grid)
        far = np.linalg.norm(grid, axis=-1) > 1.0
        rms.append(np.sqrt(np.mean(z[far] ** 2)))
        assert ground.height(np.zeros(2)) == pytest.approx(ground.slope[2])  # the start's pad: the mean plane
    assert np.mean(rms) == pytest.approx(0.004, rel=0.1)


def test_the_floor_is_a_real_inclined_surface_under_the_shell():
    """MuJoCo's contact with the posed floor lies on the ground, its normal the ground's there."""
    env = RollbotEnv(robot="nominal", grade_deg=2.5, uphill_deg=30.0, roughness=0.004, **FAST)
    env.reset(seed=3)
    for _ in range(120):
        env.step(np.array([0.3, -0.2, 0.1, -0.2]))
        mujoco.mj_forward(env.model, env.data)
        contact = env.data.contact[0]
        ground = env.ground
        h = ground.height(contact.pos[:2])
        # The plane is the tangent half a step ahead: it stands off the ground by micrometres.
        assert abs(contact.pos[2] - contact.dist / 2 - h) < 2e-5
        gradient = np.array([(ground.height(contact.pos[:2] + d) - h) / 1e-6 for d in np.eye(2) * 1e-6])
        normal = np.append(-gradient, 1.0) / np.linalg.norm(np.append(-gradient, 1.0))
        assert np.degrees(np.arccos(min(1.0, abs(contact.frame[:3] @ normal)))) < 0.3
    # On a grade alone the floor is the one inclined plane all along.
    env = RollbotEnv(robot="nominal", grade_deg=2.0, uphill_deg=0.0, **FAST)
    env.reset(seed=1)
    pos, quat = env.model.geom_pos[env.core.floor].copy(), env.model.geom_quat[env.core.floor].copy()
    tilt = np.empty(9)
    mujoco.mju_quat2Mat(tilt, quat)
    assert np.degrees(np.arccos(tilt[8])) == pytest.approx(2.0, abs=1e-9)
    for _ in range(50):
        env.step(np.zeros(4))
    np.testing.assert_array_equal(env.model.geom_pos[env.core.floor], pos)
    assert env.data.qpos[0] < -0.01  # masses at home: it rolls downhill (the grade rises along +x)


def test_single_and_batched_envs_agree_on_the_same_draws():
    n = 3
    venv = RollbotVectorEnv(n, robot="vss", spring_stiffness=1600.0, observe_terrain=True, **ROUGH)
    singles = [RollbotEnv(robot="vss", spring_stiffness=1600.0, observe_terrain=True, **ROUGH) for _ in range(n)]
    obs, _ = venv.reset(seed=40)
    for i, env in enumerate(singles):
        single_obs, _ = env.reset(seed=40 + i)
        np.testing.assert_array_equal(obs[i], single_obs)
        assert venv.grounds[i].grade_deg == env.ground.grade_deg
        np.testing.assert_array_equal(venv.grounds[i].modes, env.ground.modes)
    rng = np.random.default_rng(0)
    for _ in range(60):
        actions = rng.uniform(-0.4, 0.4, (n, 8))
        obs, reward, terminated, truncated, info = venv.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, inf = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert reward[i] == r
            assert info["potential_energy"][i] == inf["potential_energy"]


def test_the_work_energy_balance_closes_on_a_grade(contact_work):
    """Actuator work + contact work = change of kinetic + gravitational + spring energy on a 2 degree
    grade (the robot climbing and rolling across it), within 1 % of the gross work; and the info's
    potential energy is MuJoCo's gravitational energy gained since the reset."""
    contact = contact_work
    env = RollbotEnv(robot="vss", spring_stiffness=1600.0, base_drive="self_locking", grade_deg=2.0, uphill_deg=45.0)
    controller = ComShiftController(env)
    obs, _ = env.reset(seed=1, options={"goal": (0.5, 0.3), "duration": 6.0})
    mujoco.mj_forward(env.model, env.data)
    start, gravity_start = float(env.data.energy.sum()), _gravity_energy(env)
    contact[0] = work = gross = 0.0
    for _ in range(250):
        obs, _, terminated, _, info = env.step(controller.predict(obs)[0])
        work += info["work_net"]
        gross += 2 * info["work_positive"] - info["work_net"]
        assert not terminated
    mujoco.mj_forward(env.model, env.data)
    change = float(env.data.energy.sum()) - start
    assert info["potential_energy"] == pytest.approx(_gravity_energy(env) - gravity_start, abs=1e-9)
    assert info["potential_energy"] > 0.5  # it climbed: M g dz over ~0.2 m of rise along the line's uphill part
    assert gross > 1.0
    assert abs(work + contact[0] - change) <= 0.01 * gross


def _gravity_energy(env):
    return -np.sum(env.model.body_mass[:, None] * env.data.xipos, axis=0) @ env.model.opt.gravity


def test_the_terrain_block_is_the_privileged_view_and_off_by_default():
    plain = RollbotEnv(robot="nominal", **ROUGH)
    seen = RollbotEnv(robot="nominal", observe_terrain=True, **ROUGH)
    assert "terrain" not in plain.observation_structure and plain.observation_space.shape == (33,)
    block = seen.observation_structure["terrain"]
    obs, _ = seen.reset(seed=2)
    plain_obs, _ = plain.reset(seed=2)
    np.testing.assert_array_equal(obs[: block.start], plain_obs)
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, seen.data.qpos[3:7])
    mean_normal = rotation.reshape(3, 3) @ obs[block][3:6]  # the mean plane's normal, back in the world
    theta = math.radians(seen.ground.grade_deg)
    assert mean_normal[2] == pytest.approx(math.cos(theta), abs=1e-12)


def test_terrain_arguments_and_options_are_checked():
    for bad in (-1.0, MAX_GRADE_DEG + 1, (2.0, 1.0), (0.0, 1.0, 2.0)):
        with pytest.raises(ValueError, match="grade_deg"):
            RollbotEnv(grade_deg=bad)
    with pytest.raises(TypeError, match="grade_deg"):
        RollbotEnv(grade_deg="steep")
    with pytest.raises(ValueError, match="roughness"):
        RollbotEnv(roughness=0.05)  # curves the ground beyond the shell's 1/R at the 1 m wavelength
    assert curvature_bound(0.004, 1.0) * 0.29 < 1.0
    with pytest.raises(ValueError, match="terrain env"):
        RollbotEnv().reset(options={"grade_deg": 1.0})
    env = RollbotEnv(**ROUGH)
    with pytest.raises(ValueError, match="grade_deg"):
        env.reset(options={"grade_deg": -2.0})
    env.reset(seed=0, options={"grade_deg": 1.5, "uphill_deg": 90.0, "roughness": 0.0})
    assert (env.ground.grade_deg, env.ground.uphill_deg, env.ground.roughness) == (1.5, 90.0, 0.0)


def test_the_terrain_ids_default_to_the_slope_controller():
    for env_id in rollbot_gym.TERRAIN_IDS:
        env = gym.make(env_id)
        assert ComShiftController(env).tuning_name == "slope"
        assert not env.unwrapped.terrain.flat
    assert ComShiftController(gym.make(rollbot_gym.RECOMMENDED_ID)).tuning_name == "adaptive"


# An existing ID's episode, bit for bit as 0.3.0 (commit 68a1743, before terrain) gave it: the reward's
# sum, the episode energy, the first six observation entries and the centre after 120 controller steps
# from reset(seed=3), the controller tuned as 0.3.0 had it (the flat tuning with the target
# feed-forward's band, which it has no longer: issue 39).
TUNING_OF_0_3_0 = dataclasses.replace(TUNINGS["adaptive"], target_band=TARGET_BAND)
BEFORE_TERRAIN = {
    ("rollbot_gym/RollbotNominal-v1", False): [
        116.84067851044384,
        3.1147028245160446,
        -0.3017488155122593,
        -0.3666378836238786,
        -0.8800706304773215,
        0.0732208501494306,
        0.034096004786819234,
        -0.03926896371396356,
        0.0019169134728841584,
        0.023101899770480352,
        0.28958901727359554,
    ],
    ("rollbot_gym/RollbotNominal-v1", True): [
        116.54464310464003,
        3.0779210856675365,
        -0.7703680283451722,
        -0.14840544488483198,
        -0.6200878363845782,
        -0.1367704109850119,
        0.2163812804973241,
        0.11590251354772635,
        -0.007517942953258272,
        -0.07821354407507775,
        0.2895871196958136,
    ],
    ("rollbot_gym/RollbotVSSLocking-v2", False): [
        119.6387584469644,
        0.31026235950893566,
        -0.3016160886481825,
        -0.366856823609814,
        -0.8800248894431864,
        0.07329150487622568,
        0.03413028190818285,
        -0.039315867967661504,
        0.0019229749503848197,
        0.023174572415057063,
        0.2895877007976703,
    ],
    ("rollbot_gym/RollbotVSSLocking-v2", True): [
        115.49187022856424,
        3.5777853119099055,
        -0.7699900725296625,
        -0.14864240909392337,
        -0.6205003806803977,
        -0.13034339223860741,
        0.21712077200381463,
        0.10765936828512075,
        -0.00767337251806806,
        -0.07827101513001851,
        0.2895858617342381,
    ],
}


@pytest.mark.parametrize("env_id, randomize", list(BEFORE_TERRAIN))
def test_a_flat_id_plays_as_before_terrain(env_id, randomize):
    env = gym.make(env_id, **({"randomize": True, **FAST} if randomize else {}))
    assert env.unwrapped.terrain.flat and env.unwrapped.core.floor == -1
    controller = ComShiftController(env, TUNING_OF_0_3_0)
    obs, _ = env.reset(seed=3)
    total = 0.0
    for _ in range(120):
        obs, reward, _, _, info = env.step(controller.predict(obs)[0])
        total += reward
    got = [total, info["episode_energy"], *obs[:6], *env.unwrapped.data.qpos[:3]]
    assert got == BEFORE_TERRAIN[(env_id, randomize)]


def test_heights_agree_with_the_compiled_surface():
    config = TerrainConfig.from_arguments(2.0, 60.0, 0.003, 1.0, False)
    ground = config.draw(np.random.default_rng(1), 0.29)
    centre = np.array([0.7, -0.4, ground.height(np.array([0.7, -0.4])) + 0.29])
    points, normals = contact_planes(centre[None], ground.slope[None], ground.modes[None])
    assert points[0, 2] == pytest.approx(float(heights(points[0, :2], ground.slope, ground.modes)), abs=1e-12)
    # The contact point is where the ground's normal passes through the centre.
    offset = centre - points[0]
    assert np.linalg.norm(np.cross(offset, normals[0])) < 1e-6 * np.linalg.norm(offset)


def _passive_roll(env, seconds, options):
    """A roll with the masses held off centre (no feedback), over a relief: the centre's path."""
    env.reset(seed=11, options=options)
    path = []
    for _ in range(int(round(seconds / env.dt))):
        env.step(np.array([0.0, 0.5, -0.25, -0.25]))
        path.append(env.data.qpos[:2].copy())
    return np.array(path)


class _PosedEveryPhysicsStep(RollbotEnv):
    """The floor posed tangent under the shell before every physics step, not once a control step."""

    def _simulate(self):
        forces, speeds = self.substep_force[0], self.substep_velocity[0]
        speeds[0] = self._speed_view
        for k in range(self.frame_skip):
            points, quats, self._planes = self.core.ground_contact(self._qpos, self._slopes, self._modes)
            self.model.geom_pos[self.core.floor], self.model.geom_quat[self.core.floor] = points[0], quats[0]
            mujoco.mj_step(self.model, self.data)
            forces[k] = self._force_view
            speeds[k + 1] = self._speed_view


def test_posing_the_floor_once_a_control_step_follows_the_relief():
    """Over a 5 mm relief a passive roll of 0.45 m with the floor posed once a control step stays
    within 1 mm of the same roll with the floor posed at every physics step."""
    options = {"grade_deg": 1.0, "uphill_deg": 0.0, "roughness": 0.005}
    kwargs = dict(robot="nominal", grade_deg=1.0, roughness=0.005, **FAST)
    once = _passive_roll(RollbotEnv(**kwargs), 3.0, options)
    every = _passive_roll(_PosedEveryPhysicsStep(**kwargs), 3.0, options)
    assert np.linalg.norm(once[-1] - once[0]) > 0.4
    assert np.linalg.norm(once - every, axis=1).max() < 1e-3


def test_the_posed_floor_rolls_as_mujocos_height_field_does():
    """The first second of a passive roll on a grade into a relief, against MuJoCo's height-field
    contact with the same ground sampled at 1 cm: within 2 mm over 8 cm. (MuJoCo's height field
    touches the shell at two or three facets where the plane touches it at one point; on the grade
    alone the two drift apart by about 1 mm in that second, two fields of 1 and 0.5 cm by 0.35 mm.)"""
    from rollbot_gym.model.robots import load_spec

    options = {"grade_deg": 1.0, "uphill_deg": 0.0, "roughness": 0.004}
    env = RollbotEnv(robot="nominal", timestep=0.002, frame_skip=1, grade_deg=1.0, roughness=0.004)
    env.reset(seed=11, options=options)
    start = env.data.qpos.copy()
    posed = _passive_roll(env, 1.0, options)
    spec = load_spec("nominal", 0.002)
    half, count = 1.5, 301
    axis = np.linspace(-half, half, count)
    z = env.ground.height(np.stack(np.meshgrid(axis, axis), axis=-1))
    low, span = z.min(), np.ptp(z)
    spec.add_hfield(
        name="ground",
        size=[half, half, span, 0.1],
        nrow=count,
        ncol=count,
        userdata=((z - low) / span).ravel().tolist(),
    )
    floor = spec.geom("floor")
    floor.type, floor.hfieldname, floor.pos = mujoco.mjtGeom.mjGEOM_HFIELD, "ground", [0.0, 0.0, low]
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = start
    action = np.array([[0.0, 0.5, -0.25, -0.25]])
    field = []
    for _ in range(len(posed)):
        data.ctrl[env.servo.actuators] = env.servo.commands(action, data.qpos[None], data.qvel[None], data.qacc[None])[
            1
        ][0]
        mujoco.mj_step(model, data)
        field.append(data.qpos[:2].copy())
    assert np.linalg.norm(posed[-1] - posed[0]) > 0.07
    assert np.linalg.norm(posed - np.array(field), axis=1).max() < 2e-3
