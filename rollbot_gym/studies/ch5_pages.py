"""The pages of the report's ch. 5 experiments (:mod:`rollbot_gym.studies.ch5`): the results page's
table (:func:`readme_table` of :func:`~rollbot_gym.studies.ch5.summaries`), the command's stdout
(:func:`moment_text`, :func:`line_text`, :func:`evaluation_text`) and the figures
(:func:`moment_figures`, :func:`line_figures`; the ``plots`` extra)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rollbot_gym.studies.ch5 import (
    EPISODES,
    LINE_DIRECTIONS,
    LINE_DURATION,
    LINE_FINAL_ERROR,
    LINE_LENGTH,
    LINE_MAX_ERROR,
    MOMENT_DURATION,
    MOMENT_FIT_FROM,
    MOMENT_OFFSET,
    MOMENT_TOLERANCE,
    MomentRun,
    Record,
    Summary,
    line_ok,
)
from rollbot_gym.tools.plots import pyplot
from rollbot_gym.tools.tables import markdown_table

README_SECTION = "ch5-table"
README_HEADERS = {"nominal": "nominal", "spring": "spring", "vss": "VSS"}  # robot -> column
README_ROWS = {  # row label -> cell template over a robot's Summary; {episodes} in a label is --episodes
    "constant moment, 10 mm offset: measured vs predicted acceleration (bar 2 %)": "{moment_pct:+.2f} %",
    "1 m line in 10 s, 4 directions, `improved`: max / final error (bars 2 mm / 1 mm)": (
        "≤ {line_max_mm:.2f} / {line_final_mm:.3f} mm"
    ),
    "same, `report` tuning, +y": "{report_max_mm:.2f} / {report_final_mm:.2f} mm",
    "energy of the 1 m line (`improved`, +y): positive work / copper loss / electrical": (
        "{work_positive:.2f} / {joule_loss:.1f} / {energy:.1f} J"
    ),
    "`evaluate_policy`, random lines, {episodes} episodes: success, mean / max error": (
        "{success_pct:.0f} %, {error_mean_mm:.2f} / {error_max_mm:.2f} mm"
    ),
    "electrical energy per metre, same episodes": "{energy_per_m:.1f} J/m",
}


def readme_table(summaries: dict[str, Summary], episodes: int = EPISODES) -> str:
    """The Markdown table of :data:`README_ROWS`, one column per robot of ``summaries``."""
    headers = ["manoeuvre", *(README_HEADERS[robot] for robot in summaries)]
    rows = [
        [label.format(episodes=episodes), *(template.format(**summary) for summary in summaries.values())]
        for label, template in README_ROWS.items()
    ]
    return markdown_table(headers, rows) + "\n"


# -- what the command prints ----------------------------------------------------------------------------------
def moment_text(moments: list[MomentRun]) -> str:
    """The constant-moment runs' table, with its title."""
    lines = [
        f"Constant moment: masses' centre {MOMENT_OFFSET * 1e3:.0f} mm along world +x for "
        f"{MOMENT_DURATION:.0f} s (acceleration fitted from t = {MOMENT_FIT_FROM} s; bar {MOMENT_TOLERANCE:.0%})",
        f"{'robot':8s} {'tuning':9s} {'measured':>10s} {'predicted':>10s} {'rel. err':>9s}  bar",
    ]
    for run in moments:
        lines.append(
            f"{run.robot:8s} {run.tuning:9s} {run.measured:10.5f} {run.predicted:10.5f} "
            f"{run.measured / run.predicted - 1:+9.2%}  {'ok' if run.ok else 'MISSED'}"
        )
    return "\n".join(lines)


def line_text(lines: dict[str, dict[tuple[str, str], Record]]) -> str:
    """The line runs' table (errors and energies), with its title."""
    out = [
        f"Straight line: {LINE_LENGTH:.0f} m in {LINE_DURATION:.0f} s + 3 s settling (bars: max error <= "
        f"{LINE_MAX_ERROR * 1e3:.0f} mm, final <= {LINE_FINAL_ERROR * 1e3:.0f} mm); energies in J",
        f"{'robot':8s} {'tuning':9s} {'dir':7s} {'max mm':>7s} {'final mm':>8s} {'work+':>7s} {'joule':>7s} "
        f"{'electr.':>7s} {'net':>7s}  bar",
    ]
    for robot, records in lines.items():
        for (tuning, direction), record in records.items():
            errors = np.asarray(record.tracking_error)
            e = record.totals()
            out.append(
                f"{robot:8s} {tuning:9s} {direction:7s} {errors.max() * 1e3:7.3f} {errors[-1] * 1e3:8.3f} "
                f"{e['work_positive']:7.3f} {e['joule_loss']:7.3f} {e['energy']:7.3f} {e['work_net']:7.3f}  "
                f"{'ok' if line_ok(record) else 'MISSED'}"
            )
    return "\n".join(out)


def evaluation_text(results: dict[tuple[str, str], dict[str, float]], episodes: int, seed: int) -> str:
    """:func:`evaluation`'s table, with its title."""
    lines = [
        f"evaluate_policy: default task (line, random goal and duration), {episodes} episodes, seed {seed}; "
        "energies per metre of the centre's path (J/m)",
        f"{'robot':8s} {'tuning':9s} {'return':>8s} {'err mean':>9s} {'err max':>8s} {'success':>8s} "
        f"{'path m':>7s} {'work+/m':>8s} {'joule/m':>8s} {'electr/m':>8s} {'net/m':>8s} {'diverged':>8s}",
    ]
    for (robot, tuning), r in results.items():
        lines.append(
            f"{robot:8s} {tuning:9s} {r['return']:8.2f} {r['error_mean'] * 1e3:7.3f}mm "
            f"{r['error_max'] * 1e3:6.3f}mm {r['success']:8.0%} {r['distance']:7.2f} "
            f"{r['work_positive_per_m']:8.4f} {r['joule_loss_per_m']:8.3f} {r['energy_per_m']:8.3f} "
            f"{r['work_net_per_m']:8.4f} {r['physics_errors']:8d}"
        )
    return "\n".join(lines)


# -- figures --------------------------------------------------------------------------------------------------
def _spoke_labels(n: int) -> list[str]:
    return [f"mass {i + 1}" for i in range(4)] + [f"spring base {i + 1}" for i in range(n - 4)]


def _common_panels(axes, data: dict[str, np.ndarray]) -> None:
    """Mass displacements, actuator forces and energies: panels (0, 0), (2, 0), (2, 1)."""
    t = data["time"]
    labels = _spoke_labels(data["spokes"].shape[1])
    for k, label in enumerate(labels):
        axes[0, 0].plot(t, data["spokes"][:, k] * 1e3, label=label, ls="-" if k < 4 else "--")
    axes[0, 0].set(title="displacement along the spokes", ylabel="q (mm)")
    axes[0, 0].legend(fontsize=7, ncol=2)
    for k, label in enumerate(labels):
        axes[2, 0].plot(t, data["force"][:, k], label=label, lw=0.8, ls="-" if k < 4 else "--")
    axes[2, 0].set(title="actuator forces", ylabel="F (N)", xlabel="t (s)")
    axes[2, 0].legend(fontsize=7, ncol=2)
    names = {
        "work_positive": "positive work",
        "joule_loss": "Joule loss",
        "energy": "electrical",
        "work_net": "net work",
    }
    for key, name in names.items():
        axes[2, 1].plot(t, data[f"energy_{key}"], label=name)
    axes[2, 1].set_yscale("symlog", linthresh=0.01)
    axes[2, 1].set(title="energy since the start (symlog)", ylabel="E (J)", xlabel="t (s)")
    axes[2, 1].legend(fontsize=7)


def plot_constant_moment(record: Record, predicted: float, title: str, path: Path) -> None:
    """Figs. 5.2-5.4 of one constant-moment run (the ``plots`` extra)."""
    plt = pyplot()
    data = record.arrays()
    t = data["time"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), constrained_layout=True)
    fig.suptitle(title)
    _common_panels(axes, data)
    axes[0, 1].plot(t, data["position"][:, 0], label="measured x")
    axes[0, 1].plot(t, 0.5 * predicted * t**2, "--", label="predicted a t²/2")
    axes[0, 1].plot(t, data["position"][:, 1], label="measured y")
    axes[0, 1].set(title="centre position", ylabel="m")
    axes[1, 0].plot(t, data["velocity"][:, 0], label="measured vx")
    axes[1, 0].plot(t, predicted * t, "--", label="predicted a t")
    axes[1, 0].plot(t, data["velocity"][:, 1], label="measured vy")
    axes[1, 0].set(title="centre velocity", ylabel="m/s")
    window = 10  # control steps: acceleration as the velocity change over 0.2 s
    acceleration = (data["velocity"][window:, 0] - data["velocity"][:-window, 0]) / (t[window:] - t[:-window])
    axes[1, 1].plot(0.5 * (t[window:] + t[:-window]), acceleration, label="measured (over 0.2 s)")
    axes[1, 1].axhline(predicted, color="k", ls="--", label="predicted 4 m g d R / I_c")
    axes[1, 1].set(title="centre acceleration along x", ylabel="m/s²", ylim=(0.0, 1.5 * predicted))
    for ax in (axes[0, 1], axes[1, 0], axes[1, 1]):
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_line(record: Record, heading_deg: float, title: str, path: Path) -> None:
    """Figs. 5.6-5.7 of one line run (the ``plots`` extra)."""
    plt = pyplot()
    data = record.arrays()
    t = data["time"]
    along = np.array([np.cos(np.radians(heading_deg)), np.sin(np.radians(heading_deg))])
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), constrained_layout=True)
    fig.suptitle(title)
    _common_panels(axes, data)
    axes[0, 1].plot(t, data["reference_position"] @ along, "--", label="reference")
    axes[0, 1].plot(t, data["position"] @ along, label="actual", alpha=0.8)
    axes[0, 1].set(title="position along the line", ylabel="m")
    axes[1, 0].plot(t, data["reference_velocity"] @ along, "--", label="reference")
    axes[1, 0].plot(t, data["velocity"] @ along, label="actual", alpha=0.8)
    axes[1, 0].set(title="velocity along the line", ylabel="m/s")
    axes[1, 1].plot(t, data["tracking_error"] * 1e3, label="|p_ref - p|")
    axes[1, 1].axhline(LINE_MAX_ERROR * 1e3, color="r", ls=":", label="bar (2 mm)")
    axes[1, 1].set(title="tracking error", ylabel="mm", xlabel="t (s)")
    for ax in (axes[0, 1], axes[1, 0], axes[1, 1]):
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def moment_figures(moments: list[MomentRun], out: Path) -> list[Path]:
    """``constant_moment_<robot>.png`` of each ``improved`` run in ``out``; their paths."""
    paths = []
    for run in moments:
        if run.tuning == "improved":
            paths.append(out / f"constant_moment_{run.robot}.png")
            plot_constant_moment(
                run.record, run.predicted, f"Constant moment, {run.robot} robot ({run.tuning} tuning)", paths[-1]
            )
    return paths


def line_figures(lines: dict[str, dict[tuple[str, str], Record]], out: Path) -> list[Path]:
    """``line_<robot>_<tuning>.png`` of each +y run in ``out``; their paths."""
    paths = []
    for robot, records in lines.items():
        for (tuning, direction), record in records.items():
            if direction == "+y":
                paths.append(out / f"line_{robot}_{tuning}.png")
                plot_line(
                    record, LINE_DIRECTIONS[direction], f"Straight line +y, {robot} robot ({tuning} tuning)", paths[-1]
                )
    return paths
