"""Linear analysis of GREE diagrams from Drake's linearization.

- :func:`linearize`: Drake's ``Linearize`` of any exported input -> output
  pair, as a :class:`LinearModel` ``(A, B, C, D)``.
- :func:`frequency_response`: the response over a grid of Hz. From
  ``elevation`` the GREE's two elevation inputs (``[eps, eps']`` and
  ``eps''``) are taken as one ``[eps, eps', eps'']``, so the transfer
  function to an output is ``G0(s) + s G1(s) + s^2 G2(s)``: the response to
  the elevation signal itself (pass ``input_index`` for one raw column).
- :func:`closed_loop_poles`, :func:`damping_ratios`.
- :func:`gree_drake.analysis.analytic.analytic_error_response`: the report's closed-form Eq. (11).

Loop analysis (margins of the loop broken at the controller) is in
:mod:`gree_drake.analysis.loop`.

Everything here is written on numpy linear algebra; no control-systems
library is used. A diagram with discrete or abstract state (noise sources,
the hybrid friction memory) cannot be linearized by Drake; it would abort
the process, so :func:`linearize` refuses it with a ``ValueError`` first.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize

from ..diagram.state import continuous_state_names
from ..statespace import StateSpace, default_names, signal_names
from ..validation import POSITIVE, REAL, check_instance, check_value
from .response import FrequencyResponse

#: Inputs whose vector stacks a signal and its time derivatives.
DERIVATIVE_STACKED_INPUTS = {"elevation": 3}


def frequencies(f_hz) -> np.ndarray:
    """``f_hz`` as a 1-D float array of frequencies (Hz), each finite and
    >= 0, else a ``ValueError`` naming ``f_hz`` and the first bad one.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz.
    """
    try:
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"f_hz: must be numbers (got {f_hz!r})") from None
    bad = ~np.isfinite(f) | (f < 0)
    if f.ndim != 1 or bad.any():
        k = int(np.argmax(bad)) if f.ndim == 1 else 0
        raise ValueError(f"f_hz: must be finite frequencies >= 0 Hz in one dimension "
                         f"(got {float(f.reshape(-1)[k])!r} at index {k})")
    return f


@dataclass(frozen=True, eq=False, repr=False)
class LinearModel(StateSpace):
    """``x' = A x + B u``, ``y = C x + D u`` about an operating point: a
    :class:`~gree_drake.statespace.StateSpace` between two ports, its
    signals named by them (``elevation[0]``.. for the elevation's
    ``[eps, eps', eps'']``) and its states by their blocks.

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    input_port, output_port : str
        The ports it was linearized between (``''`` if none).
    """

    input_port: str = ""
    output_port: str = ""

    def __post_init__(self):
        super().__post_init__()
        if self.inputs == default_names("u", self.ninputs):
            object.__setattr__(self, "inputs", signal_names(self.input_port or "u", self.ninputs))
        if self.outputs == default_names("y", self.noutputs):
            object.__setattr__(self, "outputs",
                               signal_names(self.output_port or "y", self.noutputs))

    def __repr__(self) -> str:
        p = self.poles()
        worst = f"; largest real part of a pole {p.real.max():.4g} rad/s" if p.size else ""
        ports = f" {self.input_port} -> {self.output_port}" if self.input_port else ""
        return (f"<LinearModel{ports}: {self.A.shape[0]} states, {self.B.shape[1]} inputs, "
                f"{self.C.shape[0]} outputs{worst}>")

    def siso(self) -> "LinearModel":
        """The model of one input where this one's is derivative-stacked (the
        elevation's ``[eps, eps', eps'']``), with the same response
        (:func:`gree_drake.analysis.siso.siso`); a one-input model as it is."""
        from .siso import siso
        return self if self.B.shape[1] == 1 else siso(
            self, DERIVATIVE_STACKED_INPUTS.get(self.input_port, self.B.shape[1]))

    def frequency_response(self, f_hz, input_index=None, output_index: int = 0
                           ) -> np.ndarray:
        """Complex response at ``f_hz`` (Hz) from one input to one output.

        ``input_index=None``: for a derivative-stacked input (``elevation``)
        the combined ``sum_k s^k G_k``; for a one-element input its only
        column; otherwise an index is required.
        """
        f = frequencies(f_hz)
        m = self.B.shape[1]
        stacked = DERIVATIVE_STACKED_INPUTS.get(self.input_port)
        if input_index is None and stacked != m and m != 1:
            raise ValueError(
                f"input_index: input {self.input_port!r} has {m} elements; "
                f"choose one (0..{m - 1})")
        out = np.empty(f.shape, dtype=complex)
        for i, fi in enumerate(f):
            s = 2j * math.pi * fi
            G = self.transfer(s)[output_index]
            if input_index is not None:
                out[i] = G[input_index]
            elif stacked == m:
                out[i] = sum(G[k] * s ** k for k in range(m))
            else:
                out[i] = G[0]
        return out


def _check_system(diagram) -> None:
    """Refuse, naming the argument, what is not a Drake System."""
    if not hasattr(diagram, "CreateDefaultContext"):
        raise TypeError(f"diagram: must be a Drake System (build_gree_diagram gives one; "
                        f"got {type(diagram).__name__})")


def operating_context(diagram, context=None, elevation: float = 0.0):
    """The operating point of a linearization: ``context`` when given, else
    the GREE at rest at ``elevation``: zero state, every input zero but the
    ``elevation`` input's first element.

    Parameters
    ----------
    diagram : Diagram
        The diagram.
    context : Context, optional
        Returned as it is when given.
    elevation : float
        rad.
    """
    _check_system(diagram)
    if context is not None:
        return _checked_context(diagram, context)
    elevation = check_value("elevation", elevation, REAL)
    context = diagram.CreateDefaultContext()
    for i in range(diagram.num_input_ports()):
        port = diagram.get_input_port(i)
        if not port.HasValue(context):
            value = np.zeros(port.size())
            if port.get_name() == "elevation":
                value[0] = elevation
            port.FixValue(context, value)
    return context


def _checked_context(diagram, context):
    """``context`` if it is ``diagram``'s with every input given a value; else
    an error naming ``context`` and what is missing."""
    from pydrake.systems.framework import Context
    check_instance("context", context, Context, " (the diagram's CreateDefaultContext())")
    try:
        diagram.ValidateContext(context)
    except RuntimeError:
        raise ValueError("context: it is not this diagram's (make it with "
                         "diagram.CreateDefaultContext())") from None
    missing = [diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())
               if not diagram.get_input_port(i).HasValue(context)]
    if missing:
        raise ValueError(f"context: its input port(s) {', '.join(missing)} have no value: "
                         "FixValue them, or pass elevation= without a context")
    return context


def drake_linearize(diagram, context, **kw):
    """Drake's ``Linearize``, a point that is not an equilibrium, or one
    where a compiled block has no derivative, reported as a ``ValueError``
    saying what to do.

    Parameters
    ----------
    diagram : Diagram
        The diagram.
    context : Context
        The operating point.
    **kw
        Passed to ``Linearize`` (the ports, the equilibrium tolerance).
    """
    try:
        return Linearize(diagram, context, **kw)
    except RuntimeError as e:
        if "NaN is detected during Symbolic" in str(e):
            raise ValueError(
                f"operating point: a compiled block of {diagram.get_name()!r} has no "
                "derivative there (Drake's symbolic derivative of |x| at x = 0 is 0/0: "
                "the Dahl bearing at rest); linearize the diagram built with "
                "execution='python', whose blocks take |x|'s derivative at 0 as "
                "0") from None
        if "equilibrium" not in str(e):
            raise
        raise ValueError(
            f"operating point: not an equilibrium of {diagram.get_name()!r} "
            "(with friction='linear' the spring must be relaxed there: set "
            "params.friction.spring_rest_angle to the operating elevation; "
            "or pass a context at an equilibrium)") from None


def linearize(diagram, input_port: str = "elevation",
              output_port: str = "elevation_error", context=None,
              elevation: float = 0.0,
              equilibrium_check_tolerance: float = 1e-6) -> LinearModel:
    """Drake's ``Linearize`` from one exported input to one exported output.

    The operating point is ``context``; by default the GREE at rest at
    ``elevation`` (rad): zero state, every other input zero. With the linear
    spring that is an equilibrium only where the spring is relaxed
    (``params.friction.spring_rest_angle == elevation``). Inputs other than
    ``input_port`` stay at their values in the context.

    Parameters
    ----------
    diagram : Diagram
        A diagram with continuous state only.
    input_port, output_port : str
        Exported port names.
    context : Context, optional
        The operating point (default: at rest).
    elevation : float
        The operating elevation when ``context`` is not given, rad.
    equilibrium_check_tolerance : float
        Drake's check that the operating point is an equilibrium.

    Returns
    -------
    LinearModel
        ``(A, B, C, D)`` with the port names.

    Examples
    --------
    >>> from gree_drake import build_gree_diagram
    >>> from gree_drake.analysis import linearize
    >>> lin = linearize(build_gree_diagram(), "elevation", "elevation_error")
    >>> lin.B.shape[1], lin.siso().B.shape[1]    # [eps, eps', eps''], then eps alone
    (3, 1)
    """
    _check_system(diagram)
    for kind, has, names in (
            ("input", diagram.HasInputPort, input_port),
            ("output", diagram.HasOutputPort, output_port)):
        if not isinstance(names, str):
            raise TypeError(f"{kind}_port: must be a port's name (got {names!r})")
        if not has(names):
            ports = [diagram.get_input_port(i).get_name() for i in
                     range(diagram.num_input_ports())] if kind == "input" else [
                diagram.get_output_port(i).get_name() for i in
                range(diagram.num_output_ports())]
            raise ValueError(f"{kind}_port: {names!r} is not a port of "
                             f"{diagram.get_name()!r} (ports: {', '.join(ports)})")
    context = operating_context(diagram, context, elevation)
    if not context.has_only_continuous_state():
        raise ValueError(
            f"diagram {diagram.get_name()!r}: has discrete or abstract state "
            "(noise sources, hybrid friction memory); Drake's Linearize would "
            "abort the process. Linearize the noise-free, continuous-state "
            "variant (friction='dahl' or 'linear').")
    # from the elevation signal: both elevation inputs, as one [eps, eps', eps'']
    names = (("elevation", "elevation_acceleration") if input_port == "elevation"
             and diagram.HasInputPort("elevation_acceleration") else (input_port,))
    y_port = diagram.GetOutputPort(output_port)
    parts = [_linearize_pair(diagram, context, diagram.GetInputPort(n).get_index(),
                             y_port, equilibrium_check_tolerance) for n in names]
    states = continuous_state_names(diagram)
    if len(states) != parts[0][0].shape[0] or len(set(states)) != len(states):
        states = ()
    return LinearModel(A=parts[0][0], B=np.hstack([q[1] for q in parts]), C=parts[0][2],
                       D=np.hstack([q[3] for q in parts]), states=tuple(states),
                       input_port=input_port, output_port=output_port)


def _linearize_pair(diagram, context, u_index, y_port, tolerance):
    """``(A, B, C, D)`` of Drake's ``Linearize`` from input ``u_index`` to ``y_port``."""
    if _depends(diagram, context, u_index, y_port):
        lin = drake_linearize(diagram, context, input_port_index=u_index,
                         output_port_index=y_port.get_index(),
                         equilibrium_check_tolerance=tolerance)
        C, D = np.array(lin.C()), np.array(lin.D())
    else:
        # Drake's Linearize crashes the process (drake 1.51.1) on an output
        # that depends on neither the state nor the input chosen (a Python
        # block's AutoDiff output then has no derivatives): C = 0, D = 0.
        lin = drake_linearize(diagram, context, input_port_index=u_index,
                         output_port_index=OutputPortSelection.kNoOutput,
                         equilibrium_check_tolerance=tolerance)
        C = np.zeros((y_port.size(), lin.A().shape[0]))
        D = np.zeros((y_port.size(), lin.B().shape[1]))
    return np.array(lin.A()), np.array(lin.B()), C, D


def _depends(diagram, context, u_index, y_port) -> bool:
    """Whether ``y_port`` may depend on the continuous state or on input
    ``u_index`` at ``context``: its AutoDiff value carries derivatives."""
    ad = diagram.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    x = context.get_continuous_state_vector().CopyToVector()
    u = diagram.get_input_port(u_index).Eval(context)
    seeded = InitializeAutoDiff(np.concatenate([x, u]))[:, 0]
    ctx.SetTime(context.get_time())
    ctx.get_mutable_continuous_state_vector().SetFromVector(seeded[:len(x)])
    for i in range(diagram.num_input_ports()):
        value = (seeded[len(x):] if i == u_index
                 else diagram.get_input_port(i).Eval(context).astype(float))
        ad.get_input_port(i).FixValue(ctx, np.asarray(value, dtype=object)
                                      if i == u_index else value)
    y = ad.GetOutputPort(y_port.get_name()).Eval(ctx)
    return any(yi.derivatives().size > 0 for yi in y)


def frequency_response(diagram, f_hz, input_port: str = "elevation",
                       output_port: str = "elevation_error",
                       input_index=None, output_index: int = 0,
                       context=None, elevation: float = 0.0) -> FrequencyResponse:
    """Frequency response of a diagram from Drake's linearization.

    Parameters
    ----------
    diagram : Diagram
        A diagram with continuous state only.
    f_hz : array_like
        Frequencies, Hz (finite, >= 0).
    input_port, output_port : str
        Exported port names; from ``elevation`` the two elevation inputs act as one
        ``[eps, eps', eps'']``.
    input_index : int, optional
        One raw column of the input instead of the combined response.
    output_index : int
        The output element.
    context : Context, optional
        The operating point (default: at rest).
    elevation : float
        The operating elevation when ``context`` is not given, rad.

    Returns
    -------
    FrequencyResponse
        ``f_hz`` and the complex response; ``.plot()`` draws its Bode plot.

    Examples
    --------
    >>> from gree_drake import build_gree_diagram
    >>> from gree_drake.analysis import frequency_response
    >>> fr = frequency_response(build_gree_diagram(), [1.0, 10.0])
    >>> fr
    <FrequencyResponse elevation -> elevation_error: 2 points, 1-10 Hz; peak -71.58 dB at 10 Hz>
    >>> fig = fr.plot()                          # a Bode plot, as a Figure
    """
    f = frequencies(f_hz)
    lin = linearize(diagram, input_port, output_port, context=context,
                    elevation=elevation)
    return FrequencyResponse(f, lin.frequency_response(f, input_index, output_index),
                             label=f"{input_port} -> {output_port}")


def closed_loop_poles(diagram, context=None, elevation: float = 0.0) -> np.ndarray:
    """Eigenvalues (rad/s) of a closed-loop diagram's linearization: the
    same for every execution of one model (a compiled block's constant dummy
    state, which has no dynamics, is left out).

    Parameters
    ----------
    diagram : Diagram
        A closed-loop diagram with continuous state only.
    context : Context, optional
        The operating point (default: at rest, see :func:`linearize`).
    elevation : float
        The operating elevation when ``context`` is not given, rad.

    Returns
    -------
    ndarray
        Closed-loop poles, rad/s, sorted.

    Examples
    --------
    >>> from gree_drake import build_gree_diagram
    >>> from gree_drake.analysis import closed_loop_poles
    >>> poles = closed_loop_poles(build_gree_diagram())
    >>> len(poles), bool(poles.real.max() < 0)             # stable
    (9, True)
    """
    context = operating_context(diagram, context, elevation)
    if not context.has_only_continuous_state():
        raise ValueError(
            f"diagram {diagram.get_name()!r}: has discrete or abstract state; "
            "Drake's Linearize would abort the process")
    lin = drake_linearize(diagram, context,
                    input_port_index=InputPortSelection.kNoInput,
                    output_port_index=OutputPortSelection.kNoOutput)
    A = np.array(lin.A())
    keep = _without_dummies(diagram, A)
    A = A[np.ix_(keep, keep)]
    return LinearModel(A=A, B=np.zeros((A.shape[0], 0)), C=np.zeros((0, A.shape[0])),
                       D=np.zeros((0, 0))).poles()


def _without_dummies(diagram, A: np.ndarray) -> np.ndarray:
    """The indices of ``A``'s states but a compiled block's constant dummy
    states (named ``.dummy``; Drake needs one in a stateless
    ``SymbolicVectorSystem``): their rows of ``A`` are zero, so each adds an
    exact pole at 0 that no signal has, and dropping them leaves the others
    exactly."""
    names = continuous_state_names(diagram)
    return np.array([i for i in range(A.shape[0])
                     if not (i < len(names) and names[i].endswith(".dummy")
                             and not np.any(A[i]))], dtype=int)


def damping_ratios(poles) -> np.ndarray:
    """``zeta = -Re(p) / |p|`` for each pole (1 for a pole at 0).

    Parameters
    ----------
    poles : array_like
        Poles, rad/s.
    """
    p = np.asarray(poles, dtype=complex)
    mag = np.abs(p)
    return np.where(mag > 0, -p.real / np.where(mag > 0, mag, 1.0), 1.0)


def log_grid(f_min: float = 1e-3, f_max: float = 5e3, n: int = 400) -> np.ndarray:
    """A logarithmic grid of ``n`` frequencies from ``f_min`` to ``f_max`` Hz.

    Parameters
    ----------
    f_min, f_max : float
        The ends, Hz (> 0).
    n : int
        Points.
    """
    lo = check_value("f_min", f_min, POSITIVE)
    hi = check_value("f_max", f_max, POSITIVE)
    if hi <= lo:
        raise ValueError(f"f_max: must be > f_min (got {hi!r} <= {lo!r})")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 2 <= n <= 10 ** 6:
        raise ValueError(f"n: must be a whole number from 2 to 1000000 (got {n!r})")
    return np.logspace(math.log10(lo), math.log10(hi), int(n))