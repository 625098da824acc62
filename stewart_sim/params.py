"""Runtime parameters of the platform, its legs and its actuators (SI units)."""
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .checks import real_array
from .generated_code import LEG_PARAMETERS, PLATFORM_PARAMETERS, choice
from .legs import LEG_MODELS, MOMENTS


_PLATFORM_VALUES = {
    "m_up": lambda p: p.platform_mass,
    "I_x": lambda p: p.platform_inertia[0],
    "I_y": lambda p: p.platform_inertia[1],
    "I_z": lambda p: p.platform_inertia[2],
    "g": lambda p: p.g,
}
"""Each parameter that the generated platform kernels take (PLATFORM_PARAMETERS), by its name."""


def _number(unit, check="finite", doc="", **default):
    return field(metadata={"unit": unit, "check": check, "doc": doc}, **default)


@dataclass(frozen=True, eq=False)
class Params:
    """Every number of the model, in SI units (the unit of each field is in its metadata).

    Frozen: change a value with ``dataclasses.replace(p, platform_mass=1.5)``.  Validated
    on construction: a bad value is a ``ValueError`` that names the field.
    """
    base_joints: np.ndarray = _number("m", "joints", "(6, 3) B_i in {B}, row i = joint i+1")
    platform_joints: np.ndarray = _number("m", "joints", "(6, 3) GT_i in {T}, row i = joint i+1")
    home_height: float = _number("m", "positive", "Pz of the home pose")
    stroke: float = _number("m", "positive", "reference leg lengths limited to +-stroke about home")
    platform_mass: float = _number("kg", "positive", "m_up")
    platform_inertia: np.ndarray = _number("kg m^2", "positive", "(3,) principal inertia I_mf about the centre of mass")
    lower_leg_mass: float = _number("kg", "nonnegative", "m1, fixed to the base joint")
    upper_leg_mass: float = _number("kg", "nonnegative", "m2, sliding, joined to the platform")
    lower_leg_length: float = _number("m", "positive", "l1")
    upper_leg_length: float = _number("m", "positive", "l2")
    g: float = _number("m/s^2", "nonnegative", "gravity along -z")
    motor_resistance: float = _number("ohm", "positive", "R")
    motor_inductance: float = _number("H", "positive", "L")
    back_emf_constant: float = _number("V s/rad", "positive", "K_b")
    torque_constant: float = _number("N m/A", "positive", "K_t")
    gear_ratio: float = _number("rad/rad", "positive", "n")
    motor_inertia: float = _number("kg m^2", "nonnegative", "J_m")
    screw_inertia: float = _number("kg m^2", "nonnegative", "J_s")
    motor_damping: float = _number("N m s/rad", "nonnegative", "b_m")
    screw_damping: float = _number("N m s/rad", "nonnegative", "b_s")
    screw_lead: float = _number("m", "positive", "p, travel per screw revolution")
    leg_travel: float = _number("m", "positive", "end stops of every leg at +-leg_travel about its home length")
    end_stop_stiffness: float = _number("N/m", "positive", "spring of an end stop (ours, not the paper's)",
                                        default=1e7)
    end_stop_damping: float = _number("N s/m", "nonnegative", "damper of an end stop while pressed (ours)",
                                      default=5e4)
    joint_angle_limit: float = _number("rad", "angle", "largest angle of a leg from the normal of its base joint "
                                       "and from that of its platform joint (the passive joints); pi: none",
                                       default=math.pi)
    coulomb_friction: float = _number("N", "nonnegative", "F_c, the ball screw's and motor's dry friction along each "
                                      "leg, opposing its rate (ours, not the paper's; derivation §7)", default=0.0)
    stribeck_friction: float = _number("N", "nonnegative", "F_s, the breakaway force at rest beyond F_c, fading as "
                                       "exp(-(v/stribeck_velocity)^2) (ours)", default=0.0)
    stribeck_velocity: float = _number("m/s", "positive", "v_s, the leg rate over which the Stribeck force fades",
                                       default=1e-3)
    friction_smoothing_velocity: float = _number("m/s", "positive", "v_eps of the friction's regularized sign "
                                                 "tanh(v/v_eps); its slope (F_c + F_s)/v_eps bounds the RK4 step",
                                                 default=1e-4)

    @classmethod
    def paper(cls) -> "Params":
        """Tables 1-4 of the paper; joints from the diameters and angles (derivation §2)."""
        from . import paper
        return paper.params()

    @classmethod
    def circular(cls, base_radius: float, platform_radius: float, base_separation_deg: float,
                 platform_separation_deg: float, home_height: float, platform_mass: float,
                 platform_inertia, **overrides) -> "Params":
        """A platform of the usual circular layout (geometry.circular_layout): joints on a base
        circle and a platform circle (radii in m), in pairs theta_b and theta_p apart (degrees),
        leg i from B_i to T_i, with B1-B2 about 0 deg and T6-T1 about 300 deg.  The payload's mass
        (kg) and principal inertia (3,) kg m^2 about its centre; every other field (legs, motors,
        stroke, leg_travel, ...) is the paper's unless given in ``overrides``."""
        from .checks import real_number
        from .geometry import circular_layout
        values = {}
        for name, value in (("base_radius", base_radius), ("platform_radius", platform_radius),
                            ("base_separation_deg", base_separation_deg),
                            ("platform_separation_deg", platform_separation_deg)):
            values[name] = real_number(f"Params.circular: {name}", value)
            if not (math.isfinite(values[name]) and values[name] >= 0) or (values[name] == 0 and "radius" in name):
                raise ValueError(f"Params.circular: {name} must be a positive finite number, got {value!r}")
        for name in ("base_separation_deg", "platform_separation_deg"):
            if not values[name] < 120:
                raise ValueError(f"Params.circular: {name} must be under 120 deg (the pairs would overlap), "
                                 f"got {values[name]!r}")
        base, platform = circular_layout(values["base_radius"], values["platform_radius"],
                                         values["base_separation_deg"], values["platform_separation_deg"])
        return dataclasses.replace(cls.paper(), base_joints=base, platform_joints=platform, home_height=home_height,
                                   platform_mass=platform_mass, platform_inertia=platform_inertia, **overrides)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            check = f.metadata["check"]
            shape = (6, 3) if check == "joints" else (3,) if f.name == "platform_inertia" else ()
            if isinstance(value, (bool, np.bool_, str)):
                raise ValueError(f"Params.{f.name} must be a number or array of numbers, got {value!r}")
            with np.errstate(over="ignore"):
                arr = np.array(real_array(f"Params.{f.name}", value))
            if arr.shape != shape:
                raise ValueError(f"Params.{f.name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Params.{f.name} must be finite, got {value!r}")
            if check == "positive" and np.any(arr <= 0):
                raise ValueError(f"Params.{f.name} must be positive ({f.metadata['unit']}), got {value!r}")
            if check == "nonnegative" and np.any(arr < 0):
                raise ValueError(f"Params.{f.name} must not be negative ({f.metadata['unit']}), got {value!r}")
            if check == "angle" and not 0 < arr <= math.pi:
                raise ValueError(f"Params.{f.name} must be in (0, pi] rad, got {value!r}")
            if check == "joints":
                gaps = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=-1) + np.eye(6)
                if np.min(gaps) < 1e-6:
                    i, j = np.unravel_index(np.argmin(gaps), gaps.shape)
                    raise ValueError(f"Params.{f.name}: joints {i + 1} and {j + 1} coincide")
                spread = np.linalg.svd(arr - arr.mean(axis=0), compute_uv=False)
                if spread[1] < 1e-6 * spread[0]:
                    raise ValueError(f"Params.{f.name}: the six joints lie on one line (the platform could "
                                     "turn about it freely: every pose is singular)")
            if shape:
                arr.setflags(write=False)
                object.__setattr__(self, f.name, arr)
            else:
                object.__setattr__(self, f.name, float(arr))

    def _key(self):
        return tuple(np.asarray(getattr(self, f.name)).tobytes() for f in dataclasses.fields(self))

    def __eq__(self, other):
        return isinstance(other, Params) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    @property
    def home_pose(self) -> np.ndarray:
        """X0 = [0, 0, home_height, 0, 0, 0]."""
        return np.array([0.0, 0.0, self.home_height, 0.0, 0.0, 0.0])

    def platform_vector(self) -> np.ndarray:
        """The platform parameters in the order of the generated PLATFORM_PARAMETERS, by name."""
        return np.array([_PLATFORM_VALUES[name](self) for name in PLATFORM_PARAMETERS])

    def leg_point_masses(self, legs: str) -> tuple:
        """The point masses (mass kg, a m, c) of a leg model, at a + c l from B_i (derivation §11)."""
        return LEG_MODELS[choice("legs", legs, LEG_MODELS)](self)

    def leg_vector(self, legs: str) -> np.ndarray:
        """The leg moments in the order of the generated LEG_PARAMETERS, by name."""
        masses = self.leg_point_masses(legs)
        return np.array([MOMENTS[name](masses) for name in LEG_PARAMETERS], dtype=float)

    def units(self) -> dict:
        """{field: unit} of every parameter."""
        return {f.name: f.metadata["unit"] for f in dataclasses.fields(self)}
