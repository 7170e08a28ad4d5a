"""The observation of the rolling robot, shared by the single and the batched environments.

Every function works on arrays with leading batch dimensions (none for a single robot). Vectors are
expressed in the shell frame {C}: a policy then sees the same problem whatever the world heading,
and shell-frame offsets map straight onto the spokes (whose axes are constant in {C}). Each block
is divided by a scale so that typical values are O(1); see :func:`observation_blocks`.
"""

from __future__ import annotations

import numba
import numpy as np

from rollbot_gym.model.analytic import rotation_into
from rollbot_gym.model.robots import RobotLayout
from rollbot_gym.sim.tasks import Reference
from rollbot_gym.sim.terrain import RING_POINTS, terrain_observation

POSITION_SCALE = 0.5  # m
VELOCITY_SCALE = 0.2  # m/s
ACCELERATION_SCALE = 0.1  # m/s^2
ANGULAR_VELOCITY_SCALE = 1.0  # rad/s
SPOKE_SPEED_SCALE = 0.5  # m/s


TERRAIN_SIZE = 3 * (2 + RING_POINTS)  # the privileged terrain block (sim.terrain.terrain_observation)


def observation_blocks(
    moving_bases: bool,
    moving_reference: bool,
    n_preview: int,
    n_setpoints: int = 0,
    terrain: bool = False,
    history: int = 1,
) -> dict[str, slice]:
    """Name -> slice of each block of the observation vector, in order.

    A fixed reference point (the ``goal`` task) has no ``reference_acceleration`` block, and no
    ``preview`` (``n_preview = 0``). ``n_setpoints > 0`` (the env's ``observe_setpoints``) adds the
    servo's setpoints, ``setpoint``. ``history > 1`` (the env's ``history``) follows this step's
    blocks with the ``history - 1`` observations before it, the latest first (``history``), so that
    every other block still reads this step's. ``terrain`` (the env's ``observe_terrain``) adds the
    privileged view of the ground, ``terrain``, last and once.
    """
    sizes = [
        ("gravity", 3),
        ("angular_velocity", 3),
        ("centre_velocity", 3),
        ("mass_position", 4),
        ("mass_velocity", 4),
    ]
    if moving_bases:
        sizes += [("spring_base_position", 4), ("spring_base_velocity", 4)]
    sizes += [("position_error", 3), ("velocity_error", 3)]
    if moving_reference:
        sizes += [("reference_acceleration", 3)]
    if n_preview:
        sizes += [("preview", 3 * n_preview)]
    sizes += [("time_remaining", 1)]
    if n_setpoints:
        sizes += [("setpoint", n_setpoints)]
    if history > 1:
        sizes += [("history", (history - 1) * sum(size for _, size in sizes))]
    if terrain:
        sizes += [("terrain", TERRAIN_SIZE)]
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

    Call it with a batch: ``qpos`` ``(n, nq)``, ``qvel`` ``(n, nv)``, the step's
    :func:`reference_rows` ``(n, n_rows, 2)`` and the fraction of the task's duration left
    ``(n,)``, floats (and with ``observe_setpoints`` the servo's setpoints ``(n, nu)``, m; with
    ``observe_terrain`` the ground: contact points and normals ``(n, 3)``, slopes and modes of
    :func:`~rollbot_gym.sim.terrain.stack`; with ``history`` the robots' last observations
    ``previous`` ``(n, size)``, or None at a reset, where the first observation stands for the steps
    before it); it returns ``(n, size)``, blocks as in :attr:`blocks`.
    """

    def __init__(
        self,
        layout: RobotLayout,
        home: np.ndarray,
        span: np.ndarray,
        moving_reference: bool,
        n_preview: int,
        observe_setpoints: bool = False,
        observe_terrain: bool = False,
        history: int = 1,
    ):
        moving_bases = layout.base_qpos.size > 0
        self.blocks = observation_blocks(
            moving_bases, moving_reference, n_preview, len(home) if observe_setpoints else 0, observe_terrain, history
        )
        self._setpoint_scale = (home, span) if observe_setpoints else None
        self._observe_terrain = observe_terrain
        self.size = max(block.stop for block in self.blocks.values())
        self._history = self.blocks.get("history")  # the earlier steps' observations, where kept
        self._shell = np.array([layout.shell_quat.start, layout.shell_linear_velocity.start], dtype=np.int64)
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
        self._direct_index = np.concatenate(index).astype(np.int64)
        self._direct = np.column_stack([np.concatenate(gain), np.concatenate(offset)])
        # Each reference row becomes (row - centre position) for positions, (row - centre
        # velocity) for the velocity row, the acceleration as it is; then divided by its scale.
        kinds = ["position", "velocity"] + (["acceleration"] if moving_reference else []) + ["position"] * n_preview
        scale = {"position": POSITION_SCALE, "velocity": VELOCITY_SCALE, "acceleration": ACCELERATION_SCALE}
        self._rows = np.array([[1.0 / scale[kind], kind == "position", kind == "velocity"] for kind in kinds])

    def __call__(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        rows: np.ndarray,
        time_remaining: np.ndarray,
        setpoints: np.ndarray | None = None,
        ground: tuple[np.ndarray, ...] | None = None,
        previous: np.ndarray | None = None,
    ) -> np.ndarray:
        if (
            not qpos.ndim == qvel.ndim == 2
            or rows.shape != (len(qpos), len(self._rows), 2)
            or np.shape(time_remaining) != (len(qpos),)
        ):
            raise ValueError(
                f"expected a batch: qpos (n, nq), qvel (n, nv), rows (n, {len(self._rows)}, 2), "
                f"time_remaining (n,); got {qpos.shape}, {qvel.shape}, {rows.shape}, "
                f"{np.shape(time_remaining)}"
            )
        observation = _observe(
            qpos, qvel, rows, time_remaining, self._shell, self._direct_index, self._direct, self._rows
        )
        extra = [observation]
        if self._setpoint_scale is not None:
            if setpoints is None or np.shape(setpoints) != (len(qpos), len(self._setpoint_scale[0])):
                raise ValueError(f"observe_setpoints needs the servo's setpoints, (n, {len(self._setpoint_scale[0])})")
            home, span = self._setpoint_scale
            extra.append((setpoints - home) / span)
        if self._history is not None:  # the steps before: the last observation's first frames, or this one repeated
            frame = sum(part.shape[1] for part in extra)
            if previous is None:
                earlier = np.tile(np.concatenate(extra, axis=1), (1, self._history.stop // frame - 1))
            else:
                earlier = previous[:, : self._history.stop - frame]
            extra.append(earlier)
        if self._observe_terrain:
            if ground is None:
                raise ValueError("observe_terrain needs the ground: contact points, normals, slopes and modes")
            block = np.empty((len(qpos), TERRAIN_SIZE))
            points, normals, slopes, modes = ground
            terrain_observation(qpos, self._shell[0], points, normals, slopes, modes, block)
            extra.append(block)
        return extra[0] if len(extra) == 1 else np.concatenate(extra, axis=1)


@numba.njit(cache=True)
def _observe(qpos, qvel, rows, remaining, shell, direct_index, direct, row_table):
    """:class:`Observer`'s vectors of a batch, ``(n, size)``, in one compiled pass (a robot's
    observation is a few dozen numbers, so numpy's per-call cost would dominate). ``direct``
    columns: gain, offset of each state entry read straight; ``row_table`` columns: 1 / scale, is a
    position row, is the velocity row."""
    n, nq = qpos.shape
    n_direct, n_rows = len(direct_index), len(row_table)
    out = np.empty((n, n_direct + 7 + 3 * n_rows))
    rotation = np.empty((3, 3))
    quat, linear = shell[0], shell[1]
    for robot in range(n):
        rotation_into(qpos[robot, quat : quat + 4], rotation)  # shell frame -> world
        x = out[robot]
        for j in range(3):
            x[j] = -rotation[2, j]  # gravity direction (0, 0, -1) in the shell frame
            # the centre's velocity in the shell frame, v_C = R^T v
            x[6 + j] = (
                qvel[robot, linear] * rotation[0, j]
                + qvel[robot, linear + 1] * rotation[1, j]
                + qvel[robot, linear + 2] * rotation[2, j]
            ) * (1.0 / VELOCITY_SCALE)
        for k in range(n_direct):  # angular velocity (3), then spoke positions and speeds
            i = direct_index[k]
            value = qpos[robot, i] if i < nq else qvel[robot, i - nq]
            x[3 + k if k < 3 else 6 + k] = value * direct[k, 0] - direct[k, 1]
        # Each reference row: (row - centre position) or (row - centre velocity) or as it is, over
        # its scale, into the shell frame (the task's vectors are horizontal).
        start = 6 + n_direct
        for r in range(n_rows):
            px = (rows[robot, r, 0] - row_table[r, 1] * qpos[robot, 0] - row_table[r, 2] * qvel[robot, 0]) * row_table[
                r, 0
            ]
            py = (rows[robot, r, 1] - row_table[r, 1] * qpos[robot, 1] - row_table[r, 2] * qvel[robot, 1]) * row_table[
                r, 0
            ]
            for j in range(3):
                x[start + 3 * r + j] = px * rotation[0, j] + py * rotation[1, j]
        x[start + 3 * n_rows] = remaining[robot]
    return out
