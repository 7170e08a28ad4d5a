"""Figures of one validation run: the analytic model of ch. 3 against MuJoCo, after Figs 4.3-4.7.

:func:`save_figures` writes five PNGs for a :class:`~rollbot_gym.studies.validation.Series`:

- ``<robot>_<experiment>_position.png``: world position of mass 2, both models, and their difference;
- ``..._kinematics.png``: velocity and acceleration of mass 2, both models, and their differences;
- ``..._forces.png``: the four actuator forces (and the spring-base forces on the VSS robot);
- ``..._trajectory.png``: the shell centre's path in MuJoCo and in the two forward models, with
  the shell's Euler angles and angular velocity;
- ``..._energy.png``: cumulative actuator and contact work against the change of energy.

The figures are built on :class:`matplotlib.figure.Figure` without pyplot, so any backend works.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rollbot_gym.studies.validation import Series

MASS = 1  # 0-based index of mass 2, the one every experiment moves
AXES = ("x", "y", "z")
ANALYTIC = dict(color="tab:blue", lw=2.0, label="analytic")
SIMULATED = dict(color="tab:orange", lw=1.2, ls="--", label="MuJoCo")
ERROR = dict(color="tab:red", lw=1.0)


def _label(ax: Axes, ylabel: str, xlabel: str | None = "time (s)") -> None:
    ax.set_ylabel(ylabel)
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.grid(True, alpha=0.3)


def _compare_rows(
    axes: np.ndarray,
    time: np.ndarray,
    analytic: np.ndarray,
    simulated: np.ndarray,
    names: list[str],
    unit: str,
) -> None:
    """Fill a value row and an error row (analytic - MuJoCo) of axes, one column per component."""
    for col, name in enumerate(names):
        top, bottom = axes[0, col], axes[1, col]
        top.plot(time, analytic[:, col], **ANALYTIC)
        top.plot(time, simulated[:, col], **SIMULATED)
        top.set_title(name)
        _label(top, f"{name} ({unit})", xlabel=None)
        bottom.plot(time, analytic[:, col] - simulated[:, col], **ERROR)
        _label(bottom, f"error ({unit})")
    axes[0, 0].legend(loc="best", fontsize="small")


def _figure(rows: int, cols: int, title: str) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(max(4.2 * cols, 9.0), 2.6 * rows), layout="constrained")
    fig.suptitle(title)
    return fig, fig.subplots(rows, cols, sharex=True, squeeze=False)


def position_figure(s: Series, title: str) -> Figure:
    """Position of mass 2 in world axes, analytic (eqs. 3.4-3.5) against MuJoCo (cf. Fig 4.3)."""
    fig, axes = _figure(2, 3, f"{title}: position of mass 2 (world frame)")
    names = [f"p2,{a}" for a in AXES]
    _compare_rows(axes, s.time, s.position[:, MASS], s.position_sim[:, MASS], names, "m")
    return fig


def kinematics_figure(s: Series, title: str) -> Figure:
    """Velocity (eq. 3.7) and acceleration (eq. 3.9) of mass 2 against MuJoCo (cf. Fig 4.4)."""
    fig, axes = _figure(4, 3, f"{title}: velocity and acceleration of mass 2 (world frame)")
    _compare_rows(axes[0:2], s.time, s.velocity[:, MASS], s.velocity_sim[:, MASS], [f"v2,{a}" for a in AXES], "m/s")
    _compare_rows(
        axes[2:4],
        s.time,
        s.acceleration[:, MASS],
        s.acceleration_sim[:, MASS],
        [f"a2,{a}" for a in AXES],
        "m/s²",
    )
    return fig


def forces_figure(s: Series, title: str) -> Figure:
    """Actuator forces of the four masses, and of the spring bases where they move (cf. Figs 4.5-4.7)."""
    moving = s.base_force.size > 0
    fig, axes = _figure(4 if moving else 2, 4, f"{title}: actuator forces along the spokes")
    _compare_rows(axes[0:2], s.time, s.force, s.force_sim, [f"F{i}" for i in range(1, 5)], "N")
    if moving:
        _compare_rows(
            axes[2:4],
            s.time,
            s.base_force,
            s.base_force_sim,
            [f"Fs{i} (spring base)" for i in range(1, 5)],
            "N",
        )
    return fig


def trajectory_figure(s: Series, title: str) -> Figure:
    """Centre path of MuJoCo and the two forward models; Euler angles and angular velocity of the shell."""
    fig = Figure(figsize=(13, 6), layout="constrained")
    fig.suptitle(f"{title}: shell motion")
    grid = fig.add_gridspec(2, 2, width_ratios=(1, 1.3))
    path = fig.add_subplot(grid[:, 0])
    path.plot(s.centre[:, 0], s.centre[:, 1], color="tab:orange", lw=3.0, alpha=0.6, label="MuJoCo")
    exact, simplified = s.forward_exact.centre[:, :2].T, s.forward_simplified.centre[:, :2].T
    path.plot(*exact, color="tab:blue", lw=1.2, ls="--", label="exact forward model")
    path.plot(*simplified, color="tab:green", lw=1.2, label="simplified model (3.18)")
    path.plot(*s.centre[0, :2], "ko", label="start")
    path.set_aspect("equal", adjustable="datalim")
    path.set_title("centre of the shell, top view")
    _label(path, "y (m)", xlabel="x (m)")
    path.legend(loc="best", fontsize="small")

    angles, rates = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    euler = np.degrees(np.unwrap(s.euler, axis=0))
    for col, name in enumerate(("α (about z)", "β (about y)", "γ (about x)")):
        angles.plot(s.time, euler[:, col], label=name)
        rates.plot(s.time, s.omega[:, col], label=f"ω{AXES[col]}")
    angles.set_title("Z-Y-X Euler angles of the shell (MuJoCo, unwrapped)")
    _label(angles, "angle (deg)", xlabel=None)
    rates.set_title("angular velocity of the shell, world axes (MuJoCo)")
    _label(rates, "ω (rad/s)")
    angles.legend(loc="best", fontsize="small")
    rates.legend(loc="best", fontsize="small")
    return fig


def energy_figure(s: Series, title: str) -> Figure:
    """Work of the actuators and of the contact against the change of the robot's energy."""
    fig, axes = _figure(2, 1, f"{title}: work and energy balance")
    top, bottom = axes[:, 0]
    work = np.concatenate([[0.0], np.cumsum(s.work)])
    contact = np.concatenate([[0.0], np.cumsum(s.work_contact)])
    change = s.energy_sim - s.energy_sim[0]
    top.plot(s.time, work, lw=2.0, label="actuator work")
    top.plot(s.time, change, lw=1.2, ls="--", label="energy change (MuJoCo)")
    analytic = s.energy_analytic - s.energy_analytic[0]
    top.plot(s.time, analytic, lw=1.0, ls=":", label="energy change (analytic)")
    top.plot(s.time, contact, lw=1.2, label="contact work")
    _label(top, "energy (J)", xlabel=None)
    top.legend(loc="best", fontsize="small")
    bottom.plot(s.time, work - change, label="actuator work - energy change")
    bottom.plot(s.time, work + contact - change, label="actuator work + contact work - energy change")
    _label(bottom, "residual (J)")
    bottom.legend(loc="best", fontsize="small")
    return fig


FIGURES = {
    "position": position_figure,
    "kinematics": kinematics_figure,
    "forces": forces_figure,
    "trajectory": trajectory_figure,
    "energy": energy_figure,
}


def save_figures(s: Series, robot: str, experiment: str, out: Path) -> list[Path]:
    """Write the run's figures as ``out/<robot>_<experiment>_<figure>.png``; return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    title = f"{robot} robot, {experiment}"
    paths = []
    for name, make in FIGURES.items():
        path = out / f"{robot}_{experiment}_{name}.png"
        make(s, title).savefig(path, dpi=110)
        paths.append(path)
    return paths
