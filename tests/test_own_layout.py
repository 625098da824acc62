"""A user's own circular layout: its fields are given, or taken from a preset named in the
run file (never silently the paper's), and its height may be given as the legs' length at
home (Params.circular(home_leg_length=...), [params] home_leg_length)."""

import math

import pytest

from stewart_sim import ArgumentError, Model, Params
from stewart_sim.app.config import load_config
from stewart_sim.core.errors import ConfigError
from stewart_sim.presets import paper

LAYOUT = """[params]
base_radius = 0.5
platform_radius = 0.3
base_separation_deg = 20
platform_separation_deg = 30
platform_mass = 20.0
platform_inertia = [0.45, 0.45, 0.9]
lower_leg_length = 0.5
upper_leg_length = 0.2
stroke = 0.05
leg_travel = 0.05
"""


def _load(tmp_path, text):
    path = tmp_path / "machine.toml"
    path.write_text(text)
    return load_config(path)


def test_own_layout_needs_its_fields_or_a_preset(tmp_path):
    """Without preset, the error names params.preset and every field the layout does not give
    (the motor's among them); with preset = "paper" they are the paper machine's."""
    with pytest.raises(ConfigError, match="params.preset") as err:
        _load(tmp_path, LAYOUT)
    for name in ("home_height", "torque_constant", "screw_lead", "g"):
        assert name in str(err.value)
    p = _load(tmp_path, LAYOUT + 'preset = "paper"\nhome_height = 0.6\n').machine.model.params
    assert p.torque_constant == paper.params().torque_constant and p.platform_mass == 20.0
    with pytest.raises(ConfigError, match="params.preset"):
        _load(tmp_path, LAYOUT + 'preset = "mine"\n')


@pytest.mark.parametrize("length", [0.65, 0.8])
def test_home_leg_length_sets_the_height(tmp_path, length):
    """home_leg_length instead of home_height: every leg has that length at home (1e-12 m),
    from Python and from the run file alike."""
    p = Params.circular(
        0.5,
        0.3,
        20.0,
        30.0,
        None,
        20.0,
        [0.45, 0.45, 0.9],
        like=paper.params(),
        home_leg_length=length,
        lower_leg_length=0.5,
        upper_leg_length=0.2,
        stroke=0.05,
        leg_travel=0.05,
    )
    lengths = Model(params=p).leg_lengths(p.home_pose)
    assert max(abs(lengths - length)) < 1e-12
    from_file = _load(tmp_path, LAYOUT + f'preset = "paper"\nhome_leg_length = {length}\n')
    assert from_file.machine.model.params == p


def test_home_leg_length_is_checked(tmp_path):
    """Exactly one of home_height and home_leg_length, and a length longer than the joints'
    horizontal distance (0.2 m here), else an error naming it."""
    args = (0.5, 0.3, 20.0, 30.0)
    rest = dict(like=paper.params())
    for height, length in ((0.6, 0.7), (None, None), (None, 0.1), (None, math.nan)):
        with pytest.raises(ArgumentError) as err:
            Params.circular(*args, height, 20.0, [0.45, 0.45, 0.9], home_leg_length=length, **rest)
        assert err.value.argument == "Params.circular.home_leg_length"
    with pytest.raises(ConfigError, match="params.home_leg_length"):
        _load(tmp_path, LAYOUT + 'preset = "paper"\nhome_leg_length = 0.7\nhome_height = 0.6\n')
