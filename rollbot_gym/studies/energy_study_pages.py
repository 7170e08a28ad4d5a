"""The energy study's pages (:mod:`rollbot_gym.studies.energy_study`): the command's stdout
(:func:`progress_line`, :func:`models_table`, :func:`best_line`, :func:`target_text`), its files
(:func:`write_csv`, :func:`plot`, :func:`plot_breakdown`) and the three tables of
``docs/results/energy.md`` (:func:`readme_sections`: :func:`per_metre_table`, :func:`breakdown_table`,
:func:`target_table`), each a function of the study's rows."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rollbot_gym.sim.energy import BASE_DRIVES, BASE_EFFICIENCY, ENERGY_MODELS
from rollbot_gym.sim.ledger import PARTS
from rollbot_gym.studies.energy_study import (
    LENGTH,
    MAX_ERROR,
    Row,
    Study,
    TargetCheck,
)
from rollbot_gym.tools.plots import pyplot
from rollbot_gym.tools.tables import markdown_table, seed_text

PART_LABELS = {"copper": "copper loss (holding)", "mass_motion": "mass motors, rest", "base_drive": "base drives, rest"}
Pick = tuple[str, float, str]
"""A variant's label, its stiffness (N/m) and a base drive: one column or row of a README table."""

# The README's three tables (their sections' names), and what they show of the sweep: the columns of
# the energy-per-metre table and the rows of the breakdown.
PER_METRE_SECTION, BREAKDOWN_SECTION, TARGET_SECTION = "energy-per-metre", "energy-breakdown", "energy-target-check"
README_COLUMNS: tuple[Pick, ...] = (
    ("nominal", 0.0, "direct"),
    ("spring", 400.0, "direct"),
    ("vss home", 200.0, "direct"),
    ("vss share", 200.0, "direct"),
    ("vss share", 400.0, "self_locking"),
    ("vss support", 400.0, "direct"),
    *(("vss support", k, "self_locking") for k in (200.0, 400.0, 800.0, 1600.0)),
)
README_BREAKDOWN: tuple[Pick, ...] = (
    ("nominal", 0.0, "direct"),
    ("spring", 800.0, "direct"),
    ("vss share", 200.0, "direct"),
    ("vss share", 200.0, "self_locking"),
    ("vss support", 400.0, "direct"),
    ("vss support", 400.0, "self_locking"),
    ("vss support", 1600.0, "self_locking"),
)


# -- what the command prints -------------------------------------------------------------------------------
def progress_line(row: Row) -> str:
    """One line per row of the sweep, as it comes."""
    return (
        f"T={row['duration_s']:g} s {row['variant']:11s} k={row['stiffness']:6.1f}: "
        f"{row['electrical_direct_per_m']:.2f} J/m direct, {row['electrical_self_locking_per_m']:.2f} "
        f"self-locking, max err {row['tracking_max_mm']:.2f} mm"
    )


def models_table(rows: list[Row], durations: Sequence[float], base_efficiency: float = BASE_EFFICIENCY) -> str:
    """Energy per metre of every row under every energy model and drive, the parts and the springs,
    with its title (Markdown, the command's stdout)."""
    models = [(model, drive) for model in ENERGY_MODELS for drive in BASE_DRIVES]
    headers = [
        "T (s)",
        "variant",
        "k (N/m)",
        *(f"{m} {d[0]}" for m, d in models),
        "electrical s vs nominal",
        "copper d",
        "copper s",
        "stored",
        "released",
        "max error (mm)",
    ]
    cells = []
    for duration in durations:
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")["electrical_direct_per_m"]
        cells += [
            [
                f"{duration:g}",
                r["variant"],
                f"{r['stiffness']:g}",
                *(f"{r[f'{m}_{d}_per_m']:.2f}" for m, d in models),
                f"{100 * (r['electrical_self_locking_per_m'] / nominal - 1):+.0f} %",
                f"{r['copper_direct_per_m']:.2f}",
                f"{r['copper_self_locking_per_m']:.2f}",
                f"{r['stored_per_m']:.3f}",
                f"{r['released_per_m']:.3f}",
                f"{r['tracking_max_mm']:.2f}",
            ]
            for r in here
        ]
    title = (
        "Energy per metre (J/m) under each energy model and base drive (d: direct, s: self-locking); "
        f"self-locking efficiency {base_efficiency:g}"
    )
    return f"{title}\n\n{markdown_table(headers, cells)}"


def best_line(variant: str, drive: str, stiffness: float) -> str:
    """The scheme the target check runs (:func:`best_scheme`'s)."""
    return f"least energy within {100 * MAX_ERROR:g} % tracking: {variant}, {drive}, k = {stiffness:g} N/m"


def target_text(check: TargetCheck) -> str:
    """The target check's table with its title, and the recommended stiffness (the command's stdout)."""
    headers = [
        "randomised",
        "robot",
        "k (N/m)",
        "energy/m (J/m)",
        "x nominal robot's controller",
        "worst line, x it",
        "max error (% of path)",
    ]
    cells = [
        [
            "yes" if r["randomize"] else "no",
            r["variant"],
            f"{r['stiffness']:g}",
            f"{r['energy_per_m']:.2f}",
            f"{r['vs_nominal']:.3f}",
            f"{r['worst_episode_vs_nominal']:.3f}",
            f"{r['max_error_pct']:.3f}",
        ]
        for r in check.rows
    ]
    lines = [
        f"Target check: {check.variant}, {check.drive}, on the random lines of seeds "
        f"{seed_text(check.seeds)} (mean over episodes)",
        "",
        markdown_table(headers, cells),
    ]
    lines += [
        "",
        f"recommended: {check.variant}, {check.drive}, k = {check.pick['stiffness']:g} N/m "
        f"({check.pick['vs_nominal']:.3f} x the nominal robot's controller on the same lines, randomised)",
    ]
    return "\n".join(lines)


def write_csv(rows: list[dict], path: Path) -> Path:
    """``rows`` (the sweep's, or a target check's) as a CSV with their keys as the header."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


# -- figures -----------------------------------------------------------------------------------------------
def _styles():
    colours = {"spring": "C0", "vss home": "C1", "vss share": "C2", "vss support": "C3"}
    return colours, {"direct": "-", "self_locking": "--"}


def plot(rows: list[Row], durations: Sequence[float], path: Path) -> None:
    """Electrical energy per metre against stiffness, one panel per travel time, a line per schedule
    and drive (the ``plots`` extra)."""
    plt = pyplot()
    colours, lines = _styles()
    fig, axes = plt.subplots(1, len(durations), figsize=(4.4 * len(durations), 4.0), sharey=True, squeeze=False)
    for ax, duration in zip(axes[0], durations, strict=True):
        here = [r for r in rows if r["duration_s"] == duration]
        nominal = next(r for r in here if r["variant"] == "nominal")
        ax.axhline(nominal["electrical_direct_per_m"], color="k", ls=":", label="nominal")
        for label, colour in colours.items():
            for drive in BASE_DRIVES if label.startswith("vss") else ("direct",):
                series = sorted((r["stiffness"], r[f"electrical_{drive}_per_m"]) for r in here if r["variant"] == label)
                name = label if label == "spring" else f"{label}, {drive.replace('_', '-')}"
                ax.plot(*zip(*series, strict=True), marker="o", ms=3, color=colour, ls=lines[drive], label=name)
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="spring stiffness k (N/m)",
            title=f"1 m in {duration:g} s (mean {LENGTH / duration:.3f} m/s)",
        )
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("electrical energy per metre (J/m)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Electrical energy per metre against stiffness and base drive (COM-shift controller)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_breakdown(rows: list[Row], duration: float, stiffnesses: Sequence[float], path: Path) -> None:
    """Stacked bars of where the joules go on the ``duration`` lines at ``stiffnesses``, and the
    springs' store and release (the ``plots`` extra)."""
    plt = pyplot()
    here = [r for r in rows if r["duration_s"] == duration]
    chosen = [r for r in here if r["variant"] == "nominal"]
    chosen += [r for k in stiffnesses for r in here if r["stiffness"] == k and r["variant"] != "nominal"]
    bars = [(r, drive) for r in chosen for drive in (BASE_DRIVES if r["variant"].startswith("vss") else ("direct",))]
    names = [
        r["variant"]
        + ("" if r["variant"] == "nominal" else f" {r['stiffness']:g}")
        + (f", {drive.replace('_', '-')}" if r["variant"].startswith("vss") else "")
        for r, drive in bars
    ]
    fig, (ax, springs) = plt.subplots(2, 1, figsize=(max(8.0, 0.55 * len(bars)), 8.5))
    x = np.arange(len(bars))
    bottom = np.zeros(len(bars))
    for part in PARTS:
        height = np.array([r[f"{part}_{drive}_per_m"] for r, drive in bars])
        ax.bar(x, height, bottom=bottom, label=PART_LABELS[part])
        bottom += height
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set(ylabel="electrical energy per metre (J/m)", title=f"Where the joules go: 1 m lines in {duration:g} s")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    springy = [r for r in chosen if r["variant"] != "nominal"]
    x = np.arange(len(springy))
    springs.bar(x - 0.2, [r["stored_per_m"] for r in springy], 0.4, label="stored")
    springs.bar(x + 0.2, [r["released_per_m"] for r in springy], 0.4, label="released")
    springs.set_xticks(x, [f"{r['variant']} {r['stiffness']:g}" for r in springy], rotation=60, ha="right", fontsize=8)
    springs.set(
        ylabel="spring energy per metre (J/m)", title="What the springs store and give back (sum over the four)"
    )
    springs.legend()
    springs.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# -- README tables ----------------------------------------------------------------------------------------
def _minus(text: str) -> str:
    return text.replace("-", "−")  # the README's typographic minus


def _joules(value: float) -> str:
    """J/m with two decimals, three below 0.1 J/m (where two would round most of it away)."""
    return _minus(f"{value:.2f}" if abs(value) >= 0.1 else f"{value:.3f}")


def _robot(variant: str, stiffness: float) -> str:
    return variant if variant == "nominal" else f"{variant.replace('vss', 'VSS')} {stiffness:g}"


def _drive(variant: str, drive: str) -> str:
    """The drive as a README names it: only where the schedule moves the bases."""
    return drive.replace("_", "-") if variant in ("vss share", "vss support") else ""


def _row(rows: list[Row], duration: float, variant: str, stiffness: float) -> Row | None:
    return next(
        (r for r in rows if (r["duration_s"], r["variant"], r["stiffness"]) == (duration, variant, stiffness)), None
    )


def per_metre_table(rows: list[Row], durations: Sequence[float]) -> str:
    """Electrical energy per metre of :data:`README_COLUMNS` per travel time, and the change against
    nominal (the columns the sweep measured)."""
    picks = [p for p in README_COLUMNS if _row(rows, durations[0], p[0], p[1])]
    names = [", ".join(filter(None, (_robot(v, k), _drive(v, d)))) for v, k, d in picks]
    lines = []
    for duration in durations:
        nominal_row = _row(rows, duration, "nominal", 0.0)
        assert nominal_row is not None, f"no nominal row at {duration} s"
        nominal = nominal_row["electrical_direct_per_m"]
        cells = []
        for variant, stiffness, drive in picks:
            row = _row(rows, duration, variant, stiffness)
            assert row is not None, f"no {variant} row at {duration} s"
            value = row[f"electrical_{drive}_per_m"]
            change = _minus(f" ({100 * (value / nominal - 1):+.0f} %)") if variant != "nominal" else ""
            cells.append(f"{value:.2f}{change}")
        lines.append([f"{duration:g} s ({LENGTH / duration:#.2g} m/s)", *cells])
    return markdown_table(["travel time (mean speed)", *names], lines) + "\n"


def breakdown_table(rows: list[Row], duration: float) -> str:
    """Where the joules of :data:`README_BREAKDOWN` go on the ``duration`` lines, and the springs' store
    (the rows the sweep measured)."""
    headers = [
        "robot",
        "drive",
        "copper loss (holding)",
        "mass motors, the rest",
        "base drives, the rest",
        "springs store",
        "springs give back",
    ]
    lines = []
    for variant, stiffness, drive in README_BREAKDOWN:
        r = _row(rows, duration, variant, stiffness)
        if r is None:
            continue
        cells = [
            _robot(variant, stiffness),
            _drive(variant, drive),
            _joules(r[f"copper_{drive}_per_m"]),
            _joules(r[f"mass_motion_{drive}_per_m"]),
            _joules(r[f"base_drive_{drive}_per_m"]) if variant.startswith("vss") else "",
            *((_joules(r["stored_per_m"]), _joules(r["released_per_m"])) if variant != "nominal" else ("", "")),
        ]
        lines.append(cells)
    return markdown_table(headers, lines) + "\n"


def target_table(target: list[dict], drive: str, lines: int) -> str:
    """The target check's rows (:attr:`TargetCheck.rows`, with its drive) on its ``lines`` lines."""
    headers = [
        "randomised",
        "robot",
        "energy/m (J/m)",
        f"× the nominal robot's controller on the same {lines} lines",
        "worst line, × the nominal robot's controller on it",
        "max tracking error (% of path)",
    ]
    cells = [
        [
            "yes" if r["randomize"] else "no",
            ", ".join(filter(None, (_robot(r["variant"], r["stiffness"]), _drive(r["variant"], drive)))),
            f"{r['energy_per_m']:.2f}",
            f"{r['vs_nominal']:.3f}",
            f"{r['worst_episode_vs_nominal']:.3f}",
            f"{r['max_error_pct']:.3f}",
        ]
        for r in target
    ]
    return markdown_table(headers, cells) + "\n"


def readme_sections(study: Study) -> dict[str, str]:
    """The results page's three tables of a study, by section name (:func:`rollbot_gym.tools.readme.write_section`)."""
    return {
        PER_METRE_SECTION: per_metre_table(study.rows, study.plan.durations),
        BREAKDOWN_SECTION: breakdown_table(study.rows, study.plan.bar_duration),
        TARGET_SECTION: target_table(study.target.rows, study.target.drive, len(study.target.seeds)),
    }
