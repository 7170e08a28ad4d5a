"""Probe: where each validation line's energy goes in its first two seconds, and what a line's
outlier comes from (the controller-targets table's worst line).

For each line of the controller-targets study (the default controller on the recommended robot,
``randomize=True``), it prints the episode's energy per metre, the share spent in the first 2 s, how
far the spring bases travel then, and how often the mass setpoints reverse. Then, for the line given
(default: the worst by energy per metre), the same numbers with the controller's bias estimator off
and without its lead, to tell which part of the loop rings. It measures; it tunes nothing.

    python baselines/probes/start_transient.py [--line SEED]
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.agents.episodes import path_length
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.control.tunings import TUNINGS, Tuning
from rollbot_gym.studies.controller_targets import SEEDS

START = 2.0  # s: the start transient's window


def episode(env: gym.Env, tuning: Tuning | None, seed: int) -> dict[str, float]:
    """One line with the default controller (or ``tuning``): its energy and its first ``START`` s."""
    base = env.unwrapped
    controller = ComShiftController(env, tuning)
    observation, _ = env.reset(seed=seed)
    state, first = None, np.array([True])
    steps_at_start = int(round(START / base.dt))
    energy = early = 0.0
    bases, setpoints, path = [base.data.qpos[base.layout.base_qpos].copy()], [], [base.data.qpos[:2].copy()]
    worst = 0.0
    done, step = False, 0
    while not done:
        action, state = controller.predict(observation, state=state, episode_start=first)
        first = np.array([False])
        observation, _, terminated, truncated, info = env.step(action)
        done, step = terminated or truncated, step + 1
        energy += info["energy"]
        worst = max(worst, info["tracking_error"])
        path.append(base.data.qpos[:2].copy())
        if step <= steps_at_start:
            early += info["energy"]
            bases.append(base.data.qpos[base.layout.base_qpos].copy())
            setpoints.append(base.setpoint[:4].copy())
    moves = np.diff(np.array(setpoints), axis=0)
    return {
        "J/m": energy / path_length(np.array(path)),
        "J": energy,
        "J first 2 s": early,
        "base travel first 2 s (mm)": 1000 * float(np.abs(np.diff(np.array(bases), axis=0)).sum()),
        "setpoint reversals first 2 s (per mass)": float(np.mean((np.diff(np.sign(moves), axis=0) != 0).sum(0))),
        "largest error (mm)": 1000 * worst,
        "success": float(info["is_success"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--line", type=int, help="the line to take apart (default: the most J/m)")
    args = parser.parse_args()
    env = gym.make(rollbot_gym.RECOMMENDED_ID, randomize=True)
    rows = {seed: episode(env, None, seed) for seed in SEEDS}
    columns = list(next(iter(rows.values())))
    print("line  " + " | ".join(columns))
    for seed, row in rows.items():
        print(f"{seed}  " + " | ".join(f"{row[c]:.2f}" for c in columns))
    line = args.line if args.line is not None else max(rows, key=lambda s: rows[s]["J/m"])
    print(f"median J/m {np.median([r['J/m'] for r in rows.values()]):.2f}; line {line} taken apart:")
    adaptive = TUNINGS["adaptive"]
    variants = {
        "adaptive (the default)": adaptive,
        "bias estimator off": replace(adaptive, bias_time=0.0, bias_settle=0.0, bias_hold=0.0),
        "no lead": replace(adaptive, lead=False),
    }
    for label, tuning in variants.items():
        row = episode(env, tuning, line)
        print(f"  {label}: " + ", ".join(f"{c} {row[c]:.2f}" for c in columns))


if __name__ == "__main__":
    main()
