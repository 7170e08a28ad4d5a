"""How close policies track to the least error any controller can reach, line by line.

    rollbot-gym tracking-floor --policies controller:adaptive --seeds 0..19 \\
        --env-kwargs randomize=True --readme baselines/README.md

For every seed and robot it resets the line task, takes the floor of that episode
(:func:`rollbot_gym.control.tracking_floor.tracking_floor`: what the masses' moment at the start and the
line's start at rest cost any controller), then runs each policy on the same episode and prints
its maximum tracking error beside the floor, both in % of the reference's path.
``--readme FILE`` rewrites FILE's section ``--section`` with the table.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from rollbot_gym.cli.benchmark import ENV_IDS, parse_seeds, seed_text
from rollbot_gym.training.metrics import episode_metrics, path_length, run_episode
from rollbot_gym.training.policies import load_policy, parse_env_kwargs, policy_label
from rollbot_gym.tools.readme import write_section
from rollbot_gym.control.tracking_floor import tracking_floor


def measure(robot: str, policies: list[str], seeds: list[int], env_kwargs: dict) -> np.ndarray:
    """Per seed: the path (m), the floor and each policy's maximum error (fractions of the path),
    shape ``(len(seeds), 2 + len(policies))``."""
    env = gym.make(ENV_IDS[robot], task="line", **env_kwargs)
    loaded = [load_policy(spec, env) for spec in policies]
    rows = []
    for seed in seeds:
        env.reset(seed=seed)
        floor = tracking_floor(env)
        episodes = [run_episode(env, policy, seed) for policy in loaded]
        path = path_length(episodes[0].reference_path)
        rows.append([path, floor / path] + [episode_metrics(e)["tracking_max_path"] for e in episodes])
    env.close()
    return np.array(rows)


def table(results: dict[str, np.ndarray], policies: list[str], seeds: list[int], bar: float) -> str:
    """Markdown: a row per seed (path, then per robot the floor and each policy, in %), and a line
    per robot with the largest of each and the policies' ratios to the floor."""
    labels = [policy_label(spec) for spec in policies]
    head = ["line (seed)", "path (m)"] + [f"{robot}: {name}" for robot in results for name in ["floor", *labels]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    first = next(iter(results.values()))
    for i, seed in enumerate(seeds):
        cells = [str(seed), f"{first[i, 0]:.3f}"]
        cells += [f"{100 * value:.3f} %" for rows in results.values() for value in rows[i, 1:]]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for robot, rows in results.items():
        floor = rows[:, 1]
        parts = [f"floor up to {100 * floor.max():.3f} % (line {seeds[int(floor.argmax())]}), above "
                 f"{100 * bar:g} % on {int((floor > bar).sum())} of {len(seeds)} lines"]
        for j, label in enumerate(labels):
            ratio = rows[:, 2 + j] / floor
            parts.append(f"{label} up to {100 * rows[:, 2 + j].max():.3f} %, above {100 * bar:g} % on "
                         f"{int((rows[:, 2 + j] > bar).sum())}, {ratio.min():.2f}-{ratio.max():.2f} x its line's floor")
        lines.append(f"- {robot}: " + "; ".join(parts) + ".")
    return "\n".join(lines) + "\n"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym tracking-floor", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", nargs="+", default=["controller:adaptive"], help="policy specs, as the benchmark's")
    p.add_argument("--robots", nargs="+", choices=list(ENV_IDS), default=list(ENV_IDS))
    p.add_argument("--seeds", nargs="+", default=["0..19"], help="integers and ranges such as 0..19 (default)")
    p.add_argument("--env-kwargs", nargs="*", default=["randomize=True"], metavar="KEY=VALUE",
                   help="env arguments (default randomize=True)")
    p.add_argument("--bar", type=float, default=0.003, help="maximum error asked for, a fraction of the path "
                                                             "(default 0.003: issue 23's 0.3 %%)")
    p.add_argument("--readme", type=Path, help="Markdown file whose section --section gets the table")
    p.add_argument("--section", default="tracking-floor")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    seeds = parse_seeds(args.seeds)
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    results = {robot: measure(robot, args.policies, seeds, env_kwargs) for robot in args.robots}
    command = "rollbot-gym tracking-floor " + shlex.join(sys.argv[1:] if argv is None else argv)
    text = (f"Made by `{command}`: the line task, seeds {seed_text(seeds)}, env arguments "
            f"{', '.join(args.env_kwargs) or 'none'}; maximum tracking error in % of each line's path.\n\n"
            + table(results, args.policies, seeds, args.bar))
    print(text)
    if args.readme:
        write_section(args.readme, args.section, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
