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
from rollbot_gym.tasks import Reference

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


def reference_rows(reference: Reference, moving_reference: bool, preview_steps: tuple[int, ...]) -> np.ndarray:
    """The reference as the observation reads it, per tabulated step: ``(L, n_rows, 2)``.

    Row order: ``p_ref(k)``, ``v_ref(k)``, ``a_ref(k)`` (moving references only), then
    ``p_ref(k + o)`` for each preview offset ``o`` (held at the table's last step). World frame,
    metres; row 0 is the point the tracking error is measured from.
    """
    position = reference.position
    last = len(position) - 1
    rows = [position, reference.velocity] + ([reference.acceleration] if moving_reference else [])
    rows += [position[np.minimum(np.arange(last + 1) + offset, last)] for offset in preview_steps]
    return np.stack(rows, axis=1)


class Observer:
    """Builds the observation vector(s) of one robot layout and task shape.

    Call it with ``qpos`` ``(..., nq)``, ``qvel`` ``(..., nv)``, the step's
    :func:`reference_rows` ``(..., n_rows, 2)`` and the fraction of the task's duration left
    ``(...)``; it returns ``(..., n)``, blocks as in :attr:`blocks`.
    """

    def __init__(self, layout: RobotLayout, home: np.ndarray, span: np.ndarray, moving_reference: bool, n_preview: int):
        moving_bases = layout.base_qpos.size > 0
        self.blocks = observation_blocks(moving_bases, moving_reference, n_preview)
        self.size = max(block.stop for block in self.blocks.values())
        self._quat, self._linear = layout.shell_quat, layout.shell_linear_velocity
        # The blocks read straight from the state, x = state[index] * gain - offset over
        # state = (qpos, qvel), in observation order: the angular velocity (the free joint's is
        # already in {C}), then per spoke group (masses, spring bases) positions and speeds.
        nq, n_mass = layout.nq, 4
        angular = np.arange(nq + layout.shell_angular_velocity.start, nq + layout.shell_angular_velocity.stop)
        index, gain, offset = [angular], [np.full(3, 1.0 / ANGULAR_VELOCITY_SCALE)], [np.zeros(3)]
        for group in (slice(0, n_mass), slice(n_mass, None)) if moving_bases else (slice(0, n_mass),):
            index += [layout.spoke_qpos[group], nq + layout.spoke_qvel[group]]
            gain += [1.0 / span[group], np.full(len(span[group]), 1.0 / SPOKE_SPEED_SCALE)]
            offset += [home[group] / span[group], np.zeros(len(span[group]))]
        self._direct_index, self._direct_gain = np.concatenate(index), np.concatenate(gain)
        self._direct_offset = np.concatenate(offset)
        # Each reference row becomes (row - centre position) for positions, (row - centre
        # velocity) for the velocity row, the acceleration as it is; then divided by its scale.
        kinds = ["position", "velocity"] + (["acceleration"] if moving_reference else []) + ["position"] * n_preview
        scale = {"position": POSITION_SCALE, "velocity": VELOCITY_SCALE, "acceleration": ACCELERATION_SCALE}
        self._inverse_scale = np.array([[1.0 / scale[kind]] for kind in kinds])
        self._is_position = np.array([[kind == "position"] for kind in kinds], dtype=float)
        self._is_velocity = np.array([[kind == "velocity"] for kind in kinds], dtype=float)

    def __call__(self, qpos: np.ndarray, qvel: np.ndarray, rows: np.ndarray, time_remaining) -> np.ndarray:
        rotation = quat_to_rotation(qpos[..., self._quat])  # shell frame -> world
        lead = qpos.shape[:-1]
        centre, velocity = qpos[..., None, 0:2], qvel[..., None, 0:2]
        planar = (rows - self._is_position * centre - self._is_velocity * velocity) * self._inverse_scale
        # World vectors into the shell frame, v_C = R^T v (as rows, v^T R); the task's are horizontal.
        task_terms = (planar @ rotation[..., :2, :]).reshape(lead + (-1,))
        centre_velocity = (qvel[..., None, self._linear] @ rotation)[..., 0, :]
        state = np.concatenate([qpos, qvel], axis=-1)
        direct = state[..., self._direct_index] * self._direct_gain - self._direct_offset
        return np.concatenate([
            -rotation[..., 2, :],  # gravity direction (0, 0, -1) in the shell frame
            direct[..., :3],  # angular velocity
            centre_velocity * (1.0 / VELOCITY_SCALE),
            direct[..., 3:],  # spoke positions and speeds
            task_terms,
            np.asarray(time_remaining, dtype=float)[..., None],
        ], axis=-1)
