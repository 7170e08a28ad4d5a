"""Physical parameters of a rolling robot, in SI units.

The values live in the MJCF files under ``envs_assets/`` (converted there from the report's mm);
:func:`rollbot_gym.model.robots.robot_params` reads them back from a compiled model, so the files stay
the one source of the defaults.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RobotParams:
    """Parameters of one robot, SI units (m, kg, N/m, m/s^2).

    ``spring_stiffness`` is 0 on the nominal robot; ``spring_base_mass`` is 0 unless the spring
    bases move (VSS robot).
    """

    robot: str
    shell_radius: float
    shell_mass: float
    shell_inertia: float  # about the centre, 2/3 M R^2 for the thin shell (Table 4.1)
    mass: float  # each of the four moving masses
    mass_home: float  # q_init (Table 4.2)
    spring_stiffness: float = 0.0  # k (eq. 3.19)
    spring_free_length: float = 0.0  # l_s
    spring_base_home: float = 0.0  # q_s (fixed on the spring robot, home on the VSS robot)
    spring_base_mass: float = 0.0  # m_s (eq. 3.22)
    friction: float = 0.0  # sliding friction coefficient of the shell-floor contact
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)

    @property
    def has_springs(self) -> bool:
        return self.robot in ("spring", "vss")

    @property
    def moving_spring_bases(self) -> bool:
        return self.robot == "vss"

    @property
    def total_mass(self) -> float:
        return self.shell_mass + 4 * self.mass + 4 * self.spring_base_mass
