"""The CLI reference lists every subcommand and every option, from the argparse parsers.

``docs/_scripts/gen_cli.py`` writes ``docs/guides/cli.md`` at every build. The last three tests
check the help texts themselves: no option without help, no old script or module name, no
reStructuredText markup that a terminal would show raw.
"""

from __future__ import annotations

import re

import pytest
from doc_pages import script

from rollbot_gym.cli import COMMANDS


@pytest.fixture(scope="module")
def gen_cli():
    pytest.importorskip("stable_baselines3", reason="the train commands' modules import SB3 (the train extra)")
    return script("gen_cli")


@pytest.fixture(scope="module")
def commands(gen_cli):
    return gen_cli.commands()


@pytest.fixture(scope="module")
def page(gen_cli):
    return gen_cli.page()


def test_every_subcommand_has_a_section(page, commands):
    names = {command.name for command in commands}
    assert set(COMMANDS) <= names and {"curves table", "curves plot"} <= names
    for name in names:
        assert f"\n## rollbot-gym {name}\n" in page, f"no section for rollbot-gym {name}"
    for name in COMMANDS:
        assert f"(#rollbot-gym-{name})" in page, f"the summary table does not link rollbot-gym {name}"


def test_every_option_is_listed_with_its_command(page, commands, gen_cli):
    for command in commands:
        start = page.index(f"\n## rollbot-gym {command.name}\n")
        end = page.find("\n## rollbot-gym ", start + 1)
        section = page[start : end if end > 0 else None]
        assert f"usage: rollbot-gym {command.name}" in section
        for action in command.parser._actions:
            for flag in action.option_strings:
                assert flag in section, f"rollbot-gym {command.name}: {flag} is not on the page"
        assert len(gen_cli.options(command.parser)) == sum(1 for line in section.splitlines() if line.startswith("| `"))


def test_every_command_module_builds_its_parser_in_parser(commands):
    """One way to build a parser: every command module's ``parser()``, ``prog`` its subcommand."""
    import importlib

    for command in commands:
        module = importlib.import_module(command.module)
        assert callable(getattr(module, "parser", None)), command.module


def _without_help(commands) -> list[str]:
    return [
        f"rollbot-gym {c.name} {a.option_strings[0] if a.option_strings else a.dest}"
        for c in commands
        for a in c.parser._actions
        if not a.help
    ]


def test_every_option_has_help_text(commands):
    missing = _without_help(commands)
    assert not missing, f"{len(missing)} options without help text: {', '.join(missing)}"


OLD_NAMES = re.compile(r"python (?:-m rollbot_gym[\w.]*|scripts/\w+\.py)")


def _help_texts(commands):
    for command in commands:
        yield f"rollbot-gym {command.name}", command.parser.format_help()


def test_help_names_every_tool_by_its_subcommand(commands):
    found = [f"{name}: {match}" for name, text in _help_texts(commands) for match in OLD_NAMES.findall(text)]
    assert not found, "help texts that name a script or module instead of rollbot-gym COMMAND:\n" + "\n".join(found)


RST = re.compile(r"``|:(?:mod|class|func|data|meth|attr):`")


def test_help_is_plain_text(commands):
    found = sorted({name for name, text in _help_texts(commands) if RST.search(text)})
    assert not found, f"help texts with reStructuredText markup, shown raw in a terminal: {', '.join(found)}"
