"""The report's control laws (ch. 5) as functions of arrays: the steering law, the offset of the
masses' centre for an acceleration and back, the outer loop, the masses' centre and the reference's
derivatives, and the reaction-free point. Any leading batch shape; one frame throughout (the
controller uses the shell frame {C}). :class:`~rollbot_gym.control.controllers.ComShiftController`
chains them."""

from __future__ import annotations

import numpy as np

from rollbot_gym.model.analytic import SPOKE_AXES
from rollbot_gym.model.params import RobotParams


def steering_law(offset: np.ndarray, q_init: float) -> np.ndarray:
    """Mass displacements that put the masses' centre at ``offset`` from the shell centre, eqs. 5.4-5.5.

    Closed form of the report's four expressions: ``q_i = q_init + 3 p_i . d``, with ``p_i`` and
    ``d`` in the same frame (here the shell frame, :data:`SPOKE_AXES`). Because the spokes satisfy
    ``sum p_i = 0`` and ``sum p_i p_i^T = 4/3 I``, the masses' centre ``(1/4) sum q_i p_i`` is
    exactly ``d`` and ``sum q_i = 4 q_init``; a ``d`` horizontal in the world keeps the centre at
    the shell centre's height. ``offset``: ``(..., 3)`` m; returns ``(..., 4)`` m.
    """
    return q_init + 3.0 * np.asarray(offset) @ SPOKE_AXES.T


def steering_law_report(x: float, y: float, alpha: float, beta: float, gamma: float, q_init: float) -> np.ndarray:
    """The four expressions of eq. 5.5 as printed, in the Z-Y-X Euler angles of the shell.

    ``R = Rz(alpha) Ry(beta) Rx(gamma)``; ``(x, y)`` is the desired world-horizontal offset of
    the masses' centre (m). Equal to :func:`steering_law` of ``R^T (x, y, 0)``.
    """
    sa, ca = np.sin(alpha), np.cos(alpha)
    sb, cb = np.sin(beta), np.cos(beta)
    sg, cg = np.sin(gamma), np.cos(gamma)
    r2, r6 = np.sqrt(2.0), np.sqrt(6.0)
    q1 = q_init + 3 * x * sa * sg + 3 * ca * (x * sb * cg - y * sg) + 3 * y * sa * sb * cg
    q2 = q_init - x * sa * sg + ca * (-x * sb * cg + 2 * r2 * x * cb + y * sg) - y * sa * sb * cg + 2 * r2 * y * sa * cb
    q3 = (
        q_init
        - x * sa * sg
        - r6 * x * sa * cg
        + ca * (-r2 * x * cb + sg * (r6 * x * sb + y) + cg * (r6 * y - x * sb))
        + r6 * y * sa * sb * sg
        - y * sa * sb * cg
        - r2 * y * sa * cb
    )
    q4 = (
        q_init
        - x * sa * sg
        + r6 * x * sa * cg
        - ca * (r6 * x * sb * sg + x * sb * cg + r2 * x * cb - y * sg + r6 * y * cg)
        - r6 * y * sa * sb * sg
        - y * sa * sb * cg
        - r2 * y * sa * cb
    )
    return np.array([q1, q2, q3, q4])


def _moment_gain(params: RobotParams) -> float:
    """``4 m g R`` (N m): ``I_c`` times the centre's acceleration per metre of offset (5.3, 5.7)."""
    return 4.0 * params.mass * -params.gravity[2] * params.shell_radius


def offset_for_acceleration(acceleration: np.ndarray, inertia: float, params: RobotParams) -> np.ndarray:
    """Offset of the masses' centre that rolls the centre at ``acceleration``, eqs. 5.6-5.7.

    The masses' weight about the contact point is ``M = 4 m g e_z x d`` (5.3); with
    ``M = I_c domega/dt`` (5.6) and rolling, ``a = R domega/dt x e_z`` (5.7 with its typo fixed:
    ``R`` multiplies), so ``d = I_c a / (4 m g R)``, parallel to ``a``. Any frame, shape ``(..., 3)``.
    """
    return inertia * np.asarray(acceleration) / _moment_gain(params)


def acceleration_for_offset(offset: np.ndarray | float, inertia: float, params: RobotParams) -> np.ndarray:
    """The constant-moment prediction ``a = 4 m g R d / I_c`` (inverse of :func:`offset_for_acceleration`)."""
    return _moment_gain(params) * np.asarray(offset) / inertia


def outer_loop(
    reference_acceleration: np.ndarray, velocity_error: np.ndarray, position_error: np.ndarray, kp: float, kd: float
) -> np.ndarray:
    """Desired acceleration ``a_d = a_ref + K_d (v_ref - v) + K_p (p_ref - p)``, eq. 5.11.

    The report prints the velocity term as ``K_d (v_d - v_d)``; the intended ``v_d - v`` is used.
    Linear, so valid in any frame, e.g. the shell frame of the observation.
    """
    return reference_acceleration + kd * velocity_error + kp * position_error


def masses_centre(q: np.ndarray, qdot: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offset of the masses' centre from the shell centre and its rate in inertial axes, eq. 5.2.

    ``d = (1/4) sum q_i p_i`` and ``d' = (1/4) sum qdot_i p_i + omega x d``, both in {C} (so the
    rate is that of the world-frame offset, expressed in {C}). ``q``, ``qdot``: ``(..., 4)``;
    ``omega``: shell angular velocity in {C}, ``(..., 3)``.
    """
    offset = np.asarray(q) @ SPOKE_AXES / 4.0
    return offset, np.asarray(qdot) @ SPOKE_AXES / 4.0 + np.cross(omega, offset)


def preview_fit(horizons: np.ndarray) -> np.ndarray:
    """The least-squares map, ``(2, n)``, from the preview's residuals at the horizons ``s_k`` (s) to
    the reference's jerk and snap: the pseudo-inverse of ``[s^3/6, s^4/24]`` (see
    :func:`reference_derivatives`). Constant for a controller, so computed once."""
    s = np.asarray(horizons, dtype=float)[:, None]
    return np.linalg.pinv(np.concatenate([s**3 / 6, s**4 / 24], axis=1))


def reference_derivatives(
    position_error: np.ndarray,
    reference_velocity: np.ndarray,
    reference_acceleration: np.ndarray,
    preview: np.ndarray,
    horizons: np.ndarray,
    fit: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Jerk and snap of the reference (eq. 5.10 differentiated twice more), fitted to its preview.

    A quartic through the reference's present position, velocity and acceleration and its
    previewed positions: ``p_ref(t + s) - p = e_p + v_ref s + a_ref s^2/2 + j s^3/6 + c s^4/24``
    at the horizons ``s_k`` (s). Exact for a reference of degree 4 or less; for the line's quintic it smooths
    the jerk's jumps at the start and end of travel over the preview. ``preview``: ``(..., n, 3)``,
    the others ``(..., 3)``, one frame; returns ``(jerk, snap)``, ``(..., 3)`` each. ``fit``:
    :func:`preview_fit` of ``horizons``, if already computed.
    """
    s = np.asarray(horizons, dtype=float)[:, None]
    p, v, a = (x[..., None, :] for x in (position_error, reference_velocity, reference_acceleration))
    known = p + v * s + a * s**2 / 2
    fit = preview_fit(horizons) if fit is None else fit
    jerk, snap = np.moveaxis(np.einsum("jn,...nk->...jk", fit, preview - known), -2, 0)
    return jerk, snap


def reaction_free_errors(
    position_error: np.ndarray,
    velocity_error: np.ndarray,
    reference_acceleration: np.ndarray,
    reference_jerk: np.ndarray,
    offset: np.ndarray,
    offset_rate: np.ndarray,
    inertia: float,
    params: RobotParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity errors of the point ``x~ = x + c d`` that the masses' reaction leaves alone.

    From the angular momentum about the contact point (5.6 with the masses' relative motion),
    ``a = (d - (R/g) d'') / k``; hence ``x~'' = d / k`` for ``c = 4 m R^2 / I_c``. Its reference
    ``p_ref + (R/g) a_ref`` puts the shell centre on ``p_ref`` when ``d = k (a_ref + (R/g) snap)``.
    ``offset``, ``offset_rate``: the masses' centre and its rate (:func:`masses_centre`), horizontal.
    """
    lever = params.shell_radius / -params.gravity[2]  # R / g, s^2
    c = 4.0 * params.mass * params.shell_radius**2 / inertia
    return (
        position_error + lever * reference_acceleration - c * offset,
        velocity_error + lever * reference_jerk - c * offset_rate,
    )
