"""Record one seeded episode of a policy as a video, with the task drawn and the numbers on every frame.

    MUJOCO_GL=egl rollbot-gym record --policy controller --env-id rollbot_gym/RollbotNominal-v1 \\
        --seed 0 --out outputs/videos/controller.mp4

(In Python it is rollbot_gym.tools.video.record.) It writes the one file --out names, relative to the working
directory.

SPEC is a policy spec, as the benchmark's: controller, controller:report, sb3:PATH.zip (with its
sidecar and statistics), rllib:PATH, random, ppo, sac. The video plays in real time at the env's
render_fps (--every K keeps every K-th frame at render_fps / K); .gif gives a GIF, any other
extension an ffmpeg video. Each frame shows the reference, goal or commanded direction and the
shell's trail, the sim time, the step's tracking error (mm) and the energy charged so far (J).
--compare SPEC2 puts a second policy beside the first on the same seeded episode. Env arguments,
the picture's size among them, go through --env-kwargs: --env-kwargs task=goal width=320
height=240. Offscreen rendering needs an OpenGL backend: MUJOCO_GL=egl on a headless machine. An
sb3 agent is a pickle: record only agents you trust. A policy that cannot serve the env, or an
agent file that cannot be used, is named in one line and nothing is written (exit status 1).
"""

from __future__ import annotations

import sys

from rollbot_gym.agents.errors import AgentFileError, PolicyUnavailable
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.cli.common import DEFAULT_ENV_ID, add_env_id, command_parser
from rollbot_gym.tools.video import record
from rollbot_gym.training.hyperparams import parse_env_kwargs

NAME = "record"


def parser():
    p = command_parser(NAME, __doc__)
    p.add_argument("--policy", required=True, metavar="SPEC", help="policy spec, e.g. controller or sb3:agent.zip")
    add_env_id(p, DEFAULT_ENV_ID)
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="environment arguments, e.g. task=goal width=320 height=240",
    )
    p.add_argument("--seed", type=int, default=0, help="the episode's reset seed (default %(default)s)")
    p.add_argument("--out", required=True, metavar="FILE", help="output file: .mp4 (or another ffmpeg format) or .gif")
    p.add_argument("--compare", metavar="SPEC2", help="a second policy, shown to the right on the same episode")
    p.add_argument("--max-seconds", type=float, metavar="S", help="cut the episode after this much sim time (s)")
    p.add_argument(
        "--every",
        type=int,
        default=1,
        metavar="K",
        help="keep every K-th frame, written at render_fps / K (smaller GIFs; default %(default)s)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        if args.every < 1:
            raise ValueError("--every must be at least 1")
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        policy = PolicySpec.parse(args.policy)
        compare = PolicySpec.parse(args.compare) if args.compare else None
    except ValueError as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 2
    try:
        count, fps = record(
            policy,
            args.out,
            args.env_id,
            env_kwargs=env_kwargs,
            seed=args.seed,
            compare=compare,
            max_seconds=args.max_seconds,
            every=args.every,
        )
    except (AgentFileError, PolicyUnavailable) as exc:
        print(f"rollbot-gym {NAME}: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}: {count} frames at {fps:g} fps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
