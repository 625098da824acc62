"""The generated code is what the derivation says: byte for byte, and numerically."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from stewart_sim import Model, Params
from stewart_sim.derive import kernels, lagrange
from stewart_sim.derive.symbols import B, GT, LEG_PARAMETERS, PLATFORM_PARAMETERS, X, Xd
from stewart_sim.generated_code import dispatch, kinematics
from stewart_sim.sampling import random_states

ROOT = Path(__file__).resolve().parent.parent


def test_generated_matches_fresh_derivation_under_two_hash_seeds():
    """`python -m stewart_sim.derive --check` passes under two PYTHONHASHSEEDs (run side by side): the
    checked-in files are what a fresh derivation writes, whatever the hash order."""
    runs = []
    for seed in ("0", "4242"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        runs.append(subprocess.Popen([sys.executable, "-m", "stewart_sim.derive", "--check"], cwd=ROOT, env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    for seed, proc in zip(("0", "4242"), runs):
        out, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, f"PYTHONHASHSEED={seed}: {out}"


def parameters_by_name(p):
    """{symbol: value} of the platform parameters and of the two_mass leg's moments, written
    here from their definitions (m1 at l1/2 from B_i, m2 at l - l2/2; derivation §11), not
    from the runtime's vectors, so that a runtime vector in the wrong order cannot pass."""
    m1, m2, l1, l2 = p.lower_leg_mass, p.upper_leg_mass, p.lower_leg_length, p.upper_leg_length
    by_name = {"m_up": p.platform_mass, "I_x": p.platform_inertia[0], "I_y": p.platform_inertia[1],
               "I_z": p.platform_inertia[2], "g": p.g,
               "S0": m1 * (l1 / 2) ** 2 + m2 * (l2 / 2) ** 2, "S1": -m2 * l2 / 2, "S2": m2,
               "Q0": m1 * l1 / 2 - m2 * l2 / 2, "Q1": m2}
    return {s: by_name[str(s)] for s in (*PLATFORM_PARAMETERS, *LEG_PARAMETERS)}


def test_runtime_parameter_vectors_follow_the_generated_names():
    """Params.platform_vector and leg_vector put each value where the generated kernels read
    the symbol of that name (1e-15 relative): a swap of S1 and S2 fails here."""
    p = Params.paper()
    expected = {str(s): v for s, v in parameters_by_name(p).items()}
    assert kinematics.PLATFORM_PARAMETERS == tuple(map(str, PLATFORM_PARAMETERS))
    assert kinematics.LEG_PARAMETERS == tuple(map(str, LEG_PARAMETERS))
    np.testing.assert_allclose(p.platform_vector(), [expected[n] for n in kinematics.PLATFORM_PARAMETERS],
                               rtol=1e-15)
    np.testing.assert_allclose(p.leg_vector("two_mass"), [expected[n] for n in kinematics.LEG_PARAMETERS],
                               rtol=1e-15)


@pytest.mark.parametrize("jacobian,angular_velocity", [("A", "paper"), ("B", "paper"), ("B", "exact")])
def test_kernels_match_sympy_evaluation(jacobian, angular_velocity):
    """One leg's J, Jdot, M, V_m xd, V_m, G and the platform's M, V_m xd, G, evaluated by sympy
    (xreplace + evalf, 30 digits) from the unsimplified expressions, equal the generated
    kernels summed the same way (1e-12 relative), at a random state."""
    params = Params.paper()
    model = Model(jacobian, angular_velocity, "two_mass", params)
    [(x, xd)] = random_states(11, params.home_pose, 1)
    leg = 2
    values = dict(zip(X, x)) | dict(zip(Xd, xd)) | dict(zip(B, params.base_joints[leg])) \
        | dict(zip(GT, params.platform_joints[leg])) | parameters_by_name(params)
    values = {k: sp.Float(float(v), 30) for k, v in values.items()}

    def evaluate(expr):
        return np.array(sp.Matrix(expr).xreplace(values).evalf(30).tolist(), dtype=float)

    sym_leg = kernels.leg_quantities(jacobian, angular_velocity)
    sym_platform = kernels.platform_quantities(angular_velocity)

    # the generated kernels for that one leg and for the platform, into zeroed arrays
    q = np.empty(9)
    kinematics.pose_coordinates(x, q)
    l, J, jd = np.empty(6), np.zeros((6, 6)), np.empty(6)
    M, c, G = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    b, gt = np.ascontiguousarray(params.base_joints), np.ascontiguousarray(params.platform_joints)
    dispatch.leg_machine_terms(model.data.form, q, xd, b, gt, params.platform_vector(),
                               params.leg_vector("two_mass"), leg, l, J, jd, M, c, G)
    M2, c2, G2 = np.zeros((6, 6)), np.zeros(6), np.zeros(6)
    dispatch.leg_terms(model.data.form, q, xd, b, gt, params.platform_vector(), params.leg_vector("two_mass"),
                       leg, l, J, M2, c2, G2)
    V = np.zeros((6, 6))
    dispatch.leg_coriolis_matrix(model.data.form, q, xd, b, gt, params.leg_vector("two_mass"), leg, V)
    Mp, cp, Gp = np.empty((6, 6)), np.empty(6), np.empty(6)
    dispatch.platform_terms(model.data.form, q, xd, params.platform_vector(), Mp, cp, Gp)
    Jdot_row = model.jacobian_dot(x, xd)[leg]

    checks = {
        "l": (l[leg], float(sp.N(sym_leg["l"].xreplace(values), 30))),
        "J": (J[leg], evaluate(sym_leg["J"]).ravel()),
        "Jdot": (Jdot_row, evaluate(sym_leg["Jdot"]).ravel()),
        "jdot_xd": (jd[leg], evaluate(sym_leg["Jdot"] * Xd).item()),
        "M_leg": (M, evaluate(sym_leg["M"])),
        "M_leg (leg_terms)": (M2, evaluate(sym_leg["M"])),
        "c_leg (leg_terms)": (c2, evaluate(sym_leg["c"]).ravel()),
        "G_leg (leg_terms)": (G2, evaluate(sym_leg["G"]).ravel()),
        "c_leg": (c, evaluate(sym_leg["c"]).ravel()),
        "G_leg": (G, evaluate(sym_leg["G"]).ravel()),
        # the kernel uses 1/2 (Mdot + dp/dX - dp/dX^T) through the top joint; this is the
        # literal Christoffel sum of derivation §6 over the symbolic M
        "V_leg (Christoffel)": (V, evaluate(lagrange.coriolis_matrix(sym_leg["M"]))),
        "M_platform": (Mp, evaluate(sym_platform["M"])),
        "c_platform": (cp, evaluate(sym_platform["c"]).ravel()),
        "G_platform": (Gp, evaluate(sym_platform["G"]).ravel()),
    }
    for name, (got, expected) in checks.items():
        scale = max(np.abs(expected).max(), 1e-300)
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * scale), name


def test_check_lists_the_files_that_differ(tmp_path):
    """The comparison behind `make check-generated` names a changed, a missing and an extra file."""
    from stewart_sim.derive.__main__ import compare
    fresh = {p.name: p.read_text() for p in (ROOT / "generated").glob("*.py")}
    for name, text in fresh.items():
        (tmp_path / name).write_text(text)
    assert compare(fresh, tmp_path) == []
    (tmp_path / "legs_A.py").write_text(fresh["legs_A.py"].replace("t1", "t2", 1))
    (tmp_path / "kinematics.py").unlink()
    (tmp_path / "stray.py").write_text("")
    assert sorted(compare(fresh, tmp_path)) == ["kinematics.py", "legs_A.py", "stray.py"]


def test_check_exits_non_zero_and_shows_the_diff(tmp_path, monkeypatch, capsys):
    """`python -m stewart_sim.derive --check` (make check-generated) exits 1, prints a unified
    diff of the differing file and names the fix; the derivation itself is replaced by the
    checked-in files to keep this fast."""
    import stewart_sim.derive.__main__ as cli
    import stewart_sim.derive.modules as modules
    fresh = {p.name: p.read_text() for p in (ROOT / "generated").glob("*.py")}
    monkeypatch.setattr(modules, "derive_all", lambda: (fresh, {}))
    for name, text in fresh.items():
        (tmp_path / name).write_text(text)
    assert cli.main(["--check", "--out", str(tmp_path)]) == 0
    (tmp_path / "dispatch.py").write_text(fresh["dispatch.py"].replace("form == 1", "form == 9", 1))
    assert cli.main(["--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "dispatch.py" in err and "make derive" in err
    assert "-    elif form == 9:" in err and "+    elif form == 1:" in err and "@@" in err
    assert cli.main(["--check", "--out", str(tmp_path / "missing")]) == 2
