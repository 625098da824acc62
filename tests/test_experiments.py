"""The paper's experiments (derivation §9) on the whole machine; static electrical, 0.5 ms steps
for speed (the dynamic model at 10 us is exercised by the benchmarks and the CLI run)."""

import numpy as np
import pytest

from stewart_sim import ArgumentError
from stewart_sim.analysis.metrics import cost, cost_table, format_cost_table
from stewart_sim.app.runs import run_experiment
from stewart_sim.machine.controllers import DEFAULT_VOLTAGE_LIMIT
from stewart_sim.presets import paper
from stewart_sim.presets.paper import COMPARED, EXPERIMENTS

DT = 5e-4
P = paper.params()


@pytest.fixture(scope="module")
def paper_runs():
    return {n: run_experiment(n, dt=DT, electrical="static") for n in EXPERIMENTS}


@pytest.mark.parametrize("number", sorted(EXPERIMENTS))
def test_exact_map_makes_sim_a_and_sim_b_one_model(paper_runs, number):
    """With the exact map the two Jacobians give the same run to rounding (1e-12 m, 1e-12 rad):
    variant B against the paper runs' "exact" (variant A with the exact map)."""
    a = paper_runs[number].results["exact"]
    b = run_experiment(
        number, dt=DT, electrical="static", simulations={"B": ("B", "exact")}
    ).results["B"]
    assert paper.SIMULATIONS["exact"] == ("A", "exact") and np.array_equal(a.t, b.t)
    assert np.abs(a.leg_lengths_integrated - b.leg_lengths_integrated).max() < 1e-12
    assert np.abs(a.x - b.x).max() < 1e-12


def test_papers_map_makes_them_differ(paper_runs):
    """With the paper's map Sim-A and Sim-B differ: the platform poses by more than 1 mm in
    Exp. 2 (measured 15 mm in leg length from X), though the encoder lengths, which the leg loop
    holds on the reference, agree within 0.05 mm."""
    a, b = paper_runs[2].results["Sim-A"], paper_runs[2].results["Sim-B"]
    assert np.abs(a.leg_lengths - b.leg_lengths).max() > 1e-3
    assert np.abs(a.leg_lengths_integrated - b.leg_lengths_integrated).max() < 5e-5


def test_leg_lengths_both_ways(paper_runs):
    """Lengths from X and lengths integrated from ldd = J Xdd + Jdot Xd agree for variant A (to
    1e-8 m, the RK4 truncation at 0.5 ms) and drift apart for variant B with the paper's map
    (by more than 1 mm in Exp. 2)."""
    for run in paper_runs.values():
        a = run.results["Sim-A"]
        assert np.abs(a.leg_lengths - a.leg_lengths_integrated).max() < 1e-8
    b = paper_runs[2].results["Sim-B"]
    assert np.abs(b.leg_lengths - b.leg_lengths_integrated).max() > 1e-3


@pytest.mark.parametrize("number", sorted(EXPERIMENTS))
def test_experiments_end_finite_within_stroke(paper_runs, number):
    """Every run is finite and every actuator stays within the +-25 mm stroke plus 1 mm of
    overshoot (encoder lengths; for the consistent models also the lengths from X)."""
    run = paper_runs[number]
    home = run.results["Sim-A"].leg_lengths[0]
    for name, res in run.results.items():
        for series in res.arrays().values():
            assert np.all(np.isfinite(series))
        assert np.abs(res.leg_lengths_integrated - home).max() < P.stroke + 1e-3
        if name != "Sim-B":
            assert np.abs(res.leg_lengths - home).max() < P.stroke + 1e-3
    assert np.all(run.results["Sim-A"].t[[0, -1]] == [0.0, pytest.approx(2.0)])


def test_legs_track_their_references(paper_runs):
    """The default leg loop tracks: E against the reference below 6 mm (measured 1.0, 5.2 and
    4.6 mm for Exp. 1-3) and the loop saturates under 10 % of the time."""
    for run in paper_runs.values():
        res = run.results["Sim-A"]
        assert cost(res.leg_lengths_integrated, run.reference) < 6.0
        assert np.mean(np.abs(res.voltage) >= 0.999 * DEFAULT_VOLTAGE_LIMIT) < 0.1  # 60 V


def test_cost_function():
    """E [70]: mean over samples of the sum over legs of |difference|, in mm."""
    a = np.zeros((4, 6))
    b = a + 1e-3
    b[0, 0] += 2e-3
    assert cost(a, a) == 0.0
    assert cost(a, b) == pytest.approx((4 * 6 * 1.0 + 2.0) / 4)  # 6 legs x 1 mm, plus 2 mm once
    with pytest.raises(ArgumentError, match="shape"):
        cost(a, b[:3])
    with pytest.raises(ArgumentError, match="shape"):
        cost(a[:0], b[:0])  # no samples: an error, not nan


def test_cost_table_rows(paper_runs):
    rows = cost_table(paper_runs.values(), simulations=COMPARED)
    assert [(n, c) for n, c, _ in rows[:3]] == [
        (1, "Sim-A vs reference"),
        (1, "Sim-B vs reference"),
        (1, "Sim-A vs Sim-B"),
    ]
    assert len(rows) == 9 and all(e >= 0 for *_, e in rows)


def test_cost_table_of_any_simulations(paper_runs):
    """Every simulation of a run by default: 3 against the reference and 3 pairs per experiment;
    the values are those of ``cost`` on the series, and the text table has a column for each."""
    rows = cost_table(paper_runs.values())
    assert len(rows) == 3 * (3 + 3)
    run = paper_runs[3]
    values = {c: e for n, c, e in rows if n == 3}
    assert values["Sim-B vs exact"] == cost(
        run.results["Sim-B"].leg_lengths_integrated, run.results["exact"].leg_lengths_integrated
    )
    table = format_cost_table(rows, reference_columns={"other": {3: 1.25}})
    assert "exact vs reference" in table and "Sim-A vs exact" in table and "1.2500" in table


def test_unknown_experiment_and_bad_omega():
    with pytest.raises(ArgumentError, match="1, 2, 3"):
        run_experiment(4)
    with pytest.raises(ArgumentError, match="omega"):
        run_experiment(1, omega=-1.0)
