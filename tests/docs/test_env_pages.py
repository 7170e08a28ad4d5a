"""Every registered env ID has its documentation page, generated from ``RollbotEnv``'s docstring.

The pages are written at every build (``docs/_scripts/gen_env_pages.py``, run by ``docs/conf.py``)
and not committed; these tests run the generator into a folder of their own.
"""

from __future__ import annotations

import gymnasium as gym
import pytest
from doc_pages import DOCS, script

import rollbot_gym

GYMNASIUM_SECTIONS = (
    "Description",
    "Action space",
    "Observation space",
    "Rewards",
    "Starting state",
    "Episode end",
    "Info",
    "Arguments",
    "Version history",
)


@pytest.fixture(scope="module")
def generator():
    return script("gen_env_pages")


@pytest.fixture(scope="module")
def pages(generator, tmp_path_factory):
    folder = tmp_path_factory.mktemp("environments")
    generator.write_pages(folder)
    return folder


def registered() -> list[str]:
    ids = {*rollbot_gym.ALL_ENV_IDS, *rollbot_gym.LOCKING_IDS}
    return sorted(ids | {env_id for env_id in gym.registry if env_id.startswith("rollbot_gym/")})


@pytest.mark.parametrize("env_id", registered())
def test_every_registered_id_has_a_page(pages, generator, env_id):
    page = pages / f"{generator.page_name(env_id)}.md"
    assert page.is_file(), f"no documentation page for the registered ID {env_id}"
    text = page.read_text()
    assert f'gym.make("{env_id}")' in text
    for section in ("Registered arguments", *GYMNASIUM_SECTIONS):
        assert f"\n## {section}\n" in text, f"{page.name} lacks the section {section!r}"
    for key, value in gym.spec(env_id).kwargs.items():
        assert f"| `{key}` | `{value!r}` |" in text, f"{page.name} does not list the registered {key}={value!r}"
    index = (pages / "index.md").read_text()
    assert f"[`{env_id}`]({generator.page_name(env_id)}.md)" in index, f"the env index does not list {env_id}"


@pytest.mark.parametrize("env_id", registered())
def test_each_page_shows_a_gif_that_exists(pages, generator, env_id):
    text = (pages / f"{generator.page_name(env_id)}.md").read_text()
    shown = [line for line in text.splitlines() if line.startswith("![") and line.endswith(".gif)")]
    assert len(shown) == 1, f"{env_id}: expected one GIF, found {shown}"
    gif = shown[0].rpartition("](../")[2].removesuffix(")")
    assert (DOCS / gif).is_file(), f"{env_id}'s page shows docs/{gif}, which does not exist"


def test_the_recommended_robot_is_marked_on_its_page_and_first_in_the_index(pages, generator):
    recommended = rollbot_gym.RECOMMENDED_ID
    page = (pages / f"{generator.page_name(recommended)}.md").read_text()
    assert ":::{admonition} The recommended robot" in page
    rows = [line for line in (pages / "index.md").read_text().splitlines() if line.startswith("| [`")]
    assert rows[0].startswith(f"| [`{recommended}`]") and "**recommended**" in rows[0]
    assert sum("**recommended**" in row for row in rows) == 1
    for env_id in registered():
        if env_id != recommended:
            assert "The recommended robot" not in (pages / f"{generator.page_name(env_id)}.md").read_text()


def test_a_newly_registered_id_gets_a_page_with_the_closest_gif(generator, tmp_path):
    env_id = "rollbot_gym/RollbotVSSLockingTest-v9"
    gym.register(
        env_id,
        entry_point=rollbot_gym.ENTRY_POINT,
        kwargs={**rollbot_gym.RECOMMENDED_KWARGS, "spring_stiffness": 800.0},
    )
    try:
        generator.write_pages(tmp_path)
        text = (tmp_path / "RollbotVSSLockingTest-v9.md").read_text()
    finally:
        del gym.registry[env_id]
    assert "`spring_stiffness` | `800.0`" in text
    assert "No recording of" in text and "closest robot" in text
    generator.write_pages(tmp_path)
    assert not (tmp_path / "RollbotVSSLockingTest-v9.md").exists(), "a page of an ID no longer registered stays"


def test_the_docstring_roles_become_myst_roles(pages):
    for page in pages.glob("*.md"):
        text = page.read_text()
        assert ":mod:`" not in text and ":class:`" not in text and ":data:`" not in text, page.name
    assert "{py:mod}`rollbot_gym.sim.servo`" in (pages / "RollbotNominal-v1.md").read_text()


def test_the_sections_come_from_the_docstring(generator):
    sections = generator.docstring_sections()
    missing = set(GYMNASIUM_SECTIONS) - set(sections)
    assert not missing, f"RollbotEnv's docstring lacks the sections {sorted(missing)}"
    assert all(body for body in sections.values())
