"""What a run compiles (core.compiled): functions for compiled code only refuse a call from
Python by name, entries take one; an option encoded in a record's type compiles the code of
that option alone (chosen_when_compiled), and the machine's records carry None for the options
that are off."""

import dataclasses
import math
from typing import NamedTuple

import numba
import numpy as np
import pytest

from stewart_sim import Machine, Model
from stewart_sim.core.codes import JointLimitMode
from stewart_sim.core.compiled import chosen_when_compiled, field_is_none, njit
from stewart_sim.machine import loop
from stewart_sim.machine.sensing import Sensing
from stewart_sim.presets import paper


class _Record(NamedTuple):
    scale: float
    extra: object  # None, or a float


@njit()
def _plain(record, x):
    return record.scale * x


@njit()
def _with_extra(record, x):
    return record.scale * x + record.extra


@chosen_when_compiled(lambda record, x: _plain if field_is_none(record, "extra") else _with_extra)
def _scaled(record, x):
    """record.scale x, plus record.extra where it is not None."""


@njit(entry=True, cache=False)
def _call_scaled(record, x):
    return _scaled(record, x)


def test_internal_functions_refuse_python_and_entries_take_it():
    """A function compiled for compiled code only raises TypeError naming itself when Python
    calls it (instead of running code that has no entry for Python's arguments); an entry
    returns; a chosen function's stand-in raises too."""
    with pytest.raises(TypeError, match=r"machine\.loop\.new_stages is compiled to be called"):
        loop.new_stages(3)
    with pytest.raises(TypeError, match="for compiled code only"):
        _scaled(_Record(2.0, None), 1.5)
    assert _call_scaled(_Record(2.0, None), 1.5) == 3.0


def test_the_choice_follows_the_records_type_and_compiles_only_the_chosen_code():
    """With the field None the call is the plain function's code, with a float the other's;
    neither choice compiles the other function (their dispatchers hold no signature: the
    chosen code is compiled into the caller)."""
    assert _call_scaled(_Record(2.0, None), 1.5) == 3.0
    assert _call_scaled(_Record(2.0, 0.25), 1.5) == 3.25
    assert _plain.signatures == [] and _with_extra.signatures == []


def test_a_choice_that_is_not_a_function_is_refused():
    """chosen_when_compiled refuses a choose that is not callable at once, and a choice that is
    not a compiled function when its caller compiles (naming the chosen function)."""
    with pytest.raises(TypeError, match="choose must be a function"):
        chosen_when_compiled("plain")

    @chosen_when_compiled(lambda record, x: "not a function")
    def wrong(record, x):
        """A wrong choice."""

    @numba.njit(cache=False)
    def call_wrong(record, x):
        return wrong(record, x)

    with pytest.raises(TypeError, match="the choice must be a compiled"):
        call_wrong(_Record(1.0, None), 1.0)


def test_the_machines_records_carry_none_for_the_options_that_are_off():
    """The paper's machine (rigid legs, ideal sensor, no passive limits) compiles none of those
    options' code: its records hold None there; each option set puts its record in, with the
    Params' values."""
    params = paper.params()
    rigid = Machine(Model(params=params)).compiled
    assert rigid.spring is None and rigid.sensor is None and rigid.limits.passive is None
    compliant = Machine(
        Model(params=dataclasses.replace(params, leg_stiffness=5e7, leg_damping=100.0)),
        sensing=Sensing(resolution=1e-6),
        joint_limits="error",
    ).compiled
    assert compliant.spring == loop.LegSpring(5e7, 100.0)
    assert compliant.sensor is not None and compliant.sensor.resolution == 1e-6
    assert compliant.limits.passive is None  # joint_limits only says what a limit does
    limited = Machine(
        Model(params=dataclasses.replace(params, joint_angle_limit=math.radians(40)))
    ).compiled
    assert limited.limits.passive is not None
    assert limited.limits.passive.joint_angle_limit == math.radians(40)
    assert limited.limits.passive.joint_limits == int(JointLimitMode.REPORT)


def test_a_start_at_rest_and_a_moving_start_have_their_leg_rates():
    """The integrated leg rates of a start at rest are zero (set without the Jacobian); those
    of a moving start are J Xd (1e-15 relative)."""
    from stewart_sim import Start

    machine = Machine(Model(params=paper.params()))
    x = machine.model.params.home_pose
    assert np.array_equal(machine.initial_state(Start())[loop.RATE_INTEGRATED], np.zeros(6))
    xd = np.array([0.01, -0.02, 0.03, 0.1, -0.2, 0.05])
    rates = machine.initial_state(Start(x, xd))[loop.RATE_INTEGRATED]
    expected = machine.model.jacobian(x) @ xd
    assert np.max(np.abs(rates - expected)) <= 1e-15 * np.max(np.abs(expected))


def test_numba_is_what_the_tests_call_internal_functions_through():
    """Tests reach an internal function through a numba function of their own (the pattern
    test_friction and test_complex_step use)."""

    @numba.njit(cache=False)
    def stages(n):
        return loop.new_stages(n)[0].shape[0]

    assert stages(7) == 7
