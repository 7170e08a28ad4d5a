"""The energy study with the COM-shift controller: springs, stiffness, base drives and speed (report ch. 1, 6).

On the line task (1 m, rest to rest), at several travel times, each robot follows the same lines
with the COM-shift controller:

- nominal: no springs;
- spring: fixed springs in parallel over a stiffness sweep (rest length at home, Table 4.2);
- vss home: the VSS robot with its bases held at home (the report's scheme), same sweep;
- vss share: the VSS robot whose bases split each spoke's load between its two motors;
- vss support: the VSS robot whose springs carry each spoke's whole load.

Neither the energy model nor the base drive changes the physics, so each variant runs once and
the forces and speeds of every physics step are charged afterwards under every energy model and,
on the VSS robot, both base drives (without driven bases the two are the same). Measured per
metre of the centre's path: those energies; where the electrical joules go (copper loss of the
direct-drive motors, the rest of the mass motors' draw, the rest of the base drives'); what the
springs store and give back (each spring's energy, summed over control steps where it rises and
where it falls); and the worst tracking error.

The scheme (schedule and base drive) that spends the least over the travel times, tracking within
1 % of the path, is then checked against the controller on the nominal robot on the random lines
of the line task from --target-seeds (validation lines, rollbot_gym.seeds: never the benchmark's),
at each --target-stiffness, with the robots' nominal parameters and with domain randomisation. The
recommended stiffness is the one that spends the least under randomisation, among those that track
within 1 % with nominal parameters: a robot's true stiffness is never the one its servo assumes.

Writes Markdown tables (stdout), energy_study.csv, target_check.csv, energy_study.png (electrical
energy per metre against stiffness, one panel per travel time) and energy_breakdown.png (stacked
bars of where the joules go, and the springs' store and release) under --out. --readme FILE
rewrites FILE's three tables (between the energy-per-metre, energy-breakdown and
energy-target-check markers) with the variants the run measured.

    rollbot-gym energy-study [--quick] [--durations 7 10 15 20] [--stiffness 7.5 50 ...] [--readme FILE]

The study itself is rollbot_gym.studies.energy_study (run, sweep, check_targets).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rollbot_gym.cli.common import command_parser, parse_seeds
from rollbot_gym.control.schedules import SPRING_FEEDFORWARDS
from rollbot_gym.control.tunings import TUNINGS
from rollbot_gym.sim.energy import BASE_EFFICIENCY
from rollbot_gym.studies import energy_study as study
from rollbot_gym.studies import energy_study_pages as energy_pages
from rollbot_gym.tools.plots import pyplot
from rollbot_gym.tools.readme import write_section
from rollbot_gym.tools.tables import seed_text


def parser() -> argparse.ArgumentParser:
    plan = study.Plan()
    p = command_parser("energy-study", __doc__)
    p.add_argument(
        "--durations", type=float, nargs="+", default=list(plan.durations), help="travel times, s (default %(default)s)"
    )
    p.add_argument(
        "--stiffness",
        type=float,
        nargs="+",
        default=list(plan.stiffness),
        help="spring stiffnesses, N/m (default %(default)s)",
    )
    p.add_argument(
        "--base-efficiency",
        type=float,
        default=BASE_EFFICIENCY,
        help="efficiency eta of the self-locking drive (default %(default)s)",
    )
    p.add_argument(
        "--bars",
        type=float,
        nargs="+",
        default=[200.0, 800.0],
        help="stiffnesses of the stacked-bar figure, N/m (default %(default)s)",
    )
    p.add_argument(
        "--target-seeds",
        nargs="+",
        default=[seed_text(plan.target_seeds)],
        metavar="SEED",
        help="random lines of the target check: integers and inclusive ranges A..B (default "
        f"{seed_text(plan.target_seeds)}, the first validation lines)",
    )
    p.add_argument(
        "--target-stiffness",
        type=float,
        nargs="+",
        default=list(plan.target_stiffness),
        help="stiffnesses of the target check, N/m (default %(default)s)",
    )
    p.add_argument(
        "--quick", action="store_true", help="10 s lines, 200 and 800 N/m, 3 target seeds: a smoke run of a few minutes"
    )
    p.add_argument(
        "--tuning",
        choices=TUNINGS,
        default=plan.control.tuning,
        help="the controller's tuning on every robot (default %(default)s; the first study's: improved)",
    )
    p.add_argument(
        "--spring-feedforward",
        choices=SPRING_FEEDFORWARDS,
        default=plan.control.spring_feedforward,
        help="the servo's spring term under the share and support schedules (default %(default)s; "
        "the first study's: measured)",
    )
    p.add_argument("--seed", type=int, default=plan.seed, help="seed of the sweep's episodes (default %(default)s)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/energy_study"),
        help="folder of the CSVs and figures (default %(default)s)",
    )
    p.add_argument("--readme", type=Path, metavar="FILE", help="Markdown file whose energy-study tables to rewrite")
    return p


def main(argv: list[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    try:
        target_seeds = parse_seeds(args.target_seeds)
    except ValueError as exc:
        p.error(f"--target-seeds: {exc}")
    plan = study.Plan(
        tuple(args.durations),
        tuple(args.stiffness),
        tuple(target_seeds),
        tuple(args.target_stiffness),
        args.seed,
        args.base_efficiency,
        study.Control(args.tuning, args.spring_feedforward),
    )
    bars = args.bars
    if args.quick:
        plan, bars = plan.quick(), [200.0, 800.0]
    pyplot()  # the figures need matplotlib (the plots extra): say so now, not after the runs
    args.out.mkdir(parents=True, exist_ok=True)

    rows = study.sweep(plan, progress=lambda row: print(energy_pages.progress_line(row), flush=True))
    energy_pages.write_csv(rows, args.out / "energy_study.csv")
    energy_pages.plot(rows, plan.durations, args.out / "energy_study.png")
    energy_pages.plot_breakdown(rows, plan.bar_duration, bars, args.out / "energy_breakdown.png")
    print("\n" + energy_pages.models_table(rows, plan.durations, plan.base_efficiency))

    print("\n" + energy_pages.best_line(*study.best_scheme(rows, plan.durations)), flush=True)
    check = study.check_targets(rows, plan)
    print("\n" + energy_pages.target_text(check))
    energy_pages.write_csv(check.rows, args.out / "target_check.csv")
    print(f"\nwritten: {args.out}/energy_study.csv, energy_study.png, energy_breakdown.png, target_check.csv")
    if args.readme:
        for section, text in energy_pages.readme_sections(study.Study(plan, rows, check)).items():
            write_section(args.readme, section, text)
        print(f"rewrote the energy-study tables of {args.readme}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
