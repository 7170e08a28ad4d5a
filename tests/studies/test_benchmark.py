"""The benchmark as a library: rows as data from Python, the two distances from an optimum in every
row, the env column, randomised episodes that every policy meets alike, and the files."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rollbot_gym
from rollbot_gym.control.tracking_floor import tracking_floor
from rollbot_gym.studies import benchmark as bench
from rollbot_gym.studies import benchmark_pages as pages
from rollbot_gym.studies import benchmark_targets as targets
from rollbot_gym.studies.benchmark import SCHEDULES, Results, Row, benchmark, env_label
from rollbot_gym.studies.benchmark_files import write_outputs
from rollbot_gym.studies.benchmark_pages import (
    ENERGY_HEADER,
    FLOOR_HEADER,
    RANDOMISED_HEADERS,
    WORST_ENERGY_HEADER,
    agents_table,
    markdown_table,
)

ROOT = Path(__file__).resolve().parents[2]
NOMINAL = "rollbot_gym/RollbotNominal-v1"
LOCKING = rollbot_gym.RECOMMENDED_ID
FAST = {"timestep": 0.005, "frame_skip": 4}


def test_the_docstring_example_runs_from_python_without_argparse():
    rows = benchmark(policies=["controller"], env_ids=[NOMINAL], tasks=["line"], seeds=[0, 1])
    assert isinstance(rows, Results) and len(rows) == 1 and not rows.skipped and not rows.unscored
    (row,) = rows
    assert (row.policy, row.robot, row.task, row.env_id, row.env) == (
        "controller",
        "nominal",
        "line",
        NOMINAL,
        "RollbotNominal-v1",
    )
    assert row.seeds == [0, 1] and len(row.metrics) == 2 and row.summary["success"]["mean"] == 1.0
    # The controller with its bases at home is the home schedule: it stands for it, and is the best there.
    assert row.schedule == "controller:adaptive,home" and row.energy_vs_best == 1.0
    table = markdown_table(rows)
    assert table.splitlines()[0] == "`RollbotNominal-v1` (nominal robot, line task):"  # the env's caption
    header = table.splitlines()[2]
    assert f"| {ENERGY_HEADER} |" in header and f"| {FLOOR_HEADER} |" in header
    worst = max(m["energy_per_m"] for m in row.metrics)  # the worst line beside the mean
    assert (
        f"| {WORST_ENERGY_HEADER} |" in header
        and f"± {row.summary['energy_per_m']['std']:.2f} | {worst:.2f} |" in table
    )
    assert "| `controller (adaptive, home)` | 1.00 |" in table and "| 1.00 (home) |" in table
    assert bench.__doc__.count(
        '>>> rows = benchmark(policies=["controller"], env_ids=["rollbot_gym/RollbotNominal-v1"]'
    )


def test_each_line_episode_has_its_floor_and_the_ratio_to_it():
    rows = benchmark(
        policies=["controller", "random"], env_ids=[NOMINAL], tasks=["line", "goal"], seeds=[0, 1], schedules=False
    )
    with gym.make(NOMINAL, task="line") as env:
        floors = []
        for seed in (0, 1):
            env.reset(seed=seed)
            floors.append(tracking_floor(env))
    for row in rows:
        if row.task == "line":
            assert [m["tracking_floor"] for m in row.metrics] == floors  # the same episodes for every policy
            ratios = [m["tracking_max"] / m["tracking_floor"] for m in row.metrics]
            assert [m["tracking_max_floor"] for m in row.metrics] == ratios
            assert row.summary["tracking_max_floor"]["mean"] == pytest.approx(np.mean(ratios))
            assert row.summary["tracking_max_floor"]["max"] == max(ratios) and min(ratios) >= 1.0  # a floor
            assert pages.floor_cell(row) == f"{np.mean(ratios):.2f} / {max(ratios):.2f}"
        else:  # only the line task has a floor
            assert all(math.isnan(m["tracking_floor"]) for m in row.metrics) and pages.floor_cell(row) == "n/a"
    controller = next(r for r in rows if (r.policy, r.task) == ("controller", "line"))
    assert controller.summary["tracking_max_floor"]["max"] < 3.0  # near the bound (1.5 x on these lines)


def test_energy_is_divided_by_the_best_schedule_that_succeeds_on_the_same_env():
    rows = benchmark(policies=["controller"], env_ids=[LOCKING], tasks=["line"], seeds=[0], env_kwargs=FAST)
    specs = [row.spec for row in rows]
    # Every schedule the robot has is scored once: "controller" is the support schedule on the
    # self-locking robot (not scored twice).
    assert specs == ["controller", SCHEDULES[0], SCHEDULES[1], SCHEDULES[3]] and rows[0].schedule == SCHEDULES[2]
    energy = {row.schedule: row.summary["energy_per_m"]["mean"] for row in rows}
    best = min(energy, key=energy.get)
    assert str(best).startswith("controller:adaptive,support")  # the springs carry the load
    for row in rows:
        assert row.best_schedule == best
        assert row.energy_vs_best == pytest.approx(energy[row.schedule] / energy[best])
    assert rows[1].schedule == SCHEDULES[0] and rows[1].energy_vs_best > 10  # bases at home fight 1600 N/m springs
    assert pages.energy_cell(rows[0]) == f"{rows[0].energy_vs_best:.2f} ({best.schedule_name})"


def _row(spec: str, success: float, energy: float, env_kwargs: dict | None = None) -> Row:
    summary = {"success": {"mean": success}, "energy_per_m": {"mean": energy}}
    return Row(
        spec,
        spec,
        "vss",
        "line",
        LOCKING,
        {"task": "line", **(env_kwargs or {})},
        [0],
        [],
        summary,
        schedule=spec if spec in SCHEDULES else None,
    )


def test_a_schedule_that_fails_is_no_denominator_and_envs_do_not_mix():
    rows = [
        _row("controller:adaptive,support", 0.5, 1.0),
        _row("controller:adaptive,share", 1.0, 4.0),
        _row("agent", 1.0, 6.0),
        _row("controller:adaptive,support", 1.0, 2.0, {"randomize": True}),
        _row("agent", 1.0, 3.0, {"randomize": True}),
    ]
    bench._energy_ratios(rows)
    assert [(r.energy_vs_best, r.best_schedule) for r in rows] == [
        (0.25, "controller:adaptive,share"),
        (1.0, "controller:adaptive,share"),
        (1.5, "controller:adaptive,share"),
        (1.0, "controller:adaptive,support"),
        (1.5, "controller:adaptive,support"),
    ]
    alone = [_row("agent", 1.0, 6.0)]
    bench._energy_ratios(alone)
    assert math.isnan(alone[0].energy_vs_best) and pages.energy_cell(alone[0]) == "n/a"


def test_an_observation_option_does_not_hide_the_reference_on_the_nominal_robot():
    """A spring agent that observes its setpoints is judged against the nominal robot's controller
    on the same physics: ``observe_setpoints`` changes what it sees, not what any robot spends. A
    physics argument (a stiffness) still keeps the envs apart."""
    nominal = Row(
        bench.HOME_SCHEDULE,
        bench.HOME_SCHEDULE,
        "nominal",
        "line",
        NOMINAL,
        {"task": "line", **FAST},
        [0],
        [],
        {},
        schedule=bench.HOME_SCHEDULE,
    )
    agent = _row("agent", 1.0, 5.0, {**FAST, "observe_setpoints": True})
    base, ratio, whose = targets.reference_row([nominal, agent], agent)
    assert (
        base is nominal and whose == "nominal robot's controller" and ratio == targets.SPRING_TARGETS["self_locking"][1]
    )
    stiffer = _row("agent", 1.0, 5.0, {**FAST, "observe_setpoints": True, "spring_stiffness": 400.0})
    assert targets.reference_row([nominal, stiffer], stiffer)[0] is None


def test_the_env_column_is_the_registered_id_and_what_differs_from_it():
    assert env_label(LOCKING, {"task": "line", **FAST}) == "RollbotVSSLocking-v2, frame_skip=4, timestep=0.005"
    # The ID's own kwargs, the task and render arguments are not repeated.
    assert env_label(LOCKING, {"task": "goal", "spring_stiffness": 1600.0, "width": 96}) == "RollbotVSSLocking-v2"
    assert env_label(LOCKING, {"spring_stiffness": 400}) == "RollbotVSSLocking-v2, spring_stiffness=400"
    # Two robots of the same kwargs no longer read alike (the v1 self-locking robot is not the VSS robot).
    assert env_label("rollbot_gym/RollbotVSS-v1", FAST) != env_label("rollbot_gym/RollbotVSSLocking-v1", FAST)


def test_randomised_episodes_draw_the_same_robots_for_every_agent_and_reference(tmp_path):
    """``randomised=True`` scores the agent and its references once more with ``randomize=True``:
    every row of that env meets the same drawn robots (the seeds fix the draw), which a fresh env
    reset with the same seed draws too; the agents section gets the randomised table, the worst line
    beside the mean."""
    agent = ROOT / "baselines" / "agents" / "ppo_nominal_line.zip"
    pytest.importorskip("stable_baselines3")
    rows = benchmark(policies=[], env_ids=[], agents=[agent], seeds=[3, 4], randomised=True, schedules=False)
    assert [(r.policy, r.randomised_pass) for r in rows] == [
        ("controller", False),
        ("ppo_nominal_line", False),
        ("controller", True),
        ("ppo_nominal_line", True),
    ]
    randomised = [r for r in rows if r.randomised_pass]
    assert all(r.env_kwargs["randomize"] is True and "randomize=True" in r.env for r in randomised)
    drawn = []
    with gym.make(NOMINAL, **{**randomised[0].env_kwargs}) as env:
        for seed in (3, 4):
            env.reset(seed=seed)
            drawn.append((tracking_floor(env), env.unwrapped.model.body_mass.copy()))
    nominal_floors = [m["tracking_floor"] for m in rows[0].metrics]
    for row in randomised:
        assert [m["tracking_floor"] for m in row.metrics] == [floor for floor, _ in drawn]
    assert nominal_floors != [floor for floor, _ in drawn]  # randomised robots, other floors
    assert not np.array_equal(drawn[0][1], drawn[1][1])  # each seed its own robot
    lines = agents_table(rows).splitlines()
    header = lines.index("| " + " | ".join(RANDOMISED_HEADERS) + " |")
    mine, line = randomised[1].summary, lines[header + 2]
    assert line == (
        f"| `ppo_nominal_line` | {mine['success']['mean']:.0%} | {mine['tracking_rms']['mean'] * 1e3:.2f} mm | "
        f"{mine['tracking_max_path']['max'] * 100:.3f} % | {mine['energy_per_m']['mean']:.2f} J/m | "
        f"{max(m['energy_per_m'] for m in randomised[1].metrics):.2f} J/m |"
    )


def test_an_agent_trained_under_randomisation_gets_its_nominal_column_on_the_nominal_robot(tmp_path):
    """With ``randomised=True``, an agent whose sidecar says ``randomize=True`` is scored once on the
    nominal robot and once on drawn robots, as every other agent is: its two columns differ."""
    pytest.importorskip("stable_baselines3")
    import yaml

    source = ROOT / "baselines" / "agents"
    for suffix in (".zip", "_vecnormalize.pkl", "_curve.csv"):
        shutil.copy(source / f"ppo_nominal_line{suffix}", tmp_path / f"ppo_nominal_line{suffix}")
    sidecar = yaml.safe_load((source / "ppo_nominal_line.yml").read_text())
    sidecar["env_kwargs"]["randomize"] = True
    (tmp_path / "ppo_nominal_line.yml").write_text(yaml.safe_dump(sidecar))
    rows = benchmark(
        policies=[], env_ids=[], agents=[tmp_path / "ppo_nominal_line.zip"], seeds=[3], randomised=True, schedules=False
    )
    agent = {r.randomised_pass: r for r in rows if r.agent}
    assert sorted(agent) == [False, True]
    assert "randomize" not in agent[False].env_kwargs and agent[True].env_kwargs["randomize"] is True
    assert agent[False].metrics[0]["tracking_floor"] != agent[True].metrics[0]["tracking_floor"]


def test_the_files_hold_the_ratios_and_a_pareto_figure_per_robot(tmp_path):
    pytest.importorskip("matplotlib")
    rows = benchmark(
        policies=["controller", "random"],
        env_ids=[NOMINAL, "rollbot_gym/RollbotVSS-v1"],
        tasks=["line"],
        seeds=[0],
        env_kwargs={"max_episode_steps": 60},
    )
    paths = write_outputs(rows, tmp_path, command="rollbot-gym benchmark --seeds 0")
    names = {path.name for path in paths}
    assert {
        "table.md",
        "results.csv",
        "episodes.csv",
        "results.json",
        "trajectory_line.png",
        "energy_per_metre.png",
        "pareto_nominal.png",
        "pareto_vss.png",
    } <= names
    assert all((tmp_path / name).stat().st_size > 1000 for name in names if name.endswith(".png"))
    document = json.loads((tmp_path / "results.json").read_text())
    assert document["settings"]["command"] == "rollbot-gym benchmark --seeds 0"
    for row in document["results"]:
        assert set(row) >= {"env_id", "env_kwargs", "energy_per_m_vs_best_schedule", "tracking_max_vs_floor"}
        assert row["env"].startswith(row["env_id"].rpartition("/")[2])
    header = (tmp_path / "results.csv").read_text().splitlines()[0]
    assert "energy_vs_best_schedule,best_schedule" in header and "tracking_max_floor_mean" in header
    table = (tmp_path / "table.md").read_text()
    share = table.index("`RollbotVSS-v1, max_episode_steps=60` (vss robot, line task):")
    assert table.index("| `controller:adaptive,share` |", share) > share


@pytest.fixture(scope="module")
def headline_run():
    """The recommended robot's shipped agent on its env (its controller and schedules beside it) and
    the nominal robot's controller on the same arguments, one line."""
    pytest.importorskip("stable_baselines3")
    agent = ROOT / "baselines" / "agents" / "ppo_vsslocking_v2_line.zip"
    return benchmark(["controller"], env_ids=[NOMINAL], tasks=["line"], seeds=[0], env_kwargs=FAST, agents=[agent])


def test_the_headline_names_each_ratios_denominator_and_takes_it_from_the_same_lines(headline_run):
    rows = {(r.env_id, r.policy): r for r in headline_run}
    nominal, agent = rows[(NOMINAL, "controller")], rows[(LOCKING, "ppo_vsslocking_v2_line")]
    controller = rows[(LOCKING, "controller")]
    best = next(r for r in headline_run if r.env_id == LOCKING and r.schedule == controller.best_schedule)
    text = pages.headline_table(headline_run, "rollbot-gym benchmark --seeds 0")
    assert text.startswith("Made by `rollbot-gym benchmark --seeds 0`: the line task, seeds 0, ")
    assert (
        "(RollbotVSSLocking-v2, frame_skip=4, timestep=0.005; the nominal robot: RollbotNominal-v1, frame_skip=4, "
        "timestep=0.005)" in text
    )
    table = [line for line in text.splitlines() if line.startswith("| ")]
    assert table[0] == (
        "| robot | what | policy | energy/m (J/m) | × the nominal robot's controller on the same "
        "1 line | tracking RMS (mm) | success |"
    )
    body = {line.split(" | ")[1]: line for line in table[1:]}
    expected = [
        "its default controller",
        "the best analytic schedule",
        "the best agent",
        "its controller: the ratio's denominator",
    ]
    if best is controller:  # one row, both names
        expected[:2] = ["its default controller, the best analytic schedule"]
    assert list(body) == expected
    for what, row in zip(
        expected, [controller, *([best] if best is not controller else []), agent, nominal], strict=True
    ):
        energy = row.mean("energy_per_m")
        assert body[what].endswith(
            f"| {energy:.2f} | {energy / nominal.mean('energy_per_m'):.3f} | "
            f"{row.mean('tracking_rms') * 1e3:.2f} | {row.mean('success'):.0%} |"
        ), body[what]
    assert body[expected[-1]].startswith("| nominal | ") and "| 1.000 |" in body[expected[-1]]
    assert "`controller (adaptive, support)`" in body[expected[0]]  # what the plain controller ran there


def test_a_headline_without_its_rows_says_what_is_missing(headline_run):
    with pytest.raises(ValueError, match="no line rows on rollbot_gym/RollbotVSSLocking-v2"):
        pages.headline_table([r for r in headline_run if r.env_id != LOCKING])
    with pytest.raises(ValueError, match="no row of the nominal robot's controller"):
        pages.headline_table([r for r in headline_run if r.env_id != NOMINAL])


def test_the_benchmark_command_writes_the_headline_section(headline_run, tmp_path, monkeypatch):
    from rollbot_gym.cli import benchmark as cli
    from rollbot_gym.tools.readme import markers, read_section

    monkeypatch.chdir(tmp_path)  # its outputs/benchmark, not the checkout's
    monkeypatch.setattr(cli, "benchmark", lambda *args, **kwargs: headline_run)
    monkeypatch.setattr(cli, "write_outputs", lambda *args, **kwargs: [])
    readme = tmp_path / "README.md"
    readme.write_text("# Title\n" + "\n".join(markers(cli.HEADLINE_SECTION)) + "\nafter\n")
    argv = ["--policies", "controller", "--agents", "--seeds", "0", "--headline", str(readme)]
    assert cli.main(argv) == 0
    written = read_section(readme, cli.HEADLINE_SECTION)
    assert written.strip() == pages.headline_table(headline_run, f"rollbot-gym benchmark {' '.join(argv)}").strip()
    assert readme.read_text().endswith("after\n")
    without = Results([r for r in headline_run if r.env_id != LOCKING])
    monkeypatch.setattr(cli, "benchmark", lambda *args, **kwargs: without)
    assert cli.main(argv) == 1  # the headline's rows are missing: said, and the status says so


def test_rows_kept_in_a_folder_are_read_back_by_a_run_with_the_same_arguments(tmp_path):
    """``keep``: each row written once scored; the same run again reads every row back, the same
    numbers and first episode, and another seed is scored anew."""
    from rollbot_gym.studies.benchmark_store import RowStore

    keep, said = tmp_path / "kept", []
    run = {"env_ids": [NOMINAL], "tasks": ["line"], "schedules": False, "env_kwargs": {"max_episode_steps": 60}}
    first = benchmark(["controller", "random"], seeds=[0], keep=keep, **run)
    assert len(RowStore(keep)) == 2
    again = benchmark(["controller", "random"], seeds=[0], keep=keep, progress=said.append, **run)
    assert len(said) == 2 and all("back from the rows kept" in line for line in said), said
    for old, new in zip(first, again, strict=True):
        assert old.metrics[0].keys() == new.metrics[0].keys()
        np.testing.assert_array_equal([list(m.values()) for m in old.metrics], [list(m.values()) for m in new.metrics])
        np.testing.assert_array_equal(old.example.path, new.example.path)
        assert (old.controller, old.energy_vs_best, old.schedule) == (new.controller, new.energy_vs_best, new.schedule)
    said.clear()
    benchmark(["controller"], seeds=[1], keep=keep, progress=said.append, **run)
    assert len(said) == 1 and said[0].startswith("scored controller") and len(RowStore(keep)) == 3


def test_the_schedules_take_the_default_tuning_of_the_ground():
    """On flat ground the analytic schedules are the adaptive tuning's; on a terrain ID, whose flat
    tunings lose every line from a grade, the slope-aware tuning's, the same spring-base schedules."""
    flat = gym.make(rollbot_gym.RECOMMENDED_ID)
    terrain = gym.make(rollbot_gym.RECOMMENDED_TERRAIN_ID)
    assert bench.schedules_for(flat, SCHEDULES) == list(SCHEDULES)
    sloped = bench.schedules_for(terrain, SCHEDULES)
    assert [str(spec) for spec in sloped] == [str(spec).replace(":adaptive,", ":slope,") for spec in SCHEDULES]
    assert [spec.fields[1:] for spec in sloped] == [spec.fields[1:] for spec in SCHEDULES]
    flat.close()
    terrain.close()


def test_a_table_with_a_repeated_header_is_refused():
    """Read back by header, a repeated column would be lost: the writer refuses it."""
    from rollbot_gym.tools.tables import markdown_table

    assert markdown_table(("a", "b"), [("1", "2")]) == "| a | b |\n|---|---|\n| 1 | 2 |"
    with pytest.raises(ValueError, match="repeated table headers: best"):
        markdown_table(("best", "median", "best"), [("1", "2", "3")])


def test_a_reference_on_another_robot_stands_on_the_same_ground():
    """A terrain agent's reference on the nominal robot is the nominal terrain ID's controller, never
    the flat ID's: the ground each ID registers is part of what must match."""
    step = {"timestep": 0.005, "frame_skip": 4}
    nominal_terrain = bench.physics_kwargs("rollbot_gym/RollbotNominalTerrain-v0", step)
    assert bench.physics_kwargs(rollbot_gym.RECOMMENDED_TERRAIN_ID, step) == nominal_terrain
    assert bench.physics_kwargs(rollbot_gym.ROBOT_IDS["nominal"], step) != nominal_terrain
    assert bench.physics_kwargs(rollbot_gym.ROBOT_IDS["nominal"], step) == step
