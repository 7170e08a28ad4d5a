"""The energy study with the COM-shift controller: springs, stiffness and speed (report ch. 1, 6).

On the ``line`` task (1 m, rest to rest), at several travel times, each robot follows the same
lines with :class:`~rollbot_gym.controllers.ComShiftController`:

- ``nominal``: no springs;
- ``spring``: fixed springs in parallel over a stiffness sweep (rest length at home, Table 4.2);
- ``vss home``: the VSS robot with its bases held at home (the report's scheme), same sweep;
- ``vss share``: the VSS robot whose bases split each spoke's weight between its two motors.

Energy per metre of the centre's path is reported for each measure (electrical — the env's
default —, positive work and copper loss), with the worst tracking error. Writes a Markdown table
(stdout), ``energy_study.csv`` and ``energy_study.png`` (electrical energy per metre against
stiffness, one panel per travel time) under ``--out``.

    python scripts/energy_study.py [--durations 7 10 15 20] [--stiffness 7.5 25 50 100 200 400]
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import rollbot_gym  # noqa: F401  (registers the environments)
from rollbot_gym.controllers import ComShiftController
from rollbot_gym.metrics import episode_metrics, run_episode

IDS = {"nominal": "rollbot_gym/RollbotNominal-v0", "spring": "rollbot_gym/RollbotSpring-v0", "vss": "rollbot_gym/RollbotVSS-v0"}
DIRECTIONS = (90.0, 210.0, 330.0)  # degrees: three headings 120 degrees apart, the same for every variant
LENGTH = 1.0  # m


@dataclass(frozen=True)
class Variant:
    label: str
    robot: str
    stiffness: float  # N/m; 0 on the nominal robot
    spring_bases: str = "home"


def variants(stiffnesses: list[float]) -> list[Variant]:
    out = [Variant("nominal", "nominal", 0.0)]
    for k in stiffnesses:
        out += [Variant("spring", "spring", k), Variant("vss home", "vss", k), Variant("vss share", "vss", k, "share")]
    return out


def measure(variant: Variant, duration: float, seed: int) -> dict[str, float]:
    """Mean energies per metre and worst tracking errors of the variant over :data:`DIRECTIONS`."""
    kwargs = {"spring_stiffness": variant.stiffness} if variant.robot != "nominal" else {}
    env = gym.make(IDS[variant.robot], task="line", **kwargs)
    controller = ComShiftController(env, spring_bases=variant.spring_bases)
    results = []
    for heading in np.radians(DIRECTIONS):
        goal = (LENGTH * np.cos(heading), LENGTH * np.sin(heading))
        episode = run_episode(env, controller, seed, options={"goal": goal, "duration": duration})
        results.append(episode_metrics(episode))
    env.close()
    mean = lambda key: float(np.mean([r[key] for r in results]))  # noqa: E731
    worst = lambda key: float(np.max([r[key] for r in results]))  # noqa: E731
    return {
        "electrical_per_m": mean("energy_per_m"),
        "work_positive_per_m": mean("work_positive_per_m"),
        "joule_loss_per_m": mean("joule_loss_per_m"),
        "tracking_max_mm": 1e3 * worst("tracking_max"),
        "final_error_mm": 1e3 * worst("final_error"),
        "success": mean("success"),
    }


def plot(rows: list[dict], durations: list[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(durations), figsize=(4.2 * len(durations), 3.8), sharey=True, squeeze=False)
    for ax, duration in zip(axes[0], durations):
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")
        ax.axhline(nominal["electrical_per_m"], color="k", ls="--", label="nominal")
        for label, style in (("spring", "o-"), ("vss home", "s-"), ("vss share", "^-")):
            series = sorted((r["stiffness"], r["electrical_per_m"]) for r in here if r["variant"] == label)
            ax.plot(*zip(*series), style, label=label)
        ax.set_xscale("log")
        ax.set_xlabel("spring stiffness k (N/m)")
        ax.set_title(f"1 m in {duration:g} s (mean {LENGTH / duration:.3f} m/s)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("electrical energy per metre (J/m)")
    axes[0][0].legend()
    fig.suptitle("COM-shift controller on the line task: energy per metre against stiffness")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[7.0, 10.0, 15.0, 20.0], help="travel times, s")
    parser.add_argument("--stiffness", type=float, nargs="+", default=[7.5, 25.0, 50.0, 100.0, 200.0, 400.0],
                        help="spring stiffnesses, N/m")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/energy_study"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    rows = []
    for duration in args.durations:
        for variant in variants(args.stiffness):
            result = measure(variant, duration, args.seed)
            rows.append({"duration_s": duration, "variant": variant.label, "stiffness": variant.stiffness, **result})
            print(f"T={duration:g} s {variant.label:9s} k={variant.stiffness:6.1f}: "
                  f"{result['electrical_per_m']:.2f} J/m, max err {result['tracking_max_mm']:.2f} mm", flush=True)

    with open(args.out / "energy_study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, args.durations, args.out / "energy_study.png")

    print("\n| T (s) | variant | k (N/m) | electrical (J/m) | vs nominal | positive work (J/m) | copper loss (J/m) "
          "| max error (mm) | final error (mm) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for duration in args.durations:
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")["electrical_per_m"]
        for r in here:
            print(f"| {duration:g} | {r['variant']} | {r['stiffness']:g} | {r['electrical_per_m']:.2f} | "
                  f"{100 * (r['electrical_per_m'] / nominal - 1):+.0f} % | {r['work_positive_per_m']:.3f} | "
                  f"{r['joule_loss_per_m']:.2f} | {r['tracking_max_mm']:.2f} | {r['final_error_mm']:.2f} |")
    print(f"\nwritten: {args.out / 'energy_study.csv'}, {args.out / 'energy_study.png'}")


if __name__ == "__main__":
    main()
