"""Where an episode's energy goes: every energy model and base drive at once, and the springs' store.

Neither the energy model nor the base drive changes the physics, so one run can be charged under
all of them afterwards. :class:`Ledger` wraps an env and, at each step, charges the step's
physics steps under every model of :data:`~rollbot_gym.sim.energy.ENERGY_MODELS` and every drive
of :data:`~rollbot_gym.sim.energy.BASE_DRIVES` (without driven bases the drives charge the same),
splits the electrical joules into the parts of :data:`PARTS`, and follows each spring's energy.
:func:`per_metre` turns an episode's totals into joules per metre.

The ledger reads the env's own per-physics-step record (``substep_force``, ``substep_velocity``,
``frame_skip`` rows a step, on :class:`~rollbot_gym.envs.rollbot.RollbotEnv`) and its ``params``,
``layout``, ``data``, ``model``, ``energy_model`` and ``base_drive``, by attribute: it imports
nothing above :mod:`rollbot_gym.sim`.

>>> import gymnasium as gym
>>> import rollbot_gym
>>> env = Ledger(gym.make("rollbot_gym/RollbotVSS-v1"))
>>> _ = env.reset(seed=0)
>>> _ = env.step(env.action_space.sample())
>>> env.check()  # the ledger's total for the env's own model and drive is what the env charged
>>> sorted(per_metre(env.totals, 1.0))[:3]
['absolute_work_direct_per_m', 'absolute_work_self_locking_per_m', 'base_drive_direct_per_m']
"""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING, Protocol, cast

import gymnasium as gym
import numpy as np

from rollbot_gym.model import analytic
from rollbot_gym.sim.energy import BASE_DRIVES, BASE_EFFICIENCY, ENERGY_MODELS, EnergyMeter

if TYPE_CHECKING:
    import mujoco

    from rollbot_gym.model.params import RobotParams
    from rollbot_gym.model.robots import RobotLayout

    class _RecordingEnv(Protocol):
        """What the ledger reads of the env it wraps, by attribute (a RollbotEnv's)."""

        substep_force: np.ndarray
        substep_velocity: np.ndarray
        model: mujoco.MjModel
        data: mujoco.MjData
        params: RobotParams
        layout: RobotLayout
        energy_model: str
        base_drive: str


PARTS = ("copper", "mass_motion", "base_drive")
"""Where the electrical joules go: the copper loss of the direct-drive motors (holding), the rest
of the mass motors' draw, the rest of the base drives'."""


class Ledger(gym.Wrapper):
    """Charges each step's physics steps under every energy model and base drive, and follows the
    energy of each spring, for one episode at a time (totals reset with the env).

    ``totals`` (J, since the last reset), by key: ``<model>_<drive>`` for every energy model and
    drive; ``masses_<drive>``, ``bases_<drive>`` and ``copper_<drive>``, the electrical model's
    mass motors, base drives and copper loss; ``charged_by_env``, the sum of the env's own
    ``info["energy"]``; ``stored`` and ``released``, the springs' energy summed over the control
    steps where it rises and where it falls. :meth:`check` compares this ledger's total for the
    env's own model and drive with what the env charged.
    """

    def __init__(self, env: gym.Env, base_efficiency: float = BASE_EFFICIENCY):
        super().__init__(env)
        self.meters = {
            (model, drive): EnergyMeter(model, drive, base_efficiency)
            for model in ENERGY_MODELS
            for drive in BASE_DRIVES
        }
        self.totals: dict[str, float] = defaultdict(float)
        self._springs = np.zeros(4)

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        self.totals = defaultdict(float)
        self._springs = self._spring_energies()
        return out

    def step(self, action):
        out = self.env.step(action)
        core = cast("_RecordingEnv", self.env.unwrapped)
        for (model, drive), meter in self.meters.items():
            energy = meter(core.substep_force[0], core.substep_velocity[0], core.model.opt.timestep)
            self.totals[f"{model}_{drive}"] += float(energy.total)
            if model == "electrical":
                self.totals[f"masses_{drive}"] += float(energy.masses)
                self.totals[f"bases_{drive}"] += float(energy.bases)
                self.totals[f"copper_{drive}"] += float(energy.joule_loss)
        self.totals["charged_by_env"] += out[4]["energy"]
        springs = self._spring_energies()
        change = springs - self._springs
        self.totals["stored"] += float(np.maximum(change, 0.0).sum())
        self.totals["released"] += float(np.maximum(-change, 0.0).sum())
        self._springs = springs
        return out

    def check(self) -> None:
        """Raise ``RuntimeError`` unless the ledger's total for the env's own energy model and base
        drive equals what the env charged (``info["energy"]``) since the reset."""
        core = cast("_RecordingEnv", self.env.unwrapped)
        own = self.totals[f"{core.energy_model}_{core.base_drive}"]
        if not np.isclose(own, self.totals["charged_by_env"], rtol=1e-9, atol=1e-12):
            raise RuntimeError(f"the ledger charged {own} J where the env charged {self.totals['charged_by_env']} J")

    def _spring_energies(self) -> np.ndarray:
        """Each spring's stored energy, ``k (q_i - q_s,i - l_s)^2 / 2`` (J), from the state."""
        core = cast("_RecordingEnv", self.env.unwrapped)
        params, layout, qpos = core.params, core.layout, core.data.qpos
        if not params.has_springs:
            return np.zeros(4)
        base = qpos[layout.base_qpos] if layout.base_qpos.size else params.spring_base_home
        return analytic.spring_energy(qpos[layout.mass_qpos], base, params.spring_stiffness, params.spring_free_length)


def per_metre(totals: dict[str, float], distance: float) -> dict[str, float]:
    """A ledger's totals per metre of ``distance`` (J/m): every energy model and drive
    (``<model>_<drive>_per_m``), the electrical joules split into :data:`PARTS` per drive
    (``<part>_<drive>_per_m``), and the springs' store and release (``stored_per_m``,
    ``released_per_m``). The parts of a drive add up to its electrical energy."""
    out = {
        f"{model}_{drive}_per_m": totals[f"{model}_{drive}"] / distance
        for model in ENERGY_MODELS
        for drive in BASE_DRIVES
    }
    mass_copper = totals["copper_self_locking"]  # a self-locking drive leaves only the mass motors' copper loss
    for drive in BASE_DRIVES:
        copper = totals[f"copper_{drive}"]
        out[f"copper_{drive}_per_m"] = copper / distance
        out[f"mass_motion_{drive}_per_m"] = (totals[f"masses_{drive}"] - mass_copper) / distance
        out[f"base_drive_{drive}_per_m"] = (totals[f"bases_{drive}"] - (copper - mass_copper)) / distance
    out["stored_per_m"], out["released_per_m"] = totals["stored"] / distance, totals["released"] / distance
    return out
