"""The README's "Use with other RL libraries" snippets, one per library, for the tests that run them."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = "## Use with other RL libraries"


def snippet(library: str) -> str:
    """The section's fenced block whose first line is ``# <library>``."""
    text = README.read_text()
    start = text.index(SECTION)
    end = text.find("\n## ", start + len(SECTION))
    blocks = re.findall(r"```(?:python|bash)\n(.*?)```", text[start : end if end > 0 else None], flags=re.S)
    found = [block for block in blocks if block.startswith(f"# {library}\n")]
    if len(found) != 1:
        raise LookupError(f"README.md's {SECTION!r} has {len(found)} snippets headed '# {library}', expected one")
    return found[0]


def run_python(library: str) -> dict[str, Any]:
    """Run the library's Python snippet; its variables, for the test's checks."""
    namespace: dict[str, Any] = {"__name__": f"readme_{library.lower()}"}
    exec(compile(snippet(library), f"README.md ({library} snippet)", "exec"), namespace)
    return namespace
