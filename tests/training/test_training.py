"""Smoke tests of the training and benchmark tooling: tiny runs, real files, sane numbers."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor, VecNormalize

import rollbot_gym
from rollbot_gym.agents.episodes import ENERGY_MEASURES, Episode, aggregate, episode_metrics, run_episode
from rollbot_gym.agents.errors import PolicyUnavailable
from rollbot_gym.agents.random_policy import RandomPolicy
from rollbot_gym.agents.saved import vecnormalize_path
from rollbot_gym.agents.sb3 import load_agent
from rollbot_gym.agents.sidecar import AGENTS_DIR, SIDECAR_KEYS, read_sidecar, sidecar_path
from rollbot_gym.agents.spec import PolicySpec, load_policy, unique_labels
from rollbot_gym.cli import benchmark as benchmark_cli
from rollbot_gym.cli import train
from rollbot_gym.cli.common import parse_seeds
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.seeds import EVAL_SEED_OFFSET
from rollbot_gym.studies import benchmark, benchmark_targets
from rollbot_gym.studies.benchmark_targets import targets_met
from rollbot_gym.tools.readme import markers, read_section
from rollbot_gym.tools.tables import seed_text
from rollbot_gym.training import envs, hyperparams, run
from rollbot_gym.training.experiment import Experiment
from rollbot_gym.training.hyperparams import parse_env_kwargs
from rollbot_gym.training.shaping import VecHoldingCost

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
TINY_PPO = {
    NOMINAL: {
        "n_timesteps": 2048,
        "policy": "MlpPolicy",
        "n_envs": 2,
        "normalize": True,
        "n_steps": 512,
        "batch_size": 256,
        "n_epochs": 2,
        "learning_rate": "lin_0.0003",
        "policy_kwargs": "dict(net_arch=[32, 32])",
    }
}
TINY_SAC = {
    NOMINAL: {
        "n_timesteps": 300,
        "policy": "MlpPolicy",
        "n_envs": 1,
        "normalize": "{'norm_obs': True, 'norm_reward': False}",
        "buffer_size": 1000,
        "learning_starts": 100,
        "batch_size": 32,
        "policy_kwargs": "dict(net_arch=[32, 32])",
    }
}
QUIET = ["--vec-env", "dummy", "--no-progress-bar", "--eval-episodes", "1"]
BATCHED_QUIET = ["--vec-env", "batched", "--no-progress-bar", "--eval-episodes", "1"]
VSS = "rollbot_gym/RollbotVSS-v1"


def write_conf(folder: Path, sections: dict) -> Path:
    path = folder / "conf.yml"
    path.write_text(yaml.safe_dump(sections))
    return path


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    """A run folder of 2048 PPO steps on 2 envs, evaluated and checkpointed every 1024 steps, exported
    to ``<run>/project/baselines/agents`` as it would be to the project's."""
    out = tmp_path_factory.mktemp("ppo")
    conf = write_conf(out, TINY_PPO)
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            NOMINAL,
            "--task",
            "line",
            "--conf",
            str(conf),
            "--out",
            str(out),
            "--eval-freq",
            "1024",
            "--checkpoint-freq",
            "1024",
            "--export",
            str(out / "project" / AGENTS_DIR),
            *QUIET,
        ]
    )
    return out


# -- training ------------------------------------------------------------------------------------------
def test_ppo_run_writes_model_stats_logs_and_checkpoints(ppo_run):
    for name in (
        "ppo_nominal_line.zip",
        "ppo_nominal_line_vecnormalize.pkl",
        "best_model.zip",
        "best_model_vecnormalize.pkl",
        "eval/evaluations.npz",
        "run.yml",
        "checkpoints/ppo_nominal_line_1024_steps.zip",
        "checkpoints/ppo_nominal_line_vecnormalize_1024_steps.pkl",
    ):
        assert (ppo_run / name).is_file(), name
    assert any((ppo_run / "tb").rglob("events.out.tfevents.*"))
    assert len(list((ppo_run / "monitor").glob("*.monitor.csv"))) == 2
    summary = yaml.safe_load((ppo_run / "run.yml").read_text())
    assert summary["total_timesteps"] == 2048 and summary["steps_per_second"] > 0
    assert summary["env_kwargs"] == {"task": "line"} and summary["n_envs"] == 2


def test_sidecar_says_how_to_replay_the_agent(ppo_run):
    sidecar = read_sidecar(ppo_run / "ppo_nominal_line.yml")
    assert list(sidecar)[:9] == list(SIDECAR_KEYS)
    assert sidecar["algo"] == "ppo" and sidecar["env_id"] == NOMINAL and sidecar["env_kwargs"] == {"task": "line"}
    assert sidecar["vecnormalize"] == "ppo_nominal_line_vecnormalize.pkl" and sidecar["wrapper"] is None
    assert sidecar["from_scratch"] is True and sidecar["timesteps"] == 2048 and sidecar["seed"] == 0
    assert 0 < sidecar["wall_time_s"] < 600


def test_evaluations_log_a_learning_curve_of_physical_metrics(ppo_run):
    from rollbot_gym.training.callbacks import CURVE_METRICS, read_curve

    curve = read_curve(ppo_run / "eval" / "metrics.csv")
    assert list(curve["timesteps"]) == [1024, 2048] and set(CURVE_METRICS) <= set(curve)
    assert np.all(curve["episodes"] == 1)
    # Each evaluation re-seeds its env: the same episode, so the same reference and start, each time.
    assert np.all((curve["tracking_rms"] > 0) & (curve["tracking_rms"] <= curve["tracking_max"]))
    assert np.all(curve["energy_per_m"] > 0) and set(curve["success"]) <= {0.0, 1.0}
    evaluations = np.load(ppo_run / "eval" / "evaluations.npz")
    np.testing.assert_allclose(curve["return"], evaluations["results"].mean(axis=1), rtol=1e-5)


def test_saved_agent_loads_with_frozen_stats_and_acts_deterministically(ppo_run):
    env = gym.make(NOMINAL, task="line")
    policy = load_policy(f"sb3:{ppo_run}/ppo_{{robot}}_{{task}}.zip", env)
    assert policy.normalizer is not None and not policy.normalizer.training
    assert policy.normalizer.obs_rms.count > 2048  # the statistics of the training steps
    obs, _ = env.reset(seed=0)
    first, _ = policy.predict(obs)
    second, _ = policy.predict(obs)
    assert first.shape == env.action_space.shape and np.array_equal(first, second)
    assert env.action_space.contains(first.astype(np.float32))
    env.close()


def test_exported_agent_is_what_the_ppo_alias_loads(ppo_run, monkeypatch):
    exported = ppo_run / "project" / AGENTS_DIR
    assert sorted(p.name for p in exported.iterdir()) == [
        "ppo_nominal_line.yml",
        "ppo_nominal_line.zip",
        "ppo_nominal_line_curve.csv",
        "ppo_nominal_line_vecnormalize.pkl",
    ]
    monkeypatch.chdir(ppo_run / "project")  # the alias reads baselines/agents/ of the working directory
    policy = load_policy("ppo", gym.make(NOMINAL, task="line"))
    assert policy.normalizer is not None
    with pytest.raises(PolicyUnavailable, match="ppo_nominal_goal.zip"):
        load_policy("ppo", gym.make(NOMINAL, task="goal"))


def test_resume_refuses_another_algorithm(ppo_run):
    with pytest.raises(ValueError, match="saved by PPO, not sac"):
        run.check_resume(ppo_run / "ppo_nominal_line.zip", "sac")


def test_resume_continues_model_and_stats(ppo_run, tmp_path):
    model = ppo_run / "ppo_nominal_line.zip"
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            NOMINAL,
            "--conf",
            str(write_conf(tmp_path, TINY_PPO)),
            "--out",
            str(tmp_path),
            "--resume",
            str(model),
            "--timesteps",
            "512",
            *QUIET,
        ]
    )
    summary = yaml.safe_load((tmp_path / "run.yml").read_text())
    assert summary["resumed_from"] == str(model)
    assert summary["total_timesteps"] >= 2048 + 512  # counted on from the saved model
    old = load_policy(f"sb3:{model}", gym.make(NOMINAL)).normalizer.obs_rms.count
    new = load_policy(f"sb3:{tmp_path}/ppo_nominal_line.zip", gym.make(NOMINAL)).normalizer.obs_rms.count
    assert new > old


def test_hyperparams_override_the_file_and_change_a_resumed_model(ppo_run, tmp_path):
    """rl-zoo3's --hyperparams: a new run takes them over the file; a resume applies only those it
    names (here the learning rate and epochs) and refuses what the saved networks fix."""
    model = ppo_run / "ppo_nominal_line.zip"
    conf = str(write_conf(tmp_path, TINY_PPO))
    # The file now names other networks: a resume keeps the saved ones, and its sidecar says so.
    edited = {NOMINAL: {**TINY_PPO[NOMINAL], "policy_kwargs": "dict(net_arch=[8])"}}
    resumed_out = tmp_path / "resumed"
    resumed_out.mkdir()
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            NOMINAL,
            "--conf",
            str(write_conf(resumed_out, edited)),
            "--out",
            str(resumed_out),
            "--resume",
            str(model),
            "--timesteps",
            "256",
            "--hyperparams",
            "learning_rate=1e-5",
            "n_epochs=4",
            *QUIET,
        ]
    )
    resumed = PPO.load(resumed_out / "ppo_nominal_line.zip")
    assert resumed.learning_rate == 1e-5 and resumed.n_epochs == 4
    assert PPO.load(model).learning_rate != 1e-5
    recorded = read_sidecar(resumed_out / "ppo_nominal_line.yml")["hyperparameters"]
    assert recorded == {
        **read_sidecar(ppo_run / "ppo_nominal_line.yml")["hyperparameters"],
        "learning_rate": 1e-5,
        "n_epochs": 4,
    }
    assert recorded["policy_kwargs"] == TINY_PPO[NOMINAL]["policy_kwargs"]
    with pytest.raises(ValueError, match="policy_kwargs: fixed by the model being resumed"):
        train.main(
            [
                "--algo",
                "ppo",
                "--env-id",
                NOMINAL,
                "--conf",
                conf,
                "--out",
                str(tmp_path),
                "--resume",
                str(model),
                "--hyperparams",
                "policy_kwargs=dict(net_arch=[8])",
                *QUIET,
            ]
        )
    fresh = tmp_path / "fresh"
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            NOMINAL,
            "--conf",
            conf,
            "--out",
            str(fresh),
            "--timesteps",
            "256",
            "--hyperparams",
            "n_epochs=3",
            *QUIET,
        ]
    )
    assert PPO.load(fresh / "ppo_nominal_line.zip").n_epochs == 3
    assert yaml.safe_load((fresh / "run.yml").read_text())["hyperparameters"]["n_epochs"] == 3


def test_a_training_only_vec_env_wrapper_wraps_training_and_is_recorded(tmp_path):
    """rl-zoo3's vec_env_wrapper (here the holding cost): the training envs get it under VecNormalize,
    the evaluation env a layer that changes nothing, the sidecar records it, a resume takes it again,
    and --name renames the agent's files."""
    entry = "vec_env_wrapper=[{rollbot_gym.training.shaping.VecHoldingCost: {weight: 10.0}}]"
    conf = str(write_conf(tmp_path, {VSS: TINY_PPO[NOMINAL]}))
    out = tmp_path / "held"
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            VSS,
            "--env-kwargs",
            "spring_stiffness=200.0",
            "--conf",
            conf,
            "--out",
            str(out),
            "--eval-freq",
            "1024",
            "--timesteps",
            "1024",
            "--name",
            "ppo_vss200_line",
            "--hyperparams",
            entry,
            *BATCHED_QUIET,
        ]
    )
    sidecar = read_sidecar(out / "ppo_vss200_line.yml")
    assert sidecar["vec_env_wrapper"] == {
        "class": "rollbot_gym.training.shaping.VecHoldingCost",
        "kwargs": {"weight": 10.0},
    }
    assert sidecar["vecnormalize"] == "ppo_vss200_line_vecnormalize.pkl" and sidecar["from_scratch"]
    assert (out / "eval" / "metrics.csv").is_file()
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            VSS,
            "--env-kwargs",
            "spring_stiffness=200.0",
            "--conf",
            conf,
            "--out",
            str(out),
            "--timesteps",
            "256",
            "--name",
            "ppo_vss200_line",
            "--resume",
            str(out / "ppo_vss200_line.zip"),
            "--hyperparams",
            entry,
            *BATCHED_QUIET,
        ]
    )
    assert read_sidecar(out / "ppo_vss200_line.yml")["timesteps"] > sidecar["timesteps"]
    section = {
        "n_timesteps": 1,
        "normalize": True,
        "vec_env_wrapper": [{"rollbot_gym.training.shaping.VecHoldingCost": {"weight": 10.0}}],
    }
    experiment = Experiment(
        VSS, hyperparams=section, env_kwargs={"spring_stiffness": 200.0}, n_envs=2, vec_env="batched"
    )
    env = envs.training_envs(experiment.resolve(), 0)
    evaluation = envs.eval_envs(
        VSS,
        0,
        {"spring_stiffness": 200.0},
        True,
        None,
        "batched",
        [{"rollbot_gym.training.shaping.VecHoldingCost": {"weight": 10.0}}],
    )
    assert isinstance(env.venv, VecHoldingCost) and isinstance(evaluation.venv, envs.PassThrough)
    env.close()
    evaluation.close()


def test_subprocess_envs_step():
    venv = envs.make_envs(NOMINAL, 2, seed=0, env_kwargs={"task": "goal"}, vec_env="subproc")
    try:
        assert isinstance(venv, SubprocVecEnv) and venv.num_envs == 2
        obs = venv.reset()
        for _ in range(3):
            obs, reward, done, info = venv.step(np.zeros((2,) + venv.action_space.shape))
        assert obs.shape == (2,) + venv.observation_space.shape and np.isfinite(obs).all()
        assert reward.shape == (2,) and not done.any() and "tracking_error" in info[0]
    finally:
        venv.close()


def test_batched_envs_match_dummy_copies_and_train(tmp_path):
    """``--vec-env batched`` gives what ``make_vec_env`` copies give (seeds, TimeLimit, numbers)."""
    kwargs = {"task": "goal"}
    batched = envs.make_envs(NOMINAL, 3, seed=5, env_kwargs=kwargs, vec_env="batched", monitor_dir=tmp_path / "m")
    dummy = envs.make_envs(NOMINAL, 3, seed=5, env_kwargs=kwargs, vec_env="dummy")
    np.testing.assert_allclose(batched.reset(), dummy.reset(), atol=1e-12)
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 3) + batched.action_space.shape)
    for action in actions:
        obs, reward, done, info = batched.step(action)
        expected_obs, expected_reward, expected_done, expected_info = dummy.step(action)
        np.testing.assert_allclose(obs, expected_obs, atol=1e-9)
        np.testing.assert_allclose(reward, expected_reward, rtol=1e-6)  # SB3 hands rewards as float32
        assert info[1]["energy"] == pytest.approx(expected_info[1]["energy"], abs=1e-12)
    with pytest.raises(ValueError, match="env_wrapper"):  # of the single env's wrappers only the residual has a twin
        envs.make_envs(NOMINAL, 2, 0, kwargs, vec_env="batched", env_wrapper="gymnasium.wrappers.ClipAction")
    # The residual on the controller runs as its VecEnv twin, with the single-robot wrapper's numbers.
    residual = [{"rollbot_gym.agents.residual.ResidualOnController": {"mass_scale": 0.1, "tuning": "adaptive"}}]
    batched = envs.make_envs(NOMINAL, 3, seed=5, env_kwargs={}, vec_env="batched", env_wrapper=residual)
    dummy = envs.make_envs(NOMINAL, 3, seed=5, env_kwargs={}, vec_env="dummy", env_wrapper=residual)
    np.testing.assert_allclose(batched.reset(), dummy.reset(), atol=1e-12)
    for action in actions:
        obs, reward, done, info = batched.step(action)
        expected_obs, expected_reward, expected_done, _ = dummy.step(action)
        np.testing.assert_allclose(obs, expected_obs, atol=1e-9)
        np.testing.assert_allclose(reward, expected_reward, rtol=1e-6)
    out = tmp_path / "run"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        done = run.train(
            Experiment(
                NOMINAL,
                algo="ppo",
                hyperparams=write_conf(tmp_path, TINY_PPO),
                out=out,
                n_timesteps=1024,
                eval_freq=512,
                vec_env="batched",
                n_envs=4,
                eval_episodes=1,
            )
        )
    summary = done.summary
    # Each env is monitored once: the eval env's VecMonitor stands alone, with no Monitor under it.
    assert not [w for w in caught if "already wrapped with a Monitor" in str(w.message)]
    assert summary["steps_this_run"] >= 1024 and (out / "ppo_nominal_line.zip").is_file()
    assert (out / "monitor" / "batched.monitor.csv").is_file()
    # Evaluated on the way (the eval env mirrors the VecMonitor for SB3's stats sync), and replayable.
    evaluations = summary["steps_this_run"] // 512  # every 512 steps; one rollout is 4 x 512 steps
    assert len((out / "eval" / "metrics.csv").read_text().splitlines()) == 1 + evaluations
    sidecar = read_sidecar(out / "ppo_nominal_line.yml")
    assert (
        sidecar["vec_env"] == "batched" and sidecar["n_envs"] == 4 and sidecar["curve"] == "ppo_nominal_line_curve.csv"
    )
    assert done.sidecar == sidecar and done.sidecar_path == out / "ppo_nominal_line.yml" and not done.interrupted
    assert done.curve_path == out / "ppo_nominal_line_curve.csv" and len(done.curve["timesteps"]) == evaluations


@pytest.mark.parametrize("vec_env", ["dummy", "batched"])
def test_the_eval_env_is_monitored_once_and_mirrors_the_training_wrappers(vec_env):
    from stable_baselines3.common.monitor import Monitor

    venv = envs.eval_envs(NOMINAL, 0, {"task": "line"}, normalize=True, vec_env=vec_env)
    try:
        assert isinstance(venv, VecNormalize) and not venv.training
        assert isinstance(venv.venv, VecMonitor) is (vec_env == "batched")
        assert venv.env_is_wrapped(Monitor) == [vec_env != "batched"]
    finally:
        venv.close()


def test_sac_smoke(tmp_path):
    train.main(
        [
            "--algo",
            "sac",
            "--env-id",
            NOMINAL,
            "--conf",
            str(write_conf(tmp_path, TINY_SAC)),
            "--out",
            str(tmp_path),
            "--eval-freq",
            "100000",
            *QUIET,
        ]
    )
    env = gym.make(NOMINAL)
    policy = load_policy(f"sb3:{tmp_path}/sac_nominal_line.zip", env)
    assert type(policy.model).__name__ == "SAC"
    action, _ = policy.predict(env.reset(seed=1)[0])
    assert env.action_space.contains(action.astype(np.float32))


@pytest.mark.parametrize("algo", hyperparams.TRAINED_SB3_ALGOS)
def test_hyperparameter_files_build_a_model_for_every_env(algo):
    for env_id in rollbot_gym.ENV_IDS:
        hyper = hyperparams.parse_section(hyperparams.read_section(hyperparams.hyperparameter_file(algo), env_id))
        venv = envs.make_envs(env_id, 1, seed=0, env_kwargs=hyper.env_kwargs, vec_env="dummy")
        model = hyperparams.algorithm(algo)(env=venv, device="cpu", **hyper.algo_kwargs)
        assert model.observation_space.shape == venv.observation_space.shape
        assert hyper.n_timesteps > 0 and hyper.n_envs >= 1 and hyper.normalize is not None
        venv.close()


def test_hyperparameter_parsing_follows_rl_zoo3():
    hyper = hyperparams.parse_section(
        {
            "n_timesteps": 1e3,
            "policy": "MlpPolicy",
            "normalize": "dict(norm_reward=False)",
            "gamma": 0.98,
            "learning_rate": "lin_0.001",
            "train_freq": [1, "episode"],
            "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.ReLU)",
            "env_kwargs": {"task": "goal"},
        }
    )
    assert hyper.n_timesteps == 1000 and hyper.n_envs == 1 and hyper.env_kwargs == {"task": "goal"}
    assert hyper.normalize == {"norm_reward": False, "gamma": 0.98}
    assert hyper.algo_kwargs["learning_rate"](0.5) == pytest.approx(0.0005)
    assert hyper.algo_kwargs["train_freq"] == (1, "episode")
    assert hyper.algo_kwargs["policy_kwargs"]["activation_fn"].__name__ == "ReLU"
    assert parse_env_kwargs(["energy_weight=5", "energy_model=positive_work"]) == {
        "energy_weight": 5,
        "energy_model": "positive_work",
    }
    assert envs.importable_env_id(NOMINAL) == "rollbot_gym:" + NOMINAL
    assert envs.run_name("sac", "rollbot_gym:rollbot_gym/RollbotVSS-v1", "goal") == "sac_vss_goal"
    assert envs.run_name("ppo", "rollbot_gym/RollbotVSSLocking-v1", "line", residual=True) == (
        "ppo_residual_vsslocking_line"
    )


# -- policies and metrics ------------------------------------------------------------------------------
def test_policy_specs():
    ppo, random = PolicySpec.parse("ppo"), PolicySpec.parse("random:3")
    assert (ppo.kind, ppo.argument) == ("sb3", "baselines/agents/ppo_{robot}_{task}.zip")
    assert (random.kind, random.argument) == ("random", "3")
    with pytest.raises(ValueError, match="unknown policy"):
        PolicySpec.parse("nonsense:x")
    assert PolicySpec.parse("sb3:a/b/sac_{robot}_{task}.zip").label == "sac"
    assert PolicySpec.parse("controller").label == "controller"
    assert unique_labels([PolicySpec.parse("ppo"), PolicySpec.parse("sb3:x/ppo_{robot}_{task}.zip")]) == {
        "ppo": "ppo",
        "sb3:x/ppo_{robot}_{task}.zip": "sb3:x/ppo_{robot}_{task}.zip",
    }
    assert vecnormalize_path("a/ppo_vss_line.zip") == Path("a/ppo_vss_line_vecnormalize.pkl")
    assert vecnormalize_path("c/ppo_vss_line_2048_steps.zip") == Path("c/ppo_vss_line_vecnormalize_2048_steps.pkl")
    with pytest.raises(PolicyUnavailable, match="no agent file"):
        load_policy("sb3:/nonexistent/ppo_{robot}_{task}.zip", gym.make(NOMINAL))
    assert parse_seeds(["0..3", "7"]) == [0, 1, 2, 3, 7] and seed_text([2, 3, 4]) == "2..4"


def test_episode_metrics_on_a_made_up_episode():
    episode = Episode(seed=0, total_mass=10.0, gravity=10.0, energy_model="electrical")
    episode.positions = [np.array([0.0, 0.0]), np.array([3.0, 4.0]), np.array([3.0, 4.0])]  # 5 m, then still
    episode.references = [np.zeros(2), np.array([2.0, 0.0]), np.array([2.0, 0.0])]  # a 2 m path
    episode.rewards = [1.0, 2.0]
    step = {
        "work_positive": 2.0,
        "joule_loss": 3.0,
        "work_net": -1.0,
        "energy": 5.0,
        "is_success": False,
        "actuator_force": np.array([1.0, -7.0]),
    }
    episode.infos = [{**step, "tracking_error": 0.3}, {**step, "tracking_error": 0.4, "is_success": True}]
    m = episode_metrics(episode)
    assert m["success"] == 1.0 and m["length"] == 2 and m["return"] == 3.0 and m["distance"] == 5.0
    assert m["tracking_rms"] == pytest.approx(np.sqrt((0.09 + 0.16) / 2)) and m["tracking_max"] == 0.4
    assert m["tracking_max_path"] == pytest.approx(0.2)
    assert m["energy"] == 10.0 and m["energy_per_m"] == 2.0 and m["work_net_per_m"] == -0.4
    assert m["peak_force"] == 7.0 and m["cost_of_transport"] == pytest.approx(10.0 / (10 * 10 * 5))
    stats = aggregate([m, {**m, "distance": 7.0}])
    assert stats["distance"] == {"mean": 6.0, "std": 1.0, "max": 7.0}


def test_every_policy_faces_the_same_episode():
    env = gym.make(NOMINAL, task="line")
    a = run_episode(env, RandomPolicy(env.action_space, seed=1), seed=5)
    b = run_episode(env, RandomPolicy(env.action_space, seed=2), seed=5)
    n = min(len(a.references), len(b.references))
    np.testing.assert_array_equal(a.reference_path[:n], b.reference_path[:n])
    np.testing.assert_array_equal(a.path[0], b.path[0])
    assert not np.array_equal(a.path[-1], b.path[-1])  # different actions, different paths
    env.close()


# -- benchmark -----------------------------------------------------------------------------------------
def test_benchmark_writes_table_csv_json_plots_and_readme(ppo_run, tmp_path):
    agent = f"sb3:{ppo_run}/ppo_{{robot}}_{{task}}.zip"
    readme = tmp_path / "README.md"
    start, end = markers("benchmark")
    readme.write_text(f"# Title\n\nbefore\n{start}\nold table\n{end}\nafter\n")
    out = tmp_path / "bench"
    assert (
        benchmark_cli.main(
            [
                "--policies",
                "random",
                agent,
                "sb3:/nowhere/x.zip",
                "--agents",
                "--robots",
                "nominal",
                "--tasks",
                "line",
                "--seeds",
                "0..1",
                "--out",
                str(out),
                "--readme",
                str(readme),
            ]
        )
        == 0
    )

    table = (out / "table.md").read_text()
    assert "`RollbotNominal-v1` (nominal robot, line task):\n\n| policy | success |" in table
    assert "| `random` |" in table and "| `ppo` |" in table and "no agent file /nowhere/x.zip" in table
    text = readme.read_text()
    assert text.startswith("# Title\n\nbefore\n") and text.endswith(f"{end}\nafter\n")
    assert "old table" not in text and table in text

    with open(out / "results.csv") as file:
        rows = list(csv.DictReader(file))
    # The home schedule (the controller's bases at home, the only one the nominal robot has) beside them.
    assert [r["policy"] for r in rows] == ["random", "ppo", "controller:adaptive,home"]
    assert all(r["episodes"] == "2" for r in rows) and {r["best_schedule"] for r in rows} == {
        "controller:adaptive,home"
    }
    with open(out / "episodes.csv") as file:
        episodes = list(csv.DictReader(file))
    assert [(e["policy"], e["seed"]) for e in episodes] == [
        ("random", "0"),
        ("random", "1"),
        ("ppo", "0"),
        ("ppo", "1"),
        ("controller:adaptive,home", "0"),
        ("controller:adaptive,home", "1"),
    ]

    document = json.loads((out / "results.json").read_text())
    assert document["settings"]["seeds"] == [0, 1] and len(document["skipped"]) == 1
    for row in document["results"]:
        for m in row["episodes"]:
            assert m["success"] in (0.0, 1.0) and m["distance"] > 0 and m["length"] > 0
            assert 0 <= m["tracking_rms"] <= m["tracking_max"]
            for measure in ("work_positive", "joule_loss", "energy"):
                assert m[measure] >= 0 and m[f"{measure}_per_m"] >= 0
            assert m["energy"] >= m["work_positive"] - 1e-9  # electrical = positive work + copper loss, clipped
            assert m["cost_of_transport"] >= 0 and 0 < m["peak_force"] <= 50.0 + 1e-6
        assert set(row["summary"]) >= {f"{measure}_per_m" for measure in ENERGY_MEASURES}
    for name in ("trajectory_line.png", "energy_per_metre.png", "pareto_nominal.png"):
        assert (out / name).stat().st_size > 1000


def test_benchmark_scores_the_controller():
    try:
        from rollbot_gym.control.controllers import ComShiftController  # noqa: F401  (only whether it imports)
    except ImportError as exc:
        pytest.skip(f"rollbot_gym.control.controllers does not import: {exc}")
    results = benchmark.benchmark(["controller"], robots=["nominal"], tasks=["line"], seeds=[0], schedules=False)
    assert not results.skipped and len(results) == 1
    metrics = results[0].metrics[0]
    # The controller tracks the line (0.7 mm at most; a policy of zeros stays put, 0.95 m off the goal)
    assert metrics["success"] == 1.0 and metrics["tracking_max"] < 0.005 and metrics["final_error"] < 0.01
    assert metrics["distance"] > 0.5 and 0 < metrics["energy_per_m"] < 100.0


def test_controller_specs_choose_tuning_and_spring_bases():
    from rollbot_gym.agents.errors import PolicyUnavailable
    from rollbot_gym.agents.spec import load_policy

    vss = gym.make("rollbot_gym/RollbotVSS-v1", spring_stiffness=200.0)
    policy = load_policy("controller:report,share", vss)
    assert policy.tuning.kp == 1.0 and policy.spring_bases == "share"
    assert load_policy("controller", vss).spring_bases == "share"  # the default for 200 N/m direct drives
    assert load_policy("controller", vss).tuning_name == "adaptive"
    with pytest.raises(PolicyUnavailable, match="share"):
        load_policy("controller:improved,share", gym.make("rollbot_gym/RollbotNominal-v1"))


# -- learning as a residual on the controller ------------------------------------------------------------
def test_a_zero_residual_is_the_controller():
    from rollbot_gym.agents.residual import ResidualOnController
    from rollbot_gym.control.controllers import ComShiftController

    plain, wrapped = gym.make("rollbot_gym/RollbotVSS-v1"), ResidualOnController(gym.make("rollbot_gym/RollbotVSS-v1"))
    controller = ComShiftController(plain, "improved")  # the residual wrapper's tuning
    obs, _ = plain.reset(seed=4)
    wrapped_obs, _ = wrapped.reset(seed=4)
    for _ in range(30):
        obs, reward, *_ = plain.step(controller.predict(obs)[0])
        wrapped_obs, wrapped_reward, *_ = wrapped.step(np.zeros(8))
    np.testing.assert_array_equal(wrapped_obs, obs)
    assert wrapped_reward == reward
    with pytest.raises(ValueError, match="shape"):
        wrapped.step(np.zeros(4))


def test_env_wrapper_entries_in_rl_zoo3_forms():
    from rollbot_gym.agents.residual import ResidualOnController
    from rollbot_gym.agents.wrapping import env_wrappers

    name = "rollbot_gym.agents.residual.ResidualOnController"
    assert env_wrappers(name) == [(ResidualOnController, {})]
    assert env_wrappers([{name: {"mass_scale": 0.2}}]) == [(ResidualOnController, {"mass_scale": 0.2})]


def test_residual_agent_trains_saves_its_wrapper_and_replays_on_the_bare_env(tmp_path):
    from rollbot_gym.agents.residual import ResidualPolicy

    sections = {
        NOMINAL: {
            **TINY_PPO[NOMINAL],
            "env_wrapper": [{"rollbot_gym.agents.residual.ResidualOnController": {"mass_scale": 0.05}}],
        }
    }
    conf = write_conf(tmp_path, sections)
    train.main(
        [
            "--algo",
            "ppo",
            "--env-id",
            NOMINAL,
            "--task",
            "line",
            "--conf",
            str(conf),
            "--out",
            str(tmp_path),
            "--eval-freq",
            "100000",
            *QUIET,
        ]
    )
    model = tmp_path / "ppo_residual_nominal_line.zip"
    sidecar = read_sidecar(sidecar_path(model))
    assert sidecar["wrapper"] == {
        "class": "rollbot_gym.agents.residual.ResidualOnController",
        "kwargs": {"mass_scale": 0.05},
    }
    assert sidecar["from_scratch"] is False
    env = gym.make(NOMINAL)
    policy = load_policy(f"sb3:{model}", env)
    assert isinstance(policy, ResidualPolicy) and policy.wrapper.scale[0] == 0.05
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (4,) and np.all(np.abs(action) <= 1)


# -- shipped agents ------------------------------------------------------------------------------------
AGENTS = ROOT / AGENTS_DIR
SHIPPED = benchmark.shipped_agents(AGENTS)
# The agents that baselines/README.md reports as solving their task (success on at least 90 % of the
# benchmark's lines, 80 % of its velocity episodes): every shipped one.
SOLVING = {
    "ppo_nominal_line",
    "ppo_spring_line",
    "ppo_vss_line",
    "sac_vss_line",
    "ppo_nominal_velocity",
    "ppo_residual_vss_line",
    "ppo_vsslocking_line",
    "ppo_vss200_line",
    "ppo_vsslocking_v2_line",
    "sbx-ppo_vsslocking_v2_line",
    "ppo_residual_nominalterrain_line",
    "ppo_residual_vsslockingterrain_line",
}
# The agents that learned to use the springs, and the most energy per metre each may spend on the
# benchmark's first line, as a fraction of the controller's with its bases at home on the same env
# and episode. On that line the 400 N/m and 200 N/m agents spend 0.30 x and 0.53 x; the two 1600 N/m
# agents 0.055 x and 0.061 x, because with its bases at home the controller fights the stiff springs
# (97.5 J/m). An agent that ignores its springs spends about 1 x.
SPRING_AGENTS = {
    "ppo_vsslocking_line": 0.35,
    "ppo_vss200_line": 0.7,
    "ppo_vsslocking_v2_line": 0.1,
    "sbx-ppo_vsslocking_v2_line": 0.1,
}


@pytest.mark.parametrize("agent", SHIPPED, ids=[str(a.relative_to(AGENTS)) for a in SHIPPED])
def test_every_shipped_agent_replays_from_its_sidecar_alone(agent):
    env, policy = load_agent(sidecar_path(agent))
    episode = run_episode(env, policy, seed=0)  # the benchmark's first seed, never a training seed
    metrics = episode_metrics(episode)
    assert "physics_error" not in episode.infos[-1] and metrics["length"] == env.unwrapped.task.horizon_steps
    assert np.isfinite(metrics["tracking_rms"]) and metrics["energy_per_m"] > 0
    if agent.stem in SOLVING:
        assert metrics["success"] == 1.0, metrics
    env.close()


def test_the_solving_agents_are_shipped():
    assert SOLVING <= {agent.stem for agent in SHIPPED}


@pytest.mark.parametrize("stem", sorted(SPRING_AGENTS))
def test_the_spring_agents_spend_a_fraction_of_the_controllers_energy(stem):
    """Replayed from its sidecar on the benchmark's first line, beside the controller with its bases
    at home on the same env: the agent passes the 1 cm test and spends the fraction it should."""
    env, policy = load_agent(AGENTS / f"{stem}.yml")
    agent = episode_metrics(run_episode(env, policy, seed=0))
    controller = episode_metrics(run_episode(env, ComShiftController(env, "improved", spring_bases="home"), seed=0))
    assert agent["success"] == 1.0
    assert agent["energy_per_m"] < SPRING_AGENTS[stem] * controller["energy_per_m"], (agent, controller)
    env.close()


def test_benchmark_scores_an_agent_on_its_own_env_beside_the_controller(ppo_run, tmp_path):
    out = tmp_path / "bench"
    readme = tmp_path / "README.md"
    start, end = markers(benchmark_cli.AGENTS_SECTION)
    readme.write_text("\n".join([*markers(benchmark_cli.README_SECTION), start, "old", end]) + "\n")
    assert (
        benchmark_cli.main(
            [
                "--policies",
                "--agents",
                str(ppo_run / "ppo_nominal_line.zip"),
                "--seeds",
                "3",
                "--out",
                str(out),
                "--readme",
                str(readme),
            ]
        )
        == 0
    )
    with open(out / "results.csv") as file:
        rows = list(csv.DictReader(file))
    # The controller (its bases at home: the nominal robot's only schedule) and the agent, on the agent's env.
    assert [(r["policy"], r["robot"], r["task"], r["env"]) for r in rows] == [
        ("controller", "nominal", "line", "RollbotNominal-v1"),
        ("ppo_nominal_line", "nominal", "line", "RollbotNominal-v1"),
    ]
    with open(out / "episodes.csv") as file:
        episodes = list(csv.DictReader(file))
    assert {e["distance"] for e in episodes} != {episodes[0]["distance"]}  # two policies, two paths
    # The agents section: the sidecar's training beside the scores, against the targets.
    agents = read_section(readme, benchmark_cli.AGENTS_SECTION)
    agent_row = [line for line in agents.splitlines() if line.startswith("| `ppo_nominal_line`")]
    summaries = [
        {m: {"mean": float(r[f"{m}_mean"])} for m in ("success", "tracking_rms", "energy_per_m")} for r in rows
    ]
    targets = targets_met("line", summaries[1], summaries[0])  # checked on its own below
    minutes = read_sidecar(sidecar_path(ppo_run / "ppo_nominal_line.zip"))["wall_time_s"] / 60
    ratio, floor = float(rows[1]["energy_vs_best_schedule"]), float(rows[1]["tracking_max_floor_mean"])
    assert rows[1]["best_schedule"] == "controller:adaptive,home" and ratio == pytest.approx(
        float(rows[1]["energy_per_m_mean"]) / float(rows[0]["energy_per_m_mean"])
    )
    assert agent_row == [  # its training and scores, then its reference controller and the two ratios
        f"| `ppo_nominal_line` | yes | 0.0 M | {minutes:.0f} min | {float(rows[1]['success_mean']):.0%} | "
        f"{float(rows[1]['tracking_rms_mean']) * 1e3:.2f} mm | {float(rows[1]['energy_per_m_mean']):.2f} J/m | "
        f"{targets} |",
        f"| `ppo_nominal_line` | its controller, bases at home | {float(rows[0]['energy_per_m_mean']):.2f} J/m | "
        f"1.1 x | {ratio:.2f} (home) | {floor:.2f} / {float(rows[1]['tracking_max_floor_max']):.2f} |",
    ]


def test_the_targets_of_a_line_agent_and_of_the_other_tasks():
    def summary(success, rms, energy):
        return {"success": {"mean": success}, "tracking_rms": {"mean": rms}, "energy_per_m": {"mean": energy}}

    controller = summary(1.0, 0.0001, 20.0)
    assert targets_met("line", summary(0.9, 0.01, 22.0), controller) == "all met"
    assert targets_met("line", summary(0.85, 0.01, 22.0), controller) == "missed: success"
    assert targets_met("line", summary(0.95, 0.011, 22.1), controller) == "missed: RMS, energy"
    assert targets_met("line", summary(0.2, 0.03, 30.0), controller) == "all missed"
    assert targets_met("velocity", summary(0.8, 0.5, 99.0), controller) == "met (success >= 80%)"
    assert targets_met("goal", summary(0.75, 0.0, 1.0), controller) == "missed (success >= 80%)"
    # An agent on load-carrying springs: the same success and RMS, its own energy ratio.
    assert targets_met("line", summary(0.9, 0.01, 5.0), controller, energy_ratio=0.25) == "all met"
    assert targets_met("line", summary(0.9, 0.01, 5.1), controller, energy_ratio=0.25) == "missed: energy"


def test_agents_on_load_carrying_springs_get_the_spring_targets_and_schedules():
    """Self-locking bases answer to 0.25 x the nominal robot's controller, direct-drive ones to 0.7 x
    their own env's; the report's 7.5 N/m springs carry nothing, and keep the line targets."""
    cases = [
        ({"robot": "vss", "spring_stiffness": 400.0, "base_drive": "self_locking"}, "self_locking"),
        ({"robot": "vss", "spring_stiffness": 200.0}, "direct"),
        ({"robot": "vss"}, None),
        ({"robot": "spring", "spring_stiffness": 400.0}, None),
        ({}, None),
    ]
    for kwargs, drive in cases:
        with gym.make("rollbot_gym/RollbotNominal-v1", **kwargs) as env:
            assert benchmark_targets.carrying_drive(env) == drive, kwargs
    assert benchmark_targets.SPRING_TARGETS == {"self_locking": ("nominal", 0.25), "direct": (None, 0.7)}
    assert benchmark.SCHEDULES == (
        "controller:adaptive,home",
        "controller:adaptive,share",
        "controller:adaptive,support",
        "controller:adaptive,support,0.9",
    )  # scored on every env that has them


def test_an_agent_refuses_a_robot_or_task_it_was_not_trained_on(ppo_run):
    with pytest.raises(PolicyUnavailable, match="trained on robot/task nominal/line, not nominal/goal"):
        load_policy(f"sb3:{ppo_run}/ppo_nominal_line.zip", gym.make(NOMINAL, task="goal"))


@pytest.mark.parametrize("vec_env", ["dummy", "batched"])
def test_evaluation_episodes_replays_an_evaluation_played_in_several_envs(vec_env):
    from stable_baselines3.common.evaluation import evaluate_policy

    from rollbot_gym.agents.episodes import evaluation_episodes

    class ZeroAction:  # the zero action for one observation or a batch of them
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(np.shape(observation)[:-1] + (4,), dtype=np.float32), state

    kwargs = {"task": "goal", "max_episode_steps": 20}  # short episodes: gym.make's time limit
    venv = envs.eval_envs(NOMINAL, 3, kwargs, normalize=False, vec_env=vec_env, n_envs=3)
    recorded = []
    policy = ZeroAction()
    venv.seed(3 + EVAL_SEED_OFFSET)  # as MetricsEvalCallback seeds each evaluation
    evaluate_policy(
        policy,
        venv,
        n_eval_episodes=5,
        deterministic=True,
        callback=lambda local, _: recorded.append(local["info"]["episode_metrics"]) if local["done"] else None,
    )
    venv.close()
    env = gym.make(NOMINAL, **kwargs)
    replayed = [episode_metrics(e) for e in evaluation_episodes(env, policy, 3 + EVAL_SEED_OFFSET, 5, envs=3)]
    assert len(recorded) == len(replayed) == 5

    def key(m):
        return m["energy"]

    np.testing.assert_allclose(sorted(map(key, recorded)), sorted(map(key, replayed)), rtol=1e-9)
    one_env = [episode_metrics(e) for e in evaluation_episodes(env, policy, 3 + EVAL_SEED_OFFSET, 5)]
    assert sorted(map(key, one_env)) != sorted(map(key, replayed))  # other episodes: the seeds differ


def test_train_takes_an_sbx_learner_and_its_agent_replays(tmp_path, in_own_process):
    pytest.importorskip("sbx")
    conf = write_conf(
        tmp_path,
        {
            NOMINAL: {
                "n_timesteps": 256,
                "policy": "MlpPolicy",
                "n_envs": 2,
                "normalize": True,
                "n_steps": 64,
                "batch_size": 64,
                "n_epochs": 1,
                "policy_kwargs": "dict(net_arch=[16, 16], activation_fn=nn.Tanh)",
            }
        },
    )
    in_own_process(f"""
        import gymnasium as gym
        import numpy as np

        from rollbot_gym.cli import train
        from rollbot_gym.agents.spec import load_policy

        train.main(["--algo", "sbx-ppo", "--env-id", {NOMINAL!r}, "--conf", {str(conf)!r}, "--out", {str(tmp_path)!r},
                    "--eval-freq", "128", *{BATCHED_QUIET!r}])
        env = gym.make({NOMINAL!r})
        policy = load_policy("sb3:" + {str(tmp_path / "sbx-ppo_nominal_line.zip")!r}, env)
        assert type(policy.model).__module__.startswith("sbx")
        action, _ = policy.predict(env.reset(seed=1)[0])
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    """)
    sidecar = read_sidecar(tmp_path / "sbx-ppo_nominal_line.yml")
    assert sidecar["algo"] == "sbx-ppo" and "jax" in sidecar["versions"]
