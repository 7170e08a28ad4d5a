"""Where a policy puts the VSS robot's spring bases, against where the springs would carry the load.

    rollbot-gym spring-bases --policies sb3:baselines/agents/ppo_vsslocking_line.zip \\
        "controller:improved,support,0.9" --env-id rollbot_gym/RollbotVSSLocking-v1 \\
        --env-kwargs timestep=0.005 frame_skip=4 --seed 0 --out baselines/curves/spring_bases.png

Runs one seeded episode per policy and plots, per spoke, the base's position ``q_s`` and the
position at which its spring would carry the spoke's whole load in the policy's own state,
``q - l_s + G / k`` (the support schedule's target, :func:`rollbot_gym.control.controllers.supporting_bases`
with the static and centripetal load and no clipping). It prints each policy's energy charged to
the mass motors and to the base drives, and how far its bases were from that target (RMS, mm).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np

import rollbot_gym  # noqa: F401  (registers the ids)
from rollbot_gym.model.analytic import spoke_loads
from rollbot_gym.cli.plot_curves import save_figure
from rollbot_gym.sim.observation import ANGULAR_VELOCITY_SCALE
from rollbot_gym.training.policies import load_policy, parse_env_kwargs, policy_label

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402


def base_record(env: gym.Env, policy, seed: int) -> dict[str, np.ndarray]:
    """One episode's time (s), base positions and load-carrying positions ``(n, 4)`` (m), and the
    energy charged to the mass motors and the base drives (J)."""
    core = env.unwrapped
    params, servo, blocks = core.params, core.servo, core.observation_structure
    if "spring_base_position" not in blocks or params.spring_stiffness <= 0:
        raise ValueError(f"{env.spec.id if env.spec else env} has no moving spring bases with a stiffness")
    observation, _ = env.reset(seed=seed)
    state, start, done = None, np.array([True]), False
    bases, targets, masses_energy, bases_energy = [], [], 0.0, 0.0
    while not done:
        up = -observation[blocks["gravity"]]
        omega = observation[blocks["angular_velocity"]] * ANGULAR_VELOCITY_SCALE
        q = servo.home[:4] + servo.span[:4] * observation[blocks["mass_position"]]
        load = spoke_loads(params.mass, -params.gravity[2] * up, omega, q)
        targets.append(q - params.spring_free_length + load / params.spring_stiffness)
        bases.append(servo.home[4:] + servo.span[4:] * observation[blocks["spring_base_position"]])
        action, state = policy.predict(observation, state=state, episode_start=start, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        start = np.array([False])
        masses_energy += info["energy_masses"]
        bases_energy += info["energy_bases"]
        done = terminated or truncated
    time = np.arange(len(bases)) * core.dt
    return {"time": time, "bases": np.array(bases), "targets": np.array(targets),
            "energy_masses": masses_energy, "energy_bases": bases_energy}


def plot(records: dict[str, dict[str, np.ndarray]], out: Path, title: str) -> Path:
    """Four panels, one per spoke: each policy's base position (solid) and its load-carrying
    position (dashed), in mm."""
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8), sharey=True)
    for (label, record), colour in zip(records.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"]):
        for spoke, ax in enumerate(axes):
            ax.plot(record["time"], record["bases"][:, spoke] * 1e3, color=colour, lw=1.4, label=f"{label}: base q_s")
            ax.plot(record["time"], record["targets"][:, spoke] * 1e3, color=colour, lw=1.0, ls="--",
                    label=f"{label}: q - l_s + G/k")
    for spoke, ax in enumerate(axes):
        ax.set(title=f"spoke {spoke + 1}", xlabel="time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("position on the spoke (mm)")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 4), fontsize=8)
    return save_figure(fig, out, title, legend_height=0.12)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rollbot-gym spring-bases", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", nargs="+", required=True, help="policy specs, as the benchmark's")
    p.add_argument("--env-id", default="rollbot_gym/RollbotVSSLocking-v1")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--title", default="")
    p.add_argument("--out", type=Path, help="image file to write (default: print the numbers only)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    records = {}
    for spec in args.policies:
        env = gym.make(args.env_id, **env_kwargs)
        record = base_record(env, load_policy(spec, env), args.seed)
        miss = np.sqrt(np.mean((record["bases"] - record["targets"]) ** 2)) * 1e3
        print(f"{policy_label(spec)}: mass motors {record['energy_masses']:.2f} J, base drives "
              f"{record['energy_bases']:.2f} J, bases off q - l_s + G/k by {miss:.1f} mm RMS")
        records[policy_label(spec)] = record
        env.close()
    if args.out:
        print(plot(records, args.out, args.title))
    return 0


if __name__ == "__main__":
    sys.exit(main())
