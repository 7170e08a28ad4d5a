"""The report's analytic model of the rolling robot (ch. 3), as pure numpy functions.

Every function works on arrays with any number of leading (time-sample) dimensions, so a whole
trajectory is evaluated in one call. Conventions, all SI:

- ``rotation``: shell orientation, the matrix ``R`` that maps shell-frame {C} vectors to world
  axes (the report's ``B R_C``), shape ``(..., 3, 3)``;
- ``q``, ``qdot``, ``qddot``: displacement of the four masses (or spring bases) along their
  spokes, measured from the shell centre, and its derivatives, shape ``(..., 4)``;
- vectors (``centre``, ``omega``, ...) are world-frame, shape ``(..., 3)``;
- per-spoke vectors have shape ``(..., 4, 3)``.

The report works in the frame {B} attached to the contact point with world axes and treats it as
inertial, so the shell centre is at rest in {B}. Here the same equations are written in the world
frame, which adds the centre's own velocity and acceleration to eqs. 3.7 and 3.9; with those
terms the kinematics and the actuator forces are exact for point masses on frictionless spokes.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numba
import numpy as np

from rollbot_gym.model.params import RobotParams

TETRAHEDRAL_ANGLE = float(np.arccos(-1.0 / 3.0))
"""Angle between two spokes of the tetrahedral frame, phi in eq. 3.3 (about 109.47 degrees)."""


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def spoke_axes(phi: float = TETRAHEDRAL_ANGLE) -> np.ndarray:
    """Unit vectors of the four spokes in the shell frame {C}, eq. 3.3, shape ``(4, 3)``.

    ``p1 = z``, ``p2 = Ry(phi) p1``, ``p3 = Rz(2 pi / 3) p2``, ``p4 = Rz(2 pi / 3) p3``.
    """
    p1 = np.array([0.0, 0.0, 1.0])
    p2 = _rot_y(phi) @ p1
    p3 = _rot_z(2.0 * np.pi / 3.0) @ p2
    p4 = _rot_z(2.0 * np.pi / 3.0) @ p3
    return np.stack([p1, p2, p3, p4])


SPOKE_AXES = spoke_axes()


def spoke_axes_world(rotation: np.ndarray) -> np.ndarray:
    """Spoke unit vectors in world axes, ``B p_i = B R_C C p_i`` (eq. 3.5), shape ``(..., 4, 3)``."""
    return np.einsum("...jk,ik->...ij", rotation, SPOKE_AXES)


def point_positions(centre: np.ndarray, rotation: np.ndarray, q: np.ndarray) -> np.ndarray:
    """World positions of points at distance ``q`` along each spoke, eqs. 3.4-3.5.

    ``p_i = centre + q_i B p_i``; used for the masses and for the spring bases.
    """
    return centre[..., None, :] + q[..., :, None] * spoke_axes_world(rotation)


def point_velocities(
    centre_velocity: np.ndarray,
    omega: np.ndarray,
    rotation: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
) -> np.ndarray:
    """World velocities of the points on the spokes, eq. 3.7 plus the centre's velocity.

    ``v_i = v_c + omega x (q_i p_i) + qdot_i p_i``.
    """
    axes = spoke_axes_world(rotation)
    offsets = q[..., :, None] * axes
    return centre_velocity[..., None, :] + np.cross(omega[..., None, :], offsets) + qdot[..., :, None] * axes


def point_accelerations(
    centre_acceleration: np.ndarray,
    omega: np.ndarray,
    omega_dot: np.ndarray,
    rotation: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qddot: np.ndarray,
) -> np.ndarray:
    """World (inertial) accelerations of the points on the spokes, eq. 3.9 plus the centre's.

    ``a_i = a_c + omega_dot x r_i + omega x (omega x r_i) + 2 omega x (qdot_i p_i) + qddot_i p_i``
    with ``r_i = q_i p_i`` measured from the shell centre.
    """
    axes = spoke_axes_world(rotation)
    offsets = q[..., :, None] * axes
    w = omega[..., None, :]
    return (
        centre_acceleration[..., None, :]
        + np.cross(omega_dot[..., None, :], offsets)
        + np.cross(w, np.cross(w, offsets))
        + 2.0 * np.cross(w, qdot[..., :, None] * axes)
        + qddot[..., :, None] * axes
    )


def spring_extension(q: np.ndarray, spring_base: np.ndarray | float, free_length: float) -> np.ndarray:
    """Elongation of each spring beyond its free length, ``q_i - q_s,i - l_s`` (eqs. 3.19, 3.21)."""
    return q - spring_base - free_length


def spring_energy(q: np.ndarray, spring_base: np.ndarray | float, stiffness: float, free_length: float) -> np.ndarray:
    """Potential energy stored in each spring, ``k (q_i - q_s,i - l_s)^2 / 2``, shape ``(..., 4)``."""
    return 0.5 * stiffness * spring_extension(q, spring_base, free_length) ** 2


def actuator_forces(
    mass: float,
    accelerations: np.ndarray,
    rotation: np.ndarray,
    gravity: np.ndarray | tuple,
    q: np.ndarray | None = None,
    spring_base: np.ndarray | float = 0.0,
    stiffness: float = 0.0,
    free_length: float = 0.0,
) -> np.ndarray:
    """Force each mass actuator applies along its spoke, eqs. 3.12 (nominal), 3.19, 3.21 (springs).

    ``F_i = m p_i . (a_i - g) + k (q_i - q_s,i - l_s)``: the actuator carries the mass's inertial
    and gravitational load along the spoke, less what the parallel spring supplies. With
    ``stiffness = 0`` (the default) this is eq. 3.12. ``accelerations`` are the masses' inertial
    accelerations (see :func:`point_accelerations`), shape ``(..., 4, 3)``.
    """
    axes = spoke_axes_world(rotation)
    forces = mass * np.sum(axes * (accelerations - gravity), axis=-1)
    if stiffness:
        assert q is not None, "a spring's force needs the positions q"
        forces = forces + stiffness * spring_extension(q, spring_base, free_length)
    return forces


def spring_base_forces(
    base_mass: float,
    base_accelerations: np.ndarray,
    rotation: np.ndarray,
    gravity: np.ndarray | tuple,
    q: np.ndarray,
    spring_base: np.ndarray,
    stiffness: float,
    free_length: float,
) -> np.ndarray:
    """Force each spring-base actuator applies along its spoke, eq. 3.22.

    ``F_s,i = m_s p_i . (a_s,i - g) + k (q_s,i + l_s - q_i)``. The report's bases are massless
    (``m_s = 0``: the actuator carries just the spring reaction); the simulated bases carry a small
    mass, whose inertial and gravitational load is the first term (eq. 3.22's ``m_s qddot`` written
    with the base's full inertial acceleration).
    """
    axes = spoke_axes_world(rotation)
    inertial = base_mass * np.sum(axes * (base_accelerations - gravity), axis=-1)
    return inertial - stiffness * spring_extension(q, spring_base, free_length)


@dataclass(frozen=True)
class SpokeMotion:
    """Prescribed motion of the points on the spokes: masses, and spring bases when they move.

    ``masses`` holds one point mass per row; ``q``, ``qdot``, ``qddot`` have shape ``(..., n)``
    with ``n = len(masses)``; ``spoke`` says which spoke (0-3) each point rides on.
    """

    masses: np.ndarray
    spoke: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray


def _spoke_terms(motion: SpokeMotion, rotation: np.ndarray, omega: np.ndarray):
    """Offsets from the centre and the acceleration terms that do not depend on omega_dot."""
    axes = spoke_axes_world(rotation)[..., motion.spoke, :]
    offsets = motion.q[..., :, None] * axes
    w = omega[..., None, :]
    rest = (
        np.cross(w, np.cross(w, offsets))
        + 2.0 * np.cross(w, motion.qdot[..., :, None] * axes)
        + motion.qddot[..., :, None] * axes
    )
    return axes, offsets, rest


def _moment_matrix(arm: np.ndarray) -> np.ndarray:
    """``|r|^2 I - r r^T``: the matrix of ``omega_dot -> r x (omega_dot x r)``."""
    eye = np.eye(3)
    return np.sum(arm * arm, axis=-1)[..., None, None] * eye - arm[..., :, None] * arm[..., None, :]


def shell_angular_acceleration_exact(
    params: RobotParams, rotation: np.ndarray, omega: np.ndarray, motion: SpokeMotion
) -> np.ndarray:
    """Shell angular acceleration from the moment balance about the contact point, exact form.

    Rolling without slip on a flat floor, the centre moves with ``v_c = omega x (R e_z)`` and
    ``a_c = omega_dot x (R e_z)``. Take moments about the fixed floor point ``P`` under the shell
    at this instant (eqs. 3.13-3.17, with the point accelerations of eq. 3.9 taken from the
    centre's acceleration rather than treating the moving contact point as fixed):

        I_c omega_dot + M e x a_c + sum_i m_i r_i x a_i = sum_i m_i r_i x g,

    ``e = R e_z`` (centre from ``P``), ``r_i = e + q_i p_i``. The shell's weight passes through
    ``P`` and the contact force acts at ``P``, so neither has a moment; ``omega x I_c omega = 0``
    for the spherically symmetric shell. All terms are linear in ``omega_dot``: one 3x3 solve.

    Note on signs: as printed, eq. 3.15 adds the shell's inertia moment while eq. 3.14 subtracts
    the masses'; this uses the consistent angular-momentum balance ``dH_P/dt = sum of moments``.
    """
    axes, offsets, rest = _spoke_terms(motion, rotation, omega)
    e = np.zeros(omega.shape[:-1] + (3,))
    e[..., 2] = params.shell_radius
    arms = e[..., None, :] + offsets
    m = motion.masses
    lhs = params.shell_inertia * np.eye(3) + params.shell_mass * _moment_matrix(e)
    lhs = lhs + np.sum(m[:, None, None] * _moment_matrix(arms), axis=-3)
    rhs = np.sum(m[:, None] * np.cross(arms, np.asarray(params.gravity) - rest), axis=-2)
    return np.linalg.solve(lhs, rhs[..., None])[..., 0]


def shell_angular_acceleration_simplified(
    params: RobotParams, rotation: np.ndarray, omega: np.ndarray, motion: SpokeMotion
) -> np.ndarray:
    """Shell angular acceleration of the report's simplified 'static case' balance, eq. 3.18.

    ``I_B omega_dot = sum_i m_i r_i x g - sum_i m_i r_i x (qddot_i p_i)`` with the shell's inertia
    about the contact point ``I_B = diag(5/3, 5/3, 2/3) M R^2`` (eq. 3.11), mass accelerations
    reduced to ``qddot_i p_i`` (eq. 3.10), and the gyroscopic and mass-inertia terms dropped, as in
    the report. Signs as in :func:`shell_angular_acceleration_exact`.
    """
    del omega  # the static case drops every velocity term
    axes = spoke_axes_world(rotation)[..., motion.spoke, :]
    arms = motion.q[..., :, None] * axes
    arms[..., 2] += params.shell_radius
    m = motion.masses[:, None]
    moment = np.sum(m * np.cross(arms, np.asarray(params.gravity)), axis=-2) - np.sum(
        m * np.cross(arms, motion.qddot[..., :, None] * axes), axis=-2
    )
    mr2 = params.shell_mass * params.shell_radius**2
    inertia = np.array([5.0 / 3.0, 5.0 / 3.0, 2.0 / 3.0]) * mr2
    return moment / inertia


def _rotation_quadratic_form() -> np.ndarray:
    """``C`` with ``R_ij = sum_ab C_ij,ab q_a q_b`` for a unit quaternion ``q = (w, x, y, z)``, as ``(9, 16)``.

    From ``R = (w^2 - v.v) I + 2 v v^T + 2 w [v]x``, ``v = (x, y, z)``: every entry of ``R`` is a
    quadratic form of ``q``.
    """
    form = np.zeros((3, 3, 4, 4))
    for i in range(3):
        form[i, i, 0, 0] = 1.0  # w^2
        for k in range(3):
            form[i, i, k + 1, k + 1] = 1.0 if k == i else -1.0  # -v.v, plus 2 v_i^2 on the diagonal
        for j in range(3):
            if j != i:
                form[i, j, i + 1, j + 1] = 2.0  # 2 v_i v_j
    for i, j, k, sign in ((0, 1, 2, -1), (1, 0, 2, 1), (0, 2, 1, 1), (2, 0, 1, -1), (1, 2, 0, -1), (2, 1, 0, 1)):
        form[i, j, 0, k + 1] = 2.0 * sign  # 2 w [v]x
    return form.reshape(9, 16)


_ROTATION_FORM_T = np.ascontiguousarray(_rotation_quadratic_form().T)


def quat_to_rotation(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions ``(w, x, y, z)``, shape ``(..., 4) -> (..., 3, 3)``.

    ``R = (w^2 - v.v) I + 2 v v^T + 2 w [v]x`` with ``v = (x, y, z)``, evaluated as one quadratic
    form of the quaternion (:func:`_rotation_quadratic_form`).
    """
    quat = np.asarray(quat, dtype=float)
    if quat.size == 4:  # one robot: MuJoCo's own routine is several times faster than numpy here
        out = np.empty(quat.shape[:-1] + (3, 3))
        mujoco.mju_quat2Mat(out.reshape(9), quat.reshape(4))
        return out
    lead = quat.shape[:-1]
    products = (quat[..., :, None] * quat[..., None, :]).reshape(lead + (16,))
    return (products @ _ROTATION_FORM_T).reshape(lead + (3, 3))


@numba.njit(cache=True)
def rotation_into(quat: np.ndarray, out: np.ndarray) -> None:
    """:func:`quat_to_rotation` of one quaternion ``(4,)`` into ``out`` ``(3, 3)``, for compiled code."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    diagonal = w * w - x * x - y * y - z * z
    out[0, 0] = diagonal + 2.0 * x * x
    out[1, 1] = diagonal + 2.0 * y * y
    out[2, 2] = diagonal + 2.0 * z * z
    out[0, 1], out[1, 0] = 2.0 * (x * y - w * z), 2.0 * (x * y + w * z)
    out[0, 2], out[2, 0] = 2.0 * (x * z + w * y), 2.0 * (x * z - w * y)
    out[1, 2], out[2, 1] = 2.0 * (y * z - w * x), 2.0 * (y * z + w * x)


def _quat_rate(quat: np.ndarray, omega_world: np.ndarray) -> np.ndarray:
    """Time derivative of a unit quaternion (w, x, y, z) under a world-frame angular velocity."""
    w, x, y, z = quat
    ox, oy, oz = omega_world
    return 0.5 * np.array(
        [
            -ox * x - oy * y - oz * z,
            ox * w + oy * z - oz * y,
            oy * w + oz * x - ox * z,
            oz * w + ox * y - oy * x,
        ]
    )


@dataclass(frozen=True)
class RollingTrajectory:
    """Output of :func:`integrate_rolling`: samples at ``time``."""

    time: np.ndarray  # (T,)
    centre: np.ndarray  # (T, 3)
    rotation: np.ndarray  # (T, 3, 3)
    omega: np.ndarray  # (T, 3)
    omega_dot: np.ndarray  # (T, 3)


def integrate_rolling(
    params: RobotParams,
    angular_acceleration,
    motion_at,
    time: np.ndarray,
    centre0: np.ndarray,
    quat0: np.ndarray,
    omega0: np.ndarray,
) -> RollingTrajectory:
    """Integrate a forward model of the rolling shell with classical RK4 on the grid ``time``.

    ``angular_acceleration(params, rotation, omega, motion)`` is one of the two moment balances
    above; ``motion_at(t)`` returns the prescribed :class:`SpokeMotion` at time ``t``. The state is
    the centre, the orientation (unit quaternion) and the angular velocity; the centre follows the
    rolling constraint ``v_c = omega x (R e_z)``.
    """
    radius_vec = np.array([0.0, 0.0, params.shell_radius])

    def derivative(t, state):
        quat, omega = state[3:7], state[7:10]
        rotation = quat_to_rotation(quat / np.linalg.norm(quat))
        omega_dot = angular_acceleration(params, rotation, omega, motion_at(t))
        return np.concatenate([np.cross(omega, radius_vec), _quat_rate(quat, omega), omega_dot])

    state = np.concatenate([centre0, quat0, omega0]).astype(float)
    out = np.empty((len(time), 10))
    out[0] = state
    for k in range(len(time) - 1):
        t, h = time[k], time[k + 1] - time[k]
        k1 = derivative(t, state)
        k2 = derivative(t + h / 2, state + h / 2 * k1)
        k3 = derivative(t + h / 2, state + h / 2 * k2)
        k4 = derivative(t + h, state + h * k3)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        state[3:7] /= np.linalg.norm(state[3:7])
        out[k + 1] = state
    rotation = quat_to_rotation(out[:, 3:7])
    omega_dot = np.stack(
        [angular_acceleration(params, rotation[k], out[k, 7:10], motion_at(t)) for k, t in enumerate(time)]
    )
    return RollingTrajectory(time, out[:, 0:3], rotation, out[:, 7:10], omega_dot)


def mechanical_energy(
    params: RobotParams,
    centre: np.ndarray,
    centre_velocity: np.ndarray,
    omega: np.ndarray,
    point_masses: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and gravitational energy of the shell plus point masses, shape ``(...,)`` each.

    Kinetic: ``M |v_c|^2 / 2 + I_c |omega|^2 / 2 + sum_i m_i |v_i|^2 / 2``; gravitational:
    ``-(M c + sum_i m_i p_i) . g``. Spring energy is :func:`spring_energy`.
    """
    kinetic = 0.5 * params.shell_mass * np.sum(centre_velocity**2, axis=-1)
    kinetic = kinetic + 0.5 * params.shell_inertia * np.sum(omega**2, axis=-1)
    kinetic = kinetic + 0.5 * np.sum(point_masses * np.sum(velocities**2, axis=-1), axis=-1)
    weight_moment = params.shell_mass * centre + np.sum(point_masses[:, None] * positions, axis=-2)
    return kinetic, -weight_moment @ np.asarray(params.gravity)


def euler_zyx(rotation: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles ``(alpha, beta, gamma)`` with ``R = Rz(alpha) Ry(beta) Rx(gamma)`` (sec. 3.1.1).

    Used only to plot the report's figures; the model itself works with rotation matrices.
    """
    alpha = np.arctan2(rotation[..., 1, 0], rotation[..., 0, 0])
    beta = np.arcsin(np.clip(-rotation[..., 2, 0], -1.0, 1.0))
    gamma = np.arctan2(rotation[..., 2, 1], rotation[..., 2, 2])
    return np.stack([alpha, beta, gamma], axis=-1)


def spoke_loads(
    mass: float | np.ndarray,
    specific_force_shell: np.ndarray,
    omega_shell: np.ndarray,
    q: np.ndarray,
    axes: np.ndarray = SPOKE_AXES,
) -> np.ndarray:
    """Force along each spoke that holds a point still on it (``qddot = 0``), eqs. 3.9 + 3.12.

    Projected on its own spoke ``p_i``, a point's acceleration (eq. 3.9) loses the Euler term
    ``omega_dot x r_i`` and the Coriolis term ``2 omega x (qdot_i p_i)`` (both are perpendicular
    to ``p_i`` since ``r_i = q_i p_i``), and the centripetal term becomes
    ``-q_i (|omega|^2 - (p_i . omega)^2)``. So eq. 3.12 with ``qddot = 0`` reads::

        F_i = m (p_i . (a_c - g) - q_i (|omega|^2 - (p_i . omega)^2)),

    evaluated here in the shell frame {C}, where the spokes are constant: ``specific_force_shell``
    is ``a_c - g`` and ``omega_shell`` the angular velocity, {C} components ``(..., 3)``; ``q``
    ``(..., n)`` the points' positions on the spokes ``axes`` ``(n, 3)`` (default: the four
    :data:`SPOKE_AXES`; a spoke may carry several points, e.g. a mass and a spring base), of
    masses ``mass`` (scalar or ``(n,)``). Equal to :func:`actuator_forces` of
    :func:`point_accelerations` with ``qddot = 0`` and no spring.
    """
    along = specific_force_shell @ axes.T
    spin = omega_shell @ axes.T
    speed2 = (omega_shell * omega_shell).sum(axis=-1, keepdims=True)
    return mass * (along - q * (speed2 - spin * spin))


def contact_inertia(params: RobotParams) -> float:
    """Inertia ``I_c`` (kg m^2) about a horizontal axis through the contact point, masses at home (5.6).

    Shell: ``I_shell + M R^2`` (5/3 M R^2 for the thin shell). Four points of mass ``m`` at
    ``R e_z + q p_i``: ``4 m (R^2 + 2/3 q^2)``, the same for every horizontal axis and shell
    orientation since ``sum p_i = 0`` and ``sum p_i p_i^T = 4/3 I``. The VSS robot's spring bases
    count the same way at their home.
    """
    radius = params.shell_radius

    def points(mass: float, q: float) -> float:
        return 4.0 * mass * (radius**2 + 2.0 / 3.0 * q**2)

    shell = params.shell_inertia + params.shell_mass * radius**2
    return shell + points(params.mass, params.mass_home) + points(params.spring_base_mass, params.spring_base_home)
