"""API conformance of the environments, in the spirit of Gymnasium's ``tests/envs/mujoco/test_mujoco_v5.py``.

Registration, spaces, the Gymnasium and SB3 env checkers, action validation, determinism, aliasing of
returned arrays, observation content, info keys and types, vector envs, pickling, rendering and the
constructor's argument checks, for the three registered robots (and, where cheap, the three tasks).

Rendering runs in subprocesses with ``MUJOCO_GL=egl`` (the GL backend must be chosen before mujoco is
imported) and is skipped when a probe subprocess cannot create a ``mujoco.Renderer``. No env is ever
created with ``render_mode="human"``: glfw aborts the whole process on a headless machine.
"""

from __future__ import annotations

import functools
import os
import pickle
import subprocess
import sys
import textwrap
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import rollbot_gym
from rollbot_gym.envs import RollbotEnv

ENV_IDS = {
    "rollbot_gym/RollbotNominal-v1": "nominal",
    "rollbot_gym/RollbotSpring-v1": "spring",
    "rollbot_gym/RollbotVSS-v1": "vss",
}
TASKS = ("line", "goal", "velocity")
N_ACTIONS = {"nominal": 4, "spring": 4, "vss": 8}
N_OBS = {"nominal": 33, "spring": 33, "vss": 41}
STEP_KEYS = {
    "tracking_error",
    "actuator_force",
    "work_net",
    "work_positive",
    "joule_loss",
    "energy",
    "energy_masses",
    "energy_bases",
    "spring_energy",
    "potential_energy",
    "episode_energy",
    "is_success",
    "reward_tracking",
    "reward_distance",
    "reward_velocity",
    "reward_energy",
}  # and physics_error, only on a step whose simulation failed
RESET_KEYS = {"tracking_error", "actuator_force", "spring_energy", "potential_energy", "episode_energy", "is_success"}
FLOAT_KEYS = STEP_KEYS - {"actuator_force", "is_success"}  # the per-step scalars
# The documented observation blocks, in order (RollbotEnv docstring).
OBS_BLOCKS = [
    ("gravity", 3),
    ("angular_velocity", 3),
    ("centre_velocity", 3),
    ("mass_position", 4),
    ("mass_velocity", 4),
    ("spring_base_position", 4),
    ("spring_base_velocity", 4),
    ("position_error", 3),
    ("velocity_error", 3),
    ("reference_acceleration", 3),
    ("preview", 6),
    ("time_remaining", 1),
]
VSS_ONLY = {"spring_base_position", "spring_base_velocity"}

ids = pytest.mark.parametrize("env_id", list(ENV_IDS), ids=list(ENV_IDS.values()))
tasks = pytest.mark.parametrize("task", TASKS)


def _actions(env_id: str, n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, N_ACTIONS[ENV_IDS[env_id]]).astype(np.float32) for _ in range(n)]


def _rollout(env, seed, actions):
    """Observations, rewards, terminated, truncated and infos of a seeded episode under ``actions``."""
    obs, info = env.reset(seed=seed)
    out = [(obs.copy(), None, None, None, info)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.copy(), reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


def _assert_info_equal(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], np.ndarray):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
        else:
            assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key  # NaN == NaN here


def _assert_rollouts_identical(first, second) -> None:
    assert len(first) == len(second)
    for (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) in zip(first, second, strict=True):
        assert o1.tobytes() == o2.tobytes()  # bit-identical
        assert r1 == r2 and te1 == te2 and tr1 == tr2
        _assert_info_equal(i1, i2)


def _unbounded_box_warning(message: str) -> bool:
    return "observation space" in message and "infinity" in message


@pytest.fixture(params=list(ENV_IDS), ids=list(ENV_IDS.values()))
def env(request):
    env = gym.make(request.param)
    yield env
    env.close()


# -- 1. registration ---------------------------------------------------------------------------------
@ids
def test_ids_are_registered_on_import(env_id):
    assert env_id in gym.registry
    spec = gym.spec(env_id)
    assert spec.entry_point == "rollbot_gym.envs:RollbotEnv"
    assert spec.kwargs["robot"] == ENV_IDS[env_id]
    assert spec.max_episode_steps == rollbot_gym.MAX_EPISODE_STEPS
    assert rollbot_gym.ENV_IDS[env_id] == ENV_IDS[env_id]


def test_register_envs_idiom():
    gym.register_envs(rollbot_gym)  # a no-op that keeps linters from removing the import; must not raise
    for env_id in ENV_IDS:
        assert env_id in gym.registry


def test_module_prefixed_id_works_in_a_fresh_process(tmp_path):
    script = textwrap.dedent(
        """
        import sys
        import gymnasium as gym
        assert "rollbot_gym" not in sys.modules
        env = gym.make("rollbot_gym:rollbot_gym/RollbotVSS-v1")
        obs, info = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        print(env.spec.id, obs.shape[0], env.unwrapped.robot)
        """
    )
    # cwd is a temporary directory, so the checkout is not importable from the working directory
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["rollbot_gym/RollbotVSS-v1", "41", "vss"]


def test_other_projects_can_register_variants():
    variant = "other_project/StiffSpringRollbot-v0"
    gym.register(
        variant,
        entry_point="rollbot_gym.envs:RollbotEnv",
        max_episode_steps=77,
        kwargs={"robot": "spring", "spring_stiffness": 200.0, "task": "goal", "energy_weight": 2.5},
    )
    try:
        env = gym.make(variant)
        inner = env.unwrapped
        assert isinstance(inner, RollbotEnv)
        assert inner.robot == "spring" and inner.task.name == "goal" and inner.energy_weight == 2.5
        assert inner.params.spring_stiffness == 200.0
        np.testing.assert_array_equal(inner.model.tendon_stiffness, 200.0)
        assert env.spec.max_episode_steps == 77
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()
        # kwargs given to make() override the registered ones
        with gym.make(variant, spring_stiffness=50.0) as other:
            np.testing.assert_array_equal(other.unwrapped.model.tendon_stiffness, 50.0)
    finally:
        del gym.registry[variant]
    # the package's own registration is untouched
    with gym.make("rollbot_gym/RollbotSpring-v1") as default:
        assert default.unwrapped.params.spring_stiffness != 200.0


# -- 2. spaces ---------------------------------------------------------------------------------------
def test_action_space(env):
    robot = env.unwrapped.robot
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    assert space.shape == (N_ACTIONS[robot],) and space.dtype == np.float32
    np.testing.assert_array_equal(space.low, -1.0)
    np.testing.assert_array_equal(space.high, 1.0)
    assert space == gym.spaces.Box(-1.0, 1.0, (N_ACTIONS[robot],), np.float32)


def test_observation_space(env):
    robot = env.unwrapped.robot
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box)
    assert space.shape == (N_OBS[robot],) and space.dtype == np.float64
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float64 and obs.shape == space.shape and space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert obs.dtype == np.float64 and space.contains(obs)


def test_observation_structure_tiles_the_observation(env):
    inner = env.unwrapped
    structure = inner.observation_structure
    expected = [(name, size) for name, size in OBS_BLOCKS if inner.robot == "vss" or name not in VSS_ONLY]
    assert [(name, s.stop - s.start) for name, s in structure.items()] == expected
    stop = 0
    for name, s in sorted(structure.items(), key=lambda item: item[1].start):
        assert s.step in (None, 1), name
        assert s.start == stop, f"gap or overlap before {name}"
        stop = s.stop
    assert stop == env.observation_space.shape[0]
    covered = np.zeros(stop, dtype=int)
    for s in structure.values():
        covered[s] += 1
    np.testing.assert_array_equal(covered, 1)


def test_timing_metadata(env):
    inner = env.unwrapped
    assert inner.dt == pytest.approx(0.02)
    assert inner.metadata["render_fps"] == 50
    assert set(inner.metadata["render_modes"]) == {"human", "rgb_array", "depth_array"}


# -- 3. env checkers ---------------------------------------------------------------------------------
@ids
@tasks
def test_gymnasium_env_checker(env_id, task):
    with gym.make(env_id, task=task) as env:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            gym_check_env(env.unwrapped, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if not _unbounded_box_warning(str(w.message))]
    assert unexpected == []


@ids
@tasks
def test_sb3_env_checker(env_id, task):
    sb3_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="stable-baselines3 is not installed (the train extra)"
    )
    with gym.make(env_id, task=task) as env:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sb3_checker.check_env(env.unwrapped, warn=True, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if not _unbounded_box_warning(str(w.message))]
    assert unexpected == []


# -- 4. bad actions ----------------------------------------------------------------------------------
@ids
def test_wrong_action_shape_raises_and_leaves_the_state_alone(env_id):
    n = N_ACTIONS[ENV_IDS[env_id]]
    with gym.make(env_id) as env, gym.make(env_id) as twin:
        env.reset(seed=3)
        twin.reset(seed=3)
        inner = env.unwrapped
        qpos, time = inner.data.qpos.copy(), inner.data.time
        for bad in (np.zeros(n - 1), np.zeros(n + 1), np.zeros((1, n)), np.zeros((n, 1)), 0.0):
            with pytest.raises(ValueError, match=rf"\({n},\)"):
                inner.step(bad)
        assert inner.data.time == time
        np.testing.assert_array_equal(inner.data.qpos, qpos)
        # the rejected actions did not reach the physics: the next valid step matches a twin's
        action = _actions(env_id, 1)[0]
        assert env.step(action)[0].tobytes() == twin.step(action)[0].tobytes()


@ids
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_non_finite_action_raises(env_id, value):
    n = N_ACTIONS[ENV_IDS[env_id]]
    with gym.make(env_id) as env:
        env.reset(seed=0)
        inner = env.unwrapped
        qpos, ctrl, time = inner.data.qpos.copy(), inner.data.ctrl.copy(), inner.data.time
        for index in (0, n - 1):
            action = np.zeros(n, dtype=np.float32)
            action[index] = value
            with pytest.raises(ValueError, match="finite|NaN|inf"):
                inner.step(action)
        assert inner.data.time == time
        np.testing.assert_array_equal(inner.data.qpos, qpos)
        np.testing.assert_array_equal(inner.data.ctrl, ctrl)


@ids
def test_out_of_range_actions_are_clipped(env_id):
    n = N_ACTIONS[ENV_IDS[env_id]]
    pattern = np.where(np.arange(n) % 2 == 0, 1.0, -1.0).astype(np.float32)
    with gym.make(env_id) as big, gym.make(env_id) as unit:
        big.reset(seed=5)
        unit.reset(seed=5)
        for scale in (5.0, 5.0, 1e6, 5.0):
            obs_big, reward_big, *_ = big.unwrapped.step(scale * pattern)
            obs_unit, reward_unit, *_ = unit.unwrapped.step(pattern)
            assert obs_big.tobytes() == obs_unit.tobytes()
            assert reward_big == reward_unit
        np.testing.assert_array_equal(big.unwrapped.setpoint, unit.unwrapped.setpoint)


# -- 5. determinism ----------------------------------------------------------------------------------
@ids
@tasks
def test_same_seed_same_actions_same_episode(env_id, task):
    actions = _actions(env_id, 50, seed=1)
    with gym.make(env_id, task=task) as first, gym.make(env_id, task=task) as second:
        _assert_rollouts_identical(_rollout(first, 11, actions), _rollout(second, 11, actions))
        # and the same env replays it after another episode
        _rollout(first, 12, actions[:10])
        _assert_rollouts_identical(_rollout(first, 11, actions), _rollout(second, 11, actions))


@ids
@tasks
def test_different_seeds_give_different_initial_observations(env_id, task):
    with gym.make(env_id, task=task) as env:
        observations = [env.reset(seed=seed)[0] for seed in (0, 1, 2)]
    for i in range(3):
        for j in range(i):
            assert not np.array_equal(observations[i], observations[j])


def _physics_state(inner) -> np.ndarray:
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(inner.model, spec))
    mujoco.mj_getState(inner.model, inner.data, state, spec)
    return state


@ids
@pytest.mark.parametrize("randomize", [False, True], ids=["nominal_physics", "randomized"])
def test_reset_state_is_reproducible(env_id, randomize):
    """Like Gymnasium's ``check_mujoco_reset_state``, with steps in between and a second env."""
    with gym.make(env_id, randomize=randomize) as env, gym.make(env_id, randomize=randomize) as other:
        inner = env.unwrapped

        def snapshot():
            d = inner.data
            return {
                "qpos": d.qpos.copy(),
                "qvel": d.qvel.copy(),
                "act": d.act.copy(),
                "ctrl": d.ctrl.copy(),
                "time": np.array(d.time),
                "state": _physics_state(inner),
                "body_mass": inner.model.body_mass.copy(),
                "friction": inner.model.geom_friction.copy(),
                "stiffness": inner.model.tendon_stiffness.copy(),
            }

        obs1, info1 = env.reset(seed=1234)
        first = snapshot()
        for action in _actions(env_id, 15):
            env.step(action)
        env.reset(seed=99)
        obs2, info2 = env.reset(seed=1234)
        second = snapshot()
        obs3, info3 = other.reset(seed=1234)
        for key in first:
            np.testing.assert_array_equal(first[key], second[key], err_msg=key)
        for key in ("qpos", "qvel", "act", "ctrl"):
            np.testing.assert_array_equal(first[key], getattr(other.unwrapped.data, key), err_msg=key)
        assert obs1.tobytes() == obs2.tobytes() == obs3.tobytes()
        _assert_info_equal(info1, info2)
        _assert_info_equal(info1, info3)
        if randomize:
            env.reset(seed=1235)
            assert not np.array_equal(inner.model.body_mass, first["body_mass"])


# -- 6. no aliasing ----------------------------------------------------------------------------------
@ids
def test_returned_arrays_do_not_alias(env_id):
    actions = _actions(env_id, 6)
    with gym.make(env_id) as env, gym.make(env_id) as twin:
        obs, info = env.reset(seed=0)
        twin.reset(seed=0)
        inner = env.unwrapped
        previous = [obs, info["actuator_force"]]
        for action in actions:
            obs, _, _, _, info = env.step(action)
            twin_obs, _, _, _, twin_info = twin.step(action)
            force = info["actuator_force"]
            for old in previous:
                assert not np.shares_memory(obs, old)
                assert not np.shares_memory(force, old)
            for internal in (inner.data.qpos, inner.data.qvel, inner.data.actuator_force, inner.data.ctrl):
                assert not np.shares_memory(obs, internal)
                assert not np.shares_memory(force, internal)
            assert obs.tobytes() == twin_obs.tobytes()
            np.testing.assert_array_equal(force, twin_info["actuator_force"])
            # scribbling on what was returned must not leak into the next step
            obs[:] = 1e9
            force[:] = -1e9
            previous = [obs, force]


@ids
def test_observation_after_a_physics_error_is_a_fresh_array(env_id):
    """The terminal observation of a diverged step is "the last valid one": a copy, not the same object."""
    with gym.make(env_id) as env:
        env.reset(seed=0)
        obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        kept = obs.copy()
        inner = env.unwrapped
        inner.data.qpos[2] = 3.0 * inner.params.shell_radius  # throw the shell into the air
        mujoco.mj_forward(inner.model, inner.data)
        terminal, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        assert terminated and not truncated and info["physics_error"]
        assert type(info["physics_error"]) is str and set(info) == STEP_KEYS | {"physics_error"}
        np.testing.assert_array_equal(terminal, kept)
        assert not np.shares_memory(terminal, obs), "the diverged step returned the previous step's array again"
        with pytest.raises(RuntimeError, match="reset"):
            env.unwrapped.step(np.zeros(env.action_space.shape, dtype=np.float32))


def test_step_before_reset_raises():
    inner = RollbotEnv()
    with pytest.raises(RuntimeError, match="reset"):
        inner.step(np.zeros(4, dtype=np.float32))
    inner.close()


# -- 7. observation content --------------------------------------------------------------------------
@ids
@pytest.mark.parametrize(
    "task",
    [
        "line",
        "goal",
        "velocity",
    ],
)
def test_no_constant_observation_elements(env_id, task):
    with gym.make(env_id, task=task) as env:
        observations = []
        for seed in (0, 1):
            obs, _ = env.reset(seed=seed)
            env.action_space.seed(seed)
            observations.append(obs)
            for _ in range(100):
                obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
                observations.append(obs)
                assert not (terminated or truncated)
        std = np.std(observations, axis=0)
        names = {
            i: f"{name}[{i - s.start}]"
            for name, s in env.unwrapped.observation_structure.items()
            for i in range(s.start, s.stop)
        }
    assert np.all(np.isfinite(observations))
    constant = [names[i] for i in np.flatnonzero(std == 0)]
    assert constant == [], f"constant observation elements: {constant}"


# -- 8. info -----------------------------------------------------------------------------------------
def _check_info_types(info: dict, n_act: int) -> None:
    for key in FLOAT_KEYS & info.keys():
        assert type(info[key]) is float, f"{key} is {type(info[key]).__name__}"
    assert type(info["is_success"]) is bool
    assert type(info.get("physics_error", "")) is str
    force = info["actuator_force"]
    assert isinstance(force, np.ndarray) and force.shape == (n_act,) and force.dtype == np.float64


@ids
@tasks
def test_info_keys_and_types(env_id, task):
    n_act = N_ACTIONS[ENV_IDS[env_id]]
    with gym.make(env_id, task=task) as env:
        obs, info = env.reset(seed=0)
        assert set(info) == RESET_KEYS
        _check_info_types(info, n_act)
        assert info["episode_energy"] == 0.0
        assert info["is_success"] is False  # success needs the travel done; no task's ends at reset
        total = 0.0
        for action in _actions(env_id, 25):
            obs, reward, terminated, truncated, info = env.step(action)
            assert set(info) == STEP_KEYS
            _check_info_types(info, n_act)
            assert type(reward) is float
            assert type(terminated) is bool and type(truncated) is bool
            assert (
                reward
                == info["reward_tracking"] + info["reward_distance"] + info["reward_velocity"] + info["reward_energy"]
            )
            assert not terminated
            total += info["energy"]
            assert info["episode_energy"] == pytest.approx(total, rel=1e-12, abs=1e-15)


@ids
def test_truncated_exactly_at_the_task_horizon(env_id):
    with gym.make(env_id) as env:
        obs, _ = env.reset(seed=0, options={"goal": (0.05, 0.0), "duration": 0.1})
        horizon = env.unwrapped.task.horizon_steps
        assert horizon == round((0.1 + 3.0) / 0.02)
        time_remaining = env.unwrapped.observation_structure["time_remaining"]
        assert obs[time_remaining] == 1.0
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        for step in range(1, horizon + 1):
            obs, _, terminated, truncated, _ = env.step(zero)
            assert not terminated
            assert truncated == (step == horizon), step
        assert obs[time_remaining] == 0.0


# -- 9. vector envs and pickling ---------------------------------------------------------------------
@ids
def test_gymnasium_vector_envs(env_id):
    n_obs, n_act = N_OBS[ENV_IDS[env_id]], N_ACTIONS[ENV_IDS[env_id]]
    actions = np.stack([np.stack(pair) for pair in zip(_actions(env_id, 8, 0), _actions(env_id, 8, 1), strict=True)])
    results = {}
    for mode in ("sync", "async"):
        envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
        try:
            assert envs.single_observation_space.shape == (n_obs,)
            assert envs.single_action_space.shape == (n_act,)
            obs, infos = envs.reset(seed=[3, 4])
            assert obs.shape == (2, n_obs) and obs.dtype == np.float64
            assert RESET_KEYS <= set(infos)
            trace = [obs.copy()]
            for action in actions:
                obs, rewards, terminated, truncated, infos = envs.step(action)
                assert obs.shape == (2, n_obs) and rewards.shape == (2,)
                assert not terminated.any() and not truncated.any()
                assert STEP_KEYS <= set(infos)
                trace += [obs.copy(), rewards.copy(), infos["energy"].copy()]
            results[mode] = trace
        finally:
            envs.close()
    for a, b in zip(results["sync"], results["async"], strict=True):
        np.testing.assert_array_equal(a, b)


def test_sb3_vector_envs_agree():
    vec_env = pytest.importorskip(
        "stable_baselines3.common.vec_env", reason="stable-baselines3 is not installed (the train extra)"
    )
    env_id = "rollbot_gym/RollbotVSS-v1"
    # module-prefixed ID: SubprocVecEnv's forkserver workers have not imported rollbot_gym
    factory = functools.partial(gym.make, "rollbot_gym:" + env_id)
    dummy = vec_env.DummyVecEnv([factory, factory])
    subproc = vec_env.SubprocVecEnv([factory, factory])
    try:
        dummy.seed(21)
        subproc.seed(21)
        obs_d, obs_s = dummy.reset(), subproc.reset()
        assert obs_d.shape == (2, 41)
        np.testing.assert_array_equal(obs_d, obs_s)
        for action in zip(_actions(env_id, 15, 0), _actions(env_id, 15, 1), strict=True):
            action = np.stack(action)
            obs_d, rew_d, done_d, info_d = dummy.step(action)
            obs_s, rew_s, done_s, info_s = subproc.step(action)
            np.testing.assert_array_equal(obs_d, obs_s)
            # DummyVecEnv stores rewards in a float32 buffer, SubprocVecEnv stacks the float64 ones
            np.testing.assert_array_equal(rew_d, rew_s.astype(np.float32))
            np.testing.assert_array_equal(done_d, done_s)
            for a, b in zip(info_d, info_s, strict=True):
                _assert_info_equal(a, b)
    finally:
        dummy.close()
        subproc.close()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"robot": "nominal", "task": "goal", "energy_weight": 3.0},
        {"robot": "spring", "spring_stiffness": 200.0, "frame_skip": 5},
        {"robot": "vss", "task": "velocity", "energy_model": "positive_work", "randomize": True, "mass": 1.2},
    ],
    ids=["nominal", "spring", "vss"],
)
def test_pickle_round_trip_reproduces_the_episode(kwargs):
    env = RollbotEnv(**kwargs)
    clone = pickle.loads(pickle.dumps(env))
    try:
        assert isinstance(clone, RollbotEnv) and clone is not env
        assert clone.params == env.params
        assert clone.task.name == env.task.name and clone.frame_skip == env.frame_skip
        assert clone.energy_model == env.energy_model and clone.energy_weight == env.energy_weight
        np.testing.assert_array_equal(clone.model.tendon_stiffness, env.model.tendon_stiffness)
        env_id = next(i for i, robot in ENV_IDS.items() if robot == kwargs["robot"])
        actions = _actions(env_id, 30, seed=4)
        _assert_rollouts_identical(_rollout(env, 8, actions), _rollout(clone, 8, actions))
    finally:
        env.close()
        clone.close()


# -- 10. rendering -----------------------------------------------------------------------------------
RENDER_ENV = {**{k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}, "MUJOCO_GL": "egl"}

PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom type="sphere" size="1"/></worldbody></mujoco>')
with mujoco.Renderer(model, 16, 16) as renderer:
    renderer.update_scene(mujoco.MjData(model))
    renderer.render()
"""

RENDER_SCRIPT = """
import sys
import gymnasium as gym, mujoco, numpy as np
import rollbot_gym

out = {}
W, H = 96, 64
for env_id, robot in rollbot_gym.ENV_IDS.items():
    rgb_env = gym.make(env_id, render_mode="rgb_array", width=W, height=H)
    rgb_env.reset(seed=0)
    out[robot + "_rgb"] = rgb_env.render()
    rgb_env.close()
    for camera, tag in (("track", "depth"), (None, "freecam_depth")):
        env = gym.make(env_id, render_mode="depth_array", width=W, height=H, camera_name=camera)
        env.reset(seed=0)
        inner = env.unwrapped
        out[robot + "_" + tag] = env.render().copy()
        inner.data.qpos[0:2] += (1.0, 2.0)  # teleport the shell
        mujoco.mj_forward(inner.model, inner.data)
        out[robot + "_" + tag + "_teleported"] = env.render().copy()
        env.close()
with gym.make("rollbot_gym/RollbotNominal-v1", render_mode="rgb_array") as env:
    env.reset(seed=0)
    out["default_size_rgb"] = env.render()
np.savez(sys.argv[1], **out)
"""


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("render")
    probe = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=tmp, env=RENDER_ENV, capture_output=True, text=True, timeout=60
    )
    if probe.returncode != 0:
        pytest.skip(
            f"offscreen rendering with MUJOCO_GL=egl is unavailable here: a probe subprocess could not "
            f"create a mujoco.Renderer (rc={probe.returncode}): {probe.stderr.strip()[-300:]}"
        )
    path = tmp / "renders.npz"
    result = subprocess.run(
        [sys.executable, "-c", RENDER_SCRIPT, str(path)],
        cwd=tmp,
        env=RENDER_ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, f"the rendering subprocess failed:\n{result.stderr[-3000:]}"
    with np.load(path) as data:
        return dict(data)


@pytest.mark.parametrize("robot", ENV_IDS.values())
def test_rgb_array_render(renders, robot):
    image = renders[robot + "_rgb"]
    assert image.shape == (64, 96, 3) and image.dtype == np.uint8
    assert image.std() > 1.0, "the rendered image is (nearly) constant"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 10


@pytest.mark.parametrize("robot", ENV_IDS.values())
def test_depth_array_render(renders, robot):
    depth = renders[robot + "_depth"]
    assert depth.shape == (64, 96) and np.issubdtype(depth.dtype, np.floating)
    assert np.all(np.isfinite(depth)) and depth.max() > depth.min()


def test_default_render_size(renders):
    image = renders["default_size_rgb"]
    assert image.shape == (480, 640, 3)
    assert image.std() > 1.0


@pytest.mark.parametrize("robot", ENV_IDS.values())
def test_rendered_view_follows_the_shell(renders, robot):
    """Depth is invariant to a horizontal shift of everything seen, if the camera moves with the shell."""
    before, after = renders[robot + "_depth"], renders[robot + "_depth_teleported"]
    np.testing.assert_allclose(after, before, atol=1e-6)
    # control: the free camera (camera_name=None) stays put, so the same teleport changes its view
    free_before, free_after = renders[robot + "_freecam_depth"], renders[robot + "_freecam_depth_teleported"]
    assert np.abs(free_after - free_before).max() > 1e-4


@ids
def test_track_camera_follows_the_shell(env_id):
    """Numerically, no GL needed: the ``track`` camera keeps its offset from the shell and its orientation."""
    n = N_ACTIONS[ENV_IDS[env_id]]
    with gym.make(env_id) as env:
        inner = env.unwrapped
        camera, shell = inner.model.camera("track").id, inner.model.body("shell").id
        assert inner.camera_name == "track" and inner.mujoco_renderer.camera_id == camera

        def pose():
            mujoco.mj_forward(inner.model, inner.data)
            return inner.data.xpos[shell].copy(), inner.data.cam_xpos[camera].copy(), inner.data.cam_xmat[camera].copy()

        env.reset(seed=0)
        shell0, cam0, mat0 = pose()
        # roll: push mass 1 out and the others in, then bring the masses home
        push = -np.ones(n, dtype=np.float32)
        push[0] = 1.0
        for _ in range(100):
            env.step(push)
        for _ in range(100):
            env.step(np.zeros(n, dtype=np.float32))
        shell1, cam1, mat1 = pose()
        assert np.linalg.norm(shell1[:2] - shell0[:2]) > 0.1, "the shell did not roll"
        np.testing.assert_allclose(cam1 - shell1, cam0 - shell0, atol=5e-3)  # masses at home: CoM ~ centre
        np.testing.assert_allclose(mat1, mat0, atol=1e-9)
        # teleport
        inner.data.qpos[0:2] += (1.0, -2.0)
        shell2, cam2, mat2 = pose()
        np.testing.assert_allclose(cam2 - shell2, cam1 - shell1, atol=1e-9)
        np.testing.assert_allclose(mat2, mat0, atol=1e-9)


# -- 11. constructor errors --------------------------------------------------------------------------
BAD_KWARGS = [
    ({"robot": "hexapod"}, ValueError, "hexapod"),
    ({"task": "maze"}, ValueError, "maze"),
    ({"energy_model": "magic"}, ValueError, "magic"),
    ({"frame_skip": 0}, ValueError, "frame_skip"),
    ({"frame_skip": 2.5}, ValueError, "frame_skip"),
    ({"energy_weight": -1.0}, ValueError, "energy_weight"),
    ({"energy_weight": float("nan")}, ValueError, "energy_weight"),
    ({"tracking_weight": -1.0}, ValueError, "tracking_weight"),
    ({"reset_noise_scale": -0.1}, ValueError, "reset_noise_scale"),
    ({"motor_constant": 0.0}, ValueError, "motor_constant"),
    ({"robot": "spring", "spring_stiffness": -1}, ValueError, "spring_stiffness"),
    ({"robot": "vss", "spring_stiffness": -1}, ValueError, "spring_stiffness"),
    ({"colour": "red"}, TypeError, "colour"),
    ({"robot": "nominal", "spring_stiffness": 200.0}, ValueError, "spring_stiffness.*nominal"),
    ({"robot": "spring", "spring_base_mass": 0.1}, ValueError, "spring_base_mass.*spring"),
]


@pytest.mark.parametrize("kwargs, error, match", BAD_KWARGS, ids=lambda x: None)
def test_constructor_rejects_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        RollbotEnv(**kwargs)


@pytest.mark.parametrize(
    "env_id, kwargs, match",
    [
        ("rollbot_gym/RollbotNominal-v1", {"task": "maze"}, "maze"),
        ("rollbot_gym/RollbotSpring-v1", {"spring_stiffness": -1}, "spring_stiffness"),
        ("rollbot_gym/RollbotVSS-v1", {"colour": "red"}, "colour"),
        ("rollbot_gym/RollbotNominal-v1", {"spring_stiffness": 200.0}, "spring_stiffness"),
    ],
)
def test_make_reports_bad_arguments(env_id, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        gym.make(env_id, **kwargs)
