"""The "Other RL libraries" guide's snippets (docs/guides/rl-libraries.md), one per library, for the
tests that run them. The module keeps its name from when the README held them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

PAGE = Path(__file__).resolve().parents[1] / "docs" / "guides" / "rl-libraries.md"
README = PAGE  # the name of 0.2, when the snippets were the README's


def snippet(library: str) -> str:
    """The page's fenced block whose first line is ``# <library>``."""
    blocks = re.findall(r"```(?:python|bash)\n(.*?)```", PAGE.read_text(), flags=re.S)
    found = [block for block in blocks if block.startswith(f"# {library}\n")]
    if len(found) != 1:
        raise LookupError(f"docs/guides/rl-libraries.md has {len(found)} snippets headed '# {library}', expected one")
    return found[0]


def run_python(library: str) -> dict[str, Any]:
    """Run the library's Python snippet; its variables, for the test's checks."""
    namespace: dict[str, Any] = {"__name__": f"readme_{library.lower()}"}
    exec(compile(snippet(library), f"docs/guides/rl-libraries.md ({library} snippet)", "exec"), namespace)
    return namespace
