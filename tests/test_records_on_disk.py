"""Records on disk (``RunOptions.records_to``) and interrupted runs' folders (issue 15): a full
disk is a clear error before the run, each run of a batch has its own files, a run that stops
leaves files cut to the rows it recorded, existing files are refused unless replacing them is
asked for, and a SIGTERM or an early Ctrl-C of ``simulate`` leaves ``partial-<run id>/``.

Static electrical model and 0.5 ms steps: the properties are about files, not dynamics."""

import errno
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from stewart_sim import ArgumentError, Machine, Model, RunOptions, SimulationError
from stewart_sim.app import cli
from stewart_sim.io import files
from stewart_sim.machine import batch
from stewart_sim.machine import machine as machine_module
from stewart_sim.presets import paper
from support import message_lines

DT = 5e-4
VOLTS = np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (300, 1))
TO_THE_STOPS = np.full((3000, 6), 60.0)  # drives every leg to its end stop in about 0.17 s


@pytest.fixture(scope="module")
def machine():
    return Machine(Model(params=paper.params()), electrical="static", end_stops="error")


def _options(prefix=None, **kw):
    return RunOptions(record_every=7, progress=False, records_to=prefix, **kw)


def _same_records(a, b):
    return all(
        np.array_equal(getattr(a, f), getattr(b, f)) for f in ("t", "x", "current", "voltage")
    )


# -- 1. a full disk ------------------------------------------------------------------------------
def test_a_full_disk_is_a_clear_error_before_the_run(machine, tmp_path, monkeypatch):
    """On a full file system the memory-mapped records died with a bus error (exit 135) in the
    middle of the run.  Their space is reserved first: no room is an ArgumentError naming
    records_to and the size needed, the run never starts, and no file is left."""

    def no_room(fd, offset, length):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def no_run(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(os, "posix_fallocate", no_room, raising=False)
    monkeypatch.setattr(machine_module.Machine, "_rk4", no_run)
    with pytest.raises(ArgumentError, match=r"records_to: no room .* 44 records need [\d.]+ KiB"):
        machine.simulate(VOLTS, DT, options=_options(tmp_path / "full"))
    assert list(tmp_path.iterdir()) == []


def test_without_fallocate_the_space_is_written(machine, tmp_path, monkeypatch):
    """Where the file system cannot reserve space (posix_fallocate unsupported), zeros are
    written over the records' size before the run: the blocks are there, the run the same."""

    def unsupported(fd, offset, length):
        raise OSError(errno.EOPNOTSUPP, os.strerror(errno.EOPNOTSUPP))

    monkeypatch.setattr(os, "posix_fallocate", unsupported, raising=False)
    streamed = machine.simulate(VOLTS, DT, options=_options(tmp_path / "run"))
    assert _same_records(streamed, machine.simulate(VOLTS, DT, options=_options()))
    info = os.stat(tmp_path / "run.records.npy")
    assert info.st_size == 128 + 44 * 36 * 8  # header, then 44 rows of 36 numbers
    if hasattr(info, "st_blocks"):
        assert info.st_blocks * 512 >= 44 * 36 * 8  # not a sparse file


# -- 2. a batch ----------------------------------------------------------------------------------
def test_each_run_of_a_batch_has_its_own_records(machine, tmp_path):
    """simulate_many(..., records_to=P) gave every run the same files (each result silently
    another's): run k records to P-k, and each result is its own run's."""
    inputs = [VOLTS, -VOLTS, 0.5 * VOLTS]
    many = batch.simulate_many(machine, inputs, DT, options=_options(tmp_path / "batch"), workers=2)
    for k, (volts, result) in enumerate(zip(inputs, many, strict=True)):
        alone = machine.simulate(volts, DT, options=_options())
        assert _same_records(result, alone), k
        on_disk = np.load(tmp_path / f"batch-{k}.records.npy")
        np.testing.assert_array_equal(on_disk[:, :6], alone.x)
        voltages = np.load(tmp_path / f"batch-{k}.voltages.npy")  # applied, then commands
        np.testing.assert_array_equal(voltages[:, :6], alone.voltage)
        np.testing.assert_array_equal(voltages[:, 6:], alone.command)
    assert not np.array_equal(many[0].x, many[1].x)
    tracked = batch.track_many(
        machine,
        [paper.experiment(n, home=paper.params().home_pose) for n in (1, 2)],
        DT,
        n_steps=40,
        options=_options(tmp_path / "track"),
    )
    assert not np.array_equal(tracked[0].x, tracked[1].x)
    assert {p.name for p in tmp_path.glob("track-*")} == {
        f"track-{k}{s}" for k in (0, 1) for s in machine_module.RECORD_FILES
    }


def test_a_batch_refuses_existing_records_before_any_run(machine, tmp_path):
    (tmp_path / "batch-1.voltages.npy").write_bytes(b"someone's")
    with pytest.raises(ArgumentError, match=r"records_to: .*batch-1\.voltages\.npy exists") as e:
        batch.simulate_many(machine, [VOLTS, VOLTS], DT, options=_options(tmp_path / "batch"))
    assert e.value.argument == "records_to"
    assert {p.name for p in tmp_path.iterdir()} == {"batch-1.voltages.npy"}  # no run started
    assert (tmp_path / "batch-1.voltages.npy").read_bytes() == b"someone's"


# -- 3. a run that stops -------------------------------------------------------------------------
def test_a_stopped_run_leaves_files_of_the_rows_it_recorded(machine, tmp_path):
    """A failed run's files had their planned rows, those never computed all zeros, and nothing
    said where it stopped: the files are cut to the rows recorded, the SimulationError names
    them and the count, and the result's arrays are those rows (views of the files)."""
    with pytest.raises(SimulationError, match="end stop") as in_memory:
        machine.simulate(TO_THE_STOPS, DT, options=_options())
    with pytest.raises(
        SimulationError,
        match=r"records_to: \S*stop\.records\.npy and \S*stop\.voltages\.npy hold the (\d+) "
        r"rows recorded \(of 430 planned\)",
    ) as streamed:
        machine.simulate(TO_THE_STOPS, DT, options=_options(tmp_path / "stop"))
    rows = len(in_memory.value.result.t)
    assert 0 < rows < 430 and f"hold the {rows} rows" in str(streamed.value)
    records = np.load(tmp_path / "stop.records.npy")
    voltages = np.load(tmp_path / "stop.voltages.npy")
    assert records.shape == (rows, 36) and voltages.shape == (rows, 12)
    assert os.path.getsize(tmp_path / "stop.records.npy") == 128 + rows * 36 * 8
    np.testing.assert_array_equal(records[:, :6], in_memory.value.result.x)
    np.testing.assert_array_equal(voltages[:, :6], in_memory.value.result.voltage)
    np.testing.assert_array_equal(voltages[:, 6:], in_memory.value.result.command)
    assert _same_records(streamed.value.result, in_memory.value.result)
    assert isinstance(streamed.value.result.x.base, np.memmap)


def test_an_interrupted_run_leaves_files_of_the_rows_it_recorded(machine, tmp_path, monkeypatch):
    """An input function that fails in the second chunk of steps (or a Ctrl-C between chunks):
    the error is the function's, and the files hold the first chunk's rows only."""
    monkeypatch.setattr(machine_module, "CHUNK_STEPS", 50)
    calls = []

    def volts(t):
        calls.append(len(t))
        if len(calls) == 3:  # 1: the check of the input, 2: steps 0-49, 3: steps 50-99
            raise RuntimeError("the sensor is gone")
        return np.tile(VOLTS[0], (len(t), 1))

    with pytest.raises(RuntimeError, match="the sensor is gone"):
        machine.simulate(volts, DT, 300, options=_options(tmp_path / "cut"))
    records = np.load(tmp_path / "cut.records.npy")
    assert records.shape == (8, 36)  # steps 0, 7, ..., 49
    whole = machine.simulate(VOLTS, DT, options=_options())
    np.testing.assert_array_equal(records[:, :6], whole.x[:8])


# -- 4. existing files and bad prefixes ----------------------------------------------------------
def test_existing_records_are_refused_unless_replacing_them_is_asked(machine, tmp_path):
    """An existing records file was overwritten without a word: refused, naming it and the way
    to allow it; with overwrite_records=True it is replaced, and the arrays of the earlier
    result (maps of the replaced file) stay valid."""
    first = machine.simulate(VOLTS, DT, options=_options(tmp_path / "run"))
    kept = first.x.copy()
    before = (tmp_path / "run.records.npy").read_bytes()
    with pytest.raises(ArgumentError, match=r"run\.records\.npy exists.*overwrite_records=True"):
        machine.simulate(-VOLTS, DT, options=_options(tmp_path / "run"))
    assert (tmp_path / "run.records.npy").read_bytes() == before
    second = machine.simulate(
        -VOLTS, DT, options=_options(tmp_path / "run", overwrite_records=True)
    )
    np.testing.assert_array_equal(first.x, kept)  # the earlier map is of the old file
    np.testing.assert_array_equal(np.load(tmp_path / "run.records.npy")[:, :6], second.x)
    assert not np.array_equal(second.x, kept)


@pytest.mark.parametrize("prefix", ["", ".", "..", "/", "runs/", b"run"])
def test_records_to_that_is_no_prefix_of_file_names_is_refused(prefix):
    """records_to="" failed with a message that did not name it; "." and "/" with numpy's
    "has an empty name"."""
    with pytest.raises(ArgumentError, match="RunOptions.records_to must be a") as e:
        RunOptions(records_to=prefix)
    assert e.value.argument == "RunOptions.records_to"


def test_overwrite_records_must_be_a_bool():
    with pytest.raises(ArgumentError, match="RunOptions.overwrite_records must be True or False"):
        RunOptions(overwrite_records="yes")


# -- 5. signals and the run folder ---------------------------------------------------------------
FOLDER_SCRIPT = textwrap.dedent("""
    import os, signal, sys, tempfile, time
    from stewart_sim.core import errors
    from stewart_sim.io import files

    out, when = sys.argv[1:3]
    if when == "staging":                      # the signal just as the staging folder appears
        mkdtemp = tempfile.mkdtemp

        def signalled(*args, **kwargs):
            made = mkdtemp(*args, **kwargs)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.5)
            return made

        tempfile.mkdtemp = signalled
    try:
        with files.RunFolder(out) as folder:
            folder.path("a.csv").write_text("1\\n")
            if when == "open":
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(600):           # the handler raises here (short sleeps: a
                    time.sleep(0.05)           # signal the OS gives another thread is handled)
    except errors.Terminated as e:
        print(f"Terminated: {e}; SIGTERM handler default again: "
              f"{signal.getsignal(signal.SIGTERM) == signal.SIG_DFL}")
""")


@pytest.mark.parametrize("when", ["open", "staging"])
def test_sigterm_abandons_an_open_run_folder(tmp_path, when):
    """A SIGTERM while a RunFolder is open (or as its staging folder is made) raises Terminated
    (a KeyboardInterrupt) in the main thread: the run is abandoned to partial-<run id>/ with its
    reason, nothing is left staged, and the default SIGTERM handler is back afterwards.  (In a
    process of its own: without the fix the signal ends the process.)"""
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-c", FOLDER_SCRIPT, str(out), when],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "Terminated: SIGTERM" in done.stdout and "default again: True" in done.stdout
    names = [p.name for p in out.iterdir()]
    assert not [n for n in names if n.startswith(".staging-")], names
    [partial] = [out / n for n in names if n.startswith("partial-")]
    assert "Terminated: SIGTERM" in (partial / "PARTIAL.txt").read_text()
    assert (partial / "a.csv").exists() == (when == "open")


def test_no_staging_folder_before_the_folder_is_entered(tmp_path):
    """The staging folder is made as the folder is entered: an interruption between the
    RunFolder and its ``with`` (where `simulate` prepares the run) leaves nothing behind."""
    folder = files.RunFolder(tmp_path / "out")
    assert list((tmp_path / "out").iterdir()) == []
    with folder:
        assert [p.name[:9] for p in (tmp_path / "out").iterdir()] == [".staging-"]


TINY = (
    '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n'
    "[run]\ndt = 5e-4\nduration = 0.005\n[output]\nplot = false\n"
)


def _partial_of(out):
    """The partial folder of an interrupted run in ``out`` (and that nothing is staged)."""
    names = [p.name for p in out.iterdir()]
    assert not [n for n in names if n.startswith(".staging-")], names
    [partial] = [out / n for n in names if n.startswith("partial-")]
    return partial


def test_sigint_as_the_staging_folder_appears_leaves_a_partial(tmp_path, monkeypatch, capsys):
    """A SIGINT just after `simulate`'s staging folder appeared left it empty and no partial
    folder: a real SIGINT, sent to this process as the folder is made, now ends the run with
    exit 130 and one line, and leaves partial-<run id>/ with its PARTIAL.txt."""
    toml, out = tmp_path / "run.toml", tmp_path / "out"
    toml.write_text(TINY)
    mkdtemp = files.tempfile.mkdtemp

    def signalled(*args, **kwargs):
        made = mkdtemp(*args, **kwargs)
        if str(kwargs.get("prefix", "")).startswith(".staging-"):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
        return made

    monkeypatch.setattr(files.tempfile, "mkdtemp", signalled)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert cli.main(["simulate", str(toml), "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert message_lines(err) == ["stewart-sim simulate: interrupted"], err
    assert "KeyboardInterrupt" in (_partial_of(out) / "PARTIAL.txt").read_text()


SCRIPT = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from stewart_sim.app import cli, runs

    toml, out, ready = sys.argv[1:4]
    write_series = runs.write_series

    def paused(*args, **kwargs):               # pause as the series are written
        Path(ready).touch()
        for _ in range(1200):                  # 60 s in short sleeps, as a write runs bytecode:
            time.sleep(0.05)                   # a SIGTERM the OS gives another thread is handled
        return write_series(*args, **kwargs)

    runs.write_series = paused
    sys.exit(cli.main(["simulate", toml, "--out", out]))
""")


def test_sigterm_in_simulate_s_write_phase_leaves_a_partial(tmp_path):
    """`simulate` sent SIGTERM as it wrote its files exited -15, leaving a .staging-* folder and
    no partial: it now leaves what an interrupted run leaves elsewhere, partial-<run id>/ with a
    PARTIAL.txt saying why (its params.json kept), nothing staged, and one line on stderr."""
    toml, out, ready = tmp_path / "run.toml", tmp_path / "out", tmp_path / "ready"
    toml.write_text(TINY)
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(toml), str(out), str(ready)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 300  # importing and loading the compiled kernels
        while not ready.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert ready.exists(), proc.communicate(timeout=60)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode in (130, 143), err  # not ended by the signal (-15)
    lines = [line for line in err.splitlines() if line.startswith("stewart-sim simulate:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "interrupted" in lines[0] or "terminated" in lines[0]
    partial = _partial_of(out)
    assert "Terminated: SIGTERM" in (partial / "PARTIAL.txt").read_text()
    assert (partial / "run.params.json").exists()
