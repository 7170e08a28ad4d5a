"""No measured figure in prose that a command did not write there.

A number that a command measured (an energy, a power, a tracking error, a ratio, a share of the path,
a success rate, a throughput) may appear in the documentation only through that command's output: a
generated section between the markers the command rewrites (:mod:`rollbot_gym.tools.readme`), or a
MyST substitution that the site reads from such a section at build time (``{{ name }}``,
``docs/_scripts/numbers_of_results.py``). Docstrings and ``--help`` texts point at the results pages
instead of quoting figures.

The scan reads the Markdown of the README, ``baselines/`` and ``docs/`` (the env pages and the CLI
reference are generated from the docstrings and parsers, which are scanned at their source), every
string of the package's modules and the docs' scripts (docstrings, help texts), and the comments of
the hyperparameter files. It skips the generated sections, code blocks, inline code and math, and a
figure that a bound introduces (``≤ 0.15 ×``, ``at most 1 cm``, ``within 1 %``: a target or a
tolerance, not a measurement). What is left must be a parameter, a setting or a derivation: each
such phrase is listed in :data:`ALLOWED` with why, and an entry that no longer occurs fails too. A
hand-written Markdown table with a cell that is a figure alone is one too, listed by its header
row. ``CHANGELOG.md`` is not scanned: it records what each release changed, with the figures
measured then.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERATED = re.compile(r"<!-- ([\w-]+):start -->.*?<!-- \1:end -->", re.S)
FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})[^\n]*\n.*?^\1\2\s*$", re.S | re.M)
QUOTED = re.compile(r"``[^`\n]*``|`[^`\n]*`|\{\{[^}]*\}\}|\$[^$\n]+\$|https?://\S+")
# A figure and the unit that makes it a measurement here: energy, power, a length (tracking errors),
# a ratio ("0.18 ×", not a product "5 ms × 4"), a share of the path, a success rate, a throughput.
FIGURE = re.compile(
    r"(?<![\w.\-/=])\d+(?:[.,]\d+)*(?:\s?[-–]\s?\d+(?:\.\d+)?)?\s?"
    r"(?:(?:J/m|J|W|mm)\b|(?:×|x)(?!\s?\d)(?=[\s),.;:]|$)|% of (?:the|its|each|a) (?:line'?s? )?path|%\s?success"
    r"|k?\s?(?:steps|frames)/s|fps)"
)
BOUND = re.compile(r"(?:≤|≥|<=|>=|<|>|at most|at least|no more than|within|target of|targets? \w+)\s*$")
# A cell of a hand-written table that is a figure alone (a number, perhaps with its unit).
FIGURE_CELL = re.compile(r"^[-+−≤]?\s?\d[\d,]*(?:\.\d+)?\s?(?:%|mm|m|J/m|J|W|min|s|x|×)?$")

# (file, phrase) -> why the figure in it is no measurement. The phrase must occur in the file.
PARAMETER, SETTING, TARGET, DERIVED = "a parameter", "a setting", "a target", "derived, not measured"
DATED = "a dated record of a run that can no longer be repeated as it was, and says so; not a current result"
LEAD = "the terrain work's module (not this change's): "
ALLOWED: dict[tuple[str, str], str] = {
    ("docs/about/testing.md", "| module | mutants | killed |"): DATED + " (the mutation runs, hours long)",
    ("docs/results/learning.md", "| agent | recipe (robots × steps per update)"): DATED
    + " (the first agents' models are gone)",
    ("docs/results/learning.md", "| learner, robots × steps per update, minibatch"): DATED
    + " (timings by hand, alone on the machine)",
    ("docs/theory/model.md", "| parameter | keyword | value |"): "the robots' parameters",
    ("docs/guides/energy-and-metrics.md", "moved less than 1 mm"): PARAMETER + " (MIN_DISTANCE)",
    ("docs/results/controller.md", "10 mm"): PARAMETER + " (the report's constant-moment test)",
    ("docs/theory/controller.md", "10 mm"): PARAMETER + " (the report's constant-moment test)",
    ("rollbot_gym/cli/ch5.py", "centre held 10 mm"): PARAMETER + " (the report's constant-moment test)",
    ("rollbot_gym/studies/ch5_pages.py", "constant moment, 10 mm"): PARAMETER + " (the report's constant-moment test)",
    ("rollbot_gym/studies/ch5_pages.py", "(bars 2 mm"): TARGET + " (the report's bars)",
    ("rollbot_gym/studies/ch5_pages.py", "bar (2 mm"): TARGET + " (the report's bar)",
    ("docs/results/controller.md", "more than 3 ×"): TARGET,
    ("docs/results/controller.md", "the floor and 1.6 ×"): "a test's bound",
    ("docs/results/energy.md", "1/η (3.3 ×"): DERIVED + " (1/η at η = 0.3)",
    ("docs/results/energy.md", "1/η − 2 (1.3 ×"): DERIVED + " (1/η − 2 at η = 0.3)",
    ("docs/results/learning.md", "base residuals of up to 10 mm"): SETTING + " (the residual's scale)",
    ("docs/results/learning.md", "base residuals up to 10 mm"): SETTING + " (the residual's scale)",
    ("docs/results/learning.md", "issue asks for 100 % success"): TARGET,
    ("docs/results/optimum.md", "100 % success"): TARGET + " (the optimum targets)",
    ("docs/results/optimum.md", "(stretch: 1.0 ×"): TARGET,
    ("docs/results/optimum.md", "narrow tracking kernel** (5 mm"): SETTING + " (the kernel's width)",
    ("docs/theory/controller.md", "9.81 N takes 49 mm"): DERIVED + " (G / k)",
    ("docs/theory/terrain.md", "(about 6 mm"): LEAD + DERIVED + " (the curvature bound)",
    ("rollbot_gym/cli/bench_learning.py", "requires 100 % success"): TARGET,
    ("rollbot_gym/cli/bench_learning.py", "i.e. 3 mm"): SETTING + " (the option's default)",
    ("rollbot_gym/cli/controller_targets.py", "no line more than 3 x"): TARGET,
    ("rollbot_gym/studies/controller_targets.py", "no line above 3 x"): TARGET,
    ("rollbot_gym/cli/energy_study.py", "1 % of the path"): TARGET + " (tracking within it)",
    ("rollbot_gym/studies/bench_learning.py", "(default: 90 % success"): SETTING,
    ("rollbot_gym/studies/energy_study_pages.py", "three below 0.1 J/m"): "how a figure is written",
    ("rollbot_gym/studies/speed.py", "relief 3 mm"): SETTING,
    ("rollbot_gym/training/shaping.py", "at 7 mm"): DERIVED + " (the kernel's values)",
    ("rollbot_gym/training/shaping.py", "A 5 mm"): DERIVED + " (the kernel's values)",
    ("baselines/curve_tables.yml", "at 90 % success"): SETTING + " (the stop rule)",
    ("rollbot_gym/hyperparams/ppo_residual.yml", "a base up to 10 mm"): SETTING + " (the residual's scale)",
    ("rollbot_gym/hyperparams/ppo_terrain_residual.yml", "setpoint and 10 mm"): SETTING + " (the residual's scale)",
    ("rollbot_gym/envs/rollbot.py", "costs about 1.3 W"): LEAD + DERIVED + " (the copper loss of holding)",
    ("rollbot_gym/envs/rollbot.py", "a relief of 0-3 mm"): LEAD + SETTING,
    ("rollbot_gym/envs/rollbot.py", "(about 6 mm"): LEAD + DERIVED + " (the curvature bound)",
    ("rollbot_gym/sim/energy.py", "through a 2 mm"): LEAD + PARAMETER + " (the screw's lead)",
    ("rollbot_gym/sim/energy.py", "0.01 W"): LEAD + DERIVED,
    ("rollbot_gym/sim/energy.py", "on a 10 mm"): LEAD + PARAMETER,
    ("rollbot_gym/sim/energy.py", "costs about 1 W"): LEAD + DERIVED + " (the copper loss of holding)",
}


def markdown_prose(text: str) -> str:
    """``text`` without its generated sections and code blocks (lines kept, so numbers stay right)."""
    blank = lambda match: "\n" * match.group(0).count("\n")  # noqa: E731
    return FENCE.sub(blank, GENERATED.sub(blank, text))


def figures(text: str) -> Iterator[tuple[int, str]]:
    """(line, the figure with what leads to it) for every measured-looking figure of ``text``, and
    (line, its header row) for every table with a cell that is a figure alone."""
    lines = text.splitlines()
    for number, line in enumerate(lines, 1):
        if line.startswith("|") and number < len(lines) and lines[number].startswith("|---"):
            body = [row for row in _table_rows(lines[number + 1 :])]
            if any(FIGURE_CELL.match(QUOTED.sub("", cell).strip()) for row in body for cell in row[1:]):
                yield number, line.strip()
            continue
        if line.startswith("|"):
            continue  # a table's body: judged by its header row above
        line = QUOTED.sub(" ", line)
        for match in FIGURE.finditer(line):
            if not BOUND.search(line[max(0, match.start() - 25) : match.start()]):
                yield number, line[max(0, match.start() - 50) : match.end()].strip()


def _table_rows(lines: list[str]) -> Iterator[list[str]]:
    for line in lines:
        if not line.startswith("|"):
            return
        yield [cell.strip() for cell in line.strip().strip("|").split("|")]


def sources() -> Iterator[tuple[str, str]]:
    """(file relative to the repository, its prose) for every scanned file."""
    pages = [ROOT / "README.md", *ROOT.glob("baselines/**/*.md"), *ROOT.glob("docs/**/*.md")]
    for page in sorted(pages):
        relative = page.relative_to(ROOT).as_posix()
        if relative.startswith(("docs/_build/", "docs/environments/")) or relative == "docs/guides/cli.md":
            continue
        yield relative, markdown_prose(page.read_text())
    for module in sorted([*ROOT.glob("rollbot_gym/**/*.py"), *ROOT.glob("docs/_scripts/*.py")]):
        strings = [
            node.value
            for node in ast.walk(ast.parse(module.read_text()))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
        ]
        yield module.relative_to(ROOT).as_posix(), "\n".join(strings)
    for conf in sorted([*ROOT.glob("rollbot_gym/hyperparams/*.yml"), ROOT / "baselines" / "curve_tables.yml"]):
        comments = [line.partition("#")[2] for line in conf.read_text().splitlines() if "#" in line]
        yield conf.relative_to(ROOT).as_posix(), "\n".join(comments)


def allowed(path: str, context: str) -> bool:
    return any(file == path and phrase in context for file, phrase in ALLOWED)


def test_no_measured_figure_in_prose_without_a_generated_source():
    found = [
        f"{path}:{line}: ...{context}"
        for path, text in sources()
        for line, context in figures(text)
        if not allowed(path, context)
    ]
    assert not found, (
        "measured figures in prose: write them through their command's generated section or a substitution "
        "(docs/_scripts/numbers_of_results.py), point at the results page instead, or, for a parameter, a "
        "setting or a derivation, list the phrase in ALLOWED with why:\n" + "\n".join(found)
    )


def test_every_allowed_phrase_is_still_there():
    texts = dict(sources())
    gone = [f"{path}: {phrase!r}" for path, phrase in ALLOWED if phrase not in texts.get(path, "")]
    assert not gone, "entries of ALLOWED whose phrase is gone:\n" + "\n".join(gone)


@pytest.mark.parametrize(
    "text, caught",
    [
        ("the robot spends 3.54 J/m on these lines", True),
        ("from 0.140 × to 0.185 ×.", True),
        ("a worst error of 0.67 % of the path", True),
        ("PPO 1315 vs 941 steps/s", True),
        ("95 % success on the lines", True),
        ("a 5 ms × 4 step", False),
        ("spend at most 0.15 × the nominal robot's controller", False),
        ("success ≤ 1.1 × the best schedule", False),
        ("the headline's `1.98 J/m`", False),
        ("it spends {{ recommended_energy }} J/m", False),
        ("masses of 1 kg on 0.29 m", False),
    ],
)
def test_the_scan_tells_a_measurement_from_a_bound_a_product_and_a_substitution(text, caught):
    assert bool(list(figures(text))) is caught


def test_a_hand_written_table_of_figures_is_caught_by_its_header():
    text = "intro\n| policy | J/m |\n|---|---|\n| a | 3.1 |\n\n| kind | what |\n|---|---|\n| a | words |\n"
    assert list(figures(text)) == [(2, "| policy | J/m |")]


def test_generated_sections_and_code_are_not_prose():
    text = "<!-- t:start -->\n| 3.1 J/m |\n<!-- t:end -->\n```bash\necho 4 mm\n```\nthen 2 mm\n"
    assert [line for line, _ in figures(markdown_prose(text))] == [7]
