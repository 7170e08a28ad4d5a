"""The CLI reference (``docs/guides/cli.md``), generated from the argparse parsers of ``rollbot-gym``.

Every subcommand of :data:`rollbot_gym.cli.COMMANDS` and every option of its parser, with the help
text ``--help`` prints: each command module builds its parser in ``parser()``. ``curves`` has two
parts, ``curves table`` and ``curves plot``, each with its own parser.

    python docs/_scripts/gen_cli.py [FILE]   # writes the page alone (default docs/guides/cli.md)
"""

from __future__ import annotations

import argparse
import importlib
import sys
from dataclasses import dataclass
from pathlib import Path

from rollbot_gym.cli import COMMANDS
from rollbot_gym.cli import parser as top_parser

DOCS = Path(__file__).resolve().parents[1]
PARTS = {"curves": {"table": "table_parser", "plot": "plot_parser"}}  # functions of the curves module


@dataclass
class Command:
    name: str  # as typed after rollbot-gym: "train", "curves table"
    module: str
    summary: str
    extra: str | None
    parser: argparse.ArgumentParser


def command_parser(module_name: str, function: str = "parser") -> argparse.ArgumentParser:
    """The parser a command module's ``parser()`` (or another named function) builds."""
    return getattr(importlib.import_module(module_name), function)()


def commands() -> list[Command]:
    """Every subcommand (and part) with its parser, ``prog`` set to what a user types."""
    found = []
    for name, spec in COMMANDS.items():
        parser = command_parser(spec.module)
        parser.prog = f"rollbot-gym {name}"
        found.append(Command(name, spec.module, spec.summary, spec.extra, parser))
        for part, function in PARTS.get(name, {}).items():
            parser = command_parser(spec.module, function)
            parser.prog = f"rollbot-gym {name} {part}"
            found.append(Command(f"{name} {part}", spec.module, "", spec.extra, parser))
    return found


@dataclass
class Option:
    names: str  # "--env-id ID" or a positional's metavar
    default: str
    help: str  # as --help prints it, %(default)s filled in; "" where there is none


def _default_text(value) -> str:
    """A default as a user would type it: paths and strings bare, lists space-separated."""
    if isinstance(value, (list, tuple)):
        return " ".join(_default_text(item) for item in value)
    return str(value)


def options(parser: argparse.ArgumentParser) -> list[Option]:
    """The parser's arguments but ``-h``, as ``--help`` lists them."""
    formatter = parser._get_formatter()
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        names = formatter._format_action_invocation(action)
        text = formatter._expand_help(action) if action.help else ""
        default = action.default
        hidden = default is None or default is argparse.SUPPRESS or default is False or not action.option_strings
        shown = "" if hidden else _default_text(default)
        found.append(Option(names, shown, " ".join(text.split())))
    return found


MARKDOWN = set("\\`*_[]<>|{}~#$")  # what Markdown (and MyST's roles and math) would read in plain text


def plain(text: str) -> str:
    """Plain text (as ``--help`` prints it) for a Markdown table cell: every character Markdown
    would read, backslash-escaped."""
    return "".join(f"\\{c}" if c in MARKDOWN else c for c in text)


def _code(text: str) -> str:
    """``text`` as inline code in a table cell (``|`` escaped, which GFM tables allow inside code)."""
    fence = "``" if "`" in text else "`"
    pad = " " if "`" in text else ""
    return f"{fence}{pad}{text.replace('|', chr(92) + '|')}{pad}{fence}"


def section(command: Command) -> list[str]:
    parser = command.parser
    lines = [f"## rollbot-gym {command.name}", ""]
    if command.summary:
        lines += [command.summary[0].upper() + command.summary[1:] + "."]
    needs = (
        f"Needs the `{command.extra}` extra (`pip install 'rollbot-gym[{command.extra}]'`)."
        if command.extra
        else "Runs on the core install."
    )
    lines += [f"{needs} Module: `{command.module}`.", "", "```text", parser.format_usage().strip(), "```", ""]
    if parser.description:
        lines += ["What `--help` says:", "", "```text", parser.description.strip("\n"), "```", ""]
    found = options(parser)
    if found:
        lines += ["| option | default | help |", "|---|---|---|"]
        for option in found:
            lines.append(
                f"| {_code(option.names)} | {_code(option.default) if option.default else ''} | "
                f"{plain(option.help) if option.help else '*(no help text)*'} |"
            )
        lines.append("")
    if parser.epilog:
        lines += ["```text", parser.epilog.strip("\n"), "```", ""]
    return lines


def page() -> str:
    top = top_parser()
    lines = [
        "# CLI reference",
        "",
        "Every tool of the package is one command, `rollbot-gym`, with a subcommand per tool "
        "(`python -m rollbot_gym` is the same command). This page is generated at every build from the "
        "commands' argparse parsers (`docs/_scripts/gen_cli.py`), so it lists exactly what `--help` does: "
        "each subcommand's usage, its description and every option with its default and help text.",
        "",
        "```text",
        top.format_usage().strip(),
        "```",
        "",
        "| subcommand | what it does, what it writes | needs |",
        "|---|---|---|",
    ]
    for name, spec in COMMANDS.items():
        anchor = f"rollbot-gym-{name}".replace(" ", "-")
        needs = f"`[{spec.extra}]`" if spec.extra else ""
        lines.append(f"| [`{name}`](#{anchor}) | {plain(spec.summary)} | {needs} |")
    lines.append("")
    for command in commands():
        lines += section(command)
    return "\n".join(lines).rstrip() + "\n"


def write_page(path: str | Path) -> Path:
    """Write the page unless it holds the same text already."""
    path = Path(path)
    text = page()
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return path


if __name__ == "__main__":
    print(write_page(sys.argv[1] if len(sys.argv) > 1 else DOCS / "guides" / "cli.md"))
