"""An example antenna elevation loop with the GREE embedded as a sensor (its
axis and servo blocks: :mod:`gree_drake.pointing.axis`).

Why a GREE (the report's Section I): the gimbal encoder reads the elevation
axis, but the reflector's boresight differs from it by gravity sag and
structural flexure. The GREE, bolted to the reflector, reads the boresight's
elevation against gravity. :func:`build_pointing_diagram` puts both in one
diagram and lets the elevation servo close its loop on either.

Model (an example, not a particular antenna; parameters in
:class:`AntennaParams`):

- elevation axis: ``J q'' = tau`` (kg m^2, N m), ``q`` the gimbal angle;
- reflector boresight ``eps_b = q + S0 cos(q) + eta``: gravity sag ``S0
  cos(q)`` (largest at the horizon) and a flexible mode ``eta'' + 2 zeta w
  eta' + w^2 eta = -q''`` (base-excited by the axis);
- servo: PID on ``e = eps_cmd - measured`` plus acceleration feedforward,
  ``tau = J (eps_cmd'' + kp e + kd e' + ki int e)``, the measured angle being
  the gimbal encoder ``q`` or the GREE's encoder reading.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer

from ..blocks.sources import ElevationInput, ElevationSource
from ..controllers.lqg import SampledLqg
from ..diagram.build import build_gree_diagram
from ..diagram.options import as_built
from ..params import GreeParams, resolve_params
from ..pointing.axis import AntennaElevation, AntennaParams, ElevationServo
from ..units import SIDEREAL_RATE
from ..validation import check_option, check_value




def build_pointing_diagram(feedback: str = "gree", antenna: AntennaParams | None = None,
                           gree_params: GreeParams | None = None, eps0: float = 0.5,
                           track_rate: float = SIDEREAL_RATE, gree_options=None,
                           gree_controller: SampledLqg | None = None):
    """The antenna elevation loop with the GREE on the reflector.

    ``feedback``: ``"gree"`` (the servo reads the GREE) or ``"gimbal"`` (the
    axis encoder). ``eps0`` rad, ``track_rate`` rad/s: the commanded
    celestial track ``eps_cmd = eps0 + rate t``. The GREE is the Diagram of
    :func:`gree_drake.diagram.build.build_gree_diagram`, wired by port name:

    - default: the report's reduced model with Dahl friction (``gree_options``
      its keyword arguments), read by its encoder angle, as the report reads it;
    - ``gree_controller`` (a :class:`~gree_drake.controllers.lqg.SampledLqg`):
      the GREE as built, the full model, physical sensor, hybrid bearing and
      that controller (its encoder zero set to the start), mounted at
      ``gree_params.mass.l0`` from the elevation axis, read by its ``readout``.

    Outputs: ``pointing_error`` ``eps_b - eps_cmd`` (rad), ``gimbal_angle``
    (rad), ``gree_reading`` (rad), ``gree_reading_error`` (the reading less the
    boresight, rad), ``boresight`` ``[eps_b, eps_b']`` (rad, rad/s). The run
    starts at rest, pointed by the fed-back sensor.

    Parameters
    ----------
    feedback : {'gree', 'gimbal'}
        What the servo reads.
    antenna : AntennaParams, optional
        The axis and structure (default ``AntennaParams()``).
    gree_params : GreeParams, optional
        The GREE's parameters.
    eps0 : float
        The track's start, rad.
    track_rate : float
        Its rate, rad/s.
    gree_options : dict, optional
        ModelOptions of the default GREE.
    gree_controller : SampledLqg, optional
        The GREE as built, with this controller.
    """
    check_option("feedback", feedback, ("gree", "gimbal"))
    a = AntennaParams() if antenna is None else antenna
    p = resolve_params(gree_params)
    b = DiagramBuilder()
    # Start at rest where the fed-back angle reads eps0: the gimbal at eps0, or
    # (GREE feedback) the axis where the boresight q + S0 cos q is eps0.
    q0 = eps0
    if feedback == "gree":
        for _ in range(30):
            q0 = eps0 - a.sag_amplitude * math.cos(q0)
    boresight0 = q0 + a.sag_amplitude * math.cos(q0)
    p = p.with_changes(friction={"spring_rest_angle": boresight0})
    if gree_controller is None:
        opts = dict(fidelity="reduced", friction="dahl")
        opts.update(gree_options or {})
        reading = "encoder_angle"
    else:
        if gree_options:
            raise ValueError("gree_options: not with gree_controller (the GREE as built "
                             "is the full model, physical sensor, hybrid bearing)")
        opts = dict(options=as_built(), execution="monolithic",
                    controller=dataclasses.replace(gree_controller, encoder_zero=boresight0))
        reading = "readout"
    ant = b.AddNamedSystem("antenna", AntennaElevation(a, q0=q0))
    servo = b.AddNamedSystem("servo", ElevationServo(a, measured0=eps0))
    gree = b.AddNamedSystem("gree", build_gree_diagram(p, **opts))
    cmd = b.AddNamedSystem("command", ElevationSource(ElevationInput(
        eps0=eps0, rate=track_rate, jitter_amplitude=0.0)))
    vib = b.AddNamedSystem("no_vibration", ConstantVectorSource(np.zeros(2)))
    b.Connect(ant.GetOutputPort("boresight"), gree.GetInputPort("elevation"))
    b.Connect(ant.GetOutputPort("boresight_acceleration"),
              gree.GetInputPort("elevation_acceleration"))
    b.Connect(vib.get_output_port(), gree.GetInputPort("base_vibration"))
    b.Connect(cmd.get_output_port(), servo.GetInputPort("command"))
    b.Connect(servo.GetOutputPort("torque"), ant.GetInputPort("torque"))
    measured = (ant.GetOutputPort("gimbal_angle") if feedback == "gimbal"
                else gree.GetOutputPort(reading))
    b.Connect(measured, servo.GetInputPort("measured"))
    # pointing error = boresight - command; reading error = reading - boresight
    err = b.AddNamedSystem("pointing", MatrixGain(np.array([[1.0, 0, -1.0, 0, 0]])))
    both = b.AddNamedSystem("boresight_and_command", Multiplexer([2, 3]))
    b.Connect(ant.GetOutputPort("boresight"), both.get_input_port(0))
    b.Connect(cmd.get_output_port(), both.get_input_port(1))
    b.Connect(both.get_output_port(), err.get_input_port())
    r_err = b.AddNamedSystem("reading_error", MatrixGain(np.array([[1.0, -1.0, 0]])))
    r_in = b.AddNamedSystem("reading_and_boresight", Multiplexer([1, 2]))
    b.Connect(gree.GetOutputPort(reading), r_in.get_input_port(0))
    b.Connect(ant.GetOutputPort("boresight"), r_in.get_input_port(1))
    b.Connect(r_in.get_output_port(), r_err.get_input_port())
    b.ExportOutput(err.get_output_port(), "pointing_error")
    b.ExportOutput(ant.GetOutputPort("gimbal_angle"), "gimbal_angle")
    b.ExportOutput(gree.GetOutputPort(reading), "gree_reading")
    b.ExportOutput(r_err.get_output_port(), "gree_reading_error")
    b.ExportOutput(ant.GetOutputPort("boresight"), "boresight")
    return b.Build()


def example_pointing_run(feedback: str = "gree", duration: float = 4.0, settle: float = 1.0,
                 gree_params: GreeParams | None = None,
                 gree_controller: SampledLqg | None = None, accuracy: float = 1e-4) -> dict:
    """Simulate :func:`build_pointing_diagram` for ``duration`` s and return
    the rms and peak (mdeg) of ``pointing_error`` and ``gree_reading_error``
    after ``settle`` s (keys ``pointing_rms_mdeg``, ``pointing_peak_mdeg``,
    ``reading_rms_mdeg``, ``reading_peak_mdeg``).

    Parameters
    ----------
    feedback : {'gree', 'gimbal'}
        What the servo reads.
    duration : float
        s.
    settle : float
        Start-up left out, s.
    gree_params : GreeParams, optional
        The GREE's parameters.
    gree_controller : SampledLqg, optional
        As :func:`build_pointing_diagram`.
    accuracy : float
        The integrator's accuracy.
    """
    check_value("duration", duration, "positive")
    check_value("settle", settle, "nonnegative")
    if settle >= duration:
        raise ValueError(f"settle: must be below duration {duration:g} s (got {settle:g})")
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import VectorLogSink
    b = DiagramBuilder()
    d = b.AddSystem(build_pointing_diagram(feedback, gree_params=gree_params,
                                           gree_controller=gree_controller))
    logs = {k: b.AddSystem(VectorLogSink(1, 0.005))
            for k in ("pointing_error", "gree_reading_error")}
    for k, lg in logs.items():
        b.Connect(d.GetOutputPort(k), lg.get_input_port())
    sim = Simulator(b.Build())
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.get_mutable_context().SetAccuracy(1e-4)
    sim.AdvanceTo(duration)
    out = {}
    for key, name in (("pointing", "pointing_error"), ("reading", "gree_reading_error")):
        log = logs[name].FindLog(sim.get_context())
        x = np.degrees(log.data()[0][log.sample_times() > settle]) * 1e3
        out[f"{key}_rms_mdeg"] = float(np.sqrt(np.mean(x ** 2)))
        out[f"{key}_peak_mdeg"] = float(np.max(np.abs(x)))
    return out
