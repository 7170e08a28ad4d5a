"""rollbot_gym as other RL libraries take it, out of the box: TorchRL, skrl, Tianshou and rl-zoo3,
and the README's "Use with other RL libraries" snippets (RLlib's runs in ``tests/training/test_rllib.py``).

The client matrix: ``bash scripts/test_clients.sh`` builds an environment with the versions it was
run with (the ``clients`` extra) and runs this file; each test skips, naming the library, where that
library is absent (the main ``.venv`` has none of the clients; its SB3 runs the SB3 and CleanRL
snippets).

Environments that work in subprocesses are made from ``rollbot_gym:`` IDs, which import the package
in the worker: TorchRL sets multiprocessing's start method to ``spawn``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from readme_snippets import run_python, snippet

import rollbot_gym
from rollbot_gym.envs.vector import RollbotVectorEnv

ROOT = Path(__file__).resolve().parents[2]

REGISTERED = [*rollbot_gym.ALL_ENV_IDS, rollbot_gym.RECOMMENDED_ID]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
BATCHED_MODES = ("SameStep", "Disabled")  # the modes TorchRL takes


def _needs(name: str):
    return pytest.importorskip(name, reason=f"{name} is not installed (bash scripts/test_clients.sh installs it)")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Torch on one thread: on a few shared cores its thread pool makes small networks 20x slower."""
    try:
        import torch
    except ImportError:
        yield
        return
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


# -- TorchRL ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", REGISTERED)
def test_torchrl_makes_every_id(env_id):
    """GymEnv passes ``frameskip``, and drops it when the env refuses it in Python's words."""
    _needs("torchrl")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(f"rollbot_gym:{env_id}")
    assert env._env.unwrapped.frame_skip == 10  # the env's own control step, not TorchRL's
    check_env_specs(env)
    rollout = env.rollout(20)
    assert rollout.batch_size == (20,)
    assert rollout["next", "observation"].shape == (20, *env._env.observation_space.shape)
    assert np.isfinite(rollout["next", "reward"].numpy()).all()
    env.close()


@pytest.mark.parametrize("env_id", REGISTERED)
def test_torchrl_makes_every_id_with_num_envs(env_id):
    """``GymEnv(id, num_envs=4)``: TorchRL's own AsyncVectorEnv of four single envs."""
    _needs("torchrl")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(f"rollbot_gym:{env_id}", num_envs=4)
    try:
        check_env_specs(env)
        rollout = env.rollout(5)
        assert rollout.batch_size == (4, 5)
        assert np.isfinite(rollout["next", "reward"].numpy()).all()
    finally:
        env.close()


@pytest.mark.parametrize("mode", BATCHED_MODES)
@pytest.mark.parametrize("env_id", REGISTERED)
def test_torchrl_wraps_the_batched_env(env_id, mode):
    """The batched env passes TorchRL's checks, and a rollout across episode ends sees each robot's
    last observation as the end of its episode and a fresh one (time_remaining 1) as the next start."""
    _needs("torchrl")
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    venv = gym.make_vec(
        env_id, num_envs=4, vectorization_mode="vector_entry_point", autoreset_mode=mode, max_episode_steps=4
    )
    assert isinstance(venv, RollbotVectorEnv)
    env = GymWrapper(venv)
    check_env_specs(env)
    rollout = env.rollout(10, break_when_any_done=False)
    assert rollout.batch_size == (4, 10)
    remaining = venv.observation_structure["time_remaining"].start
    done = rollout["next", "done"][..., 0].numpy()
    assert done[:, 3].all() and done[:, 7].all() and done.sum() == 8  # every 4th step, for every robot
    ends = rollout["next", "observation"][..., remaining].numpy()
    starts = rollout["observation"][..., remaining].numpy()
    np.testing.assert_array_equal(starts[:, [0, 4, 8]], 1.0)  # each episode starts afresh
    # The last observation of the episode: neither the next one's first nor a fill of zeros.
    assert ((ends[done] > 0.5) & (ends[done] < 1.0)).all()
    np.testing.assert_array_equal(starts[:, 1:][~done[:, :-1]], ends[:, :-1][~done[:, :-1]])


# -- skrl --------------------------------------------------------------------------------------------
def test_skrl_wraps_the_single_and_the_vector_env():
    _needs("skrl")
    import torch
    from skrl.envs.wrappers.torch import wrap_env

    single = wrap_env(gym.make(NOMINAL), wrapper="gymnasium")
    obs, _ = single.reset()
    assert single.num_envs == 1 and obs.shape == (1, 33)
    obs, reward, terminated, truncated, _ = single.step(torch.zeros((1, 4)))
    assert obs.shape == (1, 33) and reward.shape == terminated.shape == truncated.shape == (1, 1)

    batched = wrap_env(gym.make_vec(NOMINAL, num_envs=4, autoreset_mode="SameStep"), wrapper="gymnasium")
    obs, _ = batched.reset()
    assert batched.num_envs == 4 and obs.shape == (4, 33)
    obs, reward, *_ = batched.step(torch.zeros((4, 4)))
    assert obs.shape == (4, 33) and reward.shape == (4, 1)


def test_skrl_ppo_trains_on_the_batched_env(tmp_path):
    """A few hundred steps of skrl's PPO (4 robots x 100 steps, 3 updates): the policy changes."""
    _needs("skrl")
    import torch
    from skrl.agents.torch.ppo import PPO
    from skrl.envs.wrappers.torch import wrap_env
    from skrl.memories.torch import RandomMemory
    from skrl.models.torch import DeterministicMixin, GaussianMixin, Model
    from skrl.trainers.torch import SequentialTrainer

    class Policy(GaussianMixin, Model):
        def __init__(self, observation_space, action_space):
            Model.__init__(self, observation_space=observation_space, action_space=action_space)
            GaussianMixin.__init__(self, clip_actions=True)
            self.net = torch.nn.Sequential(
                torch.nn.Linear(self.num_observations, 32), torch.nn.Tanh(), torch.nn.Linear(32, self.num_actions)
            )
            self.log_std = torch.nn.Parameter(torch.full((self.num_actions,), -1.0))

        def compute(self, inputs, role=""):
            return self.net(inputs["observations"]), {"log_std": self.log_std}

    class Value(DeterministicMixin, Model):
        def __init__(self, observation_space, action_space):
            Model.__init__(self, observation_space=observation_space, action_space=action_space)
            DeterministicMixin.__init__(self)
            self.net = torch.nn.Sequential(
                torch.nn.Linear(self.num_observations, 32), torch.nn.Tanh(), torch.nn.Linear(32, 1)
            )

        def compute(self, inputs, role=""):
            return self.net(inputs["observations"]), {}

    env = wrap_env(
        gym.make_vec(NOMINAL, num_envs=4, autoreset_mode="SameStep", max_episode_steps=40), wrapper="gymnasium"
    )
    models = {
        "policy": Policy(env.observation_space, env.action_space),
        "value": Value(env.observation_space, env.action_space),
    }
    before = [p.detach().clone() for p in models["policy"].parameters()]
    agent = PPO(
        models=models,
        memory=RandomMemory(memory_size=32, num_envs=env.num_envs),
        observation_space=env.observation_space,
        action_space=env.action_space,
        cfg={"rollouts": 32, "learning_epochs": 2, "mini_batches": 2, "experiment": {"directory": str(tmp_path)}},
    )  # its logs and checkpoints, not into ./runs
    trainer_cfg = {"timesteps": 100, "headless": True, "disable_progressbar": True, "close_environment_at_exit": False}
    SequentialTrainer(env=env, agents=agent, cfg=trainer_cfg).train()
    env.close()
    assert any(not torch.equal(a, b.detach()) for a, b in zip(before, models["policy"].parameters(), strict=True))


# -- Tianshou ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("vector", ["DummyVectorEnv", "SubprocVectorEnv"])
def test_tianshou_collects_from_its_vector_envs(vector):
    """A collector's 200 steps through a neural policy, across episode ends (50-step episodes)."""
    _needs("tianshou")
    import torch
    from tianshou import env as tianshou_env
    from tianshou.algorithm.modelfree.reinforce import ProbabilisticActorPolicy
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.utils.net.common import Net
    from tianshou.utils.net.continuous import ContinuousActorProbabilistic

    envs = getattr(tianshou_env, vector)([partial(gym.make, f"rollbot_gym:{NOMINAL}", max_episode_steps=50)] * 2)
    try:
        space = envs.get_env_attr("action_space", 0)[0]
        actor = ContinuousActorProbabilistic(
            preprocess_net=Net(state_shape=33, hidden_sizes=(32,)), action_shape=space.shape
        )
        normal = torch.distributions.Normal
        policy = ProbabilisticActorPolicy(
            actor=actor,
            action_space=space,
            action_scaling=False,
            dist_fn=lambda loc_scale: torch.distributions.Independent(normal(*loc_scale), 1),
        )
        collector = Collector(policy, envs, VectorReplayBuffer(400, len(envs)))
        collector.reset()
        stats = collector.collect(n_step=200)
        assert stats.n_collected_steps >= 200 and stats.n_collected_episodes >= 2
        assert len(collector.buffer) >= 200 and np.isfinite(collector.buffer.rew[: len(collector.buffer)]).all()
    finally:
        envs.close()


# -- rl-zoo3 -------------------------------------------------------------------------------------------
def test_rl_zoo3_trains_from_the_baselines_file(tmp_path):
    """The page's command, run from the repository's root as the page does, logging into a folder of the test's."""
    _needs("rl_zoo3")
    command = snippet("rl-zoo3").replace("\\\n", " ").split("\n", 1)[1].split()
    assert command[:3] == ["python", "-m", "rl_zoo3.train"]
    conf = command[command.index("--conf-file") + 1]
    assert (ROOT / conf).is_file(), f"the page's --conf-file {conf} is not in the repository"
    run = subprocess.run(
        [sys.executable, *command[1:], "--log-folder", str(tmp_path / "logs"), "--seed", "0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )  # torch on one thread, as _one_torch_thread
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert list((tmp_path / "logs" / "ppo").glob("*/*.zip")), "rl-zoo3 saved no model"


# -- the README's snippets -------------------------------------------------------------------------------
def test_readme_sb3_snippet():
    _needs("stable_baselines3")
    assert run_python("SB3")["model"].num_timesteps >= 1_024


def test_readme_cleanrl_snippet():
    namespace = run_python("CleanRL")
    envs = namespace["envs"]
    assert isinstance(envs.unwrapped, RollbotVectorEnv) and namespace["obs"].shape == (8, 33)
    envs.close()


def test_readme_torchrl_snippet():
    _needs("torchrl")
    namespace = run_python("TorchRL")
    assert namespace["rollout"].batch_size == (16, 100)
    namespace["env"].close()


def test_readme_skrl_snippet():
    _needs("skrl")
    namespace = run_python("skrl")
    assert namespace["observations"].shape == (16, 41) and namespace["rewards"].shape == (16, 1)


def test_readme_tianshou_snippet():
    _needs("tianshou")
    namespace = run_python("Tianshou")
    assert namespace["obs"].shape == (2, 41) and np.isfinite(namespace["rew"]).all()
