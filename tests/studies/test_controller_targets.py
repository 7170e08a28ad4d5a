"""The default controller's targets on the validation lines: how a run is judged, and the committed
table of docs/results/controller.md recomputed where one episode suffices (its worst lines)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import rollbot_gym
from rollbot_gym.agents.episodes import aggregate
from rollbot_gym.agents.spec import PolicySpec
from rollbot_gym.seeds import BENCHMARK_SEEDS, VALIDATION_SEEDS
from rollbot_gym.studies import benchmark
from rollbot_gym.studies import controller_targets as targets
from rollbot_gym.studies.controller_targets_pages import README_SECTION
from rollbot_gym.tools.readme import read_section

CONTROLLER = Path(__file__).resolve().parents[2] / "docs" / "results" / "controller.md"
COMMAND = "rollbot-gym controller-targets --readme docs/results/controller.md"
RECOMMENDED, NOMINAL = rollbot_gym.RECOMMENDED_ID, rollbot_gym.ROBOT_IDS["nominal"]


def row(env_id, spec, energies, errors, randomize, schedule=None):
    seeds = list(range(500, 500 + len(energies)))
    metrics = [
        {"success": 1.0, "energy_per_m": e, "tracking_max_path": x} for e, x in zip(energies, errors, strict=True)
    ]
    kwargs = {"task": "line", **({"randomize": True} if randomize else {})}
    robot = "nominal" if env_id == NOMINAL else "vss"
    parsed = PolicySpec.parse(spec)
    return benchmark.Row(
        spec, parsed, robot, "line", env_id, kwargs, seeds, metrics, aggregate(metrics), schedule=schedule
    )


def runs(energies, errors=(0.001, 0.002, 0.003)):
    randomised = [
        row(RECOMMENDED, "controller", energies, errors, True),
        row(NOMINAL, "controller", [20.0, 20.0, 20.0], [0.001] * 3, True, schedule=benchmark.HOME_SCHEDULE),
    ]
    flat_controller = row(RECOMMENDED, "controller", [2.0, 2.0, 2.0], [0.0005, 0.0011, 0.0008], False)
    best = row(RECOMMENDED, "controller:adaptive,support,0.9", [1.9, 1.9, 1.9], [0.001] * 3, False)
    best.schedule = benchmark.SCHEDULES[3]
    for r in (flat_controller, best):
        r.best_schedule, r.energy_vs_best = best.schedule, r.mean("energy_per_m") / 1.9
    return randomised, [flat_controller, best]


def test_the_validation_lines_are_not_the_benchmarks():
    assert set(targets.SEEDS) <= set(VALIDATION_SEEDS) and not set(VALIDATION_SEEDS) & set(BENCHMARK_SEEDS)


def test_each_target_is_judged_on_the_same_lines():
    checks = targets.judge(*runs([2.0, 2.5, 3.0]))
    assert [(c.robot, c.met) for c in checks] == [("randomised", True)] * 4 + [("nominal parameters", True)] * 2
    ratio = checks[2]
    assert (
        ratio.measured == "0.125 x" and "2.50 J/m ÷ 20.00 J/m" in ratio.against and "same 3 randomised" in ratio.against
    )
    assert checks[1].measured == "0.300%" and checks[1].against == "line 502"
    assert checks[4].measured == "1.053 x" and "support 0.9" in checks[4].against


def test_a_line_above_three_medians_is_missed_though_the_mean_meets_its_target():
    checks = targets.judge(*runs([1.0, 1.0, 3.1], errors=(0.001, 0.007, 0.002)))
    by_target = {c.target: c for c in checks}
    worst = by_target["no line above 3 x the median line's energy/m"]
    assert not worst.met and worst.measured == "3.10 x" and worst.against.startswith("line 502: 3.10 J/m")
    assert by_target["energy/m <= 0.15 x the nominal robot's controller's"].met  # 1.7 / 20
    largest = by_target["largest error <= 0.6% of the path"]
    assert not largest.met and largest.against == "line 501"
    assert by_target["largest error <= 0.12% of the path"].met  # with nominal parameters: 0.11 % at most


def committed() -> dict[tuple[str, str], dict[str, str]]:
    lines = [line for line in read_section(CONTROLLER, README_SECTION).splitlines() if line.startswith("|")]
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]
    return {(r[0], r[1]): dict(zip(rows[0], r, strict=True)) for r in rows[2:]}


def play(line: int, randomize: bool) -> dict[str, float]:
    """One episode of the default controller on the recommended robot, as the command scores it."""
    kwargs = {"randomize": randomize}
    results = benchmark.benchmark(
        ["controller"], env_ids=[RECOMMENDED], tasks=["line"], seeds=[line], env_kwargs=kwargs, schedules=False
    )
    return results[0].metrics[0]


def test_the_committed_worst_lines_hold():
    """The randomised robot's costliest line (its J/m) and the lines of the largest errors, each
    played again (a fresh controller from reset(seed), as the command plays it)."""
    table = committed()
    costly = table[("randomised", "no line above 3 x the median line's energy/m")]["on"]
    seed, energy = re.match(r"line (\d+): ([\d.]+) J/m", costly).groups()
    randomised = table[("randomised", "largest error <= 0.6% of the path")]
    flat = table[("nominal parameters", "largest error <= 0.12% of the path")]
    stale = f"regenerate with `{COMMAND}`"
    assert play(int(seed), True)["energy_per_m"] == pytest.approx(float(energy), abs=0.005 + 1e-9), stale
    for randomize, cell in ((True, randomised), (False, flat)):
        measured = 100 * play(int(cell["on"].split()[1]), randomize)["tracking_max_path"]
        assert measured == pytest.approx(float(cell["measured"].rstrip("%")), abs=0.0005 + 1e-9), stale
