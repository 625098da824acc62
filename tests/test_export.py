"""The MuJoCo export (stewart_sim.io.mjcf): the MJCF (an element tree) is well-formed, loads,
weighs what our machine weighs, holds still under our static holding forces, sags without them,
and its platform accelerations agree with Model.forward_dynamics; masses and inertias outside
MuJoCo's range (MJCF_LIMITS) are refused by name."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from stewart_sim import ArgumentError  # noqa: E402
from stewart_sim.io import mjcf as export  # noqa: E402
from stewart_sim.model import Model  # noqa: E402
from stewart_sim.presets import paper  # noqa: E402

P = paper.params()

LEGS = ("two_mass", "lumped", "massless")
ACCELERATION_TOLERANCE = {"two_mass": 2e-3, "massless": 5e-3, "lumped": 3e-2}
"""Relative error of the platform's linear and angular accelerations (each against its norm),
at home and three random states: measured 6.0e-4 / 4.9e-5 (two_mass: the soft constraints),
1.2e-3 / 2.3e-4 (massless: 1.1e-5 kg leg bodies), 6.2e-3 / 6.3e-3 (lumped: its slider's soft
coupling and the 1 % of its mass on the cylinder and piston; up to 1.4e-2 at other states)."""
CHAIN_TOLERANCE = 1e-4
"""m: largest gap between a piston tip and its T_i while holding; measured 7e-9 m (two_mass), 4e-7 m
(lumped), 6e-5 m (massless: the soft connect's compliance grows as 1/mass of the 1.1e-5 kg
piston)."""


@pytest.fixture(scope="module", params=LEGS)
def machine(request):
    """The mechanical model and its MJCF without the actuators (ctrl = the leg forces F)."""
    model = Model("A", "exact", request.param, params=P)
    mj_model = mujoco.MjModel.from_xml_string(export.export_mjcf(model, actuators=False))
    return model, mj_model


def _ours_total_mass(model):
    p = model.params
    return p.platform_mass + 6 * sum(m.mass for m in p.leg_point_masses(model.legs))


def test_file_loads_and_names(tmp_path, machine):
    model, _ = machine
    path = tmp_path / "stewart.xml"
    xml = export.export_mjcf(model, path)
    assert path.read_text(encoding="utf-8") == xml
    mj_model = mujoco.MjModel.from_xml_path(str(path))
    for name in (
        "base",
        "platform",
        *[f"leg{i}_{part}" for i in range(1, 7) for part in ("cylinder", "piston")],
    ):
        mj_model.body(name)
    for i in range(1, 7):
        assert mj_model.actuator(f"leg{i}_motor").trnid[0] == mj_model.joint(f"leg{i}_slide").id
    assert [mj_model.actuator(i).name for i in range(mj_model.nu)] == [
        f"leg{i}_motor" for i in range(1, 7)
    ]
    assert mj_model.nkey == 1 and mj_model.opt.gravity[2] == -model.params.g


def test_total_mass(machine):
    model, mj_model = machine
    extra = 0.0
    if model.legs == "massless":  # 12 leg bodies of EMPTY_BODY_MASS_RATIO * platform mass
        extra = 12 * export.EMPTY_BODY_MASS_RATIO * model.params.platform_mass
    assert abs(mj_model.body_subtreemass[0] - (_ours_total_mass(model) + extra)) < 1e-9


def test_home_state_closes_the_chains(machine):
    model, mj_model = machine
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    qpos = data.qpos.copy()
    export.set_state(mj_model, data, model, model.params.home_pose, np.zeros(6))
    assert np.allclose(data.qpos, qpos, atol=1e-12) and np.allclose(
        data.qpos, mj_model.qpos0, atol=1e-12
    )
    mujoco.mj_forward(mj_model, data)
    assert np.abs(data.efc_pos[: data.ne]).max() < 1e-12


def _simulate(model, mj_model, ctrl, seconds=0.5, watch=True):
    """Step the MJCF model for ``seconds`` under constant ctrl; with ``watch``, the largest drift
    of the platform centre from home and the largest gap between a piston tip and its T_i over
    the steps (the sites looked up once by name, their positions read from site_xpos)."""
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    data.ctrl[:] = ctrl
    home = model.params.home_pose[:3]
    tips = [mj_model.site(f"leg{i}_tip").id for i in range(1, 7)]
    joints = [mj_model.site(f"platform_T{i}").id for i in range(1, 7)]
    drift = gap = 0.0
    for _ in range(int(round(seconds / mj_model.opt.timestep))):
        mujoco.mj_step(mj_model, data)
        if watch:
            drift = max(drift, np.linalg.norm(data.qpos[:3] - home))
            gap = max(
                gap, np.linalg.norm(data.site_xpos[tips] - data.site_xpos[joints], axis=1).max()
            )
    return data, drift, gap


def test_holds_under_static_forces_and_sags_without(machine):
    model, mj_model = machine
    hold = model.inverse_dynamics(model.params.home_pose, np.zeros(6), np.zeros(6))
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, 0)
    assert np.allclose(data.ctrl, hold)
    _, drift, gap = _simulate(model, mj_model, hold)
    assert drift < 1e-3 and gap < CHAIN_TOLERANCE
    data, _, _ = _simulate(model, mj_model, np.zeros(6), watch=False)
    assert data.qpos[2] < model.params.home_pose[2] - 1e-3


def _states(model, n=4, seed=1):
    rng = np.random.default_rng(seed)
    home = model.params.home_pose
    hold = model.inverse_dynamics(home, np.zeros(6), np.zeros(6))
    yield home, np.zeros(6), hold + rng.uniform(-2, 2, 6)
    for _ in range(n - 1):
        yield (
            home + np.r_[rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.1, 0.1, 3)],
            np.r_[rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.5, 0.5, 3)],
            hold + rng.uniform(-2, 2, 6),
        )


def test_accelerations_agree_with_forward_dynamics(machine):
    model, mj_model = machine
    data = mujoco.MjData(mj_model)
    worst = np.zeros(2)
    for x, xd, forces in _states(model):
        mujoco.mj_resetData(mj_model, data)
        export.set_state(mj_model, data, model, x, xd)
        data.ctrl[:] = forces
        mujoco.mj_forward(mj_model, data)
        assert np.abs(data.efc_pos[: data.ne]).max() < 1e-12  # the state closes every chain ...
        assert np.abs(data.efc_vel[: data.ne]).max() < 1e-12  # ... and moves along them
        ours = model.forward_dynamics(x, xd, forces)
        theirs = export.euler_accelerations(x, xd, data.qacc[:6])
        worst = np.maximum(
            worst,
            [
                np.linalg.norm(theirs[:3] - ours[:3]) / np.linalg.norm(ours[:3]),
                np.linalg.norm(theirs[3:] - ours[3:]) / np.linalg.norm(ours[3:]),
            ],
        )
    print(model.legs, "relative acceleration error (linear, angular):", worst)
    assert worst.max() < ACCELERATION_TOLERANCE[model.legs]


def test_actuators_add_the_reflected_inertia_and_damping():
    """With the actuators (the default), MuJoCo's accelerations under ctrl = the motor forces u
    are the machine's task-space equation of derivation §8 (friction off), to 3e-3 relative
    (the soft constraints; measured 1.4e-3 to 2.2e-3 where the mechanical comparison gives
    6e-4, and 7.9e-3 to 1.4e-2 without the m_a Jdot Xd term, 2.7 to 5.8 without the damping),
    at home and three random states:

        (M + m_a J^T J) Xdd = J^T (u - m_a Jdot Xd - n_a J Xd) - V_m Xd - G,

    m_a = M_a/K_a (105 kg per leg, 90 times the platform) and n_a = N_a/K_a."""
    from stewart_sim.machine.actuators import Actuator

    model = Model("A", "exact", "two_mass", params=P)
    xml = export.export_mjcf(model)
    mj_model = mujoco.MjModel.from_xml_string(xml)
    drive = Actuator.from_params(P)
    m_a, n_a = drive.reflected_mass, drive.reflected_damping
    for i in range(1, 7):
        dof = mj_model.jnt_dofadr[mj_model.joint(f"leg{i}_slide").id]
        assert mj_model.dof_armature[dof] == pytest.approx(m_a, rel=1e-12)
        assert mj_model.dof_damping[dof] == pytest.approx(n_a, rel=1e-12)
    data = mujoco.MjData(mj_model)
    worst = 0.0
    for x, xd, forces in _states(model):
        u = forces * 50.0  # the motor forces move 105 kg legs as the leg forces move 1.1 kg
        mujoco.mj_resetData(mj_model, data)
        export.set_state(mj_model, data, model, x, xd)
        data.ctrl[:] = u
        mujoco.mj_forward(mj_model, data)
        J, M, c, G = model.terms(x, xd)
        jdot_xd = model.jacobian_dot(x, xd) @ xd
        rhs = J.T @ (u - m_a * jdot_xd - n_a * (J @ xd)) - c - G
        ours = np.linalg.solve(M + m_a * J.T @ J, rhs)
        theirs = export.euler_accelerations(x, xd, data.qacc[:6])
        for part in (slice(0, 3), slice(3, 6)):
            error = np.linalg.norm(theirs[part] - ours[part]) / np.linalg.norm(ours[part])
            worst = max(worst, error)
    print("actuators: relative acceleration error", worst)
    assert worst < 3e-3
    assert "armature" not in export.export_mjcf(model, actuators=False)
    with pytest.raises(ArgumentError) as e:
        export.export_mjcf(model, actuators="yes")
    assert e.value.argument == "actuators"


def test_state_conversion_matches_mujoco_kinematics():
    """qvel of set_state is the derivative of its qpos: integrate qpos by MuJoCo over a short step
    and compare with set_state at the pose reached by our rates."""
    model = Model("A", "exact", "two_mass", params=P)
    mj_model = mujoco.MjModel.from_xml_string(export.export_mjcf(model))
    data = mujoco.MjData(mj_model)
    x = model.params.home_pose + np.array([0.01, -0.005, 0.01, 0.05, -0.04, 0.08])
    xd = np.array([0.05, 0.02, -0.03, 0.3, -0.2, 0.4])
    h = 1e-6
    export.set_state(mj_model, data, model, x, xd)
    qpos = data.qpos.copy()
    mujoco.mj_integratePos(mj_model, qpos, data.qvel, h)
    export.set_state(mj_model, data, model, x + h * xd, xd)
    assert np.abs(qpos - data.qpos).max() < 1e-10


def test_mjcf_is_a_well_formed_element_tree():
    """The text parses back as XML: one <mujoco> root with the platform, six cylinders each with
    its piston, six closures and six motors, and the keyframe's ctrl the static holding forces
    (written with repr, so they read back bit for bit)."""
    model = Model("A", "exact", "two_mass", params=P)
    root = ET.fromstring(export.export_mjcf(model))
    assert root.tag == "mujoco" and root.get("model") == "stewart_platform"
    world = root.find("worldbody")
    assert [b.get("name") for b in world.findall("body")] == ["platform", "base"] + [
        f"leg{i}_cylinder" for i in range(1, 7)
    ]
    for i in range(1, 7):
        assert world.find(f"body[@name='leg{i}_cylinder']/body[@name='leg{i}_piston']") is not None
    assert len(root.findall("equality/connect")) == 6 and len(root.findall("actuator/motor")) == 6
    ctrl = np.array(root.find("keyframe/key").get("ctrl").split(), dtype=float)
    np.testing.assert_array_equal(
        ctrl, model.inverse_dynamics(P.home_pose, np.zeros(6), np.zeros(6))
    )
    inertial = world.find("body[@name='platform']/inertial")
    assert float(inertial.get("mass")) == P.platform_mass
    np.testing.assert_array_equal(
        np.array(inertial.get("diaginertia").split(), dtype=float), P.platform_inertia
    )


@pytest.mark.parametrize(
    "field, value",
    [
        ("platform_mass", 2.0 * export.MJCF_LIMITS[1]),
        ("platform_inertia", np.full(3, 2.0 * export.MJCF_LIMITS[1])),
    ],
)
def test_masses_and_inertias_outside_mujocos_range_are_refused_by_name(tmp_path, field, value):
    """Params allows them (up to 1e12), MuJoCo does not (MJCF_LIMITS): export_mjcf refuses with an
    ArgumentError naming the field, and writes no file.  (Below: Params' own 1e-12 is above
    MuJoCo's 1e-15 for the platform; the leg bodies derived from it are the next test's.)"""
    model = Model("A", "exact", "two_mass", params=dataclasses.replace(P, **{field: value}))
    path = tmp_path / "refused.xml"
    with pytest.raises(ArgumentError, match=f"Params.{field}") as error:
        export.export_mjcf(model, path)
    assert error.value.argument == f"Params.{field}"
    assert not path.exists()


def test_non_rigid_inertia_is_refused_before_export():
    """An inertia no rigid body has (one principal inertia above the sum of the other two), which
    MuJoCo's compiler would refuse too, is refused by Params already, naming the field."""
    with pytest.raises(ArgumentError, match="Params.platform_inertia") as error:
        dataclasses.replace(P, platform_inertia=np.array([1e-3, 1e-3, 5e-3]))
    assert error.value.argument == "Params.platform_inertia"


def test_masses_at_the_ends_of_the_range_load():
    """A platform of MJCF_LIMITS[1] kg and inertia (the largest accepted) exports and loads."""
    high = export.MJCF_LIMITS[1]
    model = Model(
        "A",
        "exact",
        "two_mass",
        params=dataclasses.replace(P, platform_mass=high, platform_inertia=np.full(3, high)),
    )
    mj_model = mujoco.MjModel.from_xml_string(export.export_mjcf(model))
    assert mj_model.body("platform").mass[0] == high


@pytest.mark.parametrize(
    "legs, fields", [("massless", {"platform_mass": 1e-7}), ("two_mass", {"lower_leg_mass": 1e-12})]
)
def test_leg_bodies_below_mujocos_range_are_refused_or_load(legs, fields):
    """Params that Params and the MJCF_LIMITS check of the platform accept: either export_mjcf
    refuses them naming a Params field, or MuJoCo loads what it writes."""
    model = Model("A", "exact", legs, params=dataclasses.replace(P, **fields))
    try:
        xml = export.export_mjcf(model)
    except ArgumentError as e:
        assert e.argument.startswith("Params.")
        return
    mujoco.MjModel.from_xml_string(xml)


def test_compliant_legs_are_springs_between_the_screw_and_the_piston():
    """Compliant legs (5e6 N/m, 300 N s/m): the export has each leg's spring slide with that
    stiffness and damping, and at states with the springs deflected (q = l + 1e-5 m, their
    rates apart by 1e-3 m/s) MuJoCo's platform accelerations and the actuated slides'
    accelerations are the compliant machine's (Machine.derivative: derivation §16) to 1e-3
    relative (the soft constraints; measured 6e-5)."""
    from stewart_sim import Machine, Start

    p = dataclasses.replace(P, leg_stiffness=5e6, leg_damping=300.0)
    model = Model("A", "exact", "two_mass", params=p)
    machine = Machine(model, electrical="static")
    mj_model = mujoco.MjModel.from_xml_string(export.export_mjcf(model))
    for i in range(1, 7):
        dof = mj_model.jnt_dofadr[mj_model.joint(f"leg{i}_spring").id]
        assert mj_model.jnt_stiffness[mj_model.joint(f"leg{i}_spring").id] == 5e6
        assert mj_model.dof_damping[dof] == 300.0
    assert mj_model.opt.timestep < 0.25 * 2 * np.pi / machine.spring_pole * (1 + 1e-12)
    data = mujoco.MjData(mj_model)
    act = machine.actuator
    worst = 0.0
    for n, (x, xd, forces) in enumerate(_states(model)):
        q = model.leg_lengths(x) + 1e-5 * np.cos(np.arange(6) + n)
        qd = model.jacobian(x) @ xd + 1e-3 * np.sin(np.arange(6) + n)
        u = 50.0 * forces  # the motors' forces along the legs
        mujoco.mj_resetData(mj_model, data)
        export.set_state(mj_model, data, model, x, xd, q, qd)
        data.ctrl[:] = u
        mujoco.mj_forward(mj_model, data)
        y = machine.initial_state(Start(x=x, xd=xd))
        y[18:24], y[24:30] = q, qd
        current = u * act.K_a / act.K_t  # the static option's voltage that gives u at qd
        voltage = act.R * current + act.K_b * act.motor_speed_per_leg_speed * qd
        ours = machine.derivative(y, voltage)
        theirs = export.euler_accelerations(x, xd, data.qacc[:6])
        slides = [
            data.qacc[mj_model.jnt_dofadr[mj_model.joint(f"leg{i}_slide").id]] for i in range(1, 7)
        ]
        for a, b in (
            (theirs[:3], ours[6:9]),
            (theirs[3:], ours[9:12]),
            (np.array(slides), ours[24:30]),
        ):
            worst = max(worst, np.linalg.norm(a - b) / np.linalg.norm(b))
    print("compliant legs: relative acceleration error", worst)
    assert worst < 1e-3


def test_compliant_state_refuses_bad_travel():
    """mujoco_state names a travel (or its rate) that is not six finite numbers."""
    model = Model("A", "exact", "two_mass", params=P)
    for name, value in (("travel", np.ones(5)), ("travel_rate", [np.nan] * 6)):
        with pytest.raises(ArgumentError) as e:
            export.mujoco_state(model, P.home_pose, np.zeros(6), **{name: value}, springs=True)
        assert e.value.argument == name
