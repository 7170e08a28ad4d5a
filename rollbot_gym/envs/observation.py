"""The observation of the rolling robot, shared by the single and the batched environments.

Every function works on arrays with leading batch dimensions (none for a single robot). Vectors are
expressed in the shell frame {C}: a policy then sees the same problem whatever the world heading,
and shell-frame offsets map straight onto the spokes (whose axes are constant in {C}). Each block
is divided by a scale so that typical values are O(1); see :func:`observation_blocks`.
"""

from __future__ import annotations

import numpy as np

from rollbot_gym.analytic import quat_to_rotation
from rollbot_gym.robots import RobotLayout

POSITION_SCALE = 0.5  # m
VELOCITY_SCALE = 0.2  # m/s
ACCELERATION_SCALE = 0.1  # m/s^2
ANGULAR_VELOCITY_SCALE = 1.0  # rad/s
SPOKE_SPEED_SCALE = 0.5  # m/s


def observation_blocks(moving_bases: bool, moving_reference: bool, n_preview: int) -> dict[str, slice]:
    """Name -> slice of each block of the observation vector, in order.

    A fixed reference point (the ``goal`` task) has no ``reference_acceleration`` block, and no
    ``preview`` (``n_preview = 0``).
    """
    sizes = [("gravity", 3), ("angular_velocity", 3), ("centre_velocity", 3), ("mass_position", 4), ("mass_velocity", 4)]
    if moving_bases:
        sizes += [("spring_base_position", 4), ("spring_base_velocity", 4)]
    sizes += [("position_error", 3), ("velocity_error", 3)]
    if moving_reference:
        sizes += [("reference_acceleration", 3)]
    if n_preview:
        sizes += [("preview", 3 * n_preview)]
    sizes += [("time_remaining", 1)]
    blocks, start = {}, 0
    for name, size in sizes:
        blocks[name] = slice(start, start + size)
        start += size
    return blocks


def observe(
    layout: RobotLayout,
    home: np.ndarray,
    span: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    ref_position: np.ndarray,
    ref_velocity: np.ndarray,
    ref_acceleration: np.ndarray | None,
    preview_positions: np.ndarray,
    time_remaining: np.ndarray,
) -> np.ndarray:
    """The observation vector(s), ``(..., n)``; blocks as in :func:`observation_blocks`.

    ``ref_*`` are the reference's planar position, velocity, acceleration, ``(..., 2)``
    (``ref_acceleration=None`` for a fixed reference); ``preview_positions`` the reference
    positions ahead, ``(..., P, 2)``, ``P >= 0``; ``time_remaining`` the fraction of the task's
    duration left, ``(...)``.
    """
    rotation = quat_to_rotation(qpos[..., layout.shell_qpos][..., 3:7])
    centre, velocity = qpos[..., 0:2], qvel[..., 0:2]
    lead = qpos.shape[:-1]
    # Planar task vectors in the world, all turned into the shell frame at once (v_C = R^T v).
    rows = [(ref_position - centre) / POSITION_SCALE, (ref_velocity - velocity) / VELOCITY_SCALE]
    if ref_acceleration is not None:
        rows.append(ref_acceleration / ACCELERATION_SCALE)
    n_rows = len(rows) + preview_positions.shape[-2]
    planar = np.zeros(lead + (n_rows, 3))
    for j, row in enumerate(rows):
        planar[..., j, :2] = row
    planar[..., len(rows):, :2] = (preview_positions - centre[..., None, :]) / POSITION_SCALE
    task_terms = planar @ rotation
    shell_v = qvel[..., layout.shell_qvel]
    joints = np.concatenate([layout.mass_qpos, layout.base_qpos])
    dofs = np.concatenate([layout.mass_qvel, layout.base_qvel])
    spokes = (qpos[..., joints] - home) / span
    speeds = qvel[..., dofs] / SPOKE_SPEED_SCALE
    centre_velocity = (shell_v[..., None, :3] @ rotation)[..., 0, :]
    parts = [
        -rotation[..., 2, :],  # gravity direction (0, 0, -1) in the shell frame
        shell_v[..., 3:] / ANGULAR_VELOCITY_SCALE,  # the free joint's angular velocity is in {C}
        centre_velocity / VELOCITY_SCALE,
        spokes[..., :4],
        speeds[..., :4],
    ]
    if layout.base_qpos.size:
        parts += [spokes[..., 4:], speeds[..., 4:]]
    parts += [task_terms.reshape(lead + (-1,)), np.asarray(time_remaining, dtype=float)[..., None]]
    return np.concatenate(parts, axis=-1)
