"""The figures of a run (stewart_sim.viz.plots, plots.write_figures): each a returned Figure
with its axes and mathematical labels, every simulation present and distinguishable, the error
panels' data, PNG at the requested dpi, PDF and SVG, the checks of formats and dpi, the TOML
keys and the run's plumbing (app.runs.run_experiments, run_config)."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from stewart_sim import ArgumentError, ConfigError, SimulationResult
from stewart_sim.app import runs
from stewart_sim.app.config import config_from_data, load_config
from stewart_sim.io.series import SERIES_WRITERS, RunSeries
from stewart_sim.viz import plots

N = 201
T = np.linspace(0.0, 2.0, N)
HOME = np.linspace(0.5, 0.55, 6)
NAMES = ("Sim-A", "Sim-B", "exact")
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-", "svg": b"<?xml"}


def _result(k):
    wave = np.sin(np.outer(T, np.arange(1, 7)) + 0.1 * k)
    return SimulationResult(
        t=T,
        x=0.01 * wave,
        xd=0.02 * wave,
        current=0.5 * wave,
        voltage=20.0 * wave + k,
        leg_lengths=HOME + 0.011 * wave,
        leg_lengths_integrated=HOME + 0.01 * wave + 1e-4 * k,
    )


@pytest.fixture
def series():
    reference = HOME + 0.01 * np.sin(np.outer(T, np.arange(1, 7)))
    measured = {"measured": (T[::4], reference[::4] + 2e-4)}
    return RunSeries(
        T,
        {name: _result(k) for k, name in enumerate(NAMES)},
        reference,
        "test run",
        HOME,
        measured=measured,
    )


def _lines(ax):
    return {
        line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")
    }


def _distinct_styles(lines):
    pairs = [(str(line.get_color()), str(line.get_linestyle())) for line in lines]
    return len(set(pairs)) == len(pairs)


def test_leg_figure_axes_labels_and_lines(series):
    fig = plots.leg_figure(series)
    assert isinstance(fig, Figure) and len(fig.axes) == 12
    lengths, errors = fig.axes[0::2], fig.axes[1::2]
    for i, (ax, err) in enumerate(zip(lengths, errors, strict=True), start=1):
        assert ax.get_ylabel() == f"$l_{i} - l_{{{i},0}}$ (mm)"
        assert err.get_ylabel() == f"$l_{i} - l_{{{i},\\mathrm{{ref}}}}$ (mm)"
        lines = _lines(ax)
        assert set(lines) == {"reference", *NAMES, "measured"}
        assert lines["reference"].get_linestyle() == "--"
        assert _distinct_styles(lines.values())
        assert all(lines[name].get_marker() not in (None, "None", "") for name in NAMES)
        assert set(_lines(err)) == {f"{name} $-$ reference" for name in NAMES}
        assert _distinct_styles(_lines(err).values())
    assert [ax.get_xlabel() for ax in errors[-2:]] == ["$t$ (s)", "$t$ (s)"]
    assert fig.get_suptitle() == "test run"
    assert {text.get_text() for text in fig.legends[0].get_texts()} == {
        "reference",
        *NAMES,
        "measured",
    }


def test_leg_figure_data_in_mm(series):
    fig = plots.leg_figure(series)
    for i, ax in enumerate(fig.axes[0::2]):
        lines = _lines(ax)
        for name in NAMES:
            want = 1e3 * (series.results[name].leg_lengths_integrated[:, i] - HOME[i])
            np.testing.assert_allclose(lines[name].get_ydata(), want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            lines["reference"].get_ydata(),
            1e3 * (series.reference[:, i] - HOME[i]),
            rtol=0,
            atol=1e-12,
        )


def test_error_panels_are_simulation_minus_reference_in_mm(series):
    fig = plots.leg_figure(series)
    for i, err in enumerate(fig.axes[1::2]):
        lines = _lines(err)
        for name in NAMES:
            want = 1e3 * (
                series.results[name].leg_lengths_integrated[:, i] - series.reference[:, i]
            )
            line = lines[f"{name} $-$ reference"]
            np.testing.assert_array_equal(line.get_xdata(), T)
            np.testing.assert_allclose(line.get_ydata(), want, rtol=0, atol=1e-12)


def test_leg_figure_follows_the_lengths_field_and_without_reference(series):
    series.lengths = "leg_lengths"
    err = _lines(plots.leg_figure(series).axes[1])["exact $-$ reference"]
    want = 1e3 * (series.results["exact"].leg_lengths[:, 0] - series.reference[:, 0])
    np.testing.assert_allclose(err.get_ydata(), want, rtol=0, atol=1e-12)
    series.reference = None
    fig = plots.leg_figure(series)
    assert len(fig.axes) == 6 and set(_lines(fig.axes[0])) == {*NAMES, "measured"}


def test_leg_figure_older_form_still_works():
    """leg_figure(title, home, {label: (t, lengths)}) is lines_figure (the identification's
    figure)."""
    lines = {"measured": (T, HOME + 0 * T[:, None]), "fitted": (T, np.tile(HOME + 1e-3, (N, 1)))}
    fig = plots.leg_figure("old", HOME, lines)
    assert len(fig.axes) == 6 and set(_lines(fig.axes[0])) == {"measured", "fitted"}


@pytest.mark.parametrize(
    "draw, field, labels, scales",
    [
        (
            plots.pose_figure,
            "x",
            [
                "$x$ (mm)",
                "$\\alpha$ (deg)",
                "$y$ (mm)",
                "$\\beta$ (deg)",
                "$z$ (mm)",
                "$\\gamma$ (deg)",
            ],
            None,
        ),
        (plots.voltage_figure, "voltage", [f"$V_{i}$ (V)" for i in range(1, 7)], [1.0] * 6),
        (plots.current_figure, "current", [f"$I_{i}$ (A)" for i in range(1, 7)], [1.0] * 6),
    ],
)
def test_pose_voltage_current_figures(series, draw, field, labels, scales):
    fig = draw(series)
    assert isinstance(fig, Figure) and len(fig.axes) == 6
    assert [ax.get_ylabel() for ax in fig.axes] == labels
    assert [ax.get_xlabel() for ax in fig.axes[-2:]] == ["$t$ (s)", "$t$ (s)"]
    # fig.axes is row by row; the pose's components are x, y, z down the left column
    component = [0, 3, 1, 4, 2, 5] if field == "x" else list(range(6))
    scale = [1e3, 180 / np.pi, 1e3, 180 / np.pi, 1e3, 180 / np.pi] if scales is None else scales
    for ax, j, s in zip(fig.axes, component, scale, strict=True):
        lines = _lines(ax)
        assert set(lines) == set(NAMES) and _distinct_styles(lines.values())
        for name in NAMES:
            np.testing.assert_allclose(
                lines[name].get_ydata(),
                s * getattr(series.results[name], field)[:, j],
                rtol=1e-14,
                atol=1e-12,
            )


def test_simulation_styles_are_distinct():
    styles = [plots.simulation_style(k) for k in range(50)]
    assert len({(s["color"], str(s["linestyle"])) for s in styles}) == 50
    assert all(s["linestyle"] != "--" for s in styles)  # the reference's


@pytest.mark.parametrize(
    "dpi, kinds, names",
    [
        (60, ("pose",), ["run_pose.png"]),
        (300, ("voltage",), ["run_voltage.png"]),
    ],
)
def test_png_at_the_requested_dpi(series, tmp_path, dpi, kinds, names):
    """Each PNG is its figure's size in inches times the dpi.  (Was every kind at 60 dpi and the leg
    figure at 300: five figures saved, each 1-3 s; every kind, in kind order, at a requested dpi
    is checked by test_run_experiments_writes_the_figures, whose run writes them all.)"""
    written = plots.write_figures(tmp_path, "run", series, formats=("png",), dpi=dpi, kinds=kinds)
    assert [p.name for p in written] == names
    for path, kind in zip(written, kinds, strict=True):
        width, height = plots.FIGURE_KINDS[kind][1](series).get_size_inches()
        with Image.open(path) as image:
            assert image.format == "PNG"
            assert image.size == (round(width * dpi), round(height * dpi)), path.name


def test_default_png_dpi_is_150(series, tmp_path):
    """The voltage figure (10 x 8 in, the cheapest to draw) at the default dpi."""
    plots.write_figures(tmp_path, "run", series, kinds=("voltage",))
    with Image.open(tmp_path / "run_voltage.png") as image:
        assert image.size == (1500, 1200)
    assert set(SERIES_WRITERS) == {"csv", "npz"}  # figures are viz.plots', no more a series writer


def test_pdf_and_svg(series, tmp_path):
    """One kind as PDF and SVG, in the order asked, each a file of its format; the vector files
    are the same bytes again at another dpi.  (Was every kind in PDF, SVG and PNG: 14 figures
    saved, 24 s, each save 1-3 s whatever the format.  Every kind, in kind order, as PNG and PDF:
    test_run_experiments_writes_the_figures; the leg figure as SVG: test_run_config_...;
    figure_names gives the order of several kinds in several formats, as written.)"""
    written = plots.write_figures(
        tmp_path, "run", series, formats=("pdf", "svg"), dpi=40, kinds=("voltage",)
    )
    assert [p.name for p in written] == ["run_voltage.pdf", "run_voltage.svg"]
    assert plots.figure_names("run", ("pdf", "svg", "png"), ("pose", "voltage")) == [
        "run_pose.pdf",
        "run_pose.svg",
        "run_pose.png",
        "run_voltage.pdf",
        "run_voltage.svg",
        "run_voltage.png",
    ]
    for path in written:
        data = path.read_bytes()
        assert len(data) > 1000 and data.startswith(MAGIC[path.suffix[1:]]), path.name
    assert b"<svg" in (tmp_path / "run_voltage.svg").read_bytes()[:2000]
    again = tmp_path / "again"
    plots.write_figures(again, "run", series, formats=("pdf", "svg"), kinds=("voltage",), dpi=72)
    for fmt in ("pdf", "svg"):  # no dates inside, and dpi does not matter to vector formats
        assert (again / f"run_voltage.{fmt}").read_bytes() == (
            tmp_path / f"run_voltage.{fmt}"
        ).read_bytes()


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(formats=("jpg",)), "formats"),
        (dict(formats=()), "formats"),
        (dict(formats=(3,)), "formats"),
        (dict(dpi=0), "dpi"),
        (dict(dpi=-150), "dpi"),
        (dict(dpi=float("nan")), "dpi"),
        (dict(dpi=1e5), "dpi"),
        (dict(dpi="150"), "dpi"),
        (dict(dpi=True), "dpi"),
        (dict(kinds=("legz",)), "kinds"),
    ],
)
def test_bad_format_dpi_kind_refused(series, tmp_path, kwargs, argument):
    with pytest.raises(ArgumentError) as info:
        plots.write_figures(tmp_path / "out", "run", series, **kwargs)
    assert info.value.argument == argument and argument in str(info.value)
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())


def test_save_figure_checks(series, tmp_path):
    fig = plots.voltage_figure(series)
    plots.save_figure(fig, tmp_path / "v.svg")  # the format from the suffix
    assert (tmp_path / "v.svg").read_bytes().startswith(MAGIC["svg"])
    with pytest.raises(ArgumentError, match="format"):
        plots.save_figure(fig, tmp_path / "v.gif")
    with pytest.raises(ArgumentError, match="dpi"):
        plots.save_figure(fig, tmp_path / "v.png", dpi=0)


@pytest.mark.parametrize(
    "output, want",
    [
        ({}, (("png",), 150.0)),
        ({"figure_formats": ["png", "pdf"], "dpi": 300}, (("png", "pdf"), 300.0)),
        ({"figure_formats": ["SVG"], "dpi": 96.5}, (("svg",), 96.5)),
    ],
)
def test_toml_figure_keys(output, want):
    config = config_from_data({"output": output}, "run.toml")
    assert (config.figure_formats, config.dpi) == want


@pytest.mark.parametrize(
    "output, key",
    [
        ({"figure_formats": ["jpg"]}, "output.figure_formats"),
        ({"figure_formats": "png"}, "output.figure_formats"),
        ({"figure_formats": []}, "output.figure_formats"),
        ({"figure_formats": [1]}, "output.figure_formats"),
        ({"dpi": 0}, "output.dpi"),
        ({"dpi": "300"}, "output.dpi"),
        ({"dpi": True}, "output.dpi"),
        ({"dpi": 1e6}, "output.dpi"),
        ({"dpl": 300}, "output.dpl"),
    ],
)
def test_toml_bad_figure_keys(output, key):
    with pytest.raises(ConfigError) as info:
        config_from_data({"output": output}, "run.toml")
    assert key in str(info.value) and "run.toml" in str(info.value)


FAST = dict(electrical="static", dt=5e-4)


def test_run_experiments_writes_the_figures(tmp_path):
    """Every figure in both formats, in kind order; each PNG at 50 dpi (the leg figure, with its
    error panels, 10 x 11 in; the others 10 x 8 in)."""
    outcome = runs.run_experiments([1], out=tmp_path, figure_formats=("png", "pdf"), dpi=50, **FAST)
    names = {p.name for p in outcome.written}
    stems = ("experiment_1", "experiment_1_pose", "experiment_1_voltage", "experiment_1_current")
    for stem, size in zip(stems, ((500, 550), (500, 400), (500, 400), (500, 400)), strict=True):
        assert {f"{stem}.png", f"{stem}.pdf"} <= names, stem
        assert (tmp_path / f"{stem}.pdf").read_bytes().startswith(MAGIC["pdf"])
        with Image.open(tmp_path / f"{stem}.png") as image:
            assert image.format == "PNG" and image.size == size, stem
    figures = [p.name for p in outcome.written if p.suffix in (".png", ".pdf")]
    assert figures == plots.figure_names("experiment_1", ("png", "pdf"))
    assert not any(name.endswith(".svg") for name in names)


@pytest.mark.parametrize(
    "kwargs, argument", [(dict(figure_formats=("tiff",)), "figure_format"), (dict(dpi=0), "dpi")]
)
def test_run_experiments_refuses_bad_figure_options_before_running(tmp_path, kwargs, argument):
    with pytest.raises(ArgumentError) as info:
        runs.run_experiments([1], out=tmp_path / "out", **FAST, **kwargs)
    assert info.value.argument == argument
    assert not (tmp_path / "out").exists()


def test_run_config_takes_the_toml_figure_keys(tmp_path):
    """[output] figure_formats replaces the default PNG (every figure as SVG, no PNG); the
    figure_formats argument replaces the file's, and the file's dpi holds when the argument gives
    none.  (Was ["svg", "png"] in the file, then PDF by argument: 12 figures saved; now 8.)"""
    path = tmp_path / "hold.toml"
    path.write_text(
        '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n'
        '[run]\ndt = 5e-4\nduration = 0.05\n[output]\ndir = "out"\nfigure_formats = ["svg"]\n'
        "dpi = 40\n"
    )
    outcome = runs.run_config(load_config(path))
    names = {p.name for p in outcome.written}
    assert {"hold.svg", "hold_pose.svg", "hold_voltage.svg", "hold_current.svg"} <= names
    assert not any(name.endswith(".png") for name in names)
    assert (tmp_path / "out" / "hold.svg").read_bytes().startswith(MAGIC["svg"])
    outcome = runs.run_config(load_config(path), out=tmp_path / "other", figure_formats=("png",))
    assert {p.suffix for p in outcome.written if "voltage" in p.name} == {".png"}
    assert not any(p.suffix == ".svg" for p in outcome.written)
    with Image.open(
        tmp_path / "other" / "hold.png"
    ) as image:  # no reference: six panels, 10 x 8 in
        assert image.size == (400, 320)


def test_figures_of_several_runs_drawn_by_workers_are_the_ones_drawn_here(series, tmp_path):
    """write_figures_of draws the figures of two runs in two worker processes; the files are,
    byte for byte, those write_figures draws in this process (same machine, same matplotlib),
    listed run by run and kind by kind, and a RunFolder lists every one of them.  Low dpi: the
    drawing, not the pixels, is what is compared."""
    from stewart_sim.io.files import RunFolder

    runs_ = [("first", series), ("second", series)]
    here = [p for stem, s in runs_ for p in plots.write_figures(tmp_path / "here", stem, s, dpi=20)]
    folder = RunFolder(tmp_path / "workers")
    with folder:
        by_workers = plots.write_figures_of(folder, runs_, dpi=20, workers=2)
    assert [p.name for p in by_workers] == [p.name for p in here] == folder.names
    assert len(here) == 8
    for path in here:
        assert (tmp_path / "workers" / path.name).read_bytes() == path.read_bytes(), path.name


def test_the_figures_are_shared_out_by_their_drawing_time():
    """write_figures_of's shares: every job once, and for the paper's three experiments (12
    figures, two workers) neither share takes more than 55 % of the drawing time (dealt in
    turn, the one with the leg figures took 60 %)."""
    jobs = [
        ("folder", f"experiment_{n}", None, ("png",), 100, kind)
        for n in (1, 2, 3)
        for kind in plots.FIGURE_KINDS
    ]
    shares = plots._shares(jobs, 2)
    dealt = [(job[1], job[-1]) for share in shares for job in share]
    assert sorted(dealt) == sorted((job[1], job[-1]) for job in jobs)
    costs = [sum(plots.DRAW_COST[job[-1]] for job in share) for share in shares]
    assert max(costs) <= 0.55 * sum(costs), costs
    assert set(plots.DRAW_COST) == set(plots.FIGURE_KINDS)


def test_a_figure_worker_imports_neither_numba_nor_the_compiled_loop(series):
    """What a drawing worker of write_figures_of does first, importing the figures and unpickling
    its runs' series (SimulationResult objects in them), loads neither numba nor the machine's
    loop nor the model's kernels: a worker starts in the time matplotlib takes to import."""
    heavy = ("numba", "scipy.integrate", "stewart_sim.machine.loop", "stewart_sim.model.kernels")
    code = (
        "import pickle, sys; from stewart_sim.viz import plots; "
        "jobs = pickle.load(sys.stdin.buffer); "
        "print(type(jobs[0][1].results['Sim-A']).__name__, "
        f"*[m for m in {heavy!r} if m in sys.modules])"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        input=pickle.dumps([("first", series)]),
        capture_output=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    assert done.stdout.decode().split() == ["SimulationResult"], done.stdout.decode()


def test_figures_of_failed_workers_are_drawn_here(series, tmp_path, monkeypatch):
    """Workers that exit at once (a broken interpreter, say): their figures are drawn in this
    process, the same files as write_figures'."""
    monkeypatch.setattr(plots, "_DRAW_WORKER", "import sys; sys.exit(3)")
    runs_ = [("first", series), ("second", series)]
    written = plots.write_figures_of(tmp_path / "fallback", runs_, dpi=20, workers=2)
    here = [p for stem, s in runs_ for p in plots.write_figures(tmp_path / "here", stem, s, dpi=20)]
    assert [p.name for p in written] == [p.name for p in here]
    for got, want in zip(written, here, strict=True):
        assert got.read_bytes() == want.read_bytes(), got.name


@pytest.mark.parametrize("runs_", ["first", [("a", None)], [("a",)], ("a", "b")])
def test_figures_of_refuses_runs_that_are_not_stem_series_pairs(tmp_path, runs_):
    with pytest.raises(ArgumentError) as e:
        plots.write_figures_of(tmp_path, runs_)
    assert e.value.argument == "runs"


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_figures_of_refuses_a_bad_workers_count(series, tmp_path, workers):
    with pytest.raises(ArgumentError) as e:
        plots.write_figures_of(tmp_path, [("a", series), ("b", series)], workers=workers)
    assert e.value.argument == "workers"
