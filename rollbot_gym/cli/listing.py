"""What there is to run, each with a line of what it is. Writes nothing.

- the env IDs of the rollbot_gym namespace, read from Gymnasium's registry (so variants that
  another module registered show too);
- the robots and the tasks;
- the agents of --agents DIR (default baselines/agents of the working directory, where it exists),
  found by their sidecars; an agent whose files cannot be used says why in its line. Agents are
  not in the wheel; they are pickles, to be loaded only when trusted.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import gymnasium as gym

import rollbot_gym
from rollbot_gym.agents.errors import AgentFileError
from rollbot_gym.agents.sidecar import check_agent, find_agents, read_sidecar, sidecar_path
from rollbot_gym.cli.common import agents_folder, command_parser
from rollbot_gym.model.robots import ROBOTS
from rollbot_gym.sim.tasks import TASK_CLASSES

NAMESPACE = "rollbot_gym"
ROBOT_LINES = {
    "nominal": "no springs (report sec. 3.1); 4 mass setpoints",
    "spring": "a fixed spring in parallel with each mass actuator (sec. 3.2); 4 mass setpoints",
    "vss": "variable-stiffness springs, their bases actuated (sec. 3.3); 4 mass + 4 spring-base setpoints",
}


def env_line(env_id: str) -> str:
    """What a registered id is: its robot, its version's reward, and the kwargs it sets beyond them."""
    spec = gym.spec(env_id)
    kwargs = dict(spec.kwargs)
    robot = kwargs.pop("robot", "?")
    version = f"v{spec.version}" if spec.version is not None else ""
    for key in rollbot_gym.VERSIONS.get(version, {}):
        kwargs.pop(key, None)
    if version == rollbot_gym.LATEST or env_id in rollbot_gym.LOCKING_IDS:
        reward = "the current reward"
    elif version in rollbot_gym.VERSIONS:
        reward = f"the {version} reward (kept to reproduce its results)"
    else:
        reward = f"version {version or 'none'}"
    line = f"{robot} robot, {reward}"
    if env_id == rollbot_gym.RECOMMENDED_ID:
        line += ", the energy study's recommended configuration"
    elif env_id in rollbot_gym.LOCKING_IDS:
        line += ", the first energy study's recommendation (kept for its agents)"
    return line + "".join(f", {key}={value}" for key, value in kwargs.items())


def agent_line(sidecar: dict[str, Any]) -> str:
    """What an agent is, from its sidecar: algorithm, env, task, training."""
    task = sidecar["env_kwargs"].get("task", "line")
    how = "from scratch" if sidecar["from_scratch"] else "through a wrapper"
    return f"{sidecar['algo']} on {sidecar['env_id']}, task {task}, {sidecar['timesteps'] / 1e6:.1f} M steps, {how}"


def agents_lines(folder: Path) -> list[tuple[str, str]]:
    """``(name, line)`` per agent with a sidecar under ``folder``; a sidecar that does not read says why."""
    rows = []
    for agent in find_agents(folder):
        line = ""
        try:
            line = agent_line(read_sidecar(sidecar_path(agent)))
            check_agent(agent)
        except ModuleNotFoundError as exc:  # pyyaml: the train extra
            line = f"(its sidecar needs {exc.name}: pip install 'rollbot-gym[train]')"
        except AgentFileError as exc:  # a sidecar that does not read, or a model or statistics file
            which = "" if exc.path == agent else f"{exc.path.name}: "
            line = (f"{line}; " if line else "") + f"not usable: {which}{exc.problem}"
        rows.append((str(agent.relative_to(folder)), line))
    return rows


def section(title: str, rows: list[tuple[str, str]]) -> str:
    width = max((len(name) for name, _ in rows), default=0)
    return "\n".join([title, *(f"  {name:<{width}}  {line}" for name, line in rows)])


def parser():
    p = command_parser("list", __doc__)
    p.add_argument(
        "--agents",
        type=Path,
        metavar="DIR",
        help="folder of agents with sidecars (default baselines/agents here, where it exists)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.agents is not None and not args.agents.is_dir():
        print(f"rollbot-gym list: --agents {args.agents}: no such folder", file=sys.stderr)
        return 2
    folder = args.agents or agents_folder()
    ids = sorted(env_id for env_id in gym.registry if env_id.startswith(f"{NAMESPACE}/"))
    parts = [
        section("env IDs (gymnasium.make):", [(env_id, env_line(env_id)) for env_id in ids]),
        section("robots (robot=):", [(robot, ROBOT_LINES.get(robot, "")) for robot in ROBOTS]),
        section(
            "tasks (task=):",
            [(name, (cls.__doc__ or "").strip().splitlines()[0]) for name, cls in TASK_CLASSES.items()],
        ),
    ]
    if folder is None:
        parts.append("agents: none (no baselines/agents here; --agents DIR names a folder)")
    else:
        rows = agents_lines(folder)
        parts.append(section(f"agents in {folder} (sb3:PATH.zip):", rows) if rows else f"agents in {folder}: none")
    print("\n\n".join(parts))
    return 0
