"""Issue 15, reading files and the animation: a record CSV read in one pass (memory linear in its
rows, a bad cell deep in the file named by its line), the series readers (CSV, NPZ) naming the
file, the member or the field, and the animation streamed to its file, its frame rate, frame
count, HTML size and output refused with a clear error (the CLI: exit 2, one line)."""

import gc
import json
import os
import re
import tracemalloc
import warnings
import zipfile

import numpy as np
import pytest
from PIL import Image, ImageSequence

from stewart_sim import ArgumentError, Model
from stewart_sim.app import cli
from stewart_sim.io import readers
from stewart_sim.io.readers import (
    RECORD_CURRENT_COLUMNS,
    RECORD_LENGTH_COLUMNS,
    RECORD_VOLTAGE_COLUMNS,
    read_params,
    read_record_csv,
    read_series_csv,
    read_series_npz,
)
from stewart_sim.io.series import params_metadata
from stewart_sim.presets import paper
from stewart_sim.viz import animation
from support import message_lines

pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")
HEADER = ["t_s", *RECORD_VOLTAGE_COLUMNS, *RECORD_LENGTH_COLUMNS, *RECORD_CURRENT_COLUMNS]
DPI = 30
FPS, SPEED = 10, 0.25  # a frame per 25 ms of a 0.1 s record: 5 frames
N_FRAMES = 5


# -- record CSV ---------------------------------------------------------------------------
def record_rows(n, seed=0):
    """n rows of a plausible record (t s, voltages V, lengths mm, currents A)."""
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            1e-4 * np.arange(n),
            rng.normal(0, 5, (n, 6)),
            600 + rng.normal(0, 10, (n, 6)),
            rng.normal(0, 1, (n, 6)),
        ]
    )


def write_rows(path, rows, header=HEADER, newline="\n"):
    lines = [",".join(header)] + [",".join(f"{v:.17g}" for v in row) for row in rows]
    path.write_bytes((newline.join(lines) + newline).encode())
    return path


def test_record_csv_reads_exactly_with_any_line_ends_and_blank_lines(tmp_path):
    rows = record_rows(300)
    for newline in ("\n", "\r\n", "\r"):  # "\r" alone: more rows than newlines counted
        record = read_record_csv(write_rows(tmp_path / "rec.csv", rows, newline=newline))
        assert np.array_equal(record.t, rows[:, 0])
        assert np.array_equal(record.voltages, rows[:, 1:7])
        np.testing.assert_allclose(record.lengths, 1e-3 * rows[:, 7:13], rtol=1e-15, atol=0)
        assert np.array_equal(record.currents, rows[:, 13:])
    text = (tmp_path / "rec.csv").read_text().replace("\r", "\n").splitlines()
    blank = "\n".join(text[:50] + ["", " , ,", ""] + text[50:]) + "\n"
    (tmp_path / "blank.csv").write_text(blank)
    assert np.array_equal(read_record_csv(tmp_path / "blank.csv").t, rows[:, 0])


def test_record_csv_bad_value_deep_in_the_file_named_by_line(tmp_path):
    rows = record_rows(5000)
    path = write_rows(tmp_path / "rec.csv", rows)
    lines = path.read_text().splitlines()
    for cell, what in (("abc", "is not a number: 'abc'"), ("inf", "is not finite: 'inf'")):
        bad = list(lines)
        cells = bad[4320].split(",")  # line 4321 of the file
        cells[9] = cell  # column 10: l3_mm
        bad[4320] = ",".join(cells)
        path.write_text("\n".join(bad) + "\n")
        with pytest.raises(
            ArgumentError, match=rf"rec\.csv: line 4321, column 10 \(l3_mm\) {what}"
        ):
            read_record_csv(path)
    bad = list(lines)
    bad[3000] = bad[3000].rsplit(",", 1)[0]  # 18 cells
    path.write_text("\n".join(bad[:10] + [""] + bad[10:]) + "\n")  # a blank line before it
    with pytest.raises(ArgumentError, match=r"line 3002 has 18 columns, the header 19"):
        read_record_csv(path)
    rows[4000, 0] = rows[3999, 0]  # time stands still at data row 4000: file line 4002
    with pytest.raises(ArgumentError, match=r"line 4002, column 1 \(t_s\): time is not strictly"):
        read_record_csv(write_rows(path, rows))


def test_record_csv_memory_is_linear_in_its_rows(tmp_path):
    """Peak memory within a few times the record's own arrays (the reader used to hold every
    cell as a Python string: about ten times more)."""
    n = 10000
    path = write_rows(tmp_path / "rec.csv", record_rows(n))
    data_bytes = n * len(HEADER) * 8
    tracemalloc.start()
    try:
        record = read_record_csv(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(record.t) == n
    assert peak < 4 * data_bytes + 2**20, f"peak {peak / 2**20:.1f} MiB"


def test_series_csv_bad_cell_named(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("t_s,exact_x_m\n0,1\n0.1,x\n")
    with pytest.raises(ArgumentError, match=r"run\.csv: line 3, column 2 \(exact_x_m\) is not a"):
        read_series_csv(path)
    path.write_text("t_s,t_s\n0,1\n")
    with pytest.raises(ArgumentError, match="column 2 't_s' repeats column 1"):
        read_series_csv(path)
    path.write_text("time,a\n0,1\n")
    with pytest.raises(ArgumentError, match="lacks the column t_s"):
        read_series_csv(path)


# -- run NPZ --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def model():
    return Model(params=paper.params())


@pytest.fixture(scope="module")
def arrays(model):
    """A run's NPZ contents (as io.series.write_npz writes them): 0.1 s of a moving platform."""
    t = np.linspace(0.0, 0.1, 51)
    x = np.tile(model.params.home_pose, (len(t), 1))
    x[:, 2] += 0.01 * np.sin(40 * t)
    x[:, 5] = 0.1 * np.sin(30 * t)
    return {
        "t": t,
        "exact/x": x,
        "exact/leg_lengths": model.leg_lengths(x),
        "dt": np.asarray(2e-3),
        **{k: np.asarray(v) for k, v in params_metadata(model.params).items()},
    }


def npz(path, arrays, **changes):
    np.savez(path, **{**arrays, **changes})
    return path


def params_text(arrays, **changes):
    values = {**json.loads(str(arrays["params"])), **changes}
    return np.asarray(json.dumps({k: v for k, v in values.items() if v is not None}))


def forged_member(path, source, member, shape):
    """A copy of the NPZ ``source`` whose ``member`` declares ``shape`` (its data unchanged)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(path, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == member:
                header = f"{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"
                header += " " * (-(10 + len(header) + 1) % 64) + "\n"
                data = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode()
                data += b"\0" * 96
            zout.writestr(info.filename, data)
    return path


def test_npz_round_trip_and_animation(arrays, model, tmp_path):
    path = npz(tmp_path / "run.npz", arrays)
    assert read_params(path) == model.params
    assert sorted(read_series_npz(path)) == ["exact/leg_lengths", "exact/x", "t"]
    out = animation.animate_file(path, fps=FPS, speed=SPEED, dpi=DPI)
    with Image.open(out) as im:
        assert im.n_frames == N_FRAMES


@pytest.mark.parametrize(
    "case, message",
    [
        ("npy", r"a single \.npy array, not an NPZ"),
        ("text", "not an NPZ .*does not start as a zip archive"),
        ("newer", r"fields this stewart-sim does not know \(from_the_future\).*newer version"),
        ("list", "must be a JSON object of Params fields, got list"),
        ("lacks", "entry lacks platform_mass"),
        ("twice", "gives the field g twice"),
        ("deep", "not JSON: nested too deeply"),
        ("number", r"member 'params.npy' holds float64 values; it must hold text"),
        ("bad value", r"not valid Params: Params\.platform_mass must be"),
        ("huge", r"member 'exact/x.npy' declares shape \(1000000000000, 6\) .*holds 96 bytes"),
        ("rows", r"member 'exact/x.npy' has shape \(3, 6\): 51 rows"),
        ("pickle", "not an NPZ"),
    ],
)
def test_bad_npz_is_named(arrays, tmp_path, case, message):
    path = tmp_path / "bad.npz"
    if case == "npy":
        np.save(tmp_path / "a.npy", np.zeros(5))
        os.replace(tmp_path / "a.npy", path)
    elif case == "text":
        path.write_text("t,x\n0,1\n")
    elif case == "newer":
        npz(path, arrays, params=params_text(arrays, from_the_future=1.0))
    elif case == "list":
        npz(path, arrays, params=np.asarray("[1, 2]"))
    elif case == "lacks":
        npz(path, arrays, params=params_text(arrays, platform_mass=None))
    elif case == "twice":
        npz(path, arrays, params=np.asarray(str(arrays["params"])[:-1] + ', "g": 9.8}'))
    elif case == "deep":
        npz(path, arrays, params=np.asarray("[" * 100000 + "]" * 100000))
    elif case == "number":
        npz(path, arrays, params=np.arange(3.0))
    elif case == "bad value":
        npz(path, arrays, params=params_text(arrays, platform_mass=-1.0))
    elif case == "huge":
        forged_member(path, npz(tmp_path / "good.npz", arrays), "exact/x.npy", (10**12, 6))
    elif case == "rows":
        npz(path, arrays, **{"exact/x": arrays["exact/x"][:3]})
    elif case == "pickle":
        np.save(tmp_path / "p.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
        os.replace(tmp_path / "p.npy", path)
    with pytest.raises(ArgumentError, match=message) as e:
        animation.animate_file(path, out=tmp_path / "a.gif", fps=FPS, speed=SPEED, dpi=DPI)
    assert e.value.argument == "npz_path" and "bad.npz" in str(e.value)
    assert not (tmp_path / "a.gif").exists()


@pytest.mark.parametrize(
    "case, message",
    [
        ("npy", r"error: \S+bad\.npz: a single \.npy array"),
        ("huge", r"error: \S+bad\.npz: member 'exact/x.npy' declares shape \(1000000000000, 6\)"),
        ("newer", r"error: \S+bad\.npz: its 'params' entry has fields .*from_the_future"),
        ("fps", "--fps: fps = 1e-09 is outside 0.01 to 250"),
        ("out under a file", "--out: cannot write .*is a file, not a folder"),
        ("out a folder", "--out: .* is a folder"),
    ],
)
def test_cli_animate_bad_input_exits_2_with_one_line(arrays, tmp_path, capsys, case, message):
    path = npz(tmp_path / "bad.npz", arrays)
    args = ["--fps", "10", "--speed", "0.25", "--out", str(tmp_path / "a.gif")]
    if case == "npy":
        np.save(tmp_path / "a.npy", np.zeros(5))
        os.replace(tmp_path / "a.npy", path)
    elif case == "huge":
        forged_member(path, npz(tmp_path / "good.npz", arrays), "exact/x.npy", (10**12, 6))
    elif case == "newer":
        npz(path, arrays, params=params_text(arrays, from_the_future=1.0))
    elif case == "fps":
        args[1] = "1e-9"
    elif case == "out under a file":
        (tmp_path / "file").write_text("x")
        args[-1] = str(tmp_path / "file" / "a.gif")
    elif case == "out a folder":
        (tmp_path / "folder.gif").mkdir()
        args[-1] = str(tmp_path / "folder.gif")
    assert cli.main(["animate", str(path), *args]) == 2
    err = capsys.readouterr().err
    assert len(message_lines(err)) == 1, err
    assert err.startswith("stewart-sim animate: error: ")
    assert len(re.findall(message, err)) == 1, err


# -- the animation ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def anim(arrays, model):
    anim = animation.animate(
        {"t": arrays["t"], "x": arrays["exact/x"]}, model, fps=FPS, speed=SPEED, dpi=DPI
    )
    yield anim
    anim._draw_was_started = True  # not saved, on purpose


def test_gif_is_streamed_and_shows_each_frame(anim, tmp_path):
    """The GIF written frame by frame (each a box of changed pixels over the previous) decodes
    to the frames drawn, within the quantization of a 256-colour palette; the frames last
    1/fps s."""
    path = animation.save(anim, tmp_path / "run.gif", fps=FPS, dpi=DPI)
    frames = animation._Frames(anim.parts, DPI)
    with Image.open(path) as im, frames:
        assert im.n_frames == N_FRAMES and im.info["loop"] == 0
        durations = [f.info["duration"] for f in ImageSequence.Iterator(im)]
        assert durations == [1000 / FPS] * N_FRAMES
        for k in range(N_FRAMES):
            im.seek(k)
            anim.parts.draw(k)
            drawn = frames.render()[..., :3].astype(int)
            decoded = np.asarray(im.convert("RGB")).astype(int)
            assert decoded.shape == drawn.shape
            assert np.abs(decoded - drawn).mean() < 2.0
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]


def test_gif_memory_does_not_grow_with_the_frames(model, arrays, tmp_path, monkeypatch):
    """matplotlib's PillowWriter held every frame as a PIL image (about 1-2.4 MB each at dpi
    100, in PIL's own memory, which tracemalloc does not see): the stream holds none between
    frames.  Counted: the PIL images alive as each frame is drawn."""
    many = animation.animate(
        {"t": arrays["t"], "x": arrays["exact/x"]}, model, fps=40, speed=0.25, dpi=DPI
    )
    assert len(many.parts.times) >= 15
    alive = []
    draw = many.parts.draw

    def counting(k):
        gc.collect()
        alive.append(sum(issubclass(type(o), Image.Image) for o in gc.get_objects()))
        return draw(k)

    monkeypatch.setattr(many.parts, "draw", counting)
    animation.save(many, tmp_path / "run.gif", fps=10, dpi=DPI)
    assert max(alive) - min(alive) <= 2, alive


def test_frame_rate_and_count_limits_named(anim, arrays, model, tmp_path):
    series = {"t": arrays["t"], "x": arrays["exact/x"]}
    with pytest.raises(ArgumentError, match="outside 0.01 to 250 frames per second") as e:
        animation.animate(series, model, fps=1e-9)
    assert e.value.argument == "fps"
    with pytest.raises(ArgumentError, match=r"too fast for a \.gif.*at most 50") as e:
        animation.animate(series, model, tmp_path / "a.gif", fps=60)
    assert e.value.argument == "fps" and not list(tmp_path.iterdir())
    with pytest.raises(ArgumentError, match=r"more than 100000 \(MAX_FRAMES\): lower fps") as e:
        animation.animate(series, model, fps=200, speed=1e-4)
    assert e.value.argument == "fps"
    with pytest.raises(ArgumentError, match="outside"):
        animation.save(anim, tmp_path / "a.html", fps=1e6)


def test_html_past_its_limit_is_refused_not_cut(anim, tmp_path, monkeypatch):
    path = animation.save(anim, tmp_path / "run.html", fps=FPS, dpi=DPI)
    assert path.read_text().count("data:image/png;base64") == N_FRAMES
    monkeypatch.setattr(animation, "HTML_EMBED_LIMIT_MB", 0.001)
    with pytest.raises(
        ArgumentError, match=r"past the 0\.001 MB limit \(HTML_EMBED_LIMIT_MB\)"
    ) as e:
        animation.save(anim, tmp_path / "big.html", fps=FPS, dpi=DPI)
    assert e.value.argument == "fps" and "lower dpi" in str(e.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.html"]


def test_unwritable_out_named_before_drawing(arrays, model, tmp_path):
    series = {"t": arrays["t"], "x": arrays["exact/x"]}
    (tmp_path / "file").write_text("x")
    (tmp_path / "folder.gif").mkdir()
    for out, message in (
        (tmp_path / "file" / "deeper" / "a.gif", "is a file, not a folder"),
        (tmp_path / "folder.gif", "is a folder"),
    ):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with pytest.raises(ArgumentError, match=message) as e:
                animation.animate(series, model, out, fps=FPS, speed=SPEED, dpi=DPI)
            gc.collect()
        assert e.value.argument == "out" and str(out) in str(e.value)
        assert not [w for w in caught if "deleted without rendering" in str(w.message)]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_out_folder_named(arrays, model, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(ArgumentError, match="is not writable") as e:
            animation.animate(
                {"t": arrays["t"], "x": arrays["exact/x"]}, model, folder / "a.gif", fps=FPS
            )
        assert e.value.argument == "out"
    finally:
        folder.chmod(0o700)


def test_failed_write_names_out_and_leaves_nothing(anim, tmp_path, monkeypatch):
    """A write that fails midway (a full disk) names out; no partial file is left."""

    def full(self, rgba):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(animation._GifStream, "add", full)
    with pytest.raises(ArgumentError, match="writing .*run.gif.* failed: No space left") as e:
        animation.save(anim, tmp_path / "run.gif", fps=FPS, dpi=DPI)
    assert e.value.argument == "out" and not list(tmp_path.iterdir())


def test_read_series_npz_of_the_readers_module_names_the_file(tmp_path):
    path = tmp_path / "x.npz"
    path.write_bytes(b"")
    with pytest.raises(ArgumentError, match=r"x\.npz: not an NPZ") as e:
        readers.read_series_npz(path)
    assert e.value.argument == "path"
