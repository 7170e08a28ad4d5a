"""The episode's ground as the single env's model draws it (:mod:`rollbot_gym.sim.terrain`).

The floor plane is the ground where there is no relief; with a relief the height field is drawn
instead and the plane, still the contact surface, is hidden. The tracking camera is turned about
the vertical to look across the slope, uphill to the right, where a grade shows.
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np

from rollbot_gym.model.ground import RELIEF_NAME, fill_relief_view, show
from rollbot_gym.sim.terrain import Ground


class GroundScene:
    """What a drawn :class:`~rollbot_gym.sim.terrain.Ground` changes in ``model``'s visuals:
    ``floor`` and ``relief`` are the plane's and the height field's geom ids."""

    def __init__(self, model: mujoco.MjModel, floor: int, relief: int):
        self.model, self.floor, self.relief = model, floor, relief
        track = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "track")
        # The tracking camera's pose as the file sets it (looking along +y), turned from there each episode.
        self._track = (track, model.cam_pos[track].copy(), model.cam_quat[track].copy()) if track >= 0 else None

    def lay(self, ground: Ground, contexts: Iterable[mujoco.MjrContext]) -> None:
        """Show ``ground``: the plane or the relief, the relief's heights uploaded to each of the
        rendering ``contexts`` already open, and the tracking camera turned to its uphill direction."""
        model = self.model
        relief = ground.roughness > 0.0
        show(model, self.floor, not relief)
        show(model, self.relief, relief)
        if relief:
            fill_relief_view(model, ground.height)
            for context in contexts:
                mujoco.mjr_uploadHField(model, context, model.hfield(RELIEF_NAME).id)
        if self._track is not None:
            camera, position, orientation = self._track
            turn = np.empty(4)
            mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), np.radians(ground.uphill_deg))
            mujoco.mju_rotVecQuat(model.cam_pos[camera], position, turn)
            mujoco.mju_mulQuat(model.cam_quat[camera], turn, orientation)
