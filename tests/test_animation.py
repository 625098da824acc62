"""The 3-D animation of a run (stewart_sim.viz.animation): frames, the legs' drawn lengths, the
GIF, HTML and MP4 outputs, and the NPZ round trip (io.series.write_series,
io.readers.read_params)."""

import json

import numpy as np
import pytest
from PIL import Image

from stewart_sim import ArgumentError, Machine, Model, RunOptions
from stewart_sim.app import runs
from stewart_sim.io.files import RunFolder
from stewart_sim.io.readers import read_params, read_series_npz
from stewart_sim.io.series import RunSeries, params_metadata, write_series
from stewart_sim.presets import paper
from stewart_sim.viz import animation

DT = 5e-4
N_STEPS = 200  # 0.1 s, a record per ms
FPS, SPEED = (
    10,
    0.25,
)  # a frame per 25 ms of the run: 5 frames (was 9: each frame drawn costs ~0.1 s)
N_FRAMES = 5
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")
DPI = 40


@pytest.fixture(scope="module")
def model():
    return Model(params=paper.params())


@pytest.fixture(scope="module")
def result(model):
    """A short run of the paper's experiment 3 (it turns and moves the platform)."""
    trajectory = runs.experiment_trajectory(model, 3, 2 * np.pi)
    return Machine(model, electrical="static").track(
        trajectory, DT, n_steps=N_STEPS, options=RunOptions(record_every=2, progress=False)
    )


@pytest.fixture(scope="module")
def anim(result, model):
    anim = animation.animate(result, model, fps=FPS, speed=SPEED)
    yield anim
    anim._draw_was_started = True  # never saved, on purpose: no "deleted without rendering" warning


def test_frames_are_the_resampled_records(anim, result):
    times = anim.parts.times
    assert (
        len(times)
        == N_FRAMES
        == int(np.floor((result.t[-1] - result.t[0]) * FPS / SPEED + 1e-9)) + 1
    )
    assert len(list(anim.new_frame_seq())) == N_FRAMES
    np.testing.assert_allclose(np.diff(times), SPEED / FPS, rtol=1e-9)
    assert times[0] == result.t[0] and times[-1] <= result.t[-1]
    np.testing.assert_array_equal(anim.parts.poses[0], result.x[0])
    for k in range(6):  # linear interpolation of each pose component
        np.testing.assert_allclose(
            anim.parts.poses[:, k], np.interp(times, result.t, result.x[:, k]), rtol=0, atol=1e-15
        )


def test_consecutive_frames_differ(anim):
    canvas = anim.parts.figure.canvas
    images = []
    for k in range(3):
        anim.parts.draw(k)
        canvas.draw()
        images.append(np.asarray(canvas.buffer_rgba()).copy())
    for a, b in zip(images, images[1:], strict=False):
        assert np.count_nonzero(np.any(a != b, axis=-1)) > 100


def test_drawn_legs_have_the_simulated_lengths(anim, model, result):
    """Each leg's cylinder starts at B_i and its piston ends at the platform joint T_i of the
    frame's pose, both on the line B_i T_i, overlapping or meeting: the leg drawn spans
    model.leg_lengths of the frame's pose; the cylinder is the lower leg's length."""
    p = model.params
    lower, upper = p.lower_leg_length, p.upper_leg_length
    for k, pose in enumerate(anim.parts.poses):
        anim.parts.draw(k)
        lengths = model.leg_lengths(pose)
        tops = animation.platform_joints(p, pose)
        for i in range(6):
            cylinder = np.array(anim.parts.cylinders[i].get_data_3d()).T  # (2, 3)
            piston = np.array(anim.parts.pistons[i].get_data_3d()).T
            np.testing.assert_array_equal(cylinder[0], p.base_joints[i])
            np.testing.assert_allclose(piston[0], tops[i], rtol=1e-12, atol=1e-15)
            span = np.linalg.norm(piston[0] - cylinder[0])
            assert span == pytest.approx(lengths[i], rel=1e-12)
            unit = (piston[0] - cylinder[0]) / span
            c, q = cylinder[1] - cylinder[0], piston[1] - cylinder[0]  # both on the leg's line
            np.testing.assert_allclose(c, (c @ unit) * unit, atol=1e-15)
            np.testing.assert_allclose(q, (q @ unit) * unit, atol=1e-15)
            assert c @ unit == pytest.approx(min(lower, lengths[i]), rel=1e-12)
            piston_length = np.linalg.norm(piston[0] - piston[1])
            assert piston_length == pytest.approx(
                min(max(upper, lengths[i] - lower), lengths[i]), rel=1e-12
            )
            assert c @ unit + piston_length >= lengths[i] * (1 - 1e-12)  # no gap
        if k == 0:  # the first frame is the first record
            np.testing.assert_allclose(lengths, result.leg_lengths[0], rtol=1e-12)
        platform = np.array(anim.parts.platform.get_data_3d()).T
        np.testing.assert_allclose(platform[:6], tops, rtol=1e-12, atol=1e-15)
        trail = np.array(anim.parts.trail.get_data_3d()).T
        assert trail.shape == (k + 1, 3)
        np.testing.assert_array_equal(trail[-1], pose[:3])
        assert anim.parts.cursor.get_xdata()[0] == anim.parts.times[k]


def test_gif(result, model, tmp_path):
    path = tmp_path / "run.gif"
    anim = animation.animate(
        result, model, path, fps=FPS, speed=SPEED, dpi=DPI, lengths=False, trail=False
    )
    assert anim.parts.trail is None and anim.parts.cursor is None
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == N_FRAMES
        assert im.info["duration"] == pytest.approx(1000 / FPS, abs=1)
    assert not list(tmp_path.glob(".*tmp*"))


def test_html_holds_the_frames(anim, tmp_path):
    path = animation.save(anim, tmp_path / "run.html", fps=FPS, dpi=DPI)
    text = path.read_text()
    assert text.count("data:image/png;base64") == N_FRAMES
    assert "<script" in text
    assert [p.name for p in tmp_path.iterdir()] == ["run.html"]


def test_frames_drawn_by_blitting_match_a_full_draw(anim):
    """save draws the still parts once and each frame's moving artists over them: the same
    picture as a full draw but for the order of overlapping parts (the moving ones on top)."""
    frames = animation._Frames(anim.parts, DPI)
    canvas = anim.parts.figure.canvas
    with frames:
        for k in (1, N_FRAMES - 1):
            anim.parts.draw(k)
            blitted = frames.render().copy()
            for artist in frames.moving():
                artist.set_animated(False)
            canvas.draw()
            full = np.asarray(canvas.buffer_rgba())
            assert np.mean(np.any(blitted != full, axis=-1)) < 0.01
            for artist in frames.moving():
                artist.set_animated(True)
    assert not any(artist.get_animated() for artist in frames.moving())
    assert anim.parts.figure.dpi == 100


def test_to_jshtml_is_the_html_file(result, model):
    anim = animation.animate(result, model, fps=FPS, speed=SPEED, dpi=DPI)
    html = anim.to_jshtml()
    assert html.count("data:image/png;base64") == N_FRAMES and anim.to_jshtml() is html


def test_mp4_refused_without_ffmpeg(result, model, tmp_path, monkeypatch):
    from matplotlib import animation as mpl_animation

    monkeypatch.setattr(mpl_animation.writers, "is_available", lambda name: False)
    with pytest.raises(ValueError, match="ffmpeg") as e:
        animation.animate(result, model, tmp_path / "run.mp4", fps=FPS, speed=SPEED)
    assert ".gif" in str(e.value) and ".html" in str(e.value) and e.value.argument == "out"
    assert not list(tmp_path.iterdir())


@pytest.mark.skipif(
    not __import__("matplotlib.animation").animation.writers.is_available("ffmpeg"),
    reason="no ffmpeg",
)
def test_mp4_where_ffmpeg_is(anim, tmp_path):
    size = anim.parts.figure.get_size_inches().copy()
    path = animation.save(
        anim, tmp_path / "run.mp4", fps=FPS, dpi=37
    )  # odd pixel sizes: h264 evens them
    assert path.stat().st_size > 0 and [p.name for p in tmp_path.iterdir()] == ["run.mp4"]
    np.testing.assert_array_equal(anim.parts.figure.get_size_inches(), size)


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(fps=0), "fps"),
        (dict(fps=float("nan")), "fps"),
        (dict(speed=-1.0), "speed"),
        (dict(speed="2"), "speed"),
        (dict(path="run.avi"), "out"),
        (dict(path="run"), "out"),
        (dict(fps=1e6, speed=1e-6), "fps"),
    ],
)
def test_bad_arguments_are_named(result, model, tmp_path, kwargs, argument):
    if "path" in kwargs:
        kwargs["path"] = tmp_path / kwargs["path"]
    with pytest.raises(ArgumentError) as e:
        animation.animate(result, model, **kwargs)
    assert e.value.argument == argument and argument in str(e.value)


def test_npz_round_trip(result, model, tmp_path):
    """A run's NPZ (io.series.write_series into a RunFolder) carries its parameters
    (io.readers.read_params reads them back); animate_file animates it, one simulation or
    another."""
    home = model.leg_lengths(model.params.home_pose)
    series = RunSeries(
        result.t,
        {"exact": result, "copy": result},
        result.reference,
        "test",
        home,
        metadata=dict(dt=DT, home=home, **params_metadata(model.params)),
    )
    with RunFolder(tmp_path / "out") as folder:
        write_series(folder, "run", series, formats=("npz",))
    npz = tmp_path / "out" / "run.npz"
    with np.load(npz) as data:
        assert json.loads(str(data["params"]))["lower_leg_length"] == model.params.lower_leg_length
    assert read_params(npz) == model.params
    assert sorted(read_series_npz(npz)) == sorted(series.arrays())  # the series keys are unchanged
    written = animation.animate_file(npz, fps=FPS, speed=SPEED, dpi=DPI)
    assert written == tmp_path / "out" / "run.exact.gif"
    with Image.open(written) as im:
        assert im.n_frames == N_FRAMES
    out = animation.animate_file(
        npz, simulation="copy", out=tmp_path / "copy.gif", fps=2 * FPS, speed=SPEED, dpi=DPI
    )
    with Image.open(out) as im:
        assert im.n_frames == 2 * N_FRAMES - 1
    with pytest.raises(ArgumentError, match="'nope'.*exact, copy") as e:
        animation.animate_file(npz, simulation="nope")
    assert e.value.argument == "simulation"
    with pytest.raises(ArgumentError) as e:
        animation.animate_file(npz, out=tmp_path / "run.png")
    assert e.value.argument == "out"
    (tmp_path / "bad.npz").write_text("not an npz")
    for path in (tmp_path / "bad.npz", tmp_path / "missing.npz"):
        with pytest.raises(ArgumentError) as e:
            animation.animate_file(path)
        assert e.value.argument == "npz_path" and path.name in str(e.value)


def test_series_dicts(result, model, tmp_path):
    """animate takes the dict of read_series_npz (a simulation by name) or {t, x}."""
    series = {"t": result.t, "a/x": result.x, "b/x": result.x[::-1].copy()}
    first = animation.animate(series, model, fps=FPS, speed=SPEED)
    assert first.parts.simulation == "a"
    np.testing.assert_array_equal(first.parts.poses[0], result.x[0])
    second = animation.animate(series, model, fps=FPS, speed=SPEED, simulation="b")
    np.testing.assert_array_equal(second.parts.poses[0], result.x[-1])
    plain = animation.animate({"t": result.t, "x": result.x}, model.params, fps=FPS, speed=SPEED)
    np.testing.assert_array_equal(plain.parts.poses, first.parts.poses)
    for anim in (first, second, plain):
        anim._draw_was_started = True  # not saved, on purpose
    with pytest.raises(ArgumentError):
        animation.animate(series, model, simulation="c")
    with pytest.raises(ValueError, match="strictly increasing"):
        animation.animate({"t": result.t[::-1], "x": result.x}, model)
