"""Hostile input and the defects of issue 14: time limits, atomic resets, argument and option checks,
and tests that catch what the rest of the suite once let through (kernel widths, success tests,
randomisation, the servo's feed-forward and spring-length rule, the residual wrapper's scales).

Every number a test compares with is written out (0.05 m, 1 cm, ...), not read back from the code it
checks: a changed constant must fail here.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.envs import RollbotEnv
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.sim.tasks import make_task
from rollbot_gym.training.hyperparams import parse_env_kwargs

NOMINAL, VSS = "rollbot_gym/RollbotNominal-v1", "rollbot_gym/RollbotVSS-v1"
ZERO4 = np.zeros(4, dtype=np.float32)


def _time_remaining(env, obs) -> float:
    return float(obs[env.unwrapped.observation_structure["time_remaining"]][0])


# -- 1. time limits follow the task and the control step ----------------------------------------------
@pytest.mark.parametrize("env_id", sorted(rollbot_gym.ALL_ENV_IDS))
@pytest.mark.filterwarnings("ignore:.*is out of date:DeprecationWarning")
def test_registered_ids_add_no_fixed_step_limit(env_id):
    assert gym.spec(env_id).max_episode_steps is None
    with gym.make(env_id, frame_skip=5) as env:
        chain = []
        while isinstance(env, gym.Wrapper):
            chain.append(type(env))
            env = env.env
        assert gym.wrappers.TimeLimit not in chain


@pytest.mark.parametrize("task, duration", [("line", 8.0 + 3.0), ("goal", 15.0), ("velocity", 20.0)])
def test_horizon_is_the_duration_over_the_control_step(task, duration):
    with gym.make(NOMINAL, task=task, frame_skip=5) as env:
        env.reset(seed=0, options={"duration": 8.0} if task == "line" else None)
        assert env.unwrapped.dt == pytest.approx(0.01)
        assert env.unwrapped.task.horizon_steps == round(duration / 0.01)


def test_a_single_env_episode_runs_to_its_task_end_past_1000_steps():
    """frame_skip=5, line of 8 s + 3 s: 1100 control steps, which the old fixed 1000-step limit cut."""
    with gym.make(NOMINAL, frame_skip=5) as env:
        obs, _ = env.reset(seed=0, options={"goal": (0.3, 0.0), "duration": 8.0})
        for step in range(1, 1101):
            obs, _, terminated, truncated, _ = env.step(ZERO4)
            assert not terminated and truncated == (step == 1100), step
        assert _time_remaining(env, obs) == 0.0


def test_a_duration_past_17_s_is_not_cut():
    """At the default 20 ms a 17 s line plus 3 s settling was cut at 1000 steps; 18 s gives 1050."""
    with gym.make(NOMINAL) as env:
        env.reset(seed=0, options={"goal": (0.3, 0.0), "duration": 18.0})
        assert env.unwrapped.task.horizon_steps == 1050


def test_vector_and_sb3_envs_truncate_at_the_task_end_at_their_control_step():
    sb3 = pytest.importorskip("rollbot_gym.envs.sb3", reason="the SB3 adapter needs stable-baselines3")
    horizon = round((0.2 + 3.0) / 0.01)  # frame_skip=5: 320 steps (160 at the default 20 ms)
    options = {"goal": (0.05, 0.0), "duration": 0.2}
    venv = gym.make_vec(NOMINAL, num_envs=2, vectorization_mode="vector_entry_point", frame_skip=5)
    adapter = sb3.RollbotSb3VecEnv(2, robot="nominal", frame_skip=5)
    try:
        obs, _ = venv.reset(seed=0, options=options)
        adapter.set_options(options)
        adapter.reset()
        remaining = venv.unwrapped.observation_structure["time_remaining"]
        for step in range(1, horizon + 1):
            obs, _, terminated, truncated, _ = venv.step(np.zeros((2, 4)))
            _, _, dones, infos = adapter.step(np.zeros((2, 4)))
            assert not terminated.any()
            assert truncated.tolist() == [step == horizon] * 2, step
            assert dones.tolist() == [step == horizon] * 2, step
        np.testing.assert_array_equal(obs[:, remaining], 0.0)
        assert all(info["TimeLimit.truncated"] for info in infos)
    finally:
        venv.close()
        adapter.close()


# -- 2. atomic resets -----------------------------------------------------------------------------------
BAD_OPTIONS = [
    ({"gaol": (1.0, 0.0)}, ValueError, "gaol"),
    ({"commands": [(0.1, 0.0)]}, ValueError, "'commands' is an option of the 'velocity' task"),
    ({"duration": 1e9}, ValueError, "duration"),
    ({"duration": "10"}, TypeError, "duration"),
    ({"goal": (1.0, 0.0), "duration": 0.001}, ValueError, "duration"),
    ({"goal": (1e6, 0.0)}, ValueError, "goal"),
    ({"reset_mask": [True]}, ValueError, "reset_mask"),
    ("goal", TypeError, "dict"),
]


def _env_state(inner) -> dict:
    return {
        "qpos": inner.data.qpos.copy(),
        "qvel": inner.data.qvel.copy(),
        "time": inner.data.time,
        "step": inner._step,
        "energy": inner._episode_energy,
        "reference": inner.task.reference.position.copy(),
        "body_mass": inner.model.body_mass.copy(),
        "friction": inner.model.geom_friction.copy(),
        "rng": inner.np_random.bit_generator.state,
    }


@pytest.mark.parametrize("options, error, match", BAD_OPTIONS, ids=lambda x: None)
def test_a_refused_reset_changes_nothing_and_blocks_step(options, error, match):
    env = RollbotEnv(randomize=True)
    env.reset(seed=3)
    for _ in range(5):
        env.step(ZERO4)
    before = _env_state(env)
    with pytest.raises(error, match=match):
        env.reset(seed=4, options=options)
    after = _env_state(env)
    for key in before:
        np.testing.assert_equal(after[key], before[key], err_msg=key)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ZERO4)
    env.reset(seed=4)
    env.step(ZERO4)


def test_a_refused_reset_of_the_batch_changes_no_robot():
    venv = RollbotVectorEnv(2, robot="vss", randomize=True)
    venv.reset(seed=0)
    venv.step(np.zeros((2, 8)))
    qpos, masses = venv.qpos.copy(), venv._model_fields["body_mass"].copy()
    rngs = [rng.bit_generator.state for rng in venv._rngs]
    for options in (
        {"gaol": (1.0, 0.0)},
        {"robot_options": [None, {"duration": -1.0}]},
        {"reset_mask": np.array([1, 0])},
        {"robot_options": [None]},
    ):
        with pytest.raises((TypeError, ValueError)):
            venv.reset(seed=5, options=options)
        np.testing.assert_array_equal(venv.qpos, qpos)
        np.testing.assert_array_equal(venv._model_fields["body_mass"], masses)
        assert [rng.bit_generator.state for rng in venv._rngs] == rngs
        with pytest.raises(RuntimeError, match="reset"):
            venv.step(np.zeros((2, 8)))
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    venv.reset(seed=5)
    venv.step(np.zeros((2, 8)))


def test_a_failed_first_reset_under_make_leaves_the_env_usable():
    with gym.make(NOMINAL) as env:
        with pytest.raises(ValueError, match="gaol"):
            env.reset(options={"gaol": (1.0, 0.0)})
        with pytest.raises(RuntimeError, match="reset"):
            env.step(ZERO4)
        env.reset(seed=0)
        for _ in range(3):
            *_, info = env.step(ZERO4)
        assert "physics_error" not in info


def test_the_first_batch_reset_must_reset_every_robot():
    venv = RollbotVectorEnv(3, robot="nominal")
    with pytest.raises(ValueError, match="first reset"):
        venv.reset(seed=0, options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((3, 4)))
    venv.reset(seed=0)
    venv.reset(options={"reset_mask": np.array([False, True, False])})  # later, a partial reset is fine
    venv.step(np.zeros((3, 4)))


# -- 3. per-robot options and attributes ------------------------------------------------------------------
def test_robot_options_give_each_robot_the_episode_a_single_env_gets():
    own = [{"goal": (0.4, 0.1)}, {"goal": (-0.2, 0.5), "duration": 6.0}]
    venv = RollbotVectorEnv(2, robot="nominal")
    obs, _ = venv.reset(seed=10, options={"duration": 9.0, "robot_options": own})
    for i, options in enumerate(own):
        single = RollbotEnv()
        single_obs, _ = single.reset(seed=10 + i, options={"duration": 9.0, **options})
        np.testing.assert_array_equal(venv.tasks[i].goal, options["goal"])
        assert venv.tasks[i].travel_time == single.task.travel_time == options.get("duration", 9.0)
        np.testing.assert_allclose(obs[i], single_obs, atol=1e-12)


def test_sb3_adapter_applies_each_robots_options_and_answers_per_robot():
    sb3 = pytest.importorskip("rollbot_gym.envs.sb3", reason="the SB3 adapter needs stable-baselines3")
    env = sb3.RollbotSb3VecEnv(2, robot="nominal")
    env.set_options([{"goal": (0.5, 0.0)}, {"goal": (0.0, -0.3), "duration": 4.0}])
    env.reset()
    tasks = env.get_attr("task")
    np.testing.assert_array_equal(tasks[0].goal, [0.5, 0.0])
    np.testing.assert_array_equal(tasks[1].goal, [0.0, -0.3])
    assert tasks[1].travel_time == 4.0 and tasks[0] is not tasks[1]
    assert env.get_attr("task", indices=1)[0] is tasks[1]
    assert env.get_attr("robot") == ["nominal", "nominal"]
    with pytest.raises(AttributeError, match="data"):
        env.get_attr("data")
    with pytest.raises(AttributeError, match="render"):
        env.env_method("render")
    # Per-robot state answers per robot, as a DummyVecEnv of RollbotEnv would.
    env.step(np.array([[0.5, 0.0, 0.0, 0.0], [0.0, -0.5, 0.0, 0.0]]))
    first, second = env.get_attr("setpoint")
    assert first[0] > second[0] and second[1] < first[1]
    references = env.env_method("reference")
    assert references[0]["position"] @ [1.0, 0.0] > 0 and references[1]["position"] @ [0.0, -1.0] > 0
    assert env.get_attr("observation_space")[0].shape == (33,) and env.get_attr("energy_weight") == [1.0, 1.0]
    env.reset()  # the options were for one reset only
    assert not np.array_equal(env.get_attr("task")[0].goal, [0.5, 0.0])
    env.close()


# -- 4. every argument checked at construction -----------------------------------------------------------
BAD_ARGUMENTS = [
    ({"randomize": "no"}, TypeError, "randomize"),
    ({"render_reference": "no"}, TypeError, "render_reference"),
    ({"energy_weight": "1e-3"}, TypeError, "energy_weight"),
    ({"mass": "1.0"}, TypeError, "mass"),
    ({"frame_skip": "5"}, TypeError, "frame_skip"),
    ({"frame_skip": True}, TypeError, "frame_skip"),
    ({"motor_constant": float("inf")}, ValueError, "motor_constant"),
    ({"velocity_weight": -1.0}, ValueError, "velocity_weight"),
    ({"distance_weight": [1.0]}, TypeError, "distance_weight"),
    ({"timestep": 1e-6}, ValueError, "timestep"),
    ({"reset_noise_scale": 0.5}, ValueError, "reset_noise_scale"),
    ({"robot": "vss", "reset_noise_scale": 0.06}, ValueError, "reset_noise_scale"),
    ({"render_mode": "rgb"}, ValueError, "render_mode"),
    ({"width": -1}, ValueError, "width"),
    ({"height": 0}, ValueError, "height"),
    ({"width": 64.5}, ValueError, "width"),
    ({"camera_name": "nope"}, ValueError, "camera_name"),
    ({"camera_name": 0}, TypeError, "camera_name"),
    ({"robot": ["vss"]}, ValueError, "robot"),
    ({"base_drive": "belt"}, ValueError, "base_drive"),
]


@pytest.mark.parametrize("kwargs, error, match", BAD_ARGUMENTS, ids=lambda x: None)
def test_bad_arguments_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        RollbotEnv(**kwargs)


def test_numbers_of_any_numeric_type_are_accepted_and_stored_as_floats():
    env = RollbotEnv(
        frame_skip=np.int64(5),
        energy_weight=np.float32(0.5),
        width=np.int32(64),
        height=48.0,
        reset_noise_scale=0,
        camera_name=None,
        randomize=np.bool_(False),
    )
    assert env.frame_skip == 5 and env.dt == pytest.approx(0.01)
    assert type(env.energy_weight) is float and env.energy_weight == 0.5 and env.weights.energy == 0.5
    assert env.config.width == 64 and env.config.height == 48 and env.randomize is False
    env.reset(seed=0)
    env.step(ZERO4)


def test_vector_arguments_are_refused_by_name():
    for kwargs, match in (
        ({"nthread": -1}, "nthread"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"autoreset_mode": "whenever"}, "autoreset_mode"),
        ({"randomize": "yes"}, "randomize"),
    ):
        with pytest.raises((TypeError, ValueError), match=match):
            RollbotVectorEnv(2, **kwargs)


def test_an_unknown_argument_is_refused_in_pythons_words():
    """Python's own phrase (TorchRL drops ``frameskip`` on reading it), then the valid names."""
    for make, owner in ((RollbotEnv, "RollbotEnv"), (lambda **kw: RollbotVectorEnv(2, **kw), "RollbotVectorEnv")):
        with pytest.raises(TypeError) as refused:
            make(frameskip=4, spring_stiffness=10.0, colour="red")
        message = str(refused.value)
        assert message.startswith(f"{owner}.__init__() got an unexpected keyword argument 'frameskip'; ")
        assert "'frame_skip'" in message and "'spring_stiffness'" in message  # an argument, a physical parameter
        assert ("'nthread'" in message) == (owner == "RollbotVectorEnv")
    with pytest.raises(TypeError, match=r"RollbotEnv.__init__\(\) got an unexpected keyword argument 'frameskip'"):
        gym.make("rollbot_gym/RollbotNominal-v1", frameskip=4)


def test_human_render_without_a_display_raises_instead_of_aborting():
    glfw = pytest.importorskip("glfw")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GLFW's own complaint about the missing display
        opened = glfw.init()
    if opened:
        pytest.skip("GLFW opens a display here: the headless refusal cannot be exercised")
    with pytest.raises(RuntimeError, match="display"):
        RollbotEnv(render_mode="human")


@pytest.mark.parametrize(
    "task, options, match",
    [
        ("velocity", {"commands": []}, "commands must be"),
        ("velocity", {"commands": [(0.1, 0.0)] * 7}, "commands must be"),
        ("velocity", {"commands": [(2.0, 0.0)]}, "commands must be"),
        ("velocity", {"commands": "fast"}, "commands must be"),
        ("goal", {"duration": 5.0}, "'duration' is an option of the 'line' task"),
        ("goal", {"goal": ("a", "b")}, "goal must be a finite"),
        ("line", {"duration": 60.5}, "duration"),
    ],
)
def test_bad_task_options_are_refused(task, options, match):
    with pytest.raises(ValueError, match=match):
        RollbotEnv(task=task).reset(seed=0, options=options)


def test_option_bounds_accept_their_limits():
    env = RollbotEnv(task="velocity")
    env.reset(seed=0, options={"commands": [(1.0, 0.0)] + [(0.0, 0.1)] * 5})
    line = RollbotEnv()
    line.reset(seed=0, options={"goal": (100.0, 0.0), "duration": 60.0})
    assert line.task.horizon_steps == round(63.0 / 0.02)
    line.reset(seed=0, options={"goal": (0.1, 0.0), "duration": line.dt})  # one control step
    assert line.task.horizon_steps == round(3.02 / 0.02)


@pytest.mark.parametrize(
    "task, options",
    [
        ("line", {"goal": (100.01, 0.0)}),
        ("velocity", {"commands": [(0.8, 0.61)]}),
        ("line", {"duration": 60.01}),
    ],
)
def test_option_bounds_refuse_just_past_their_limits(task, options):
    with pytest.raises(ValueError):
        RollbotEnv(task=task).reset(seed=0, options=options)


def test_options_are_copied_not_kept():
    goal = np.array([0.4, 0.0])
    env = RollbotEnv()
    env.reset(seed=0, options={"goal": goal})
    goal[0] = 9.0
    np.testing.assert_array_equal(env.task.goal, [0.4, 0.0])


def test_cli_env_kwargs_read_numbers_as_numbers():
    kwargs = parse_env_kwargs(["energy_weight=1e-3", "frame_skip=5", "robot=vss", "randomize=false", "timestep=5e-3"])
    assert kwargs == {"energy_weight": 0.001, "frame_skip": 5, "robot": "vss", "randomize": False, "timestep": 0.005}
    assert type(kwargs["frame_skip"]) is int and type(kwargs["energy_weight"]) is float
    env = RollbotEnv(**kwargs)
    assert env.energy_weight == 0.001 and env.robot == "vss" and env.dt == pytest.approx(0.025)


def test_controller_refuses_unknown_tunings_and_bad_observations():
    from rollbot_gym.control.controllers import ComShiftController

    env = gym.make(NOMINAL)
    with pytest.raises(ValueError, match="tuning 'bogus'"):
        ComShiftController(env, tuning="bogus")
    with pytest.raises(TypeError, match="tuning"):
        ComShiftController(env, tuning=3)
    assert ComShiftController(env, tuning=None).tuning_name == "adaptive"  # None: the ground's default
    controller = ComShiftController(env)
    obs, _ = env.reset(seed=0)
    for bad in (np.nan, np.inf):
        broken = obs.copy()
        broken[5] = bad
        with pytest.raises(ValueError, match="finite"):
            controller.predict(broken)
        with pytest.raises(ValueError, match="finite"):
            controller.predict(np.stack([obs, broken]))
    with pytest.raises(ValueError, match="shape"):
        controller.predict(obs[:-1])
    assert np.isfinite(controller.predict(obs)[0]).all()


def test_shell_radius_scales_what_the_docstring_says_and_no_more():
    """``shell_radius`` scales the shell, the joint ranges, spokes and camera; not the homes, the spring
    lengths or the servo's margins, so below about 0.18 m the default homes leave no setpoint range."""
    default, small = RollbotEnv(robot="vss"), RollbotEnv(robot="vss", shell_radius=0.2)
    scale = 0.2 / 0.29
    assert small.params.shell_radius == 0.2
    np.testing.assert_allclose(small.model.jnt_range[1:], default.model.jnt_range[1:] * scale, rtol=1e-12)
    for name in ("mass_home", "spring_free_length", "spring_base_home"):
        assert getattr(small.params, name) == getattr(default.params, name), name
    low, high = small.model.jnt_range[small.model.actuator_trnid[small.servo.actuators, 0]].T
    margins = np.repeat([0.02, 0.01], 4)  # to the mass and base joints' limits: not scaled
    np.testing.assert_allclose(
        small.servo.span, np.minimum(small.servo.home - low, high - small.servo.home) - margins, rtol=1e-12
    )
    with pytest.raises(ValueError, match="home"):
        RollbotEnv(shell_radius=0.17)
    RollbotEnv(shell_radius=0.17, mass_home=0.14 * 0.17 / 0.29).reset(seed=0)  # giving the home too works


# -- 5. randomisation around the user's values -----------------------------------------------------------
def test_randomisation_scales_around_the_given_values():
    env = RollbotEnv(robot="spring", randomize=True, friction=0.05, mass=1.2, shell_mass=4.0, spring_stiffness=100.0)
    shell, masses = env.model.body("shell").id, env.layout.mass_bodies
    inertia = env.model.body_inertia.copy()
    draws = []
    for seed in range(6):
        env.reset(seed=seed)
        m = env.model
        friction = m.geom_friction[[m.geom("shell").id, m.geom("floor").id], 0]
        assert 0.05 * 0.25 / 0.3 <= friction.min() and friction.max() <= 0.05 * 0.6 / 0.3
        assert np.all((1.2 * 0.9 <= m.body_mass[masses]) & (m.body_mass[masses] <= 1.2 * 1.1))
        assert 4.0 * 0.9 <= m.body_mass[shell] <= 4.0 * 1.1
        assert np.all((80.0 <= m.tendon_stiffness) & (m.tendon_stiffness <= 120.0))
        np.testing.assert_allclose(m.body_inertia[shell], inertia[shell] * m.body_mass[shell] / 4.0, rtol=1e-12)
        draws.append([friction[0], m.body_mass[shell], *m.body_mass[masses], m.tendon_stiffness[0]])
    spread = np.ptp(draws, axis=0)
    assert np.all(spread > 0), "a randomised field did not change between resets"
    assert np.ptp(np.array(draws)[:, 2:6], axis=1).max() > 0  # the four masses are drawn apart


# -- 6. tests that catch real regressions ------------------------------------------------------------------
def test_task_references_are_consistent_quintics():
    """Position, velocity and acceleration of each reference are one another's derivatives, and the
    quintic is 1/2 at mid-travel; the velocity task blends each command in over 1 s."""
    dt = 0.02
    line = make_task("line", dt)
    line.reset(np.random.default_rng(0), np.zeros(2), {"goal": (1.0, 0.0), "duration": 4.0})
    velocity = make_task("velocity", dt)
    velocity.reset(np.random.default_rng(0), np.zeros(2), {"commands": [(0.2, 0.0), (0.0, 0.1)]})
    for reference in (line.reference, velocity.reference):
        p, v, a = reference.position, reference.velocity, reference.acceleration
        np.testing.assert_allclose(np.gradient(p, dt, axis=0)[1:-1], v[1:-1], atol=2e-3)
        np.testing.assert_allclose(np.gradient(v, dt, axis=0)[1:-1], a[1:-1], atol=6e-3)
    np.testing.assert_allclose(line.reference.position[100], [0.5, 0.0], atol=1e-12)  # t = 2 s of 4
    assert line.reference.velocity[100, 0] == pytest.approx(1.875 / 4.0)  # 15/8 L/T at mid-travel
    v = velocity.reference.velocity
    np.testing.assert_allclose(v[[25, 50, 150]], [[0.1, 0.0], [0.2, 0.0], [0.2, 0.0]], atol=1e-12)
    np.testing.assert_allclose(v[225], [0.1, 0.05], atol=1e-12)  # half-way through the second blend
    np.testing.assert_allclose(v[250:], [[0.0, 0.1]] * len(v[250:]), atol=1e-12)  # the last command holds


def test_random_tasks_draw_from_the_documented_ranges():
    rng = np.random.default_rng(0)
    line, goal, velocity = (make_task(name, 0.02) for name in ("line", "goal", "velocity"))
    assert line.preview_steps == velocity.preview_steps == (25, 50)  # 0.5 s and 1 s ahead
    lengths, durations, distances, speeds = [], [], [], []
    for _ in range(30):
        line.reset(rng, np.zeros(2), None)
        goal.reset(rng, np.zeros(2), None)
        velocity.reset(rng, np.zeros(2), None)
        lengths.append(np.hypot(*line.goal))
        durations.append(line.travel_time)
        distances.append(np.hypot(*goal.goal))
        speeds += list(np.hypot(*velocity.commands.T))
    for values, low, high in ((lengths, 0.5, 1.2), (durations, 8.0, 15.0), (distances, 0.3, 1.0), (speeds, 0.0, 0.2)):
        assert low <= min(values) and max(values) <= high
        assert max(values) - min(values) > 0.8 * (high - low)  # the draw spans its range


def test_the_reference_holds_its_last_point_past_the_table():
    task = make_task("goal", 0.02)
    task.reset(np.random.default_rng(0), np.zeros(2), {"goal": (0.3, 0.4)})
    last = len(task.reference.position) - 1
    for k in (last, last + 1, last + 1000):
        np.testing.assert_array_equal(task.reference.at(k)[0], [0.3, 0.4])


def test_a_fixed_goal_has_no_preview_in_the_observation():
    env = RollbotEnv(task="goal")
    assert env.observation_space.shape == (33 - 9,)
    assert "preview" not in env.observation_structure and "reference_acceleration" not in env.observation_structure


@pytest.mark.parametrize(
    "task, width, options, steps",
    [
        ("line", 0.05, {"goal": (0.05, 0.0), "duration": 0.1}, 15),
        ("goal", 0.25, {"goal": (0.3, 0.0)}, 15),
        ("velocity", 0.05, {"commands": [(0.2, 0.0)]}, 50),
    ],
)
def test_tracking_kernel_width_per_task(task, width, options, steps):
    env = RollbotEnv(task=task, tracking_weight=2.0)
    env.reset(seed=0, options=options)
    for _ in range(steps):
        *_, info = env.step(ZERO4)
    error = info["tracking_error"]
    assert 0.2 * width < error < 3 * width  # where a 10x wider or narrower kernel reads very differently
    assert info["reward_tracking"] == pytest.approx(2.0 * np.exp(-((error / width) ** 2)), rel=1e-12)


@pytest.mark.parametrize("robot", ["nominal", "vss"])
def test_copper_loss_goes_as_one_over_the_motor_constant_squared(robot):
    n = 8 if robot == "vss" else 4
    actions = np.random.default_rng(0).uniform(-1, 1, (5, n))
    losses = {}
    for constant in (10.0, 5.0):
        env = RollbotEnv(robot=robot, motor_constant=constant)
        env.reset(seed=1)
        venv = RollbotVectorEnv(1, robot=robot, motor_constant=constant)
        venv.reset(seed=1)
        single = [env.step(a)[4]["joule_loss"] for a in actions]
        batched = [venv.step(a[None])[4]["joule_loss"][0] for a in actions]
        np.testing.assert_allclose(batched, single, rtol=1e-9)
        losses[constant] = np.array(single)
    assert np.all(losses[10.0] > 0)
    np.testing.assert_allclose(losses[5.0], 4.0 * losses[10.0], rtol=1e-9)


def test_line_success_is_within_1_cm_from_the_end_of_travel():
    task = make_task("line", 0.02)
    task.reset(np.random.default_rng(0), np.zeros(2), {"goal": (1.0, 0.0), "duration": 2.0})
    still = np.zeros(2)
    assert not task.success(99, 0.0, still)  # 1.98 s: travelling
    assert task.success(100, 0.0099, still)
    assert not task.success(100, 0.0101, still)
    assert task.success(150, 0.0099, np.array([0.3, 0.0]))  # no speed criterion on the line


def test_goal_success_needs_2_cm_and_2_cm_per_s():
    task = make_task("goal", 0.02)
    task.reset(np.random.default_rng(0), np.zeros(2), {"goal": (0.5, 0.0)})
    assert task.success(0, 0.0199, np.array([0.0199, 0.0]))
    assert not task.success(0, 0.0201, np.zeros(2))
    assert not task.success(0, 0.0, np.array([0.0, 0.0201]))


def test_velocity_success_is_within_5_cm():
    task = make_task("velocity", 0.02)
    task.reset(np.random.default_rng(0), np.zeros(2), None)
    assert task.success(0, 0.0499, np.array([1.0, 0.0])) and not task.success(0, 0.0501, np.zeros(2))


def test_success_in_the_batched_env_uses_the_same_test():
    """A robot teleported onto its reference after the travel time succeeds; 1.5 cm off it does not."""
    venv = RollbotVectorEnv(2, robot="nominal")
    venv.reset(seed=0, options={"goal": (0.05, 0.0), "duration": 0.1})
    for _ in range(5):
        venv.step(np.zeros((2, 4)))
    reference = venv.tasks[0].reference.position[6]
    venv.qpos[:, 0:2] = reference + np.array([[0.0, 0.0], [0.015, 0.0]])
    venv.qvel[:] = 0.0
    info = venv.step(np.zeros((2, 4)))[4]
    assert info["is_success"].tolist() == [True, False], info["tracking_error"]


@pytest.mark.parametrize("make", [RollbotEnv, lambda **kw: RollbotVectorEnv(2, **kw)], ids=["single", "batched"])
def test_reset_noise_scale_sets_the_initial_spread(make):
    spreads = {}
    for scale in (0.0, 0.02):
        env = make(robot="vss", reset_noise_scale=scale)
        env.reset(seed=0)
        qpos = env.data.qpos if isinstance(env, RollbotEnv) else env.qpos
        spreads[scale] = np.abs(qpos[..., env.layout.spoke_qpos] - env.servo.home)
    np.testing.assert_array_equal(spreads[0.0], 0.0)
    assert spreads[0.02].max() <= 0.02 and spreads[0.02].max() > 0.01


def test_vss_spring_bases_stay_2_cm_below_their_masses():
    env = RollbotEnv(robot="vss")
    env.reset(seed=0)
    action = np.array([-0.5] * 4 + [1.0] * 4, dtype=np.float32)  # masses at 0.09 m, bases asked for 0.12 m
    env.step(action)
    np.testing.assert_allclose(env.setpoint, [0.09] * 4 + [0.07] * 4, atol=1e-12)


@pytest.mark.parametrize("robot", ["spring", "vss"])
def test_servo_feedforward_cancels_the_springs(robot):
    """The spring part of F_model is the force MuJoCo's tendon springs put on each joint, reversed."""
    stiff, slack = RollbotEnv(robot=robot, spring_stiffness=200.0), RollbotEnv(robot=robot, spring_stiffness=0.0)
    stiff.reset(seed=2)
    n = len(stiff.servo.actuators)
    for _ in range(3):
        stiff.step(np.linspace(-0.8, 0.8, n))
    data = stiff.data
    mujoco.mj_forward(stiff.model, data)  # qfrc_spring of this qpos (mj_step leaves the one before)
    gravity_and_motion = slack.servo.feedforward(data.qpos, data.qvel, data.qacc)
    spring = stiff.servo.feedforward(data.qpos, data.qvel, data.qacc) - gravity_and_motion
    assert np.abs(spring).max() > 1.0
    np.testing.assert_allclose(spring, -data.qfrc_spring[stiff.layout.spoke_qvel], rtol=1e-9, atol=1e-12)


def test_residual_wrapper_scales_masses_and_bases_apart():
    from rollbot_gym.agents.residual import ResidualOnController

    wrapper = ResidualOnController(gym.make(VSS), mass_scale=0.1, base_scale=0.5)
    obs, _ = wrapper.reset(seed=0)
    residual = np.full(8, 0.4)
    base = wrapper.controller.act(obs)
    expected = np.clip(base + np.array([0.04] * 4 + [0.2] * 4), -1.0, 1.0)
    np.testing.assert_allclose(wrapper.combine(obs, residual), expected, atol=1e-6)
