"""Sweeps and Monte Carlo (stewart_sim.app.sweep): each row equals the run built by hand from
its values, local threads and a Dask cluster give the same table to the bit, an interrupted
sweep resumes with only its missing runs, samples are reproducible, bad definitions are refused
by key.

The paper's machine, electrical "static", dt 5e-4 s, 0.6 s runs (past metrics.TRANSIENT_S, so
that the tracking error after the transient is tested too).  The sweep figure (sweep.png) is
drawn where a test checks it; the other sweeps say [output] plot = false (not part of the
sweep's definition: the same digest, the same sweep.csv)."""

import dataclasses
import math
import sys

import numpy as np
import pytest

from stewart_sim import Machine, Model, RunOptions
from stewart_sim.analysis.metrics import METRICS, TRANSIENT_S, cost
from stewart_sim.app import runs, sweep
from stewart_sim.app.config import default_record_every
from stewart_sim.app.sweep import execute
from stewart_sim.app.sweep.plan import PARTIAL_NAME
from stewart_sim.core.errors import ArgumentError, ConfigError
from stewart_sim.machine.controllers import LegLoop
from stewart_sim.presets import paper

DT, DURATION = 5e-4, 0.6
N_STEPS, RECORD_EVERY = 1200, 2
assert default_record_every(DT) == RECORD_EVERY
BASE = f"""
[model]
electrical = "static"
[input]
kind = "experiment"
number = 2
[controller]
kp = 40000.0
[run]
dt = {DT}
duration = {DURATION}
"""
PRODUCT = """
[sweep]
"params.platform_mass" = [1.0, 1.5]
"controller.kp" = [20000.0, 40000.0]
"""
VOLTAGE = f"""
[model]
electrical = "static"
[input]
kind = "voltage"
voltage = [2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
[run]
dt = {DT}
duration = 0.2
"""
RANDOM = """
[sweep.random]
seed = 2012
samples = 6
"params.platform_mass" = {distribution = "normal", mean = 1.1324, std = 0.05}
"params.motor_resistance" = {distribution = "uniform", low = 0.6, high = 0.8}
"""
NO_PLOT = "\n[output]\nplot = false\n"
TRACKED = [
    "E_mm",
    "rms_error_mm",
    "max_error_mm",
    "peak_voltage_V",
    "peak_current_A",
    "peak_thrust_N",
    *(f"final_l{i}_mm" for i in range(1, 7)),
]


def _file(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def product(tmp_path_factory):
    """The 2 x 2 product sweep run locally (no figure): (file, outcome, sweep.csv text)."""
    tmp = tmp_path_factory.mktemp("product")
    path = _file(tmp, BASE + PRODUCT + NO_PLOT)
    outcome = sweep.run_sweep(path, out=tmp / "local", workers=2)
    return path, outcome, (tmp / "local" / "sweep.csv").read_text()


def _by_hand(machine, result, tracking):
    """The metrics from their definitions, not through sweep."""
    home = machine.model.leg_lengths(machine.model.params.home_pose)
    lengths = result.leg_lengths_integrated
    m = {
        "peak_voltage_V": np.abs(result.voltage).max(),
        "peak_current_A": np.abs(result.current).max(),
    }
    m["peak_thrust_N"] = machine.actuator.K_t / machine.actuator.K_a * m["peak_current_A"]
    m.update({f"final_l{i + 1}_mm": 1e3 * (lengths[-1, i] - home[i]) for i in range(6)})
    if tracking:
        keep = result.t >= TRANSIENT_S
        error = (lengths - result.reference)[keep]
        m.update(
            E_mm=cost(lengths, result.reference),
            rms_error_mm=1e3 * np.sqrt(np.mean(error**2)),
            max_error_mm=1e3 * np.abs(error).max(),
        )
    return m


def test_product_rows_equal_runs_built_by_hand(product):
    path, outcome, text = product
    assert outcome.plan.kind == "product" and outcome.computed == 4 and outcome.failed == 0
    expected = [(1.0, 2e4), (1.0, 4e4), (1.5, 2e4), (1.5, 4e4)]  # itertools.product order
    assert [(r["params.platform_mass"], r["controller.kp"]) for r in outcome.rows] == expected
    assert [r["run"] for r in outcome.rows] == [0, 1, 2, 3]
    for row, (mass, kp) in zip(outcome.rows, expected, strict=True):
        model = Model(
            "A", "exact", "lumped", params=dataclasses.replace(paper.params(), platform_mass=mass)
        )
        machine = Machine(model, "static")
        result = machine.track(
            runs.experiment_trajectory(model, 2, math.pi),
            DT,
            controller=LegLoop(kp=kp),
            n_steps=N_STEPS,
            options=RunOptions(record_every=RECORD_EVERY),
        )
        hand = _by_hand(machine, result, tracking=True)
        assert row["status"] == "ok" and row["end_stop_legs"] == 0
        for key in TRACKED:  # the same computation: equal to rounding, 1e-12 relative
            assert row[key] == pytest.approx(hand[key], rel=1e-12, abs=1e-12), key
    # the gain matters (E falls as kp doubles) and the table is ordered, with one column per name
    assert outcome.rows[1]["E_mm"] < outcome.rows[0]["E_mm"]
    lines = text.splitlines()
    assert lines[0].split(",")[:4] == ["run", "params.platform_mass", "controller.kp", "status"]
    assert len(lines) == 5 and [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2", "3"]
    out = outcome.written[0].parent
    assert {p.name for p in outcome.written} == {
        "sweep.csv",
        "sweep.json",
    }  # plot = false: no sweep.png
    assert not (out / PARTIAL_NAME).exists()


def test_dask_cluster_gives_the_same_table(product, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, _, local_text = product
    with distributed.Client(
        processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None
    ) as client:
        outcome = sweep.run_sweep(
            path, out=tmp_path / "dask", scheduler=client, chunk_size=3
        )  # chunks of 3 and 1
        default = sweep.run_sweep(path, out=tmp_path / "dask-default", scheduler=client)
    assert outcome.settings["tasks"] == 2 and outcome.settings["chunk_size"] == 3
    assert default.settings["chunk_size"] == 1  # max(1, 4 // (4 * 2 threads))
    assert (tmp_path / "dask" / "sweep.csv").read_text() == local_text
    assert (tmp_path / "dask-default" / "sweep.csv").read_text() == local_text


def test_monte_carlo_is_reproducible_and_equals_simulate_by_hand(tmp_path):
    path = _file(tmp_path, VOLTAGE + NO_PLOT + "[sweep]\n" + RANDOM)
    outcome = sweep.run_sweep(path, out=tmp_path / "a", workers=2)
    assert outcome.plan.kind == "monte-carlo" and len(outcome.rows) == 6 and outcome.failed == 0
    for i, row in enumerate(outcome.rows):  # sample i from its own stream, names in sorted order
        rng = np.random.default_rng(np.random.SeedSequence(2012, spawn_key=(i,)))
        resistance, mass = rng.uniform(0.6, 0.8), rng.normal(1.1324, 0.05)
        assert (row["params.platform_mass"], row["params.motor_resistance"]) == (mass, resistance)
        params = dataclasses.replace(
            paper.params(), platform_mass=mass, motor_resistance=resistance
        )
        machine = Machine(Model(params=params), "static")
        result = machine.simulate(
            np.full((400, 6), 2.0), DT, options=RunOptions(record_every=RECORD_EVERY)
        )
        hand = _by_hand(machine, result, tracking=False)
        for key in hand:
            assert row[key] == pytest.approx(hand[key], rel=1e-12, abs=1e-12), key
        assert row["E_mm"] is None and row["rms_error_mm"] is None  # no reference: empty cells
    # the resistance changes the current at 2 V: the samples differ
    assert len({row["peak_current_A"] for row in outcome.rows}) == 6
    again = sweep.run_sweep(path, out=tmp_path / "b", workers=1)
    assert (tmp_path / "a" / "sweep.csv").read_text() == (tmp_path / "b" / "sweep.csv").read_text()
    assert again.rows == outcome.rows
    # sample i does not depend on how many are drawn; another seed draws others
    fewer = sweep.plan_sweep(
        _file(
            tmp_path,
            VOLTAGE + NO_PLOT + "[sweep]\n" + RANDOM.replace("samples = 6", "samples = 3"),
            "fewer.toml",
        )
    )
    assert fewer.values == outcome.plan.values[:3] and fewer.digest != outcome.plan.digest
    other = sweep.plan_sweep(
        _file(tmp_path, VOLTAGE + NO_PLOT + "[sweep]\n" + RANDOM.replace("2012", "7"), "other.toml")
    )
    assert other.values[0] != outcome.plan.values[0]


def test_product_with_monte_carlo_and_failed_runs(tmp_path):
    """Every point of the product with every sample; a run that stops is a row with its message."""
    text = (
        VOLTAGE
        + '[sweep]\n"input.voltage" = [[2.0, 2.0, 2.0, 2.0, 2.0, 2.0], [1e9, 1e9, 1e9, 1e9, 1e9, '
        "1e9]]\n" + RANDOM.replace("samples = 6", "samples = 2")
    )
    outcome = sweep.run_sweep(_file(tmp_path, text), out=tmp_path / "out", workers=2)
    rows = outcome.rows
    assert outcome.plan.kind == "product x monte-carlo" and len(rows) == 4 and outcome.failed == 2
    assert [r["input.voltage"][0] for r in rows] == [2.0, 2.0, 1e9, 1e9]
    assert (
        rows[0]["params.platform_mass"]
        == rows[2]["params.platform_mass"]
        != rows[1]["params.platform_mass"]
    )
    assert all(r["status"] == "ok" for r in rows[:2])
    for r in rows[2:]:
        assert "end stop" in r["status"] and all(r[k] is None for k in METRICS)
    assert {p.name for p in outcome.written} == {"sweep.csv", "sweep.json", "sweep.png"}
    assert (tmp_path / "out" / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_interrupted_sweep_resumes_with_only_the_missing_runs(product, tmp_path, monkeypatch):
    path, _, reference = product
    out = tmp_path / "out"
    real = execute.run_one  # what the local threads call (sweep.runs.run_one)
    calls = []

    def interrupted(*args):
        calls.append(args[2])
        if len(calls) > 2:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(execute, "run_one", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(path, out=out, workers=2)
    partial = out / PARTIAL_NAME
    kept = partial.read_text().splitlines()[2:]
    assert len(kept) == 2 and not (out / "sweep.csv").exists()
    done = {int(line.split(",")[0]) for line in kept}
    with open(partial, "a") as f:  # a row cut off by the interruption is not reused
        f.write("3,1.5,40000.0,ok,1.0")

    ran = []
    monkeypatch.setattr(execute, "run_one", lambda *args: ran.append(args[2]) or real(*args))
    outcome = sweep.run_sweep(path, out=out, workers=2)
    assert (
        sorted(ran) == sorted(set(range(4)) - done)
        and outcome.reused == 2
        and outcome.computed == 2
    )
    assert (out / "sweep.csv").read_text() == reference and not partial.exists()

    # a changed definition does not reuse the rows of the old one
    with pytest.raises(KeyboardInterrupt):
        calls.clear()
        monkeypatch.setattr(execute, "run_one", interrupted)
        sweep.run_sweep(path, out=out, workers=1)
    changed = _file(
        tmp_path, BASE.replace("number = 2", "number = 1") + PRODUCT + NO_PLOT, "changed.toml"
    )
    ran.clear()
    monkeypatch.setattr(execute, "run_one", lambda *args: ran.append(args[2]) or real(*args))
    outcome = sweep.run_sweep(changed, out=out, workers=2)
    assert sorted(ran) == [0, 1, 2, 3] and outcome.reused == 0


BAD = [
    (BASE, r"needs a \[sweep\] table"),
    (
        BASE + '[sweep]\n"params.nope" = [1.0]\n',
        r"sweep run 0 \(params.nope = 1.0\): params.nope is not a known key",
    ),
    (
        BASE + '[sweep]\n"params.platform_mass" = [1.0, -1.0]\n',
        r"sweep run 1 \(params.platform_mass = -1.0\): "
        r"params.platform_mass",
    ),
    (
        BASE + '[sweep]\n"output.dir" = ["a"]\n',
        r'sweep."output.dir": output is not a table a sweep may vary',
    ),
    (BASE + '[sweep]\n"platform_mass" = [1.0]\n', r'sweep."platform_mass" must be a dotted name'),
    (
        BASE + '[sweep]\n"params.platform_mass" = 1.0\n',
        r'sweep."params.platform_mass" must be a non-empty array',
    ),
    (
        BASE + '[sweep]\n"params.platform_mass" = []\n',
        r'sweep."params.platform_mass" must be a non-empty array',
    ),
    (
        BASE + '[sweep]\n"trajectory.duration" = [1.0]\n',
        r"sweep run 0 .*\[trajectory\] is read with input.kind",
    ),
    (BASE + "[sweep]\n", "varies nothing"),
    (
        BASE
        + '[sweep.random]\nsamples = 2\n"params.platform_mass" = {distribution = "normal", mean = '
        "1.0, std = 0.1}\n",
        r"sweep.random.seed is missing",
    ),
    (
        BASE + "[sweep.random]\nseed = 1\nsamples = 0\n",
        r"sweep.random.samples must be an integer >= 1",
    ),
    (
        BASE + "[sweep.random]\nseed = 1.5\nsamples = 2\n",
        r"sweep.random.seed must be an integer >= 0",
    ),
    (BASE + "[sweep.random]\nseed = 1\nsamples = 2\n", "sweep.random has no distribution"),
    (
        BASE + '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = '
        '"gamma"}\n',
        r'sweep.random."params.platform_mass".distribution must be one of',
    ),
    (
        BASE + '[sweep.random]\nseed = 1\nsamples = 2\n"params.platform_mass" = {distribution = '
        '"normal", mean = 1.0}\n',
        r'sweep.random."params.platform_mass".std is missing',
    ),
    (
        BASE + "[sweep.random]\nseed = 1\nsamples = 2\n"
        '"params.platform_mass" = {distribution = "normal", mean = 1.0, std = -0.1}\n',
        r'sweep.random."params.platform_mass".std must be >= 0',
    ),
    (
        BASE + "[sweep.random]\nseed = 1\nsamples = 2\n"
        '"params.platform_mass" = {distribution = "uniform", low = 1.0, high = 1.0}\n',
        r'sweep.random."params.platform_mass".low must be < high',
    ),
    (
        BASE + "[sweep.random]\nseed = 1\nsamples = 2\n"
        '"params.platform_mass" = {distribution = "uniform", low = 1.0, high = 2.0, mean = 1.5}\n',
        r'sweep.random."params.platform_mass".mean is not a parameter of distribution = '
        r"'uniform'",
    ),
    (
        BASE + '[sweep]\n"params.platform_mass" = [1.0]\n[sweep.random]\nseed = 1\nsamples = 2\n'
        '"params.platform_mass" = {distribution = "uniform", low = 1.0, high = 2.0}\n',
        "swept twice",
    ),
    (
        BASE + "[sweep.random]\nseed = 1\nsamples = 200\n"
        '"params.platform_mass" = {distribution = "normal", mean = 0.01, std = 1.0}\n',
        r"sweep run \d+ \(params.platform_mass = -[\d.e-]+\): params.platform_mass",
    ),
]


@pytest.mark.parametrize("text, match", BAD)
def test_bad_definitions_are_refused_by_key(tmp_path, text, match):
    path = _file(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as error:
        sweep.plan_sweep(path)
    assert str(error.value).startswith(str(path))


def test_nested_dotted_keys_are_the_same_names(tmp_path):
    quoted = sweep.plan_sweep(_file(tmp_path, BASE + PRODUCT, "a.toml"))
    nested = sweep.plan_sweep(
        _file(
            tmp_path,
            BASE + "[sweep]\nparams.platform_mass = [1.0, 1.5]\n"
            "controller.kp = [20000.0, 40000.0]\n",
            "b.toml",
        )
    )
    assert nested.values == quoted.values and nested.digest == quoted.digest


def test_bad_execution_arguments(product, tmp_path, monkeypatch):
    path = product[0]
    for kwargs, name in (
        (dict(workers=0), "workers"),
        (dict(chunk_size=0), "chunk_size"),
        (dict(scheduler=42), "scheduler"),
    ):
        with pytest.raises(ArgumentError, match=name):
            sweep.run_sweep(path, out=tmp_path / "x", **kwargs)
    monkeypatch.setitem(sys.modules, "distributed", None)  # dask not installed
    with pytest.raises(ImportError, match=r'pip install "stewart-sim\[sweep\]"'):
        sweep.run_sweep(path, out=tmp_path / "x", scheduler="tcp://127.0.0.1:8786")
