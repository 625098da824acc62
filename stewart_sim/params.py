"""Runtime parameters of the platform, its legs and its actuators (SI units)."""
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from . import paper
from .geometry import base_joint_angles_deg, joints_on_circle, platform_joint_angles_deg

LEG_MODELS = ("massless", "lumped", "two_mass")


def _number(unit, check="finite", doc=""):
    return field(metadata={"unit": unit, "check": check, "doc": doc})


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

    @classmethod
    def paper(cls):
        """Tables 1-4 of the paper; joints from the diameters and angles (MODEL 2)."""
        return cls(
            base_joints=joints_on_circle(paper.BASE_DIAMETER_M / 2,
                                         base_joint_angles_deg(paper.BASE_JOINT_SEPARATION_DEG)),
            platform_joints=joints_on_circle(paper.PLATFORM_DIAMETER_M / 2,
                                             platform_joint_angles_deg(paper.PLATFORM_JOINT_SEPARATION_DEG)),
            home_height=paper.HOME_HEIGHT_M,
            stroke=paper.STROKE_M,
            platform_mass=paper.PLATFORM_MASS_KG,
            platform_inertia=np.array(paper.PLATFORM_INERTIA_KGM2),
            lower_leg_mass=paper.LOWER_LEG_MASS_KG,
            upper_leg_mass=paper.UPPER_LEG_MASS_KG,
            lower_leg_length=paper.LOWER_LEG_LENGTH_M,
            upper_leg_length=paper.UPPER_LEG_LENGTH_M,
            g=paper.GRAVITY_M_S2,
            motor_resistance=paper.MOTOR_RESISTANCE_OHM,
            motor_inductance=paper.MOTOR_INDUCTANCE_H,
            back_emf_constant=paper.BACK_EMF_CONSTANT_V_PER_RPM * 60.0 / (2.0 * math.pi),
            torque_constant=paper.TORQUE_CONSTANT_NM_PER_A,
            gear_ratio=paper.GEAR_RATIO,
            motor_inertia=paper.MOTOR_INERTIA_KGM2,
            screw_inertia=paper.SCREW_INERTIA_KGM2,
            motor_damping=paper.MOTOR_DAMPING_NMS_PER_RAD,
            screw_damping=paper.SCREW_DAMPING_NMS_PER_RAD,
            screw_lead=paper.SCREW_LEAD_M,
        )

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            check = f.metadata["check"]
            shape = (6, 3) if check == "joints" else (3,) if f.name == "platform_inertia" else ()
            if isinstance(value, (bool, np.bool_, str)):
                raise ValueError(f"Params.{f.name} must be a number or array of numbers, got {value!r}")
            try:
                arr = np.array(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"Params.{f.name} must be a number or array of numbers, got {value!r}") from None
            if arr.shape != shape:
                raise ValueError(f"Params.{f.name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Params.{f.name} must be finite, got {value!r}")
            if check == "positive" and np.any(arr <= 0):
                raise ValueError(f"Params.{f.name} must be positive ({f.metadata['unit']}), got {value!r}")
            if check == "nonnegative" and np.any(arr < 0):
                raise ValueError(f"Params.{f.name} must not be negative ({f.metadata['unit']}), got {value!r}")
            if check == "joints":
                gaps = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=-1) + np.eye(6)
                if np.min(gaps) < 1e-6:
                    i, j = np.unravel_index(np.argmin(gaps), gaps.shape)
                    raise ValueError(f"Params.{f.name}: joints {i + 1} and {j + 1} coincide")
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
    def home_pose(self):
        """X0 = [0, 0, home_height, 0, 0, 0]."""
        return np.array([0.0, 0.0, self.home_height, 0.0, 0.0, 0.0])

    def platform_vector(self):
        """The platform parameters in the generated kernels' order (m_up, I_x, I_y, I_z, g)."""
        return np.array([self.platform_mass, *self.platform_inertia, self.g])

    def leg_point_masses(self, legs):
        """(mass kg, a m, c) of each point mass of a leg, at a + c l from B_i (MODEL 5)."""
        m1, m2, l1, l2 = self.lower_leg_mass, self.upper_leg_mass, self.lower_leg_length, self.upper_leg_length
        if legs == "massless":
            return []
        if legs == "lumped":
            total = m1 + m2
            if total == 0:
                return []
            return [(total, (m1 * l1 - m2 * l2) / (2 * total), m2 / total)]    # [33]
        if legs == "two_mass":
            return [(m1, l1 / 2, 0.0), (m2, -l2 / 2, 1.0)]
        raise ValueError(f"unknown leg model {legs!r}; allowed: {', '.join(LEG_MODELS)}")

    def leg_vector(self, legs):
        """The leg moments in the generated kernels' order (S0, S1, S2, Q0, Q1)."""
        masses = self.leg_point_masses(legs)
        return np.array([
            sum(m * a * a for m, a, _ in masses), sum(m * a * c for m, a, c in masses),
            sum(m * c * c for m, _, c in masses), sum(m * a for m, a, _ in masses),
            sum(m * c for m, _, c in masses)], dtype=float)

    def units(self):
        """{field: unit} of every parameter."""
        return {f.name: f.metadata["unit"] for f in dataclasses.fields(self)}
