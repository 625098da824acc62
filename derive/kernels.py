"""What each generated function computes, as data: inputs, outputs and their expressions.

A *model form* is a choice of Jacobian variant (A, B) and angular-velocity map (exact,
paper).  The platform's functions depend on the map only and the legs' on the variant (and,
for B, the map), so each is emitted once: ``platform_<map>`` and ``legs_<variant>[_<map>]``.
The leg model is not a form: every leg model is a set of point masses whose moments are
runtime parameters.
Every function works on one leg (joint positions ``b[i]``, ``gt[i]``) or on the platform;
the runtime sums the six legs.
"""
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from . import energy, kinematics, lagrange
from .symbols import (B, GT, LEG_PARAMETERS, P, PLATFORM_PARAMETERS, SIN_COS, X, Xd)

JACOBIANS = ("A", "B")
ANGULAR_VELOCITY_MAPS = tuple(kinematics.ANGULAR_VELOCITY_MAPS)
FORMS = tuple((j, w) for j in JACOBIANS for w in ANGULAR_VELOCITY_MAPS)

POSE_COORDINATES = tuple(P) + tuple(SIN_COS.values())
"""Layout of the pose vector q that every kernel takes: Px, Py, Pz, then sin and cos of
alpha, beta, gamma."""


def platform_module(angular_velocity):
    return f"platform_{angular_velocity}"


def leg_module(jacobian, angular_velocity):
    """Module of a form's leg kernels; variant A's legs do not use the map, so A shares one."""
    return f"legs_{jacobian}" if jacobian == "A" else f"legs_{jacobian}_{angular_velocity}"


@dataclass(eq=False)
class Kernel:
    """One generated function: ``name(*args)`` writes ``outputs`` into the caller's arrays.

    Each output is (targets, expression, op): the expression is stored (op "=") or added
    (op "+=") to every target, so a symmetric matrix costs one expression per pair.
    """
    name: str
    doc: str
    args: tuple
    outputs: list = field(default_factory=list)

    def set(self, target, expr, op="="):
        self.outputs.append(((target,), expr, op))

    def set_vector(self, target, exprs, op="="):
        for k, e in enumerate(exprs):
            self.set(f"{target}[{k}]", e, op)

    def set_row(self, target, row, exprs, op="="):
        for k, e in enumerate(exprs):
            self.set(f"{target}[{row}, {k}]", e, op)

    def set_matrix(self, target, M, op="="):
        for k in range(M.rows):
            self.set_row(target, k, M.row(k), op)

    def set_symmetric(self, target, M, op="="):
        for k in range(M.rows):
            for j in range(k, M.cols):
                targets = (f"{target}[{k}, {j}]",) + ((f"{target}[{j}, {k}]",) if j != k else ())
                self.outputs.append((targets, M[k, j], op))


# Where each symbol comes from in the generated code.
ARGUMENT_SOURCES = {
    "x": {s: f"x[{k}]" for k, s in enumerate(X)},
    "q": {s: f"q[{k}]" for k, s in enumerate(POSE_COORDINATES)},
    "xd": {s: f"xd[{k}]" for k, s in enumerate(Xd)},
    "b": {s: f"b[i, {k}]" for k, s in enumerate(B)},
    "gt": {s: f"gt[i, {k}]" for k, s in enumerate(GT)},
    "platform": {s: f"platform[{k}]" for k, s in enumerate(PLATFORM_PARAMETERS)},
    "leg": {s: f"leg[{k}]" for k, s in enumerate(LEG_PARAMETERS)},
}


def leg_quantities(jacobian, angular_velocity):
    """Leg i's length, Jacobian row, Jdot row, K, M, G, Coriolis vector c = V_m Xd and V_m."""
    E = kinematics.ANGULAR_VELOCITY_MAPS[angular_velocity]() if angular_velocity else None
    D = kinematics.top_joint_velocity_map(jacobian, E, GT)
    u = kinematics.leg_unit_vector(B, GT)
    J = kinematics.leg_jacobian_row(u, D)
    T = kinematics.top_joint(GT)
    K = energy.leg_kinetic_energy(B, D)
    through_T = lagrange.PointEnergy(lambda t, v: energy.leg_kinetic_energy_of_top_joint(B, t, v), T, D)
    G = lagrange.gravity_through_velocity_map(
        lambda t: energy.leg_potential_energy_of_top_joint(B, t), T, D)
    return {
        "l": kinematics.leg_length(B, GT), "J": J, "Jdot": lagrange.time_derivative(J),
        "K": K, "M": lagrange.mass_matrix(K), "G": G,
        "c": lagrange.coriolis_vector_through_point(through_T),
        "V": lagrange.coriolis_matrix_through_point(through_T),
    }


def platform_quantities(angular_velocity):
    """The platform's M, V_m Xd and G for one angular-velocity map."""
    E = kinematics.ANGULAR_VELOCITY_MAPS[angular_velocity]()
    K = energy.platform_kinetic_energy(E)
    M = lagrange.mass_matrix(K)
    return {"M": M, "c": lagrange.coriolis_vector(K), "V": lagrange.coriolis_matrix(M),
            "G": lagrange.gravity(energy.platform_potential_energy())}


@lru_cache(maxsize=None)
def platform_kernels(angular_velocity):
    """The platform's functions; they depend on the angular-velocity map only."""
    platform = platform_quantities(angular_velocity)
    terms = Kernel(
        "platform_terms",
        "Platform's M, V_m Xd and G: writes M (6x6), c (6), G (6).",
        ("q", "xd", "platform", "M", "c", "G"))
    terms.set_symmetric("M", platform["M"])
    terms.set_vector("c", platform["c"])
    terms.set_vector("G", platform["G"])

    coriolis = Kernel(
        "platform_coriolis_matrix",
        "Platform's V_m (Christoffel form): writes V (6x6).",
        ("q", "xd", "platform", "V"))
    coriolis.set_matrix("V", platform["V"])
    return (terms, coriolis)


@lru_cache(maxsize=None)
def leg_kernels(jacobian, angular_velocity):
    """One leg's functions (angular_velocity None for variant A, whose legs do not use it)."""
    leg = leg_quantities(jacobian, angular_velocity)
    terms = Kernel(
        "leg_terms",
        "Leg i: writes l[i], J[i, :]; adds its M, V_m Xd, G to M, c, G.",
        ("q", "xd", "b", "gt", "platform", "leg", "i", "l", "J", "M", "c", "G"))
    machine_terms = Kernel(
        "leg_machine_terms",
        "leg_terms and jdot_xd[i] = (Jdot Xd)_i, for the actuators (one CSE pass for all).",
        ("q", "xd", "b", "gt", "platform", "leg", "i", "l", "J", "jdot_xd", "M", "c", "G"))
    for kernel in (terms, machine_terms):
        kernel.set("l[i]", leg["l"])
        kernel.set_row("J", "i", leg["J"])
        kernel.set_symmetric("M", leg["M"], "+=")
        kernel.set_vector("c", leg["c"], "+=")
        kernel.set_vector("G", leg["G"], "+=")
    machine_terms.set("jdot_xd[i]", (leg["Jdot"] * Xd)[0, 0])

    coriolis = Kernel(
        "leg_coriolis_matrix",
        "Leg i's V_m (Christoffel form): adds it to V (6x6).",
        ("q", "xd", "b", "gt", "leg", "i", "V"))
    coriolis.set_matrix("V", leg["V"], "+=")

    jacobian = Kernel(
        "leg_jacobian",
        "Leg i's length and row of J: writes l[i], J[i, :].",
        ("q", "b", "gt", "i", "l", "J"))
    jacobian.set("l[i]", leg["l"])
    jacobian.set_row("J", "i", leg["J"])

    jacobian_dot = Kernel(
        "leg_jacobian_dot",
        "Leg i's row of dJ/dt along Xd: writes Jd[i, :].",
        ("q", "xd", "b", "gt", "i", "Jd"))
    jacobian_dot.set_row("Jd", "i", leg["Jdot"])
    return (terms, machine_terms, coriolis, jacobian, jacobian_dot)


def kinematics_kernels():
    """Functions shared by every form: the pose vector, leg lengths, potential energy."""
    pose = Kernel("pose_coordinates", "q = [Px, Py, Pz, sin/cos of alpha, beta, gamma] from x.",
                  ("x", "q"))
    values = list(P) + [f(a) for a in X[3:] for f in (sp.sin, sp.cos)]
    pose.set_vector("q", values)

    length = Kernel("leg_length", "Leg i's length: writes l[i] [6].", ("q", "b", "gt", "i", "l"))
    length.set("l[i]", kinematics.leg_length(B, GT))

    platform_potential = Kernel(
        "platform_potential_energy", "Potential energy of the platform: writes P[0] [31].",
        ("q", "platform", "P"))
    platform_potential.set("P[0]", energy.platform_potential_energy())

    leg_potential = Kernel(
        "leg_potential_energy", "Potential energy of leg i: adds it to P[0] [38].",
        ("q", "b", "gt", "platform", "leg", "i", "P"))
    leg_potential.set("P[0]", energy.leg_potential_energy_of_top_joint(B, kinematics.top_joint(GT)), "+=")
    return [pose, length, platform_potential, leg_potential]
