"""The documentation's pages and scripts, for the tests of ``tests/docs/``.

A page's runnable code is every ```` ```python ```` block, in order (a block shown but not run is
a ```` ```{code-block} python ````). :func:`run_page` runs them as one script in a fresh
interpreter, from a folder of the test's, with ``ROLLBOT_TUTORIAL_QUICK=1`` (the pages' shortened
budgets) and ``MUJOCO_GL=egl``, this checkout's package first on the path.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SCRIPTS = DOCS / "_scripts"
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```\s*$", flags=re.S | re.M)


def script(name: str) -> ModuleType:
    """One of ``docs/_scripts/*.py``, imported by path (they are not a package)."""
    qualified = f"docs_scripts_{name}"
    if qualified in sys.modules:
        return sys.modules[qualified]
    spec = importlib.util.spec_from_file_location(qualified, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[qualified] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def python_blocks(page: str | Path) -> list[str]:
    """The page's ```` ```python ```` blocks (relative to ``docs/``), in order."""
    return PYTHON_BLOCK.findall((DOCS / page).read_text())


def environment(**extra: str) -> dict[str, str]:
    """The environment of a page's process: this checkout first on the path, EGL, the quick budget."""
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env.update(MUJOCO_GL="egl", ROLLBOT_TUTORIAL_QUICK="1", **extra)
    return env


def run_page(page: str | Path, folder: Path, timeout: float = 600.0) -> str:
    """Run the page's Python blocks as one script in ``folder``; its stdout (raises on failure)."""
    blocks = python_blocks(page)
    if not blocks:
        raise LookupError(f"docs/{page} has no ```python blocks")
    source = folder / f"{Path(page).stem}.py"
    source.write_text("\n\n".join(blocks))
    done = subprocess.run(
        [sys.executable, str(source)], cwd=folder, env=environment(), capture_output=True, text=True, timeout=timeout
    )
    if done.returncode != 0:
        raise AssertionError(f"docs/{page}'s code failed (exit {done.returncode}):\n{done.stderr[-6000:]}")
    return done.stdout


@functools.cache
def offscreen_rendering() -> str:
    """``""`` where a fresh process renders an env offscreen with ``MUJOCO_GL=egl``, else why not."""
    probe = textwrap.dedent("""
        import gymnasium as gym
        import rollbot_gym
        env = gym.make("rollbot_gym/RollbotNominal-v1", render_mode="rgb_array", width=32, height=24)
        env.reset(seed=0)
        assert env.render().shape == (24, 32, 3)
    """)
    done = subprocess.run([sys.executable, "-c", probe], env=environment(), capture_output=True, text=True, timeout=300)
    return "" if done.returncode == 0 else (done.stderr.strip().splitlines() or ["no output"])[-1]
