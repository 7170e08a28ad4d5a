"""Mutation testing: change one operator or constant of a module at a time and see whether the tests notice.

Each mutant is one small change to the module's syntax tree (``+`` <-> ``-``, ``*`` <-> ``/``, ``<``
<-> ``<=``, ``==`` <-> ``!=``, ``and`` <-> ``or``, ``True`` <-> ``False``, a number ``c`` -> ``c + 1``
or ``0`` -> ``1``, ``min`` <-> ``max``, a dropped ``not``). It is written into a private copy of the
checkout (the working tree is never touched, so others can keep working in it) and the chosen tests
run there with a timeout: a failing or timed-out run kills the mutant, a passing one lets it survive.
Survivors are listed with their source line, to be judged equivalent (no test could tell) or a gap
in the tests. Not part of the test suite or CI: it takes minutes.

    .venv/bin/python scripts/mutation_test.py rollbot_gym/sim/tasks.py \\
        --tests tests/envs/test_hardening.py tests/envs/test_env_physics.py -k "task or success or option"

Runs at ``nice 10``, one test run at a time; ``--max`` samples mutants evenly for a quicker look.
"""

from __future__ import annotations

import argparse
import ast
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COPIED = ("rollbot_gym", "envs_assets", "tests", "scripts", "baselines", "pyproject.toml")
DEFAULT_MODULES = (
    "rollbot_gym/sim/energy.py",
    "rollbot_gym/sim/tasks.py",
    "rollbot_gym/sim/servo.py",
    "rollbot_gym/sim/observation.py",
    "rollbot_gym/sim/core.py",
    "rollbot_gym/envs/rollbot.py",
    "rollbot_gym/envs/vector.py",
    "rollbot_gym/training/wrappers.py",
)

SWAPS = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Div,
    ast.Div: ast.Mult,
    ast.Pow: ast.Mult,
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
    ast.In: ast.NotIn,
    ast.NotIn: ast.In,
    ast.And: ast.Or,
    ast.Or: ast.And,
    ast.USub: ast.UAdd,
}
CALL_SWAPS = {"min": "max", "max": "min", "minimum": "maximum", "maximum": "minimum", "any": "all", "all": "any"}


@dataclass(frozen=True)
class Mutant:
    index: int  # of the site, in the module's walk order
    line: int
    description: str


def _docstring_constants(tree: ast.AST) -> set[int]:
    """ids of the string constants that are docstrings (never mutated)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                found.add(id(first.value))
    return found


def _mutation(node: ast.AST, skip: set[int]) -> str | None:
    """What mutating ``node`` does, or None if it is not a mutation site."""
    if isinstance(node, (ast.BinOp, ast.AugAssign, ast.UnaryOp, ast.BoolOp)) and type(node.op) in SWAPS:
        return f"{type(node.op).__name__} -> {SWAPS[type(node.op)].__name__}"
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return "drop not"
    if isinstance(node, ast.Compare) and type(node.ops[0]) in SWAPS:
        return f"{type(node.ops[0]).__name__} -> {SWAPS[type(node.ops[0])].__name__}"
    if isinstance(node, ast.Constant) and id(node) not in skip:
        if isinstance(node.value, bool):
            return f"{node.value} -> {not node.value}"
        if isinstance(node.value, (int, float)):
            return f"{node.value!r} -> {_new_number(node.value)!r}"
    if isinstance(node, ast.Call):
        name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
        if name in CALL_SWAPS:
            return f"{name} -> {CALL_SWAPS[name]}"
    return None


def _new_number(value: int | float) -> int | float:
    return 1 if value == 0 else value + 1 if isinstance(value, int) else value * 2


def _apply(node: ast.AST) -> None:
    """Mutate ``node`` in place (see :func:`_mutation`)."""
    if isinstance(node, (ast.BinOp, ast.AugAssign, ast.UnaryOp, ast.BoolOp)) and type(node.op) in SWAPS:
        node.op = SWAPS[type(node.op)]()
    elif isinstance(node, ast.Compare):
        node.ops[0] = SWAPS[type(node.ops[0])]()
    elif isinstance(node, ast.Constant):
        node.value = (not node.value) if isinstance(node.value, bool) else _new_number(node.value)
    elif isinstance(node, ast.Call):
        if isinstance(node.func, ast.Attribute):
            node.func.attr = CALL_SWAPS[node.func.attr]
        else:
            node.func.id = CALL_SWAPS[node.func.id]


def _sites(tree: ast.AST) -> list[ast.AST]:
    skip = _docstring_constants(tree)
    return [node for node in ast.walk(tree) if _mutation(node, skip) is not None]


def mutants(source: str) -> list[Mutant]:
    """Every mutant of a module's source, in walk order."""
    tree = ast.parse(source)
    skip = _docstring_constants(tree)
    return [Mutant(i, node.lineno, _mutation(node, skip)) for i, node in enumerate(_sites(tree))]


def mutated_source(source: str, index: int) -> str:
    """The module's source with site ``index`` mutated (through ``ast.unparse``: comments are lost)."""
    tree = ast.parse(source)
    node = _sites(tree)[index]
    # A not dropped: replace the UnaryOp by its operand in its parent.
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        for parent in ast.walk(tree):
            for field, value in ast.iter_fields(parent):
                if value is node:
                    setattr(parent, field, node.operand)
                elif isinstance(value, list) and any(item is node for item in value):
                    setattr(parent, field, [node.operand if item is node else item for item in value])
    else:
        _apply(node)
    return ast.unparse(ast.fix_missing_locations(tree))


def run_tests(workdir: Path, tests: list[str], keyword: str | None, timeout: float) -> str:
    """``"passed"``, ``"failed"`` or ``"timeout"`` of the tests in ``workdir``."""
    command = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    if keyword:
        command += ["-k", keyword]
    # The suite's kernels run with bounds checks (tests/conftest.py); the copy keeps their cache.
    env = {
        **os.environ,
        "PYTHONPATH": str(workdir),
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "NUMBA_CACHE_DIR": str(workdir / ".numba_cache"),
    }
    try:
        result = subprocess.run(
            command, cwd=workdir, env=env, capture_output=True, timeout=timeout, preexec_fn=lambda: os.nice(10)
        )
    except subprocess.TimeoutExpired:
        return "timeout"
    return "passed" if result.returncode == 0 else "failed"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("modules", nargs="*", default=list(DEFAULT_MODULES), help="module paths, relative to the checkout")
    p.add_argument("--tests", nargs="+", default=["tests/envs/test_hardening.py"], help="test files to run per mutant")
    p.add_argument("-k", dest="keyword", help="pytest -k expression choosing a fast subset")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds per test run; past it the mutant is killed")
    p.add_argument("--max", type=int, help="at most this many mutants per module, sampled evenly")
    p.add_argument(
        "--lines",
        type=lambda text: {int(n) for n in text.split(",")},
        help="only the mutants on these source lines, e.g. 53,67 (to re-check survivors)",
    )
    p.add_argument("--list", action="store_true", help="list the mutants and stop")
    args = p.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # so that the private copy is removed

    with tempfile.TemporaryDirectory(prefix="rollbot_mutants_") as tmp:
        work = Path(tmp)
        for name in COPIED:
            source = ROOT / name
            if source.is_dir():
                shutil.copytree(source, work / name, ignore=shutil.ignore_patterns("__pycache__", "agents"))
            elif source.exists():
                shutil.copy2(source, work / name)
        if not args.list and run_tests(work, args.tests, args.keyword, args.timeout) != "passed":
            print("the tests fail (or time out) on the unmutated code: fix that first", file=sys.stderr)
            return 2
        totals = {"failed": 0, "timeout": 0, "passed": 0}
        survivors = []
        for module in args.modules:
            original = (ROOT / module).read_text()
            lines = original.splitlines()
            chosen = [m for m in mutants(original) if not args.lines or m.line in args.lines]
            if args.max and len(chosen) > args.max:
                chosen = [chosen[round(i * (len(chosen) - 1) / (args.max - 1))] for i in range(args.max)]
            print(f"{module}: {len(chosen)} mutants", flush=True)
            for mutant in chosen:
                where = f"{module}:{mutant.line}: {mutant.description}"
                if args.list:
                    print(f"  {where}")
                    continue
                (work / module).write_text(mutated_source(original, mutant.index))
                start = time.perf_counter()
                outcome = run_tests(work, args.tests, args.keyword, args.timeout)
                totals[outcome] += 1
                verdict = {"failed": "killed", "timeout": "killed (timeout)", "passed": "SURVIVED"}[outcome]
                print(f"  {verdict:16} {where}  ({time.perf_counter() - start:.0f} s)", flush=True)
                if outcome == "passed":
                    survivors.append(f"{where}\n      {lines[mutant.line - 1].strip()}")
            (work / module).write_text(original)
        if args.list:
            return 0
        total = sum(totals.values())
        killed = totals["failed"] + totals["timeout"]
        print(
            f"\n{killed}/{total} killed ({100 * killed / max(total, 1):.0f} %), "
            f"{totals['timeout']} of them by timeout; {totals['passed']} survived"
        )
        for survivor in survivors:
            print(f"  survived: {survivor}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
