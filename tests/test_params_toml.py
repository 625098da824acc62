"""A machine's Params written as a run file's [params] table from Python
(io.params_toml): read back by the run-file reader (app.config) as the same Params to the bit,
for the paper's machine and for a 300 kg simulator of another layout; one line per field with
its unit; bad input named."""

import dataclasses
import math

import pytest

from stewart_sim import ArgumentError
from stewart_sim.app.config import load_config
from stewart_sim.io.params_toml import params_toml, read_params_toml, write_params_toml
from stewart_sim.model.params import Params
from stewart_sim.presets import paper


def _simulator():
    """A large motion base: its own layout, masses, motors and limits (none of the paper's)."""
    return Params.circular(
        0.9,
        0.55,
        18.0,
        22.0,
        1.2,
        300.0,
        [45.0, 45.0, 80.0],
        like=paper.params(),
        stroke=0.2,
        leg_travel=0.25,
        lower_leg_mass=9.0,
        upper_leg_mass=4.5,
        lower_leg_length=0.7,
        upper_leg_length=0.3,
        torque_constant=0.42,
        back_emf_constant=0.42,
        screw_lead=0.01,
        joint_angle_limit=math.radians(25.0),
        motor_inductance=1.7e-3,
    )


@pytest.mark.parametrize("make", [paper.params, _simulator], ids=["paper", "simulator"])
def test_written_params_read_back_to_the_bit(tmp_path, make):
    params = make()
    path = write_params_toml(params, tmp_path / "machine.toml")
    config = load_config(path)  # a run file with [params] only: every other table defaults
    read = config.machine.model.params
    for f in dataclasses.fields(Params):
        assert (
            getattr(read, f.name).tobytes() == getattr(params, f.name).tobytes()
            if hasattr(getattr(params, f.name), "tobytes")
            else getattr(read, f.name) == getattr(params, f.name)
        ), f.name
    assert read == params


def test_one_line_per_field_with_its_unit():
    lines = params_toml(paper.params()).splitlines()
    fields = dataclasses.fields(Params)
    assert lines[1] == "[params]" and len(lines) == 2 + len(fields)
    for line, f in zip(lines[2:], fields, strict=True):
        assert line.startswith(f"{f.name} = ") and f"# {f.metadata['unit']}" in line


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ArgumentError) as e:
        params_toml({"platform_mass": 1.0})
    assert e.value.argument == "params"
    (tmp_path / "a folder").mkdir()
    with pytest.raises(ArgumentError) as e:
        write_params_toml(paper.params(), tmp_path / "a folder")
    assert e.value.argument == "path"
    assert (tmp_path / "a folder").is_dir() and not list((tmp_path / "a folder").iterdir())
    assert [p.name for p in tmp_path.iterdir()] == ["a folder"]  # no temporary file left


def test_reading_names_what_is_wrong(tmp_path):
    path = write_params_toml(paper.params(), tmp_path / "machine.toml")
    text = path.read_text()
    cases = {
        "missing": text.replace("\nstroke = ", "\n# stroke = "),
        "unknown": text + "rotor_mass = 1.0\n",
        "not TOML": text + "stroke = = 1\n",
        "no [params]": "[model]\nlegs = 'lumped'\n",
    }
    for why, content in cases.items():
        bad = tmp_path / f"{why}.toml"
        bad.write_text(content)
        with pytest.raises(ArgumentError) as e:
            read_params_toml(bad)
        assert e.value.argument == "path", why
    refused = tmp_path / "refused.toml"
    refused.write_text(text.replace("platform_mass = 1.1324", "platform_mass = -1.0"))
    with pytest.raises(ArgumentError) as e:
        read_params_toml(refused)
    assert e.value.argument == "Params.platform_mass"


@pytest.mark.parametrize("bad", [123, None, b"p.toml", 1.5, ""], ids=repr)
def test_a_path_that_is_not_one_is_named(bad):
    """The file readers and writers refuse a value that is no file path as an ArgumentError
    naming ``path`` (a TypeError from deep inside open() before)."""
    from stewart_sim.io.params_toml import write_params_toml
    from stewart_sim.io.readers import read_pose_csv, read_series_csv, read_toml

    for call in (
        lambda: read_params_toml(bad),
        lambda: write_params_toml(paper.params(), bad),
        lambda: read_series_csv(bad),
        lambda: read_pose_csv(bad),
        lambda: read_toml(bad),
    ):
        with pytest.raises(ArgumentError, match="path"):
            call()
