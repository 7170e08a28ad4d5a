"""Training survives interruption: a signal stops a run at the next step and it saves, a killed run
resumes from its newest checkpoint with its wall time, and no save leaves a half-written file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from rollbot_gym.agents.episodes import episode_metrics, run_episode
from rollbot_gym.agents.sb3 import load_agent
from rollbot_gym.agents.sidecar import read_sidecar
from rollbot_gym.cli import train as train_command
from rollbot_gym.training import atomic, interrupt, train
from rollbot_gym.training.experiment import Experiment

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
TINY = {
    NOMINAL: {
        "n_timesteps": 2048,
        "policy": "MlpPolicy",
        "n_envs": 2,
        "normalize": True,
        "n_steps": 256,
        "batch_size": 256,
        "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=[16, 16])",
    }
}
LONG = ["--timesteps", "10000000", "--eval-freq", "10000000", "--eval-episodes", "1", "--no-progress-bar"]


def write_conf(folder: Path) -> Path:
    path = folder / "conf.yml"
    path.write_text(yaml.safe_dump(TINY))
    return path


def default_sigint() -> None:
    """A child's SIGINT as a terminal's process has it: a job started in the background inherits it
    ignored, and Python then never installs its handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture
def python_sigint():
    """The main thread's SIGINT handler as Python installs it, whatever the suite was launched with."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def start_training(folder: Path, *extra: str, start_new_session: bool = False) -> subprocess.Popen:
    """``rollbot-gym train`` in its own process, on a budget it will not finish."""
    command = [
        sys.executable,
        "-m",
        "rollbot_gym",
        "train",
        "--env-id",
        NOMINAL,
        "--conf",
        str(write_conf(folder)),
        "--out",
        str(folder / "run"),
        *LONG,
        *extra,
    ]
    environment = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen(
        command,
        cwd=folder,
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=start_new_session,
        preexec_fn=default_sigint,
    )


def wait_for(process: subprocess.Popen, pattern: str, folder: Path, timeout: float = 300.0) -> Path:
    """The first file matching ``pattern`` under ``folder``, once there (the run is then training)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = sorted(folder.glob(pattern))
        if found:
            return found[0]
        if process.poll() is not None:
            raise AssertionError(f"training ended early ({process.returncode}): {process.communicate()[1][-3000:]}")
        time.sleep(0.2)
    process.kill()
    raise AssertionError(f"no {pattern} under {folder} after {timeout} s")


def finish(process: subprocess.Popen, timeout: float = 300.0) -> tuple[int, str, str]:
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    return process.returncode, out, err


# -- signals -------------------------------------------------------------------------------------------
def test_the_first_signal_sets_the_flag_a_second_stops_at_once_and_the_handlers_come_back(python_sigint):
    def mine(signum, frame):
        return None

    previous = signal.signal(signal.SIGTERM, mine)
    try:
        with interrupt.stop_on_signals() as flag:
            assert not flag and signal.getsignal(signal.SIGTERM) is not mine
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)  # the handler runs between bytecodes of the main thread
            assert flag and flag.signum == signal.SIGTERM and flag.name == "SIGTERM"
            with pytest.raises(interrupt.SecondSignal, match="second SIGINT") as second:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
            assert second.value.signum == signal.SIGINT and isinstance(second.value, KeyboardInterrupt)
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_no_handler_is_installed_off_the_main_thread_or_for_no_signals(python_sigint):
    import threading

    seen = {}

    def body():
        with interrupt.stop_on_signals() as flag:
            seen["handler"] = signal.getsignal(signal.SIGINT)
            seen["flag"] = bool(flag)

    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    assert seen == {"handler": signal.default_int_handler, "flag": False}
    with interrupt.stop_on_signals(()):
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_second_signal_ends_the_command_with_one_line_and_its_status(tmp_path, monkeypatch, capsys):
    def interrupted_twice(*args, **kwargs):
        raise interrupt.SecondSignal(signal.SIGINT)

    monkeypatch.setattr(train_command, "train", interrupted_twice)
    assert train_command.main(["--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rollbot-gym train: stopped at once by a second SIGINT")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_training_which_saves_an_agent_that_plays_and_resumes(tmp_path, signum):
    process = start_training(tmp_path, "--vec-env", "batched")
    wait_for(process, "run/tb/*/events.out.tfevents.*", tmp_path)  # learn() has begun
    process.send_signal(signum)
    status, out, err = finish(process)
    name = signal.Signals(signum).name
    assert status == 128 + signum, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"rollbot-gym train: {name}: stopped at ") and "--resume" in err, err
    run = tmp_path / "run"
    sidecar = read_sidecar(run / "ppo_nominal_line.yml")
    assert sidecar["interrupted"] is True and 0 < sidecar["timesteps"] < 10_000_000 and sidecar["wall_time_s"] > 0
    assert sidecar["vecnormalize"] == "ppo_nominal_line_vecnormalize.pkl"
    assert yaml.safe_load((run / "run.yml").read_text())["interrupted"] is True
    assert not list(run.glob(".*.tmp"))
    if signum != signal.SIGINT:
        return
    env, policy = load_agent(run / "ppo_nominal_line.yml")  # plays as any agent
    metrics = episode_metrics(run_episode(env, policy, seed=0))
    assert metrics["length"] == env.unwrapped.task.horizon_steps and np.isfinite(metrics["tracking_rms"])
    env.close()
    assert (
        train_command.main(
            [
                "--env-id",
                NOMINAL,
                "--conf",
                str(write_conf(tmp_path)),
                "--out",
                str(tmp_path / "resumed"),
                "--resume",
                str(run / "ppo_nominal_line.zip"),
                "--timesteps",
                "256",
                "--vec-env",
                "batched",
                "--eval-freq",
                "10000",
                "--eval-episodes",
                "1",
                "--no-progress-bar",
            ]
        )
        == 0
    )
    resumed = read_sidecar(tmp_path / "resumed" / "ppo_nominal_line.yml")
    assert resumed["timesteps"] >= sidecar["timesteps"] + 256 and "interrupted" not in resumed
    assert resumed["wall_time_s"] >= sidecar["wall_time_s"]


def test_a_ctrl_c_to_the_process_group_stops_subprocess_envs_cleanly(tmp_path):
    """A terminal's Ctrl-C reaches every process of the group: the SubprocVecEnv workers ignore it,
    so the run itself stops at the next step and saves."""
    process = start_training(tmp_path, "--vec-env", "subproc", start_new_session=True)
    wait_for(process, "run/tb/*/events.out.tfevents.*", tmp_path)
    os.killpg(process.pid, signal.SIGINT)  # the new session's group: the run, the forkserver and its workers
    status, out, err = finish(process)
    assert status == 130 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert read_sidecar(tmp_path / "run" / "ppo_nominal_line.yml")["interrupted"] is True


def test_a_killed_run_resumes_from_its_newest_checkpoint_with_the_earlier_wall_time(tmp_path):
    """SIGKILL: nothing is saved at the end, but each checkpoint has its sidecar (the run's ledger,
    written after the model and statistics); the resumed run's sidecar adds its wall time to it."""
    process = start_training(tmp_path, "--vec-env", "dummy", "--checkpoint-freq", "512")
    wait_for(process, "run/checkpoints/ppo_nominal_line_1024_steps.yml", tmp_path)
    process.kill()
    finish(process)
    checkpoints = tmp_path / "run" / "checkpoints"
    ledgers = sorted(checkpoints.glob("*_steps.yml"), key=lambda path: int(path.stem.split("_")[-2]))
    ledger = read_sidecar(ledgers[-1])  # the newest whole checkpoint
    assert ledger["timesteps"] >= 1024 and ledger["wall_time_s"] > 0 and ledger["seed"] == 0
    assert ledger["vecnormalize"] == f"ppo_nominal_line_vecnormalize_{ledger['timesteps']}_steps.pkl"
    model = ledgers[-1].with_suffix(".zip")
    resumed = train(
        Experiment(
            NOMINAL,
            hyperparams=write_conf(tmp_path),
            out=tmp_path / "resumed",
            n_timesteps=512,
            eval_freq=10_000,
            eval_episodes=1,
        ),
        resume=model,
    )
    assert resumed.timesteps == ledger["timesteps"] + 512
    this_run = resumed.summary["wall_seconds"]
    assert resumed.sidecar["wall_time_s"] == pytest.approx(ledger["wall_time_s"] + this_run, abs=0.11)
    env, policy = load_agent(ledgers[-1])  # a checkpoint with its ledger is an agent too
    assert env.action_space.contains(np.asarray(policy.predict(env.reset(seed=1)[0])[0], dtype=np.float32))


# -- atomic files ------------------------------------------------------------------------------------
@pytest.fixture
def tiny_model():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env("Pendulum-v1", n_envs=1, seed=0))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, policy_kwargs={"net_arch": [8]}, device="cpu", seed=0)
    yield model
    venv.close()


def test_a_save_that_fails_part_way_leaves_the_previous_model_and_statistics(tmp_path, tiny_model, monkeypatch):
    import pickle
    import zipfile

    model_path, stats_path = tmp_path / "agent.zip", tmp_path / "agent_vecnormalize.pkl"
    atomic.save_model(tiny_model, model_path)
    atomic.save_vecnormalize(tiny_model.get_vec_normalize_env(), stats_path)
    before = model_path.read_bytes(), stats_path.read_bytes()
    tiny_model.learn(64)  # other weights and statistics to save

    real_writestr = zipfile.ZipFile.writestr

    def fail_after_the_first(self, *args, **kwargs):  # "data" is written, then the save dies
        real_writestr(self, *args, **kwargs)
        raise OSError("disk full")

    monkeypatch.setattr(zipfile.ZipFile, "writestr", fail_after_the_first)
    with pytest.raises(OSError, match="disk full"):
        atomic.save_model(tiny_model, model_path)
    monkeypatch.undo()

    def half_a_pickle(obj, file, *args, **kwargs):
        file.write(pickle.dumps(obj)[:100])
        raise OSError("disk full")

    monkeypatch.setattr(pickle, "dump", half_a_pickle)
    with pytest.raises(OSError, match="disk full"):
        atomic.save_vecnormalize(tiny_model.get_vec_normalize_env(), stats_path)
    monkeypatch.undo()
    assert (model_path.read_bytes(), stats_path.read_bytes()) == before
    assert sorted(path.name for path in tmp_path.iterdir()) == ["agent.zip", "agent_vecnormalize.pkl"]
    atomic.save_model(tiny_model, model_path)  # and a save that completes replaces the file
    assert model_path.read_bytes() != before[0] and zipfile.ZipFile(model_path).testzip() is None


def test_a_process_killed_while_it_writes_a_sidecar_leaves_the_previous_one(tmp_path):
    sidecar = tmp_path / "agent.yml"
    atomic.write_yaml(sidecar, {"timesteps": 1024, "wall_time_s": 1.5})
    assert oct(sidecar.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    code = (
        f"import os, signal\nfrom rollbot_gym.training import atomic\n"
        f"with atomic.replacing({str(sidecar)!r}) as temporary:\n"
        f"    temporary.write_text('timesteps: 20')\n"
        f"    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    killed = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert killed.returncode == -signal.SIGKILL
    assert yaml.safe_load(sidecar.read_text()) == {"timesteps": 1024, "wall_time_s": 1.5}
    left = [path.name for path in tmp_path.iterdir() if path != sidecar]
    assert len(left) == 1 and left[0].startswith(".agent.yml.") and left[0].endswith(".tmp")  # hidden, harmless


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
