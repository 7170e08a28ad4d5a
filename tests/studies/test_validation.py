"""The report's ch. 4 with MuJoCo as the reference: every tolerance of the foundation issue."""

import numpy as np
import pytest

from rollbot_gym.studies import validation, validation_pages

RUNS = [(robot, name) for name, exp in validation.EXPERIMENTS.items() for robot in exp.robots]


@pytest.fixture(scope="module", params=RUNS, ids=[f"{r}-{e}" for r, e in RUNS])
def comparison(request):
    robot, experiment = request.param
    return validation.compare(validation.run_experiment(robot, experiment, duration=10.0))


def test_trajectories_are_imposed_within_half_a_millimetre(comparison):
    assert comparison.tracking <= 0.5e-3


def test_kinematics_equal_mujoco_body_kinematics(comparison):
    assert comparison.position <= 1e-9
    assert comparison.velocity <= 1e-9
    assert comparison.acceleration <= 1e-9


def test_actuator_forces_equal_mujoco_within_1e_6(comparison):
    assert comparison.force <= 1e-6
    if comparison.robot == "vss":
        assert comparison.base_force <= 1e-6
    else:
        assert np.isnan(comparison.base_force)


def test_exact_forward_model_follows_mujoco_within_1_percent_of_the_path(comparison):
    assert comparison.path_length > 0.1  # the robot really rolls in every experiment
    assert comparison.forward_exact <= 0.01
    # The report's simplified balance (3.18) is reported, not asserted; it must at least be worse.
    assert comparison.forward_simplified > comparison.forward_exact


def test_work_energy_balance(comparison):
    assert comparison.work_energy <= 0.01
    assert comparison.work_energy_max <= 0.01
    # With the contact's work added the books close to integration error.
    assert comparison.work_energy_with_contact <= comparison.work_energy
    # The analytic energies agree with MuJoCo's energy functions.
    assert comparison.energy_change_analytic == pytest.approx(comparison.energy_change, abs=1e-6)


def test_failures_reports_a_missed_tolerance(comparison):
    assert validation.failures(comparison) == []
    broken = validation.Comparison(**{**comparison.__dict__, "force": 1e-3})
    assert validation.failures(broken) == ["force=0.001 > 1e-06"]


@pytest.mark.parametrize("robot, experiment", [("nominal", "exp2"), ("vss", "vss2")])
def test_the_coarser_5_ms_physics_step_meets_every_tolerance(robot, experiment):
    """The env's ``timestep=0.005`` option (README, Speed) is validated like the default step."""
    from rollbot_gym.model.robots import build_model

    model = build_model(robot, timestep=0.005)
    comparison = validation.compare(validation.run_experiment(robot, experiment, duration=5.0, model=model))
    assert validation.failures(comparison) == []
    assert comparison.forward_exact <= 0.001 and comparison.work_energy_max <= 0.002


def test_runs_lists_each_experiment_on_the_robots_it_applies_to():
    assert validation.runs() == [
        ("nominal", "exp1"),
        ("nominal", "exp2"),
        ("spring", "exp1"),
        ("spring", "exp2"),
        ("vss", "vss1"),
        ("vss", "vss2"),
    ]
    assert validation.runs(["vss", "nominal"], ["exp1", "vss2"]) == [("nominal", "exp1"), ("vss", "vss2")]
    assert validation.runs(["vss"], ["exp1"]) == []


def test_run_one_writes_the_figures_and_the_tables_show_every_column(tmp_path):
    """A short run from Python (no argparse): its figures, and the tables, CSV and legend of its comparison."""
    validation_plots = pytest.importorskip("rollbot_gym.studies.validation_plots")  # matplotlib
    comparison = validation.run_one("vss", "vss1", duration=0.5, figures=tmp_path)
    assert sorted(path.name for path in tmp_path.glob("*.png")) == [
        f"vss_vss1_{name}.png" for name in sorted(validation_plots.FIGURES)
    ]
    assert (comparison.robot, comparison.experiment) == ("vss", "vss1")

    def cells(text: str) -> list[list[str]]:
        return [
            [cell.strip() for cell in line.strip("|").split("|")]
            for line in text.splitlines()
            if not line.startswith("|---")
        ]

    full, short, readme = (
        cells(f([comparison]))
        for f in (validation_pages.table, validation_pages.short_table, validation_pages.readme_table)
    )
    assert full[0] == ["robot", "experiment", *(col.header for col in validation_pages.COLUMNS), "result"]
    assert short[0] == ["robot", "exp.", *validation_pages.README_COLUMNS, "result"] and readme[0] == short[0][:-1]
    assert full[1][-1] == short[1][-1] == ("FAIL" if validation.failures(comparison) else "pass")
    assert readme[1][2] == f"{1e3 * comparison.tracking:.3f}" == full[1][2]
    csv = validation_pages.write_csv([comparison], tmp_path / "validation.csv").read_text().splitlines()
    assert len(csv) == 2 and csv[0].startswith("robot,experiment,tracking max err (mm),")
    legend = validation_pages.legend()
    assert legend.startswith("Asserted: ") and all(
        col.label in legend for col in validation_pages.COLUMNS if col.key in validation.TOLERANCES
    )


def test_a_value_that_does_not_apply_reads_as_a_dash():
    comparison = validation.compare(validation.run_experiment("nominal", "exp1", duration=0.2))
    assert np.isnan(comparison.base_force)
    assert validation_pages.readme_cells(comparison)["base force err"] == "—"
    assert next(col for col in validation_pages.COLUMNS if col.key == "base_force").cell(comparison) == "—"
