"""DC motor and ball screw of each leg (derivation §7, [52]-[58]), their friction, and the electrical options."""

from __future__ import annotations

import math
from typing import NamedTuple

from ..core.checks import choice
from ..core.codes import Electrical
from ..core.compiled import njit
from ..core.errors import ArgumentError
from ..model.params import Params

__all__ = [
    "RK4_STABILITY_LIMIT",
    "ELECTRICAL",
    "electrical_code",
    "Actuator",
    "friction_force",
    "friction_slope_at",
]

RK4_STABILITY_LIMIT = 2.785
"""|lambda dt| at which RK4's stability region ends on the negative real axis."""

ELECTRICAL = {
    "dynamic": (
        Electrical.DYNAMIC,
        "the motor current is a state: L di/dt = V - R i - K_b w_m [57]",
    ),
    "static": (Electrical.STATIC, "the inductance is neglected: i = (V - K_b w_m) / R"),
}
"""The electrical options by name: (the code compiled code takes, what it means)."""


def electrical_code(name: str) -> Electrical:
    """The code of an electrical option, as compiled code takes it."""
    return ELECTRICAL[choice("electrical", name, ELECTRICAL)][0]


class Actuator(NamedTuple):
    """The constants of [53]-[58] for one leg, computed from Params (all legs are alike).

    A NamedTuple of floats, so that compiled code takes it as it is (machine_core)."""

    M_a: float  # kg m  : 2 pi/(n p) (J_s + n^2 J_m)   [53]
    N_a: float  # kg m/s: 2 pi/(n p) (b_s + n^2 b_m)   [54]
    K_a: float  # m     : p / (2 pi n)                 [55]
    K_t: float  # N m/A                                [56]
    R: float  # ohm                                  [57]
    L: float  # H
    K_b: float  # V s/rad
    motor_speed_per_leg_speed: float  # rad/m: w_m = (2 pi n / p) ldot [58]
    F_c: float  # N   : Coulomb (dry) friction along the leg (ours; friction_force)
    F_s: float  # N   : Stribeck breakaway force at rest, beyond F_c
    v_s: float  # m/s : Stribeck velocity
    v_eps: float  # m/s: smoothing velocity of the regularized sign tanh(v / v_eps)

    @classmethod
    def from_params(cls, p: Params) -> Actuator:
        n, lead = p.gear_ratio, p.screw_lead
        try:
            actuator = cls(
                M_a=2 * math.pi / (n * lead) * (p.screw_inertia + n**2 * p.motor_inertia),
                N_a=2 * math.pi / (n * lead) * (p.screw_damping + n**2 * p.motor_damping),
                K_a=lead / (2 * math.pi * n),
                K_t=p.torque_constant,
                R=p.motor_resistance,
                L=p.motor_inductance,
                K_b=p.back_emf_constant,
                motor_speed_per_leg_speed=2 * math.pi * n / lead,
                F_c=p.coulomb_friction,
                F_s=p.stribeck_friction,
                v_s=p.stribeck_velocity,
                v_eps=p.friction_smoothing_velocity,
            )
        except (OverflowError, ZeroDivisionError):
            actuator = None
        if (
            actuator is None
            or not all(math.isfinite(v) for v in actuator)
            or not actuator.K_a > 0
            or not actuator.motor_speed_per_leg_speed > 0
        ):
            raise ArgumentError(
                "Params.gear_ratio",
                f"Params.gear_ratio = {n:g} and screw_lead = {lead:g} m (with the "
                "inertias and dampings) give actuator constants out of the range of floats",
            )
        return actuator

    @property
    def reflected_mass(self) -> float:
        """M_a / K_a, kg: motor and screw inertia seen at the leg."""
        return self.M_a / self.K_a

    @property
    def reflected_damping(self) -> float:
        """N_a / K_a, N s/m."""
        return self.N_a / self.K_a

    @property
    def back_emf_damping(self) -> float:
        """N s/m of the back-emf through the resistance, with the inductance neglected."""
        return self.K_t * self.K_b * self.motor_speed_per_leg_speed / (self.R * self.K_a)

    @property
    def electrical_pole(self) -> float:
        """-R/L, 1/s."""
        return -self.R / self.L

    @property
    def mechanical_pole(self) -> float:
        """1/s of one unloaded leg with the inductance neglected (the fastest mechanical mode)."""
        return -(self.reflected_damping + self.back_emf_damping) / self.reflected_mass

    @property
    def has_friction(self) -> bool:
        """True if the legs have Coulomb or Stribeck friction (F_c + F_s > 0)."""
        return self.F_c > 0.0 or self.F_s > 0.0

    @property
    def friction_slope(self) -> float:
        """-dF_f/dv at v = 0, N s/m: (F_c + F_s)/v_eps, the steepest (dissipative) slope of the
        regularized friction, a viscous damping near rest."""
        return (self.F_c + self.F_s) / self.v_eps

    @property
    def friction_pole(self) -> float:
        """-(F_c + F_s)/(v_eps M_a/K_a), 1/s: the friction's slope at rest on the reflected mass
        (0 without friction)."""
        return -self.friction_slope / self.reflected_mass if self.has_friction else 0.0

    def fastest_pole(self, electrical: str) -> float:
        """The pole, 1/s, that bounds the RK4 step of the electrical option (derivation §7).

        Without friction: "dynamic" the electrical pole -R/L, "static" the unloaded leg's
        mechanical pole.  With friction, the unloaded leg at rest, its friction linearized
        (slope s = (F_c + F_s)/v_eps): "static", -(N_a/K_a + back-emf damping + s)/(M_a/K_a);
        "dynamic", the eigenvalue of largest modulus of the leg's 2x2 system in (ldot, i),
            m ldd = (K_t/K_a) i - (N_a/K_a + s) ld,   L di/dt = -R i - K_b (2 pi n/p) ld,
        or -R/L if that is larger (complex eigenvalues count by their modulus)."""
        dynamic = electrical_code(electrical) == Electrical.DYNAMIC
        if not self.has_friction:
            return self.electrical_pole if dynamic else self.mechanical_pole
        m, s = self.reflected_mass, self.friction_slope
        if not dynamic:
            return self.mechanical_pole - s / m
        a, b = (self.reflected_damping + s) / m, self.R / self.L
        coupling = self.K_t / self.K_a * self.K_b * self.motor_speed_per_leg_speed / (m * self.L)
        half, det = 0.5 * (a + b), a * b + coupling
        disc = half * half - det
        size = half + math.sqrt(disc) if disc >= 0 else math.sqrt(det)
        return -max(size, b)

    def max_step(self, electrical: str) -> float:
        """Largest RK4 step, s, that is stable for the fastest pole of the electrical option
        (``fastest_pole``: with friction, its slope at rest included)."""
        return RK4_STABILITY_LIMIT / abs(self.fastest_pole(electrical))


@njit()
def friction_force(act, v):
    """The friction force on a leg moving at v = ldot (m/s), N along the leg (derivation §7):
        F_f(v) = -(F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_eps),
    a regularized sign: smooth, so that fixed-step RK4 keeps its order through v = 0, and
    linear near rest with the slope -(F_c + F_s)/v_eps, a viscous damping that bounds the step
    (``Actuator.fastest_pole``).  Callers skip it when F_c = F_s = 0 (``act.F_c > 0 or act.F_s > 0``)."""
    r = v / act.v_s
    return -(act.F_c + act.F_s * math.exp(-r * r)) * math.tanh(v / act.v_eps)


@njit()
def friction_slope_at(act, v):
    """dF_f/dv (N s/m) at v = ldot (m/s), of ``friction_force``:
        -(F_c + F_s e) (1 - tanh^2(v/v_eps))/v_eps + 2 F_s (v/v_s^2) e tanh(v/v_eps),  e = exp(-(v/v_s)^2);
    the second term (the Stribeck force fading with speed) is 0 where e underflows."""
    r = v / act.v_s
    e = math.exp(-r * r)
    t = math.tanh(v / act.v_eps)
    slope = -(act.F_c + act.F_s * e) * (1.0 - t * t) / act.v_eps
    if e > 0.0 and act.F_s > 0.0:
        slope += 2.0 * act.F_s * (r / act.v_s) * e * t
    return slope
