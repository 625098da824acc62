"""The symbols of the derivation: state, joint positions and runtime parameters.

Every number of the paper's tables enters as one of these symbols, so the generated
functions take it as an argument and changing it needs no re-derivation.
"""

import sympy as sp

# Pose X = [Px, Py, Pz, alpha, beta, gamma] and its rate Xd (Euler-angle rates), derivation §1.
px, py, pz, alpha, beta, gamma = sp.symbols("px py pz alpha beta gamma", real=True)
X = sp.Matrix([px, py, pz, alpha, beta, gamma])
P = sp.Matrix([px, py, pz])
ANGLES = (alpha, beta, gamma)

Xd = sp.Matrix(sp.symbols("vx vy vz alpha_d beta_d gamma_d", real=True))

# One leg's joints: B_i on the base (in {B}) and GT_i on the platform (in {T}), derivation §2.
B = sp.Matrix(sp.symbols("bx by bz", real=True))
GT = sp.Matrix(sp.symbols("gtx gty gtz", real=True))

# Platform: mass m_up, principal inertia I_mf = diag(Ix, Iy, Iz) about its centre of mass, g.
m_up, I_x, I_y, I_z, g = sp.symbols("m_up I_x I_y I_z g", positive=True)
PLATFORM_PARAMETERS = (m_up, I_x, I_y, I_z, g)

# One leg as point masses m_k at distances a_k + c_k l from B_i (derivation §5) enters the energies
# only through these moments (see energy.leg_mass_moments); g is the platform's.
S0, S1, S2, Q0, Q1 = sp.symbols("S0 S1 S2 Q0 Q1", real=True)
LEG_PARAMETERS = (S0, S1, S2, Q0, Q1)

# The generated code evaluates sin and cos of the angles once per pose, not per leg.
SIN_COS = {
    sp.sin(alpha): sp.Symbol("sa", real=True),
    sp.cos(alpha): sp.Symbol("ca", real=True),
    sp.sin(beta): sp.Symbol("sb", real=True),
    sp.cos(beta): sp.Symbol("cb", real=True),
    sp.sin(gamma): sp.Symbol("sg", real=True),
    sp.cos(gamma): sp.Symbol("cg", real=True),
}
