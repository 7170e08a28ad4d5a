"""One Markdown page per registered env ID, generated from ``RollbotEnv``'s docstring.

As Gymnasium's ``docs/_scripts/gen_mds.py`` does for its envs: the class docstring is Markdown in
Gymnasium's sections (``## Description``, ``## Action space``, ...), and each page is that
docstring under the ID's own facts: the ``gym.make`` line, the kwargs the ID is registered with,
its spaces, the controller's defaults on it, a GIF of the robot and the versions of its family.
``conf.py`` runs :func:`write_pages` at every build, into ``docs/environments/`` (not committed);
``tests/docs/test_env_pages.py`` checks that every registered ID gets its page.

    python docs/_scripts/gen_env_pages.py [FOLDER]   # writes the pages alone (default docs/environments)
"""

from __future__ import annotations

import inspect
import re
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym

import rollbot_gym
from rollbot_gym.envs import RollbotEnv

DOCS = Path(__file__).resolve().parents[1]
NAMESPACE = "rollbot_gym"
ROLE = re.compile(r":(mod|class|func|data|meth|attr|obj|exc):`([^`]+)`")  # RST roles -> MyST's {py:role}


@dataclass(frozen=True)
class Gif:
    """A recording in ``docs/`` and what it shows."""

    file: str
    shows: str
    command: str


def _record(env_id: str, gif: str, policy: str = "controller", extra: str = "", seed: int = 1) -> str:
    return (
        f"MUJOCO_GL=egl rollbot-gym record --policy {policy} {extra}--env-id {env_id} "
        f"--env-kwargs width=240 height=180 --seed {seed} --max-seconds 9 --every 5 --out docs/{gif}"
    )


GIFS = {
    "rollbot_gym/RollbotNominal-v1": Gif(
        "controller_line.gif",
        "the COM-shift controller (`controller`) on this robot's line task, seed 1",
        _record("rollbot_gym/RollbotNominal-v1", "controller_line.gif"),
    ),
    "rollbot_gym/RollbotSpring-v1": Gif(
        "controller_line_spring.gif",
        "the COM-shift controller (`controller`) on this robot's line task, seed 1",
        _record("rollbot_gym/RollbotSpring-v1", "controller_line_spring.gif"),
    ),
    "rollbot_gym/RollbotVSS-v1": Gif(
        "controller_line_vss.gif",
        "the COM-shift controller (`controller`) on this robot's line task, seed 1",
        _record("rollbot_gym/RollbotVSS-v1", "controller_line_vss.gif"),
    ),
    "rollbot_gym/RollbotVSSLocking-v2": Gif(
        "controller_line_vsslocking_v2.gif",
        "the COM-shift controller (`controller`: here the `support` schedule, the springs carrying the loads) "
        "on this robot's line task, seed 1",
        _record("rollbot_gym/RollbotVSSLocking-v2", "controller_line_vsslocking_v2.gif"),
    ),
    "rollbot_gym/RollbotVSSLocking-v1": Gif(
        "springs_agent_vs_support.gif",
        "the PPO agent `ppo_vsslocking_line` (left) and the controller's support schedule at 90 % (right, 0.2's "
        "tuning and the servo's own spring feed-forward, as the learning page's) on the same line, seed 0",
        "MUJOCO_GL=egl rollbot-gym record --policy sb3:baselines/agents/ppo_vsslocking_line.zip "
        '--compare "controller:improved,support,0.9,measured" --env-id rollbot_gym/RollbotVSSLocking-v1 '
        "--env-kwargs width=240 height=180 timestep=0.005 frame_skip=4 --seed 0 --max-seconds 9 --every 5 "
        "--out docs/springs_agent_vs_support.gif",
    ),
    "rollbot_gym/RollbotNominalTerrain-v0": Gif(
        "terrain_report_vs_slope.gif",
        "the report's controller (`controller:report`, left) and the slope-aware controller (`controller:slope`, "
        "this ID's default, right) on the same line straight up a 2.5 degree grade, seed 1",
        "MUJOCO_GL=egl rollbot-gym record --policy controller:report --compare controller:slope "
        "--env-id rollbot_gym/RollbotNominalTerrain-v0 --env-kwargs grade_deg=2.5 uphill_deg=-17.8 roughness=0.0 "
        "width=240 height=180 timestep=0.005 frame_skip=4 --seed 1 --max-seconds 12 --every 8 "
        "--out docs/terrain_report_vs_slope.gif",
    ),
    "rollbot_gym/RollbotVSSLockingTerrain-v0": Gif(
        "terrain_agent_vs_report_vsslocking.gif",
        "the shipped terrain agent `ppo_residual_vsslockingterrain_line` (PPO as a residual on the slope-aware "
        "controller, left) and the report's controller (`controller:report`, right) on the same line straight up "
        "a 2.5 degree grade, seed 1",
        "MUJOCO_GL=egl rollbot-gym record --policy sb3:baselines/agents/ppo_residual_vsslockingterrain_line.zip "
        "--compare controller:report --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 --env-kwargs grade_deg=2.5 "
        "uphill_deg=-17.8 roughness=0.0 randomize=False width=240 height=180 timestep=0.005 frame_skip=4 --seed 1 "
        "--max-seconds 12 --every 8 --out docs/terrain_agent_vs_report_vsslocking.gif",
    ),
}
# What each family of IDs is (the name between "Rollbot" and the version).
FAMILIES = {
    "Nominal": "the nominal robot: no springs (report sec. 3.1)",
    "Spring": "a fixed-stiffness spring in parallel with each mass actuator (report sec. 3.2)",
    "VSS": "variable-stiffness springs: springs whose bases are actuated too (report sec. 3.3), on direct-drive "
    "base motors",
    "VSSLocking": "the VSS robot with stiff springs on self-locking spring-base drives, which hold a load without "
    "power: the energy study's configuration",
    "NominalTerrain": "the nominal robot on slopes and rough ground: each episode draws a grade, its uphill "
    "direction and a relief (rollbot_gym.sim.terrain)",
    "VSSLockingTerrain": "RollbotVSSLocking-v2's configuration, the robot recommended on flat ground, on slopes and "
    "rough ground: each episode draws a grade, its uphill direction and a relief (rollbot_gym.sim.terrain)",
}
VERSION_MEANING = {
    "VSSLocking": "the suffix numbers the configuration (the spring stiffness), every version on the current `-v1` "
    "reward",
    "NominalTerrain": "the suffix numbers the terrain ID's versions (its ground's draws and the reward), from `-v0`",
    "VSSLockingTerrain": "the suffix numbers the terrain ID's versions (its ground's draws and the reward), from `-v0`",
}
DEFAULT_VERSION_MEANING = "the suffix is the reward's version (`-v1` the current reward, `-v0` the first release's)"


# -- what the package registers -----------------------------------------------------------------
def registered_ids() -> list[str]:
    """Every ID of the package's namespace: the recommended one first, then the robots' latest
    versions, the other configurations, the older versions, and any other ID registered under it."""
    ids = [rollbot_gym.RECOMMENDED_ID, *rollbot_gym.ENV_IDS, *rollbot_gym.LOCKING_IDS, *rollbot_gym.TERRAIN_IDS]
    ids += list(rollbot_gym.ALL_ENV_IDS)
    ids += sorted(env_id for env_id in gym.registry if env_id.startswith(f"{NAMESPACE}/"))
    return list(dict.fromkeys(ids))


def page_name(env_id: str) -> str:
    """``rollbot_gym/RollbotVSS-v1`` -> ``RollbotVSS-v1``: the page's file stem."""
    return env_id.rpartition("/")[2]


def family(env_id: str) -> tuple[str, str]:
    """``rollbot_gym/RollbotVSSLocking-v2`` -> ``("VSSLocking", "v2")``."""
    name, _, version = page_name(env_id).rpartition("-")
    return name.removeprefix("Rollbot"), version


def registered_kwargs(env_id: str) -> dict:
    return dict(gym.spec(env_id).kwargs)


# -- the docstring --------------------------------------------------------------------------------
def docstring_sections() -> dict[str, str]:
    """``RollbotEnv``'s docstring as ``{section title: Markdown body}``, in order; its RST roles
    (``:class:`x```) turned into MyST's (``{py:class}`x```), so they link into the API reference."""
    text = ROLE.sub(r"{py:\1}`\2`", inspect.getdoc(RollbotEnv) or "")
    sections: dict[str, str] = {}
    title = None
    for line in text.splitlines():
        if line.startswith("## "):
            title = line[3:].strip()
            sections[title] = ""
        elif title is not None:
            sections[title] += line + "\n"
    return {name: body.strip() for name, body in sections.items()}


# -- the facts of one ID ------------------------------------------------------------------------------
@dataclass
class Facts:
    env_id: str
    kwargs: dict
    action_space: str
    observation_space: str
    goal_observation: str
    stiffness: float
    controller: str


def facts(env_id: str) -> Facts:
    """What the page says of ``env_id``, read off an instance (no rendering)."""
    with warnings.catch_warnings():  # Gymnasium's note that -v0 is out of date: these pages document it
        warnings.simplefilter("ignore", DeprecationWarning)
        return _facts(env_id)


def _facts(env_id: str) -> Facts:
    from rollbot_gym.control.controllers import ComShiftController

    with gym.make(env_id) as env:
        base = env.unwrapped
        controller = ComShiftController(env).description
        action, observation = env.action_space, env.observation_space
        stiffness = float(base.params.spring_stiffness)
    with gym.make(env_id, task="goal") as env:
        goal = env.observation_space
    return Facts(
        env_id, registered_kwargs(env_id), _space(action), _space(observation), _space(goal), stiffness, controller
    )


def _space(space: gym.spaces.Box) -> str:
    low, high = float(space.low.flat[0]), float(space.high.flat[0])
    return f"Box({low:g}, {high:g}, {space.shape}, {space.dtype})"


def gif_for(env_id: str) -> tuple[Gif, str]:
    """The recording of ``env_id``'s robot, and a note when it is another ID's."""
    if env_id in GIFS:
        return GIFS[env_id], ""
    name, version = family(env_id)
    same_robot = [other for other in GIFS if family(other)[0] == name]
    if same_robot and name not in VERSION_MEANING:
        other = same_robot[0]
        return GIFS[other], (
            f"The recording is of [`{other}`]({page_name(other)}.md): the same robot and dynamics, "
            f"only the reward differs, so an episode looks the same."
        )
    robot = registered_kwargs(env_id).get("robot", "nominal")
    closest = {
        "nominal": "rollbot_gym/RollbotNominal-v1",
        "spring": "rollbot_gym/RollbotSpring-v1",
        "vss": "rollbot_gym/RollbotVSS-v1",
    }.get(robot, "rollbot_gym/RollbotNominal-v1")
    if registered_kwargs(env_id).get("base_drive") == "self_locking":
        closest = rollbot_gym.RECOMMENDED_ID
    return GIFS[closest], (
        f"No recording of `{env_id}` yet; the closest robot recorded is [`{closest}`]({page_name(closest)}.md)."
    )


def _value(value) -> str:
    return f"`{value!r}`"


# -- the pages ----------------------------------------------------------------------------------------
def env_page(env_id: str, sections: dict[str, str], ids: list[str]) -> str:
    info = facts(env_id)
    name, version = family(env_id)
    gif, gif_note = gif_for(env_id)
    recommended = env_id == rollbot_gym.RECOMMENDED_ID
    lines = [f"# {page_name(env_id)}", ""]
    if recommended:
        lines += [
            ":::{admonition} The recommended robot",
            ":class: tip",
            f"`{env_id}` is the robot to start with: the configuration that spends the least energy "
            "per metre of the energy study, with the nominal parameters and under domain randomisation. "
            "[Which robot should I use?](../getting-started.md#which-robot-should-i-use)",
            ":::",
            "",
        ]
    lines += [
        f"{FAMILIES.get(name, 'a configuration of RollbotEnv')[0].upper()}"
        f"{FAMILIES.get(name, 'a configuration of RollbotEnv')[1:]}.",
        "",
        f"![{page_name(env_id)}: {gif.shows}](../{gif.file})",
        "",
        f"*{gif.shows[0].upper()}{gif.shows[1:]}.* Made by `{gif.command}`." + (f" {gif_note}" if gif_note else ""),
        "",
    ]
    lines += [
        "| | |",
        "|---|---|",
        f'| Make | `gym.make("{env_id}")` |',
        f'| Many at once | `gym.make_vec("{env_id}", num_envs=64)` (the batched env) |',
        "| Import | `import rollbot_gym` (or the ID with the prefix `rollbot_gym:`) |",
        f"| Action space | `{info.action_space}` |",
        f"| Observation space | `{info.observation_space}` on `line` and `velocity`, "
        f"`{info.goal_observation}` on `goal` |",
        f"| Spring stiffness | {info.stiffness:g} N/m |",
        f"| `ComShiftController(env)` | {info.controller} |",
        f"| Entry point | `{gym.spec(env_id).entry_point}` (vector: `{gym.spec(env_id).vector_entry_point}`) |",
        "",
    ]
    lines += [
        "```python",
        "import gymnasium as gym",
        "import rollbot_gym  # registers the IDs",
        "",
        f'env = gym.make("{env_id}")',
        "obs, info = env.reset(seed=0)",
        "```",
        "",
    ]
    lines += [
        "## Registered arguments",
        "",
        "What `gym.make` passes to `RollbotEnv` for this ID; every other argument has its default "
        "(see Arguments below). Keyword arguments of `gym.make` override them.",
        "",
        "| argument | value |",
        "|---|---|",
    ]
    lines += [f"| `{key}` | {_value(value)} |" for key, value in info.kwargs.items()]
    lines += [""]
    for title, body in sections.items():
        if title.lower() == "version history":
            lines += version_history(env_id, body, ids)
        else:
            lines += [f"## {title}", "", body, ""]
    return "\n".join(lines).rstrip() + "\n"


def version_history(env_id: str, body: str, ids: list[str]) -> list[str]:
    name, version = family(env_id)
    relatives = sorted((other for other in ids if family(other)[0] == name), key=lambda i: family(i)[1], reverse=True)
    own = registered_kwargs(env_id)
    lines = [
        "## Version history",
        "",
        f"This page is `-{version}`; for `Rollbot{name}` {VERSION_MEANING.get(name, DEFAULT_VERSION_MEANING)}.",
        "",
        "| ID | registered arguments that differ from this one's |",
        "|---|---|",
    ]
    for other in relatives:
        kwargs = registered_kwargs(other)
        changed = {k: v for k, v in kwargs.items() if own.get(k) != v}
        changed |= {k: "(default)" for k in own if k not in kwargs}
        cell = ", ".join(f"`{k}={v!r}`" if v != "(default)" else f"`{k}` at its default" for k, v in changed.items())
        link = f"`{other}` (this page)" if other == env_id else f"[`{other}`]({page_name(other)}.md)"
        lines.append(f"| {link} | {cell or 'none'} |")
    lines += ["", "The class's history, every ID's:", "", body, ""]
    return lines


def index_page(ids: list[str]) -> str:
    lines = [
        "# Environments",
        "",
        "One page per registered ID, generated at every build from the docstring of "
        "{py:class}`rollbot_gym.envs.RollbotEnv` (as Gymnasium's pages are from its env classes). Every ID "
        "is `RollbotEnv` with the registered arguments on its page; `gym.make(ID, key=value)` changes any "
        "of them. The version suffix means two things: on `RollbotNominal`, `RollbotSpring` and "
        "`RollbotVSS` it is the reward's version (`-v1` the current reward, `-v0` the first release's); "
        "on `RollbotVSSLocking` it numbers the configuration (`-v1` 400 N/m springs, `-v2` 1600 N/m), "
        "both on the current reward.",
        "",
        "| ID | robot | actions | note |",
        "|---|---|---|---|",
    ]
    for env_id in ids:
        name, version = family(env_id)
        note = "**recommended**: the least energy" if env_id == rollbot_gym.RECOMMENDED_ID else ""
        if version == "v0" and name not in VERSION_MEANING:
            note = "the first release's reward"
        actions = 8 if registered_kwargs(env_id).get("robot") == "vss" else 4
        robot = FAMILIES.get(name, "a configuration of RollbotEnv")
        if name == "VSSLocking":
            robot += f", {registered_kwargs(env_id)['spring_stiffness']:g} N/m"
        lines.append(f"| [`{env_id}`]({page_name(env_id)}.md) | {robot} | {actions} | {note} |")
    lines += ["", "```{toctree}", ":hidden:", "", *map(page_name, ids), "```", ""]
    return "\n".join(lines)


def _write(path: Path, text: str) -> None:
    """Write ``text`` unless the file holds it already (Sphinx then keeps its cached page)."""
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def write_pages(folder: str | Path) -> list[Path]:
    """``index.md`` and one page per registered ID in ``folder``; pages of IDs no longer registered go."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    ids, sections = registered_ids(), docstring_sections()
    written = [folder / "index.md"]
    _write(written[0], index_page(ids))
    for env_id in ids:
        written.append(folder / f"{page_name(env_id)}.md")
        _write(written[-1], env_page(env_id, sections, ids))
    for stale in set(folder.glob("*.md")) - set(written):
        stale.unlink()
    return written


if __name__ == "__main__":
    for path in write_pages(sys.argv[1] if len(sys.argv) > 1 else DOCS / "environments"):
        print(path)
