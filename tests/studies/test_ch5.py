"""The report's ch. 5 experiments from Python: the constant moment against its physics and the
committed table (docs/results/controller.md), one line run, the table's layout, and the evaluation's result."""

from pathlib import Path

import numpy as np
import pytest

from rollbot_gym.model.analytic import contact_inertia
from rollbot_gym.model.robots import build_model, robot_params
from rollbot_gym.studies import ch5, ch5_pages
from rollbot_gym.tools.readme import read_section

CONTROLLER = Path(__file__).resolve().parents[2] / "docs" / "results" / "controller.md"


def committed() -> dict[str, dict[str, str]]:
    """The committed ch. 5 table: row label -> column header -> cell."""
    lines = [
        line
        for line in read_section(CONTROLLER, ch5_pages.README_SECTION).splitlines()
        if line.startswith("|") and not line.startswith("|---")
    ]
    rows = [[cell.strip() for cell in line.strip().strip("|").split("|")] for line in lines]
    return {row[0]: dict(zip(rows[0][1:], row[1:], strict=True)) for row in rows[1:]}


def label(key: str) -> str:
    """The row label of the README row whose template names ``key``."""
    return next(
        text.format(episodes=ch5.EPISODES) for text, template in ch5_pages.README_ROWS.items() if "{" + key in template
    )


def test_the_constant_moment_rolls_the_centre_at_4_m_g_d_R_over_I_c():
    run = ch5.constant_moment("nominal")
    params = robot_params(build_model("nominal"), "nominal")
    by_hand = 4 * params.mass * -params.gravity[2] * ch5.MOMENT_OFFSET * params.shell_radius / contact_inertia(params)
    assert run.predicted == pytest.approx(by_hand, rel=1e-12)
    assert run.ok and abs(run.error) <= ch5.MOMENT_TOLERANCE
    data = run.record.arrays()
    assert data["time"].shape == (int(round(ch5.MOMENT_DURATION / 0.02)) + 1,)
    assert data["position"][-1, 0] == pytest.approx(0.5 * run.measured * ch5.MOMENT_DURATION**2, rel=0.05)
    assert abs(data["position"][-1, 1]) < 0.01 * data["position"][-1, 0]  # along world +x
    # the README's row, as the table rounds it
    cell = ch5_pages.README_ROWS[label("moment_pct")].format(**ch5.moment_summary(run.measured, run.predicted))
    assert cell == committed()[label("moment_pct")]["nominal"]
    text = ch5_pages.moment_text([run])
    assert text.splitlines()[-1].startswith("nominal  improved") and text.endswith("ok")


def test_a_line_run_meets_its_bars_and_spends_what_the_table_says(tmp_path):
    record = ch5.straight_line("nominal", "improved", ch5.LINE_DIRECTIONS["+y"])
    assert ch5.line_ok(record)
    errors = np.asarray(record.tracking_error)
    assert errors.max() <= ch5.LINE_MAX_ERROR and errors[-1] <= ch5.LINE_FINAL_ERROR
    data = record.arrays()
    assert data["position"][-1] == pytest.approx([0.0, ch5.LINE_LENGTH], abs=ch5.LINE_FINAL_ERROR)
    energy = record.totals()
    assert 0.0 < energy["work_positive"] < energy["energy"] and energy["joule_loss"] < energy["energy"]
    cell = ch5_pages.README_ROWS[label("work_positive")].format(**energy)
    assert cell == committed()[label("work_positive")]["nominal"]
    assert "nominal  improved  +y" in ch5_pages.line_text({"nominal": {("improved", "+y"): record}})
    pytest.importorskip("matplotlib")
    assert ch5_pages.line_figures({"nominal": {("improved", "+y"): record}}, tmp_path) == [
        tmp_path / "line_nominal_improved.png"
    ]
    assert (tmp_path / "line_nominal_improved.png").stat().st_size > 0


def test_the_readme_table_has_the_committed_rows_and_columns():
    summary = dict.fromkeys(
        (
            "moment_pct",
            "line_max_mm",
            "line_final_mm",
            "report_max_mm",
            "report_final_mm",
            "work_positive",
            "joule_loss",
            "energy",
            "success_pct",
            "error_mean_mm",
            "error_max_mm",
            "energy_per_m",
        ),
        1.0,
    )
    table = ch5_pages.readme_table({robot: summary for robot in ch5.ROBOTS}, ch5.EPISODES)
    lines = [line for line in table.splitlines() if not line.startswith("|---")]
    fresh = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]
    rows = committed()
    assert fresh[0][1:] == list(next(iter(rows.values()))) == ["nominal", "spring", "VSS"]
    assert [row[0] for row in fresh[1:]] == list(rows)


def test_passed_needs_every_improved_run_within_its_bar():
    def moment(tuning: str, measured: float) -> ch5.MomentRun:
        return ch5.MomentRun("nominal", tuning, ch5.Record(), measured, 1.0)

    assert ch5.passed([moment("improved", 1.01), moment("report", 1.5)], {})
    assert not ch5.passed([moment("improved", 1.03)], {})


def test_evaluate_the_controller_on_random_lines():
    pytest.importorskip("stable_baselines3")
    result = ch5.evaluate("nominal", "improved", episodes=1, seed=0)
    assert result["success"] == 1.0 and result["physics_errors"] == 0
    assert 0.0 < result["error_mean"] <= result["error_max"] < ch5.LINE_MAX_ERROR
    assert result["distance"] > 0.1 and result["energy_per_m"] > result["work_positive_per_m"] > 0.0
    text = ch5_pages.evaluation_text({("nominal", "improved"): result}, 1, 0)
    assert "1 episodes, seed 0" in text and text.splitlines()[-1].startswith("nominal  improved")
    summaries = ch5.summaries([], {}, {("nominal", "improved"): result, ("nominal", "report"): result})
    assert summaries == {"nominal": ch5.evaluation_summary(result)}
