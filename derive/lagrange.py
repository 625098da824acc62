"""Lagrange's equations: M, V_m (Christoffel form) and G (MODEL 6, [40]-[51])."""
import sympy as sp

from .symbols import X, Xd


def mass_matrix(kinetic_energy):
    """M = d^2 K / dXd^2, so that K = 1/2 Xd^T M Xd [42]."""
    return sp.hessian(kinetic_energy, list(Xd))


def time_derivative(expr):
    """d/dt of an expression in X along Xd: sum_i d(expr)/dX_i Xd_i."""
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(time_derivative)
    return sum(sp.diff(expr, xi) * vi for xi, vi in zip(X, Xd))


def coriolis_matrix(M):
    """V_m[k, j] = sum_i 1/2 (dM[k,j]/dX_i + dM[k,i]/dX_j - dM[i,j]/dX_k) Xd_i.

    The correct Christoffel form (MODEL 6, Reading): the printed [45]-[47] sum the same
    symbols over the wrong index.
    """
    n = len(X)
    dM = [M.diff(xi) for xi in X]
    return sp.Matrix(n, n, lambda k, j: sum(
        (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * Xd[i] for i in range(n)) / 2)


def coriolis_vector(kinetic_energy):
    """V_m Xd from the energy: d/dt(dK/dXd) - dK/dX with Xdd = 0."""
    momentum = sp.Matrix([sp.diff(kinetic_energy, v) for v in Xd])
    return time_derivative(momentum) - sp.Matrix([sp.diff(kinetic_energy, x) for x in X])


def gravity(potential_energy):
    """G = dP/dX [48]."""
    return sp.Matrix([sp.diff(potential_energy, x) for x in X])


def gravity_through_velocity_map(potential_of_point, point, velocity_map):
    """G = D^T dP/dt for a potential of a point t whose derivative in X the variant forms as D.

    For variant A, D = dt/dX and this is dP/dX [49]; for variant B it is the paper's rule
    [50], [51] (dl_i/dX from J_B), which is not the gradient of any potential (MODEL 5).
    """
    t = sp.Matrix(sp.symbols("t_x t_y t_z", real=True))
    force_on_point = sp.Matrix([sp.diff(potential_of_point(t), ti) for ti in t])
    return (velocity_map.T * force_on_point).subs(dict(zip(t, point)), simultaneous=True)
