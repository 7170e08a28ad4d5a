"""Training as a library: ``rollbot_gym.training.train`` takes keywords and gives data back, its
docstring's example runs, and the layers keep argparse in ``cli/``."""

from __future__ import annotations

import ast
import re
import signal
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from rollbot_gym.agents.sidecar import read_sidecar
from rollbot_gym.training import TrainingRun, run, train
from rollbot_gym.training.experiment import Experiment

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "rollbot_gym"
NOMINAL = "rollbot_gym/RollbotNominal-v1"


def docstring_example(module) -> str:
    """The indented block after ``Example ...::`` in a module's docstring."""
    doc = module.__doc__
    block = re.search(r"Example[^\n]*::\n\n((?:    [^\n]*\n|\n)+)", doc)
    assert block, f"{module.__name__} has no 'Example ...::' block"
    return textwrap.dedent(block.group(1))


def test_the_docstring_example_trains_and_replays_without_argparse(tmp_path, monkeypatch, capsys):
    """The example of rollbot_gym.training.run, as written, on its tiny budget; the run leaves the
    signal handlers as it found them."""
    monkeypatch.chdir(tmp_path)  # the example writes outputs/train/example here
    handlers = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    namespace: dict = {}
    exec(compile(docstring_example(run), "rollbot_gym.training.run (example)", "exec"), namespace)
    assert {signum: signal.getsignal(signum) for signum in handlers} == handlers
    done = namespace["run"]
    assert isinstance(done, TrainingRun) and not done.interrupted and done.signal is None
    assert done.model_path == Path("outputs/train/example/ppo_nominal_line.zip") and done.model_path.is_file()
    assert done.vecnormalize_path.is_file() and done.curve_path.is_file()
    assert done.sidecar == read_sidecar(done.sidecar_path) and done.timesteps == 2048
    assert done.sidecar["seed"] == 1000 and done.sidecar["vec_env"] == "batched" and "interrupted" not in done.sidecar
    assert list(done.curve["timesteps"]) == [1024, 2048]
    assert done.summary["steps_this_run"] == 2048 and done.summary["conf"] is None  # a section given as a dict
    printed = capsys.readouterr().out.splitlines()
    assert str(done.model_path) in printed[-3] and float(printed[-1]) > 0  # the tracking RMS of the replay


def test_a_section_from_a_file_with_overrides_as_strings_or_a_dict(tmp_path):
    import yaml

    conf = tmp_path / "conf.yml"
    conf.write_text(
        yaml.safe_dump(
            {
                "default": {
                    "n_timesteps": 64,
                    "policy": "MlpPolicy",
                    "n_envs": 1,
                    "normalize": False,
                    "n_steps": 32,
                    "batch_size": 32,
                    "n_epochs": 1,
                    "policy_kwargs": "dict(net_arch=[8])",
                }
            }
        )
    )
    first = train(
        Experiment(
            NOMINAL,
            hyperparams=conf,
            overrides=["n_epochs=2"],
            out=tmp_path / "a",
            eval_freq=10_000,
            eval_episodes=1,
            task="goal",
        ),
        stop_signals=(),
    )
    assert first.vecnormalize_path is None and first.curve_path is None and first.curve is None
    assert first.name == "ppo_nominal_goal" and first.sidecar["env_kwargs"] == {"task": "goal"}
    assert first.sidecar["hyperparameters"]["n_epochs"] == 2 and first.summary["conf"] == str(conf)
    # The sidecar is the experiment resolved: read back, it resolves to the same run, in the same folder.
    again = Experiment.from_sidecar(first.sidecar_path)
    assert (again.out, again.name, again.seed, again.n_timesteps) == (tmp_path / "a", "ppo_nominal_goal", 0, None)
    recipe = again.resolve()
    assert recipe.section == first.sidecar["hyperparameters"] and recipe.env_kwargs == {"task": "goal"}
    replayed = {key: value for key, value in recipe.sidecar_entries().items() if key != "versions"}
    assert replayed == {key: first.sidecar[key] for key in replayed if key not in ("timesteps", "wall_time_s")} | {
        "timesteps": 0,
        "wall_time_s": 0.0,
    }
    second = train(
        Experiment(
            NOMINAL,
            hyperparams=conf,
            overrides={"n_epochs": 3},
            out=tmp_path / "b",
            eval_freq=10_000,
            eval_episodes=1,
            name="other",
            env_kwargs={"max_episode_steps": 50},
        )
    )
    assert second.model_path == tmp_path / "b" / "other.zip" and second.sidecar["hyperparameters"]["n_epochs"] == 3
    assert second.sidecar["env_kwargs"] == {"task": "line", "max_episode_steps": 50}


def test_arguments_it_cannot_run_with_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ValueError, match="--eval-envs 3: between 1 and --eval-episodes"):
        train(Experiment(NOMINAL, eval_envs=3, eval_episodes=2, out=tmp_path / "x"))
    with pytest.raises(ValueError, match="algo 'a2c'"):
        train(Experiment(NOMINAL, algo="a2c", out=tmp_path / "x"))
    with pytest.raises(FileNotFoundError, match="--resume"):
        train(Experiment(NOMINAL, out=tmp_path / "x"), resume=tmp_path / "none.zip")
    assert not (tmp_path / "x").exists()


def _functions_taking_a_namespace(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for arg in [*node.args.args, *node.args.kwonlyargs]:
                if arg.annotation is not None and "Namespace" in ast.unparse(arg.annotation):
                    found.append(f"{path.relative_to(ROOT)}:{node.name}")
    return found


def test_no_function_outside_the_commands_takes_an_argparse_namespace():
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        if path.is_relative_to(PACKAGE / "cli"):
            continue
        offenders += _functions_taking_a_namespace(path)
    assert not offenders


@pytest.mark.parametrize("command", ["train", "bench_learning", "train_rllib"])
def test_the_training_commands_import_no_other_command_but_common(command):
    tree = ast.parse((PACKAGE / "cli" / f"{command}.py").read_text())
    imported = [node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module]
    imported += [
        f"{node.module}.{alias.name}"
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.module == "rollbot_gym.cli"
        for alias in node.names
    ]
    commands = [name for name in imported if name.startswith("rollbot_gym.cli")]
    assert set(commands) <= {"rollbot_gym.cli.common"}, commands
    source = (PACKAGE / "cli" / f"{command}.py").read_text()
    assert "torch.set_num_threads" not in source and "``" not in source and ":class:" not in source


@pytest.mark.parametrize("command", ["train", "bench-learning", "train-rllib"])
def test_every_option_of_the_training_commands_has_help(command):
    import importlib

    from rollbot_gym import cli

    module = importlib.import_module(cli.COMMANDS[command].module)
    p = module.parser()
    assert p.prog == f"rollbot-gym {command}"
    for action in p._actions:
        assert action.help, (command, action.option_strings)
        assert "``" not in action.help and ":class:" not in action.help, (command, action.option_strings)
