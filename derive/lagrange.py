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


def coriolis_vector_through_point(energy_of_point, point, velocity_map):
    """V_m Xd for K(X, Xd) = k(t(X), D(X) Xd): the energy of a point t moving at v = D Xd.

    The same d/dt(dK/dXd) - dK/dX at Xdd = 0 as ``coriolis_vector``, by the chain rule through
    the point (k_v = dk/dv, and so on; tdot = (dt/dX) Xd, Ddot = d D/dt along Xd,
    N = d(D Xd)/dX):
        Ddot^T k_v + D^T (k_vv Ddot Xd + k_vt tdot) - (dt/dX)^T k_t - N^T k_v.
    Differentiating k in its six arguments, not in X, keeps the expressions small.  For
    variant A, D = dt/dX and N = Ddot, so the first and last terms cancel.
    """
    t = sp.Matrix(sp.symbols("t_x t_y t_z", real=True))
    v = sp.Matrix(sp.symbols("v_x v_y v_z", real=True))
    k = energy_of_point(t, v)
    k_t = sp.Matrix([sp.diff(k, ti) for ti in t])
    k_v = sp.Matrix([sp.diff(k, vi) for vi in v])
    k_vv = k_v.jacobian(v)
    k_vt = k_v.jacobian(t)
    dt_dX = point.jacobian(X)
    D_dot = time_derivative(velocity_map)
    N = (velocity_map * Xd).jacobian(X)
    c = (D_dot.T * k_v + velocity_map.T * (k_vv * (D_dot * Xd) + k_vt * (dt_dX * Xd))
         - dt_dX.T * k_t - N.T * k_v)
    at_point = dict(zip(t, point)) | dict(zip(v, velocity_map * Xd))
    return c.subs(at_point, simultaneous=True)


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
