"""Compiled evaluation of the mechanical model: sums the generated per-leg kernels.

Every function here is numba-compiled and allocation-free, except ``new_data`` and
``rk4_mechanical`` (which allocates its data once before its loop).  As in Pinocchio and
MuJoCo, the model's constants travel as one record (``CompiledModel``, what ``Model.compiled``
holds) and the arrays the kernels write as another (``Data``, scratch), so a new parameter or
output touches those records, not every signature.  Each function
unpacks a record once, at its top: every access to an array in a record costs a reference
count, which, repeated in the inner loops, cost 30 % of a step.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ..core.codes import Status
from ..core.compiled import chosen_when_compiled, is_none, njit
from .callbacks import kernels_of
from .kernels import POSE_COORDINATES, dispatch, kinematics

__all__ = [
    "POSE_SIZE",
    "copy_into",
    "CompiledModel",
    "Flexures",
    "ComExact",
    "ComPaper",
    "add_com_terms",
    "add_com_coriolis_matrix",
    "add_com_energy",
    "add_flexure_gravity",
    "add_flexure_energy",
    "Data",
    "new_data",
    "mechanical_terms",
    "machine_terms",
    "leg_lengths_along",
    "jacobian_into",
    "jacobian_dot_into",
    "coriolis_matrix_into",
    "potential_energy",
    "cholesky_solve",
    "forward_dynamics_into",
    "all_finite",
    "in_reach",
    "terms_at",
    "jacobian_at",
    "jacobian_dot_at",
    "coriolis_matrix_at",
    "potential_energy_at",
    "forward_dynamics_at",
    "rk4_mechanical",
    "solve_linear",
    "FK_MAX_ITERATIONS",
    "FK_TOLERANCE_M",
    "FK_TOLERANCE",
    "FK_MAX_STEP",
    "forward_kinematics_into",
    "forward_kinematics_along",
]

POSE_SIZE = len(POSE_COORDINATES)
"""The length of the pose vector q the generated kernels read (9, P then sin/cos of each angle)."""
LANE_SCRATCH_SIZE = dispatch.LANE_SCRATCH_SIZE
"""The length of the scratch a legs kernel takes (the six legs side by side)."""


class CompiledModel(NamedTuple):
    """The constants of one model as compiled code takes them (Pinocchio's ``Model``).

    Parameters
    ----------
    form : numpy.ndarray of int64
        The kernels of (jacobian, angular_velocity): their addresses, one per field of the
        generated ``Kernels`` (``callbacks.form_kernels``, ``Model.compiled_with``); compiled
        code calls ``callbacks.kernels_of(form).legs_terms(...)``.
    base_joints : numpy.ndarray, shape (6, 3)
        B_i in {B}, m.
    platform_joints : numpy.ndarray, shape (6, 3)
        GT_i in {T}, m.
    platform : numpy.ndarray
        The generated ``PLATFORM_PARAMETERS`` (``Params.platform_vector``).
    leg : numpy.ndarray
        The generated ``LEG_PARAMETERS``: the leg model's moments (``Params.leg_vector``).
    flexures : Flexures or None
        The passive joints' flexures (derivation §18); None for ideal joints (the paper's), and
        then no code of them is compiled (``add_flexure_gravity``).
    com : ComExact or ComPaper or None
        The platform's centre of mass at C in {T} (derivation §19), by the model's
        angular-velocity map; None where it is at P (the paper's), and then no code of it is
        compiled (``add_com_terms``).
    """

    form: np.ndarray  # the form's kernel addresses (callbacks.form_kernels)
    base_joints: np.ndarray  # (6, 3) B_i in {B}, m
    platform_joints: np.ndarray  # (6, 3) GT_i in {T}, m
    platform: np.ndarray  # generated PLATFORM_PARAMETERS
    leg: np.ndarray  # generated LEG_PARAMETERS (the leg model's moments)
    flexures: Flexures | None = None  # the passive joints' flexures; None: ideal joints
    com: ComExact | ComPaper | None = None  # the centre of mass's offset; None: at P


class Flexures(NamedTuple):
    """The passive joints as flexures, as compiled code takes them (derivation §18).

    Parameters
    ----------
    frames : numpy.ndarray, shape (6, 12)
        Row i: leg i's flexures' axes and reference directions in the order of the generated
        ``FLEXURE_FRAME`` (``Params.flexure_frames``).
    stiffness : numpy.ndarray, shape (2,)
        The generated ``FLEXURE_PARAMETERS``: each flexure's bending and torsion stiffness,
        N m/rad.
    """

    frames: np.ndarray  # (6, 12) generated FLEXURE_FRAME, row i = leg i
    stiffness: np.ndarray  # (2,) [k_bend, k_twist], N m/rad


class Data(NamedTuple):
    """The arrays the kernels write (Pinocchio's ``Data``): the pose vector and the model's
    terms at one state.

    Parameters
    ----------
    q : numpy.ndarray, shape (POSE_SIZE,)
        The pose coordinates (``kernels.POSE_COORDINATES``).
    l : numpy.ndarray, shape (6,)
        The leg lengths, m.
    J : numpy.ndarray, shape (6, 6)
        The Jacobian, l_dot = J Xd.
    jdot_xd : numpy.ndarray, shape (6,)
        Jdot Xd, m/s^2.
    M : numpy.ndarray, shape (6, 6)
        The mass matrix.
    c : numpy.ndarray, shape (6,)
        V_m Xd.
    G : numpy.ndarray, shape (6,)
        Gravity.
    lanes : numpy.ndarray, shape (LANE_SCRATCH_SIZE,)
        Scratch of the legs kernels (the six legs side by side, ``dispatch.LANE_SCRATCH_SIZE``).
    """

    q: np.ndarray  # (POSE_SIZE,) pose coordinates
    l: np.ndarray  # (6,) leg lengths
    J: np.ndarray  # (6, 6) Jacobian
    jdot_xd: np.ndarray  # (6,) Jdot Xd
    M: np.ndarray  # (6, 6) mass matrix
    c: np.ndarray  # (6,) V_m Xd
    G: np.ndarray  # (6,) gravity
    lanes: np.ndarray  # (LANE_SCRATCH_SIZE,) the legs kernels' scratch


@njit(allocates=False)
def copy_into(out, values):
    """``out[k] = values[k]`` for each k of both: an array copy without the shape check of a
    slice assignment, whose error message compiles numba's string formatting (seconds of every
    first compile).  For arrays of the same length (the callers' are fixed)."""
    for k in range(min(out.shape[0], values.shape[0])):
        out[k] = values[k]


@njit()
def new_data():
    """A new ``Data`` of uninitialized arrays (float64).

    Returns
    -------
    Data
    """
    return Data(
        np.empty(POSE_SIZE),
        np.empty(6),
        np.empty((6, 6)),
        np.empty(6),
        np.empty((6, 6)),
        np.empty(6),
        np.empty(6),
        np.empty(LANE_SCRATCH_SIZE),
    )


class ComExact(NamedTuple):
    """The platform's centre of mass at C in {T}, for a model with the exact map (§19)."""

    offset: np.ndarray  # (3,) generated COM_PARAMETERS, m in {T}


class ComPaper(NamedTuple):
    """The platform's centre of mass at C in {T}, for a model with the paper's map (§19)."""

    offset: np.ndarray  # (3,) generated COM_PARAMETERS, m in {T}


def _com_choice(com: Any, exact: Any, paper: Any, none: Any) -> Any:
    """The choice of ``add_com_*`` by the numba type of ``com``: None, ComExact or ComPaper."""
    if is_none(com):
        return none
    return exact if com.instance_class is ComExact else paper


@njit(allocates=False)
def _com_terms_exact(com, q, xd, platform, M, c, G):
    kinematics.platform_com_terms_exact(q, xd, platform, com.offset, M, c, G)


@njit(allocates=False)
def _com_terms_paper(com, q, xd, platform, M, c, G):
    kinematics.platform_com_terms_paper(q, xd, platform, com.offset, M, c, G)


@njit(allocates=False)
def _no_com_terms(com, q, xd, platform, M, c, G):
    """The centre of mass at P: nothing to add."""


@chosen_when_compiled(
    lambda com, *_: _com_choice(com, _com_terms_exact, _com_terms_paper, _no_com_terms),
    allocates=False,
)
def add_com_terms(com, q, xd, platform, M, c, G):
    """M, c (V_m Xd), G += the terms of the centre of mass's offset C (derivation §19) where
    ``com`` is a ComExact or ComPaper; where it is None, nothing and no code of it compiled.
    q, xd, M, c, G real or complex (the complex-step derivatives)."""


@njit(allocates=False)
def _com_coriolis_exact(com, q, xd, platform, V):
    kinematics.platform_com_coriolis_matrix_exact(q, xd, platform, com.offset, V)


@njit(allocates=False)
def _com_coriolis_paper(com, q, xd, platform, V):
    kinematics.platform_com_coriolis_matrix_paper(q, xd, platform, com.offset, V)


@njit(allocates=False)
def _no_com_coriolis(com, q, xd, platform, V):
    """The centre of mass at P: nothing to add."""


@chosen_when_compiled(
    lambda com, *_: _com_choice(com, _com_coriolis_exact, _com_coriolis_paper, _no_com_coriolis),
    allocates=False,
)
def add_com_coriolis_matrix(com, q, xd, platform, V):
    """V_m += the Christoffel matrix of the centre of mass's offset (derivation §19), where
    ``com`` is not None."""


@njit(allocates=False)
def _com_energy(com, q, platform, P):
    kinematics.platform_com_potential_energy(q, platform, com.offset, P)


@njit(allocates=False)
def _no_com_energy(com, q, platform, P):
    """The centre of mass at P: nothing to add."""


@chosen_when_compiled(
    lambda com, *_: _com_choice(com, _com_energy, _com_energy, _no_com_energy),
    allocates=False,
)
def add_com_energy(com, q, platform, P):
    """P[0] += m_up g (R C)_z, the potential energy of the centre of mass's offset (§19),
    where ``com`` is not None."""


@njit(allocates=False)
def _flexure_gravity(flexures, q, b, gt, out):
    """``add_flexure_gravity`` with flexures: the six legs' dV_F/dX added to out (G)."""
    frames, stiffness = flexures
    for i in range(6):
        kinematics.flexure_gravity(q, b, gt, frames, stiffness, i, out)


@njit(allocates=False)
def _flexure_energy(flexures, q, b, gt, out):
    """``add_flexure_energy`` with flexures: the six legs' V_F added to out[0] (P)."""
    frames, stiffness = flexures
    for i in range(6):
        kinematics.flexure_potential_energy(q, b, gt, frames, stiffness, i, out)


@njit(allocates=False)
def _no_flexures(flexures, q, b, gt, out):
    """Ideal joints: nothing to add."""


@chosen_when_compiled(
    lambda flexures, *_: _no_flexures if is_none(flexures) else _flexure_gravity,
    allocates=False,
)
def add_flexure_gravity(flexures, q, b, gt, out):
    """out (G) += dV_F/dX, the flexures' elastic forces (derivation §18), where ``flexures`` is a
    Flexures; where it is None, nothing and no code of them compiled (chosen when the caller
    compiles).  q, G real or complex (the complex-step derivatives)."""


@chosen_when_compiled(
    lambda flexures, *_: _no_flexures if is_none(flexures) else _flexure_energy,
    allocates=False,
)
def add_flexure_energy(flexures, q, b, gt, out):
    """out[0] (P) += V_F, the flexures' elastic energy (derivation §18), where ``flexures`` is a
    Flexures; where it is None, nothing."""


@njit(allocates=False)
def mechanical_terms(model, x, xd, data):
    """M, V_m Xd (c), G, J and l at (x, xd), platform plus the six legs, into ``data``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    data : Data
        Written: q, l, J, M, c and G (not jdot_xd).
    """
    addresses, b, gt, platform, leg, flexures, com = model
    form = kernels_of(addresses)
    q, l, J, _, M, c, G, lanes = data
    kinematics.pose_coordinates(x, q)
    form.platform_terms(q, xd, platform, M, c, G)
    add_com_terms(com, q, xd, platform, M, c, G)
    form.legs_terms(q, xd, b, gt, platform, leg, l, J, M, c, G, lanes)
    add_flexure_gravity(flexures, q, b, gt, G)


@njit(allocates=False)
def machine_terms(model, x, xd, data):
    """``mechanical_terms`` and Jdot Xd, for the actuators, into ``data``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad; complex in ``derivatives.terms_derivative``.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    data : Data
        Written: every array (q, l, J, jdot_xd, M, c, G).
    """
    addresses, b, gt, platform, leg, flexures, com = model
    form = kernels_of(addresses)
    q, l, J, jdot_xd, M, c, G, lanes = data
    kinematics.pose_coordinates(x, q)
    form.platform_terms(q, xd, platform, M, c, G)
    add_com_terms(com, q, xd, platform, M, c, G)
    form.legs_machine_terms(q, xd, b, gt, platform, leg, l, J, jdot_xd, M, c, G, lanes)
    add_flexure_gravity(flexures, q, b, gt, G)


@njit(entry=True)
def leg_lengths_along(model, xs, out):
    """``out[k]`` = the six leg lengths at pose ``xs[k]`` [6].

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    xs : numpy.ndarray, shape (n, 6)
        Poses, m and rad.
    out : numpy.ndarray, shape (n, 6)
        Written: the lengths, m.
    """
    b, gt = model.base_joints, model.platform_joints
    q = np.empty(POSE_SIZE)
    for k in range(xs.shape[0]):
        kinematics.pose_coordinates(xs[k], q)
        for i in range(6):
            kinematics.leg_length(q, b, gt, i, out[k])


@njit(allocates=False)
def jacobian_into(model, x, data):
    """l and J at x, into ``data``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    data : Data
        Written: q, l and J (of the model's Jacobian variant).
    """
    form, b, gt, q, l, J = (
        kernels_of(model.form),
        model.base_joints,
        model.platform_joints,
        data.q,
        data.l,
        data.J,
    )
    kinematics.pose_coordinates(x, q)
    for i in range(6):
        form.leg_jacobian(q, b, gt, i, l, J)


@njit(allocates=False)
def jacobian_dot_into(model, x, xd, q, Jd):
    """dJ/dt along xd at x, into ``Jd``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    q : numpy.ndarray, shape (POSE_SIZE,)
        Scratch: the pose coordinates.
    Jd : numpy.ndarray, shape (6, 6)
        Written: Jdot.
    """
    form, b, gt = kernels_of(model.form), model.base_joints, model.platform_joints
    kinematics.pose_coordinates(x, q)
    for i in range(6):
        form.leg_jacobian_dot(q, xd, b, gt, i, Jd)


@njit(allocates=False)
def coriolis_matrix_into(model, x, xd, q, V):
    """V_m (Christoffel form) of the platform and the six legs, into ``V``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    q : numpy.ndarray, shape (POSE_SIZE,)
        Scratch: the pose coordinates.
    V : numpy.ndarray, shape (6, 6)
        Written: V_m.
    """
    addresses, b, gt, platform, leg, _, com = model
    form = kernels_of(addresses)
    kinematics.pose_coordinates(x, q)
    form.platform_coriolis_matrix(q, xd, platform, V)
    add_com_coriolis_matrix(com, q, xd, platform, V)
    for i in range(6):
        form.leg_coriolis_matrix(q, xd, b, gt, leg, i, V)


@njit(allocates=False)
def potential_energy(model, x, q, P):
    """Potential energy of the platform and the six legs (and the flexures' elastic energy,
    derivation §18), into ``P[0]``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    q : numpy.ndarray, shape (POSE_SIZE,)
        Scratch: the pose coordinates.
    P : numpy.ndarray, shape (1,)
        Written: the energy in ``P[0]``.

    Returns
    -------
    float
        The energy, J, referred to Pz = 0 and the base joints.
    """
    _, b, gt, platform, leg, flexures, com = model
    kinematics.pose_coordinates(x, q)
    kinematics.platform_potential_energy(q, platform, P)
    add_com_energy(com, q, platform, P)
    for i in range(6):
        kinematics.leg_potential_energy(q, b, gt, platform, leg, i, P)
    add_flexure_energy(flexures, q, b, gt, P)
    return P[0]


@njit(allocates=False)
def cholesky_solve(A, y):
    """Solve A z = y for symmetric positive definite A, by Cholesky factorization.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        Symmetric positive definite (its lower triangle is read); overwritten by its Cholesky
        factor (lower triangle).
    y : numpy.ndarray, shape (n,)
        The right-hand side; overwritten by z.

    Returns
    -------
    bool
        False if A is not positive definite (a pivot not > 0; A and y then partly
        overwritten).
    """
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = y[i]
        for k in range(i):
            s -= A[i, k] * y[k]
        y[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= A[k, i] * y[k]
        y[i] = s / A[i, i]
    return True


@njit(allocates=False)
def forward_dynamics_into(model, x, xd, forces, data, xdd):
    """xdd solving M xdd + V_m xd + G = J^T F, into ``xdd``.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    forces : numpy.ndarray, shape (6,)
        F, the leg forces, N.
    data : Data
        Written: the terms (``mechanical_terms``); M is overwritten by its Cholesky factor.
    xdd : numpy.ndarray, shape (6,)
        Written: the acceleration, m/s^2 and rad/s^2.

    Returns
    -------
    bool
        False if M is not positive definite.
    """
    mechanical_terms(model, x, xd, data)
    J, M, c, G = data.J, data.M, data.c, data.G
    for k in range(6):
        s = -c[k] - G[k]
        for i in range(6):
            s += J[i, k] * forces[i]
        xdd[k] = s
    return cholesky_solve(M, xdd)


# -- value-returning forms, for calls from Python: one compiled call, only the results boxed --
@njit()
def all_finite(a):
    """Whether every entry of the array ``a`` is finite.

    Parameters
    ----------
    a : numpy.ndarray
        Any shape.

    Returns
    -------
    bool
    """
    for v in a.ravel():
        if not math.isfinite(v):
            return False
    return True


@njit(allocates=False)
def in_reach(l):
    """Whether every leg length is positive and finite (the pose in reach).

    Parameters
    ----------
    l : numpy.ndarray, shape (6,)
        The leg lengths, m.

    Returns
    -------
    bool
    """
    for v in l:
        if not (math.isfinite(v) and v > 0.0):
            return False
    return True


@njit(entry=True)
def terms_at(model, x, xd):
    """The model's terms at (x, xd), for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.

    Returns
    -------
    l : numpy.ndarray, shape (6,)
        The leg lengths, m.
    J : numpy.ndarray, shape (6, 6)
        The Jacobian.
    M : numpy.ndarray, shape (6, 6)
        The mass matrix.
    c : numpy.ndarray, shape (6,)
        V_m xd.
    G : numpy.ndarray, shape (6,)
        Gravity.
    reach : bool
        Every leg length positive and finite (``in_reach``).
    finite : bool
        J, M, c and G finite.
    """
    data = new_data()
    mechanical_terms(model, x, xd, data)
    finite = all_finite(data.J) and all_finite(data.M) and all_finite(data.c) and all_finite(data.G)
    return data.l, data.J, data.M, data.c, data.G, in_reach(data.l), finite


@njit(entry=True)
def jacobian_at(model, x):
    """The leg lengths and the Jacobian at x, for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.

    Returns
    -------
    l : numpy.ndarray, shape (6,)
        The leg lengths, m.
    J : numpy.ndarray, shape (6, 6)
        The Jacobian (of the model's variant).
    """
    data = new_data()
    jacobian_into(model, x, data)
    return data.l, data.J


@njit(entry=True)
def jacobian_dot_at(model, x, xd):
    """dJ/dt along xd at x, for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        Jdot.
    """
    Jd = np.empty((6, 6))
    jacobian_dot_into(model, x, xd, np.empty(POSE_SIZE), Jd)
    return Jd


@njit(entry=True)
def coriolis_matrix_at(model, x, xd):
    """V_m (Christoffel form) at (x, xd), for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        V_m.
    """
    V = np.empty((6, 6))
    coriolis_matrix_into(model, x, xd, np.empty(POSE_SIZE), V)
    return V


@njit(entry=True)
def potential_energy_at(model, x):
    """The potential energy at x, for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.

    Returns
    -------
    float
        The energy, J, referred to Pz = 0 and the base joints.
    """
    return potential_energy(model, x, np.empty(POSE_SIZE), np.zeros(1))


@njit(entry=True)
def forward_dynamics_at(model, x, xd, forces):
    """The acceleration solving M xdd + V_m xd + G = J^T F, for calls from Python.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x : numpy.ndarray, shape (6,)
        The pose, m and rad.
    xd : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    forces : numpy.ndarray, shape (6,)
        F, the leg forces, N.

    Returns
    -------
    xdd : numpy.ndarray, shape (6,)
        The acceleration, m/s^2 and rad/s^2.
    ok : bool
        False if M is not positive definite.
    """
    xdd = np.empty(6)
    ok = forward_dynamics_into(model, x, xd, forces, new_data(), xdd)
    return xdd, ok


@njit(allocates=False)
def _mechanical_derivative(model, y, forces, data, dy):
    """dy = d[X, Xd]/dt under the leg forces; False if M is not positive definite."""
    ok = forward_dynamics_into(model, y[:6], y[6:], forces, data, dy[6:])
    copy_into(dy[:6], y[6:])
    return ok


@njit(entry=True)
def rk4_mechanical(model, x0, xd0, forces, dt, n_steps, gimbal_cos, check_alpha, out):
    """Fixed-step RK4 of the platform and legs under constant leg forces.

    Parameters
    ----------
    model : CompiledModel
        The model's constants (``Model.compiled``).
    x0 : numpy.ndarray, shape (6,)
        The start pose, m and rad.
    xd0 : numpy.ndarray, shape (6,)
        Its rate, m/s and rad/s.
    forces : numpy.ndarray, shape (6,)
        The leg forces, N, held over the run.
    dt : float
        The step, s.
    n_steps : int
        The steps.
    gimbal_cos : float
        The run stops where ``|cos beta|`` (and ``|cos alpha|`` if ``check_alpha``) falls
        below this (``model.GIMBAL_COS_LIMIT``).
    check_alpha : bool
        Whether alpha's gimbal lock counts too (the paper's angular-velocity map).
    out : numpy.ndarray, shape (n_steps + 1, 12)
        Written: ``out[k]`` = [x, xd] after k steps (up to the step that failed, included).

    Returns
    -------
    int
        -1, or the step at which the state became non-finite, M stopped being positive
        definite, or the pose came within ``gimbal_cos`` of the gimbal lock (its state is
        ``out[step + 1]``).
    """
    y = np.empty(12)
    y[:6] = x0
    y[6:] = xd0
    out[0] = y
    scratch = new_data(), np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    return _rk4_steps(model, y, forces, dt, n_steps, gimbal_cos, check_alpha, out, scratch)


@njit(allocates=False)
def _rk4_steps(model, y, forces, dt, n_steps, gimbal_cos, check_alpha, out, scratch):
    """``rk4_mechanical``'s steps from y, in its scratch (Data, tmp and k1..k4): all they read
    and write their caller holds, so they count no references."""
    data, tmp, k1, k2, k3, k4 = scratch
    for step in range(n_steps):
        ok = _mechanical_derivative(model, y, forces, data, k1)
        for n in range(12):
            tmp[n] = y[n] + 0.5 * dt * k1[n]
        ok &= _mechanical_derivative(model, tmp, forces, data, k2)
        for n in range(12):
            tmp[n] = y[n] + 0.5 * dt * k2[n]
        ok &= _mechanical_derivative(model, tmp, forces, data, k3)
        for n in range(12):
            tmp[n] = y[n] + dt * k3[n]
        ok &= _mechanical_derivative(model, tmp, forces, data, k4)
        finite = True
        for n in range(12):
            y[n] += dt / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n])
            finite &= math.isfinite(y[n])
        copy_into(out[step + 1], y)
        locked = abs(math.cos(y[4])) < gimbal_cos or (
            check_alpha and abs(math.cos(y[3])) < gimbal_cos
        )
        if not (ok and finite) or locked:
            return step
    return -1


@njit(allocates=False)
def solve_linear(A, y):
    """Solve A z = y (general A) by Gaussian elimination with partial pivoting.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        The matrix; overwritten (by its upper-triangular factor).
    y : numpy.ndarray, shape (n,)
        The right-hand side; overwritten by z.

    Returns
    -------
    bool
        False if A is singular to working precision: zero or not finite, or a pivot not above
        1e-14 times its largest entry.
    """
    n = A.shape[0]
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(A[i, j]))
    if not scale > 0.0 or not math.isfinite(scale):
        return False
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if not abs(A[p, k]) > 1e-14 * scale:
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            y[k], y[p] = y[p], y[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            y[i] -= f * y[k]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, n):
            s -= A[i, j] * y[j]
        y[i] = s / A[i, i]
    return True


# -- forward kinematics: Newton's method on l(X) = lengths with the exact Jacobian -----------
FK_MAX_ITERATIONS = 40
"""Newton iterations of forward kinematics before it gives up (``Status.FK_NOT_CONVERGED``)."""
FK_TOLERANCE_M = 1e-14
"""The absolute tolerance of forward kinematics on every leg length, m (see ``FK_TOLERANCE``)."""
FK_TOLERANCE = 3e-14
"""Newton stops when every leg length is within max(FK_TOLERANCE_M, FK_TOLERANCE times the
longest target length) of its target: about 50 ulp of a 0.3 m leg, and relative for large
machines (at 150 m the spacing of floats is 2.8e-14 m, so an absolute 1e-14 m is never met)."""
FK_MAX_STEP = (0.05, 0.05, 0.05, 0.2, 0.2, 0.2)
"""Largest Newton step per iteration (m, rad) for a machine of unit size (the three
translations scaled by the longest target length where it is longer than 1 m; the angles not):
far from the solution a full step can jump into another assembly mode or through the base."""


@njit(allocates=False)
def forward_kinematics_into(kinematic, lengths, x, data, dx):
    """Solve l(x) = lengths for the pose x in place, by Newton's method with the exact
    Jacobian dl/dX.

    Each step is shrunk so that no coordinate moves more than ``FK_MAX_STEP``; converged when
    every leg is within max(``FK_TOLERANCE_M``, ``FK_TOLERANCE`` times the longest length) of
    its target.

    Parameters
    ----------
    kinematic : CompiledModel
        The model's constants with the form of variant A and the exact map
        (``Model.kinematic``; the leg lengths do not depend on the form).
    lengths : numpy.ndarray, shape (6,)
        The target leg lengths, m.
    x : numpy.ndarray, shape (6,)
        The start pose (m, rad); overwritten by the solution (or the last iterate).
    data : Data
        Scratch (q, l, J).
    dx : numpy.ndarray, shape (6,)
        Scratch: the Newton step.

    Returns
    -------
    Status
        ``Status.OK``, ``Status.FK_NOT_CONVERGED`` (after ``FK_MAX_ITERATIONS``) or
        ``Status.SINGULAR`` (a singular Jacobian, or a residual that is not finite).
    """
    J, l = data.J, data.l
    longest = 0.0
    for i in range(6):
        longest = max(longest, abs(lengths[i]))
    tolerance = max(FK_TOLERANCE_M, FK_TOLERANCE * longest)
    scale = max(1.0, longest)
    for _ in range(FK_MAX_ITERATIONS):
        jacobian_into(kinematic, x, data)
        worst = 0.0
        for i in range(6):
            dx[i] = lengths[i] - l[i]
            worst = max(worst, abs(dx[i]))
        if worst <= tolerance:
            return Status.OK
        if not (math.isfinite(worst) and solve_linear(J, dx)):
            return Status.SINGULAR
        shrink = 1.0
        for k in range(6):
            limit = FK_MAX_STEP[k] * scale if k < 3 else FK_MAX_STEP[k]
            shrink = min(shrink, limit / max(abs(dx[k]), 1e-300))
        for k in range(6):
            x[k] += shrink * dx[k]
    return Status.FK_NOT_CONVERGED


@njit(entry=True)
def forward_kinematics_along(kinematic, lengths, x0, out, status):
    """Forward kinematics of rows of leg lengths, each started from the previous solution.

    Parameters
    ----------
    kinematic : CompiledModel
        As in ``forward_kinematics_into`` (``Model.kinematic``).
    lengths : numpy.ndarray, shape (n, 6)
        The target leg lengths, m.
    x0 : numpy.ndarray, shape (6,)
        Where the first row's Newton starts (m, rad); not written.
    out : numpy.ndarray, shape (n, 6)
        Written: ``out[k]`` = the pose with leg lengths ``lengths[k]``, Newton started from
        ``out[k - 1]`` (``x0`` for k = 0); up to the first failure, included.
    status : numpy.ndarray of int64, shape (n,)
        Written: ``status[k]`` = the Status of row k (up to the first failure).

    Returns
    -------
    int
        The row of the first failure (where it stopped), or -1.
    """
    data = new_data()
    x = x0.copy()
    dx = np.empty(6)
    for k in range(lengths.shape[0]):
        code = forward_kinematics_into(kinematic, lengths[k], x, data, dx)
        out[k] = x
        status[k] = code
        if code != Status.OK:
            return k
    return -1
