"""The antenna as one Drake diagram of blocks: the gust source, the modes
(:class:`~.antenna_blocks.ModalStructure`), the wind's torque on the axis,
the flexible elevation drive with the DSN-structured servo (:mod:`.drive`),
and the sensors, each its own block, wired by port name.

A sensor is any System whose input ports are named from
:data:`TRUTH_SIGNALS` (and ``noise``) and whose output is ``reading``;
adding one is one entry of ``sensors``. Its ``noise_kinds`` attribute says
how the diagram scales each unit noise it draws: ``"white"`` unit-intensity
white noise (a unit sample held ``noise_period`` s, over its square root),
``"sample"`` a unit sample as it is (the default); its ``rest_state(eps_s)``
method, if any, its state at rest with its mounting at ``eps_s``. The GREE as built (the full model,
physical sensor, hybrid bearing, sampled LQG, nonlinear) is
:func:`gree_sensor`. Its sampled loop makes the whole diagram hybrid, which
Drake cannot linearize, so the filters' design model is Drake's
``Linearize`` of the continuous parts: the structure
(:func:`~.linear_structure.structure_model`), and the servo and drive
(:func:`drive_system`), with the GREE's own sampled loop linearized apart
(:func:`gree_drake.analysis.sampled_loop.sampled_loop`).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (ConstantVectorSource, LinearSystem, MatrixGain,
                                        Multiplexer, RandomSource, TrajectorySource)
from pydrake.systems.scalar_conversion import TemplateSystem
from pydrake.trajectories import PiecewisePolynomial

from ..diagram.build import build_gree_diagram
from ..diagram.options import as_built
from ..diagram.rest import set_rest_state
from ..params import GreeParams
from ..validation import check_option, check_value
from .antenna_blocks import ModalStructure, WindTorque, WindTorqueParams
from .boresight import boresight_of, gust_source
from .drive import DriveParams, DsnServo, DsnServoGains, FlexibleDrive, design_dsn_servo
from ..units import SIDEREAL_RATE
from .sensor_blocks import EncoderSensor, GyroSensor
from .structure import AntennaDisturbance

#: The truth's signals a sensor block may read, by input port name (SI):
#: the boresight ``[eps_b, eps_b']`` and ``eps_b''``; the sensors' mounting
#: ``[eps_s, eps_s']`` and ``eps_s''`` (the pointing-model gimbal plus what
#: the mounting turns by and the alidade's tilt); the ``gimbal`` ``[q, q']``
#: the encoder reads; the GREE's ``base_vibration`` ``[x'', y'']`` (report
#: axes).
TRUTH_SIGNALS = ("boresight", "boresight_acceleration", "sensor_elevation",
                 "sensor_elevation_acceleration", "gimbal", "base_vibration")


@TemplateSystem.define("AntennaTruth_")
def AntennaTruth_(T):

    class Impl(LeafSystem_[T]):
        """The truth's signals (:data:`TRUTH_SIGNALS`) from the axis, the
        structure and the alidade's tilt: ``eps_b = q + S0 cos(q) + flexure +
        tilt``, ``eps_s`` the same with the sensors' mounting rotation
        (:func:`~.boresight.boresight_of`).

        .. pydrake_system::

            name: AntennaTruth
            input_ports:
            - axis
            - axis_acceleration
            - flexure
            - sensor_rotation
            - acceleration
            - tilt
            output_ports:
            - boresight
            - boresight_acceleration
            - sensor_elevation
            - sensor_elevation_acceleration
            - gimbal
            - base_vibration

        Parameters
        ----------
        sag : float
            ``S0``, rad.
        """

        def _construct(self, sag: float = 0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._sag = check_value("sag", sag, "real")
            self._in = {k: self.DeclareVectorInputPort(k, n) for k, n in (
                ("axis", 2), ("axis_acceleration", 1), ("flexure", 3), ("sensor_rotation", 3),
                ("acceleration", 1), ("tilt", 3))}
            for name, size, of, k in (("boresight", 2, "flexure", slice(0, 2)),
                                      ("boresight_acceleration", 1, "flexure", slice(2, 3)),
                                      ("sensor_elevation", 2, "sensor_rotation", slice(0, 2)),
                                      ("sensor_elevation_acceleration", 1, "sensor_rotation",
                                       slice(2, 3))):
                self.DeclareVectorOutputPort(name, size, self._make(of, k))
            self.DeclareVectorOutputPort("gimbal", 2, self._calc_gimbal)
            self.DeclareVectorOutputPort("base_vibration", 2, self._calc_vibration)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._sag, converter=converter)

        def _make(self, of, k):
            def calc(context, output):
                q, qd = self._in["axis"].Eval(context)
                qdd = self._in["axis_acceleration"].Eval(context)[0]
                delta = self._in[of].Eval(context) + self._in["tilt"].Eval(context)
                output.SetFromVector(np.array(boresight_of(q, qd, qdd, self._sag, delta)[k]))
            return calc

        def _calc_gimbal(self, context, output):
            output.SetFromVector(self._in["axis"].Eval(context))

        def _calc_vibration(self, context, output):
            a = self._in["acceleration"].Eval(context)[0]
            output.SetFromVector(np.array([0.0 * a, a]))

    return Impl


AntennaTruth = AntennaTruth_[None]


def gree_sensor(eps0: float, params=None, controller=None, sensor_substeps: int = 1):
    """The GREE as built as a sensor block: the full model, physical sensor,
    hybrid bearing and its sampled LQG (:func:`~gree_drake.diagram.build.
    build_gree_diagram`, monolithic), its bearing relaxed and its encoder
    zero at ``eps0``. Inputs ``sensor_elevation``,
    ``sensor_elevation_acceleration``, ``base_vibration``; output ``reading``
    (its ``readout``). The GREE inside is the subsystem ``gree``.

    Parameters
    ----------
    eps0 : float
        The elevation it starts at, rad.
    params : GreeParams, optional
        Its parameters (default the design report's).
    controller : SampledLqg, optional
        Its controller (default the design report's LQG).
    sensor_substeps : int
        As :func:`~gree_drake.diagram.build.build_gree_diagram`.
    """
    from ..analysis.lqg_design import design_lqg
    p = params or GreeParams.as_built()
    c = controller or design_lqg(p)
    p = p.with_changes(friction={"spring_rest_angle": float(eps0)})
    gree = build_gree_diagram(p, options=as_built(), execution="monolithic",
                              controller=dataclasses.replace(c, encoder_zero=float(eps0)),
                              sensor_substeps=sensor_substeps)
    gree.set_name("gree")
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", gree)
    b.ExportInput(g.GetInputPort("elevation"), "sensor_elevation")
    b.ExportInput(g.GetInputPort("elevation_acceleration"), "sensor_elevation_acceleration")
    b.ExportInput(g.GetInputPort("base_vibration"), "base_vibration")
    b.ExportOutput(g.GetOutputPort("readout"), "reading")
    d = b.Build()
    d.set_name("GreeSensor")
    return d


def default_sensors(d: AntennaDisturbance, eps0: float) -> dict:
    """``{"encoder": EncoderSensor, "gyro": GyroSensor}`` with their
    defaults, the encoder's pointing model carrying ``d.sag``.

    Parameters
    ----------
    d : AntennaDisturbance
        The antenna (its sag).
    eps0 : float
        The track's start, rad (the gyro's integral starts there).
    """
    return {"encoder": EncoderSensor(sag=d.sag), "gyro": GyroSensor(theta0=eps0)}


def start_axis(d: AntennaDisturbance, eps0: float, feedback_reads: str = "gimbal",
               tilt: float = 0.0) -> float:
    """The axis angle ``q0`` at which the fed-back sensor reads ``eps0`` at
    rest: ``q + S0 cos(q)`` (plus, for a sensor on the reflector, the mean
    wind's rotation at its mounting and the alidade's ``tilt``) equal to
    ``eps0``.

    Parameters
    ----------
    d : AntennaDisturbance
        The antenna.
    eps0 : float
        rad.
    feedback_reads : {'gimbal', 'sensor_elevation'}
        What the fed-back sensor reads.
    tilt : float
        The alidade's tilt at the start, rad.
    """
    extra = d.mean_sensor_rotation() + tilt if feedback_reads == "sensor_elevation" else 0.0
    q = eps0
    for _ in range(30):
        q = eps0 - d.sag * math.cos(q) - extra
    return q


def build_antenna(d: AntennaDisturbance | None = None, *, drive: DriveParams | None = None,
                  gains: DsnServoGains | None = None,
                  wind_torque: WindTorqueParams | None = None, sensors: dict | None = None,
                  feedback: str | None = "encoder", eps0: float | None = None,
                  track_rate: float = SIDEREAL_RATE, duration: float = 600.0,
                  noise: str = "random", noise_period: float = 1e-3):
    """The antenna's elevation as one Diagram (the module docstring).

    Inputs: with ``noise="input"``, ``gust_noise`` and ``<sensor>_noise``
    (unit white noise), and ``alidade_tilt`` ``[t, t', t'']`` (rad) always.
    Outputs: ``pointing_error`` (boresight less command, rad), ``boresight``
    ``[eps_b, eps_b']``, ``gimbal`` ``[q, q']``, and per sensor
    ``<name>_reading`` and ``<name>_error`` (its reading less the
    boresight). The drive is the subsystem ``drive``, the servo ``servo``,
    each sensor its name; :func:`start_at_rest` sets the run's start.

    Parameters
    ----------
    d : AntennaDisturbance, optional
        Structure and wind (default 10 m/s, modes at 1x).
    drive : DriveParams, optional
        The elevation drive.
    gains : DsnServoGains, optional
        The servo (default :func:`~.drive.design_dsn_servo` for ``drive``).
    wind_torque : WindTorqueParams, optional
        The wind's moment on the axis.
    sensors : dict, optional
        ``{name: System}`` (default :func:`default_sensors`).
    feedback : str or None
        The sensor the servo's position loop reads; None leaves the drive's
        ``motor_torque`` an input (``motor_torque``) and no servo.
    eps0 : float, optional
        The track's start, rad (default ``d.elevation``).
    track_rate : float
        The command's rate, rad/s.
    duration : float
        The command's length, s.
    noise : {'random', 'input'}
        Draw the noises in the diagram (Drake ``RandomSource`` s held
        ``noise_period`` s; seed with ``SetRandomContext``) or export them.
    noise_period : float
        s.
    """
    d = d or AntennaDisturbance()
    drive = drive or DriveParams()
    gains = gains or design_dsn_servo(drive)
    wt = wind_torque or WindTorqueParams()
    eps0 = d.elevation if eps0 is None else float(eps0)
    sensors = default_sensors(d, eps0) if sensors is None else dict(sensors)
    check_option("noise", noise, ("random", "input"))
    check_value("noise_period", noise_period, "positive")
    check_value("duration", duration, "positive")
    if feedback is not None and feedback not in sensors:
        raise ValueError(f"feedback: must be one of the sensors {', '.join(sensors)} or None "
                         f"(got {feedback!r})")
    b = DiagramBuilder()
    gust = _gust(b, d, noise, noise_period)
    st = b.AddNamedSystem("structure", ModalStructure(d))
    tq = b.AddNamedSystem("wind_torque", WindTorque(d.wind_mps, wt))
    dr = b.AddNamedSystem("drive", FlexibleDrive(drive))
    truth = b.AddNamedSystem("truth", AntennaTruth(d.sag))
    b.Connect(gust, st.GetInputPort("gust"))
    b.Connect(gust, tq.get_input_port())
    b.Connect(tq.get_output_port(), dr.GetInputPort("wind_torque"))
    b.Connect(dr.GetOutputPort("axis"), truth.GetInputPort("axis"))
    b.Connect(dr.GetOutputPort("axis_acceleration"), truth.GetInputPort("axis_acceleration"))
    ax0 = b.AddNamedSystem("axis_angle", MatrixGain(np.array([[1.0, 0.0]])))
    b.Connect(dr.GetOutputPort("axis"), ax0.get_input_port())
    b.Connect(ax0.get_output_port(), st.GetInputPort("elevation"))
    for k in ("flexure", "sensor_rotation", "acceleration"):
        b.Connect(st.GetOutputPort(k), truth.GetInputPort(k))
    b.ExportInput(truth.GetInputPort("tilt"), "alidade_tilt")
    cmd = b.AddNamedSystem("command", TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, duration], np.array([[eps0, eps0 + track_rate * duration]])), 1))
    readings = _add_sensors(b, sensors, truth, noise, noise_period)
    if feedback is None:
        b.ExportInput(dr.GetInputPort("motor_torque"), "motor_torque")
    else:
        sv = b.AddNamedSystem("servo", DsnServo(gains))
        b.Connect(cmd.get_output_port(), sv.GetInputPort("command"))
        b.Connect(readings[feedback], sv.GetInputPort("measured"))
        b.Connect(dr.GetOutputPort("motor_rate"), sv.GetInputPort("motor_rate"))
        b.Connect(sv.get_output_port(), dr.GetInputPort("motor_torque"))
    _export_errors(b, truth, cmd, readings)
    return b.Build()


def _gust(b, d, noise, period):
    """The gust's output port: drawn in the diagram or from an input."""
    if noise == "random":
        return gust_source(b, d, period)
    A, G, c = d.gust().state_space()
    if A.shape[0] == 0:
        return b.AddNamedSystem("gust", ConstantVectorSource(np.zeros(1))).get_output_port()
    filt = b.AddNamedSystem("gust", LinearSystem(A, G, c[None, :], np.zeros((1, G.shape[1]))))
    b.ExportInput(filt.get_input_port(), "gust_noise")
    return filt.get_output_port()


def _add_sensors(b, sensors, truth, noise, period) -> dict:
    """Each sensor wired by its ports' names; ``{name: reading port}``."""
    out = {}
    for name, system in sensors.items():
        s = b.AddNamedSystem(name, system)
        for i in range(s.num_input_ports()):
            port = s.get_input_port(i)
            k = port.get_name()
            if k == "noise":
                _noise(b, name, s, port, noise, period)
            elif k in TRUTH_SIGNALS:
                b.Connect(truth.GetOutputPort(k), port)
            else:
                raise ValueError(f"sensors[{name!r}]: input port {k!r} is none of the truth's "
                                 f"signals ({', '.join(TRUTH_SIGNALS)}) or 'noise'")
        if not s.HasOutputPort("reading"):
            raise ValueError(f"sensors[{name!r}]: needs an output port 'reading'")
        out[name] = s.GetOutputPort("reading")
    return out


def _noise(b, name, s, port, noise, period):
    if noise == "input":
        b.ExportInput(port, f"{name}_noise")
        return
    kinds = tuple(getattr(s, "noise_kinds", ("sample",) * port.size()))
    if len(kinds) != port.size() or not set(kinds) <= {"white", "sample"}:
        raise ValueError(f"sensors[{name!r}].noise_kinds: must give 'white' or 'sample' for "
                         f"each of its {port.size()} noise inputs (got {kinds})")
    src = b.AddNamedSystem(f"{name}_noise", RandomSource(RandomDistribution.kGaussian,
                                                         port.size(), period))
    scale = b.AddNamedSystem(f"{name}_noise_scale", MatrixGain(np.diag(
        [1.0 / math.sqrt(period) if k == "white" else 1.0 for k in kinds])))
    b.Connect(src.get_output_port(0), scale.get_input_port())
    b.Connect(scale.get_output_port(), port)


def _export_errors(b, truth, cmd, readings):
    """``pointing_error``, ``boresight``, ``gimbal``, each reading and its error."""
    both = b.AddNamedSystem("boresight_and_command", Multiplexer([2, 2]))
    b.Connect(truth.GetOutputPort("boresight"), both.get_input_port(0))
    b.Connect(cmd.get_output_port(), both.get_input_port(1))
    err = b.AddNamedSystem("pointing", MatrixGain(np.array([[1.0, 0.0, -1.0, 0.0]])))
    b.Connect(both.get_output_port(), err.get_input_port())
    b.ExportOutput(err.get_output_port(), "pointing_error")
    b.ExportOutput(truth.GetOutputPort("boresight"), "boresight")
    b.ExportOutput(truth.GetOutputPort("gimbal"), "gimbal")
    for name, port in readings.items():
        b.ExportOutput(port, f"{name}_reading")
        mux = b.AddNamedSystem(f"{name}_and_boresight", Multiplexer([1, 2]))
        b.Connect(port, mux.get_input_port(0))
        b.Connect(truth.GetOutputPort("boresight"), mux.get_input_port(1))
        e = b.AddNamedSystem(f"{name}_less_boresight", MatrixGain(np.array([[1.0, -1.0, 0.0]])))
        b.Connect(mux.get_output_port(), e.get_input_port())
        b.ExportOutput(e.get_output_port(), f"{name}_error")


def start_at_rest(diagram, context, d: AntennaDisturbance, *, drive: DriveParams | None = None,
                  gains: DsnServoGains | None = None,
                  wind_torque: WindTorqueParams | None = None, eps0: float | None = None,
                  feedback_reads: str = "gimbal", tilt: float = 0.0) -> dict:
    """Put :func:`build_antenna`'s diagram at rest in ``context``, the fed-back
    sensor reading the track's start (:func:`start_axis`): the gears wound
    and the rate loop's integral holding the mean wind's torque, the modes and
    the gust at rest, each sensor at its ``rest_state`` (a GREE by
    :func:`~gree_drake.diagram.rest.set_rest_state`). Returns ``{"q0",
    "sensor_elevation", "wind_torque"}`` (rad, rad, N m).

    Parameters
    ----------
    diagram : Diagram
        :func:`build_antenna`'s, built with the same arguments.
    context : Context
        The root context of the diagram it is in (or its own).
    d : AntennaDisturbance
        The antenna.
    drive, gains, wind_torque : optional
        As built.
    eps0 : float, optional
        The track's start, rad (default ``d.elevation``).
    feedback_reads : {'gimbal', 'sensor_elevation'}
        What the fed-back sensor reads.
    tilt : float
        The alidade's tilt at the start (the ``alidade_tilt`` input's), rad.
    """
    check_option("feedback_reads", feedback_reads, ("gimbal", "sensor_elevation"))
    drive = drive or DriveParams()
    gains = gains or design_dsn_servo(drive)
    wt = wind_torque or WindTorqueParams()
    eps0 = d.elevation if eps0 is None else float(eps0)
    check_value("tilt", tilt, "real")
    q0 = start_axis(d, eps0, feedback_reads, tilt)
    tau = wt.gain * d.wind_mps ** 2
    eps_s = q0 + d.sag * math.cos(q0) + d.mean_sensor_rotation() + tilt

    def sub(name):
        return diagram.GetSubsystemByName(name).GetMyMutableContextFromRoot(context)

    sub("drive").SetContinuousState(np.array([q0 - tau / drive.stiffness, q0, 0.0, 0.0]))
    if diagram.HasSubsystemNamed("servo"):
        sub("servo").SetContinuousState(np.array([0.0, -tau / (gains.inertia * gains.kri)]))
    for s in diagram.GetSystems():
        if hasattr(s, "rest_state"):
            s.GetMyMutableContextFromRoot(context).SetContinuousState(s.rest_state(eps_s))
        elif hasattr(s, "HasSubsystemNamed") and s.HasSubsystemNamed("gree"):
            set_rest_state(s.GetSubsystemByName("gree"), context, eps_s)
    return {"q0": q0, "sensor_elevation": eps_s, "wind_torque": tau}
