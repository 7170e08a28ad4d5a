"""The terrain training pieces: the curriculum, the asymmetric critic, the per-robot ground options and
cloning the controller."""

import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

from rollbot_gym.envs.sb3 import RollbotSb3VecEnv
from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.training.asymmetric import AsymmetricActorCriticPolicy
from rollbot_gym.training.cloning import CloningPlan, clone
from rollbot_gym.training.curriculum import TerrainCurriculum
from rollbot_gym.training.experiment import Experiment

TERRAIN = {"robot": "nominal", "timestep": 0.005, "frame_skip": 4, "grade_deg": (0.0, 3.0), "roughness": (0.0, 0.003)}


def test_ground_options_fix_each_robots_next_grounds():
    venv = RollbotVectorEnv(3, **TERRAIN)
    venv.set_ground_options([0, 2], [{"grade_deg": 2.5, "uphill_deg": 10.0, "roughness": 0.0}, {"roughness": 0.002}])
    venv.reset(seed=0)
    assert (venv.grounds[0].grade_deg, venv.grounds[0].uphill_deg, venv.grounds[0].roughness) == (2.5, 10.0, 0.0)
    assert venv.grounds[2].roughness == 0.002 and venv.grounds[1].roughness != 0.002
    venv.reset(seed=0, options={"robot_options": [{"grade_deg": 1.0}, None, None]})  # a reset's own options win
    assert venv.grounds[0].grade_deg == 1.0 and venv.grounds[0].uphill_deg == 10.0
    with pytest.raises(ValueError, match="grade_deg"):
        venv.set_ground_options([1], [{"grade_deg": -1.0}])
    assert venv._ground_options[1] == {}  # a refused call sets nothing


def test_the_curriculum_moves_a_robot_up_on_success_and_down_on_failure():
    venv = VecMonitor(RollbotSb3VecEnv(4, **TERRAIN))
    curriculum = TerrainCurriculum(venv, max_grade_deg=3.0, max_roughness=0.004, levels=4, start_levels=4, seed=1)
    curriculum.reset()
    base = venv.venv.venv
    for i in range(4):  # the first episodes run at the start levels
        expected = curriculum.ground(i)
        assert base.grounds[i].grade_deg == pytest.approx(expected["grade_deg"])
        assert base.grounds[i].roughness == pytest.approx(expected["roughness"])
    assert curriculum.types.tolist() == [0, 1, 0, 1]  # grades and reliefs in turn
    before = curriculum.level.copy()
    _, _, dones, infos = curriculum.step(np.zeros((4, 4)))
    while not dones.any():
        _, _, dones, infos = curriculum.step(np.zeros((4, 4)))  # masses at home: every line fails
    for i in np.flatnonzero(dones):
        assert infos[i]["terrain_level"] == before[i] and not infos[i]["is_success"]
        assert curriculum.level[i] == max(0, before[i] - 1)
        assert base._ground_options[i] == curriculum.ground(i)


def test_the_asymmetric_actor_never_reads_the_privileged_block():
    venv = RollbotSb3VecEnv(4, **TERRAIN, observe_terrain=True)
    model = PPO(AsymmetricActorCriticPolicy, venv, n_steps=16, batch_size=32, n_epochs=1, device="cpu", seed=0)
    model.learn(64)
    obs = venv.reset()
    perturbed = obs.copy()
    perturbed[:, -30:] += np.random.default_rng(0).normal(size=(4, 30))
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], model.predict(perturbed, deterministic=True)[0]
    )
    values = [model.policy.predict_values(th.as_tensor(o, dtype=th.float32)) for o in (obs, perturbed)]
    assert not th.allclose(*values)  # the critic does read it
    with pytest.raises(ValueError, match="privileged"):
        PPO(AsymmetricActorCriticPolicy, venv, policy_kwargs={"privileged": 10_000}, device="cpu")


def test_cloning_fits_the_controller_and_saves_an_agent_that_resumes(tmp_path):
    """Two small DAgger rounds: the student's actions near the controller's on the data, a sidecar that
    says it did not start from scratch, and a model that PPO trains on from."""
    section = {
        "n_timesteps": 1024,
        "policy": "MlpPolicy",
        "n_envs": 8,
        "normalize": True,
        "env_kwargs": {"timestep": 0.005, "frame_skip": 4},
        "n_steps": 16,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": "dict(log_std_init=-3.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))",
    }
    experiment = Experiment(
        "rollbot_gym/RollbotNominalTerrain-v0", hyperparams=section, vec_env="batched", seed=3, out=tmp_path, name="c"
    )
    done = clone(experiment, CloningPlan(rounds=2, steps=40, epochs=5, batch_size=64, value_horizon=20))
    assert [r["round"] for r in done.rounds] == [0, 1] and done.rounds[1]["beta"] == 0.5
    assert done.rounds[-1]["actor_mse"] < done.rounds[0]["actor_mse"] * 2 and done.rounds[-1]["actor_mse"] < 0.05
    assert done.sidecar["from_scratch"] is False and done.sidecar["start"]["cloned_from"] == "controller"
    assert (tmp_path / "c_vecnormalize.pkl").is_file()
    from rollbot_gym.training.run import train

    run = train(
        Experiment(
            "rollbot_gym/RollbotNominalTerrain-v0",
            hyperparams=section,
            vec_env="batched",
            seed=3,
            n_timesteps=128,
            eval_freq=10**9,
            eval_episodes=1,
            out=tmp_path / "ft",
        ),
        resume=done.model_path,
    )
    assert run.sidecar["from_scratch"] is False and run.sidecar["start"]["cloned_from"] == "controller"
    assert run.sidecar["timesteps"] >= 128
