"""The committed pages: one name per tool, the RL-library snippets as the tests run them, and the
link check that ``scripts/docs.sh`` runs on the built site."""

from __future__ import annotations

import re

import pytest
import readme_snippets
from doc_pages import DOCS, ROOT, run_page, script

OLD_NAMES = re.compile(r"python (?:-m rollbot_gym\.[\w.]+|scripts/(?!test_|mutation_)\w+\.py)|scripts/\w+\.py --")
GENERATED = ("environments", "guides/cli.md", "api/_autosummary", "_build")


def committed_pages():
    for page in sorted(DOCS.rglob("*.md")):
        relative = page.relative_to(DOCS).as_posix()
        if not relative.startswith(GENERATED):
            yield relative


def test_the_pages_name_every_tool_by_its_subcommand():
    found = [
        f"docs/{page}: {match}" for page in committed_pages() for match in OLD_NAMES.findall((DOCS / page).read_text())
    ]
    assert not found, "pages that name a script or module instead of rollbot-gym COMMAND:\n" + "\n".join(found)


LIBRARIES = {
    "SB3": "Stable-Baselines3",
    "rl-zoo3": "rl-zoo3",
    "RLlib": "RLlib",
    "CleanRL": "CleanRL",
    "TorchRL": "TorchRL",
    "skrl": "skrl",
    "Tianshou": "Tianshou",
}


@pytest.mark.parametrize("library", LIBRARIES)
def test_the_rl_library_snippets_are_the_ones_the_tests_run(library):
    """The tests of each library run the guide's snippet under its ``## <library>`` heading."""
    tested = readme_snippets.snippet(library)
    page = (DOCS / "guides" / "rl-libraries.md").read_text()
    heading = page.index(f"\n## {LIBRARIES[library]}\n")
    following = page.find("\n## ", heading + 1)
    assert f"\n{tested}```" in page[heading : following if following > 0 else None], (
        f"docs/guides/rl-libraries.md's {LIBRARIES[library]} section does not hold the tested snippet"
    )


def test_the_readme_quickstart_runs(tmp_path):
    """README.md's Python (the quickstart on the recommended robot) runs as it is written."""
    out = run_page(ROOT / "README.md", tmp_path)
    assert "J/m" in out


def test_the_link_check_finds_broken_files_and_anchors(tmp_path):
    check = script("check_links")
    (tmp_path / "sub").mkdir()
    (tmp_path / "index.html").write_text(
        '<a href="sub/page.html#there">ok</a> <a href="sub/page.html#nowhere">bad anchor</a>'
        '<a href="missing.html">missing</a> <img src="_images/x.png"> <a href="#top" id="top">self</a>'
        '<a href="https://example.org/">external</a> <a href="../outside.html">outside</a>'
    )
    (tmp_path / "sub" / "page.html").write_text('<section id="there"></section><a href="../index.html#top">back</a>')
    broken, external = check.broken_links(tmp_path)
    assert sorted(broken) == sorted(
        [
            "index.html: sub/page.html#nowhere (no anchor #nowhere)",
            "index.html: missing.html (no such file)",
            "index.html: _images/x.png (no such file)",
            "index.html: ../outside.html (outside the site)",
        ]
    )
    assert external == ["https://example.org/"]
