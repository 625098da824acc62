"""Forward kinematics stays in the assembly mode connected to its start (issue 15).

The pose Model.forward_kinematics returns must be the end of the path X(s) with
l(X(s)) = l0 + s (l - l0) from the start (l0 its lengths), or an ArgumentError: never another
of the up to 40 poses with the same lengths.  The path is followed here on its own, in small
uniform steps each Newton-corrected (split until Newton contracts fast), through the public
API only: the reference.

Dietmaier's 6-6 platform (P. Dietmaier, "The Stewart-Gough platform of general geometry can
have 40 real postures", 1998: base and platform joints and the six lengths as published) has
40 real poses for its lengths.  The model wants the platform centre above the base joints, so
its joints are taken here in another base frame, about another platform point: a rigid motion
of each, which keeps every distance between joints of a body (checked below), so the same
machine and the same 40 poses, 30 of them above the base.
"""

import dataclasses

import numpy as np
import pytest

from stewart_sim import ArgumentError, Model
from stewart_sim.analysis.poses import poses_from_lengths
from stewart_sim.model import mechanics
from stewart_sim.model.model import SINGULARITY_LIMIT
from stewart_sim.presets import paper
from support import scaled_lengths

DIETMAIER_BASE = np.array(
    [
        [0, 0, 0],
        [1.107915, 0, 0],
        [0.549094, 0.756063, 0],
        [0.735077, -0.223935, 0.525991],
        [0.514188, -0.526063, -0.368418],
        [0.590473, 0.094733, -0.205018],
    ]
)
DIETMAIER_PLATFORM = np.array(
    [
        [0, 0, 0],
        [0.542805, 0, 0],
        [0.956919, -0.528915, 0],
        [0.665885, -0.353482, 1.402538],
        [0.478359, 1.158742, 0.107672],
        [-0.137087, -0.235121, 0.353913],
    ]
)
DIETMAIER_LENGTHS = np.array([1, 0.645275, 1.086284, 1.503439, 1.281933, 0.771071])

# the same joints in a base frame and about a platform point that put 30 of the 40 poses above
# the base (a rotation and translation of each body)
BASE = np.array(
    [
        [0.3537846230, 0.2159676916, -0.8007812403],
        [-0.2906647550, -0.1974449976, 0.0000000000],
        [-0.4572012576, -0.2313432440, -0.9246776045],
        [0.3288964727, -0.4444528686, -0.1447500857],
        [0.2166666898, 0.5135220949, -0.0461134647],
        [-0.1514817729, 0.1437513238, -0.4277453830],
    ]
)
PLATFORM = np.array(
    [
        [1.6608250111, -0.0131245288, 0.0436217871],
        [2.1160893234, 0.1897957469, 0.2585520914],
        [2.7513671966, 0.0488113993, 0.0918580010],
        [2.4289755928, -0.9996477717, 1.0296145731],
        [1.4325203123, 0.7340598711, 1.0298753306],
        [1.6781942667, -0.4577323929, 0.0803817922],
    ]
)
# two of its poses (scaled conditioning 491 and 342), to 9 decimals
POSES = np.array(
    [
        [1.200619987, -1.781954734, 0.228423327, 2.198819158, 0.135115995, 2.178378692],
        [1.189513038, -1.723105275, 0.298051677, 2.520173957, 0.157268287, 2.186962971],
    ]
)
# starts about 0.05 (m, rad) from them, from which the compiled Newton's method alone lands on
# another pose, 0.3 away, while the path from the start leads to the pose beside it
JUMPS = [
    (0, [1.209189, -1.791760, 0.267710, 2.203898, 0.094021, 2.215912]),
    (1, [1.186529, -1.737032, 0.319337, 2.551669, 0.120825, 2.141044]),
    (1, [1.212005, -1.766266, 0.338160, 2.553537, 0.141594, 2.184917]),
]


def distances(points):
    return np.linalg.norm(points[:, None, :] - points[None, :, :], axis=-1)


@pytest.fixture(scope="module")
def dietmaier():
    params = dataclasses.replace(
        paper.params(), base_joints=BASE, platform_joints=PLATFORM, home_height=1.0
    )
    return Model(params=params)


def polished(model, x, lengths):
    """x refined by plain Newton's method on l(x) = lengths (public API)."""
    for _ in range(8):
        x = x + np.linalg.solve(model.jacobian(x), lengths - model.leg_lengths(x))
    assert np.abs(model.leg_lengths(x) - lengths).max() < 1e-13
    return x


def path_end(model, x0, lengths, steps=200):
    """The end of the path of the lengths from x0's, in small steps, and the largest scaled
    condition number met; each step split until its Newton corrections shrink 20-fold."""
    l0 = model.leg_lengths(x0)
    worst = model.conditioning(x0)

    def step(x, s):
        goal = l0 + s * (lengths - l0)
        previous = np.inf
        for _ in range(10):
            d = np.linalg.solve(model.jacobian(x), goal - model.leg_lengths(x))
            size = float(np.linalg.norm(d))
            if size > 0.05 * previous and size > 1e-13:
                return None
            x, previous = x + d, size
            if np.abs(model.leg_lengths(x) - goal).max() < 1e-14:
                return x
        return None

    def cover(x, a, b, depth=14):
        nonlocal worst
        y = step(x, b)
        if y is None:
            assert depth > 0, "the reference path is stuck"
            return cover(cover(x, a, (a + b) / 2, depth - 1), (a + b) / 2, b, depth - 1)
        worst = max(worst, model.conditioning(y))
        return y

    x = np.array(x0, dtype=float)
    for k in range(steps):
        x = cover(x, k / steps, (k + 1) / steps)
    return x, worst


def compiled_newton(model, lengths, x0):
    """The compiled Newton's method alone (what forward_kinematics returned before)."""
    out, status = np.empty((1, 6)), np.empty(1, dtype=np.int64)
    assert mechanics.forward_kinematics_along(model.kinematic, lengths[None], x0, out, status) < 0
    return out[0]


def test_dietmaier_geometry_is_the_published_one(dietmaier):
    """The joints are Dietmaier's up to a rigid motion of each body; the two poses have his
    lengths; 40 poses with those lengths exist (30 of them above the base joints)."""
    np.testing.assert_allclose(distances(BASE), distances(DIETMAIER_BASE), atol=1e-9)
    np.testing.assert_allclose(distances(PLATFORM), distances(DIETMAIER_PLATFORM), atol=1e-9)
    for x in POSES:
        assert np.abs(dietmaier.leg_lengths(x) - DIETMAIER_LENGTHS).max() < 1e-8
        assert dietmaier.conditioning(x) < SINGULARITY_LIMIT


@pytest.mark.parametrize("case", range(len(JUMPS)))
def test_dietmaier_newton_jump_is_not_returned(dietmaier, case):
    """Issue 15: from a start 0.05 from a pose, Newton's method alone returned another pose
    0.3 away, without a word.  Now the pose connected to the start is returned (the one beside
    it, as the reference path says), and the report says that Newton alone had jumped."""
    j, start = JUMPS[case]
    x0 = np.array(start)
    lengths = DIETMAIER_LENGTHS
    near = polished(dietmaier, POSES[j], lengths)
    reference, worst = path_end(dietmaier, x0, lengths)
    assert worst < SINGULARITY_LIMIT  # a regular path: its end is well defined
    assert np.abs(reference - near).max() < 1e-9
    jumped = compiled_newton(dietmaier, lengths, x0)
    assert np.abs(jumped - near).max() > 0.1  # the case: Newton alone goes elsewhere
    assert np.abs(dietmaier.leg_lengths(jumped) - lengths).max() < 1e-12  # a valid pose
    report = dietmaier.forward_kinematics_report(lengths, x0=x0)
    assert np.abs(report.poses[0] - reference).max() < 1e-9
    assert report.followed[0] and report.newton_jumped[0]
    assert np.abs(dietmaier.forward_kinematics(lengths, x0=x0) - reference).max() < 1e-9


def test_dietmaier_starts_near_poses_give_the_connected_pose_or_an_error(dietmaier):
    """Starts within 0.01 (m, rad) of the two poses, seeded: each answer is the end of the
    reference path (never another pose), or an ArgumentError where that path exceeds
    SINGULARITY_LIMIT; most are answered."""
    rng = np.random.default_rng(3)
    lengths = DIETMAIER_LENGTHS
    answered = 0
    for x in POSES:
        for _ in range(4):
            x0 = x + rng.uniform(-0.01, 0.01, 6)
            reference, worst = path_end(dietmaier, x0, lengths, steps=50)
            try:
                pose = dietmaier.forward_kinematics(lengths, x0=x0)
            except ArgumentError as e:
                assert e.argument in ("leg_lengths", "x0") and "singularity" in str(e)
                assert worst > 0.9 * SINGULARITY_LIMIT
                continue
            assert np.abs(pose - reference).max() < 1e-9
            answered += 1
    assert answered >= 6


def test_start_too_near_a_singularity_is_refused(dietmaier):
    """A start whose scaled conditioning exceeds SINGULARITY_LIMIT: ArgumentError naming x0
    (there assembly modes meet: the one connected to it cannot be told)."""
    model = Model(params=paper.params())
    x0 = model.params.home_pose
    x0[5] = np.radians(89.97)  # yaw: conditioning about 6e3
    with pytest.raises(ArgumentError, match=r"x0 = .* too near a singularity.*limit 1000") as e:
        model.forward_kinematics(model.leg_lengths(x0), x0=x0)
    assert e.value.argument == "x0"


def test_path_to_a_singularity_is_refused():
    """Lengths whose pose from home lies beyond SINGULARITY_LIMIT (89.97 deg of yaw): the path
    from home reaches the limit, ArgumentError naming leg_lengths, the limit and the place."""
    model = Model(params=paper.params())
    x = model.params.home_pose
    x[5] = np.radians(89.97)
    with pytest.raises(ArgumentError, match=r"condition number reaches .* \(limit 1000\)") as e:
        model.forward_kinematics(model.leg_lengths(x))
    assert e.value.argument == "leg_lengths" and "% of the way" in str(e.value)


def test_paper_platform_far_targets_give_the_connected_pose():
    """Targets within +-80 mm / +-60 deg of home, from home: the answer is the end of the
    reference path from home.  Where it is not the target pose (the issue counted 17 in 300
    such), the target is another assembly mode of the same lengths, not the one the path from
    home reaches: seed 0 has one in its first draw."""
    model = Model(params=paper.params())
    home = model.params.home_pose
    rng = np.random.default_rng(0)
    others = 0
    for _ in range(6):
        target = home + np.r_[rng.uniform(-0.08, 0.08, 3), np.radians(rng.uniform(-60, 60, 3))]
        lengths = model.leg_lengths(target)
        reference, worst = path_end(model, home, lengths, steps=100)
        assert worst < SINGULARITY_LIMIT
        pose = model.forward_kinematics(lengths)
        assert np.abs(pose - reference).max() < 1e-9
        assert np.abs(model.leg_lengths(pose) - lengths).max() < 1e-13
        others += int(np.abs(pose - target).max() > 1e-6)
    assert others >= 1


def test_paper_platform_starts_near_another_pose():
    """Targets from random poses, each started from near another pose of the set: the answer
    is the end of the reference path from that start, or an ArgumentError where that path
    exceeds SINGULARITY_LIMIT."""
    model = Model(params=paper.params())
    home = model.params.home_pose
    rng = np.random.default_rng(5)
    poses = home + np.column_stack(
        [rng.uniform(-0.05, 0.05, (6, 3)), np.radians(rng.uniform(-40, 40, (6, 3)))]
    )
    answered = 0
    for k in range(len(poses)):
        x0 = poses[(k + 1) % len(poses)] + rng.uniform(-0.01, 0.01, 6)
        lengths = model.leg_lengths(poses[k])
        reference, worst = path_end(model, x0, lengths, steps=100)
        try:
            pose = model.forward_kinematics(lengths, x0=x0)
        except ArgumentError as e:
            assert "singularity" in str(e) and worst > 0.9 * SINGULARITY_LIMIT
            continue
        assert np.abs(pose - reference).max() < 1e-9
        answered += 1
    assert answered >= 4


def test_sampled_trajectory_keeps_newton_and_reports_it():
    """Rows 1 ms apart along a motion: Newton's answer is kept on every row (the Kantorovich
    check is not in the way of a sampled record), and poses_from_lengths says so."""
    model = Model(params=paper.params())
    t = np.linspace(0.0, 1.0, 1001)
    poses = model.params.home_pose + np.column_stack(
        [
            0.03 * np.sin(3 * t),
            0.02 * np.cos(2 * t),
            0.01 * np.sin(t),
            0.3 * np.sin(2 * t),
            -0.2 * t,
            0.4 * np.cos(t),
        ]
    )
    lengths = model.leg_lengths(poses)
    report = model.forward_kinematics_report(lengths, x0=poses[0])
    assert np.abs(report.poses - poses).max() < 1e-10
    assert not report.followed.any() and not report.newton_jumped.any()
    summary = poses_from_lengths(model, t, lengths, x0=poses[0]).summary()
    assert summary["followed_rows"] == 0 and summary["newton_jumps"] == 0


def test_jump_is_counted_by_poses_from_lengths(dietmaier):
    """poses_from_lengths over rows that include a jump case: the poses are the connected ones
    and its summary counts the followed rows and Newton's jumps."""
    j, start = JUMPS[0]
    x0 = np.array(start)
    lengths = np.vstack([dietmaier.leg_lengths(x0), DIETMAIER_LENGTHS])
    result = poses_from_lengths(dietmaier, np.array([0.0, 1.0]), lengths, x0=x0)
    assert np.abs(result.poses[1] - POSES[j]).max() < 1e-8
    summary = result.summary()
    assert summary["newton_jumps"] == 1 and summary["followed_rows"] >= 1


def test_large_machine_converges_with_a_relative_tolerance():
    """The paper's machine scaled 500 times (legs about 90 to 180 m, where the spacing of
    floats is 2.8e-14 m, above an absolute 1e-14 m): forward kinematics converges, from home
    to far poses (followed paths) and along a motion (Newton's answers kept), to a residual
    relative to the machine's size."""
    k = 500.0
    big = scaled_lengths(paper.params(), k)
    model = Model(params=big)
    rng = np.random.default_rng(1)
    poses = big.home_pose + np.column_stack(
        [rng.uniform(-0.05 * k, 0.05 * k, (4, 3)), rng.uniform(-0.5, 0.5, (4, 3))]
    )
    lengths = model.leg_lengths(poses)
    assert lengths.max() > 150 and np.spacing(lengths.max()) > 1e-14
    for x, l in zip(poses, lengths, strict=True):
        pose = model.forward_kinematics(l)
        assert np.abs(model.leg_lengths(pose) - l).max() < 1e-13 * l.max()
        assert np.abs(pose - x).max() < 1e-9 * k
    t = np.linspace(0.0, 1.0, 201)
    motion = big.home_pose + np.column_stack(
        [0.02 * k * np.sin(3 * t), 0.01 * k * t, 0 * t, 0.2 * np.sin(t), 0.1 * t, 0 * t]
    )
    report = model.forward_kinematics_report(model.leg_lengths(motion), x0=motion[0])
    assert np.abs(report.poses - motion).max() < 1e-9 * k and not report.followed.any()


@pytest.mark.parametrize("machine", ["paper", "dietmaier"])
def test_lipschitz_bound_of_the_check_holds(dietmaier, machine):
    """The Kantorovich check rests on K bounding |J(x) - J(y)| / |x - y| (dimensionless pose:
    translations over characteristic_length) within rho of x: checked on random pairs with the
    exact Jacobian (a bound, so it may be loose: at most 1 of K, at least 1 % of it)."""
    model = Model(params=paper.params()) if machine == "paper" else dietmaier
    rng = np.random.default_rng(2)
    if machine == "paper":
        spread = np.r_[0.04, 0.04, 0.02, 0.5, 0.5, 0.5]
        centres = model.params.home_pose + rng.uniform(-1, 1, (10, 6)) * spread
    else:
        centres = POSES
    scale = np.r_[np.full(3, model.characteristic_length), np.ones(3)]
    ratios = []
    for x in centres:
        (K,), (rho,) = model._lipschitz(model.leg_lengths(x)[None])
        J = model.jacobian(x) * scale
        for _ in range(30):
            d = rng.normal(size=6)
            r = rho * rng.uniform(0.01, 1.0)
            y = x + r * d / np.linalg.norm(d) * scale
            ratios.append(np.linalg.norm(model.jacobian(y) * scale - J, 2) / r / K)
    assert 0.01 < max(ratios) <= 1.0
