"""Geometry (derivation §2): the joints of presets.paper.params() against Tables 1-2 and the home
leg length."""

import numpy as np
import pytest

from stewart_sim import Model
from stewart_sim.presets import paper

# Tables 1-2 are printed to 0.1 mm; derivation §2 claims agreement "to within 0.1 mm".  The printed
# digits are truncated rather than rounded in places (joint B4 x = -0.090694 m is printed
# -0.0906, T4 x = -0.091981 m is printed -0.0919), so the tolerance is a whole 0.1 mm, not 0.05 mm.
TABLE_ATOL_M = 1e-4
# derivation §2 states the home leg length as 0.26718 m (5 decimals): allow 1e-5 m.
HOME_LENGTH_ATOL_M = 1e-5


def test_platform_joints_reproduce_table1():
    p = paper.params()
    assert p.platform_joints.shape == (6, 3)
    np.testing.assert_allclose(
        p.platform_joints, paper.TABLE1_PLATFORM_JOINTS_M, rtol=0, atol=TABLE_ATOL_M
    )


def test_base_joints_reproduce_table2():
    p = paper.params()
    assert p.base_joints.shape == (6, 3)
    np.testing.assert_allclose(p.base_joints, paper.TABLE2_BASE_JOINTS_M, rtol=0, atol=TABLE_ATOL_M)


def test_joints_lie_on_circles_of_half_the_table3_values():
    """Table 3's 'radii' are diameters (derivation §2, §12): |B_i| and |T_i| are half of them
    (1e-12 m)."""
    p = paper.params()
    np.testing.assert_allclose(
        np.linalg.norm(p.base_joints, axis=1), paper.BASE_DIAMETER_M / 2, rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        np.linalg.norm(p.platform_joints, axis=1), paper.PLATFORM_DIAMETER_M / 2, rtol=0, atol=1e-12
    )


def test_joint_pair_separations():
    """Pairs B1-B2, B3-B4, B5-B6 are theta_b apart, T2-T3, T4-T5, T6-T1 theta_p apart (1e-9 deg)."""
    p = paper.params()
    ang_b = np.degrees(np.arctan2(p.base_joints[:, 1], p.base_joints[:, 0]))
    ang_t = np.degrees(np.arctan2(p.platform_joints[:, 1], p.platform_joints[:, 0]))

    def sep(a, i, j):
        return abs((a[j] - a[i] + 180.0) % 360.0 - 180.0)

    for i, j in [(0, 1), (2, 3), (4, 5)]:
        assert sep(ang_b, i, j) == pytest.approx(paper.BASE_JOINT_SEPARATION_DEG, abs=1e-9)
    for i, j in [(1, 2), (3, 4), (5, 0)]:
        assert sep(ang_t, i, j) == pytest.approx(paper.PLATFORM_JOINT_SEPARATION_DEG, abs=1e-9)


def test_home_pose():
    p = paper.params()
    np.testing.assert_array_equal(p.home_pose, [0.0, 0.0, 0.25, 0.0, 0.0, 0.0])


def test_home_leg_length_from_model():
    p = paper.params()
    l = Model("A", "exact", "massless", params=p).leg_lengths(p.home_pose)
    np.testing.assert_allclose(l, paper.HOME_LEG_LENGTH_M, rtol=0, atol=HOME_LENGTH_ATOL_M)


def test_home_leg_length_by_hand():
    """|P0 + GT_i - B_i| computed here with numpy (R = I at home), to 1e-5 m;
    Params.home_leg_lengths() gives the same (1e-15 relative)."""
    p = paper.params()
    l = np.linalg.norm(p.home_pose[:3] + p.platform_joints - p.base_joints, axis=1)
    np.testing.assert_allclose(l, paper.HOME_LEG_LENGTH_M, rtol=0, atol=HOME_LENGTH_ATOL_M)
    np.testing.assert_allclose(p.home_leg_lengths(), l, rtol=1e-15)
