"""Workspaces and conditioning maps (stewart_sim.analysis.workspace) against independent
computations: Monte Carlo with model.leg_lengths and joint angles from scipy's rotations, finer
grids, symmetry, and Model.conditioning; their tables and summaries (io.results.write_result)
and figures (viz.figures)."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stewart_sim import ArgumentError, Model
from stewart_sim.analysis import workspace as ws
from stewart_sim.io.files import RunFolder
from stewart_sim.io.results import write_result
from stewart_sim.model.geometry import rotation_matrices
from stewart_sim.viz.figures import (
    conditioning_figure,
    constant_orientation_figure,
    figure_of,
    orientation_figure,
)
from stewart_sim.viz.plots import save_png

N_MC = 200_000


@pytest.fixture(scope="module")
def model(params):
    return Model("A", "exact", "lumped", params=params)


@pytest.fixture(scope="module")
def limited(params):
    """Passive joints limited to 30 deg (20.7 deg at home)."""
    return Model(
        "A",
        "exact",
        "lumped",
        params=dataclasses.replace(params, joint_angle_limit=math.radians(30.0)),
    )


@pytest.fixture(scope="module")
def zero(model):
    return ws.constant_orientation(model, resolution=40)


def independent_reachable(model, poses):
    """Leg lengths by model.leg_lengths; joint angles from scipy's extrinsic xyz rotation
    (R = Rz Ry Rx) and the joint coordinates; Pz above the base joints.  The joint angles are
    computed only for the poses whose legs are in range (the others are out already), and one
    rotation serves all when every pose has the same orientation (scipy's from_euler costs ~10 us
    a pose)."""
    p = model.params
    home = model.leg_lengths(p.home_pose)
    ok = poses[:, 2] > p.base_joints[:, 2].max()
    out = np.zeros(len(poses), dtype=bool)
    x = poses[ok]
    lengths = model.leg_lengths(x)
    good = ((lengths >= home - p.leg_travel) & (lengths <= home + p.leg_travel)).all(axis=1)
    if p.joint_angle_limit < math.pi and good.any():
        x = x[good]
        angles = x[:, 3:]
        if (angles == angles[0]).all():
            R = np.broadcast_to(Rotation.from_euler("xyz", angles[0]).as_matrix(), (len(x), 3, 3))
        else:
            R = Rotation.from_euler("xyz", angles).as_matrix()
        top = x[:, None, :3] + (R @ p.platform_joints.T).transpose(0, 2, 1)  # (n, 6, 3)
        legs = top - p.base_joints
        unit = legs / np.linalg.norm(legs, axis=-1, keepdims=True)
        base = np.degrees(np.arccos(np.clip(unit[..., 2], -1, 1)))
        platform = np.degrees(np.arccos(np.clip((unit * R[:, None, :, 2]).sum(axis=-1), -1, 1)))
        limit = math.degrees(p.joint_angle_limit)
        good[good] = (base <= limit).all(axis=1) & (platform <= limit).all(axis=1)
    out[np.flatnonzero(ok)] = good
    return out


def monte_carlo(model, box, poses_of, n=N_MC, seed=1):
    """(volume, standard error) of the reachable part of box (3, 2) by uniform sampling."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(box[:, 0], box[:, 1], (n, 3))
    hit = independent_reachable(model, poses_of(u))
    box_volume = np.prod(box[:, 1] - box[:, 0])
    f = hit.mean()
    return f * box_volume, math.sqrt(f * (1 - f) / n) * box_volume


def positions_at(orientation):
    def poses(u):
        return np.column_stack([u, np.tile(orientation, (len(u), 1))])

    return poses


def orientations_at(position):
    def poses(u):
        return np.column_stack([np.tile(position, (len(u), 1)), u])

    return poses


def test_rotation_matches_scipy():
    angles = np.random.default_rng(0).uniform(-1.2, 1.2, (50, 3))
    assert np.allclose(
        rotation_matrices(angles), Rotation.from_euler("xyz", angles).as_matrix(), atol=1e-14
    )


@pytest.mark.parametrize("orientation", [(0.0, 0.0, 0.0), (0.05, -0.08, 0.3)])
def test_volume_agrees_with_monte_carlo(model, orientation):
    result = ws.constant_orientation(model, orientation, resolution=30)
    mc, se = monte_carlo(model, result.bounds, positions_at(np.array(orientation)))
    assert abs(result.volume - mc) <= 3 * se + result.volume_error
    assert result.volume_error < 5e-3 * result.volume  # the 0.5 % of the brief, by its own estimate


def test_error_estimate_bounds_a_finer_grid(model, zero):
    """The error estimate of a coarse grid (10) bounds its difference from a grid 4 times finer
    (``zero``, 40, whose own estimate is under a tenth of the coarse one's), and the finer grid's
    estimate is the smaller.  (Was 40 against 160, 10 s: the same ratio of the grids.)"""
    coarse = ws.constant_orientation(model, resolution=10, bounds=zero.bounds)
    assert abs(coarse.volume - zero.volume) <= coarse.volume_error
    assert zero.volume_error < coarse.volume_error


def test_reported_points_are_reachable_and_the_others_not(model, zero):
    poses = positions_at(zero.orientation)(
        np.stack(np.meshgrid(zero.x, zero.y, zero.z, indexing="ij"), axis=-1).reshape(-1, 3)
    )
    truth = independent_reachable(model, poses).reshape(zero.reachable.shape)
    assert zero.points.shape == (truth.sum(), 3) and zero.reachable.sum() > 1000
    assert np.array_equal(zero.reachable, truth)


def test_interval_ends_are_the_boundary(model, zero):
    """Just inside each end of each column's intervals is reachable, just outside is not (1e-7
    m)."""
    rng = np.random.default_rng(3)
    checked = 0
    for x, y in rng.uniform(-0.07, 0.07, (40, 2)):
        for z0, z1 in zero.intervals(x, y):
            inside = [[x, y, z0 + 1e-7, 0, 0, 0], [x, y, z1 - 1e-7, 0, 0, 0]]
            outside = [[x, y, z0 - 1e-7, 0, 0, 0], [x, y, z1 + 1e-7, 0, 0, 0]]
            assert independent_reachable(model, np.array(inside)).all()
            assert not independent_reachable(model, np.array(outside)).any()
            checked += 1
    assert checked > 20


def test_column_lengths_against_sampling(model, zero):
    """The exact column lengths against 20000 samples along each of a few columns."""
    z = np.linspace(zero.bounds[2, 0], zero.bounds[2, 1], 20001)
    dz = z[1] - z[0]
    for i, j in [(20, 20), (5, 17), (33, 9), (12, 30)]:
        hit = independent_reachable(
            model,
            positions_at(zero.orientation)(
                np.column_stack([np.full_like(z, zero.x[i]), np.full_like(z, zero.y[j]), z])
            ),
        )
        assert abs(hit.sum() * dz - zero.column_length[i, j]) <= 4 * dz


def test_joint_angle_limit_shrinks_and_agrees_with_monte_carlo(limited, zero):
    result = ws.constant_orientation(limited, resolution=30)
    assert result.volume < 0.9 * zero.volume
    mc, se = monte_carlo(limited, result.bounds, positions_at(np.zeros(3)))
    assert abs(result.volume - mc) <= 3 * se + result.volume_error


def test_volume_unchanged_by_a_yaw_of_both_joint_sets(params, zero):
    """Turning the base and platform joints about z by the same angle turns the workspace."""
    turn = Rotation.from_euler("z", 0.7).as_matrix()
    turned = dataclasses.replace(
        params,
        base_joints=params.base_joints @ turn.T,
        platform_joints=params.platform_joints @ turn.T,
    )
    result = ws.constant_orientation(Model(params=turned), resolution=40)
    assert abs(result.volume - zero.volume) <= zero.volume_error + result.volume_error


def test_orientation_workspace_agrees_with_monte_carlo(model, limited):
    for m in (model, limited):
        result = ws.orientation(m, resolution=24)
        mc, se = monte_carlo(m, result.bounds, orientations_at(m.params.home_pose[:3]), n=100_000)
        assert abs(result.volume - mc) <= 3 * se + result.volume_error
        truth = independent_reachable(m, orientations_at(result.position)(result.points))
        assert truth.all()


def test_conditioning_map_equals_model_conditioning(model):
    for plane in ("xz", "alpha-beta"):
        result = ws.conditioning_map(model, plane, resolution=21)
        assert result.reachable.any() and not result.reachable.all()
        poses = result.poses().reshape(-1, 6)
        truth = independent_reachable(model, poses).reshape(result.reachable.shape)
        assert np.array_equal(result.reachable, truth)
        assert np.isnan(result.condition[~result.reachable]).all()
        rng = np.random.default_rng(4)
        for i, j in rng.integers(0, 21, (30, 2)):
            if result.reachable[i, j]:
                expected = model.conditioning(result.poses()[i, j])
                assert abs(result.condition[i, j] - expected) <= 1e-12 * expected


def test_write_result_writes_csv_json_png(model, zero, tmp_path):
    cmap = ws.conditioning_map(model, resolution=11)
    with RunFolder(tmp_path) as folder:
        for result, stem in ((zero, "position"), (cmap, "map")):
            write_result(result, folder, stem)
            save_png(figure_of(result), folder.path(f"{stem}.png"))
    record = json.loads((tmp_path / "position.json").read_text())
    assert record["volume_m3"] == zero.volume and record["method"] == zero.method
    points = np.loadtxt(tmp_path / "position.csv", delimiter=",", skiprows=1)
    assert np.allclose(points, zero.points, rtol=1e-15, atol=0)
    assert (tmp_path / "position.png").read_bytes()[:4] == b"\x89PNG"
    grid = np.genfromtxt(tmp_path / "map.csv", delimiter=",", skip_header=1)
    assert np.array_equal(np.isnan(grid[:, 3]), grid[:, 2] == 0)


def test_tables_and_figures(model, zero):
    """What write_result writes, without the summary: the points table is the reachable points
    (bit for bit), the conditioning table NaN exactly where unreachable; the figures draw the
    three slices, the 3-D boundary (and a colour bar for the map)."""
    header, rows = zero.tables()[""]
    assert header == ("x_m", "y_m", "z_m")
    np.testing.assert_array_equal(np.array(rows), zero.points)
    cmap = ws.conditioning_map(model, resolution=11)
    header, rows = cmap.tables()[""]
    assert header == ("x_m", "y_m", "reachable", "condition")
    grid = np.array(rows, dtype=float)
    assert grid.shape == (121, 4) and np.array_equal(np.isnan(grid[:, 3]), grid[:, 2] == 0)
    assert 0 < grid[:, 2].sum() < 121
    fig = constant_orientation_figure(zero)
    assert len(fig.axes) == 4 and fig.axes[3].name == "3d"
    assert len(conditioning_figure(cmap).axes) == 2  # the map and its colour bar
    small = ws.orientation(model, resolution=6, bounds=[[-0.3, 0.3], [-0.3, 0.3], [-0.3, 0.3]])
    assert len(orientation_figure(small).axes) == 4
    assert len(figure_of(small).axes) == 4 and figure_of("not a result") is None


def test_write_result_refuses_what_is_not_a_result(tmp_path):
    folder = RunFolder(tmp_path)
    with pytest.raises(ArgumentError, match="result"):
        write_result("volume", folder, "x")
    with pytest.raises(ArgumentError, match="folder"):
        write_result("volume", None, "x")
    folder.abandon("test")


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda m: ws.constant_orientation(m, orientation=(0, 0)), "orientation"),
        (lambda m: ws.constant_orientation(m, orientation=(0, 1.56, 0)), "orientation"),
        (lambda m: ws.constant_orientation(m, resolution=1), "resolution"),
        (lambda m: ws.constant_orientation(m, resolution=10.0), "resolution"),
        (lambda m: ws.constant_orientation(m, bounds=[[0, 1], [0, 1]]), "bounds"),
        (lambda m: ws.constant_orientation(m, bounds=[[0, 1], [1, 0], [0.2, 0.3]]), "bounds"),
        (lambda m: ws.orientation(m, position=(0, 0, np.nan)), "position"),
        (lambda m: ws.orientation(m, bounds=[[-1, 1], [-1.6, 1.6], [-1, 1]]), "bounds"),
        (lambda m: ws.conditioning_map(m, plane="xw"), "plane"),
        (lambda m: ws.conditioning_map(m, plane="alpha-beta", extent=1.6), "extent"),
        (lambda m: ws.conditioning_map(m, center=np.zeros(5)), "center"),
    ],
)
def test_bad_inputs_name_the_argument(model, call, argument):
    with pytest.raises(ArgumentError, match=argument):
        call(model)
