"""The speed benchmark from Python on a tiny budget: its structure, never its speed (no test here
asserts a rate; the committed ratios are compared by hand, ``bench-speed --check``)."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.cli import bench_speed
from rollbot_gym.studies import speed
from rollbot_gym.tools.readme import read_section

SPEED = Path(__file__).resolve().parents[2] / "docs" / "results" / "speed.md"


def test_the_tables_have_every_row_of_the_committed_ones():
    """The same rows and ratio columns as docs/results/speed.md's speed section, the vector rows at the N measured
    (the committed N=64 is above the process-based envs' limit, so are these)."""
    pytest.importorskip("stable_baselines3")
    result = speed.measure(speed.Settings(repeats=1, sizes=(1,), calls=2), max_processes=0)
    assert result.repeats == 1 and result.sizes == (1,) and np.isfinite(result.memory_mib)
    assert all(value > 0.0 for value in result.median.values())
    text = speed.tables(result)
    measured = speed.ratios(text)
    committed = speed.ratios(read_section(SPEED, speed.README_SECTION))
    assert {key.replace("64 ", "1 ", 1) if key.startswith("64 ") else key for key in committed} == set(measured)
    for key, value in measured.items():  # by construction, not by timing
        if key.startswith("raw mj_step") and key.endswith("ratio to raw physics"):
            assert value == 1.0, key
    assert measured["Hopper-v5 env.step: ratio to Hopper-v5"] == 1.0
    assert measured["1 gym SyncVectorEnv: ratio to SyncVectorEnv"] == 1.0
    assert text.splitlines()[-1].startswith("Memory of the batched env (VSS), per robot at N=64: ")


def test_the_floor_env_is_shaped_like_the_env():
    """On the nominal robot (the floor's observation is always the nominal robot's 33 numbers)."""
    env = gym.make(rollbot_gym.ROBOT_IDS["nominal"])
    env.reset(seed=0)
    info = env.step(np.zeros(env.action_space.shape))[4]
    floor = speed.as_made(speed.FloorEnv("nominal", env.unwrapped.frame_skip))
    assert floor.observation_space.shape == env.observation_space.shape
    assert floor.action_space.shape == env.action_space.shape
    floor.reset(seed=0)
    observation, reward, terminated, truncated, floor_info = floor.step(np.zeros(floor.action_space.shape))
    assert observation.shape == env.observation_space.shape and not (terminated or truncated)
    assert set(floor_info) - {"physics_error"} <= set(info)  # physics_error: the env's only on a failed step
    with pytest.raises(ValueError, match="bad action"):
        floor.unwrapped.step(np.zeros(3))
    env.close()


def test_the_ppo_table_puts_each_run_against_hopper():
    pytest.importorskip("stable_baselines3")
    fps = speed.ppo_throughput([1], steps=256, repeats=1)
    assert list(fps) == [
        (1, "Hopper-v5", "DummyVecEnv"),
        (1, "rollbot nominal", "DummyVecEnv"),
        (1, "rollbot nominal", "RollbotSb3VecEnv"),
    ]
    lines = speed.ppo_text(fps, 256, 1).splitlines()
    assert lines[0].startswith("## SB3 PPO training throughput (fps; 256 steps") and len(lines) == 4 + len(fps)
    assert lines[4].endswith("| 1.00 |")


def test_the_profile_is_a_call_tree_of_env_step():
    pytest.importorskip("pyinstrument")
    assert "step" in speed.profile_step("vss", 50)


@pytest.mark.parametrize("argv, robot", [(["--profile"], "nominal"), (["--profile", "vss"], "vss")])
def test_profile_without_a_robot_profiles_the_nominal_one(monkeypatch, capsys, argv, robot):
    """The documented ``bench-speed --profile`` (issue 31: it needed a robot)."""
    calls = []
    monkeypatch.setattr(speed, "profile_step", lambda *args: calls.append(args) or "tree")
    assert bench_speed.main(argv) == 0
    assert calls == [(robot, bench_speed.PROFILE_STEPS)] and capsys.readouterr().out == "tree\n"


def test_the_quick_settings_are_the_commands():
    quick = speed.Settings.quick(sizes=(64,))
    assert (quick.repeats, quick.sizes, quick.calls, quick.ppo_steps, quick.ppo_repeats) == (3, (64,), 100, 4096, 1)
    assert speed.Settings().sizes == (1, 8, 64, 256)
