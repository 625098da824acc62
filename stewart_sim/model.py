"""The mechanical model of the platform and its legs: the public ``Model`` class."""
import math

import numpy as np
from numpy.typing import ArrayLike

from . import mechanics
from .checks import count, finite, positive_step, vector
from .generated_code import choice, form_index
from .legs import LEG_MODELS
from .params import Params

_GIMBAL_TOLERANCE = 1e-9


class Model:
    """Platform and legs: M(X) Xdd + V_m(X, Xd) Xd + G(X) = J^T F (derivation §6).

    ``jacobian``: "A" (exact derivative of the leg lengths) or "B" (the paper's map [16]-[23]);
    ``angular_velocity``: "exact" (derivation §1) or "paper" ([19]); ``legs``: "massless",
    "lumped" (the paper's [32]-[39]) or "two_mass".  SI units, radians.
    """

    def __init__(self, jacobian: str = "A", angular_velocity: str = "exact", legs: str = "lumped",
                 params: Params | None = None):
        choice("legs", legs, LEG_MODELS)
        if params is None:
            params = Params.paper()
        if not isinstance(params, Params):
            raise ValueError(f"params must be a Params, got {type(params).__name__}")
        self.jacobian_variant = jacobian
        self.angular_velocity = angular_velocity
        self.legs = legs
        self.params = params
        self.data = mechanics.ModelData(form_index(jacobian, angular_velocity), np.ascontiguousarray(params.base_joints),
                                        np.ascontiguousarray(params.platform_joints),
                                        params.platform_vector(), params.leg_vector(legs))
        """The model's constants as compiled code takes them (mechanics.ModelData)."""

    def __repr__(self):
        return (f"Model(jacobian={self.jacobian_variant!r}, angular_velocity={self.angular_velocity!r}, "
                f"legs={self.legs!r})")

    # -- checks -----------------------------------------------------------------------
    def _pose(self, x, rows=False):
        """x as a float array of shape (6,) (or (n, 6) with rows=True), checked: finite, and
        away from the singularities of the angular-velocity map."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape[-1:] != (6,) or x.ndim != (2 if rows else 1):
            raise ValueError(f"x must have shape {'(n, 6)' if rows else '(6,)'}, got {x.shape}")
        if not finite(x):
            raise ValueError("x must be finite")
        if rows:
            cos_alpha, cos_beta = np.abs(np.cos(x[:, 3])).min(), np.abs(np.cos(x[:, 4])).min()
        else:
            cos_alpha, cos_beta = abs(math.cos(x[3])), abs(math.cos(x[4]))
        if cos_beta < _GIMBAL_TOLERANCE:
            raise ValueError("beta = +-pi/2 rad is the gimbal lock of the Euler angles (cos beta = 0)")
        if self.angular_velocity == "paper" and cos_alpha < _GIMBAL_TOLERANCE:
            raise ValueError("alpha = +-pi/2 rad is where the paper's angular-velocity map is singular")
        return x

    def _terms(self, x, xd):
        """(J, M, c, G) at (x, xd), checked."""
        return mechanics.terms_at(self.data, self._pose(x), vector("xd", xd))

    # -- kinematics -------------------------------------------------------------------
    def leg_lengths(self, x: ArrayLike) -> np.ndarray:
        """l_i = |P + R GT_i - B_i| [6]: (6,) for one pose, (n, 6) for poses x of shape (n, 6)."""
        rows = np.ndim(x) == 2
        xs = self._pose(x, rows=rows).reshape(-1, 6)
        out = np.empty((len(xs), 6))
        mechanics.leg_lengths_along(self.data, xs, out)
        return out if rows else out[0]

    def jacobian(self, x: ArrayLike) -> np.ndarray:
        """J (6, 6) with l_dot = J @ xd."""
        return mechanics.jacobian_at(self.data, self._pose(x))

    def jacobian_dot(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """dJ/dt along xd, (6, 6)."""
        return mechanics.jacobian_dot_at(self.data, self._pose(x), vector("xd", xd))

    # -- dynamics ---------------------------------------------------------------------
    def mass_matrix(self, x: ArrayLike) -> np.ndarray:
        """M (6, 6), symmetric positive definite."""
        return self._terms(x, np.zeros(6))[1]

    def coriolis_matrix(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """V_m (6, 6) in Christoffel form: Mdot - 2 V_m is skew-symmetric."""
        return mechanics.coriolis_matrix_at(self.data, self._pose(x), vector("xd", xd))

    def coriolis_vector(self, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """V_m xd (6,), from its own kernel."""
        return self._terms(x, xd)[2]

    def gravity(self, x: ArrayLike) -> np.ndarray:
        """G (6,)."""
        return self._terms(x, np.zeros(6))[3]

    def forward_dynamics(self, x: ArrayLike, xd: ArrayLike, forces: ArrayLike) -> np.ndarray:
        """xdd (6,) solving M xdd + V_m xd + G = J^T F (platform and legs, no motors)."""
        x = self._pose(x)
        xdd, ok = mechanics.forward_dynamics_at(self.data, x, vector("xd", xd), vector("forces", forces))
        if not ok:
            raise ValueError(f"the mass matrix is not positive definite at x = {x}")
        return xdd

    def inverse_dynamics(self, x: ArrayLike, xd: ArrayLike, xdd: ArrayLike) -> np.ndarray:
        """Leg forces F (6,) with J^T F = M xdd + V_m xd + G."""
        xdd = vector("xdd", xdd)
        J, M, c, G = self._terms(x, xd)
        return np.linalg.solve(J.T, M @ xdd + c + G)

    def energy(self, x: ArrayLike, xd: ArrayLike) -> tuple[float, float]:
        """(kinetic, potential) in joules; potential referred to Pz = 0 and the base joints."""
        x = self._pose(x)
        M = self._terms(x, xd)[1]
        xd = np.asarray(xd, dtype=float)
        return 0.5 * xd @ M @ xd, mechanics.potential_energy_at(self.data, x)

    def rk4(self, x0: ArrayLike, xd0: ArrayLike, forces: ArrayLike, dt: float,
            n_steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Fixed-step RK4 under constant leg forces: (xs, xds), each (n_steps + 1, 6)."""
        x0 = self._pose(x0)
        xd0 = vector("xd0", xd0)
        forces = vector("forces", forces)
        dt = positive_step(dt)
        n_steps = count(n_steps, "n_steps")
        out = np.empty((n_steps + 1, 12))
        failed = mechanics.rk4_mechanical(self.data, x0, xd0, forces, dt, n_steps, out)
        if failed >= 0:
            raise FloatingPointError(
                f"RK4 stopped at step {failed} (t = {failed * dt:.6g} s): the state is not finite or "
                f"M is not positive definite")
        return out[:, :6].copy(), out[:, 6:].copy()
