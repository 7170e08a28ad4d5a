"""The energy study from Python, on a tiny plan: one travel time, one stiffness, one target seed.

Its rows are the committed tables' (docs/results/energy.md) where they overlap, and the physics holds:
the parts add up, a self-locking screw holds for free, the tracking stays within the bound.
"""

from pathlib import Path

import pytest

from rollbot_gym.sim.ledger import PARTS
from rollbot_gym.studies import energy_study as study
from rollbot_gym.studies import energy_study_pages as energy_pages
from rollbot_gym.tools.readme import read_section

ENERGY = Path(__file__).resolve().parents[2] / "docs" / "results" / "energy.md"
PLAN = study.Plan(durations=(10.0,), stiffness=(200.0,), target_seeds=(500,), target_stiffness=(200.0,))


def cells(section: str) -> list[list[str]]:
    """The rows of a Markdown table (the header first, no rule), as cells."""
    lines = [line for line in section.splitlines() if line.startswith("|") and not line.startswith("|---")]
    return [[cell.strip() for cell in line.strip().strip("|").split("|")] for line in lines]


@pytest.fixture(scope="module")
def rows():
    seen = []
    out = study.sweep(PLAN, progress=seen.append)
    assert seen == out
    return out


def test_the_sweep_runs_every_variant_once(rows):
    assert [(r["duration_s"], r["variant"], r["stiffness"]) for r in rows] == [
        (10.0, "nominal", 0.0),
        (10.0, "spring", 200.0),
        (10.0, "vss home", 200.0),
        (10.0, "vss share", 200.0),
        (10.0, "vss support", 200.0),
    ]
    assert energy_pages.progress_line(rows[0]).startswith("T=10 s nominal     k=   0.0: ")


def test_the_rows_are_the_committed_tables_where_they_overlap(rows):
    """Every column of the energy-per-metre table and every row of the breakdown that the tiny plan
    measures, cell for cell (the full study's command is on docs/results/energy.md)."""
    fresh, committed = (
        cells(energy_pages.per_metre_table(rows, PLAN.durations)),
        cells(read_section(ENERGY, energy_pages.PER_METRE_SECTION)),
    )
    ten = next(row for row in committed if row[0].startswith("10 s"))
    columns = dict(zip(committed[0], ten, strict=True))
    assert len(fresh[0]) == 5  # nominal, VSS home 200, VSS share 200 direct, VSS support 200 self-locking
    assert dict(zip(fresh[0], fresh[1], strict=True)) == {header: columns[header] for header in fresh[0]}

    fresh, committed = (
        cells(energy_pages.breakdown_table(rows, 10.0)),
        cells(read_section(ENERGY, energy_pages.BREAKDOWN_SECTION)),
    )
    assert [row[:2] for row in fresh[1:]] == [
        ["nominal", ""],
        ["VSS share 200", "direct"],
        ["VSS share 200", "self-locking"],
    ]
    for row in fresh[1:]:
        assert row in committed, row


def test_the_physics_of_the_rows_holds(rows):
    for r in rows:
        assert r["success"] == 1.0 and r["tracking_max_mm"] <= 1e3 * study.MAX_ERROR * study.LENGTH
        for drive in ("direct", "self_locking"):
            parts = sum(r[f"{part}_{drive}_per_m"] for part in PARTS)
            assert parts == pytest.approx(r[f"electrical_{drive}_per_m"], rel=1e-9)
            assert 0.0 < r[f"positive_work_{drive}_per_m"] <= r[f"absolute_work_{drive}_per_m"]
    nominal, support = rows[0], rows[-1]
    assert nominal["stored_per_m"] == nominal["released_per_m"] == 0.0
    assert nominal["electrical_direct_per_m"] == pytest.approx(nominal["electrical_self_locking_per_m"], rel=1e-12)
    # the support schedule's springs carry the load: on self-locking screws almost no copper loss is left
    assert support["copper_self_locking_per_m"] < 0.01 * support["copper_direct_per_m"]
    assert support["electrical_self_locking_per_m"] < 0.5 * nominal["electrical_direct_per_m"]


def test_the_target_check_of_the_best_scheme(rows):
    assert study.best_scheme(rows, PLAN.durations) == ("vss support", "self_locking", 200.0)
    check = study.check_targets(rows, PLAN)
    assert (check.variant, check.drive, check.stiffness, check.seeds) == ("vss support", "self_locking", 200.0, (500,))
    assert [(r["randomize"], r["variant"]) for r in check.rows] == [
        (False, "nominal"),
        (False, "vss support"),
        (True, "nominal"),
        (True, "vss support"),
    ]
    for r in check.rows:
        assert r["max_error_pct"] <= 100 * study.MAX_ERROR
        if r["variant"] == "nominal":
            assert r["vs_nominal"] == r["worst_episode_vs_nominal"] == 1.0
        else:
            assert r["vs_nominal"] < 0.5
    assert check.pick is check.rows[-1]
    assert "recommended: vss support, self_locking, k = 200 N/m" in energy_pages.target_text(check)
    assert "seeds 500 (mean over episodes)" in energy_pages.target_text(check)
    sections = energy_pages.readme_sections(study.Study(PLAN, rows, check))
    assert set(sections) == {
        energy_pages.PER_METRE_SECTION,
        energy_pages.BREAKDOWN_SECTION,
        energy_pages.TARGET_SECTION,
    }
    assert len(cells(sections[energy_pages.TARGET_SECTION])) == 1 + len(check.rows)


def test_the_files_of_the_results(rows, tmp_path):
    pytest.importorskip("matplotlib")
    energy_pages.write_csv(rows, tmp_path / "energy_study.csv")
    assert (tmp_path / "energy_study.csv").read_text().splitlines()[0].startswith("duration_s,variant,stiffness,")
    energy_pages.plot(rows, PLAN.durations, tmp_path / "energy_study.png")
    energy_pages.plot_breakdown(rows, PLAN.bar_duration, [200.0], tmp_path / "energy_breakdown.png")
    assert (tmp_path / "energy_study.png").stat().st_size > 0 and (tmp_path / "energy_breakdown.png").stat().st_size > 0
    table = energy_pages.models_table(rows, PLAN.durations, PLAN.base_efficiency)
    assert len(cells(table)) == 1 + len(rows)


def test_the_quick_plan_is_the_commands():
    quick = study.Plan().quick()
    assert (quick.durations, quick.stiffness, quick.target_seeds, quick.target_stiffness) == (
        (10.0,),
        (200.0, 800.0),
        (500, 501, 502),
        (200.0, 800.0),
    )
    assert quick.bar_duration == 10.0 and study.Plan(durations=(7.0, 15.0)).bar_duration == 7.0
