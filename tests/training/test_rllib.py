"""RLlib (new API stack) on rollbot_gym: env creation, episode metrics, checkpoints, the SB3-style adapter.

These tests need the ``rllib`` extra, which pins its own Gymnasium: run them in an environment of
their own with ``bash scripts/test_rllib.sh``. Without Ray the whole module is skipped.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # before Ray is imported
ray = pytest.importorskip("ray", reason="RLlib tests need the rllib extra: bash scripts/test_rllib.sh")
pytest.importorskip("ray.rllib", reason="RLlib tests need ray[rllib]: bash scripts/test_rllib.sh")
torch = pytest.importorskip("torch", reason="RLlib's PPO here runs on torch")

import gymnasium as gym  # noqa: E402  (after the importorskips: the module skips without Ray)

import rollbot_gym  # noqa: E402, F401  (after the importorskips; registers the IDs)
from rollbot_gym.agents.rllib import RllibPolicy  # noqa: E402
from rollbot_gym.training.rllib import EPISODE_METRICS, env_creator, rllib_env_id  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV_ID = "rollbot_gym/RollbotNominal-v1"
# Tiny on purpose: 50-step episodes so that a 200-step batch finishes some (and logs their metrics).
ENV_CONFIG = {"task": "line", "max_episode_steps": 50}
HIDDEN = [16, 16]


def _ppo_config(env: str, env_config: dict, num_env_runners: int = 1):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from rollbot_gym.training.rllib import RollbotMetricsCallback

    return (
        PPOConfig()
        .api_stack(enable_rl_module_and_learner=True, enable_env_runner_and_connector_v2=True)
        .environment(env, env_config=env_config)
        .env_runners(num_env_runners=num_env_runners, num_envs_per_env_runner=2)
        .training(train_batch_size_per_learner=200, minibatch_size=100, num_epochs=1)
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=HIDDEN))
        .callbacks(RollbotMetricsCallback)
        .debugging(seed=0)
    )


@pytest.mark.parametrize(
    "given", ["rollbot_gym/RollbotVSS-v1", "rollbot_gym:rollbot_gym/RollbotVSS-v1", "RollbotVSS-v1"]
)
def test_rllib_env_id_adds_the_importing_prefix(given):
    assert rllib_env_id(given) == "rollbot_gym:rollbot_gym/RollbotVSS-v1"


def test_rllib_env_id_rejects_unknown_envs():
    with pytest.raises(ValueError, match="unknown env"):
        rllib_env_id("rollbot_gym/RollbotTurbo-v0")


def test_helpers_import_without_ray():
    """``rollbot_gym.training.rllib`` imports where Ray is absent; only its RLlib parts need it."""
    code = (
        "import sys; sys.modules['ray'] = None\n"
        "import rollbot_gym.training.rllib as r\n"
        "assert r.rllib_env_id('RollbotSpring-v1').endswith('RollbotSpring-v1')\n"
        "try:\n    r.RollbotMetricsCallback\nexcept ImportError:\n    print('lazy')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "lazy"


def test_rllib_makes_the_vector_env_it_will_sample():
    """What RLlib's env runner builds from the config: ``gymnasium.make_vec(ID, **env_config)``, synchronous."""
    envs = gym.make_vec(rllib_env_id(ENV_ID), num_envs=2, vectorization_mode="sync", **ENV_CONFIG)
    try:
        obs, info = envs.reset(seed=0)
        assert obs.shape == (2, *envs.single_observation_space.shape)
        for _ in range(60):  # past the 50-step limit: next-step autoreset must go through
            obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
            assert np.isfinite(obs).all() and np.isfinite(reward).all()
        assert {"episode_energy", "tracking_error", "is_success"} <= set(info)
    finally:
        envs.close()


def test_env_creator_passes_kwargs_through():
    env = env_creator({"env_id": "rollbot_gym/RollbotVSS-v1", "task": "goal", "max_episode_steps": 7})
    try:
        assert env.unwrapped.robot == "vss" and env.unwrapped.task.name == "goal"
        assert env.spec.max_episode_steps == 7 and env.action_space.shape == (8,)
    finally:
        env.close()


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """One PPO iteration on one remote env runner, then a checkpoint; Ray is shut down again after.

    The env comes through ``tune.register_env`` here (the script's test covers the gymnasium ID).
    Gives the training result, the checkpoint's path, and an observation with the mean action
    the trained module computed for it before the checkpoint was saved.
    """
    from rollbot_gym.training.rllib import register_rllib_env

    torch.set_num_threads(1)  # the learner runs in this process; one thread is steadiest on 2 shared cores
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    algo = None
    try:
        name = register_rllib_env("rollbot-test")
        algo = _ppo_config(name, {"env_id": ENV_ID, **ENV_CONFIG}).build_algo()
        result = algo.train()
        checkpoint = algo.save_to_path(tmp_path_factory.mktemp("rllib") / "checkpoint")
        with gym.make(ENV_ID) as env:
            obs, _ = env.reset(seed=1)
        with torch.no_grad():
            out = algo.get_module().forward_inference({"obs": torch.from_numpy(obs[None].astype(np.float32))})
        mean = out["action_dist_inputs"][0].numpy()[: len(out["action_dist_inputs"][0]) // 2]
    finally:
        if algo is not None:
            algo.stop()
        ray.shutdown()
    return {"result": result, "checkpoint": Path(checkpoint), "obs": obs, "mean": mean}


def test_one_iteration_logs_the_episode_metrics(trained):
    runners = trained["result"]["env_runners"]
    assert runners["num_env_steps_sampled"] >= 200
    assert runners["num_episodes"] >= 1, "no episode finished: the metrics below would be missing"
    assert set(EPISODE_METRICS) <= set(runners), f"missing episode metrics; env_runners has {sorted(runners)}"
    assert np.isfinite(runners["episode_return_mean"])
    assert runners["episode_energy"] > 0.0  # moving masses costs energy under the electrical model
    assert 0.0 <= runners["tracking_error"] < 1.0 and 0.0 <= runners["tracking_error_final"] < 1.0
    assert 0.0 <= runners["is_success"] <= 1.0 and runners["physics_error"] == 0.0


def test_checkpoint_holds_the_policy(trained):
    assert (trained["checkpoint"] / "learner_group" / "learner" / "rl_module" / "default_policy").is_dir()


def test_policy_from_checkpoint_predicts_like_sb3(trained):
    policy = RllibPolicy.from_checkpoint(trained["checkpoint"])
    with gym.make(ENV_ID) as env:
        obs, _ = env.reset(seed=1)
        action, state = policy.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
        assert state is None
        assert action.shape == env.action_space.shape and action.dtype == env.action_space.dtype
        assert env.action_space.contains(action)
        np.testing.assert_array_equal(policy.predict(obs)[0], action)  # deterministic: the mean, every time
        env.step(action)

        # the deterministic action is the mean of the trained module's action distribution
        reference, _ = policy.predict(trained["obs"])
        np.testing.assert_allclose(reference, np.clip(trained["mean"], -1.0, 1.0), rtol=1e-5, atol=1e-6)

        # a batch of observations gives a batch of actions
        batch = np.stack([obs, env.observation_space.sample() * 0.1, np.zeros_like(obs)])
        actions, _ = policy.predict(batch)
        assert actions.shape == (3, *env.action_space.shape)
        np.testing.assert_allclose(actions[0], action, rtol=1e-6)

        sampled, _ = policy.predict(obs, deterministic=False)
        assert env.action_space.contains(sampled)

        with pytest.raises(ValueError, match="shape"):
            policy.predict(obs[:-1])


def test_policy_from_checkpoint_rejects_a_folder_without_a_module(tmp_path):
    with pytest.raises(FileNotFoundError, match="no RLModule"):
        RllibPolicy.from_checkpoint(tmp_path)


def test_train_script_runs_resumes_and_saves(trained, tmp_path):
    """rollbot-gym train-rllib end to end, resuming from the fixture's checkpoint (same model)."""
    out_dir = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "rollbot_gym",
        "train-rllib",
        "--env-id",
        ENV_ID,
        "--task",
        "line",
        "--max-episode-steps",
        "50",
        "--num-env-runners",
        "0",
        "--num-envs-per-env-runner",
        "2",
        "--iterations",
        "2",
        "--train-batch-size",
        "200",
        "--minibatch-size",
        "100",
        "--num-epochs",
        "1",
        "--hidden",
        ",".join(map(str, HIDDEN)),
        "--checkpoint-dir",
        str(out_dir),
        "--checkpoint-every",
        "1",
        "--restore",
        str(trained["checkpoint"]),
        "--seed",
        "3",
    ]
    env = {**os.environ, "RAY_DEDUP_LOGS": "0"}
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=240, cwd=tmp_path, env=env)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    lines = [line for line in run.stdout.splitlines() if line.startswith("iter ")]
    assert len(lines) == 2 and "energy" in lines[0] and "steps/s" in lines[0], run.stdout
    assert "resumed from" in run.stdout
    rows = [json.loads(line) for line in (out_dir / "progress.jsonl").read_text().splitlines()]
    assert [row["iteration"] for row in rows] == [2, 3]  # counting on from the restored iteration
    assert rows[-1]["env_steps_total"] >= 600 and all(
        np.isfinite(rows[-1][k]) for k in ("episode_energy", "is_success")
    )
    for row in rows:
        assert (out_dir / f"iter_{row['iteration']:06d}" / "learner_group").is_dir()
    assert list((out_dir / "tensorboard").glob("events.out.tfevents.*"))
    RllibPolicy.from_checkpoint(out_dir / "iter_000003")  # loadable


def test_readme_rllib_snippet():
    """The README's "Use with other RL libraries" RLlib snippet trains one iteration with the metrics."""
    from readme_snippets import run_python

    torch.set_num_threads(1)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        result = run_python("RLlib")["result"]
    finally:
        ray.shutdown()
    assert result["env_runners"]["num_env_steps_sampled"] >= 400
    assert np.isfinite(result["learners"]["default_policy"]["total_loss"])  # the batch went through an update
