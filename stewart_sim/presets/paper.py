"""Everything that comes from the paper, in one place: each number of its tables once, with
its unit; the parameters built from them; its three experiments and its two simulations; its
Table 5 and the reading of w (derivation §2, §9, §12).

Bingul & Karahan, "Dynamic Modeling and Simulation of Stewart Platform" (2012).
Tables 1-2 (printed joint coordinates, truncated to 0.1 mm) and Table 5 (costs) are kept for
checking and reporting.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from ..core.errors import ArgumentError
from ..model.geometry import circular_layout
from ..model.params import Params
from ..motion.trajectories import SumOfSines, Term

__all__ = [
    "params",
    "experiment",
    "EXPERIMENTS",
    "SIMULATIONS",
    "COMPARED",
    "DEFAULT_OMEGA",
    "OMEGA_NOTE",
    "DURATION_S",
    "HOME_POSE",
    "TABLE5_COST_MM",
    "TABLE1_PLATFORM_JOINTS_M",
    "TABLE2_BASE_JOINTS_M",
    "table5_columns",
]

# Geometry (Table 3, Figure 1).  Table 3 calls the first two radii; they are diameters
# (derivation §2, §12): the joints of Tables 1-2 lie at half of these values.
BASE_DIAMETER_M = 0.29326616983
PLATFORM_DIAMETER_M = 0.18867975191
BASE_JOINT_SEPARATION_DEG = 16.41456206  # theta_b, between B1-B2, B3-B4, B5-B6
PLATFORM_JOINT_SEPARATION_DEG = 25.68141134  # theta_p, between T2-T3, T4-T5, T6-T1
HOME_HEIGHT_M = 0.25  # Pz of the home pose (Figure 1)
HOME_LEG_LENGTH_M = 0.26718  # every leg at home (derivation §2)
STROKE_M = 0.025  # +-25 mm about home: the references and the legs' travel (Section 4.1)

# Masses (Table 3).
PLATFORM_MASS_KG = 1.1324  # m_up
PLATFORM_INERTIA_KGM2 = (0.0025, 0.0025, 0.005)  # I_mf diagonal, about the centre of mass
LOWER_LEG_MASS_KG = 0.4279  # m1, fixed to the base joint
UPPER_LEG_MASS_KG = 0.1228  # m2, sliding, joined to the platform
LOWER_LEG_LENGTH_M = 0.22  # l1
UPPER_LEG_LENGTH_M = 0.05  # l2
GRAVITY_M_S2 = 9.81

# Motor and ball screw (Table 4).
MOTOR_RESISTANCE_OHM = 7.10
MOTOR_INDUCTANCE_H = 265e-6
BACK_EMF_CONSTANT_V_PER_RPM = 2.730e-3  # = 0.02607 V s/rad (derivation §7, Units)
TORQUE_CONSTANT_NM_PER_A = 26.10e-3
GEAR_RATIO = 1.0  # n, rad/rad
MOTOR_INERTIA_KGM2 = 0.58e-6  # J_m
SCREW_INERTIA_KGM2 = 0.002091e-3  # J_s
MOTOR_DAMPING_NMS_PER_RAD = 0.0016430e-3  # b_m
SCREW_DAMPING_NMS_PER_RAD = 0.11796e-3  # b_s
SCREW_LEAD_M = 0.001  # p, metres per revolution

# Tables 1-2 as printed (metres, rounded to 0.1 mm): columns are joints 1-6, rows x, y, z.
TABLE1_PLATFORM_JOINTS_M = np.array(
    [
        [0.0641, 0.0641, 0.0278, -0.0919, -0.0919, 0.0278],
        [-0.0691, 0.0691, 0.0901, 0.0209, -0.0209, -0.0901],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
).T
"""Table 1 as printed, the platform joints GT_i (6, 3), m, row i = joint i+1 (for checking)."""
TABLE2_BASE_JOINTS_M = np.array(
    [
        [0.1451, 0.1451, -0.0544, -0.0906, -0.0906, -0.0544],
        [-0.0209, 0.0209, 0.1361, 0.1152, -0.1152, -0.1361],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
).T
"""Table 2 as printed, the base joints B_i (6, 3), m, row i = joint i+1 (for checking)."""

# Table 5: cost E [70] in mm, simulation against the robot: {experiment: {simulation: E}}.
TABLE5_COST_MM = {
    1: {"Sim-A": 4.4337, "Sim-B": 5.0121},
    2: {"Sim-A": 4.5389, "Sim-B": 4.5877},
    3: {"Sim-A": 3.6470, "Sim-B": 3.3697},
}
"""Table 5, the cost E [70] in mm of each simulation against the robot, as
{experiment: {simulation: E}}."""


def params() -> Params:
    """The paper's machine: Params of Tables 1-4, the joints from the diameters and angles
    (derivation §2).

    Table 3 calls the first two numbers radii; they are diameters (derivation §2, §12).  The
    back-emf constant is converted from V/rpm to V s/rad (derivation §7), and the legs' end
    stops are at +-``STROKE_M`` about home.  The fields that are ours (end stops, joint angle
    limit, friction) keep their defaults.

    Returns
    -------
    Params
    """
    base, platform = circular_layout(
        BASE_DIAMETER_M / 2,
        PLATFORM_DIAMETER_M / 2,
        BASE_JOINT_SEPARATION_DEG,
        PLATFORM_JOINT_SEPARATION_DEG,
    )
    return Params(
        base_joints=base,
        platform_joints=platform,
        home_height=HOME_HEIGHT_M,
        stroke=STROKE_M,
        platform_mass=PLATFORM_MASS_KG,
        platform_inertia=np.array(PLATFORM_INERTIA_KGM2),
        lower_leg_mass=LOWER_LEG_MASS_KG,
        upper_leg_mass=UPPER_LEG_MASS_KG,
        lower_leg_length=LOWER_LEG_LENGTH_M,
        upper_leg_length=UPPER_LEG_LENGTH_M,
        g=GRAVITY_M_S2,
        motor_resistance=MOTOR_RESISTANCE_OHM,
        motor_inductance=MOTOR_INDUCTANCE_H,
        back_emf_constant=BACK_EMF_CONSTANT_V_PER_RPM * 60.0 / (2.0 * math.pi),
        torque_constant=TORQUE_CONSTANT_NM_PER_A,
        gear_ratio=GEAR_RATIO,
        motor_inertia=MOTOR_INERTIA_KGM2,
        screw_inertia=SCREW_INERTIA_KGM2,
        motor_damping=MOTOR_DAMPING_NMS_PER_RAD,
        screw_damping=SCREW_DAMPING_NMS_PER_RAD,
        screw_lead=SCREW_LEAD_M,
        leg_travel=STROKE_M,
    )


# -- the experiments (Section 4, [67]-[69]) ------------------------------------------------
DEFAULT_OMEGA = math.pi
"""w in rad/s (the printed w = 1 lost a pi, derivation §9)."""
OMEGA_NOTE = (
    "omega in rad/s; default pi, the reading of derivation §9 (the paper prints 1, a pi lost)"
)
"""The note on w, for reports and command-line help."""
DURATION_S = 2.0
"""Every experiment starts at rest at home and lasts 2 s."""

HOME_POSE = (0.0, 0.0, HOME_HEIGHT_M, 0.0, 0.0, 0.0)
"""The home pose X0 (m, rad) about which the experiments move."""

EXPERIMENTS = {
    1: SumOfSines(
        "1-EXP(z)",
        (Term.in_mm_deg("z", 10.0, "sin", 1),),  # [67]
        omega=DEFAULT_OMEGA,
        offset=HOME_POSE,
    ),
    2: SumOfSines(
        "2-EXP(x,y,z,a,b,g)",
        (  # [68]
            Term.in_mm_deg("x", 5.0, "sin", 1),
            Term.in_mm_deg("y", 5.0, "cos", 1),
            Term.in_mm_deg("z", 1.0, "sin", 1),
            Term.in_mm_deg("alpha", 10.0, "cos", 2),
            Term.in_mm_deg("beta", 10.0, "sin", 2),
            Term.in_mm_deg("gamma", 10.0, "cos", 2),
        ),
        omega=DEFAULT_OMEGA,
        offset=HOME_POSE,
    ),
    3: SumOfSines(
        "3-EXP(x,y,z,a,b,g)",
        (  # [69]
            Term.in_mm_deg("x", 10.0, "sin", 2),
            Term.in_mm_deg("y", 10.0, "cos", 3),
            Term.in_mm_deg("z", 3.0, "sin", 1),
            Term.in_mm_deg("alpha", 5.0, "cos", 4),
            Term.in_mm_deg("beta", 5.0, "sin", 5),
            Term.in_mm_deg("gamma", 5.0, "cos", 3),
        ),
        omega=DEFAULT_OMEGA,
        offset=HOME_POSE,
    ),
}
"""The trajectories of the experiments about the home pose, their amplitudes given in the
paper's mm and degrees (``Term.in_mm_deg``; derivation §9);
``dataclasses.replace(EXPERIMENTS[n], omega=w)`` for another w."""


def experiment(
    number: int, omega: float = DEFAULT_OMEGA, home: ArrayLike | None = None
) -> SumOfSines:
    """One of the paper's experiments, at a given w and about a given pose.

    Parameters
    ----------
    number : {1, 2, 3}
        The experiment ([67], [68], [69]).
    omega : float, optional
        w, rad/s (default ``DEFAULT_OMEGA``, pi).
    home : array_like, shape (6,), optional
        The pose the terms are added to, m and rad (default the paper's home pose,
        ``HOME_POSE``).

    Returns
    -------
    SumOfSines

    Raises
    ------
    ArgumentError
        Naming ``number`` for an unknown experiment; naming the SumOfSines field for a bad
        ``omega`` or ``home``.
    """
    if number not in EXPERIMENTS:
        raise ArgumentError(
            "number", f"unknown experiment {number!r}; allowed: {', '.join(map(str, EXPERIMENTS))}"
        )
    return dataclasses.replace(
        EXPERIMENTS[number],
        omega=omega,
        offset=HOME_POSE if home is None else tuple(np.asarray(home, dtype=float).tolist()),
    )


SIMULATIONS = {
    "Sim-A": ("A", "paper"),  # the paper's two models use its angular-velocity map [19]
    "Sim-B": ("B", "paper"),
    "exact": ("A", "exact"),  # with the exact map, variants A and B are one model
}
"""The simulations of each experiment, name -> (jacobian, angular_velocity)."""
COMPARED = ("Sim-A", "Sim-B")
"""The simulations whose costs the paper's Table 5 gives."""


def table5_columns() -> dict[str, dict[int, float]]:
    """The paper's Table 5 as columns, for ``format_cost_table``.

    Returns
    -------
    dict of str to dict of int to float
        {column header: {experiment: E mm}}, one column per simulation of ``COMPARED``.
    """
    return {
        f"paper T5: {name} vs robot": {n: costs[name] for n, costs in TABLE5_COST_MM.items()}
        for name in COMPARED
    }
