"""The sweep's edges (issue 15): schedulers that never answer, have no worker or are not Dask;
large plans checked in a few runs; nan, inf and overflowing distributions refused by key; a
read-only --out; a partial file edited to hold nan or inf; input files edited between an
interruption and the resume.

Runs are tiny (the paper's machine, electrical "static", 0.01 s of constant voltage); most
tests build plans only."""

import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from stewart_sim.analysis.metrics import METRICS
from stewart_sim.app import sweep
from stewart_sim.app.cli import main
from stewart_sim.app.sweep import execute
from stewart_sim.app.sweep import plan as plan_module
from stewart_sim.app.sweep.partial import PartialFile
from stewart_sim.app.sweep.plan import PARTIAL_NAME, sample_values
from stewart_sim.app.sweep.runs import RunRow
from stewart_sim.core.errors import ArgumentError, ConfigError
from support import message_lines

VOLTAGE = """
[model]
electrical = "static"
[input]
kind = "voltage"
voltage = [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
[run]
dt = 5e-4
duration = 0.01
[output]
plot = false
"""
MASSES = '[sweep]\n"params.platform_mass" = [1.0, 1.2, 1.4]\n'


def _file(folder: Path, text: str, name: str = "sweep.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _server(reply: bytes | None) -> tuple[str, socket.socket]:
    """A local TCP server on its own thread that accepts connections and sends ``reply`` (None:
    never answers); its tcp:// address and socket."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:  # closed by the test
                return
            held.append(conn)
            if reply is not None:
                conn.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    return f"tcp://127.0.0.1:{server.getsockname()[1]}", server


# -- 1. a scheduler that never answers, or has no worker ------------------------------------
def test_a_scheduler_that_never_answers_times_out_naming_it(tmp_path):
    pytest.importorskip("distributed")
    address, server = _server(None)
    try:
        with pytest.raises(ArgumentError, match=rf"{address} did not answer within 1 s") as e:
            sweep.run_sweep(
                _file(tmp_path, VOLTAGE + MASSES),
                out=tmp_path / "out",
                scheduler=address,
                scheduler_timeout=1,
            )
        assert e.value.argument == "scheduler" and "scheduler_timeout" in str(e.value)
    finally:
        server.close()
    for bad in (0, -1.0, float("inf"), "20s", True):
        with pytest.raises(ArgumentError, match="scheduler_timeout"):
            sweep.run_sweep(tmp_path / "sweep.toml", scheduler=address, scheduler_timeout=bad)
    with pytest.raises(ArgumentError, match="workers_timeout"):
        sweep.run_sweep(tmp_path / "sweep.toml", workers_timeout=float("nan"))


def test_a_scheduler_without_workers_says_so_then_times_out(tmp_path):
    distributed = pytest.importorskip("distributed")
    lines: list[str] = []
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        with pytest.raises(
            ArgumentError, match=rf"{address} has no worker: none joined within 1 s"
        ):
            sweep.run_sweep(
                _file(tmp_path, VOLTAGE + MASSES),
                out=tmp_path / "out",
                scheduler=address,
                workers_timeout=1,
                log=lines.append,
            )
    assert any("no worker yet: waiting up to 1 s" in line for line in lines), lines


# -- 2. a server that is not Dask ------------------------------------------------------------
def test_a_server_that_is_not_dask_is_named(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = _file(tmp_path, VOLTAGE + MASSES)
    # an HTTP reply: its first 8 bytes read as a frame length of 3 EiB (the MemoryError of old)
    address, server = _server(b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello" * 4)
    try:
        with pytest.raises(ArgumentError, match=rf"{address} is not a Dask scheduler"):
            sweep.run_sweep(path, out=tmp_path / "out", scheduler=address, scheduler_timeout=5)
    finally:
        server.close()
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:  # a worker's address is Dask, but not a scheduler
        worker = next(iter(cluster.scheduler.workers))
        with pytest.raises(ArgumentError, match="is not a Dask scheduler: it answers as a Dask W"):
            execute.probe_scheduler(worker, 5.0)
        assert execute.probe_scheduler(cluster.scheduler_address, 5.0)["type"] == "Scheduler"


def test_the_cli_says_so_in_one_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    address, server = _server(b"\xff" * 64)
    try:
        code = main(["sweep", str(_file(tmp_path, VOLTAGE + MASSES)), "--scheduler", address])
    finally:
        server.close()
    err = message_lines(capsys.readouterr().err)
    assert code == 2 and len(err) == 1 and "is not a Dask scheduler" in err[0], err


# -- 3. a large plan is checked in a few runs --------------------------------------------------
def _counting(monkeypatch) -> list[int]:
    """The run indices plan_sweep builds a Config of."""
    built: list[int] = []
    real = plan_module.run_config_of

    def counted(path, data, index, values):
        built.append(index)
        return real(path, data, index, values)

    monkeypatch.setattr(plan_module, "run_config_of", counted)
    return built


def test_a_plan_of_1e5_runs_checks_a_few(tmp_path, monkeypatch):
    built = _counting(monkeypatch)
    names = (
        "params.platform_mass",
        "params.motor_resistance",
        "params.screw_lead",
        "run.duration",
        "params.motor_inductance",
    )
    paper = {"params.screw_lead": 0.002, "params.motor_inductance": 1e-4}
    rows = []
    for name in names:
        base = paper.get(name, 1.0 if "mass" in name else 0.7 if "resistance" in name else 0.01)
        rows.append(f'"{name}" = [{", ".join(repr(base * (1 + k / 20)) for k in range(10))}]')
    plan = sweep.plan_sweep(_file(tmp_path, VOLTAGE + "[sweep]\n" + "\n".join(rows) + "\n"))
    # the old check built all 100,000 Configs (about 6 ms of CPU each: 10 min); now run 0 and
    # each other value of each name once: 1 + 5 x 9
    assert len(plan.values) == 100_000
    assert sorted(built) == plan.checked and len(built) == 1 + 5 * 9
    # the value of a name appears in a checked run, with the other names at their first value
    for name, values in plan.product.items():
        assert {plan.values[i][name] for i in plan.checked} == set(values)


def test_a_bad_value_is_still_found_with_its_run(tmp_path, monkeypatch):
    # the product: the 7th value of the last name (stride 1): run 6
    text = VOLTAGE + (
        "[sweep]\n"
        + '"params.platform_mass" = [1.0, 1.1]\n'
        + '"params.motor_resistance" = [0.6, 0.7]\n'
        + '"params.screw_lead" = [0.002, 0.002, 0.002, 0.002, 0.002, 0.002, -0.002, 0.002]\n'
    )
    with pytest.raises(ConfigError, match=r"sweep run 6 \(.*params.screw_lead = -0.002\)"):
        sweep.plan_sweep(_file(tmp_path, text, "product.toml"))
    # Monte Carlo: the rare negative draw of 3000 samples (its run named), found by checking
    # each name's smallest and largest draw rather than all 3000
    built = _counting(monkeypatch)
    mc = (
        VOLTAGE + "[sweep.random]\nseed = 5\nsamples = 3000\n"
        '"params.platform_mass" = {distribution = "normal", mean = 1.0, std = 0.3}\n'
        '"params.motor_resistance" = {distribution = "uniform", low = 0.6, high = 0.8}\n'
    )
    random = {
        "params.platform_mass": {"distribution": "normal", "mean": 1.0, "std": 0.3},
        "params.motor_resistance": {"distribution": "uniform", "low": 0.6, "high": 0.8},
    }
    masses = np.array([sample_values(random, 5, i)["params.platform_mass"] for i in range(3000)])
    assert 0 < (masses <= 0).sum() < 10  # a rare bad draw: checking run 0 would miss it
    worst = int(np.argmin(masses))
    with pytest.raises(ConfigError, match=rf"sweep run {worst} \(params.platform_mass = -"):
        sweep.plan_sweep(_file(tmp_path, mc, "mc.toml"))
    assert len(built) <= 5


def test_a_combination_refused_stops_the_sweep_at_its_run(tmp_path):
    """Each value alone is valid, their combination is not: refused as the run starts."""
    text = VOLTAGE + '[sweep]\n"run.dt" = [5e-4, 1e-3]\n"run.duration" = [0.01, 8e-4]\n'
    path = _file(tmp_path, text)
    assert sweep.plan_sweep(path).checked == [0, 1, 2]  # run 3 (1e-3, 8e-4) is not among them
    with pytest.raises(ConfigError, match=r"sweep run 3 .*run.duration = 0.0008 s is shorter"):
        sweep.run_sweep(path, out=tmp_path / "out", workers=1)
    kept = (tmp_path / "out" / PARTIAL_NAME).read_text().splitlines()[2:]
    assert sorted(int(line.split(",")[0]) for line in kept) == [0, 1, 2]


# -- 4. nan, inf and overflowing distributions -------------------------------------------------
NONFINITE = [
    (  # not swept: refused by the check of run 0 (the definition's hash took it before)
        '[params]\nplatform_mass = nan\n[sweep]\n"params.motor_resistance" = [0.7]\n',
        r"sweep run 0 \(params.motor_resistance = 0.7\): params.platform_mass",
    ),
    ('[sweep]\n"params.platform_mass" = [1.0, nan]\n', r'sweep."params.platform_mass"\[1\] = nan'),
    ('[sweep]\n"params.platform_mass" = [inf]\n', r'sweep."params.platform_mass"\[0\] = inf'),
    ('[sweep]\n"params.platform_mass" = [-1e400]\n', r'sweep."params.platform_mass"\[0\] = -inf'),
    (
        '[sweep]\n"input.voltage" = [[2.0, 2.0, 2.0, 2.0, 2.0, nan]]\n',
        r'sweep."input.voltage"\[0\] = \[2.0.*nan is not a finite number',
    ),
    (
        '[sweep]\n"params.platform_mass" = [1' + "0" * 400 + "]\n",
        r'sweep."params.platform_mass"\[0\] = 10000.*digits\).*too large for a float',
    ),
    (
        '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = "normal", '
        "mean = 1" + "0" * 400 + ", std = 1.0}\n",
        r'sweep.random."params.platform_mass".mean must be a finite number, got integer 1000',
    ),
    (
        '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = "normal", '
        "mean = 1.0, std = inf}\n",
        r'sweep.random."params.platform_mass".std must be a finite number, got float inf',
    ),
    (
        '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = '
        '"uniform", low = -1e308, high = 1.7e308}\n',
        r'sweep.random."params.platform_mass": high - low = .* overflows a float',
    ),
    (
        '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = "normal", '
        "mean = 1e308, std = 1e307}\n",
        r'sweep.random."params.platform_mass": mean = 1e\+308, std = 1e\+307 draws values that '
        "overflow",
    ),
    (
        "[sweep.random]\nseed = 1\nsamples = 1" + "0" * 400 + "\n"
        '"params.platform_mass" = {distribution = "normal", mean = 1.0, std = 0.1}\n',
        r"the sweep has 10000.*\(401 digits\) runs, more than 1e\+06",
    ),
]


@pytest.mark.parametrize("table, match", NONFINITE)
def test_nonfinite_or_overflowing_values_are_refused_by_key(tmp_path, capsys, table, match):
    path = _file(tmp_path, VOLTAGE + table)
    with pytest.raises(ConfigError, match=match):
        sweep.plan_sweep(path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = message_lines(capsys.readouterr().err)
    assert len(err) == 1 and str(path) in err[0], err


# -- 5. a read-only --out ----------------------------------------------------------------------
def _read_only_folder(tmp_path: Path) -> Path:
    """A folder this process cannot write into: a chmod 0o555 one, or (as root, who writes
    into those) /sys, which no one writes files into."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        (folder / "probe").touch()
    except OSError:
        return folder
    if Path("/sys").is_dir():
        try:
            (Path("/sys") / "stewart-sim-probe").touch()
        except OSError:
            return Path("/sys")
    pytest.skip("no folder that this process cannot write into")


def test_a_read_only_out_exits_2_naming_the_folder(tmp_path, capsys):
    folder = _read_only_folder(tmp_path)
    path = _file(tmp_path, VOLTAGE + MASSES)
    try:
        with pytest.raises(ArgumentError, match=rf"cannot write into {folder}") as e:
            sweep.run_sweep(path, out=folder)
        assert e.value.argument == "out"
        assert main(["sweep", str(path), "--out", str(folder)]) == 2
        err = message_lines(capsys.readouterr().err)
        assert len(err) == 1 and f"cannot write into {folder}" in err[0], err
    finally:
        if folder.is_relative_to(tmp_path):
            folder.chmod(0o755)


# -- 6. a partial file edited to hold nan or inf -----------------------------------------------
def test_partial_rows_with_nan_or_inf_are_computed_again(tmp_path, monkeypatch):
    path = _file(tmp_path, VOLTAGE + MASSES)
    out = tmp_path / "out"
    first = sweep.run_sweep(path, out=tmp_path / "reference", workers=1)
    reference = (tmp_path / "reference" / "sweep.csv").read_text()
    plan = first.plan
    rows = {r["run"]: RunRow(r["run"], r["status"], {k: r[k] for k in METRICS}) for r in first.rows}
    rows[0].metrics["peak_current_A"] = float("nan")  # the edits
    rows[1].metrics["peak_voltage_V"] = float("inf")
    out.mkdir()
    partial = PartialFile(out, plan)
    partial.start(rows)
    partial.close()
    text = (out / PARTIAL_NAME).read_text()
    assert ",nan," in text and ",inf," in text

    ran: list[int] = []
    real = execute.run_one
    monkeypatch.setattr(execute, "run_one", lambda *args: ran.append(args[2]) or real(*args))
    lines: list[str] = []
    outcome = sweep.run_sweep(path, out=out, workers=1, log=lines.append)
    assert sorted(ran) == [0, 1] and outcome.reused == 1 and outcome.computed == 2
    assert any(
        "2 row(s) not reused, computed again (run 0: peak_current_A = nan is not a finite" in line
        for line in lines
    ), lines
    written = (out / "sweep.csv").read_text()
    assert written == reference and "nan" not in written and "inf" not in written


# -- 7. an edited input file ---------------------------------------------------------------------
def test_an_edited_input_file_makes_the_partial_file_not_reused(tmp_path):
    volts = tmp_path / "volts.csv"
    volts.write_text("v1,v2,v3,v4,v5,v6\n" + "2,2,2,2,2,2\n" * 20)
    text = VOLTAGE.replace(
        "voltage = [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]", 'file = "volts.csv"'
    ).replace("duration = 0.01\n", "")
    path = _file(tmp_path, text + MASSES)
    old = sweep.plan_sweep(path)
    out = tmp_path / "out"
    out.mkdir()
    partial = PartialFile(out, old)
    partial.start({0: RunRow(0, "ok", dict.fromkeys(METRICS))})
    partial.close()
    assert PartialFile(out, sweep.plan_sweep(path)).read().keys() == {0}  # same file: reused

    volts.write_text("v1,v2,v3,v4,v5,v6\n" + "3,3,3,3,3,3\n" * 20)  # same size, other volts
    new = sweep.plan_sweep(path)
    assert new.digest != old.digest and new.definition() == old.definition()
    again = PartialFile(out, new)
    assert again.read() == {} and again.discarded

    # a file named by a swept value counts too
    other = tmp_path / "other.csv"
    other.write_text("v1,v2,v3,v4,v5,v6\n" + "1,1,1,1,1,1\n" * 20)
    swept = _file(tmp_path, text + '[sweep]\n"input.file" = ["volts.csv", "other.csv"]\n', "f.toml")
    before = sweep.plan_sweep(swept).digest
    other.write_text("v1,v2,v3,v4,v5,v6\n" + "1,1,1,1,1,1\n" * 21)
    assert sweep.plan_sweep(swept).digest != before
    assert set(plan_module.input_files(swept, new.data, {"x": ["other.csv"]})) == {
        "volts.csv",
        "other.csv",
    }
