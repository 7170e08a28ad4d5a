"""The energy study with the COM-shift controller: springs, stiffness, base drives and speed (report ch. 1, 6).

On the ``line`` task (1 m, rest to rest), at several travel times, each robot follows the same
lines with :class:`~rollbot_gym.control.controllers.ComShiftController`:

- ``nominal``: no springs;
- ``spring``: fixed springs in parallel over a stiffness sweep (rest length at home, Table 4.2);
- ``vss home``: the VSS robot with its bases held at home (the report's scheme), same sweep;
- ``vss share``: the VSS robot whose bases split each spoke's load between its two motors;
- ``vss support``: the VSS robot whose springs carry each spoke's whole load.

Neither the energy model nor the base drive changes the physics, so each variant runs once and
the forces and speeds of every physics step are charged afterwards under every energy model and,
on the VSS robot, both base drives (:class:`~rollbot_gym.sim.ledger.Ledger`). Measured per metre
of the centre's path: those energies; where the electrical joules go
(:data:`~rollbot_gym.sim.ledger.PARTS`); what the springs store and give back; and the worst
tracking error.

The scheme (schedule and base drive) that spends the least over the travel times, tracking within
:data:`MAX_ERROR` of the path, is then checked against the controller on the nominal robot on
random lines of the line task from seeds no tuning used, at several stiffnesses, with the robots'
nominal parameters and with domain randomisation. The recommended stiffness is the one that
spends the least under randomisation, among those that track within :data:`MAX_ERROR` with
nominal parameters: a robot's true stiffness is never the one its servo assumes.

The study, in steps that return their results: :func:`sweep` (one row per travel time and
:class:`Variant`, from :func:`measure`), :func:`check_targets` (the best scheme and its target
check), or both at once with :func:`run`; what a :class:`Plan` (the study's settings) names. Of
those results: :func:`models_table` and :func:`target_text` (the command's stdout),
:func:`write_csv`, :func:`plot` and :func:`plot_breakdown` (the files), and the three tables of
``docs/results/energy.md``, :func:`per_metre_table`, :func:`breakdown_table` and :func:`target_table`.
``rollbot-gym energy-study`` (:mod:`rollbot_gym.cli.energy_study`) runs it.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import gymnasium as gym
import numpy as np

import rollbot_gym
from rollbot_gym.agents.episodes import episode_metrics, path_length, run_episode
from rollbot_gym.control.controllers import ComShiftController
from rollbot_gym.seeds import VALIDATION_SEEDS
from rollbot_gym.sim.energy import BASE_DRIVES, BASE_EFFICIENCY
from rollbot_gym.sim.ledger import Ledger, per_metre

DIRECTIONS = (90.0, 210.0, 330.0)  # degrees: three headings 120 degrees apart, the same for every variant
LENGTH = 1.0  # m
SCHEDULES = {"vss home": "home", "vss share": "share", "vss support": "support"}
MAX_ERROR = 0.01  # of the path: the tracking bound

Row = dict
"""One travel time and variant of the sweep: ``duration_s``, ``variant`` (its label),
``stiffness``, then :func:`measure`'s result."""


@dataclass(frozen=True)
class Variant:
    """One robot of the sweep: its label, the robot it runs on, its springs and their bases' schedule."""

    label: str
    robot: str
    stiffness: float  # N/m; 0 on the nominal robot
    spring_bases: str = "home"


def variants(stiffnesses: Sequence[float]) -> list[Variant]:
    """The nominal robot, then at each stiffness the spring robot and the VSS robot under each of
    :data:`SCHEDULES`.

    >>> [v.label for v in variants([200.0])]
    ['nominal', 'spring', 'vss home', 'vss share', 'vss support']
    """
    out = [Variant("nominal", "nominal", 0.0)]
    for k in stiffnesses:
        out.append(Variant("spring", "spring", k))
        out += [Variant(label, "vss", k, schedule) for label, schedule in SCHEDULES.items()]
    return out


@dataclass(frozen=True)
class Control:
    """The controller every variant runs: its tuning, and the spring feed-forward of the moving
    schedules (``share``, ``support``; bases at home keep the servo's own, ``measured``). These
    defaults hold on the randomised robot (:mod:`rollbot_gym.control.controllers`): ``adaptive``
    takes out the bias of randomised masses, ``target`` keeps the servos from fighting through a
    spring whose stiffness is off. The first study ran ``improved`` and ``measured``. Every option
    of the controller is passed explicitly, so a change of the controller's defaults does not move
    the study's numbers."""

    tuning: str = "adaptive"
    spring_feedforward: str = "target"

    def of(self, env: gym.Env, spring_bases: str) -> ComShiftController:
        feedforward = self.spring_feedforward if spring_bases != "home" else "measured"
        return ComShiftController(
            env, self.tuning, spring_bases=spring_bases, support_fraction=1.0, spring_feedforward=feedforward
        )


def make(
    variant: Variant,
    base_efficiency: float = BASE_EFFICIENCY,
    base_drive: str = "direct",
    randomize: bool = False,
    control: Control = Control(),
) -> tuple[Ledger, ComShiftController]:
    """The variant's env on the ``line`` task, in a :class:`~rollbot_gym.sim.ledger.Ledger`, and its
    controller; ``base_drive`` and ``base_efficiency`` apply to the VSS robot only."""
    kwargs: dict = {"randomize": randomize}
    if variant.robot != "nominal":
        kwargs["spring_stiffness"] = variant.stiffness
    if variant.robot == "vss":
        kwargs.update(base_drive=base_drive, base_efficiency=base_efficiency)
    env = Ledger(gym.make(rollbot_gym.ROBOT_IDS[variant.robot], task="line", **kwargs), base_efficiency)
    return env, control.of(env, variant.spring_bases)


def measure(
    variant: Variant,
    duration: float,
    seed: int = 0,
    base_efficiency: float = BASE_EFFICIENCY,
    control: Control = Control(),
) -> dict[str, float]:
    """Mean energies per metre (:func:`~rollbot_gym.sim.ledger.per_metre`'s keys) and the worst
    tracking and final errors (``tracking_max_mm``, ``final_error_mm``) and the success rate of the
    variant over the 1 m lines of :data:`DIRECTIONS`, each in ``duration`` s.

    >>> row = measure(Variant("nominal", "nominal", 0.0), 10.0)  # doctest: +SKIP
    >>> round(row["electrical_direct_per_m"], 2)  # doctest: +SKIP
    16.71
    """
    env, controller = make(variant, base_efficiency, control=control)
    energies, metrics = [], []
    for heading in np.radians(DIRECTIONS):
        goal = (LENGTH * np.cos(heading), LENGTH * np.sin(heading))
        episode = run_episode(env, controller, seed, options={"goal": goal, "duration": duration})
        env.check()
        metrics.append(episode_metrics(episode))
        energies.append(per_metre(env.totals, metrics[-1]["distance"]))
    env.close()
    return {
        **{key: float(np.mean([e[key] for e in energies])) for key in energies[0]},
        "tracking_max_mm": 1e3 * max(m["tracking_max"] for m in metrics),
        "final_error_mm": 1e3 * max(m["final_error"] for m in metrics),
        "success": float(np.mean([m["success"] for m in metrics])),
    }


# -- the study's settings, and its two steps ---------------------------------------------------------------
@dataclass(frozen=True)
class Plan:
    """What the study runs: the sweep's travel times (s) and stiffnesses (N/m), the seed of its lines,
    the self-locking drive's efficiency, the controller, and the target check's seeds and
    stiffnesses. The defaults are the full study (about 45 min); :meth:`quick` is a smoke run of a
    few minutes.

    >>> Plan().quick().durations, Plan().quick().target_seeds
    ((10.0,), (500, 501, 502))
    """

    durations: tuple[float, ...] = (7.0, 10.0, 15.0, 20.0)
    stiffness: tuple[float, ...] = (7.5, 50.0, 200.0, 400.0, 800.0, 1600.0)
    target_seeds: tuple[int, ...] = tuple(VALIDATION_SEEDS[:10])  # validation lines, never the benchmark's
    target_stiffness: tuple[float, ...] = (200.0, 400.0, 800.0, 1600.0)
    seed: int = 0
    base_efficiency: float = BASE_EFFICIENCY
    control: Control = field(default_factory=Control)

    def quick(self) -> Plan:
        """10 s lines, 200 and 800 N/m, the first 3 target seeds: the command's ``--quick``."""
        return replace(
            self,
            durations=(10.0,),
            stiffness=(200.0, 800.0),
            target_seeds=self.target_seeds[:3],
            target_stiffness=(200.0, 800.0),
        )

    @property
    def bar_duration(self) -> float:
        """The travel time of the breakdown (figure and README table): 10 s where the sweep has it."""
        return 10.0 if 10.0 in self.durations else self.durations[0]


def sweep(plan: Plan = Plan(), progress: Callable[[Row], object] | None = None) -> list[Row]:
    """:func:`measure` of every :func:`variants` of ``plan.stiffness`` at every travel time, one
    :data:`Row` each (``progress`` is called with each as it comes, e.g. to print
    :func:`progress_line`).

    >>> rows = sweep(Plan(durations=(10.0,), stiffness=()))  # doctest: +SKIP
    >>> [(r["variant"], round(r["electrical_direct_per_m"], 2)) for r in rows]  # doctest: +SKIP
    [('nominal', 16.71)]
    """
    rows = []
    for duration in plan.durations:
        for variant in variants(plan.stiffness):
            result = measure(variant, duration, plan.seed, plan.base_efficiency, plan.control)
            rows.append({"duration_s": duration, "variant": variant.label, "stiffness": variant.stiffness, **result})
            if progress is not None:
                progress(rows[-1])
    return rows


def best_scheme(rows: list[Row], durations: Sequence[float]) -> tuple[str, str, float]:
    """The VSS schedule and base drive, and the stiffness, with the least mean electrical energy over
    the travel times, among those tracking within :data:`MAX_ERROR` of the path at every one."""
    runs: dict[tuple[str, str, float], list[dict]] = defaultdict(list)
    for r in rows:
        for drive in BASE_DRIVES if r["variant"].startswith("vss") else ():
            runs[r["variant"], drive, r["stiffness"]].append(r)
    scores = {
        key: np.mean([r[f"electrical_{key[1]}_per_m"] for r in here])
        for key, here in runs.items()
        if len(here) == len(durations) and all(r["tracking_max_mm"] <= 1e3 * MAX_ERROR * LENGTH for r in here)
    }
    return min(scores, key=scores.__getitem__)


def target_check(
    variant: str,
    drive: str,
    stiffnesses: Sequence[float],
    seeds: Sequence[int],
    base_efficiency: float = BASE_EFFICIENCY,
    control: Control = Control(),
) -> list[dict]:
    """The scheme at each stiffness against the controller on the nominal robot, on the random lines of
    ``seeds``, without and with domain randomisation (each seed draws the same line and physics on
    every robot of one setting). Energy per metre is the mean over episodes. One row per setting and
    robot: ``randomize``, ``variant``, ``stiffness``, ``energy_per_m``, ``vs_nominal``,
    ``worst_episode_vs_nominal``, ``max_error_pct``.

    >>> rows = target_check("vss support", "self_locking", [1600.0], [500])  # doctest: +SKIP
    >>> [round(r["vs_nominal"], 2) for r in rows]  # doctest: +SKIP
    [1.0, 0.08, 1.0, 0.13]
    """
    rows = []
    for randomize in (False, True):
        robots = [Variant("nominal", "nominal", 0.0)]
        robots += [Variant(variant, "vss", k, SCHEDULES[variant]) for k in stiffnesses]
        energies = []
        for robot in robots:
            env, controller = make(robot, base_efficiency, drive, randomize=randomize, control=control)
            energy, error = [], []
            for seed in seeds:
                episode = run_episode(env, controller, seed)
                env.check()
                metrics = episode_metrics(episode)
                energy.append(metrics["energy_per_m"])
                error.append(metrics["tracking_max"] / path_length(episode.reference_path))
            env.close()
            energies.append(np.array(energy))
            rows.append(
                {
                    "randomize": randomize,
                    "variant": robot.label,
                    "stiffness": robot.stiffness,
                    "energy_per_m": float(np.mean(energy)),
                    "vs_nominal": float(np.mean(energy) / np.mean(energies[0])),
                    "worst_episode_vs_nominal": float(np.max(energies[-1] / energies[0])),
                    "max_error_pct": 100 * float(np.max(error)),
                }
            )
    return rows


def recommended(target: list[dict]) -> dict:
    """The stiffness that spends the least under domain randomisation, among those tracking within
    :data:`MAX_ERROR` of the path with nominal physics (a row of :func:`target_check`)."""
    tracking = {r["stiffness"] for r in target if not r["randomize"] and r["max_error_pct"] <= 100 * MAX_ERROR}
    return min(
        (r for r in target if r["randomize"] and r["stiffness"] in tracking and r["variant"] != "nominal"),
        key=lambda r: r["energy_per_m"],
    )


@dataclass(frozen=True)
class TargetCheck:
    """The sweep's best scheme (:func:`best_scheme`), its :func:`target_check` rows over the plan's
    target seeds, and the recommended row (:func:`recommended`)."""

    variant: str
    drive: str
    stiffness: float
    seeds: tuple[int, ...]
    rows: list[dict]
    pick: dict


def check_targets(rows: list[Row], plan: Plan = Plan()) -> TargetCheck:
    """The best scheme of the sweep's ``rows`` on the random lines of ``plan.target_seeds`` at each of
    ``plan.target_stiffness``.

    >>> plan = Plan(durations=(10.0,), stiffness=(200.0,), target_seeds=(500,), target_stiffness=(200.0,))
    >>> check = check_targets(sweep(plan), plan)  # doctest: +SKIP
    >>> [(r["variant"], r["randomize"]) for r in check.rows]  # doctest: +SKIP
    [('nominal', False), ('vss support', False), ('nominal', True), ('vss support', True)]
    """
    variant, drive, stiffness = best_scheme(rows, plan.durations)
    target = target_check(variant, drive, plan.target_stiffness, plan.target_seeds, plan.base_efficiency, plan.control)
    return TargetCheck(variant, drive, stiffness, tuple(plan.target_seeds), target, recommended(target))


@dataclass(frozen=True)
class Study:
    """The whole study's results: the plan it ran, the sweep's rows and the target check."""

    plan: Plan
    rows: list[Row]
    target: TargetCheck


def run(plan: Plan = Plan(), progress: Callable[[Row], object] | None = None) -> Study:
    """:func:`sweep`, then :func:`check_targets` of its rows.

    >>> study = run(Plan().quick())  # doctest: +SKIP
    >>> print(per_metre_table(study.rows, study.plan.durations))  # doctest: +SKIP
    """
    rows = sweep(plan, progress)
    return Study(plan, rows, check_targets(rows, plan))
