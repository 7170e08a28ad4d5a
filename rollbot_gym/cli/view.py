"""A live view for a desktop: MuJoCo's passive viewer, with a policy driving the env in real time.

    rollbot-gym view --policy controller --env-id rollbot_gym/RollbotNominal-v1

The window follows the shell and shows the task's markers and the trail; an episode that ends is
followed by a new one from reset(); closing the window stops the run. SPEC is a policy spec, as
the benchmark's. Writes nothing. MuJoCo's viewer needs a display: without one the command says so
and exits with status 1 (rollbot-gym record makes a video instead). On macOS, run it with mjpython
(MuJoCo's passive viewer requires it there). In Python: rollbot_gym.tools.viewer.view.
"""

from __future__ import annotations

import sys

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import DEFAULT_ENV_ID, add_env_id, command_parser
from rollbot_gym.tools.viewer import NoDisplay, view
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "view"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument("--policy", default="controller", metavar="SPEC", help="policy spec (default %(default)s)")
    add_env_id(p, DEFAULT_ENV_ID)
    p.add_argument(
        "--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="environment arguments, e.g. task=goal"
    )
    p.add_argument("--seed", type=int, help="seed of the first episode's reset (default: none)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        policy = PolicySpec.parse(args.policy)
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    try:
        view(policy, args.env_id, env_kwargs, args.seed)
    except (NoDisplay, AgentFileError, PolicyUnavailable) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
