"""Many simulations at once (stewart_sim.machine.batch): each result equals the one-by-one run to
the bit, machines may differ, failures are raised or kept in place."""

import dataclasses

import numpy as np
import pytest

from stewart_sim import ArgumentError, Machine, Model, RunOptions, SimulationError
from stewart_sim.machine import batch
from stewart_sim.presets import paper


def _same(a, b):
    return all(
        np.array_equal(getattr(a, f), getattr(b, f))
        for f in ("t", "x", "xd", "current", "voltage", "leg_lengths_integrated")
    )


def test_simulate_many_equals_one_by_one_for_different_machines(params):
    machines = [
        Machine(Model("A", "paper", params=params)),
        Machine(Model("B", "exact", params=dataclasses.replace(params, platform_mass=3.0))),
        Machine(Model(legs="two_mass", params=params), electrical="static"),
    ]
    volts = [np.full((300, 6), v) for v in (0.5, -1.0, 2.0)]
    options = RunOptions(record_every=7)
    many = batch.simulate_many(machines, volts, 1e-5, options=options, workers=2)
    for machine, v, result in zip(machines, volts, many, strict=True):
        assert _same(result, machine.simulate(v, 1e-5, options=options))


def test_track_many_shares_a_machine_and_a_controller(params):
    machine = Machine(Model(params=params), electrical="static")
    trajectories = [paper.experiment(n, home=machine.model.params.home_pose) for n in (1, 2, 3)]
    options = RunOptions(record_every=10)
    many = batch.track_many(
        machine, trajectories, 1e-4, controller="computed-torque", n_steps=500, options=options
    )
    for trajectory, result in zip(trajectories, many, strict=True):
        one = machine.track(trajectory, 1e-4, "computed-torque", 500, options=options)
        assert _same(result, one) and np.array_equal(result.reference, one.reference)


def test_failures_raise_or_stay_in_place(params):
    machine = Machine(Model(params=params), electrical="static", end_stops="error")
    volts = [
        np.zeros((200, 6)),
        np.full((2000, 6), 60.0),
    ]  # the second drives the legs to their stops
    with pytest.raises(SimulationError, match="run 1: .*end stop"):
        batch.simulate_many(machine, volts, 1e-4)
    kept = batch.simulate_many(machine, volts, 1e-4, errors="keep")
    assert _same(kept[0], machine.simulate(volts[0], 1e-4)) and isinstance(kept[1], SimulationError)


PAPER_MACHINE = Machine(Model(params=paper.params()))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(machines=[], inputs=[np.zeros((2, 6))]), "must not be empty"),
        (dict(machines=["m"], inputs=[np.zeros((2, 6))]), r"machines\[0\] must be a Machine"),
        (
            dict(inputs=[np.zeros((2, 6))] * 3, machines=[PAPER_MACHINE] * 2),
            "2 machines for 3 inputs",
        ),
        (dict(machines=PAPER_MACHINE, inputs=np.zeros((2, 6)), workers=0), "workers"),
        (dict(machines=PAPER_MACHINE, inputs=np.zeros((2, 6)), errors="ignore"), "errors"),
    ],
)
def test_bad_batches_are_refused_by_name(kwargs, match):
    with pytest.raises(ArgumentError, match=match):
        batch.simulate_many(dt=1e-5, **kwargs)
