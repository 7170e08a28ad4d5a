"""The ``rollbot-gym`` command: its dispatch, ``list``, the default paths, the shims, and the layout."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import rollbot_gym
from rollbot_gym import cli
from rollbot_gym.agents.sidecar import read_sidecar
from rollbot_gym.cli import common as paths
from rollbot_gym.cli import listing, validate
from rollbot_gym.model.robots import ROBOTS
from rollbot_gym.sim.tasks import TASKS
from rollbot_gym.studies.benchmark import agent_files
from rollbot_gym.training.hyperparams import parse_env_kwargs

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "rollbot_gym"
SIDECAR = {
    "algo": "ppo",
    "env_id": "rollbot_gym/RollbotNominal-v1",
    "env_kwargs": {"task": "goal"},
    "vecnormalize": "a_vecnormalize.pkl",
    "wrapper": None,
    "from_scratch": True,
    "timesteps": 2_500_000,
    "seed": 0,
    "wall_time_s": 1.0,
}


def write_agent(folder: Path, stem: str = "a", **entries) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{stem}.yml").write_text(yaml.safe_dump({**SIDECAR, **entries}))
    (folder / f"{stem}.zip").write_bytes(b"")
    return folder / f"{stem}.zip"


def test_help_names_every_command_with_what_it_writes(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert f"  {name} " in text
    assert "outputs/benchmark/" in text and "outputs/validation/" in text


def test_every_command_module_has_a_main_and_its_own_prog():
    for name, command in cli.COMMANDS.items():
        source = (ROOT / (command.module.replace(".", "/") + ".py")).read_text()
        assert "def main(argv: list[str] | None = None)" in source, name
        if command.module.startswith("rollbot_gym.cli."):
            assert f'prog="rollbot-gym {name}' in source or "command_parser(" in source, name


def test_an_unknown_command_is_refused_naming_the_choices(capsys):
    with pytest.raises(SystemExit):
        cli.main(["trian"])
    assert "invalid choice: 'trian'" in capsys.readouterr().err


def test_a_missing_extra_is_named(tmp_path, monkeypatch, capsys):
    (tmp_path / "needs_extra.py").write_text("import no_such_package_rollbot\n\ndef main(argv=None):\n    return 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli.COMMANDS, "train", cli.Command("needs_extra", "train", ""))
    assert cli.main(["train", "--help"]) == 2
    assert "pip install 'rollbot-gym[train]'" in capsys.readouterr().err


@pytest.mark.skipif(importlib.util.find_spec("ray") is not None, reason="Ray is installed here")
def test_train_rllib_without_ray_says_which_extra(capsys):
    assert cli.main(["train-rllib"]) == 2
    assert "pip install 'rollbot-gym[rllib]'" in capsys.readouterr().err


def test_list_reads_the_registry_and_the_agents_folder(tmp_path, capsys, monkeypatch):
    import gymnasium as gym

    gym.register("rollbot_gym/RollbotListed-v7", entry_point=rollbot_gym.ENTRY_POINT, kwargs={"robot": "spring"})
    try:
        write_agent(tmp_path / "agents" / "sub", "ppo_nominal_goal")
        assert cli.main(["list", "--agents", str(tmp_path / "agents")]) == 0
    finally:
        del gym.registry["rollbot_gym/RollbotListed-v7"]
    text = capsys.readouterr().out
    for env_id in rollbot_gym.ALL_ENV_IDS:
        assert env_id in text
    assert re.search(r"\n  rollbot_gym/RollbotListed-v7 +spring robot, version v7\n", text)
    assert re.search(r"\n  rollbot_gym/RollbotVSS-v0 +vss robot, the v0 reward", text)
    for name in (*ROBOTS, *TASKS):
        assert f"\n  {name} " in text
    assert "sub/ppo_nominal_goal.zip" in text and "ppo on rollbot_gym/RollbotNominal-v1, task goal, 2.5 M steps" in text
    monkeypatch.chdir(tmp_path)  # no baselines/agents here
    assert cli.main(["list"]) == 0 and "agents: none" in capsys.readouterr().out
    assert cli.main(["list", "--agents", "nowhere"]) == 2


def test_every_robot_has_a_line_in_list():
    assert set(listing.ROBOT_LINES) == set(ROBOTS)


def test_hyperparameters_come_from_the_package_whatever_the_folder_and_agents_from_the_folder(tmp_path, monkeypatch):
    """The hyperparameter files are the package's, one copy read alike from any folder (a file of
    the same name in the working directory changes nothing); --conf takes a file or a package name.
    Agents are not in the package: the working directory's baselines/agents, where it exists."""
    from rollbot_gym.training import hyperparams  # where hyperparameter_file (re-exported by cli.common) lives

    monkeypatch.chdir(tmp_path)
    assert paths.agents_folder() is None and agent_files([]) == []
    package = Path(rollbot_gym.__file__).parent / "hyperparams"
    assert paths.hyperparameter_file("ppo") == package / "ppo.yml"
    (tmp_path / "baselines").mkdir()
    (tmp_path / "baselines" / "ppo.yml").write_text("{}")
    (tmp_path / "ppo.yml").write_text("{}")
    assert paths.hyperparameter_file("ppo") == package / "ppo.yml"
    assert hyperparams.conf_file("ppo_residual") == package / "ppo_residual.yml"
    assert hyperparams.conf_file("baselines/ppo.yml") == Path("baselines/ppo.yml")  # a file is taken as it is
    with pytest.raises(FileNotFoundError, match="neither a file nor one of the package's .*ppo_residual"):
        hyperparams.conf_file("nowhere.yml")
    with pytest.raises(FileNotFoundError, match="no hyperparameter file 'nothing' in the package"):
        paths.hyperparameter_file("nothing")
    agent = write_agent(tmp_path / "baselines" / "agents")
    assert paths.agents_folder() == Path("baselines/agents")
    assert agent_files([paths.agents_folder()]) == [Path("baselines/agents/a.zip")]
    assert agent_files([tmp_path / "baselines" / "agents", agent]) == [agent, agent]
    with pytest.raises(ValueError, match="neither a folder nor an agent .zip"):
        agent_files([tmp_path / "baselines" / "ppo.yml"])


@pytest.mark.parametrize("name", ["../a_vecnormalize.pkl", "/tmp/a_vecnormalize.pkl", "link/a_vecnormalize.pkl"])
def test_a_sidecar_naming_a_file_outside_its_folder_is_refused(tmp_path, name):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (tmp_path / "agents").mkdir()
    (tmp_path / "agents" / "link").symlink_to(outside)
    write_agent(tmp_path / "agents", vecnormalize=name)
    with pytest.raises(ValueError, match=f"its vecnormalize {name!r} resolves to .*outside the sidecar's folder"):
        read_sidecar(tmp_path / "agents" / "a.yml")
    write_agent(tmp_path / "agents", vecnormalize=None, curve=name)
    with pytest.raises(ValueError, match=f"its curve {name!r}"):
        read_sidecar(tmp_path / "agents" / "a.yml")


def test_a_sidecar_may_name_files_in_its_folder(tmp_path):
    write_agent(tmp_path, vecnormalize="stats/a_vecnormalize.pkl", curve="a_curve.csv")
    assert read_sidecar(tmp_path / "a.yml")["vecnormalize"] == "stats/a_vecnormalize.pkl"


def test_numeric_env_kwargs_need_no_yaml(monkeypatch):
    monkeypatch.setitem(sys.modules, "yaml", None)  # as in a venv with only the core dependencies
    assert parse_env_kwargs(["width=96", "timestep=5e-3"]) == {"width": 96, "timestep": 0.005}
    with pytest.raises(ImportError):
        parse_env_kwargs(["task=goal"])


def test_validate_prints_the_abridged_columns_and_keeps_every_column_in_the_csv(tmp_path, capsys):
    common = ["--robots", "nominal", "--experiments", "exp1", "--duration", "0.5", "--no-plots", "--out", str(tmp_path)]
    assert validate.main(common) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert header.count("|") - 1 == len(validate.README_COLUMNS) + 3  # robot, exp., the columns, result
    csv_header = (tmp_path / "validation.csv").read_text().splitlines()[0]
    assert all(column.header in csv_header for column in validate.COLUMNS)
    assert validate.main([*common, "--full"]) == 0
    assert capsys.readouterr().out.splitlines()[0].count("|") - 1 == len(validate.COLUMNS) + 3


def test_every_tool_has_one_name():
    """The commands are ``rollbot-gym COMMAND`` and nothing else: no script shims, and no code, help
    or documentation names a script or module entry point instead."""
    assert sorted(p.name for p in (ROOT / "scripts").glob("*.py")) == ["mutation_test.py"]  # a developer's tool
    stale = re.compile(r"python (?:scripts/(?!mutation_test\.py)\w+\.py|-m rollbot_gym\.\w)")  # but that tool
    texts = [
        *PACKAGE.rglob("*.py"),
        *(ROOT / "docs").rglob("*.md"),
        ROOT / "README.md",
        ROOT / "baselines" / "README.md",
    ]
    named = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in texts
        if "_build" not in path.parts
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if stale.search(line)
    ]
    assert not named, named


def test_python_dash_m_runs_the_command(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "rollbot_gym", "list"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert result.returncode == 0 and "rollbot_gym/RollbotVSS-v1" in result.stdout


def test_no_env_module_imports_the_commands():
    """The commands import the environments, never the other way round."""
    for path in PACKAGE.rglob("*.py"):
        if path.is_relative_to(PACKAGE / "cli") or path.name == "__main__.py":
            continue
        tree = ast.parse(path.read_text())
        names = [node.module or "" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)]
        names += [alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names]
        assert not [n for n in names if n == "rollbot_gym.cli" or n.startswith("rollbot_gym.cli.")], path


def test_spring_bases_records_where_the_bases_are_against_where_the_springs_carry_the_load():
    """The support schedule keeps its bases on q - l_s + G/k within millimetres, bases at home
    do not; its energy goes to the screws, the home schedule's to the mass motors; a robot
    without moving bases is refused."""
    import gymnasium as gym

    from rollbot_gym.agents.spec import load_policy
    from rollbot_gym.studies.spring_bases import base_record

    miss, energy = {}, {}
    home = "controller:improved,home"  # the controller of 0.2: bases at home
    for spec in ("controller:improved,support", home):
        env = gym.make("rollbot_gym/RollbotVSSLocking-v1", timestep=0.005, frame_skip=4)
        record = base_record(env, load_policy(spec, env), seed=0)
        assert record["bases"].shape == record["targets"].shape == (len(record["time"]), 4)
        miss[spec] = np.sqrt(np.mean((record["bases"] - record["targets"]) ** 2))
        energy[spec] = (record["energy_masses"], record["energy_bases"])
        env.close()
    assert miss["controller:improved,support"] < 0.003 < 0.01 < miss[home]
    assert energy["controller:improved,support"][0] < 0.1 * energy[home][0]
    assert energy["controller:improved,support"][1] > energy[home][1]
    with gym.make("rollbot_gym/RollbotNominal-v1") as env, pytest.raises(ValueError, match="no moving spring bases"):
        base_record(env, load_policy("controller", env), seed=0)


# -- the commands of the benchmark's branch: parsers, help text, imports ------------------------------------
MY_COMMANDS = {
    "controller-targets": "controller_targets",
    "list": "listing",
    "benchmark": "benchmark",
    "record": "record",
    "view": "view",
    "spring-bases": "spring_bases",
    "tracking-floor": "tracking_floor",
    "curves": "curves",
}
RST = re.compile(r"``|:(?:mod|class|func|data|meth|attr|obj|ref):`")


def _parsers():
    import importlib

    for name, module in MY_COMMANDS.items():
        module = importlib.import_module(f"rollbot_gym.cli.{module}")
        yield name, module.parser()
        if name == "curves":
            yield "curves table", module.table_parser()
            yield "curves plot", module.plot_parser()


@pytest.mark.parametrize("name, p", list(_parsers()), ids=lambda x: x if isinstance(x, str) else "")
def test_help_is_plain_text_with_every_option_explained(name, p):
    """Each parser comes from cli.common.command_parser; its description and every option's help
    read cleanly in a terminal (no reStructuredText markup), and no option goes without help."""
    assert p.prog == f"rollbot-gym {name}"
    text = p.format_help()
    assert not RST.search(text), f"{name}: reStructuredText in the help: {RST.search(text).group()!r}"
    undocumented = [action.dest for action in p._actions if action.help is None]
    assert not undocumented, f"{name}: options without help: {undocumented}"


def test_these_commands_import_no_other_command_module():
    for module in set(MY_COMMANDS.values()):
        tree = ast.parse((PACKAGE / "cli" / f"{module}.py").read_text())
        names = [node.module or "" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)]
        names += [alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names]
        imported = [n for n in names if n.startswith("rollbot_gym.cli")]
        assert set(imported) <= {"rollbot_gym.cli.common"}, (module, imported)
    assert not (PACKAGE / "cli" / "curve_table.py").exists() and not (PACKAGE / "cli" / "plot_curves.py").exists()


def test_view_is_a_command_module_and_the_viewer_takes_no_namespace():
    import inspect

    from rollbot_gym.tools import viewer

    assert cli.COMMANDS["view"].module == "rollbot_gym.cli.view"
    assert "argparse" not in (PACKAGE / "tools" / "viewer.py").read_text()
    assert list(inspect.signature(viewer.view).parameters) == ["policy", "env_id", "env_kwargs", "seed"]


def test_a_command_refuses_a_bad_argument_in_one_line(capsys):
    from rollbot_gym.cli import benchmark, record, spring_bases, tracking_floor

    cases = [
        (benchmark, ["--policies", "nonsense:x", "--agents"]),
        (record, ["--policy", "nonsense", "--out", "x.mp4"]),
        (spring_bases, ["--policies", "nonsense"]),
        (tracking_floor, ["--seeds", "a..b"]),
    ]
    for module, argv in cases:
        assert module.main(argv) == 2, module.__name__
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"rollbot-gym {module.NAME}: ") and "\n" not in err and "Traceback" not in err, err


def test_list_says_which_agent_files_are_not_usable(tmp_path, capsys):
    write_agent(tmp_path, "broken")  # an empty .zip beside a good sidecar
    (tmp_path / "foreign.yml").write_text(yaml.safe_dump({**SIDECAR, "env_id": "rollbot_gym/RollbotVSS-v9"}))
    (tmp_path / "foreign.zip").write_bytes(b"")
    assert cli.main(["list", "--agents", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert re.search(
        r"broken\.zip +ppo on rollbot_gym/RollbotNominal-v1, task goal.*; not usable: not a zip file", text
    )
    assert re.search(
        r"foreign\.zip +not usable: foreign\.yml: unknown env ID 'rollbot_gym/RollbotVSS-v9': "
        r"rollbot_gym/RollbotVSS is registered in versions v0, v1",
        text,
    )
