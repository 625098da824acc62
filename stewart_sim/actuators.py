"""DC motor and ball screw of each leg (derivation §7, [52]-[58]), and the electrical options."""
import math
from typing import NamedTuple

RK4_STABILITY_LIMIT = 2.785
"""|lambda dt| at which RK4's stability region ends on the negative real axis."""

ELECTRICAL = {
    "dynamic": "the motor current is a state: L di/dt = V - R i - K_b w_m [57]",
    "static": "the inductance is neglected: i = (V - K_b w_m) / R",
}
"""The electrical options by name; the compiled machine takes the index of the name here."""


def electrical_index(name):
    """The index of an electrical option, as compiled code takes it."""
    if not isinstance(name, str) or name not in ELECTRICAL:
        raise ValueError(f"unknown electrical {name!r}; allowed: {', '.join(ELECTRICAL)}")
    return tuple(ELECTRICAL).index(name)


DYNAMIC, STATIC = electrical_index("dynamic"), electrical_index("static")


class Actuator(NamedTuple):
    """The constants of [53]-[58] for one leg, computed from Params (all legs are alike).

    A NamedTuple of floats, so that compiled code takes it as it is (machine_core)."""
    M_a: float   # kg m  : 2 pi/(n p) (J_s + n^2 J_m)   [53]
    N_a: float   # kg m/s: 2 pi/(n p) (b_s + n^2 b_m)   [54]
    K_a: float   # m     : p / (2 pi n)                 [55]
    K_t: float   # N m/A                                [56]
    R: float     # ohm                                  [57]
    L: float     # H
    K_b: float   # V s/rad
    motor_speed_per_leg_speed: float   # rad/m: w_m = (2 pi n / p) ldot [58]

    @classmethod
    def from_params(cls, p) -> "Actuator":
        n, lead = p.gear_ratio, p.screw_lead
        try:
            actuator = cls(
                M_a=2 * math.pi / (n * lead) * (p.screw_inertia + n**2 * p.motor_inertia),
                N_a=2 * math.pi / (n * lead) * (p.screw_damping + n**2 * p.motor_damping),
                K_a=lead / (2 * math.pi * n),
                K_t=p.torque_constant, R=p.motor_resistance, L=p.motor_inductance, K_b=p.back_emf_constant,
                motor_speed_per_leg_speed=2 * math.pi * n / lead,
            )
        except (OverflowError, ZeroDivisionError):
            actuator = None
        if actuator is None or not all(math.isfinite(v) for v in actuator) or not actuator.K_a > 0 \
                or not actuator.motor_speed_per_leg_speed > 0:
            raise ValueError(f"Params.gear_ratio = {n:g} and screw_lead = {lead:g} m (with the inertias and dampings) "
                             "give actuator constants out of the range of floats")
        return actuator

    @property
    def reflected_mass(self):
        """M_a / K_a, kg: motor and screw inertia seen at the leg."""
        return self.M_a / self.K_a

    @property
    def reflected_damping(self):
        """N_a / K_a, N s/m."""
        return self.N_a / self.K_a

    @property
    def back_emf_damping(self):
        """N s/m of the back-emf through the resistance, with the inductance neglected."""
        return self.K_t * self.K_b * self.motor_speed_per_leg_speed / (self.R * self.K_a)

    @property
    def electrical_pole(self):
        """-R/L, 1/s."""
        return -self.R / self.L

    @property
    def mechanical_pole(self):
        """1/s of one unloaded leg with the inductance neglected (the fastest mechanical mode)."""
        return -(self.reflected_damping + self.back_emf_damping) / self.reflected_mass

    def max_step(self, electrical):
        """Largest RK4 step, s, that is stable for the fastest pole of the electrical option."""
        pole = self.electrical_pole if electrical_index(electrical) == DYNAMIC else self.mechanical_pole
        return RK4_STABILITY_LIMIT / abs(pole)
