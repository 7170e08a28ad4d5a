"""The native vector env and its SB3 adapter: same numbers as N single envs, Gymnasium and SB3 semantics."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import rollbot_gym  # noqa: F401  (registers the IDs)
from rollbot_gym.envs.vector import RollbotVectorEnv, ran_short

IDS = {
    "nominal": "rollbot_gym/RollbotNominal-v1",
    "spring": "rollbot_gym/RollbotSpring-v1",
    "vss": "rollbot_gym/RollbotVSS-v1",
}
INFO_KEYS = (
    "tracking_error",
    "work_net",
    "work_positive",
    "joule_loss",
    "energy",
    "energy_masses",
    "energy_bases",
    "spring_energy",
    "potential_energy",
    "episode_energy",
    "reward_tracking",
    "reward_distance",
    "reward_velocity",
    "reward_energy",
)


@pytest.mark.parametrize(
    "robot, kwargs",
    [
        ("nominal", {}),
        ("spring", {"spring_stiffness": 60.0}),
        ("vss", {"randomize": True}),
        ("vss", {"spring_stiffness": 400.0, "base_drive": "self_locking", "base_efficiency": 0.25}),
    ],
)
def test_vector_env_equals_n_single_envs_across_autoresets(robot, kwargs):
    n, steps, limit = 3, 90, 40
    venv = gym.make_vec(
        IDS[robot], num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=limit, **kwargs
    )
    assert isinstance(venv, RollbotVectorEnv)
    singles = [gym.make(IDS[robot], max_episode_steps=limit, **kwargs) for _ in range(n)]
    v_obs, v_info = venv.reset(seed=7)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=7 + i)
        np.testing.assert_allclose(v_obs[i], obs, atol=1e-12)
        np.testing.assert_allclose(v_info["actuator_force"][i], info["actuator_force"], atol=1e-9)
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    episodes_ended = 0
    for _ in range(steps):
        actions = rng.uniform(-1, 1, venv.action_space.shape)
        v_obs, v_rew, v_term, v_trunc, v_info = venv.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:  # Gymnasium's next-step autoreset: this step only resets
                obs, _ = env.reset()
                np.testing.assert_allclose(v_obs[i], obs, atol=1e-12)
                assert v_rew[i] == 0 and not v_term[i] and not v_trunc[i]
                continue
            obs, rew, term, trunc, info = env.step(actions[i])
            np.testing.assert_allclose(v_obs[i], obs, atol=1e-9)
            assert v_rew[i] == pytest.approx(rew, abs=1e-9)
            assert (v_term[i], v_trunc[i]) == (term, trunc)
            for key in INFO_KEYS:
                assert v_info[key][i] == pytest.approx(info[key], abs=1e-9), key
            np.testing.assert_allclose(v_info["actuator_force"][i], info["actuator_force"], atol=1e-9)
            assert v_info["is_success"][i] == info["is_success"]
            assert ("physics_error" in v_info and v_info["_physics_error"][i]) == ("physics_error" in info)
        ended = v_term | v_trunc
        episodes_ended += int(ended.sum())
    assert episodes_ended >= n  # the run crossed episode boundaries


def assert_infos_equal(batched: dict, sync: dict, n: int, where: str) -> None:
    """Gymnasium's info equality: the same keys present for the same robots (a key absent is a mask
    of all False), and bit-equal values where present; ``final_info`` compared the same way."""
    for key in sorted({k for k in (*batched, *sync) if not k.startswith("_")}):
        absent = np.zeros(n, dtype=bool)
        mask = sync.get(f"_{key}", absent)
        np.testing.assert_array_equal(batched.get(f"_{key}", absent), mask, err_msg=f"{where}: _{key}")
        if not mask.any():
            continue
        if key == "final_info":
            assert_infos_equal(batched[key], sync[key], n, f"{where}: final_info")
        elif key == "final_obs":
            for i in np.flatnonzero(mask):
                np.testing.assert_array_equal(batched[key][i], sync[key][i], err_msg=f"{where}: final_obs[{i}]")
        else:
            assert batched[key].dtype == sync[key].dtype, f"{where}: {key}"
            np.testing.assert_array_equal(batched[key][mask], sync[key][mask], err_msg=f"{where}: {key}")


@pytest.mark.parametrize("mode", list(AutoresetMode))
@pytest.mark.parametrize(
    "robot, kwargs",
    [
        ("nominal", {}),
        ("spring", {"spring_stiffness": 60.0}),
        ("vss", {"randomize": True}),
        ("vss", {"spring_stiffness": 400.0, "base_drive": "self_locking", "base_efficiency": 0.25}),
    ],
)
def test_vector_env_equals_sync_vector_env_in_every_autoreset_mode(mode, robot, kwargs):
    """Observations, rewards, flags and infos (keys, masks, values) bit-equal to Gymnasium's
    SyncVectorEnv in the same mode on every step, across episode ends (a time limit and, for robot
    1, a diverging simulation); in DISABLED mode the ended robots are reset by reset_mask."""
    n, steps, limit = 3, 90, 40
    batched = gym.make_vec(
        IDS[robot],
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        max_episode_steps=limit,
        **kwargs,
    )
    sync = gym.make_vec(
        IDS[robot],
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_episode_steps=limit,
        **kwargs,
    )
    assert batched.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == mode
    (b_obs, b_info), (s_obs, s_info) = batched.reset(seed=7), sync.reset(seed=7)
    np.testing.assert_array_equal(b_obs, s_obs)
    assert_infos_equal(b_info, s_info, n, "reset")
    rng = np.random.default_rng(0)
    ends = 0
    for step in range(steps):
        if step == 25:  # robot 1's simulation diverges in this step
            batched.qvel[1, batched.layout.mass_qvel] = 1e6
            sync.envs[1].unwrapped.data.qvel[batched.layout.mass_qvel] = 1e6
        actions = rng.uniform(-1, 1, batched.action_space.shape)
        b_step, s_step = batched.step(actions), sync.step(actions)
        for name, b, s in zip(("obs", "rewards", "terminated", "truncated"), b_step[:4], s_step[:4], strict=True):
            np.testing.assert_array_equal(b, s, err_msg=f"step {step}: {name}")
        assert_infos_equal(b_step[4], s_step[4], n, f"step {step}")
        done = s_step[2] | s_step[3]
        ends += int(done.sum())
        if mode == AutoresetMode.DISABLED and done.any():
            (b_obs, b_info), (s_obs, s_info) = (
                batched.reset(options={"reset_mask": done.copy()}),
                sync.reset(options={"reset_mask": done.copy()}),
            )
            np.testing.assert_array_equal(b_obs, s_obs)
            assert_infos_equal(b_info, s_info, n, f"reset after step {step}")
    assert ends >= n + 1  # the run crossed episode boundaries, the diverged one among them


def test_disabled_autoreset_steps_only_after_the_ended_robots_are_reset():
    venv = RollbotVectorEnv(2, robot="nominal", autoreset_mode="Disabled", max_episode_steps=3)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    venv.reset(seed=0)
    for _ in range(3):
        obs, _, _, truncated, info = venv.step(np.zeros((2, 4)))
    assert truncated.all() and "final_obs" not in info
    with pytest.raises(RuntimeError, match=r"robots \[0, 1\] ended .*reset_mask"):
        venv.step(np.zeros((2, 4)))
    reset_obs, _ = venv.reset(options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(reset_obs[1], obs[1])  # robot 1 not reset: its last observation
    with pytest.raises(RuntimeError, match=r"robots \[1\] ended"):
        venv.step(np.zeros((2, 4)))
    venv.reset(options={"reset_mask": np.array([False, True])})
    assert not venv.step(np.zeros((2, 4)))[3].any()


def test_same_step_autoreset_returns_the_final_observation():
    venv = RollbotVectorEnv(2, robot="nominal", autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=5)
    venv.reset(seed=0)
    for _ in range(4):
        _, _, _, truncated, info = venv.step(np.zeros((2, 4)))
        assert not truncated.any() and "final_obs" not in info
    obs, _, _, truncated, info = venv.step(np.zeros((2, 4)))
    assert truncated.all()
    assert info["_final_obs"].all()
    for i in range(2):
        assert not np.array_equal(info["final_obs"][i], obs[i])  # obs is already the new episode's
        assert obs[i][venv.observation_structure["time_remaining"]][0] == 1.0


def test_a_diverging_robot_ends_alone():
    venv = RollbotVectorEnv(3, robot="spring")
    venv.reset(seed=0)
    venv.qvel[1, venv.layout.mass_qvel] = 1e6
    obs, rewards, terminated, truncated, info = venv.step(np.zeros((3, 4)))
    assert terminated.tolist() == [False, True, False]
    assert info["_physics_error"].tolist() == [False, True, False] and info["physics_error"][1]
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()


def test_a_robot_mujoco_stops_as_unstable_ends_as_the_single_env_does(tmp_path, monkeypatch):
    """MuJoCo's batch stops a world whose instability warnings rise (here NaN in qvel, which MuJoCo
    answers by resetting that world): the env must end it with MuJoCo's warning, not carry on."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT here
    venv = RollbotVectorEnv(3, robot="nominal")
    venv.reset(seed=0)
    env = gym.make(IDS["nominal"]).unwrapped
    env.reset(seed=1)
    for _ in range(5):  # late in an episode, so that the reset clock falls back
        venv.step(np.zeros((3, 4)))
        env.step(np.zeros(4))
    venv.qvel[1, venv.layout.mass_qvel[0]] = np.nan
    env.data.qvel[env.layout.mass_qvel[0]] = np.nan
    obs, rewards, terminated, truncated, info = venv.step(np.zeros((3, 4)))
    _, reward, term, _, single = env.step(np.zeros(4))
    assert terminated.tolist() == [False, True, False] and term
    assert "mjWARN_BADQVEL" in info["physics_error"][1] and "mjWARN_BADQVEL" in single["physics_error"]
    assert info["_physics_error"].tolist() == [False, True, False]
    assert rewards[1] == reward == 0.0 and info["energy"][1] == 0.0
    assert np.isfinite(obs).all()


@pytest.mark.parametrize("frame_skip", [2, 10])
def test_a_robot_stopped_in_any_substep_but_the_last_ran_short(frame_skip):
    """The stopped-simulation test reads the clock: a robot MuJoCo stopped after k < frame_skip
    substeps, even k = frame_skip - 1 late in a long episode, ran short; one that ran them all did
    not. The clock is summed one step at a time, as MuJoCo advances it."""
    timestep = RollbotVectorEnv(1, robot="nominal", frame_skip=frame_skip).core.timestep
    for start in (0.0, 12.99, 1e3):
        clocks = []
        for substeps in range(frame_skip + 1):
            clock = start
            for _ in range(substeps):
                clock += timestep
            clocks.append(clock)
        short = ran_short(np.array(clocks) - start, frame_skip, timestep)
        assert short.tolist() == [True] * frame_skip + [False]


def test_vector_env_rejects_bad_input():
    venv = RollbotVectorEnv(2, robot="vss")
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 8)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(2, 8\)"):
        venv.step(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.full((2, 8), np.nan))
    with pytest.raises(ValueError, match="num_envs"):
        RollbotVectorEnv(0)
    with pytest.raises(ValueError, match="unknown robot"):
        RollbotVectorEnv(2, robot="hamster")


def test_sb3_adapter_trains_and_follows_sb3_semantics():
    sb3 = pytest.importorskip("stable_baselines3", reason="the SB3 adapter needs stable-baselines3 (train extra)")
    from stable_baselines3.common.vec_env import VecMonitor

    from rollbot_gym.envs.sb3 import RollbotSb3VecEnv

    env = RollbotSb3VecEnv(2, robot="nominal", max_episode_steps=6)
    env.seed(11)
    first = env.reset()
    env.seed(11)
    np.testing.assert_array_equal(env.reset(), first)  # seeded resets reproduce
    for _ in range(6):
        obs, rewards, dones, infos = env.step(np.zeros((2, 4)))
        assert rewards.dtype == np.float32 and len(infos) == 2
    assert dones.all()
    assert all(info["TimeLimit.truncated"] and info["terminal_observation"].shape == (33,) for info in infos)
    for info in infos:  # every step key, as Python scalars (arrays for per-actuator values)
        assert type(info["energy"]) is float and type(info["is_success"]) is bool
        assert "physics_error" not in info and info["actuator_force"].shape == (4,)
    for reset_info in env.reset_infos:  # the autoreset's info, aside, as DummyVecEnv keeps it
        assert reset_info["episode_energy"] == 0.0 and "energy" not in reset_info

    model = sb3.PPO("MlpPolicy", VecMonitor(RollbotSb3VecEnv(4, robot="vss")), n_steps=32, batch_size=64, n_epochs=1)
    model.learn(256)
    assert model.num_timesteps >= 256


def test_partial_reset_leaves_the_other_robots_alone():
    venv = RollbotVectorEnv(3, robot="vss", randomize=True)
    venv.reset(seed=0)
    for _ in range(5):
        venv.step(np.zeros((3, 8)))
    before = venv.qpos.copy()
    venv.reset(options={"reset_mask": np.array([True, False, False])})
    np.testing.assert_array_equal(venv.qpos[1:], before[1:])
    assert not np.array_equal(venv.qpos[0], before[0])


def test_spaces_and_a_batch_of_one():
    venv = RollbotVectorEnv(1, robot="vss")
    assert venv.single_action_space == gym.spaces.Box(-1.0, 1.0, (8,), np.float32)
    assert venv.single_observation_space == gym.spaces.Box(-np.inf, np.inf, (41,), np.float64)  # the single env's
    assert venv.action_space.shape == (1, 8) and venv.observation_space.shape == (1, 41)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (1, 41)


def test_same_step_autoreset_resets_only_the_robot_that_ended():
    venv = RollbotVectorEnv(2, robot="nominal", autoreset_mode=AutoresetMode.SAME_STEP)
    venv.reset(seed=0, options={"robot_options": [{"duration": 0.1}, {"duration": 5.0}]})
    steps = venv.tasks[0].horizon_steps
    for _ in range(steps):
        obs, _, _, truncated, info = venv.step(np.zeros((2, 4)))
    assert truncated.tolist() == [True, False]
    assert info["_final_obs"].tolist() == [True, False] and info["final_obs"][1] is None
    remaining = venv.observation_structure["time_remaining"]
    assert obs[0][remaining][0] == 1.0 and obs[1][remaining][0] < 1.0  # robot 0 starts anew, robot 1 goes on


def test_robot_options_must_be_one_per_robot():
    venv = RollbotVectorEnv(2, robot="nominal")
    for bad in ([{"duration": 1.0}], [{}, {}, {}], {"duration": 1.0}, "duration"):
        with pytest.raises(ValueError, match="robot_options must be a sequence of 2"):
            venv.reset(seed=0, options={"robot_options": bad})


def test_next_step_autoreset_restarts_only_the_robot_that_ended():
    """Robot 0's episode ends first: the next step resets it alone (reward 0, not done, a fresh
    observation), while robot 1 steps on exactly as a single env seeded like it does."""
    from rollbot_gym.envs import RollbotEnv

    own = [{"duration": 0.1}, {"duration": 5.0}]
    venv = RollbotVectorEnv(2, robot="nominal")
    venv.reset(seed=0, options={"robot_options": own})
    single = RollbotEnv()
    single.reset(seed=1, options=own[1])
    steps = venv.tasks[0].horizon_steps
    for _ in range(steps):
        venv.step(np.zeros((2, 4)))
        single.step(np.zeros(4))
    obs, rewards, terminated, truncated, info = venv.step(np.zeros((2, 4)))
    single_obs, single_reward, *_ = single.step(np.zeros(4))
    remaining = venv.observation_structure["time_remaining"]
    assert obs[0][remaining][0] == 1.0 and rewards[0] == 0.0  # robot 0 only reset
    assert not terminated.any() and not truncated.any()
    assert info["_energy"].tolist() == [False, True]  # the step's numbers are robot 1's only
    np.testing.assert_allclose(obs[1], single_obs, atol=1e-9)
    assert rewards[1] == pytest.approx(single_reward, abs=1e-9)


def test_a_partial_reset_reports_the_robots_it_reset():
    venv = RollbotVectorEnv(3, robot="nominal")
    venv.reset(seed=0)
    for _ in range(5):
        venv.step(np.full((3, 4), 0.5))
    _, info = venv.reset(options={"reset_mask": np.array([False, True, False])})
    for key in (
        "tracking_error",
        "actuator_force",
        "spring_energy",
        "potential_energy",
        "episode_energy",
        "is_success",
    ):
        assert info[f"_{key}"].tolist() == [False, True, False], key
    assert "physics_error" not in info  # a reset never fails that way
    assert info["actuator_force"][0].tolist() == [0.0] * 4 and np.abs(info["actuator_force"][1]).max() > 0


def test_a_seed_restarts_each_robots_stream_and_no_seed_goes_on_with_it():
    """reset(seed=s) reseeds every robot (s, s + 1, ...) also after the first reset; reset() without
    a seed draws on from each robot's stream, so two envs with one seed history stay equal."""
    a, b = RollbotVectorEnv(2, robot="nominal"), RollbotVectorEnv(2, robot="nominal")
    first, _ = a.reset(seed=3)
    b.reset(seed=3)
    for _ in range(3):
        a.step(np.full((2, 4), 0.2))
    again, _ = a.reset(seed=3)
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(a.reset()[0], b.reset()[0])  # the next draw of the same streams
    assert not np.array_equal(a.tasks[0].goal, a.tasks[1].goal)  # each robot has its own stream


def test_max_episode_steps_may_be_a_single_step():
    venv = RollbotVectorEnv(2, robot="nominal", max_episode_steps=1)
    venv.reset(seed=0)
    assert venv.step(np.zeros((2, 4)))[3].tolist() == [True, True]  # cut after one step, before the task's end
