"""Where a policy puts the VSS robot's spring bases, against where the springs would carry the load.

:func:`base_record` runs one seeded episode and records, per spoke, the base's position ``q_s`` and
the position at which its spring would carry the spoke's whole load in the policy's own state,
``q - l_s + G / k`` (the support schedule's target, :func:`rollbot_gym.control.schedules.supporting_bases`
with the static and centripetal load and no clipping), with the energy charged to the mass motors
and to the base drives. :func:`spring_bases` does so for several policies on one env,
:func:`summary_line` says where each one's energy went and how far its bases were from that target
(RMS, mm), :func:`plot` draws them (matplotlib: the ``plots`` extra).

    >>> from rollbot_gym.studies.spring_bases import spring_bases, summary_line
    >>> records = spring_bases(["controller:improved,support"], "rollbot_gym/RollbotVSSLocking-v2", seed=0)
    >>> print(summary_line("support", records["controller:improved,support"]))  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

import rollbot_gym  # noqa: F401  (registers the ids)
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.model.analytic import spoke_loads
from rollbot_gym.sim.observation import ANGULAR_VELOCITY_SCALE
from rollbot_gym.studies.curves import save_figure
from rollbot_gym.tools.plots import pyplot
from rollbot_gym.tools.tables import made_by, markdown_table

if TYPE_CHECKING:
    from rollbot_gym.envs.rollbot import RollbotEnv


def base_record(env: gym.Env, policy, seed: int) -> dict[str, Any]:
    """One episode's time (s), base positions and load-carrying positions ``(n, 4)`` (m), and the
    energy charged to the mass motors and the base drives (J)."""
    core = cast("RollbotEnv", env.unwrapped)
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
    return {
        "time": time,
        "bases": np.array(bases),
        "targets": np.array(targets),
        "energy_masses": masses_energy,
        "energy_bases": bases_energy,
    }


def plot(records: dict[str, dict[str, np.ndarray]], out: Path, title: str) -> Path:
    """Four panels, one per spoke: each policy's base position (solid) and its load-carrying
    position (dashed), in mm."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8), sharey=True)
    for (label, record), colour in zip(
        records.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False
    ):
        for spoke, ax in enumerate(axes):
            ax.plot(record["time"], record["bases"][:, spoke] * 1e3, color=colour, lw=1.4, label=f"{label}: base q_s")
            ax.plot(
                record["time"],
                record["targets"][:, spoke] * 1e3,
                color=colour,
                lw=1.0,
                ls="--",
                label=f"{label}: q - l_s + G/k",
            )
    for spoke, ax in enumerate(axes):
        ax.set(title=f"spoke {spoke + 1}", xlabel="time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("position on the spoke (mm)")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 4), fontsize=8)
    return save_figure(fig, out, title, legend_height=0.12)


def spring_bases(
    policies: Sequence[str | PolicySpec], env_id: str, env_kwargs: dict[str, Any] | None = None, seed: int = 0
) -> dict[str, dict[str, np.ndarray]]:
    """:func:`base_record` of each policy spec on a fresh ``env_id`` env, by the spec's table name.
    Raises ``ValueError`` for an env without moving, stiff spring bases, and what
    :func:`rollbot_gym.agents.spec.load_policy` raises for a spec that cannot serve it."""
    records = {}
    for spec in map(PolicySpec.parse, policies):
        with gym.make(env_id, **(env_kwargs or {})) as env:
            records[spec.label] = base_record(env, spec.load(env), seed)
    return records


def miss_rms(record: dict[str, np.ndarray]) -> float:
    """How far the bases were from where the springs carry the load: RMS over spokes and steps (m)."""
    return float(np.sqrt(np.mean((record["bases"] - record["targets"]) ** 2)))


def table(records: dict[str, dict[str, np.ndarray]], command: str) -> str:
    """The Markdown section of a run: how it was made, then a row per policy (:func:`summary_line`'s numbers)."""
    rows = [
        [f"`{label}`", f"{r['energy_masses']:.2f}", f"{r['energy_bases']:.2f}", f"{miss_rms(r) * 1e3:.1f}"]
        for label, r in records.items()
    ]
    headers = ["policy", "mass motors (J)", "base drives (J)", "bases off q − l_s + G/k (mm RMS)"]
    how = (
        ": one episode per policy; the energy charged to each group of actuators, and how far the bases "
        "were from where the springs carry the loads."
    )
    return f"{made_by(command, how)}\n\n{markdown_table(headers, rows)}\n"


def summary_line(label: str, record: dict[str, np.ndarray]) -> str:
    """Where a policy's energy went and how far its bases were from ``q - l_s + G/k``."""
    return (
        f"{label}: mass motors {record['energy_masses']:.2f} J, base drives {record['energy_bases']:.2f} J, "
        f"bases off q - l_s + G/k by {miss_rms(record) * 1e3:.1f} mm RMS"
    )
