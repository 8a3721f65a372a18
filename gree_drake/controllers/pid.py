"""The PID controller of Fig. 10 (Eq. 10) and its design rule (Eq. 12)."""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params
from ..validation import POSITIVE, REAL, check_value, check_value_within


#: Eq. 12's closed-loop break frequencies of the report's design, Hz.
DEFAULT_F_HZ = (0.01, 500.0, 500.0)


class PidGains(NamedTuple):
    """Gains of ``H = b1 s + b0 + b_minus1 / s`` (Eq. 10).

    ``b1`` in V s/V, ``b0`` in V/V, ``b_minus1`` in V/(V s): the PID maps
    the accelerometer voltage to the motor drive voltage.
    """

    b1: float
    b0: float
    b_minus1: float

    #: The controller's kind (:data:`gree_drake.controllers.factory.DESIGNS`).
    kind = "pid"

    def realize(self):
        """This design as a Drake System (:class:`Pid`)."""
        return Pid(self)

    def describe(self) -> str:
        """One line naming the controller and its gains."""
        return "PID " + ", ".join(f"{k}={v:.6g}" for k, v in self._asdict().items())


#: The break frequencies a design takes, Hz (past them the gains are
#: infinite or lose every digit).
F_HZ_RANGE = (1e-6, 1e6)


def design_pid(params: GreeParams | None = None,
               f_hz: Sequence[float] = DEFAULT_F_HZ) -> PidGains:
    """Eq. (12): place the closed-loop poles of Eq. (11) at ``-2 pi f_i``.

    With ``K = k_tau SF k_r / R`` (the report's ``k_t``/``k_r`` in Eq. 12 is
    the motor torque constant ``k_tau``, docs/errata.md) and ``omega_i = 2 pi f_i``::

        b1      = (omega1 + omega2 + omega3 - 2 zeta omega_N) / K
        b0      = (omega1 omega2 + omega1 omega3 + omega2 omega3 - omega_N^2) / K
        b_minus1 = omega1 omega2 omega3 / K

    This designs on the reduced model of Fig. 10 (static motor, ideal
    accelerometer, back-EMF damping ``2 zeta omega_N = k_tau k_v k_r / R``).
    ``f_hz`` are the three closed-loop break frequencies in Hz.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    f_hz : 3 floats
        Eq. 12's closed-loop break frequencies ``f1, f2, f3``, Hz.

    Returns
    -------
    PidGains
        ``b1`` (V per V/s: s), ``b0`` (V/V), ``b_minus1`` (V per V s: 1/s).

    Examples
    --------
    >>> from gree_drake import GreeParams, design_pid
    >>> design_pid(GreeParams(), f_hz=(0.01, 500.0, 500.0))     # Eq. 12
    PidGains(b1=35.28..., b0=55416.8..., b_minus1=3482.1...)
    """
    p = resolve_params(params)
    if isinstance(f_hz, (str, bytes)) or not hasattr(f_hz, "__len__"):
        raise TypeError(f"f_hz: must be three frequencies in Hz (got {f_hz!r})")
    f = tuple(f_hz)
    if len(f) != 3:
        raise ValueError(f"f_hz: must hold three frequencies (got {len(f)})")
    w1, w2, w3 = (2.0 * math.pi * check_value_within(f"f_hz[{i}]", fi, POSITIVE, *F_HZ_RANGE,
                                                     "Hz")
                  for i, fi in enumerate(f))
    K = p.loop_gain
    return PidGains(
        b1=(w1 + w2 + w3 - p.two_zeta_omega_N) / K,
        b0=(w1 * w2 + w1 * w3 + w2 * w3 - p.omega_N ** 2) / K,
        b_minus1=w1 * w2 * w3 / K)


def declare_controller_ports(system, calc_command):
    """The controllers' common ports: inputs ``accelerometer_voltage`` and
    ``accelerometer_voltage_rate``, output ``voltage_command`` (computed by
    ``calc_command`` from the state and both inputs). Returns the inputs.

    Parameters
    ----------
    system : LeafSystem
        The controller being declared.
    calc_command : callable
        ``calc_command(context, output)`` of ``voltage_command``.
    """
    y = system.DeclareVectorInputPort("accelerometer_voltage", 1)
    ydot = system.DeclareVectorInputPort("accelerometer_voltage_rate", 1)
    system.DeclareVectorOutputPort(
        "voltage_command", 1, calc_command,
        prerequisites_of_calc={system.xc_ticket(), y.ticket(), ydot.ticket()})
    return y, ydot


def as_gains(gains) -> PidGains:
    """``gains`` (a PidGains or a 3-sequence) checked and as floats.

    Parameters
    ----------
    gains : PidGains or 3-sequence
        ``b1, b0, b_minus1``.
    """
    g = PidGains(*gains)
    for name, v in zip(PidGains._fields, g):
        check_value(f"gains.{name}", v, REAL)
    return PidGains(*(float(v) for v in g))


@TemplateSystem.define("Pid_")
def Pid_(T):

    class Impl(LeafSystem_[T]):
        """PID on the accelerometer voltage (Eq. 10), negative feedback.

        With ``y`` the accelerometer voltage, ``y'`` its rate and the
        integrator state ``z`` (``z' = y``, V s)::

            v_cmd = -(b1 y' + b0 y + b_minus1 z)

        i.e. ``v_cmd = -H(s) y`` with ``H = b1 s + b0 + b_minus1/s``. The sign
        makes a positive tilt drive a negative torque.

        .. pydrake_system::

            name: Pid
            input_ports:
            - accelerometer_voltage
            - accelerometer_voltage_rate
            output_ports:
            - voltage_command

        Ports (SI): ``accelerometer_voltage`` y (V);
        ``accelerometer_voltage_rate`` y' (V/s); ``voltage_command`` v_cmd (V).
        """

        def _construct(self, gains=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._gains = as_gains(design_pid() if gains is None else gains)
            self.DeclareContinuousState(1)
            self._y_in, self._ydot_in = declare_controller_ports(
                self, self._calc_command)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._gains, converter=converter)

        @property
        def gains(self) -> PidGains:
            return self._gains

        #: The controller's kind, as its design's.
        kind = "pid"

        def describe(self) -> str:
            """One line naming the controller and its gains."""
            return self._gains.describe()

        def _calc_command(self, context, output):
            b1, b0, bm1 = self._gains
            z = context.get_continuous_state_vector().GetAtIndex(0)      # the integrator
            y = self._y_in.Eval(context)[0]
            ydot = self._ydot_in.Eval(context)[0]
            output.SetAtIndex(0, -(b1 * ydot + b0 * y + bm1 * z))

        def DoCalcTimeDerivatives(self, context, derivatives):
            derivatives.get_mutable_vector().SetAtIndex(
                0, self._y_in.Eval(context)[0])

    return Impl


Pid = Pid_[None]
