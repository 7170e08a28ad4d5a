"""Record one seeded episode of a policy as a video, with the task drawn and the numbers on every frame.

    MUJOCO_GL=egl rollbot-gym record --policy controller --env-id rollbot_gym/RollbotNominal-v1 \\
        --seed 0 --out outputs/videos/controller.mp4

(``python scripts/record.py`` in a checkout is the same command.) It writes the one file ``--out``
names, relative to the working directory.

SPEC is a policy spec of :mod:`rollbot_gym.training.policies` (``controller``, ``controller:report``,
``sb3:PATH.zip`` with its ``VecNormalize`` sidecar, ``rllib:PATH``, ``random``, ``ppo``, ``sac``).
The video plays in real time at the env's ``render_fps`` (``--every K`` keeps every K-th frame at
``render_fps / K``); ``.gif`` gives a GIF, any other extension an ffmpeg video. Each frame shows the
reference, goal or commanded direction and the shell's trail (:mod:`rollbot_gym.envs.markers`), the
sim time, the step's tracking error (mm) and the energy charged so far (J). ``--compare SPEC2``
puts a second policy beside the first on the same seeded episode. Env arguments, the picture's
size among them, go through ``--env-kwargs``: ``--env-kwargs task=goal width=320 height=240``.
Offscreen rendering needs an OpenGL backend: ``MUJOCO_GL=egl`` on a headless machine. An ``sb3:``
agent is a pickle: record only agents you trust (:mod:`rollbot_gym.training.policies`).
"""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack
from itertools import islice

import gymnasium as gym

import rollbot_gym  # noqa: F401  (registers the environments)
from rollbot_gym.training.policies import PolicyUnavailable, load_policy, parse_env_kwargs, policy_label
from rollbot_gym.tools.video import episode_frames, side_by_side, write_video


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym record", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", required=True, metavar="SPEC", help="policy spec, e.g. controller or sb3:agent.zip")
    p.add_argument("--env-id", default="rollbot_gym/RollbotNominal-v1", help="(default %(default)s)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="environment arguments, e.g. task=goal width=320 height=240")
    p.add_argument("--seed", type=int, default=0, help="the episode's reset seed (default %(default)s)")
    p.add_argument("--out", required=True, help="output file: .mp4 (or another ffmpeg format) or .gif")
    p.add_argument("--compare", metavar="SPEC2", help="a second policy, shown to the right on the same episode")
    p.add_argument("--max-seconds", type=float, help="cut the episode after this much sim time (s)")
    p.add_argument("--every", type=int, default=1, metavar="K",
                   help="keep every K-th frame, written at render_fps / K (smaller GIFs; default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.every < 1:
        raise SystemExit("--every must be at least 1")
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    with ExitStack() as envs:
        episodes = []
        for spec in filter(None, (args.policy, args.compare)):  # every policy loaded before the first frame
            env = envs.enter_context(gym.make(args.env_id, render_mode="rgb_array", **env_kwargs))
            try:
                policy = load_policy(spec, env)
            except PolicyUnavailable as exc:
                print(f"cannot record {spec}: {exc}", file=sys.stderr)
                return 1
            episodes.append(episode_frames(env, policy, args.seed, args.max_seconds, title=policy_label(spec)))
        frames = side_by_side(list(episodes[0]), episodes[1]) if args.compare else episodes[0]
        fps = env.metadata["render_fps"] / args.every
        count = write_video(args.out, islice(frames, 0, None, args.every), fps)
    print(f"wrote {args.out}: {count} frames at {fps:g} fps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
