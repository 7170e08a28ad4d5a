"""The study commands (validate, ch5, energy-study, bench-speed) only parse, call, print and write:
the studies are functions of rollbot_gym.studies that take no argparse namespace, each command's
parser is cli.common.command_parser's, every option says what it does, and the help reads as
plain text in a terminal."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

from rollbot_gym import cli

ROOT = Path(cli.__file__).resolve().parents[2]  # where the package rollbot_gym/ lies
COMMANDS = ("validate", "ch5", "energy-study", "bench-speed")
STUDIES = (
    "studies/validation",
    "studies/validation_plots",
    "studies/ch5",
    "studies/energy_study",
    "studies/speed",
    "sim/ledger",
)
MARKUP = re.compile(r"``|:(class|mod|func|data|meth|attr):`")


def imported(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    names = [node.module or "" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)]
    return names + [alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names]


@pytest.mark.parametrize("name", COMMANDS)
def test_a_study_command_imports_no_other_command_than_common(name):
    path = ROOT / (cli.COMMANDS[name].module.replace(".", "/") + ".py")
    others = [n for n in imported(path) if n.startswith("rollbot_gym.cli") and n != "rollbot_gym.cli.common"]
    assert not others, others


@pytest.mark.parametrize("module", STUDIES)
def test_no_study_takes_an_argparse_namespace(module):
    path = ROOT / "rollbot_gym" / f"{module}.py"
    assert "argparse" not in imported(path) and "Namespace" not in path.read_text()
    assert not [n for n in imported(path) if n.startswith("rollbot_gym.cli")]


@pytest.mark.parametrize("name", COMMANDS)
def test_the_parser_is_command_parsers_every_option_has_help_and_the_help_is_plain_text(name, monkeypatch, capsys):
    module = importlib.import_module(cli.COMMANDS[name].module)
    parsers = []

    def recording(command: str, description: str | None):
        parsers.append(cli.common.command_parser(command, description))
        return parsers[-1]

    monkeypatch.setattr(module, "command_parser", recording)
    with pytest.raises(SystemExit) as exit_:
        module.main(["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert len(parsers) == 1 and parsers[0].prog == f"rollbot-gym {name}"
    assert text.startswith(f"usage: rollbot-gym {name}")
    for action in parsers[0]._actions:
        assert action.help, f"{name}: {action.option_strings} has no help"
    assert not MARKUP.search(text), MARKUP.search(text).group()
