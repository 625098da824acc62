"""The controller's commands, recorded beside what the drive applied (SimulationResult's
``voltage_command``, ``current_command``, ``force_command``): each drive's field holds the
commands given (the open-loop inputs, to the bit), the voltage drive's differ from the applied
voltage exactly where the supply clips them, a voltage drive without limits (the paper's)
records none (its voltages are its commands), a sampled law's commands are held between
samples, and the run files carry them in the drive's unit and read back.  (The machines here
have a 100 V supply, beyond every command, unless a test says otherwise.)"""

import dataclasses

import numpy as np
import pytest

from stewart_sim import ComputedTorque, Machine, MinimumJerk, Model, RunOptions
from stewart_sim.io.readers import read_series_csv, read_series_npz
from stewart_sim.io.series import RunSeries, csv_columns, write_csv, write_npz
from stewart_sim.machine.fields import COMMAND_FIELDS
from stewart_sim.presets import paper

QUIET = RunOptions(progress=False)
P = paper.params()


def machine_of(drive, **fields):
    p = dataclasses.replace(P, **{"supply_voltage": 100.0, **fields})
    return Machine(Model("A", "exact", params=p), electrical="static", drive=drive)


@pytest.mark.parametrize(
    "drive, scale", [("voltage", 8.0), ("current", 0.3), ("force", 20.0)], ids=str
)
def test_each_drive_records_the_commands_given(drive, scale):
    """Open loop: the drive's command field is the input row of each recorded step (the last
    record repeats the last row), to the bit; the other drives' fields are None and
    ``command`` is the drive's."""
    machine = machine_of(drive)
    rng = np.random.default_rng(3)
    inputs = scale * rng.uniform(-1, 1, size=(200, 6))
    r = machine.simulate(inputs, 1e-4, options=RunOptions(progress=False, record_every=7))
    steps = np.minimum(np.round(r.t / 1e-4).astype(int), len(inputs) - 1)
    field = COMMAND_FIELDS[drive]
    np.testing.assert_array_equal(getattr(r, field), inputs[steps])
    assert r.command is getattr(r, field)
    assert all(getattr(r, f) is None for f in COMMAND_FIELDS.values() if f != field)


def test_voltage_command_differs_from_the_applied_only_where_the_supply_clips():
    """With a 5 V supply and commands up to 8 V: the applied voltage is the command clipped to
    +-5 V at every record (to the bit: no current limit acts), and some records are clipped."""
    machine = machine_of("voltage", supply_voltage=5.0)
    inputs = np.tile([8.0, -8.0, 3.0, -3.0, 6.0, 0.0], (300, 1))
    r = machine.simulate(inputs, 1e-4, options=QUIET)
    np.testing.assert_array_equal(r.voltage, np.clip(r.voltage_command, -5.0, 5.0))
    clipped = np.abs(r.voltage_command) > 5.0
    assert clipped.any() and not clipped.all()
    assert np.all(np.abs(r.voltage) <= 5.0)


def test_a_voltage_drive_without_limits_records_no_command():
    """The paper's machine (no supply, current or force limit): voltage_command is None and
    ``command`` is the applied voltage, which is then the input (to the bit)."""
    machine = Machine(Model(params=P), electrical="static")
    inputs = np.tile([8.0, -8.0, 3.0, -3.0, 6.0, 0.0], (20, 1))
    r = machine.simulate(inputs, 1e-4, options=QUIET)
    assert r.voltage_command is None and r.command is r.voltage
    steps = np.minimum(np.round(r.t / 1e-4).astype(int), len(inputs) - 1)
    np.testing.assert_array_equal(r.voltage, inputs[steps])


def test_a_sampled_law_holds_its_command_between_samples():
    """Computed torque sampled every 10 steps: its voltage commands change only at the
    samples, and they are the applied voltages (the drive has no limit of its own here)."""
    machine = machine_of("voltage")
    lift = MinimumJerk(
        start=P.home_pose, end=P.home_pose + [0, 0, 0.02, 0, 0, 0], duration=0.05, t0=0.0
    )
    r = machine.track(lift, 1e-5, ComputedTorque(sample_period=1e-4), n_steps=2000, options=QUIET)
    steps = np.round(r.t / 1e-5).astype(int)
    changes = np.flatnonzero(np.any(np.diff(r.voltage_command, axis=0) != 0, axis=1)) + 1
    assert len(changes) > 5 and np.all(steps[changes] % 10 == 0)
    np.testing.assert_array_equal(r.voltage, r.voltage_command)


def test_run_files_carry_the_commands_in_the_drives_unit(tmp_path):
    """A current-drive run's CSV has the columns <name>_current_command1_A ... and the NPZ the
    series <name>/current_command; both read back equal (CSV to its 10 digits)."""
    r = machine_of("current").simulate(np.full((50, 6), 0.25), 1e-4, options=QUIET)
    series = RunSeries(r.t, {"Sim": r}, None, "commands", P.home_leg_lengths())
    columns = csv_columns(series)
    assert [f"Sim_current_command{i}_A" for i in range(1, 7)] == [
        c for c in columns if "command" in c
    ]
    write_csv(tmp_path / "run.csv", series)
    write_npz(tmp_path / "run.npz", series)
    np.testing.assert_allclose(
        read_series_csv(tmp_path / "run.csv")["Sim/current_command"], r.current_command, rtol=1e-9
    )
    np.testing.assert_array_equal(
        read_series_npz(tmp_path / "run.npz")["Sim/current_command"], r.current_command
    )
