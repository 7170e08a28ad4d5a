"""``rollbot-gym train-rllib`` without Ray: the command hands its arguments to
``rollbot_gym.training.rllib.train_rllib``, and the progress helpers read a result dict. The runs
themselves are tests/training/test_rllib.py's, in the rllib environment."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rollbot_gym.cli import train_rllib as command
from rollbot_gym.training import rllib
from rollbot_gym.training.rllib import EPISODE_METRICS, RllibRun, default_checkpoint_dir, format_row, scalars, summarize

RESULT = {
    "training_iteration": 3,
    "num_env_steps_sampled_lifetime": 6000,
    "time_this_iter_s": 2.0,
    "time_total_s": 6.5,
    "config": {"lr": 1.0},
    "env_runners": {
        "episode_return_mean": -12.5,
        "episode_len_mean": 50.0,
        "num_episodes": 4,
        "num_env_steps_sampled": 2000,
        "episode_energy": 1.25,
        "tracking_error": 0.012,
        "tracking_error_final": 0.02,
        "is_success": 0.5,
        "physics_error": 0.0,
        "flag": True,
        "bad": math.nan,
    },
}


def test_an_iterations_row_and_line():
    row = summarize(RESULT)
    assert row["iteration"] == 3 and row["env_steps_per_s"] == 1000.0 and set(EPISODE_METRICS) <= set(row)
    line = format_row(row)
    assert line.startswith("iter    3 | return    -12.50 | energy    1.250 J") and "(  1000 steps/s)" in line
    numbers = scalars(RESULT)
    assert numbers["env_runners/episode_energy"] == 1.25 and "config/lr" not in numbers
    assert "env_runners/flag" not in numbers and "env_runners/bad" not in numbers
    assert default_checkpoint_dir("RollbotVSS-v1", "goal", 7) == Path("outputs/rllib/vss-goal-seed7")


def test_the_command_hands_its_arguments_to_the_library(monkeypatch, capsys, tmp_path):
    seen = {}

    def fake_train_rllib(env_id, **kwargs):
        seen.update(env_id=env_id, **kwargs)
        kwargs["log"]("iter    1 | ...")
        return RllibRun(tmp_path, tmp_path / "tb", tmp_path / "iter_000001")

    monkeypatch.setattr(command.importlib.util, "find_spec", lambda name: object())  # as if Ray were there
    monkeypatch.setattr(command, "train_rllib", fake_train_rllib)
    assert (
        command.main(
            [
                "--env-id",
                "RollbotVSS-v1",
                "--task",
                "goal",
                "--hidden",
                "32,16",
                "--iterations",
                "2",
                "--env-kwargs",
                '{"energy_weight": 5.0}',
                "--lambda",
                "0.9",
                "--seed",
                "4",
            ]
        )
        == 0
    )
    assert seen["env_id"] == "RollbotVSS-v1" and seen["task"] == "goal" and seen["hidden"] == [32, 16]
    assert seen["iterations"] == 2 and seen["env_kwargs"] == {"energy_weight": 5.0} and seen["lambda_"] == 0.9
    assert seen["seed"] == 4 and seen["checkpoint_dir"] is None and seen["torch_threads"] == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "iter    1 | ..." and "RllibPolicy.from_checkpoint" in out[-1]


def test_an_unknown_env_is_refused_as_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        command.main(["--env-id", "rollbot_gym/RollbotTurbo-v0"])
    assert exit_.value.code == 2 and "unknown env" in capsys.readouterr().err


def test_the_library_imports_without_ray():
    assert rllib.train_rllib.__module__ == "rollbot_gym.training.rllib"
