"""The CLI reference lists every subcommand and every option, from the argparse parsers.

``docs/_scripts/gen_cli.py`` writes ``docs/guides/cli.md`` at every build. The last three tests
check the help texts themselves (an option without help, the old script names, reStructuredText
markup that a terminal shows raw); the commands' help is being rewritten, so they are expected to
fail until it is (``xfail``, not strict: they report what is left, and pass once it is done).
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
        section = page[start:end if end > 0 else None]
        assert f"usage: rollbot-gym {command.name}" in section
        for action in command.parser._actions:
            for flag in action.option_strings:
                assert flag in section, f"rollbot-gym {command.name}: {flag} is not on the page"
        assert len(gen_cli.options(command.parser)) == sum(1 for line in section.splitlines() if line.startswith("| `"))


def test_a_parser_built_inside_main_is_captured_without_running_the_command(gen_cli):
    ran = []

    def main(argv=None):
        import argparse

        p = argparse.ArgumentParser(prog="x")
        p.add_argument("--flag", help="a flag")
        p.parse_args(argv)
        ran.append(True)  # what a command does after parsing
        return 0

    parser = gen_cli.captured_parser(main)
    assert [a.option_strings for a in parser._actions] == [["-h", "--help"], ["--flag"]] and not ran
    assert parser.parse_args(["--flag", "1"]).flag == "1"  # parse_args is itself again


def _without_help(commands) -> list[str]:
    return [f"rollbot-gym {c.name} {a.option_strings[0] if a.option_strings else a.dest}"
            for c in commands for a in c.parser._actions if not a.help]


@pytest.mark.xfail(reason="options without help text are being given some (issue 30, item 5); "
                          "the lead makes this strict once they are", strict=False)
def test_every_option_has_help_text(commands):
    missing = _without_help(commands)
    assert not missing, f"{len(missing)} options without help text: {', '.join(missing)}"


OLD_NAMES = re.compile(r"python (?:-m rollbot_gym[\w.]*|scripts/\w+\.py)")


def _help_texts(commands):
    for command in commands:
        yield f"rollbot-gym {command.name}", command.parser.format_help()


@pytest.mark.xfail(reason="the help texts are being rewritten to name every tool rollbot-gym COMMAND "
                          "(issue 30, item 11)", strict=False)
def test_help_names_every_tool_by_its_subcommand(commands):
    found = [f"{name}: {match}" for name, text in _help_texts(commands) for match in OLD_NAMES.findall(text)]
    assert not found, "help texts that name a script or module instead of rollbot-gym COMMAND:\n" + "\n".join(found)


RST = re.compile(r"``|:(?:mod|class|func|data|meth|attr):`")


@pytest.mark.xfail(reason="the help texts are being rewritten as plain text (issue 30, item 11)", strict=False)
def test_help_is_plain_text(commands):
    found = sorted({name for name, text in _help_texts(commands) if RST.search(text)})
    assert not found, f"help texts with reStructuredText markup, shown raw in a terminal: {', '.join(found)}"
