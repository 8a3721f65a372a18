"""A sampled LQG controller: a Kalman predictor, a state-feedback gain and the drive limit, at a fixed rate.

At each sample ``t_k = k h`` it reads ``y_k = [accelerometer_voltage,
encoder_angle]`` and, on its design model ``z[k+1] = A z[k] + B c[k]`` whose
last element is the command the drive applies over ``[t_k, t_k+1)``::

    f_k = q_k + M (y_k - C q_k)                  (the filtered estimate)
    c_k = sat(-K f_k, voltage_limit)              (the command, computed now)
    q_k+1 = A f_k + B c_k                         (the prediction)
    r_k+1 = last element of q_k                   (applied one sample later)
    o_k+1 = eps element of f_k                    (the readout, held)

With ``observer_params``, a Dahl friction observer
(:mod:`gree_drake.controllers.friction_observer`) computes the bearing's
torque from the encoder, less the design model's bearing spring
``design_spring``; the controller takes that correction as a known part of
the torque disturbance ``d`` (in the prediction, and cancelled), so ``d`` is
left only what the observer's model misses. The observer reads the encoder
when the controller does (its output feeds through from the reading).

The encoder angle is read less ``encoder_zero`` (rad: the angle at which
the bearing was relaxed when the controller started, so that the design
model's bearing spring acts on the deflection from there), and the readout
adds it back.

``voltage_command`` is ``r``: the command computed at ``t_k`` reaches the drive
at ``t_k+1``, one sample of computation delay, held over the sample (a
zero-order hold). The estimator is fed the saturated command it actually
sent, so its disturbance estimate (the integral action) does not wind up on
the drive limit: observer-based anti-windup.

.. pydrake_system::

    name: SampledLqg
    input_ports:
    - accelerometer_voltage
    - encoder_angle
    output_ports:
    - voltage_command
    - readout
    - estimate

``readout`` (rad) is the elevation the GREE reports: the filtered estimate
of ``eps`` at the last sample, held until the next (so at most one period
old). ``estimate`` is ``q`` (the design model's predicted state, layout
``SampledLqg.state_names``). The design is
:func:`gree_drake.analysis.lqg_design.design_lqg`; this module only realizes it.
Built from Drake's C++ primitives (a discrete ``LinearSystem``, a
``MatrixGain`` and a ``Saturation``), so it costs no Python per sample.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (AffineSystem, ConstantVectorSource, LinearSystem,
                                        MatrixGain, Multiplexer, Saturation)

from ..params import GreeParams
from ..validation import POSITIVE, POSITIVE_OR_INF, check_value
from .friction_observer import FrictionObserver


@dataclass(frozen=True)
class SampledLqg:
    """A sampled LQG design (see the module docstring): ``period`` s; ``A``,
    ``B``, ``C`` the design model (M states, the last the applied command);
    ``M`` the filter's measurement-update gain (M x 2), ``K`` the gain (1 x M),
    ``voltage_limit`` V; ``state_names`` the layout; ``description`` one line.

    Attributes
    ----------
    period : float
        Sample period, s.
    A, B, C : ndarray
        The design model.
    M : ndarray
        The filter's gain.
    K : ndarray
        The regulator's gain.
    voltage_limit : float
        V.
    state_names : tuple of str
        The design model's states.
    description : str
        One line naming it.
    encoder_zero : float
        The encoder reading the estimator starts from, rad.
    observer_params : GreeParams, optional
        What the friction observer believes.
    observer_deadband : float
        Its reversal deadband, rad/s.
    design_spring : (float, float)
        The design model's spring (N m/rad) and rest angle (rad).
    """

    period: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    M: np.ndarray
    K: np.ndarray
    voltage_limit: float
    state_names: tuple
    description: str = ""
    encoder_zero: float = 0.0
    #: The Dahl friction observer's beliefs (``params.friction``), or None
    #: for none (:mod:`gree_drake.controllers.friction_observer`).
    observer_params: GreeParams | None = None
    observer_deadband: float = 3e-7
    #: The bearing spring of the design model (N m/rad): the observer's
    #: torque less this spring is what the controller is told.
    design_spring: float = 0.0

    def validate(self) -> None:
        check_value("period", self.period, POSITIVE)
        check_value("voltage_limit", self.voltage_limit, POSITIVE_OR_INF)
        m = self.A.shape[0]
        for name, shape in (("A", (m, m)), ("B", (m, 1)), ("C", (2, m)), ("M", (m, 2)),
                            ("K", (1, m))):
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"{name}: shape {got}, needs {shape}")
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name}: must be finite")
        if len(self.state_names) != m:
            raise ValueError(f"state_names: {len(self.state_names)} names for {m} states")

    #: The controller's kind (:data:`gree_drake.controllers.factory.CONTROLLER_KINDS`).
    kind = "lqg"

    @property
    def sample_hz(self) -> float:
        """The controller's rate, Hz."""
        return 1.0 / self.period

    def realize(self, anti_windup: bool = True, observer_form=None):
        """This design as a Drake Diagram (:func:`sampled_lqg_system`).

        Parameters
        ----------
        anti_windup : bool
            Hold the estimator's drive at the voltage limit.
        observer_form : callable, optional
            Turns the friction observer into another realization (the compiled one).
        """
        return sampled_lqg_system(self, anti_windup=anti_windup, observer_form=observer_form)

    def realize_compiled(self, compile_part):
        """This design realized for speed: its friction observer compiled by
        ``compile_part`` (:func:`gree_drake.diagram.compile_discrete.discrete_monolithic`);
        its estimator is a dense ``LinearSystem`` already, and one expression
        for the whole update would cost more per sample.

        Parameters
        ----------
        compile_part : callable
            Turns a discrete Python block into its compiled form.
        """
        return self.realize(observer_form=compile_part)

    def describe(self) -> str:
        """One line naming the controller (:attr:`description`)."""
        return self.description

    def torque_update(self) -> np.ndarray:
        """``fT``: the filtered estimate is ``f = (I - M C) q + M y + fT T``;
        the friction observer's torque ``T`` is read by the sensor as ``d``
        is (``C[:, d]``), so it is no innovation."""
        return -self.M @ self.C[:, self.state_names.index("torque_disturbance")]

    def static_state(self, y) -> np.ndarray:
        """The design model's state at rest that reads ``y`` = [accelerometer
        voltage (V), encoder angle less ``encoder_zero`` (rad)]: the rotor's
        tilt and the elevation solved from the two readings (the sensor reads
        the tilt, the encoder the elevation less it), every rate, the current,
        the torque disturbance and the command zero."""
        y = np.asarray(y, float).reshape(2)
        if not np.all(np.isfinite(y)):
            raise ValueError(f"y: the reading must be finite (got {y.tolist()})")
        tilt = self.state_names.index("rotor.theta1")
        eps = self.state_names.index("eps")
        q = np.zeros(self.A.shape[0])
        q[[tilt, eps]] = np.linalg.solve(self.C[:, [tilt, eps]], y)
        return q

    def update_matrices(self):
        """The realization's discrete ``LinearSystem``: state ``[q, r, o]``,
        input ``[y (2), c, T]`` (``y`` less the encoder zero, ``T`` the friction
        observer's torque: a known part of the torque disturbance, in the
        measurement and the prediction as ``d`` is and cancelled as ``d`` is);
        and the gain ``raw = G [q, r, o, y, T]`` before the limit."""
        m = self.A.shape[0]
        I_MC = np.eye(m) - self.M @ self.C
        k = self.state_names.index("eps")
        kd = self.state_names.index("torque_disturbance")
        fT = self.torque_update()
        bT = self.A[:, kd].copy()                            # T acts over the sample as d
        bT[kd] = 0.0                                         # ... but is not integrated
        Ad = np.zeros((m + 2, m + 2))
        Ad[:m, :m] = self.A @ I_MC
        Ad[m, m - 1] = 1.0                                   # r+ = the applied command
        Ad[m + 1, :m] = I_MC[k]                              # o+ = the filtered eps
        Bd = np.zeros((m + 2, 4))
        Bd[:m, :2] = self.A @ self.M
        Bd[:m, 2:3] = self.B
        Bd[:m, 3] = self.A @ fT + bT
        Bd[m + 1, :2] = self.M[k]
        Bd[m + 1, 3] = fT[k]
        G = np.hstack([-self.K @ I_MC, np.zeros((1, 2)), -self.K @ self.M,
                       -self.K @ fT[:, None] - self.K[:, kd:kd + 1]])
        return Ad, Bd, G


def sampled_lqg_system(design: SampledLqg, name: str = "SampledLqg",
                       anti_windup: bool = True, observer_form=None):
    """The Drake Diagram realizing ``design`` (ports: the module docstring).
    ``anti_windup=False`` feeds the estimator the command before the drive
    limit instead of the one the drive applies: the naive realization, which
    winds up (kept to show the difference, ``tests/test_lqg.py``).
    ``observer_form``: a function given the friction observer block that
    returns the system to run in its place, with its ports (the fast path's
    compiled form, :func:`gree_drake.diagram.compile_discrete.discrete_monolithic`);
    default the block itself.

    Parameters
    ----------
    design : SampledLqg
        The design.
    name : str
        The diagram's name.
    anti_windup : bool
        Hold the estimator's drive at the voltage limit.
    observer_form : callable, optional
        Turns the friction observer block into another realization (the compiled one).

    Returns
    -------
    Diagram
        Inputs ``accelerometer_voltage``, ``encoder_angle``; outputs
        ``voltage_command``, ``readout``, ``estimate``.
    """
    design.validate()
    Ad, Bd, G = design.update_matrices()
    ns = Ad.shape[0]
    m = design.A.shape[0]
    b = DiagramBuilder()
    # the measurements, the encoder less its zero
    y = b.AddNamedSystem("measurements", AffineSystem(
        D=np.eye(2), y0=np.array([0.0, -design.encoder_zero])))
    ins = b.AddNamedSystem("measurement_inputs", Multiplexer([1, 1]))
    b.Connect(ins.get_output_port(), y.get_input_port())
    core = b.AddNamedSystem("estimator", LinearSystem(
        Ad, Bd, np.eye(ns), np.zeros((ns, 4)), time_period=design.period))
    if design.observer_params is not None:
        obs = FrictionObserver(
            design.observer_params, design.period, design.observer_deadband,
            spring_stiffness=design.design_spring, spring_zero=design.encoder_zero)
        obs = b.AddNamedSystem("friction_observer",
                               obs if observer_form is None else observer_form(obs))
        torque = obs.GetOutputPort("torque_correction")
    else:
        torque = b.AddNamedSystem("no_friction_observer",
                                  ConstantVectorSource([0.0])).get_output_port()
    state_and_y = b.AddNamedSystem("state_measurements_torque", Multiplexer([ns, 2, 1]))
    gain = b.AddNamedSystem("gain", MatrixGain(G))
    limit = design.voltage_limit if math.isfinite(design.voltage_limit) else 1e300
    sat = b.AddNamedSystem("drive_limit", Saturation([-limit], [limit]))
    into_core = b.AddNamedSystem("core_inputs", Multiplexer([2, 1, 1]))
    b.Connect(core.get_output_port(), state_and_y.get_input_port(0))
    b.Connect(y.get_output_port(), state_and_y.get_input_port(1))
    b.Connect(torque, state_and_y.get_input_port(2))
    b.Connect(state_and_y.get_output_port(), gain.get_input_port())
    b.Connect(gain.get_output_port(), sat.get_input_port())
    b.Connect(y.get_output_port(), into_core.get_input_port(0))
    b.Connect((sat if anti_windup else gain).get_output_port(), into_core.get_input_port(1))
    b.Connect(torque, into_core.get_input_port(2))
    b.Connect(into_core.get_output_port(), core.get_input_port())
    r = _pick(b, "command_register", ns, [m])
    q = _pick(b, "prediction", ns, list(range(m)))
    o = b.AddNamedSystem("readout_register", AffineSystem(
        D=np.eye(ns)[[m + 1]], y0=np.array([design.encoder_zero])))
    for s in (r, q, o):
        b.Connect(core.get_output_port(), s.get_input_port())
    b.ExportInput(ins.get_input_port(0), "accelerometer_voltage")
    b.ExportInput(ins.get_input_port(1), "encoder_angle")
    if design.observer_params is not None:      # the observer reads the encoder too
        b.ConnectInput("encoder_angle", obs.get_input_port())
    b.ExportOutput(r.get_output_port(), "voltage_command")
    b.ExportOutput(o.get_output_port(), "readout")
    b.ExportOutput(q.get_output_port(), "estimate")
    d = b.Build()
    d.set_name(name)
    d.lqg_design = design       # what a GREE's rest state is set from
    return d


def start_from_reading(controller, root_context, design: SampledLqg) -> np.ndarray:
    """Start ``controller`` (:func:`sampled_lqg_system` of ``design``, inside
    the diagram whose context is ``root_context``) from the reading at its
    inputs: the estimator at :meth:`SampledLqg.static_state`, the command
    register at zero, the readout at the elevation read. A GREE switched on
    at rest reads its sensor before it drives the rotor; started at zero
    instead, the estimator first splits a rotor offset between rotor tilt and
    elevation, and the loop drives the rotor through it
    (``benchmarks/acquisition.py`` measures both). Call it after the plant's
    state is set (its sensor settled: the reading is what the start uses).
    Returns the static state.

    Parameters
    ----------
    controller : System
        The realized controller.
    root_context : Context
        The whole diagram's context.
    design : SampledLqg
        Its design.
    """
    ctx = controller.GetMyContextFromRoot(root_context)
    y = [controller.GetInputPort("accelerometer_voltage").Eval(ctx)[0],
         controller.GetInputPort("encoder_angle").Eval(ctx)[0] - design.encoder_zero]
    q = design.static_state(y)
    set_estimator_state(controller, controller.GetMyMutableContextFromRoot(root_context),
                        design, q)
    return q


def set_estimator_state(controller, context, design: SampledLqg, q) -> None:
    """Set the estimator of ``controller`` (:func:`sampled_lqg_system` of
    ``design``, plain or compiled) in ``context`` (its own) to the design
    model's state ``q``: the prediction ``q``, the command register at zero,
    the readout register at ``q``'s elevation.

    Parameters
    ----------
    controller : System
        The realized controller.
    context : Context
        Its context.
    design : SampledLqg
        Its design.
    q : array_like
        The design model's state (``design.state_names``).
    """
    q = np.asarray(q, float)
    start = np.concatenate([q, [0.0, q[design.state_names.index("eps")]]])
    if controller.HasSubsystemNamed("estimator"):
        estimator = controller.GetSubsystemByName("estimator")
        controller.GetMutableSubsystemContext(estimator, context).SetDiscreteState(start)
    else:   # compiled (diagram.compile_discrete.discrete_monolithic): the estimator's group first
        sampled = controller.GetSubsystemByName("sampled")
        sctx = controller.GetMutableSubsystemContext(sampled, context)
        x = sctx.get_discrete_state_vector().CopyToVector()
        x[:len(start)] = start
        sctx.SetDiscreteState(x)


def _pick(b, name, n, rows):
    """A MatrixGain picking ``rows`` of an ``n``-vector."""
    return b.AddNamedSystem(name, MatrixGain(np.eye(n)[rows]))
