"""The report's validation experiments (sec. 4.3), with MuJoCo in the role ADAMS plays there.

:func:`run_experiment` imposes the experiment's mass (and spring-base) accelerations on a robot in
MuJoCo and records every physics step; :func:`compare` evaluates the analytic model of
:mod:`rollbot_gym.model.analytic` on the recorded state and measures how far it is from the simulator.

Imposing the trajectories: each actuator is MuJoCo's position servo (``kp``, ``kv`` in the MJCF)
whose setpoint is shifted so that its force is the report's computed-torque inner loop (eq. 5.1
with feed-forward): ``F = F_model(qddot_ref) + kp (q_ref - q) + kv (qdot_ref - qdot)``, where
``F_model`` is eq. 3.12/3.19/3.21/3.22 evaluated on the current state with the shell's
accelerations of the previous physics step.

The experiments are :data:`~rollbot_gym.studies.validation_experiments.EXPERIMENTS`. The study:
:func:`runs` lists the (robot, experiment) pairs, :func:`run_one` runs and compares one (and writes
its figures, :mod:`rollbot_gym.studies.validation_plots`), :func:`failures` names the
:data:`TOLERANCES` it misses; the comparisons' tables and files are
:mod:`rollbot_gym.studies.validation_pages`. ``rollbot-gym validate`` (:mod:`rollbot_gym.cli.validate`)
runs it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from rollbot_gym.model import analytic
from rollbot_gym.model.params import RobotParams
from rollbot_gym.model.robots import ROBOTS, RobotLayout, build_model, robot_params
from rollbot_gym.sim.energy import step_power
from rollbot_gym.studies.validation_experiments import EXPERIMENTS, Experiment, reference


@dataclass
class Record:
    """Every physics step of a run, sampled after ``mj_forward`` (before the step integrates)."""

    robot: str
    experiment: str
    params: RobotParams
    timestep: float
    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    actuator_force: np.ndarray
    body_pos: np.ndarray  # (T, n, 3) mass bodies then spring-base bodies
    body_vel: np.ndarray  # linear velocity, world, from mj_objectVelocity
    body_acc: np.ndarray  # linear acceleration, world, from mj_objectAcceleration (g removed)
    energy: np.ndarray  # (T, 2) MuJoCo's potential (gravity + springs) and kinetic energy
    constraint_power_terms: np.ndarray  # qfrc_constraint, for the contact's work
    layout: RobotLayout


def _shell_state(qpos, qvel, qacc, layout: RobotLayout):
    """Centre, rotation, and world-frame velocities/accelerations of the shell from the free joint."""
    rotation = analytic.quat_to_rotation(qpos[..., layout.shell_qpos][..., 3:7])
    v = qvel[..., layout.shell_qvel]
    a = qacc[..., layout.shell_qvel]

    def to_world(local):
        return np.einsum("...ij,...j->...i", rotation, local)

    return (
        qpos[..., layout.shell_qpos][..., 0:3],
        rotation,
        v[..., 0:3],
        to_world(v[..., 3:6]),
        a[..., 0:3],
        to_world(a[..., 3:6]),
    )


def run_experiment(
    robot: str,
    experiment: str,
    duration: float = 10.0,
    settle: float = 1.0,
    model: mujoco.MjModel | None = None,
) -> Record:
    """Run one experiment on one robot and record every physics step (see module docstring)."""
    exp = EXPERIMENTS[experiment]
    model = model if model is not None else build_model(robot)
    params = robot_params(model, robot)
    layout = RobotLayout.from_model(model)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    dt = model.opt.timestep
    moving_bases = layout.base_qpos.size > 0
    if exp.bases and not moving_bases:
        raise ValueError(f"experiment {experiment!r} moves spring bases; robot {robot!r} has none")

    kp_mass, kv_mass = (
        model.actuator_gainprm[layout.mass_actuators, 0],
        -model.actuator_biasprm[layout.mass_actuators, 2],
    )
    kp_base, kv_base = (
        model.actuator_gainprm[layout.base_actuators, 0],
        -model.actuator_biasprm[layout.base_actuators, 2],
    )
    base_q = np.full(4, params.spring_base_home)
    shell_acc = np.zeros(3), np.zeros(3)

    def command(t_ref: float, profiles: Experiment = exp) -> None:
        """Set ctrl so each servo applies the computed-torque force for the references at t_ref."""
        q_ref, qd_ref, qdd_ref = reference(profiles.masses, params.mass_home, t_ref)
        centre, rotation, v_c, omega, _, _ = _shell_state(data.qpos, data.qvel, data.qacc, layout)
        a_c, omega_dot = shell_acc
        q, qd = data.qpos[layout.mass_qpos], data.qvel[layout.mass_qvel]
        spring_base = data.qpos[layout.base_qpos] if moving_bases else base_q
        acc = analytic.point_accelerations(a_c, omega, omega_dot, rotation, q, qd, qdd_ref)
        force = analytic.actuator_forces(
            params.mass,
            acc,
            rotation,
            params.gravity,
            q,
            spring_base,
            params.spring_stiffness,
            params.spring_free_length,
        )
        data.ctrl[layout.mass_actuators] = q_ref + (force + kv_mass * qd_ref) / kp_mass
        if moving_bases:
            b_ref, bd_ref, bdd_ref = reference(profiles.bases, params.spring_base_home, t_ref)
            bd = data.qvel[layout.base_qvel]
            b_acc = analytic.point_accelerations(a_c, omega, omega_dot, rotation, spring_base, bd, bdd_ref)
            b_force = analytic.spring_base_forces(
                params.spring_base_mass,
                b_acc,
                rotation,
                params.gravity,
                q,
                spring_base,
                params.spring_stiffness,
                params.spring_free_length,
            )
            data.ctrl[layout.base_actuators] = b_ref + (b_force + kv_base * bd_ref) / kp_base

    def advance() -> None:
        nonlocal shell_acc
        mujoco.mj_forward(model, data)
        *_, a_c, omega_dot = _shell_state(data.qpos, data.qvel, data.qacc, layout)
        shell_acc = a_c, omega_dot

    # Let the shell settle on the floor, masses held still at home.
    hold = Experiment("hold", exp.robots, {})
    for _ in range(int(round(settle / dt))):
        command(0.0, hold)
        advance()
        mujoco.mj_step(model, data)

    bodies = np.concatenate([layout.mass_bodies, layout.base_bodies])
    n = int(round(duration / dt)) + 1
    rec: dict[str, list[Any]] = {
        k: [] for k in ("qpos", "qvel", "qacc", "force", "pos", "vel", "acc", "energy", "qfrc")
    }
    vel6, acc6 = np.zeros(6), np.zeros(6)
    for k in range(n):
        command(k * dt)
        advance()
        mujoco.mj_rnePostConstraint(model, data)
        vel, acc = [], []
        for b in bodies:
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel6, 0)
            mujoco.mj_objectAcceleration(model, data, mujoco.mjtObj.mjOBJ_BODY, b, acc6, 0)
            vel.append(vel6[3:].copy())
            acc.append(acc6[3:] + model.opt.gravity)  # MuJoCo reports a - g (what an accelerometer reads)
        rec["qpos"].append(data.qpos.copy())
        rec["qvel"].append(data.qvel.copy())
        rec["qacc"].append(data.qacc.copy())
        rec["force"].append(data.actuator_force.copy())
        rec["pos"].append(data.xpos[bodies].copy())
        rec["vel"].append(vel)
        rec["acc"].append(acc)
        rec["energy"].append(data.energy.copy())
        rec["qfrc"].append(data.qfrc_constraint.copy())
        mujoco.mj_step(model, data)
    arr = {k: np.asarray(v) for k, v in rec.items()}
    return Record(
        robot,
        experiment,
        params,
        dt,
        np.arange(n) * dt,
        arr["qpos"],
        arr["qvel"],
        arr["qacc"],
        arr["force"],
        arr["pos"],
        arr["vel"],
        arr["acc"],
        arr["energy"],
        arr["qfrc"],
        layout,
    )


def trapezoid_work(force: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
    """Work of each physics step summed over the last axis, ``(T-1,)`` (see :func:`energy.step_power`)."""
    return np.sum(step_power(force[:-1], velocity), axis=-1) * dt


@dataclass(frozen=True)
class Comparison:
    """Errors of the analytic model against one MuJoCo run (all maxima over the run, SI units)."""

    robot: str
    experiment: str
    tracking: float  # max |q - q_ref| over masses and bases, m
    position: float  # kinematics, eq. 3.5, m
    velocity: float  # eq. 3.7, m/s
    acceleration: float  # eq. 3.9, m/s^2
    force: float  # actuator forces, max error / max |F|
    base_force: float  # spring-base forces, same measure (nan without moving bases)
    forward_exact: float  # max centre error / path length, exact forward model
    forward_simplified: float  # same, eq. 3.18
    path_length: float  # of the simulated centre, m
    work_actuators: float  # J
    energy_change: float  # J, MuJoCo's kinetic + gravitational + spring energy
    work_contact: float  # J, work of the contact (and any other constraint) forces
    work_gross: float  # J, sum over actuators of the integral of |F_i qdot_i|
    work_energy_max: float  # max over the run of |work so far - energy change so far| / work_gross
    energy_change_analytic: float  # J, same change from analytic.mechanical_energy + spring_energy
    slip_speed: float  # m/s, max |v_c - omega x (R e_z)| in the plane: how far from rolling without slip
    sinking: float  # m, max depth of the centre below R (the soft contact's penetration)

    @property
    def work_energy(self) -> float:
        """``|actuator work - energy change|`` / gross actuator work at the end of the run."""
        return abs(self.work_actuators - self.energy_change) / self.work_gross

    @property
    def work_energy_with_contact(self) -> float:
        """Same, after adding the contact's work: what remains is integration error."""
        return abs(self.work_actuators + self.work_contact - self.energy_change) / self.work_gross


@dataclass(frozen=True)
class Series:
    """Analytic and simulated time series of one run, side by side (arrays over the time axis)."""

    time: np.ndarray
    q: np.ndarray  # (T, 4) simulated mass displacements
    q_ref: np.ndarray  # (T, 4) reference of the experiment
    base: np.ndarray  # (T, 4) spring-base positions (constant unless they move)
    base_ref: np.ndarray
    euler: np.ndarray  # (T, 3) Z-Y-X Euler angles (alpha, beta, gamma) of the shell, rad
    omega: np.ndarray  # (T, 3) shell angular velocity, world
    omega_dot: np.ndarray  # (T, 3)
    centre: np.ndarray  # (T, 3) simulated shell centre
    centre_velocity: np.ndarray  # (T, 3)
    position: np.ndarray  # (T, n, 3) analytic point positions (masses, then moving bases)
    velocity: np.ndarray
    acceleration: np.ndarray
    position_sim: np.ndarray  # the same from MuJoCo's body kinematics
    velocity_sim: np.ndarray
    acceleration_sim: np.ndarray
    force: np.ndarray  # (T, 4) analytic actuator forces (eqs. 3.12/3.19/3.21)
    force_sim: np.ndarray  # (T, 4) MuJoCo's actuator forces
    base_force: np.ndarray  # (T, 4) analytic spring-base forces (eq. 3.22), empty without moving bases
    base_force_sim: np.ndarray
    forward_exact: analytic.RollingTrajectory
    forward_simplified: analytic.RollingTrajectory
    work: np.ndarray  # (T-1,) actuator work per physics step, J
    work_contact: np.ndarray  # (T-1,) constraint-force work per physics step, J
    work_abs: np.ndarray  # (T-1,) sum over actuators of |work| per physics step, J
    energy_sim: np.ndarray  # (T,) MuJoCo kinetic + gravitational + spring energy, J
    energy_analytic: np.ndarray  # (T,) the same from the analytic model


def series(record: Record) -> Series:
    """Evaluate the analytic model on a MuJoCo record, beside the simulator's own quantities."""
    p, lay = record.params, record.layout
    exp = EXPERIMENTS[record.experiment]
    centre, rotation, v_c, omega, a_c, omega_dot = _shell_state(record.qpos, record.qvel, record.qacc, lay)
    q, qd, qdd = (record.qpos[:, lay.mass_qpos], record.qvel[:, lay.mass_qvel], record.qacc[:, lay.mass_qvel])
    moving = lay.base_qpos.size > 0
    if moving:
        s, sd, sdd = record.qpos[:, lay.base_qpos], record.qvel[:, lay.base_qvel], record.qacc[:, lay.base_qvel]
        coords = [(q, qd, qdd), (s, sd, sdd)]
    else:
        s = np.full_like(q, p.spring_base_home)
        coords = [(q, qd, qdd)]

    pos = np.concatenate([analytic.point_positions(centre, rotation, c[0]) for c in coords], axis=1)
    vel = np.concatenate([analytic.point_velocities(v_c, omega, rotation, c[0], c[1]) for c in coords], axis=1)
    acc = np.concatenate([analytic.point_accelerations(a_c, omega, omega_dot, rotation, *c) for c in coords], axis=1)
    force = analytic.actuator_forces(
        p.mass, acc[:, :4], rotation, p.gravity, q, s, p.spring_stiffness, p.spring_free_length
    )
    base_force = np.zeros((len(q), 0))
    if moving:
        base_force = analytic.spring_base_forces(
            p.spring_base_mass, acc[:, 4:], rotation, p.gravity, q, s, p.spring_stiffness, p.spring_free_length
        )

    # Forward models, driven by the reference motion of the spokes, from MuJoCo's initial state.
    motion_at = spoke_motion(exp, p)
    forward = {
        fn: analytic.integrate_rolling(
            p, fn, motion_at, record.time, centre[0], record.qpos[0, lay.shell_qpos][3:7], omega[0]
        )
        for fn in (analytic.shell_angular_acceleration_exact, analytic.shell_angular_acceleration_simplified)
    }

    actuated = lay.spoke_qvel
    f_all = record.actuator_force[:, lay.actuators]
    v_all = record.qvel[:, actuated]
    point_masses = np.concatenate([np.full(4, p.mass), np.full(4 if moving else 0, p.spring_base_mass)])
    kinetic, gravitational = analytic.mechanical_energy(p, centre, v_c, omega, point_masses, pos, vel)
    springs = analytic.spring_energy(q, s, p.spring_stiffness, p.spring_free_length).sum(axis=-1)
    return Series(
        time=record.time,
        q=q,
        q_ref=reference(exp.masses, p.mass_home, record.time)[0],
        base=s,
        base_ref=reference(exp.bases, p.spring_base_home, record.time)[0],
        euler=analytic.euler_zyx(rotation),
        omega=omega,
        omega_dot=omega_dot,
        centre=centre,
        centre_velocity=v_c,
        position=pos,
        velocity=vel,
        acceleration=acc,
        position_sim=record.body_pos,
        velocity_sim=record.body_vel,
        acceleration_sim=record.body_acc,
        force=force,
        force_sim=record.actuator_force[:, lay.mass_actuators],
        base_force=base_force,
        base_force_sim=record.actuator_force[:, lay.base_actuators],
        forward_exact=forward[analytic.shell_angular_acceleration_exact],
        forward_simplified=forward[analytic.shell_angular_acceleration_simplified],
        work=trapezoid_work(f_all, v_all, record.timestep),
        work_contact=trapezoid_work(record.constraint_power_terms, record.qvel, record.timestep),
        work_abs=np.sum(np.abs(step_power(f_all[:-1], v_all)), axis=-1) * record.timestep,
        energy_sim=record.energy.sum(axis=1),
        energy_analytic=kinetic + gravitational + springs,
    )


def compare(record: Record, s: Series | None = None) -> Comparison:
    """Measure the analytic model's errors against one MuJoCo run (see :class:`Comparison`)."""
    s = s if s is not None else series(record)

    def norm(x):
        return float(np.max(np.linalg.norm(x, axis=-1)))

    # Relative error of each actuator against its own largest force, worst actuator.
    def relative(a, b):
        return float(np.max(np.max(np.abs(a - b), axis=0) / np.max(np.abs(b), axis=0)))

    gross = float(s.work_abs.sum())
    tracking = np.max(np.abs(s.q - s.q_ref))
    base_err = float("nan")
    if s.base_force.size:
        tracking = max(tracking, np.max(np.abs(s.base - s.base_ref)))
        base_err = relative(s.base_force, s.base_force_sim)
    path = float(np.sum(np.linalg.norm(np.diff(s.centre[:, :2], axis=0), axis=1)))

    def centre_err(traj):
        return norm(traj.centre[:, :2] - s.centre[:, :2]) / path

    return Comparison(
        record.robot,
        record.experiment,
        tracking=float(tracking),
        position=norm(s.position - s.position_sim),
        velocity=norm(s.velocity - s.velocity_sim),
        acceleration=norm(s.acceleration - s.acceleration_sim),
        force=relative(s.force, s.force_sim),
        base_force=base_err,
        forward_exact=centre_err(s.forward_exact),
        forward_simplified=centre_err(s.forward_simplified),
        path_length=path,
        work_actuators=float(s.work.sum()),
        energy_change=float(s.energy_sim[-1] - s.energy_sim[0]),
        work_contact=float(s.work_contact.sum()),
        work_gross=gross,
        work_energy_max=float(np.max(np.abs(np.cumsum(s.work) - (s.energy_sim[1:] - s.energy_sim[0]))) / gross),
        energy_change_analytic=float(s.energy_analytic[-1] - s.energy_analytic[0]),
        slip_speed=norm((s.centre_velocity - np.cross(s.omega, [0.0, 0.0, record.params.shell_radius]))[:, :2]),
        sinking=float(np.max(record.params.shell_radius - s.centre[:, 2])),
    )


def spoke_motion(exp: Experiment, params: RobotParams):
    """``t -> SpokeMotion`` of the experiment's reference (masses, plus moving spring bases)."""
    moving = params.moving_spring_bases
    masses = np.concatenate([np.full(4, params.mass), np.full(4 if moving else 0, params.spring_base_mass)])
    spoke = np.concatenate([np.arange(4), np.arange(4 if moving else 0)])

    def motion_at(t: float) -> analytic.SpokeMotion:
        series = reference(exp.masses, params.mass_home, t)
        if moving:
            bases = reference(exp.bases, params.spring_base_home, t)
            series = [np.concatenate([a, b]) for a, b in zip(series, bases, strict=True)]
        return analytic.SpokeMotion(masses, spoke, *series)

    return motion_at


# Tolerances of the foundation issue; each is asserted by rollbot-gym validate and the tests.
TOLERANCES = {
    "tracking": 0.5e-3,
    "position": 1e-9,
    "velocity": 1e-9,
    "acceleration": 1e-9,
    "force": 1e-6,
    "base_force": 1e-6,
    "forward_exact": 0.01,
    "work_energy": 0.01,
    "work_energy_max": 0.01,
}


def failures(c: Comparison) -> list[str]:
    """Names of the tolerances a comparison misses (``base_force`` only where bases move)."""
    out = []
    for name, limit in TOLERANCES.items():
        value = getattr(c, name)
        if name == "base_force" and np.isnan(value):
            continue
        if not value <= limit:
            out.append(f"{name}={value:.3g} > {limit:g}")
    return out


# -- the study: every run ------------------------------------------------------------------------------------
def runs(robots: list[str] | None = None, experiments: list[str] | None = None) -> list[tuple[str, str]]:
    """The (robot, experiment) pairs to run, in table order: robots first, then experiments (each
    experiment on the robots it applies to; every robot or experiment where ``None``).

    >>> runs(["vss"])
    [('vss', 'vss1'), ('vss', 'vss2')]
    """
    return [
        (r, e)
        for r in ROBOTS
        if robots is None or r in robots
        for e in EXPERIMENTS
        if (experiments is None or e in experiments) and r in EXPERIMENTS[e].robots
    ]


def run_one(
    robot: str, experiment: str, duration: float = 10.0, timestep: float | None = None, figures: Path | None = None
) -> Comparison:
    """Run, compare and (where ``figures`` names a folder) plot one pair: :func:`run_experiment` on
    the robot's model at ``timestep`` (the MJCF's where ``None``), then :func:`compare`; the figures
    are :func:`rollbot_gym.studies.validation_plots.save_figures` (the ``plots`` extra).

    >>> failures(run_one("nominal", "exp1", duration=1.0))
    []
    """
    record = run_experiment(robot, experiment, duration=duration, model=build_model(robot, timestep))
    s = series(record)
    if figures is not None:
        from rollbot_gym.studies.validation_plots import save_figures

        save_figures(s, robot, experiment, figures)
    return compare(record, s)
