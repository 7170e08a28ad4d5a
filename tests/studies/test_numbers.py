"""The numbers the results pages and the README quote still hold.

Each table that a script rewrites with ``--readme`` lies between markers (:mod:`rollbot_gym.tools.readme`).
These tests read the committed table back and recompute a cheap part of it with the script's own
functions, each number tied to its row and column. The runs are deterministic given their seeds,
so a number agrees when it is the measured value as the table rounds it: within half a unit of its
last digit (plus 1e-9, for a value on a rounding edge). Numbers in e-notation are floating-point
round-off (about 1e-13, and it differs between machines): they agree within a factor of 10.

A failure means that the physics, a controller or a script changed and the table was not
regenerated: the message names the command that regenerates it.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from string import Formatter
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from rollbot_gym.sim.energy import BASE_EFFICIENCY
from rollbot_gym.sim.limits import grade_limits
from rollbot_gym.studies import (
    benchmark,
    ch5,
    ch5_pages,
    energy_study,
    speed,
    terrain,
    terrain_pages,
    tracking_floor,
    validation,
    validation_pages,
)
from rollbot_gym.studies import benchmark_pages as pages
from rollbot_gym.studies import curves as curve_table
from rollbot_gym.studies import energy_study_pages as energy_pages
from rollbot_gym.tools.readme import (
    captioned_tables,
    captioned_tables_in,
    markers,
    read_section,
    read_tables,
    write_section,
)

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "results"
VALIDATION, CONTROLLER, ENERGY = RESULTS / "validation.md", RESULTS / "controller.md", RESULTS / "energy.md"
BENCHMARK, LEARNING, SPEED = RESULTS / "benchmark.md", RESULTS / "learning.md", RESULTS / "speed.md"
TERRAIN, TERRAIN_THEORY = RESULTS / "terrain.md", ROOT / "docs" / "theory" / "terrain.md"
NUMBER = re.compile(r"[-+−]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")

Cells = dict[str, tuple[str, str]]
"""Where in a table -> (the template its cell was written from, the committed cell)."""


CURVE_TABLES = ROOT / "baselines" / "curve_tables.yml"


def table(path: Path, section: str) -> list[dict[str, str]]:
    """The first Markdown table of ``section`` in ``path``: one dict per row, by column header."""
    return tables(path, section)[0]


tables = read_tables  # every table of a section, in order


def names(template: str) -> list[str]:
    """The fields of a cell template, in order."""
    return [name for _, name, _, _ in Formatter().parse(template) if name]


def fields(template: str, cell: str) -> dict[str, str]:
    """The numbers of ``cell``, by the field of ``template`` each was written from (literal text
    in the templates has no digits, so the numbers come in the fields' order)."""
    numbers = NUMBER.findall(cell)
    assert len(numbers) == len(names(template)), f"cell {cell!r} does not fit its template {template!r}"
    return dict(zip(names(template), numbers, strict=True))


def agrees(committed: str, measured: float) -> bool:
    value = float(committed.replace("−", "-"))
    mantissa, exponent, _ = committed.partition("e")
    if exponent:
        return abs(value) / 10 <= abs(measured) <= abs(value) * 10
    half_unit = 0.5 * 10.0 ** -len(mantissa.partition(".")[2])
    return abs(measured - value) <= half_unit + 1e-9


def assert_table_holds(cells: Cells, measured: dict[str, float], command: str) -> None:
    """Every number of ``cells`` written from a field of ``measured`` agrees with it, and every
    field of ``measured`` is somewhere in ``cells``."""
    seen, wrong = set(), []
    for where, (template, cell) in cells.items():
        for name, committed in fields(template, cell).items():
            if name in measured:
                seen.add(name)
                if not agrees(committed, measured[name]):
                    wrong.append(f"{where}, {name}: the table says {committed}, measured {measured[name]:.6g}")
    assert seen == set(measured), f"measured but not in the table: {sorted(set(measured) - seen)}"
    assert not wrong, f"regenerate with `{command}`:\n" + "\n".join(wrong)


# -- ch. 5: the controller's manoeuvres (docs/results/controller.md) -------------------------------------------
CH5_COMMAND = "rollbot-gym ch5 --readme docs/results/controller.md"


def ch5_cells(robot: str) -> Cells:
    """The robot's column of the committed ch. 5 table, by row label."""
    rows = {row["manoeuvre"]: row for row in table(CONTROLLER, ch5_pages.README_SECTION)}
    labels = {label: label.format(episodes=ch5.EPISODES) for label in ch5_pages.README_ROWS}
    return {
        f"ch. 5 table, {labels[label]!r}, {robot}": (template, rows[labels[label]][ch5_pages.README_HEADERS[robot]])
        for label, template in ch5_pages.README_ROWS.items()
    }


@pytest.mark.parametrize("robot", ch5.ROBOTS)
def test_ch5_constant_moment_row_holds(robot):
    run = ch5.constant_moment(robot, "improved")
    assert_table_holds(ch5_cells(robot), ch5.moment_summary(run.measured, run.predicted), CH5_COMMAND)


def test_ch5_line_rows_hold_on_the_nominal_robot():
    """The line and energy rows (the spring and VSS columns differ from it in the second decimal at most)."""
    summary = ch5.line_summary(ch5.line_records("nominal"))
    assert_table_holds(ch5_cells("nominal"), summary, CH5_COMMAND)


# -- ch. 4: the validation table (docs/results/validation.md) ------------------------------------------------
def test_validation_row_holds_for_the_nominal_robot_exp1(monkeypatch):
    """Every column but the two forward models, which integrate the model step by step in Python
    (most of a minute for the row): they are stubbed out here; tests/studies/test_validation.py asserts
    their tolerance."""

    def no_forward_model(params, acceleration, motion_at, time, *initial_state):
        return SimpleNamespace(centre=np.full((len(time), 3), np.nan))

    monkeypatch.setattr(validation.analytic, "integrate_rolling", no_forward_model)
    comparison = validation.run_one("nominal", "exp1", 10.0)
    values = {col.key: getattr(comparison, col.key) * col.scale for col in validation_pages.COLUMNS}
    rows = table(VALIDATION, validation_pages.README_SECTION)
    row = next(r for r in rows if (r["robot"], r["exp."]) == ("nominal", "exp1"))
    assert row["base force err"] == "—" and math.isnan(values["base_force"])  # no spring bases to move
    stubbed = {"forward_exact", "forward_simplified", "base_force"}
    cells = {
        f"validation table, nominal exp1, {header!r}": (template, row[header])
        for header, template in validation_pages.README_COLUMNS.items()
        if not stubbed & set(names(template))
    }
    measured = {name: values[name] for template, _ in cells.values() for name in names(template)}
    assert_table_holds(cells, measured, "rollbot-gym validate --no-plots --readme docs/results/validation.md")


# -- the energy study (docs/results/energy.md) ---------------------------------------------------------------
def test_energy_study_nominal_10_s_holds():
    """The nominal robot's 10 s cell of the energy-per-metre table and its row of the breakdown."""
    nominal = energy_study.Variant("nominal", "nominal", 0.0)
    measured = energy_study.measure(nominal, 10.0, 0, BASE_EFFICIENCY)
    per_metre = next(
        r for r in table(ENERGY, energy_pages.PER_METRE_SECTION) if r["travel time (mean speed)"].startswith("10 s")
    )
    breakdown = next(r for r in table(ENERGY, energy_pages.BREAKDOWN_SECTION) if r["robot"] == "nominal")
    cells = {
        "energy-per-metre table, 10 s, nominal": ("{electrical_direct_per_m}", per_metre["nominal"]),
        "breakdown table, nominal, copper loss": ("{copper_direct_per_m}", breakdown["copper loss (holding)"]),
        "breakdown table, nominal, mass motors": ("{mass_motion_direct_per_m}", breakdown["mass motors, the rest"]),
    }
    wanted = ("electrical_direct_per_m", "copper_direct_per_m", "mass_motion_direct_per_m")
    assert_table_holds(
        cells,
        {key: measured[key] for key in wanted},
        "rollbot-gym energy-study --out baselines/energy_study --readme docs/results/energy.md",
    )


# -- the helpers themselves ------------------------------------------------------------------------------------
def test_write_section_replaces_only_between_the_markers(tmp_path):
    start, end = markers("numbers")
    path = tmp_path / "README.md"
    path.write_text(f"# Title\n\nbefore\n{start}\nold\n{end}\nafter\n")
    write_section(path, "numbers", "| a |\n|---|\n| 1.0 |\n")
    assert path.read_text() == f"# Title\n\nbefore\n{start}\n| a |\n|---|\n| 1.0 |\n{end}\nafter\n"
    assert table(path, "numbers") == [{"a": "1.0"}]
    with pytest.raises(ValueError, match="lacks the markers"):
        write_section(path, "other", "x")


SECTIONS = [
    (CONTROLLER, ch5_pages.README_SECTION),
    (VALIDATION, validation_pages.README_SECTION),
    (ENERGY, energy_pages.PER_METRE_SECTION),
    (ENERGY, energy_pages.BREAKDOWN_SECTION),
    (ENERGY, energy_pages.TARGET_SECTION),
    (BENCHMARK, "benchmark"),
    (BENCHMARK, "agents"),
    (ENERGY, "support-fraction"),
    (SPEED, "speed-table"),
    (CONTROLLER, "tracking-floor"),
    (CONTROLLER, "controller-targets"),
    (LEARNING, "spring-bases-v1"),
    (RESULTS / "optimum.md", "spring-bases-v2"),
    (TERRAIN, "terrain-grades-nominal"),
    (TERRAIN, "terrain-grades-vsslocking"),
    (TERRAIN, "terrain-roughness"),
    *(
        (LEARNING, f"learning-{name}")
        for name in ("ppo-nominal-line", "sbx-ppo-nominal-line", "sbx-ppo-vss-line", "sbx-sac-vss-line")
    ),
    *((ROOT / curve_table.table_page(table), name) for name, table in curve_table.load_spec(CURVE_TABLES).items()),
]


def test_every_section_is_on_its_page():
    for path, section in SECTIONS:
        assert table(path, section), f"{path.relative_to(ROOT)}: section {section!r} holds no table"


def test_every_section_is_on_one_page_only_and_the_readmes_hold_none_but_the_headline():
    pages = [README, ROOT / "baselines" / "README.md", *sorted(RESULTS.glob("*.md"))]
    found: dict[str, list[str]] = {}
    for page in pages:
        for name in re.findall(r"^<!-- ([\w-]+):start -->$", page.read_text(), flags=re.M):
            found.setdefault(name, []).append(page.relative_to(ROOT).as_posix())
    assert {name: where for name, where in found.items() if len(where) > 1} == {}
    assert {name for name, (where,) in found.items() if not where.startswith("docs/results/")} == {"headline"}
    assert {
        (RESULTS / where[0].rpartition("/")[2], name) for name, where in found.items() if name != "headline"
    } == set(SECTIONS)


@pytest.mark.parametrize(
    "committed, measured, ok",
    [
        ("0.47", 0.474999, True),
        ("0.47", 0.4751, False),
        ("+0.51", 0.505, True),
        ("−0.004", -0.0037, True),
        ("5.9e-14", 2e-14, True),
        ("5.9e-14", 1e-12, False),
        ("100", 99.6, True),
        ("100", 99.4, False),
    ],
)
def test_agrees_is_the_rounding_of_the_table(committed, measured, ok):
    assert agrees(committed, measured) is ok


@pytest.mark.parametrize("section", sorted(curve_table.load_spec(CURVE_TABLES)))
def test_a_table_of_training_runs_is_their_committed_curves(section):
    """The training runs' tables are read off the curves in the repository, so they must equal a
    fresh rendering: a curve replaced, a row's step or label changed, or (for the residual runs) a
    controller whose zero action now spends differently shows here."""
    table = curve_table.load_spec(CURVE_TABLES)[section]
    page = curve_table.table_page(table)
    fresh = curve_table.render(table, ROOT, section)
    assert read_section(ROOT / page, section).strip() == fresh.strip(), (
        f"{page} section {section!r} is stale: run rollbot-gym curves table --readme {page}"
    )
    assert (ROOT / curve_table.figure_path(section, table)).stat().st_size > 10_000, "its figure is missing"


def test_the_speed_check_reads_every_ratio_and_names_the_ones_that_moved():
    """``bench_speed.py --check`` (a timing: run by hand, never here) compares the ratio columns."""
    committed = speed.ratios(read_section(SPEED, speed.README_SECTION))
    assert committed["Hopper-v5 env.step: ratio to Hopper-v5"] == 1.0
    assert committed["64 gym SyncVectorEnv: ratio to SyncVectorEnv"] == 1.0
    assert sum(key.endswith("ratio to Hopper-v5") for key in committed) >= 19
    assert speed.drifted(committed, dict(committed), 0.25) == []
    key = "gym.make env.step (vss): ratio to Hopper-v5"
    moved = {**committed, key: committed[key] * 1.3}
    assert speed.drifted(committed, moved, 0.25) == [
        f"{key}: committed {committed[key]:.2f}, measured {moved[key]:.2f}"
    ]
    assert speed.drifted(committed, {**committed, key: committed[key] * 1.2}, 0.25) == []
    fewer = {k: v for k, v in committed.items() if k != key}
    assert speed.drifted(committed, fewer, 0.25) == [f"{key}: committed {committed[key]}, measured None"]


def policy_name(cell: str) -> str:
    """A benchmark table's policy cell, ```controller (adaptive, home)```, as the row names it: ``controller``."""
    return cell.strip("`").split(" (")[0]


def benchmark_rows(page: Path, section: str) -> list[dict[str, str]]:
    """Every row of a benchmark section, its scores and details joined, with the robot, task and env
    of the caption above its env's tables."""
    rows: dict[tuple[str, ...], dict[str, str]] = {}
    for caption, part in captioned_tables(page, section):
        where = pages.CAPTION.match(caption)
        assert where, f"{page.name} {section}: a table under {caption!r}, not an env's caption"
        for row in part:
            key = (row["policy"], *where.group("env", "robot", "task"))
            rows.setdefault(key, dict(zip(("env", "robot", "task"), key[1:], strict=True))).update(row)
    return list(rows.values())


def _leading_number(cell: str) -> float:
    return float(NUMBER.match(cell.strip()).group())


def test_the_agents_table_is_the_benchmark_runs_and_the_sidecars():
    """docs/results/benchmark.md's agents section and its benchmark section come from one benchmark run
    (``BENCHMARK_COMMAND``): each agent's success, RMS tracking and energy per metre are its
    benchmark row's, and so are its energy over the best schedule's and its tracking max over the
    floor; its randomised table is its benchmark row under randomize=True, the worst line beside the
    mean; its steps and wall time are its sidecar's."""
    from rollbot_gym.agents.sidecar import read_sidecar

    scored = {
        (policy_name(row["policy"]), "randomize=True" in row["env"]): row
        for row in benchmark_rows(BENCHMARK, "benchmark")
    }
    sidecars = {
        path.stem: read_sidecar(path)
        for path in (ROOT / "baselines" / "agents").rglob("*.yml")
        if path.with_suffix(".zip").is_file()
    }
    agents, references, randomised = tables(BENCHMARK, "agents")
    assert {row["agent"].strip("`") for row in agents} == set(sidecars), "an agent is missing from the table"
    assert [row["agent"] for row in references] == [row["agent"] for row in agents]
    assert [row["agent"] for row in randomised] == [row["agent"] for row in agents]
    for row, reference, shaken in zip(agents, references, randomised, strict=True):
        stem = row["agent"].strip("`")
        mine, sidecar = scored[(stem, False)], sidecars[stem]
        assert float(row["success"].rstrip("%")) / 100 == pytest.approx(float(mine["success"]), abs=0.005 + 1e-9)
        assert row["RMS tracking"].split()[0] == mine["tracking RMS (mm)"].split("±")[0].strip()
        assert row["energy/m"].split()[0] == mine["energy/m (J/m)"].split("±")[0].strip()
        assert reference[pages.ENERGY_HEADER] == mine[pages.ENERGY_HEADER] != "n/a", row  # a schedule succeeded
        assert reference[pages.FLOOR_HEADER] == mine[pages.FLOOR_HEADER], row
        if mine["task"] == "line":  # every line episode has its floor, and no policy goes below it
            assert _leading_number(reference[pages.FLOOR_HEADER]) >= 1.0, row
        assert row["steps"] == f"{sidecar['timesteps'] / 1e6:.1f} M"
        assert row["wall time"] == f"{sidecar['wall_time_s'] / 60:.0f} min"
        assert row["from scratch"] == ("yes" if sidecar["from_scratch"] else "no")
        if sidecar["from_scratch"]:  # judged against its reference controller, which was found and scored
            assert "controller" in reference["reference"] and row["targets"] != "n/a", row
        # The randomised table: the agent's row of the same run on randomised robots.
        again = scored[(stem, True)]
        assert float(shaken["success"].rstrip("%")) / 100 == pytest.approx(float(again["success"]), abs=0.005 + 1e-9)
        assert shaken["RMS tracking"].split()[0] == again["tracking RMS (mm)"].split("±")[0].strip()
        assert shaken["tracking max, worst line"].split()[0] == again["tracking max, worst line (% of path)"]
        assert shaken["energy/m"].split()[0] == again["energy/m (J/m)"].split("±")[0].strip()
        assert shaken["energy/m, worst line"].split()[0] == again[pages.WORST_ENERGY_HEADER]


# -- the benchmark (docs/results/benchmark.md) and the README's headline ---------------------------------------
BENCHMARK_COMMAND = (
    "rollbot-gym benchmark --seeds 0..19 --randomised-column --readme docs/results/benchmark.md --headline README.md"
)
BENCHMARK_TEMPLATES = {
    "success": "{success}",
    "tracking RMS (mm)": "{tracking_rms} ± {tracking_rms_std}",
    "tracking max (mm)": "{tracking_max}",
    "tracking max, worst line (% of path)": "{tracking_max_path}",
    "energy/m (J/m)": "{energy_per_m} ± {energy_per_m_std}",
    "energy/m, worst line (J/m)": "{energy_worst}",
}
RATIO_TEMPLATES = {pages.FLOOR_HEADER: "{floor_mean} / {floor_max}"}


def assert_benchmark_rows_hold(
    results: list, section: str, command: str, ratios: bool = True, page: Path = BENCHMARK
) -> None:
    """Each result's row of a benchmark table (by policy, robot, task and env column): success,
    tracking and energy; with ``ratios``, also energy over the best schedule's and tracking max over
    the floor (the results must then hold the schedules of the table's env)."""
    rows = {
        (policy_name(row["policy"]), row["robot"], row["task"], row["env"]): row
        for row in benchmark_rows(page, section)
    }
    for result in results:
        key = (result.policy, result.robot, result.task, result.env)
        assert key in rows, f"no row {key} in the {section} table: regenerate with `{command}`"
        row, summary = rows[key], result.summary
        measured = {
            "success": summary["success"]["mean"],
            "tracking_rms": summary["tracking_rms"]["mean"] * 1e3,
            "tracking_rms_std": summary["tracking_rms"]["std"] * 1e3,
            "tracking_max": summary["tracking_max"]["max"] * 1e3,
            "tracking_max_path": summary["tracking_max_path"]["max"] * 100,
            "energy_per_m": summary["energy_per_m"]["mean"],
            "energy_per_m_std": summary["energy_per_m"]["std"],
            "energy_worst": summary["energy_per_m"]["max"],
        }
        templates = dict(BENCHMARK_TEMPLATES)
        if ratios:
            templates |= RATIO_TEMPLATES
            measured |= {
                "floor_mean": summary["tracking_max_floor"]["mean"],
                "floor_max": summary["tracking_max_floor"]["max"],
            }
            ratio, _, schedule = row[pages.ENERGY_HEADER].partition(" ")
            assert schedule == f"({result.best_schedule.schedule_name})" and agrees(ratio, result.energy_vs_best), (
                f"{section} table, {result.policy}, {pages.ENERGY_HEADER!r}: the "
                f"table says {row[pages.ENERGY_HEADER]}, measured "
                f"{pages.energy_cell(result)}; regenerate with `{command}`"
            )
        cells = {
            f"{section} table, {result.policy}, {header!r}": (template, row[header])
            for header, template in templates.items()
        }
        assert_table_holds(cells, measured, command)


def test_benchmark_rows_hold_for_an_agent_and_the_controller_beside_it():
    """``ppo_nominal_line`` and the controller on its env, over the table's 20 seeds (the controller,
    its bases at home, is the nominal robot's one schedule: the energy ratio's denominator)."""
    agent = ROOT / "baselines" / "agents" / "ppo_nominal_line.zip"
    results = benchmark.benchmark([], agents=[agent], seeds=range(20))
    assert not results.skipped and not results.unscored and len(results) == 2
    assert results[0].schedule == "controller:adaptive,home" and results[1].best_schedule == results[0].schedule
    assert_benchmark_rows_hold(results, "benchmark", BENCHMARK_COMMAND)


def test_the_best_support_fractions_row_holds():
    """The ``f`` = 0.9 row of the support-fraction table (its command is on docs/results/energy.md)."""
    kwargs = {
        "spring_stiffness": 400,
        "base_drive": "self_locking",
        "base_efficiency": 0.3,
        "timestep": 0.005,
        "frame_skip": 4,
    }
    results = benchmark.benchmark(
        ["controller:improved,support,0.9"],
        robots=["vss"],
        tasks=["line"],
        seeds=range(20),
        env_kwargs=kwargs,
        schedules=False,
    )
    assert not results.skipped and len(results) == 1
    assert_benchmark_rows_hold(
        results,
        "support-fraction",
        "the benchmark command above the support-fraction table of docs/results/energy.md",
        ratios=False,
        page=ENERGY,
    )


def test_the_tracking_floor_row_of_line_4_holds():
    """The line whose floor is the highest, on the nominal robot: its floor and the adaptive
    controller's maximum error, as `rollbot-gym tracking-floor` measures them."""
    command = (
        "rollbot-gym tracking-floor --policies controller:adaptive --seeds 0..19 --env-kwargs randomize=True "
        "--readme docs/results/controller.md"
    )
    row = next(row for row in table(CONTROLLER, "tracking-floor") if row["line (seed)"] == "4")
    path, floor, adaptive = tracking_floor.measure("nominal", ["controller:adaptive"], [4], {"randomize": True})[0]
    cells = {
        "path": ("{path}", row["path (m)"]),
        "floor": ("{floor} %", row["nominal: floor"]),
        "adaptive": ("{adaptive} %", row["nominal: controller:adaptive"]),
    }
    assert_table_holds(cells, {"path": path, "floor": 100 * floor, "adaptive": 100 * adaptive}, command)


def test_the_readmes_headline_is_the_benchmark_tables_rows():
    """README.md's headline (``--headline``) comes from the benchmark run of docs/results/benchmark.md:
    each row's energy per metre, RMS tracking and success are the benchmark table's row of that
    policy and env, and its ratio is that energy over the nominal robot's controller's row."""
    text = read_section(README, "headline")
    envs = re.search(r"\(([^;()]+); the nominal robot: ([^()]+)\)", text)
    assert envs, f"the headline names no envs: regenerate with `{BENCHMARK_COMMAND}`"
    line = [row for row in benchmark_rows(BENCHMARK, "benchmark") if row["task"] == "line"]
    scored = {(row["policy"].strip("`"), row["env"]): row for row in line}
    rows = table(README, "headline")
    ratio_header = next(header for header in rows[0] if header.startswith("× the nominal robot's controller"))
    nominal = next(row for row in rows if row["robot"] == "nominal")
    denominator = float(scored[(nominal["policy"].strip("`"), envs[2])]["energy/m (J/m)"].split("±")[0])
    assert {row["robot"] for row in rows} == {"recommended", "nominal"} and len(rows) >= 3
    for row in rows:
        key = (row["policy"].strip("`"), envs[1] if row["robot"] == "recommended" else envs[2])
        assert key in scored, f"no benchmark row {key}: regenerate with `{BENCHMARK_COMMAND}`"
        mine = scored[key]
        energy = float(mine["energy/m (J/m)"].split("±")[0])
        assert row["energy/m (J/m)"] == f"{energy:.2f}", (row, mine)
        assert row["tracking RMS (mm)"] == mine["tracking RMS (mm)"].split("±")[0].strip(), (row, mine)
        assert float(row["success"].rstrip("%")) / 100 == pytest.approx(float(mine["success"]), abs=0.005 + 1e-9)
        assert float(row[ratio_header]) == pytest.approx(energy / denominator, rel=2e-3, abs=1e-3), row


def test_the_default_controllers_row_of_the_spring_bases_table_holds():
    """docs/results/optimum.md's spring-bases section: the default controller's energies and its
    bases' distance from the load-carrying position on the recommended robot, seed 0 (one episode)."""
    from rollbot_gym.studies.spring_bases import miss_rms, spring_bases

    page = RESULTS / "optimum.md"
    row = next(r for r in table(page, "spring-bases-v2") if r["policy"] == "`controller`")
    record = spring_bases(["controller"], "rollbot_gym/RollbotVSSLocking-v2", {"timestep": 0.005, "frame_skip": 4}, 0)
    measured = {
        "masses": record["controller"]["energy_masses"],
        "bases": record["controller"]["energy_bases"],
        "miss": miss_rms(record["controller"]) * 1e3,
    }
    cells = {
        "mass motors": ("{masses}", row["mass motors (J)"]),
        "base drives": ("{bases}", row["base drives (J)"]),
        "miss": ("{miss}", row["bases off q − l_s + G/k (mm RMS)"]),
    }
    assert_table_holds(cells, measured, "the spring-bases command above the section on docs/results/optimum.md")


# -- slopes and rough ground (docs/results/terrain.md, docs/theory/terrain.md) -------------------------------
TERRAIN_COMMAND = (
    "rollbot-gym terrain-study --policies controller:report controller:adaptive controller:slope "
    "sb3:baselines/agents/ppo_residual_nominalterrain_line.zip "
    "sb3:baselines/agents/ppo_residual_vsslockingterrain_line.zip "
    "--out baselines/terrain --readme docs/results/terrain.md --limits-page docs/theory/terrain.md"
)


def test_the_terrain_limits_are_the_statics_of_the_robots():
    """The theory page's limits table (exact: statics over the same seeded orientations)."""
    limits = {row["robot"]: row for row in table(TERRAIN_THEORY, "terrain-limits")}
    for env_id in terrain.TERRAIN_IDS:
        measured = grade_limits(gym.make(env_id))
        row = limits[terrain.robot_name(env_id)]
        cells = {
            "least": ("{least}°", row["hold: every orientation"]),
            "median": ("{median}°", row["hold: median"]),
            "most": ("{most}°", row["hold: best orientation"]),
            "climb": ("{climb}°", row["climb at the line's peak acceleration: every orientation"]),
        }
        values = {
            "least": measured.hold_least,
            "median": measured.hold_median,
            "most": measured.hold_most,
            "climb": measured.climb_least,
        }
        assert_table_holds(cells, values, TERRAIN_COMMAND)


def assert_grade_rows_hold(
    env_id: str, policies: tuple[str, ...], grade: float, checked: tuple[str, ...], columns: tuple[str, ...] = ()
) -> None:
    """``policies`` played again on ``env_id`` at ``grade`` (batched), and the rows of the policies
    ``checked`` (their table labels) compared with the committed grade tables: every column, or those
    of ``columns``."""
    plan = terrain.Plan(env_ids=(env_id,), policies=policies, grades=(grade,), roughness=())
    fresh = by_grade_and_policy(tables_of(terrain_pages.grade_table(terrain.run(plan), env_id)))
    committed = by_grade_and_policy(tables(TERRAIN, f"terrain-grades-{terrain.robot_slug(env_id)}"))
    for label in checked:
        row = (f"{grade:.1f}°", f"`{label}`")
        for column in columns or tuple(committed[row]):
            assert committed[row][column] == fresh[row][column], (
                f"{label}, {column}: regenerate with `{TERRAIN_COMMAND}`"
            )


def test_the_terrain_table_row_of_the_slope_controller_at_2_degrees():
    """The nominal robot's slope-aware controller at 2 degrees: its 60 lines played again (batched)."""
    columns = ("success: all", "uphill", "downhill", "across", "RMS (mm)", "max (% of path)", "J/m")
    slope = ("controller:slope",)
    assert_grade_rows_hold("rollbot_gym/RollbotNominalTerrain-v0", slope, 2.0, slope, columns)


def test_the_terrain_table_rows_of_the_recommended_robots_flat_controllers_at_0_degrees():
    """The report's and the flat ground's controllers on the recommended robot on level ground, beside
    the slope-aware one (their paired energy ratios need it): the rows that change when a flat tuning
    or the robot's schedule does, 180 lines played again (batched)."""
    policies = ("controller:report", "controller:adaptive", "controller:slope")
    assert_grade_rows_hold("rollbot_gym/RollbotVSSLockingTerrain-v0", policies, 0.0, policies)


# The shipped terrain agent's row, as the slope controller's above: the grade at 80 % of its robot's
# median holding limit (docs/theory/terrain.md), where the report's controller fails every line.
TERRAIN_AGENT = "sb3:baselines/agents/ppo_residual_vsslockingterrain_line.zip"
AGENT_LABEL = "ppo_residual_vsslockingterrain_line"  # its label in the tables


def test_the_terrain_table_row_of_the_recommended_robots_agent_at_2_5_degrees():
    """The recommended robot's terrain agent at 2.5 degrees beside the slope controller (its paired
    energy ratio needs both): 120 lines played again (batched)."""
    policies = ("controller:slope", TERRAIN_AGENT)
    assert_grade_rows_hold("rollbot_gym/RollbotVSSLockingTerrain-v0", policies, 2.5, (AGENT_LABEL,))


def tables_of(text: str) -> list[list[dict[str, str]]]:
    """The Markdown tables in ``text``, in order: each its rows, by column header."""
    return [rows for _, rows in captioned_tables_in(text)]


def by_grade_and_policy(grade_tables: list[list[dict[str, str]]]) -> dict[tuple[str, str], dict[str, str]]:
    """A robot's grade tables (success, then tracking and energy) joined: each row's cells by its
    grade and policy."""
    rows: dict[tuple[str, str], dict[str, str]] = {}
    for rows_of_table in grade_tables:
        for row in rows_of_table:
            rows.setdefault((row["grade"], row["policy"]), {}).update(row)
    return rows
