"""The mechanical model of the platform and its legs: the public ``Model`` class."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..core.checks import (
    choice,
    count,
    finite,
    finite_result,
    pose_text,
    positive_step,
    real_array,
    vector,
)
from ..core.codes import Status
from ..core.errors import ArgumentError, NonFiniteError
from . import derivatives, mechanics
from .kernels import AngularVelocity, Jacobian, form_token
from .legs import LEG_MODELS, Legs
from .params import Params

__all__ = [
    "Model",
    "GIMBAL_COS_LIMIT",
    "MAX_STATES",
    "SINGULARITY_LIMIT",
    "Jacobian",
    "AngularVelocity",
    "Legs",
]

# Jacobian ("A", "B"), AngularVelocity ("exact", "paper") and Legs ("massless", "lumped",
# "two_mass") are the Literal types of the options, defined where the options are (kernels, legs).

GIMBAL_COS_LIMIT = 0.01
"""Poses with ``|cos beta|`` (and, with the paper's map, ``|cos alpha|``) below this are refused,
and a simulation that reaches one stops: within 0.57 deg of the gimbal lock the Euler-angle
rates blow up (derivation §1)."""
MAX_STATES = 10**7
"""Model.rk4 returns every state, so at most this many steps (1 GB)."""
SINGULARITY_LIMIT = 1e3
"""Largest condition number of the scaled Jacobian (``Model.conditioning``) that analysis calls
and simulations accept: the paper's platform has 3.8 at home and at most 4.04 along the three
experiments; 1e3 is reached near 89.9 deg of yaw, where a newton of platform load needs
kilonewtons in a leg."""


class Model:
    """Platform and legs: M(X) Xdd + V_m(X, Xd) Xd + G(X) = J^T F (derivation §6).

    Parameters
    ----------
    jacobian : {"A", "B"}
        "A": the exact derivative of the leg lengths; "B": the paper's map [16]-[23].
    angular_velocity : {"exact", "paper"}
        The angular-velocity map: exact (derivation §1) or the paper's [19].
    legs : {"massless", "lumped", "two_mass"}
        The leg mass model (``legs.LEG_MODELS``); "lumped" is the paper's [32]-[39].
    params : Params
        Every number of the machine (e.g. ``presets.paper.params()``).

    Raises
    ------
    ArgumentError
        For an unknown option or a ``params`` that is not a Params.

    Notes
    -----
    SI units and radians throughout; a pose is X = [Px, Py, Pz, alpha, beta, gamma] (m, rad),
    shape (6,), and its rate Xd the time derivative (m/s and Euler-angle rates, rad/s).
    The options are kept as ``jacobian_variant``, ``angular_velocity`` and ``legs``, the
    parameters as ``params``.  ``compiled`` is the model's constants as compiled code takes
    them (``mechanics.CompiledModel``); ``kinematic`` the same with the exact Jacobian dl/dX
    (variant A, exact map), for forward kinematics.
    """

    def __init__(
        self,
        jacobian: Jacobian = "A",
        angular_velocity: AngularVelocity = "exact",
        legs: Legs = "lumped",
        *,
        params: Params,
    ) -> None:
        choice("legs", legs, LEG_MODELS)
        if not isinstance(params, Params):
            raise ArgumentError("params", f"params must be a Params, got {type(params).__name__}")
        form = form_token(jacobian, angular_velocity)
        self.jacobian_variant = jacobian
        self.angular_velocity = angular_velocity
        self.legs = legs
        self.params = params
        self.compiled = mechanics.CompiledModel(
            form,
            np.ascontiguousarray(params.base_joints),
            np.ascontiguousarray(params.platform_joints),
            params.platform_vector(),
            params.leg_vector(legs),
        )
        self.kinematic = self.compiled._replace(form=form_token("A", "exact"))
        self._base_top = float(np.max(params.base_joints[:, 2]))
        self.characteristic_length = float(np.mean(np.linalg.norm(params.platform_joints, axis=1)))
        """L, m, the mean distance of the platform joints from the platform's centre."""

    def __repr__(self) -> str:
        return (
            f"Model(jacobian={self.jacobian_variant!r}, "
            f"angular_velocity={self.angular_velocity!r}, "
            f"legs={self.legs!r})"
        )

    # -- checks -----------------------------------------------------------------------
    def check_pose(self, x: ArrayLike, rows: bool = False, name: str = "x") -> np.ndarray:
        """``x`` as a float array of poses, checked.

        Parameters
        ----------
        x : array_like, shape (6,), or (n, 6) with ``rows``
            Poses, m and rad.
        rows : bool, optional
            Whether ``x`` holds n >= 1 poses as rows (default one pose).
        name : str, optional
            The argument's name, for the error (default ``"x"``).

        Returns
        -------
        numpy.ndarray, shape (6,) or (n, 6)
            ``x`` as floats.

        Raises
        ------
        ArgumentError
            Naming ``name``: another shape, not finite, ``|cos beta|`` (and with the paper's
            map ``|cos alpha|``) below ``GIMBAL_COS_LIMIT`` (the singularities of the
            angular-velocity map), or the platform centre not above the base joints.
        """
        x = real_array(name, x)
        if x.shape[-1:] != (6,) or x.ndim != (2 if rows else 1) or x.size == 0:
            raise ArgumentError(
                name, f"{name} must have shape {'(n >= 1, 6)' if rows else '(6,)'}, got {x.shape}"
            )
        if not finite(x):
            raise ArgumentError(name, f"{name} must be finite")
        if rows:
            cos_alpha, cos_beta = np.abs(np.cos(x[:, 3])).min(), np.abs(np.cos(x[:, 4])).min()
            height = x[:, 2].min()
        else:
            cos_alpha, cos_beta, height = abs(math.cos(x[3])), abs(math.cos(x[4])), x[2]
        if cos_beta < GIMBAL_COS_LIMIT:
            raise ArgumentError(
                name,
                f"{name}: beta within {math.degrees(math.asin(GIMBAL_COS_LIMIT)):.2f} deg of "
                "+-pi/2 rad is the gimbal lock of the Euler angles (cos beta = 0)",
            )
        if self.angular_velocity == "paper" and cos_alpha < GIMBAL_COS_LIMIT:
            raise ArgumentError(
                name,
                f"{name}: alpha within 0.57 deg of +-pi/2 rad is where the paper's "
                "angular-velocity map is singular",
            )
        if not height > self._base_top:
            raise ArgumentError(
                name,
                f"{name}: the platform centre (Pz = {height:g} m) must be above the base "
                f"joints (z = {self._base_top:g} m)",
            )
        return x

    def terms(
        self, x: ArrayLike, xd: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The model's terms at (x, xd), checked: the legs in reach and every term finite.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad (``check_pose``).
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.

        Returns
        -------
        J : numpy.ndarray, shape (6, 6)
            The Jacobian, l_dot = J @ xd (of the model's variant).
        M : numpy.ndarray, shape (6, 6)
            The mass matrix, platform and legs.
        c : numpy.ndarray, shape (6,)
            V_m xd, the Coriolis and centrifugal terms.
        G : numpy.ndarray, shape (6,)
            Gravity.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, an ``xd`` that is not 6 finite numbers, or a
            leg of zero or non-finite length (out of reach).
        NonFiniteError
            If a term is not finite.
        """
        x = self.check_pose(x)
        l, J, M, c, G, reach, all_finite = mechanics.terms_at(self.compiled, x, vector("xd", xd))
        if not reach:
            self._check_legs(x, l)
        if not all_finite:
            finite_result("the model's terms", x, J, M, c, G)
        return J, M, c, G

    def _check_legs(self, x: np.ndarray, l: np.ndarray) -> None:
        """ArgumentError naming x unless every leg length is positive and finite (in reach)."""
        if not (finite(l) and l.min() > 0):
            raise ArgumentError("x", f"x = {pose_text(x)} is out of reach: leg lengths {l}")

    def check_conditioning(self, x: np.ndarray, J: np.ndarray) -> None:
        """Refuse a pose too near a singularity.

        Parameters
        ----------
        x : numpy.ndarray, shape (6,)
            The pose, for the message.
        J : numpy.ndarray, shape (6, 6)
            The Jacobian at x.

        Raises
        ------
        ArgumentError
            Naming ``x``, if the scaled Jacobian's condition number (``conditioning``)
            exceeds ``SINGULARITY_LIMIT`` or is not finite.
        """
        condition = self._scaled_condition(J)
        if not condition <= SINGULARITY_LIMIT:
            raise ArgumentError(
                "x",
                f"x = {pose_text(x)} is too near a singularity: the scaled Jacobian's "
                f"condition number is {condition:.3g} (limit {SINGULARITY_LIMIT:g})",
            )

    # -- kinematics -------------------------------------------------------------------
    def leg_lengths(self, x: ArrayLike) -> np.ndarray:
        """The leg lengths ``l_i = |P + R GT_i - B_i|`` [6].

        Parameters
        ----------
        x : array_like, shape (6,) or (n, 6)
            One pose, or poses as rows, m and rad.

        Returns
        -------
        numpy.ndarray, shape (6,) or (n, 6)
            The six lengths of each pose, m.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or one with a leg of zero or non-finite length.
        """
        rows = np.ndim(x) == 2
        xs = self.check_pose(x, rows=rows).reshape(-1, 6)
        out = np.empty((len(xs), 6))
        mechanics.leg_lengths_along(self.compiled, xs, out)
        for k in np.flatnonzero(~(np.isfinite(out).all(axis=1) & (out.min(axis=1) > 0)))[:1]:
            self._check_legs(xs[k], out[k])
        return out if rows else out[0]

    def jacobian(self, x: ArrayLike) -> np.ndarray:
        """The Jacobian J of the model's variant, with l_dot = J @ xd.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.

        Returns
        -------
        numpy.ndarray, shape (6, 6)
            J: m/m in its first three columns, m/rad in the last three.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or one out of reach.
        NonFiniteError
            If J is not finite.
        """
        x = self.check_pose(x)
        l, J = mechanics.jacobian_at(self.compiled, x)
        self._check_legs(x, l)
        return finite_result("jacobian", x, J)

    def jacobian_dot(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """dJ/dt along xd.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.

        Returns
        -------
        numpy.ndarray, shape (6, 6)
            Jdot, so that l_ddot = J @ xdd + Jdot @ xd.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or an ``xd`` that is not 6 finite numbers.
        NonFiniteError
            If Jdot is not finite.
        """
        x = self.check_pose(x)
        return finite_result(
            "jacobian_dot", x, mechanics.jacobian_dot_at(self.compiled, x, vector("xd", xd))
        )

    def forward_kinematics(self, leg_lengths: ArrayLike, x0: ArrayLike | None = None) -> np.ndarray:
        """The pose X with the given leg lengths.

        Parameters
        ----------
        leg_lengths : array_like, shape (6,) or (n, 6)
            Leg lengths, m.
        x0 : array_like, shape (6,), optional
            The pose the first solve starts from (default home); each further row starts from
            the previous row's pose.

        Returns
        -------
        numpy.ndarray, shape (6,) or (n, 6)
            The poses (m, rad).

        Raises
        ------
        ArgumentError
            Naming ``leg_lengths``: another shape, lengths that are not positive and finite,
            Newton's method not converging or meeting a singular Jacobian (lengths out of reach
            from there), or a pose reached that ``check_pose`` refuses (below the base, at the
            gimbal lock); naming ``x0`` for a start pose ``check_pose`` refuses.

        Notes
        -----
        Newton's method with the exact Jacobian dl/dX (compiled; the leg lengths [6] are the
        same in every model form), its steps limited (``mechanics.FK_MAX_STEP``); converged when
        every leg is within ``mechanics.FK_TOLERANCE_M`` (or, for legs longer than 1/3 m,
        ``FK_TOLERANCE`` of the longest) of its length.
        """
        lengths = real_array("leg_lengths", leg_lengths)
        rows = lengths.ndim == 2
        if lengths.shape[-1:] != (6,) or lengths.ndim not in (1, 2) or lengths.size == 0:
            raise ArgumentError(
                "leg_lengths", f"leg_lengths must have shape (6,) or (n, 6), got {lengths.shape}"
            )
        if not (finite(lengths) and lengths.min() > 0):
            raise ArgumentError("leg_lengths", "leg_lengths must be positive and finite")
        start = self.params.home_pose if x0 is None else self.check_pose(x0, name="x0")
        lengths = lengths.reshape(-1, 6)
        out = np.empty((len(lengths), 6))
        status = np.empty(len(lengths), dtype=np.int64)
        failed = mechanics.forward_kinematics_along(self.kinematic, lengths, start, out, status)
        if failed >= 0:
            where = f"row {failed} " if rows else ""
            why = (
                "the Jacobian is singular"
                if status[failed] == Status.SINGULAR
                else f"Newton did not converge in {mechanics.FK_MAX_ITERATIONS} iterations"
            )
            raise ArgumentError(
                "leg_lengths",
                f"leg_lengths {where}{lengths[failed]} m are out of reach from "
                f"x = {pose_text(start if failed == 0 else out[failed - 1])}: {why}",
            )
        try:
            self.check_pose(out, rows=True)
        except ArgumentError as e:
            raise ArgumentError(
                "leg_lengths",
                f"forward kinematics of leg_lengths reached a pose the model refuses: {e}",
            ) from None
        return out if rows else out[0]

    def conditioning(self, x: ArrayLike) -> float:
        """Distance to a singularity that does not depend on units.

        The condition number of J with its angular columns divided by
        ``characteristic_length`` (m/rad), so that every column maps a velocity to leg rates in
        the same unit.  1 is isotropic; analysis calls and simulations refuse more than
        ``SINGULARITY_LIMIT``.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.

        Returns
        -------
        float
            The condition number (ratio of the largest to the smallest singular value), >= 1.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or one out of reach.
        NonFiniteError
            Where the scaled Jacobian is rank deficient (an exact singularity).
        """
        x = self.check_pose(x)
        condition = self._scaled_condition(self.jacobian(x))
        if not math.isfinite(condition):
            raise NonFiniteError(
                "x", f"x = {pose_text(x)} is a singularity: the scaled Jacobian is rank deficient"
            )
        return condition

    def _scaled_condition(self, J: np.ndarray) -> float:
        """The condition number of J, angular columns divided by L (inf if rank deficient)."""
        scaled = J * np.r_[1.0, 1.0, 1.0, np.full(3, 1.0 / self.characteristic_length)]
        sv = np.linalg.svd(scaled, compute_uv=False)
        with np.errstate(all="ignore"):
            return float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf

    # -- dynamics ---------------------------------------------------------------------
    def mass_matrix(self, x: ArrayLike) -> np.ndarray:
        """The mass matrix M of platform and legs, symmetric positive definite.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.

        Returns
        -------
        numpy.ndarray, shape (6, 6)
            M: kg, kg m and kg m^2 by entry.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or one out of reach.
        NonFiniteError
            If a term is not finite.
        """
        return self.terms(x, np.zeros(6))[1]

    def coriolis_matrix(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """The Coriolis matrix V_m in Christoffel form: Mdot - 2 V_m is skew-symmetric.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.

        Returns
        -------
        numpy.ndarray, shape (6, 6)
            V_m, with V_m @ xd the Coriolis and centrifugal terms.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or an ``xd`` that is not 6 finite numbers.
        NonFiniteError
            If V_m is not finite.
        """
        x = self.check_pose(x)
        return finite_result(
            "coriolis_matrix", x, mechanics.coriolis_matrix_at(self.compiled, x, vector("xd", xd))
        )

    def coriolis_vector(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """V_m xd, from its own kernel (not the product of ``coriolis_matrix``).

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.

        Returns
        -------
        numpy.ndarray, shape (6,)
            V_m xd: N in the first three entries, N m in the last three (as M xdd).

        Raises
        ------
        ArgumentError
            As ``terms``.
        NonFiniteError
            If a term is not finite.
        """
        return self.terms(x, xd)[2]

    def gravity(self, x: ArrayLike) -> np.ndarray:
        """The gravity term G.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.

        Returns
        -------
        numpy.ndarray, shape (6,)
            G: N in the first three entries, N m in the last three (as M xdd).

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or one out of reach.
        NonFiniteError
            If a term is not finite.
        """
        return self.terms(x, np.zeros(6))[3]

    def forward_dynamics(self, x: ArrayLike, xd: ArrayLike, forces: ArrayLike) -> np.ndarray:
        """The acceleration solving M xdd + V_m xd + G = J^T F (platform and legs, no motors).

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.
        forces : array_like, shape (6,)
            F, the six leg forces, N (positive extends).

        Returns
        -------
        numpy.ndarray, shape (6,)
            xdd, m/s^2 and rad/s^2.

        Raises
        ------
        ArgumentError
            For a pose ``check_pose`` refuses, or an ``xd`` or ``forces`` that is not 6 finite
            numbers.
        NonFiniteError
            If M is not positive definite, or xdd is not finite.
        """
        x = self.check_pose(x)
        xdd, ok = mechanics.forward_dynamics_at(
            self.compiled, x, vector("xd", xd), vector("forces", forces)
        )
        if not ok:
            raise NonFiniteError(
                "x", f"the mass matrix is not positive definite at x = {pose_text(x)}"
            )
        return finite_result("forward_dynamics", x, xdd)

    def inverse_dynamics(self, x: ArrayLike, xd: ArrayLike, xdd: ArrayLike) -> np.ndarray:
        """The leg forces F with J^T F = M xdd + V_m xd + G.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.
        xdd : array_like, shape (6,)
            Its acceleration, m/s^2 and rad/s^2.

        Returns
        -------
        numpy.ndarray, shape (6,)
            F, N (positive extends).

        Raises
        ------
        ArgumentError
            For bad input (as ``terms``; ``xdd`` not 6 finite numbers), or a pose near a
            singularity (``check_conditioning``: ``SINGULARITY_LIMIT``).
        NonFiniteError
            If a term or F is not finite.
        """
        xdd = vector("xdd", xdd)
        x = self.check_pose(x)
        J, M, c, G = self.terms(x, xd)
        self.check_conditioning(x, J)
        return finite_result("inverse_dynamics", x, np.linalg.solve(J.T, M @ xdd + c + G))

    def linearize(
        self, x: ArrayLike, xd: ArrayLike, forces: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """The linearization of d[X, Xd]/dt = f(X, Xd, F) about (x, xd, forces).

        Exact to rounding: complex-step derivatives of the terms through the kernels and the
        chain rule, compiled (``derivatives.model_linearization``).  Refused near a
        singularity, like ``inverse_dynamics``.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.
        forces : array_like, shape (6,)
            The leg forces F, N.

        Returns
        -------
        A : numpy.ndarray, shape (12, 12)
            df/ds with s = [X, Xd] (1/s and 1/s^2 by entry).
        B : numpy.ndarray, shape (12, 6)
            df/dF = [0; M^-1 J^T].

        Raises
        ------
        ArgumentError
            For bad input (as ``terms``), or a pose near a singularity
            (``SINGULARITY_LIMIT``).
        NonFiniteError
            If M is not positive definite, or A or B is not finite.
        """
        x = self.check_pose(x)
        xd, forces = vector("xd", xd), vector("forces", forces)
        J = self.terms(x, xd)[0]  # legs in reach, terms finite, else an error naming x
        self.check_conditioning(x, J)
        A, B = np.empty((12, 12)), np.empty((12, 6))
        if not derivatives.model_linearization(self.compiled, x, xd, forces, A, B):
            raise NonFiniteError(
                "x", f"the mass matrix is not positive definite at x = {pose_text(x)}"
            )
        return finite_result("linearize", x, A, B)

    def energy(self, x: ArrayLike, xd: ArrayLike) -> tuple[float, float]:
        """The mechanical energy of platform and legs.

        Parameters
        ----------
        x : array_like, shape (6,)
            The pose, m and rad.
        xd : array_like, shape (6,)
            Its rate, m/s and rad/s.

        Returns
        -------
        kinetic : float
            xd M xd / 2, J.
        potential : float
            J, referred to Pz = 0 and the base joints.

        Raises
        ------
        ArgumentError
            As ``terms``.
        NonFiniteError
            If a term or an energy is not finite.
        """
        x = self.check_pose(x)
        M = self.terms(x, xd)[1]
        xd = np.asarray(xd, dtype=float)
        return finite_result(
            "energy", x, 0.5 * xd @ M @ xd, mechanics.potential_energy_at(self.compiled, x)
        )

    def rk4(
        self, x0: ArrayLike, xd0: ArrayLike, forces: ArrayLike, dt: float, n_steps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fixed-step RK4 of platform and legs under constant leg forces (compiled).

        Parameters
        ----------
        x0 : array_like, shape (6,)
            The start pose, m and rad.
        xd0 : array_like, shape (6,)
            Its rate, m/s and rad/s.
        forces : array_like, shape (6,)
            The leg forces F, N, held over the run.
        dt : float
            The step, s (at least ``checks.MIN_STEP_S``).
        n_steps : int
            The steps, at most ``MAX_STATES``.

        Returns
        -------
        xs : numpy.ndarray, shape (n_steps + 1, 6)
            The poses, the start included, m and rad.
        xds : numpy.ndarray, shape (n_steps + 1, 6)
            Their rates, m/s and rad/s.

        Raises
        ------
        ArgumentError
            For bad input, naming it.
        NonFiniteError
            Naming ``x0``, if a step's state is not finite, M is not positive definite, or the
            pose reaches the gimbal lock (``|cos beta|``, and with the paper's map
            ``|cos alpha|``, below ``GIMBAL_COS_LIMIT``).
        """
        x0 = self.check_pose(x0, name="x0")
        xd0 = vector("xd0", xd0)
        forces = vector("forces", forces)
        dt = positive_step(dt)
        n_steps = count(n_steps, "n_steps", maximum=MAX_STATES)
        out = np.empty((n_steps + 1, 12))
        failed = mechanics.rk4_mechanical(
            self.compiled,
            x0,
            xd0,
            forces,
            dt,
            n_steps,
            GIMBAL_COS_LIMIT,
            self.angular_velocity == "paper",
            out,
        )
        if failed >= 0:
            raise NonFiniteError(
                "x0",
                f"RK4 stopped at step {failed} (t = {(failed + 1) * dt:.6g} s, "
                f"x = {pose_text(out[failed + 1, :6])}): the state is not finite, M is not "
                "positive definite, or the pose reached the gimbal lock "
                f"(|cos beta| < {GIMBAL_COS_LIMIT:g})",
            )
        return out[:, :6].copy(), out[:, 6:].copy()
