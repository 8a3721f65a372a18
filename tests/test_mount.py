"""Mount kinematics (Eq. 5), checked against physics: a free pendulum, an
inverted mount, the centripetal term and Drake's MultibodyPlant."""
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, cos, sin
from pydrake.multibody.tree import (FixedOffsetFrame, PrismaticJoint, RevoluteJoint,
                                    RotationalInertia, SpatialInertia, WeldJoint)
from pydrake.multibody.plant import MultibodyPlant

from blockcheck import SymbolicBlock, assert_same_expression
from gree_drake import GreeParams, ModelOptions, build_gree_diagram
from gree_drake.analysis import frequency_response
from gree_drake.blocks.mount import MountKinematics
from gree_drake.blocks.rotor import Rotor, sensed_tilt
from gree_drake.geometry import (REPORT_MOUNT_ANGLE, horizontal_travel, mount_acceleration,
                                 mount_position)

G = GreeParams().g


def _eval(mk, eps, eps_dot, eps_ddot, vib=(0.0, 0.0)):
    ctx = mk.CreateDefaultContext()
    mk.GetInputPort("elevation").FixValue(ctx, [eps, eps_dot])
    mk.GetInputPort("elevation_acceleration").FixValue(ctx, [eps_ddot])
    mk.GetInputPort("vibration").FixValue(ctx, list(vib))
    return np.array(mk.get_output_port().Eval(ctx))


@pytest.mark.parametrize("form", ["rigid", "eq5_printed"])
def test_symbolic_equation_at_the_reports_geometry(form):
    """rigid: Eq. (5a) and (5b) with (5b)'s sign turned; eq5_printed: as printed."""
    p = GreeParams().with_changes(mass={"l0": 1.7})
    b = SymbolicBlock(MountKinematics(p, form=form))
    e, ed = b.u["elevation"]
    edd, = b.u["elevation_acceleration"]
    vx, vy = b.u["vibration"]
    out = b.output("base_acceleration")
    sign = 1.0 if form == "rigid" else -1.0
    assert_same_expression(out[0], vx - 1.7 * (sin(e) * edd + cos(e) * ed ** 2),
                           b.variables())
    assert_same_expression(out[1], vy + sign * 1.7 * (cos(e) * edd - sin(e) * ed ** 2),
                           b.variables())


@pytest.mark.parametrize("angle", [REPORT_MOUNT_ANGLE, 0.0, math.pi / 2, 2.5, -3.0])
def test_the_rigid_form_is_the_second_derivative_of_a_point_fixed_to_the_reflector(angle):
    """Finite differences of the point at ``l0`` turned with the reflector: a
    frame that turns by eps carries ``r(0)`` to ``R(eps) r(0)``."""
    p = GreeParams().with_changes(mass={"l0": 0.8, "mount_angle": angle})
    mk = MountKinematics(p)
    t, h = 0.3, 1e-4
    eps = lambda t: 0.7 + 0.2 * np.sin(3 * t)                       # noqa: E731
    r0 = np.array(mount_position(0.8, angle, 0.0))

    def pos(t):
        c, s = np.cos(eps(t)), np.sin(eps(t))
        return np.array([[c, -s], [s, c]]) @ r0      # rotation from +x toward +y
    fd = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h ** 2
    e, ed, edd = eps(t), 0.6 * np.cos(3 * t), -1.8 * np.sin(3 * t)
    assert _eval(mk, e, ed, edd) == pytest.approx(fd, rel=1e-5, abs=1e-8)


def test_eq5_as_printed_is_the_second_derivative_of_a_point_turning_the_other_way():
    p = GreeParams()
    mk = MountKinematics(p, form="eq5_printed")
    t, h = 0.3, 1e-4
    eps = lambda t: 0.7 + 0.2 * np.sin(3 * t)                       # noqa: E731
    pos = lambda t: np.array([np.cos(eps(t)), -np.sin(eps(t))])     # noqa: E731
    fd = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h ** 2
    e, ed, edd = eps(t), 0.6 * np.cos(3 * t), -1.8 * np.sin(3 * t)
    assert _eval(mk, e, ed, edd) == pytest.approx(fd, rel=1e-5)


def test_eq5_as_printed_is_refused_away_from_the_reports_geometry():
    p = GreeParams().with_changes(mass={"mount_angle": 0.0})
    with pytest.raises(ValueError, match="mount: 'eq5_printed'.*mass.mount_angle"):
        MountKinematics(p, form="eq5_printed")
    with pytest.raises(ValueError, match="mass.mount_angle"):
        build_gree_diagram(p, options=ModelOptions(mount="eq5_printed"))
    with pytest.raises(ValueError, match="mount: unknown option"):
        ModelOptions(mount="printed")
    with pytest.raises(ValueError, match="mass.mount_angle: must be within"):
        GreeParams().with_changes(mass={"mount_angle": 7.0})
    from gree_drake.simulation import scenarios
    from gree_drake.simulation.run import simulate
    with pytest.raises(ValueError, match=r"^model\.mount: 'eq5_printed'"):
        scenarios.from_yaml_string("name: paper\nmodel: {mount: eq5_printed}\n"
                                   "params: {mass: {mount_angle: 0.0}}\n")
    with pytest.raises(ValueError, match=r"^mount: 'eq5_printed'"):
        simulate(p, options=ModelOptions(mount="eq5_printed"))


def test_on_the_axis_only_vibration_remains():
    p = GreeParams().with_changes(mass={"l0": 0.0})
    for form in ("rigid", "eq5_printed"):
        assert list(_eval(MountKinematics(p, form=form), 0.3, 1.0, 5.0, (0.2, -0.1))) == [
            0.2, -0.1]


def test_errata_tangential_acceleration_of_the_report_jitter():
    """0.01 rad at 20 Hz with l0 = 1 m: 16 g tangential, 0.16 g centripetal (peaks)."""
    mk = MountKinematics(GreeParams())
    w = 2 * np.pi * 20.0
    assert abs(_eval(mk, 0.0, 0.0, 0.01 * w ** 2)[1]) / G == pytest.approx(16.1, abs=0.05)
    assert abs(_eval(mk, 0.0, 0.01 * w, 0.0)[0]) / G == pytest.approx(0.161, abs=0.001)


@pytest.mark.parametrize("from_vertical_deg", [0.0, 45.0, 90.0])
def test_the_centripetal_term_is_l0_rate_squared_outward_along_the_radius(from_vertical_deg):
    """At a constant rate the apparent gravity at the mount is gravity plus
    ``l0 eps'^2`` outward along the radius; the rotor's sensor nulls where it
    lines up with it: at ``atan2(c sin(phi), g + c cos(phi))`` from the vertical,
    ``phi`` the radius' angle from the vertical (down)."""
    l0, rate, eps = 0.7, 3.0, 0.4
    phi = math.radians(from_vertical_deg)
    angle = phi - eps - math.pi / 2          # the radius at phi from +x
    p = GreeParams().with_changes(mass={"l0": l0, "mount_angle": angle})
    acc = _eval(MountKinematics(p), eps, rate, 0.0)
    radial = np.array([math.cos(phi), math.sin(phi)])
    apparent = np.array([G, 0.0]) - acc
    assert apparent == pytest.approx(np.array([G, 0.0]) + l0 * rate ** 2 * radial,
                                     rel=1e-12, abs=1e-12)
    c = l0 * rate ** 2
    null = math.atan2(c * math.sin(phi), G + c * math.cos(phi))
    assert float(sensed_tilt(p, [null], [0.0], [0.0], acc)) == pytest.approx(0.0, abs=1e-14)
    # its tilt component at theta1 = 0: -c sin(phi) / g
    assert float(sensed_tilt(p, [0.0], [0.0], [0.0], acc)) == pytest.approx(
        -c * math.sin(phi) / G, rel=1e-12, abs=1e-15)


# --------------------------------------------------------------- the free pendulum
def _swing_response(p, f_hz, execution="python", mount="rigid", elevation=0.0):
    """``readout / eps`` of a swing at ``f_hz``: the full model, the physical
    sensor, the linear bearing, the default lead PID."""
    p = p.with_changes(friction={"spring_rest_angle": elevation})
    opts = ModelOptions(fidelity="full", sensor="physical", friction="linear", mount=mount)
    d = build_gree_diagram(p, options=opts, execution=execution)
    return frequency_response(d, f_hz, "elevation", "readout", elevation=elevation).response


def _pendulum(l0=1.0, **mass):
    """Table 1's GREE ``l0`` below a pivot, its accelerometer on the rotor axis
    (``k1 = -l1``, so it senses the mount's acceleration and nothing of the
    rotor's own)."""
    p = GreeParams()
    return p.with_changes(mass={"l0": l0, "k1": -p.mass.l1, **mass})


@pytest.mark.parametrize("execution", ["python", "compiled", "monolithic"])
def test_a_gree_on_a_free_pendulum_reads_no_swing(execution):
    """A level-seeking sensor l0 below a pivot reads a swing at w as
    ``1 - l0 w^2 / g`` of it, zero at the pendulum's own ``sqrt(g / l0)``
    (the rod is the apparent vertical there)."""
    l0 = 1.0
    w0 = math.sqrt(G / l0)
    f = np.array([0.05, 0.5, 0.9, 1.0, 1.5, 2.0]) * w0 / (2 * math.pi)
    got = _swing_response(_pendulum(l0), f, execution)
    w = 2 * math.pi * f
    assert np.abs(got - (1 - l0 * w ** 2 / G)).max() < 1e-3
    assert abs(got[3]) < 1e-3


def test_eq5_as_printed_reads_a_pendulums_swing_double():
    """The printed form's ``1 + l0 w^2 / g``: 2 at the pendulum frequency."""
    l0 = 1.0
    f = np.array([0.5, 1.0]) * math.sqrt(G / l0) / (2 * math.pi)
    got = _swing_response(_pendulum(l0), f, mount="eq5_printed")
    w = 2 * math.pi * f
    assert np.abs(got - (1 + l0 * w ** 2 / G)).max() < 1e-3


def test_a_gree_above_its_pivot_reads_more_than_the_swing():
    """An inverted mount (the radius up, ``mount_angle = +pi/2`` at the
    horizon): ``1 + l0 w^2 / g``."""
    l0 = 0.5
    f = np.array([0.1, 0.7, 1.0, 2.0]) * math.sqrt(G / l0) / (2 * math.pi)
    got = _swing_response(_pendulum(l0, mount_angle=math.pi / 2), f)
    w = 2 * math.pi * f
    assert np.abs(got - (1 + l0 * w ** 2 / G)).max() < 1e-3


def test_a_gree_in_front_of_the_axis_reads_the_swing_as_it_is():
    """Along the boresight at the horizon the tangential motion is vertical:
    to first order the tilt sees none of it."""
    f = np.array([0.2, 1.0, 3.0])
    got = _swing_response(_pendulum(1.0, mount_angle=0.0), f)
    assert np.abs(got - 1.0).max() < 1e-3


def test_at_an_elevation_the_horizontal_travel_sets_the_reading():
    """At elevation eps0 the reading is ``1 - travel w^2 / g`` with the travel
    ``-l0 sin(eps0 + mount_angle)`` of :func:`horizontal_travel`."""
    eps0, f = 0.6, np.array([0.2, 0.4])
    for angle in (REPORT_MOUNT_ANGLE, 0.3):
        got = _swing_response(_pendulum(1.0, mount_angle=angle), f, elevation=eps0)
        w = 2 * math.pi * f
        r = horizontal_travel(1.0, angle, eps0)
        assert np.abs(got - (1 - r * w ** 2 / G)).max() < 1e-3


def test_the_rotors_own_lever_arm_adds_to_the_pendulum():
    """With the accelerometer ``L = l1 + k1`` off the rotor axis (Table 1's
    15 mm) it also senses ``L theta1''``: ``1 - (l0 w^2/g) / (1 - L w^2/g)``."""
    p = GreeParams()
    L, l0 = p.sensor_lever_arm, 1.0
    f = np.array([0.3, 1.0, 1.5]) * math.sqrt(G / l0) / (2 * math.pi)
    got = _swing_response(p.with_changes(mass={"l0": l0}), f)
    w = 2 * math.pi * f
    expect = 1 - (l0 * w ** 2 / G) / (1 - L * w ** 2 / G)
    assert np.abs(got - expect).max() < 1e-3


def test_the_fast_path_reads_a_pendulums_swing_as_physics_says():
    """``simulate``'s compiled run of a swing at the pendulum frequency and at
    twice it (a 10 cm pendulum, 1.58 Hz): the readout's swing is ``1 - l0 w^2/g``
    of the elevation's, 0 and -3."""
    from gree_drake.blocks.sources import ElevationInput
    from gree_drake.simulation.run import simulate
    from gree_drake.simulation.settings import SimulationSettings
    l0, amp = 0.1, 1e-3
    p = _pendulum(l0)
    opts = ModelOptions(fidelity="full", sensor="physical", friction="linear")
    w0 = math.sqrt(G / l0)
    for ratio in (1.0, 2.0):
        w = ratio * w0
        f = w / (2 * math.pi)
        st = SimulationSettings(duration=3.0 / f, log_period=1e-3, execution="monolithic",
                                integrator="radau3", accuracy=1e-6)
        r = simulate(p, "lead_pid", opts, ElevationInput(eps0=0.0, jitter_amplitude=amp,
                                                         jitter_hz=f), st)
        t, y = r.t, r.signals["encoder_angle"]
        keep = t > 1.0 / f
        basis = np.column_stack([np.sin(w * t[keep]), np.cos(w * t[keep]),
                                 np.ones(keep.sum())])
        coef = np.linalg.lstsq(basis, y[keep], rcond=None)[0]
        assert coef[0] / amp == pytest.approx(1 - l0 * w * w / G, abs=2e-3)
        assert abs(coef[1]) / amp < 2e-3


# --------------------------------------------------------------- MultibodyPlant
def _gree_on_a_reflector(p):
    """A reflector on a revolute elevation joint carried by x and y slides (the
    vibration), the GREE's housing welded at the mount point, the rotor on a
    revolute joint in the housing (relative angle ``theta1 - eps``), its
    imbalance ``m1`` at ``l1`` and the accelerometer ``m2`` at ``L``. Gravity
    along +x (report axes)."""
    m = p.mass
    plant = MultibodyPlant(0.0)
    inertia = lambda mass, com, izz: SpatialInertia.MakeFromCentralInertia(  # noqa: E731
        mass, com, RotationalInertia(izz / 2, izz / 2, izz))
    sx = plant.AddRigidBody("slide_x", inertia(10.0, [0, 0, 0], 1.0))
    sy = plant.AddRigidBody("slide_y", inertia(10.0, [0, 0, 0], 1.0))
    refl = plant.AddRigidBody("reflector", inertia(100.0, [0.3, 0.2, 0], 50.0))
    plant.AddJoint(PrismaticJoint("x", plant.world_frame(), sx.body_frame(), [1, 0, 0]))
    plant.AddJoint(PrismaticJoint("y", sx.body_frame(), sy.body_frame(), [0, 1, 0]))
    plant.AddJoint(RevoluteJoint("eps", sy.body_frame(), refl.body_frame(), [0, 0, 1]))
    mount = plant.AddFrame(FixedOffsetFrame("mount", refl.body_frame(), RigidTransform(
        [*mount_position(m.l0, m.mount_angle, 0.0), 0.0])))
    housing = plant.AddRigidBody("housing", inertia(2.0, [0, 0, 0], 1e-2))
    plant.AddJoint(WeldJoint("bolted", mount, housing.body_frame(), RigidTransform()))
    rotor = plant.AddRigidBody("rotor", inertia(m.m1, [m.l1, 0, 0], m.I1))
    plant.AddJoint(RevoluteJoint("rotor", housing.body_frame(), rotor.body_frame(),
                                 [0, 0, 1]))
    acc = plant.AddRigidBody("accelerometer", SpatialInertia.MakeFromCentralInertia(
        m.m2, [0, 0, 0], RotationalInertia(0.0, 0.0, 0.0)))
    plant.AddJoint(WeldJoint("at_L", rotor.body_frame(), acc.body_frame(),
                             RigidTransform([p.sensor_lever_arm, 0, 0])))
    plant.mutable_gravity_field().set_gravity_vector([p.g, 0, 0])
    plant.Finalize()
    return plant, rotor, acc


@pytest.mark.parametrize("seed", range(4))
def test_the_blocks_match_a_multibody_reflector_carrying_the_gree(seed):
    """At random states, accelerations and mount geometries: the specific
    force at the accelerometer along its sensitive axis (the rotor's
    tangential direction) is the blocks' sensed tilt times g, and the torque
    Drake's inverse dynamics needs at the rotor joint for the rotor block's
    ``theta1''`` is the motor torque the block was given."""
    rng = np.random.default_rng(seed)
    p = GreeParams().with_changes(mass={"l0": rng.uniform(0.01, 2.0),
                                        "mount_angle": rng.uniform(-math.pi, math.pi)})
    plant, rotor_body, acc_body = _gree_on_a_reflector(p)
    eps, eps_dot, eps_ddot = rng.uniform(-1.5, 1.5), rng.normal(scale=2), rng.normal(scale=20)
    vib = rng.normal(scale=3.0, size=2)
    th1, th1_dot, tau = rng.uniform(-0.5, 0.5), rng.normal(scale=2), rng.normal(scale=0.05)
    base = _eval(MountKinematics(p), eps, eps_dot, eps_ddot, vib)
    rotor = Rotor(p, friction="none", sensor="physical")
    rc = rotor.CreateDefaultContext()
    rc.SetContinuousState([th1, th1_dot])
    rotor.GetInputPort("motor_torque").FixValue(rc, [tau])
    rotor.GetInputPort("elevation").FixValue(rc, [eps, eps_dot])
    rotor.GetInputPort("base_acceleration").FixValue(rc, base)
    th1_ddot = rotor.EvalTimeDerivatives(rc).CopyToVector()[1]
    tilt = rotor.GetOutputPort("sensed_tilt").Eval(rc)[0]

    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, [0.0, 0.0, eps, th1 - eps])
    plant.SetVelocities(ctx, [0.0, 0.0, eps_dot, th1_dot - eps_dot])
    vdot = np.array([vib[0], vib[1], eps_ddot, th1_ddot - eps_ddot])
    # the specific force at the accelerometer, along the rotor's tangential axis
    A = plant.CalcSpatialAccelerationsFromVdot(ctx, vdot)
    a_acc = A[int(acc_body.index())].translational()
    tangential = plant.EvalBodyPoseInWorld(ctx, rotor_body).rotation().matrix()[:, 1]
    f = a_acc - np.array([p.g, 0.0, 0.0])
    assert tilt == pytest.approx(f @ tangential / p.g, rel=1e-9, abs=1e-12)
    # the rotor's equation of motion: the torque at its joint is tau
    forces = plant.CalcInverseDynamics(ctx, vdot, _no_forces(plant, ctx))
    assert forces[3] == pytest.approx(tau, rel=1e-8, abs=1e-12)


def _no_forces(plant, ctx):
    from pydrake.multibody.tree import MultibodyForces
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(ctx, forces)
    return forces


def test_gravity_in_inverse_dynamics_is_applied():
    """Drake's inverse dynamics includes gravity through the force elements:
    with the rotor hanging at theta1 the torque to hold it is ``k_x g sin``."""
    p = GreeParams()
    plant, _, _ = _gree_on_a_reflector(p)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, [0.0, 0.0, 0.0, 0.3])
    forces = plant.CalcInverseDynamics(ctx, np.zeros(4), _no_forces(plant, ctx))
    assert forces[3] == pytest.approx(p.k_x * p.g * math.sin(0.3), rel=1e-9)


def test_the_geometry_functions_agree_with_each_other():
    """``mount_acceleration`` is the second derivative of ``mount_position``,
    ``horizontal_travel`` its first in y, for any angle (complex step free:
    central differences)."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        r, a, e = rng.uniform(0.1, 3), rng.uniform(-3, 3), rng.uniform(-2, 2)
        h = 1e-5
        y = lambda e: mount_position(r, a, e)[1]                     # noqa: E731
        assert horizontal_travel(r, a, e) == pytest.approx((y(e + h) - y(e - h)) / (2 * h),
                                                           rel=1e-7, abs=1e-9)
        # eps = e + w t at constant rate w: the acceleration is d2/dt2
        w = 1.3
        pos = lambda t: np.array(mount_position(r, a, e + w * t))    # noqa: E731
        fd = (pos(h * 10) - 2 * pos(0.0) + pos(-h * 10)) / (h * 10) ** 2
        assert np.array(mount_acceleration(r, a, e, w, 0.0)) == pytest.approx(
            fd, rel=1e-5, abs=1e-7)
