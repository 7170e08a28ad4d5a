"""The shared robot core: both envs are loops over it, and its pieces are batch-shaped."""

import ast
import inspect
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rollbot_gym.envs import RollbotEnv
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.sim import core as core_module
from rollbot_gym.sim.config import DEFAULTS, EnvConfig
from rollbot_gym.sim.core import RobotCore, instability
from rollbot_gym.sim.kernels import STEP_FIELDS

ENVS = Path(core_module.__file__).parents[1] / "envs"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def test_neither_env_imports_the_other():
    single, batched = _imports(ENVS / "rollbot.py"), _imports(ENVS / "vector.py")
    assert "rollbot_gym.sim.core" in single and "rollbot_gym.sim.core" in batched
    drawing = {"rollbot_gym.envs.markers", "rollbot_gym.envs.ground_scene"}  # what the single env renders with
    assert not any(name.startswith("rollbot_gym.envs") and name not in drawing for name in single)
    assert not any(name.startswith("rollbot_gym.envs") for name in batched)


def test_the_single_envs_defaults_are_the_configurations():
    signature = inspect.signature(RollbotEnv.__init__)
    defaults = {name: p.default for name, p in signature.parameters.items() if p.default is not inspect.Parameter.empty}
    assert defaults == DEFAULTS


def test_both_envs_build_the_same_configuration():
    kwargs = {
        "robot": "vss",
        "task": "goal",
        "frame_skip": 4,
        "timestep": 0.005,
        "spring_stiffness": 300.0,
        "energy_weight": 2.0,
        "base_drive": "self_locking",
    }
    single, batched = RollbotEnv(**kwargs), RollbotVectorEnv(2, **kwargs)
    assert single.core.config == batched.core.config == EnvConfig.from_kwargs(**kwargs)
    assert batched.core is not single.core  # each env owns its model


@pytest.mark.parametrize("robot", ["nominal", "vss"])
def test_each_piece_gives_per_robot_what_it_gives_a_batch_of_one(robot):
    """A batch of N robots in N different states equals N batches of one, row by row."""
    env = RollbotVectorEnv(3, robot=robot, randomize=True)
    env.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
    core, n = env.core, env.num_envs
    qpos, qvel, qacc = env.qpos.copy(), env.qvel.copy(), env.qacc.copy()
    rows = env._reference_rows(np.arange(n))
    force = rng.normal(scale=5.0, size=(n, core.frame_skip, core.n_actuators))
    velocity = rng.normal(scale=0.05, size=(n, core.frame_skip + 1, core.n_actuators))
    stiffness = np.array([300.0, 400.0, 500.0]) if robot == "vss" else 0.0
    actions = rng.uniform(-1, 1, (n, core.n_actuators))
    remaining = np.array([0.9, 0.5, 0.1])

    fields, speed = core.evaluate(qpos, qvel, rows, force, velocity, stiffness)
    assert fields.shape == (len(STEP_FIELDS), n)
    setpoints, ctrl = core.commands(actions, qpos, qvel, qacc)
    obs = core.observe(qpos, qvel, rows, remaining)
    for i in range(n):
        one = slice(i, i + 1)
        k = stiffness[i] if np.ndim(stiffness) else stiffness
        f1, s1 = core.evaluate(qpos[one], qvel[one], rows[one], force[one], velocity[one], k)
        np.testing.assert_allclose(f1[:, 0], fields[:, i], rtol=1e-12, atol=1e-15)
        assert s1[0] == pytest.approx(speed[i], rel=1e-12)
        p1, c1 = core.commands(actions[one], qpos[one], qvel[one], qacc[one])
        np.testing.assert_allclose(c1[0], ctrl[i], rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(p1[0], setpoints[i])
        np.testing.assert_allclose(
            core.observe(qpos[one], qvel[one], rows[one], remaining[one])[0], obs[i], rtol=1e-12, atol=1e-15
        )
    # The pieces read the state they are given, not the env's: another robot's state gives other numbers.
    swapped = core.evaluate(qpos[::-1], qvel[::-1], rows, force, velocity, stiffness)[0]
    assert not np.allclose(swapped[0], fields[0])


def test_divergence_flags_each_bound_per_robot():
    core = RobotCore(EnvConfig.from_kwargs(robot="spring"))
    env = RollbotEnv(robot="spring")
    env.reset(seed=0)
    qpos, qvel = np.tile(env.data.qpos, (4, 1)), np.tile(env.data.qvel, (4, 1))
    qvel[1, core.layout.shell_angular_velocity] = [40.0, 40.0, 0.0]  # |omega| = 56.6 rad/s
    qvel[2, core.layout.mass_qvel[2]] = -25.0
    qpos[3, 2] = 2.0 * core.params.shell_radius
    assert core.diverged(qpos, qvel).tolist() == [False, True, True, True]
    messages = [core.divergence(qpos[i], qvel[i], 1.0) for i in range(4)]
    assert messages[0] == ""
    assert "angular speed 56.57 rad/s" in messages[1] and "spoke speed 25 m/s" in messages[2]
    assert "2 R above the floor" in messages[3]
    qvel[1, core.layout.shell_angular_velocity] = [30.0, 0.0, 0.0]  # fast, but under the 50 rad/s bound
    assert not core.diverged(qpos, qvel)[1] and core.divergence(qpos[1], qvel[1], 1.0) == ""
    for spin in ([55.0, 0.0, 0.0], [0.0, 0.0, 55.0]):  # each component counts
        qvel[1, core.layout.shell_angular_velocity] = spin
        assert core.diverged(qpos, qvel)[1] and "angular speed 55 rad/s" in core.divergence(qpos[1], qvel[1], 1.0)
    qvel[2, core.layout.mass_qvel[2]] = -15.0  # fast, but under the 20 m/s bound
    assert not core.diverged(qpos, qvel)[2]


def test_instability_names_only_the_warnings_that_rose():
    counts = np.zeros(len(mujoco.mjtWarning.__members__))
    assert instability(counts, 1.0) == ""
    counts[mujoco.mjtWarning.mjWARN_BADQACC] = 1
    message = instability(counts, 2.5)
    assert "mjWARN_BADQACC" in message and "mjWARN_BADQVEL" not in message and "t=2.500 s" in message


def test_checked_actions_refuse_any_non_finite_element_and_clip():
    core = RobotCore(EnvConfig.from_kwargs())
    with pytest.raises(ValueError, match="finite"):
        core.checked_actions([0.0, 0.0, np.nan, 0.0], (4,))
    with pytest.raises(ValueError, match="shape"):
        core.checked_actions([0.0, 0.0, 0.0], (4,))
    np.testing.assert_array_equal(core.checked_actions([2.0, -3.0, 0.5, 0.0], (4,)), [1.0, -1.0, 0.5, 0.0])


def test_success_counts_control_steps_in_seconds():
    core = RobotCore(EnvConfig.from_kwargs(frame_skip=5))  # 10 ms control step
    steps = np.array([99, 100, 100])
    error, speed = np.array([0.0, 0.0, 0.02]), np.zeros(3)
    # From the success time (1 s = 100 steps) on, within the line task's 1 cm.
    assert core.succeeded(steps, error, speed, np.full(3, 1.0)).tolist() == [False, True, False]


def test_randomisation_spans_each_range_around_the_configured_values():
    core = RobotCore(EnvConfig.from_kwargs(robot="spring", randomize=True, spring_stiffness=60.0))
    rng = np.random.default_rng(0)
    draws = [core.randomized_fields(rng) for _ in range(400)]
    layout, shell = core.layout, core.model.geom("shell").id
    nominal_mass = core.model.body_mass
    scales = {
        "mass": np.array([d["body_mass"][layout.mass_bodies] / nominal_mass[layout.mass_bodies] for d in draws]),
        "shell_mass": np.array([d["body_mass"][layout.shell_body] / nominal_mass[layout.shell_body] for d in draws]),
        "spring_stiffness": np.array([d["tendon_stiffness"] / 60.0 for d in draws]),
        "friction": np.array([d["geom_friction"][shell, 0] / core.model.geom_friction[shell, 0] for d in draws]),
    }
    # The documented ranges (the env docstring's and the README's), not the constants themselves.
    expected = {
        "mass": (0.9, 1.1),
        "shell_mass": (0.9, 1.1),
        "spring_stiffness": (0.8, 1.2),
        "friction": (0.25 / 0.3, 0.6 / 0.3),
    }
    for name, scale in scales.items():
        low, high = expected[name]
        margin = 0.2 * (high - low)  # 400 uniform draws come this close to each end
        assert low <= scale.min() < low + margin and high - margin < scale.max() <= high, name


def test_a_non_finite_state_is_named_as_such():
    core = RobotCore(EnvConfig.from_kwargs())
    env = RollbotEnv()
    env.reset(seed=0)
    qpos, qvel = env.data.qpos.copy(), env.data.qvel.copy()
    qpos[core.layout.mass_qpos[1]] = np.inf  # a spoke position: not one of the bounded quantities
    assert "non-finite" in core.divergence(qpos, qvel, 0.0)
    qpos[core.layout.mass_qpos[1]] = env.data.qpos[core.layout.mass_qpos[1]]
    qvel[core.layout.shell_linear_velocity.start] = np.nan  # the centre's velocity: not bounded either
    assert "non-finite" in core.divergence(qpos, qvel, 0.0)
    assert core.divergence(env.data.qpos, env.data.qvel, 0.0) == ""


def test_time_remaining_falls_linearly_to_zero_at_the_horizon():
    env = RollbotEnv(frame_skip=5)
    obs, _ = env.reset(seed=1, options={"duration": 0.5})
    block = env.observation_structure["time_remaining"]
    horizon = env.task.horizon_steps
    assert obs[block][0] == 1.0
    for k in range(1, horizon + 1):
        obs, _, _, truncated, _ = env.step(np.zeros(4))
        assert obs[block][0] == pytest.approx(1.0 - k / horizon, abs=1e-12)
    assert truncated and obs[block][0] == 0.0


def test_consecutive_addresses_give_a_slice_and_others_refuse():
    assert core_module.consecutive(np.array([3, 4, 5])) == slice(3, 6)
    with pytest.raises(ValueError, match="consecutive"):
        core_module.consecutive(np.array([3, 5, 6]))


def test_the_initial_state_is_a_unit_quaternion_and_bounded_noise_around_home():
    core = RobotCore(EnvConfig.from_kwargs(robot="vss", reset_noise_scale=0.004))
    rng = np.random.default_rng(5)
    home = core.model.key("home").qpos.copy()
    noise = []
    for _ in range(50):
        qpos = home.copy()
        core.draw_initial_state(rng, qpos)
        assert np.linalg.norm(qpos[core.layout.shell_quat]) == pytest.approx(1.0, abs=1e-12)
        noise.append(qpos[core.layout.spoke_qpos] - home[core.layout.spoke_qpos])
    noise = np.array(noise)
    assert np.abs(noise).max() <= 0.004 and noise.min() < -0.003 and noise.max() > 0.003


def test_step_numbers_follow_their_definitions():
    """Tracking error from reference row 0, velocity error from row 1, speed of the centre; the
    springs' energy zero without springs, and k x^2 / 2 summed over the spokes with them."""
    env = RollbotVectorEnv(2, robot="spring", spring_stiffness=80.0, spring_free_length=0.05)  # != base home
    env.reset(seed=2)
    for _ in range(30):
        env.step(np.full((2, 4), 0.3))
    core, qpos, qvel = env.core, env.qpos.copy(), env.qvel.copy()
    rows = env._reference_rows(np.arange(2))
    rng = np.random.default_rng(8)
    force, velocity = rng.normal(size=(2, core.frame_skip, 4)), rng.normal(size=(2, core.frame_skip + 1, 4))
    fields, speed = core.evaluate(qpos, qvel, rows, force, velocity, 80.0)
    row = dict(zip(STEP_FIELDS, fields, strict=True))
    energy = core.energy_meter.rows(force, velocity, core.timestep)  # each meter row in its own field
    for name, meter_row in zip(
        ("work_net", "work_positive", "joule_loss", "energy_masses", "energy_bases"), energy, strict=True
    ):
        np.testing.assert_array_equal(row[name], meter_row)
    assert len(set(energy[:4].ravel())) == 8
    np.testing.assert_allclose(row["tracking_error"], np.linalg.norm(qpos[:, 0:2] - rows[:, 0], axis=1), rtol=1e-12)
    np.testing.assert_allclose(
        row["reward_velocity"], -1.0 * np.linalg.norm(rows[:, 1] - qvel[:, 0:2], axis=1), rtol=1e-12
    )
    np.testing.assert_allclose(speed, np.linalg.norm(qvel[:, 0:2], axis=1), rtol=1e-12)
    params = core.params
    extension = qpos[:, core.layout.mass_qpos] - params.spring_base_home - params.spring_free_length
    np.testing.assert_allclose(row["spring_energy"], 0.5 * 80.0 * (extension**2).sum(axis=1), rtol=1e-9)
    assert row["spring_energy"].min() > 0
    nominal = RobotCore(EnvConfig.from_kwargs())
    np.testing.assert_array_equal(nominal.spring_energy(qpos[:, : nominal.model.nq], 0.0), [0.0, 0.0])


def test_randomised_inertia_scales_with_its_bodys_mass():
    core = RobotCore(EnvConfig.from_kwargs(randomize=True))
    fields = core.randomized_fields(np.random.default_rng(3))
    scale = fields["body_mass"][1:] / core.model.body_mass[1:]
    np.testing.assert_allclose(fields["body_inertia"][1:], core.model.body_inertia[1:] * scale[:, None], rtol=1e-12)
    assert not np.allclose(scale, 1.0)


@pytest.mark.parametrize("robot, task", [("nominal", "line"), ("vss", "goal")])
def test_the_observation_is_the_documented_one(robot, task):
    """The compiled observation against its definition (RollbotEnv's table, with the scales it documents),
    on a batch of random states and reference rows."""
    from rollbot_gym.model import analytic

    core = RobotCore(EnvConfig.from_kwargs(robot=robot, task=task))
    layout, servo, rng, n = core.layout, core.servo, np.random.default_rng(5), 4
    qpos = np.tile(core.model.qpos0, (n, 1)) + rng.normal(scale=0.01, size=(n, core.model.nq))
    quat = rng.normal(size=(n, 4))
    qpos[:, layout.shell_quat] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qvel = rng.normal(size=(n, core.model.nv))
    n_rows = len(core.observer._rows)
    rows, remaining = rng.normal(size=(n, n_rows, 2)), rng.uniform(0, 1, n)
    obs = core.observe(qpos, qvel, rows, remaining)
    blocks = core.observation_structure
    to_shell = np.transpose(analytic.quat_to_rotation(qpos[:, layout.shell_quat]), (0, 2, 1))

    def block(name):
        return obs[:, blocks[name]]

    np.testing.assert_allclose(block("gravity"), to_shell @ [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(block("angular_velocity"), qvel[:, layout.shell_angular_velocity], atol=1e-12)
    np.testing.assert_allclose(
        block("centre_velocity"), np.einsum("nij,nj->ni", to_shell, qvel[:, 0:3]) / 0.2, atol=1e-12
    )
    masses = slice(0, 4)
    np.testing.assert_allclose(
        block("mass_position"), (qpos[:, layout.mass_qpos] - servo.home[masses]) / servo.span[masses], atol=1e-12
    )
    np.testing.assert_allclose(block("mass_velocity"), qvel[:, layout.mass_qvel] / 0.5, atol=1e-12)
    if robot == "vss":
        bases = slice(4, 8)
        np.testing.assert_allclose(
            block("spring_base_position"),
            (qpos[:, layout.base_qpos] - servo.home[bases]) / servo.span[bases],
            atol=1e-12,
        )
        np.testing.assert_allclose(block("spring_base_velocity"), qvel[:, layout.base_qvel] / 0.5, atol=1e-12)

    def in_shell(world_xy):
        return np.einsum("nij,nj->ni", to_shell, np.concatenate([world_xy, np.zeros((n, 1))], axis=1))

    np.testing.assert_allclose(block("position_error"), in_shell(rows[:, 0] - qpos[:, 0:2]) / 0.5, atol=1e-12)
    np.testing.assert_allclose(block("velocity_error"), in_shell(rows[:, 1] - qvel[:, 0:2]) / 0.2, atol=1e-12)
    if "reference_acceleration" in blocks:
        np.testing.assert_allclose(block("reference_acceleration"), in_shell(rows[:, 2]) / 0.1, atol=1e-12)
    if "preview" in blocks:
        preview = block("preview").reshape(n, -1, 3)
        for j in range(preview.shape[1]):
            np.testing.assert_allclose(preview[:, j], in_shell(rows[:, 3 + j] - qpos[:, 0:2]) / 0.5, atol=1e-12)
    np.testing.assert_array_equal(block("time_remaining")[:, 0], remaining)
    for bad in (
        (qpos[0], qvel[0], rows[0], remaining[:1]),
        (qpos, qvel, rows[:, :-1], remaining),
        (qpos, qvel, rows, remaining[:-1]),
    ):  # all wrong, or only the rows, or only the time left
        with pytest.raises(ValueError, match="expected a batch"):
            core.observe(*bad)


def test_the_preview_rows_look_ahead_and_hold_at_the_end():
    """reference_rows: p_ref(k), v_ref(k), a_ref(k) (moving references only), then p_ref(k + o) for
    each preview offset o, held at the table's last step."""
    from rollbot_gym.sim.observation import reference_rows
    from rollbot_gym.sim.tasks import Reference

    k = np.arange(5.0)
    position, velocity, acceleration = (np.stack([k + c, 10 * k + c], axis=1) for c in (0.0, 100.0, 200.0))
    reference = Reference(0.1, position, velocity, acceleration)
    rows = reference_rows(reference, True, (2, 3))
    assert rows.shape == (5, 5, 2)
    np.testing.assert_array_equal(rows[:, 0], position)
    np.testing.assert_array_equal(rows[:, 1], velocity)
    np.testing.assert_array_equal(rows[:, 2], acceleration)
    np.testing.assert_array_equal(rows[:, 3], position[[2, 3, 4, 4, 4]])
    np.testing.assert_array_equal(rows[:, 4], position[[3, 4, 4, 4, 4]])
    fixed = reference_rows(reference, False, ())  # no acceleration row, no preview
    np.testing.assert_array_equal(fixed, np.stack([position, velocity], axis=1))


def test_the_reset_numbers_follow_their_definitions():
    """What a reset reports without a step behind it: the distance from reference row 0, and the
    springs' k x^2 / 2 summed over the spokes (a fixed base at its home, or each VSS base where it
    is; one stiffness for all, or one per robot)."""
    rng = np.random.default_rng(7)
    for robot in ("spring", "vss"):
        core = RobotCore(EnvConfig.from_kwargs(robot=robot))
        layout, params, n = core.layout, core.params, 3
        qpos = np.tile(core.model.qpos0, (n, 1))
        qpos[:, layout.spoke_qpos] += rng.uniform(-0.02, 0.02, (n, layout.spoke_qpos.size))
        qpos[:, 0:2] = rng.normal(size=(n, 2))
        rows = rng.normal(size=(n, len(core.observer._rows), 2))
        np.testing.assert_allclose(
            core.tracking_error(qpos, rows), np.linalg.norm(qpos[:, 0:2] - rows[:, 0], axis=1), rtol=1e-12
        )
        base = qpos[:, layout.base_qpos] if robot == "vss" else params.spring_base_home
        extension2 = ((qpos[:, layout.mass_qpos] - base - params.spring_free_length) ** 2).sum(axis=1)
        np.testing.assert_allclose(core.spring_energy(qpos, 80.0), 0.5 * 80.0 * extension2, rtol=1e-12)
        stiffness = np.array([50.0, 80.0, 120.0])
        np.testing.assert_allclose(core.spring_energy(qpos, stiffness), 0.5 * stiffness * extension2, rtol=1e-12)
        assert extension2.min() > 0


def test_each_robot_of_a_batch_gets_its_own_stiffness():
    """A stiffness per robot, for a batch of two (the smallest batch where one per robot and one for
    all differ): each robot's spring energy is its own stiffness's, k (q - q_s - l_s)^2 / 2 summed."""
    core = RobotCore(EnvConfig.from_kwargs(robot="spring"))
    layout, params = core.layout, core.params
    qpos = np.tile(core.model.qpos0, (2, 1))
    qpos[:, layout.mass_qpos] += np.array([[0.01, 0.02, -0.01, 0.03], [0.02, -0.02, 0.01, 0.0]])
    qvel, rows = np.zeros((2, core.model.nv)), np.zeros((2, len(core.observer._rows), 2))
    force = np.zeros((2, core.frame_skip, core.n_actuators))
    velocity = np.zeros((2, core.frame_skip + 1, core.n_actuators))
    stiffness = np.array([100.0, 300.0])
    extension = qpos[:, layout.mass_qpos] - params.spring_base_home - params.spring_free_length
    expected = 0.5 * stiffness * (extension**2).sum(axis=1)
    fields, _ = core.evaluate(qpos, qvel, rows, force, velocity, stiffness)
    np.testing.assert_allclose(fields[STEP_FIELDS.index("spring_energy")], expected, rtol=1e-12)
    with pytest.raises(ValueError, match="one per robot"):
        core.evaluate(qpos, qvel, rows, force, velocity, np.array([1.0, 2.0, 3.0]))


@pytest.mark.parametrize("argument, axis", [("qvel", 0), ("rows", 0), ("force", 0), ("velocity", 0), ("velocity", 1)])
def test_evaluate_refuses_arguments_of_other_shapes(argument, axis):
    """The kernels read as many robots as ``qpos`` holds from every argument, and one more speed
    than forces: an argument of another count is refused, not read past or half read."""
    core = RobotCore(EnvConfig.from_kwargs(robot="spring"))
    n = 2
    given = {
        "qpos": np.tile(core.model.qpos0, (n, 1)),
        "qvel": np.zeros((n, core.model.nv)),
        "rows": np.zeros((n, len(core.observer._rows), 2)),
        "force": np.zeros((n, core.frame_skip, core.n_actuators)),
        "velocity": np.zeros((n, core.frame_skip + 1, core.n_actuators)),
    }
    core.evaluate(**given, stiffness=7.5)
    extra = given[argument][:1] if axis == 0 else given[argument][:, :1]
    given[argument] = np.concatenate([given[argument], extra], axis=axis)
    with pytest.raises(ValueError, match="must hold the same robots"):
        core.evaluate(**given, stiffness=7.5)


def test_evaluate_refuses_a_force_record_without_its_steps_axis():
    core = RobotCore(EnvConfig.from_kwargs(robot="spring"))
    force = np.zeros((2, core.frame_skip * core.n_actuators))  # (n, steps * nu): the steps flattened away
    with pytest.raises(ValueError, match="must hold the same robots"):
        core.evaluate(
            np.tile(core.model.qpos0, (2, 1)),
            np.zeros((2, core.model.nv)),
            np.zeros((2, len(core.observer._rows), 2)),
            force,
            np.zeros((2, core.frame_skip + 1, core.n_actuators)),
            7.5,
        )
