"""Speed of the environments, side by side in one run: steps per second and ratios.

Measured, each over --repeats interleaved rounds (medians reported):

- raw physics: mujoco.mj_step of each robot model for the env's substeps (frame_skip);
- env.step of each robot (unwrapped, and as gym.make returns it), and Gymnasium's Hopper-v5 as an
  outside reference; also the coarser physics step (timestep=0.005, frame_skip=4: the same 20 ms
  control step);
- the floor of any Python step around the same physics (FloorEnv: action check, the physics steps
  with their force and speed records, an info, and nothing else);
- vector envs of N robots: gym.make_vec sync and async, SB3 DummyVecEnv and SubprocVecEnv, and
  the native batched env (vector_entry_point) at several N;
- memory per robot of the batched env, and SB3 PPO's training throughput (same PPO settings and
  number of envs) on our env, through DummyVecEnv and through the native adapter
  (RollbotSb3VecEnv), and on Hopper.

    rollbot-gym bench-speed                # full table (a few minutes)
    rollbot-gym bench-speed --quick        # fewer repeats and sizes
    rollbot-gym bench-speed --profile      # where one env.step of the nominal robot spends its time
    rollbot-gym bench-speed --profile vss  # the same on another robot (pyinstrument)
    rollbot-gym bench-speed --no-ppo --vector-sizes 64 --check docs/results/speed.md

The tables go to stdout;
--readme FILE rewrites FILE's speed-table section, only when it is given. The vector-env and PPO
rows need Stable-Baselines3 (the train extra).

Ratios are against raw physics (single env) and against SyncVectorEnv (vector envs), always from
the same run. Steps per second are the machine's; the ratios are the code's, so --check FILE
compares them with the committed table and exits 1 naming each that moved by more than
--tolerance (a timing, so a script's check and never a test; 7 rounds, the default, keep a stray
slow round from tripping it). The benchmark itself is rollbot_gym.studies.speed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rollbot_gym.cli.common import command_parser
from rollbot_gym.model.robots import ROBOTS
from rollbot_gym.studies import speed
from rollbot_gym.tools.readme import read_section, write_section

PROFILE_STEPS = 20_000


def parser() -> argparse.ArgumentParser:
    full, quick = speed.Settings(), speed.Settings.quick()
    p = command_parser("bench-speed", __doc__)
    p.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    p.add_argument(
        "--repeats", type=int, default=None, help=f"interleaved rounds (default {full.repeats}, quick {quick.repeats})"
    )
    p.add_argument(
        "--vector-sizes",
        type=int,
        nargs="+",
        default=None,
        metavar="N",
        help=f"N for the vector envs (default {' '.join(map(str, full.sizes))}, "
        f"quick {' '.join(map(str, quick.sizes))})",
    )
    p.add_argument("--no-ppo", action="store_true", help="skip the SB3 PPO throughput")
    p.add_argument(
        "--ppo-envs",
        type=int,
        nargs="+",
        default=list(full.ppo_envs),
        metavar="N",
        help="n_envs of the PPO runs (default %(default)s)",
    )
    p.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help=f"Markdown file whose {speed.README_SECTION!r} section to rewrite with the tables "
        "(the PPO table stays on stdout)",
    )
    p.add_argument(
        "--check",
        type=Path,
        metavar="FILE",
        help=f"compare the ratios with FILE's {speed.README_SECTION!r} section; exit 1 if any moved "
        "by more than --tolerance",
    )
    p.add_argument("--tolerance", type=float, default=0.25, help="relative change --check allows (0.25)")
    p.add_argument(
        "--profile",
        nargs="?",
        const="nominal",
        choices=ROBOTS,
        metavar="ROBOT",
        help=f"only profile {PROFILE_STEPS} calls of env.step of ROBOT, one of {', '.join(ROBOTS)} "
        "(nominal if none is named; needs pyinstrument)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.profile:
        print(speed.profile_step(args.profile, PROFILE_STEPS))
        return 0
    changes: dict[str, Any] = {"ppo_envs": tuple(args.ppo_envs)}
    if args.repeats:
        changes["repeats"] = args.repeats
    if args.vector_sizes:
        changes["sizes"] = tuple(args.vector_sizes)
    settings = speed.Settings.quick(**changes) if args.quick else speed.Settings(**changes)

    text = speed.tables(speed.measure(settings))
    print(text)
    if args.readme:
        write_section(args.readme, speed.README_SECTION, text)
    if not args.no_ppo:
        fps = speed.ppo_throughput(settings.ppo_envs, settings.ppo_steps, settings.ppo_repeats)
        print("\n" + speed.ppo_text(fps, settings.ppo_steps, settings.ppo_repeats))
    if args.check:
        moved = speed.drifted(
            speed.ratios(read_section(args.check, speed.README_SECTION)), speed.ratios(text), args.tolerance
        )
        print(
            f"\n{len(moved)} ratios moved by more than {args.tolerance:.0%} from {args.check}'s table"
            + "".join(f"\n  {line}" for line in moved)
        )
        return 1 if moved else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
