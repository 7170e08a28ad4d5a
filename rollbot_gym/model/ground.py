"""The floor of a terrain model: a plane free to be posed, and a height field that draws a relief.

A flat robot's floor is the MJCF's plane through the origin. On terrain
(:mod:`rollbot_gym.sim.terrain`) the same plane is posed, every control step, tangent to the ground
where the shell touches it; :func:`free_pose` lets its pose be written at run time. The relief is
drawn by a height field that collides with nothing (:func:`add_relief_view`), refilled each episode
(:func:`fill_relief_view`) from the ground's height function; :func:`show` draws one of the two.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

RELIEF_HALF_SIZE = 4.0  # m: the height field spans [-4, 4] m around the start in x and y
RELIEF_CELLS = 200  # cells a side: 4 cm each
RELIEF_NAME = "relief"
HIDDEN_GROUP = 3  # a geom group renders leave out by default


def add_relief_view(spec: mujoco.MjSpec) -> None:
    """Add the relief's height field (asset and geom ``relief``) to ``spec``: drawn in the floor's
    checker at 0.5 m squares, colliding with nothing (``contype = conaffinity = 0``), flat until
    filled; and a low light from the side, whose shading shows reliefs of millimetres."""
    size = RELIEF_CELLS + 1
    material = spec.add_material(name=RELIEF_NAME, texuniform=False)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    material.texrepeat = [2 * RELIEF_HALF_SIZE, 2 * RELIEF_HALF_SIZE]  # a checker tile a metre: squares of 0.5 m
    # Light grazing the ground shades its slopes: a relief of millimetres shows as bands.
    spec.light("sun").diffuse = [0.35, 0.35, 0.35]
    spec.worldbody.add_light(
        name="low_sun",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        dir=[0.9, 0.3, -0.2],
        diffuse=[0.6, 0.6, 0.6],
        castshadow=False,
    )
    spec.add_hfield(
        name=RELIEF_NAME,
        size=[RELIEF_HALF_SIZE, RELIEF_HALF_SIZE, 1e-3, 0.05],
        nrow=size,
        ncol=size,
        userdata=np.zeros(size * size).tolist(),
    )
    spec.worldbody.add_geom(
        name=RELIEF_NAME,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=RELIEF_NAME,
        material=RELIEF_NAME,
        contype=0,
        conaffinity=0,
        group=0,
    )


def free_pose(model: mujoco.MjModel, name: str) -> int:
    """Let geom ``name``'s ``geom_pos``/``geom_quat`` be written at run time; returns its id.

    The compiler marks a geom at its body's frame (the world's, for the floor through the origin) as
    sharing that frame, and MuJoCo's kinematics then ignores its own pose: written poses would be
    silently dropped.
    """
    geom = model.geom(name).id
    model.geom_sameframe[geom] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
    return geom


def show(model: mujoco.MjModel, geom: int, visible: bool) -> None:
    """Draw geom ``geom`` in renders or not: group 0, or :data:`HIDDEN_GROUP` (off in MuJoCo's
    default visual options). Collisions do not read the group."""
    model.geom_group[geom] = 0 if visible else HIDDEN_GROUP


def relief_grid() -> np.ndarray:
    """The height field's sample points, ``(rows, cols, 2)`` (x along columns, y along rows, m)."""
    axis = np.linspace(-RELIEF_HALF_SIZE, RELIEF_HALF_SIZE, RELIEF_CELLS + 1)
    x, y = np.meshgrid(axis, axis)
    return np.stack([x, y], axis=-1)


def fill_relief_view(model: mujoco.MjModel, height: Callable[[np.ndarray], np.ndarray]) -> None:
    """Sample ``height(xy)`` (m) onto the relief's height field: its data in ``[0, 1]``, its elevation
    the heights' range, its geom lowered to their minimum."""
    field = model.hfield(RELIEF_NAME).id
    z = height(relief_grid())
    low, span = float(z.min()), max(float(np.ptp(z)), 1e-6)
    start, count = model.hfield_adr[field], model.hfield_nrow[field] * model.hfield_ncol[field]
    model.hfield_data[start : start + count] = ((z - low) / span).ravel()
    model.hfield_size[field, 2] = span
    model.geom_pos[model.geom(RELIEF_NAME).id] = (0.0, 0.0, low)
