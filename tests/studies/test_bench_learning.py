"""``rollbot-gym bench-learning``: it stops at the first evaluation that reaches the threshold, or at
the budget, and writes what it measured. Tiny runs with a scripted success rate: no timing is tested."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import shlex
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from rollbot_gym.agents.sidecar import read_sidecar
from rollbot_gym.cli import bench_learning
from rollbot_gym.seeds import EVAL_SEED_OFFSET
from rollbot_gym.studies import bench_learning as study
from rollbot_gym.tools.readme import markers, read_section
from rollbot_gym.training.callbacks import (
    MetricsEvalCallback,
    OptimumTargets,
    StopOnSuccess,
    StopOnTargets,
    read_curve,
)
from rollbot_gym.training.experiment import Experiment

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
TINY = {
    NOMINAL: {
        "n_timesteps": 2048,
        "policy": "MlpPolicy",
        "n_envs": 4,
        "normalize": True,
        "n_steps": 128,
        "batch_size": 256,
        "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=[16, 16])",
    }
}
# Success of the k-th evaluation of each seed's run: seed 0 reaches 90 % at its third.
SCRIPT = {0: [0.0, 0.5, 0.9, 1.0], 1: [0.0, 0.1, 0.2, 0.3]}


@pytest.fixture
def conf(tmp_path) -> Path:
    path = tmp_path / "conf.yml"
    path.write_text(yaml.safe_dump(TINY))
    return path


def test_a_run_stops_at_the_first_evaluation_that_reaches_the_threshold_or_at_the_budget(conf, tmp_path, monkeypatch):
    real_record = MetricsEvalCallback._record

    def scripted(self):  # the real evaluation's row, with the success this test decides
        real_record(self)
        seed = self.eval_seed - EVAL_SEED_OFFSET
        self.last_metrics["success"] = SCRIPT[seed][len(self.evaluations_timesteps) - 1]

    monkeypatch.setattr(MetricsEvalCallback, "_record", scripted)
    readme = tmp_path / "README.md"
    start, end = markers("learning-time")
    readme.write_text(f"# x\n\n{start}\nold\n{end}\n\nafter\n")
    out = tmp_path / "out"
    argv = [
        "--env-id",
        NOMINAL,
        "--conf",
        str(conf),
        "--seeds",
        "0..1",
        "--eval-freq",
        "512",
        "--eval-episodes",
        "1",
        "--env-seconds",
        "0.2",
        "--out",
        str(out),
        "--readme",
        str(readme),
        "--section",
        "learning-time",
    ]
    assert bench_learning.main(argv) == 0

    with open(out / "results.csv", newline="") as file:
        rows = {int(row["seed"]): row for row in csv.DictReader(file)}
    assert rows[0]["reached"] == "True" and int(rows[0]["steps"]) == 1536 and int(rows[0]["evaluations"]) == 3
    assert rows[1]["reached"] == "False" and int(rows[1]["steps"]) == 2048 and int(rows[1]["evaluations"]) == 4
    for row in rows.values():
        assert float(row["steps_per_s"]) > 0 and float(row["env_steps_per_s"]) > 0 and float(row["cpu_s"]) > 0
        assert 0 <= float(row["eval_s"]) < float(row["wall_s"])
    # The curve of seed 0 ends at its stop; the agent at the stop is saved with its sidecar.
    assert list(read_curve(out / "seed0" / "eval" / "metrics.csv")["timesteps"]) == [512, 1024, 1536]
    assert read_sidecar(out / "seed0" / "ppo_nominal_line.yml")["timesteps"] == 1536
    results = json.loads((out / "results.json").read_text())
    assert results["threshold"] == 0.9 and [run["seed"] for run in results["runs"]] == [0, 1]
    assert results["stop"] == {"rule": "success", "threshold": 0.9}

    text = read_section(readme, "learning-time")
    assert f"Made by `rollbot-gym bench-learning {' '.join(argv)}`" in text
    assert "| 0 | yes | 1.54 k |" in text and "| 1 | no | 2.05 k |" in text
    assert "1 of 2 seeds reached 90% success" in text and "old" not in text
    assert readme.read_text().endswith(f"{end}\n\nafter\n")


def fake_model(num_timesteps: int) -> SimpleNamespace:
    return SimpleNamespace(num_timesteps=num_timesteps, get_env=lambda: None, logger=None)


def test_stop_on_success_judges_its_parents_latest_evaluation():
    parent = MetricsEvalCallback.__new__(MetricsEvalCallback)  # only last_metrics is read
    stop = StopOnSuccess(0.9)
    stop.parent = parent
    for steps, success, keep_going in [
        (100, None, True),
        (200, 0.8, True),
        (300, float("nan"), True),
        (400, 0.9, False),
    ]:
        parent.last_metrics = None if success is None else {"success": success}
        stop.init_callback(fake_model(steps))
        assert stop.on_step() is keep_going
    assert stop.reached_at == 400


def test_stop_on_success_refuses_a_bad_threshold_or_parent():
    with pytest.raises(ValueError, match="between 0 and 1"):
        StopOnSuccess(90)
    stop = StopOnSuccess(0.9)
    stop.init_callback(fake_model(0))
    with pytest.raises(TypeError, match="callback_after_eval"):
        stop.on_step()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--threshold", "1.5"], "--threshold 1.5"),
        (["--budget", "0"], "--budget 0"),
        (["--eval-freq", "0"], "--eval-freq 0"),
        (["--eval-freq", "4096"], "at most the budget (2048 steps)"),
        (["--eval-episodes", "0"], "--eval-episodes 0"),
        (["--env-seconds", "0"], "--env-seconds 0"),
        (["--seeds", "a"], "--seeds a"),
        (["--section", "x"], "give --readme too"),
        (["--readme", "MISSING.md"], "--readme MISSING.md"),
        (["--max-rms", "0.01"], "--max-rms: options of --stop optimum, not of --stop success"),
        (["--stop", "optimum", "--threshold", "0.5"], "--threshold: the success rate of --stop success"),
        (["--stop", "optimum", "--max-rms", "0"], "--max-rms 0: must be positive"),
        (["--stop", "optimum", "--energy-ratio", "-1"], "--energy-ratio -1: must be positive"),
        (["--stop", "optimum", "--reference", "controller:improved,support"], "needs the VSS robot with stiff springs"),
    ],
)
def test_bad_arguments_are_refused_before_any_training(conf, tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        bench_learning.main(["--env-id", NOMINAL, "--conf", str(conf), "--out", str(out), "--eval-freq", "512", *extra])
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not out.exists()


def test_a_readme_without_the_section_is_refused_naming_the_markers(conf, tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(SystemExit):
        bench_learning.main(
            ["--env-id", NOMINAL, "--conf", str(conf), "--eval-freq", "512", "--readme", str(readme)]
            + ["--out", str(tmp_path / "out")]
        )
    assert "<!-- learning-ppo-nominal-line:start -->" in capsys.readouterr().err


def test_the_table_counts_the_seeds_that_reached_and_marks_missing_scores():
    info = {
        "command": "rollbot-gym bench-learning --seeds 1 2",
        "date": "2026-01-01",
        "cpus": 2,
        "load_average": 0.1,
        "algo": "PPO",
        "env_id": NOMINAL,
        "env_kwargs": {"task": "line"},
        "conf": "baselines/ppo.yml",
        "hyperparams": ["n_epochs=5"],
        "n_envs": 32,
        "vec_env": "batched",
        "nthread": 1,
        "torch_threads": 2,
        "eval_freq": 50_000,
        "eval_episodes": 10,
        "threshold": 0.9,
        "budget": 3_000_000,
        "env_seconds": 5.0,
    }
    row = {
        "seed": 1,
        "reached": True,
        "steps": 1_250_000,
        "wall_s": 150.0,
        "eval_s": 12.0,
        "steps_per_s": 8333.3,
        "cpu_s": 290.0,
        "cpu_cores": 1.93,
        "env_steps_per_s": 35_000.0,
        "success": 0.9,
        "tracking_rms": 0.0081,
    }
    missed = {**row, "seed": 2, "reached": False, "steps": 3_000_000, "success": math.nan, "tracking_rms": math.nan}
    text = study.table([row, missed], info)
    assert "`baselines/ppo.yml` with `n_epochs=5`" in text and "--torch-threads 2" in text
    assert "| 1 | yes | 1.25 M | 2.5 min | 0.2 min | 8,333 | 1.93 | 35,000 | 90% / 8.1 mm |" in text
    assert "| 2 | no | 3.00 M |" in text and text.splitlines()[-3].endswith("| — |")
    assert text.endswith("1 of 2 seeds reached 90% success; median wall time of those: 2.5 min.")


def test_the_pages_commands_fill_the_pages_sections():
    text = (ROOT / "docs" / "results" / "learning.md").read_text()
    commands = [line.strip("`") for line in text.splitlines() if line.startswith("`rollbot-gym bench-learning ")]
    assert len(commands) == 4  # timed: SB3's and SBX's PPO on the nominal line, SBX's PPO and SAC on VSS
    for command in commands:
        args = bench_learning.parser().parse_args(shlex.split(command)[2:])
        assert args.conf is None  # the package's file of the algo, as a reader's run would take it
        rec = Experiment(args.env_id, args.algo, args.conf, args.hyperparams, task=args.task).resolve()
        section = args.section or study.default_section(rec.name)
        start, end = markers(section)
        assert args.readme == Path("docs/results/learning.md") and start in text and end in text, command


@pytest.mark.skipif(importlib.util.find_spec("sbx") is not None, reason="sbx-rl is installed here")
def test_an_sbx_learner_without_the_extra_names_it(conf, tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench_learning.main(
            ["--algo", "sbx-ppo", "--env-id", NOMINAL, "--conf", str(conf), "--out", str(tmp_path / "out")]
        )
    assert "pip install 'rollbot-gym[sbx]'" in capsys.readouterr().err


def test_a_missing_section_or_file_is_refused_naming_it(conf, tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench_learning.main(["--conf", str(conf), "--env-id", "rollbot_gym/RollbotVSS-v1"])
    assert "has no section 'rollbot_gym/RollbotVSS-v1'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        bench_learning.main(["--conf", str(tmp_path / "none.yml")])
    assert "none.yml" in capsys.readouterr().err


def test_an_sbx_learner_trains_on_the_batched_env_and_stops_at_the_threshold(conf, tmp_path, in_own_process):
    pytest.importorskip("sbx")
    out = tmp_path / "out"
    in_own_process(f"""
        import json
        from pathlib import Path

        import flax.linen
        import gymnasium as gym
        import numpy as np
        import torch

        from rollbot_gym.cli import bench_learning
        from rollbot_gym.agents.spec import load_policy
        from rollbot_gym.training.sbx_algos import jax_policy_kwargs

        assert jax_policy_kwargs({{"activation_fn": torch.nn.Tanh}}, "sbx-sac") == {{"activation_fn": flax.linen.tanh}}
        # SB3's PPO default, the action layer initialised small, unless the file says otherwise
        assert jax_policy_kwargs({{}}, "sbx-ppo") == {{"ortho_init": True}}
        assert jax_policy_kwargs({{"ortho_init": False}}, "sbx-ppo") == {{"ortho_init": False}}
        out = Path({str(out)!r})
        assert bench_learning.main(["--algo", "sbx-ppo", "--env-id", {NOMINAL!r}, "--conf", {str(conf)!r},
                                    "--threshold", "0", "--eval-freq", "512", "--eval-episodes", "1",
                                    "--env-seconds", "0.2", "--out", str(out)]) == 0
        results = json.loads((out / "results.json").read_text())
        assert results["runs"][0]["reached"] and results["runs"][0]["steps"] == 512 and "jax" in results["versions"]
        # the agent at the stop replays through the loader, as the benchmark replays it
        env = gym.make({NOMINAL!r})
        policy = load_policy(f"sb3:{{next((out / 'seed0').glob('*.zip'))}}", env)
        assert type(policy.model).__module__.startswith("sbx")
        action, _ = policy.predict(env.reset(seed=1)[0])
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    """)


# -- the optimum targets as the stop rule -------------------------------------------------------
def episode(**values):
    return {"success": 1.0, "tracking_rms": 0.002, "tracking_max_path": 0.005, "energy_per_m": 10.0, **values}


def test_the_line_targets_judge_every_episode_of_an_evaluation():
    targets = OptimumTargets()
    assert targets.as_dict() == {"success": 1.0, "max_rms": 0.003, "max_path": 0.01, "energy_ratio": 1.25}
    judged = targets.judge([episode(), episode(tracking_rms=0.0038)], reference_energy_per_m=8.0)
    assert judged["tracking_rms"] == pytest.approx(0.0029) and judged["energy_per_m"] == 10.0
    assert all(judged["met"].values())  # the mean RMS; 10 J/m is 1.25 x 8
    cases = {
        "success": [episode(), episode(success=0.0)],
        "tracking_rms": [episode(tracking_rms=0.0031)],
        "tracking_max_path": [episode(), episode(tracking_max_path=0.0101)],  # the largest of any episode
        "energy_per_m": [episode(energy_per_m=10.1)],
    }
    for missed, episodes in cases.items():
        met = targets.judge(episodes, 8.0)["met"]
        assert [key for key, ok in met.items() if not ok] == [missed], missed
    diverged = targets.judge([episode(), episode(tracking_max_path=math.nan)], 8.0)["met"]
    assert not diverged["tracking_max_path"]
    with pytest.raises(ValueError, match="max_rms"):
        OptimumTargets(max_rms=0.0)


def test_stop_on_targets_judges_its_parents_latest_episodes():
    parent = MetricsEvalCallback.__new__(MetricsEvalCallback)  # only last_episodes is read
    stop = StopOnTargets(OptimumTargets(), reference_energy_per_m=8.0)
    stop.parent = parent
    for steps, episodes, keep_going in [
        (100, [], True),
        (200, [episode(success=0.0)], True),
        (300, [episode(energy_per_m=11.0)], True),
        (400, [episode()], False),
    ]:
        parent.last_episodes = episodes
        stop.init_callback(fake_model(steps))
        assert stop.on_step() is keep_going
    assert stop.reached_at == 400 and all(stop.last["met"].values())
    with pytest.raises(ValueError, match="positive"):
        StopOnTargets(OptimumTargets(), reference_energy_per_m=math.nan)


def test_the_reference_is_the_controller_with_the_robots_own_spring_schedule():
    import gymnasium as gym

    from rollbot_gym.agents.spec import load_policy

    vss = "rollbot_gym/RollbotVSS-v1"
    for env_id, kwargs, bases in [
        (NOMINAL, {}, "home"),
        (vss, {}, "home"),
        (vss, {"spring_stiffness": 200.0}, "share"),
        ("rollbot_gym/RollbotVSSLocking-v2", {}, "support"),
    ]:
        with gym.make(env_id, **kwargs) as env:
            spec = study.default_reference(env)
            assert load_policy(spec, env).spring_bases == bases, (env_id, kwargs)


def test_targets_not_met_within_the_budget_are_reported_not_reached(conf, tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        bench_learning.main(
            [
                "--env-id",
                NOMINAL,
                "--conf",
                str(conf),
                "--stop",
                "optimum",
                "--budget",
                "1024",
                "--eval-freq",
                "512",
                "--eval-episodes",
                "1",
                "--env-seconds",
                "0.2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "seed 0: the optimum targets not reached (missed: success" in printed
    results = json.loads((out / "results.json").read_text())
    assert results["stop"] == {
        "rule": "optimum",
        "success": 1.0,
        "max_rms": 0.003,
        "max_path": 0.01,
        "energy_ratio": 1.25,
        "reference": "controller",
    }
    run = results["runs"][0]
    assert not run["reached"] and run["steps"] == 1024 and run["evaluations"] == 2 and "success" in run["missed"]
    assert run["reference_energy_per_m"] > 0 and results["threshold"] is None
    text = study.table(results["runs"], results)
    assert "| 0 | no (success" in text and text.endswith("0 of 1 seeds reached the optimum targets.")
    assert "energy/m <= 1.25 x `controller`'s on the same episodes" in text


def test_a_run_stops_at_the_first_evaluation_whose_episodes_meet_the_targets(conf, tmp_path, monkeypatch):
    real_record = MetricsEvalCallback._record

    def scripted(self):  # the second evaluation's episodes meet every target
        real_record(self)
        if len(self.evaluations_timesteps) >= 2:
            self.last_episodes = [episode(energy_per_m=0.0) for _ in self.last_episodes]

    monkeypatch.setattr(MetricsEvalCallback, "_record", scripted)
    stop = study.StopRule("optimum", targets=OptimumTargets(max_rms=0.004), reference="controller")
    experiment = Experiment(
        NOMINAL,
        hyperparams=conf,
        n_timesteps=2048,
        vec_env="batched",
        eval_freq=512,
        eval_episodes=1,
        out=tmp_path / "out",
    )
    result = study.bench_learning(experiment, seeds=[0], env_seconds=0.2, stop=stop)
    row = result.rows[0]
    assert row["reached"] and row["steps"] == 1024 and row["evaluations"] == 2 and row["missed"] == ""
    assert result.info["stop"]["max_rms"] == 0.004 and result.info["stop"]["reference"] == "controller"
    assert read_sidecar(tmp_path / "out" / "seed0" / "ppo_nominal_line.yml")["timesteps"] == 1024
    assert result.table.endswith(
        f"1 of 1 seeds reached the optimum targets; median wall time of those: {row['wall_s'] / 60:.1f} min."
    )
