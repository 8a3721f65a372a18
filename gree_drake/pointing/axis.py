"""The example antenna's elevation axis and its servo, as blocks: the axis
and reflector (:class:`AntennaElevation`: gimbal angle, gravity sag, one
flexible mode) and the PID servo with acceleration feedforward
(:class:`ElevationServo`), with their parameters (:class:`AntennaParams`).
:mod:`gree_drake.examples.antenna_loop` wires them with the GREE; the pointing
studies close the servo on their readouts.

Model (an example, not a particular antenna):

- elevation axis: ``J q'' = tau`` (kg m^2, N m), ``q`` the gimbal angle;
- reflector boresight ``eps_b = q + S0 cos(q) + eta``: gravity sag ``S0
  cos(q)`` (largest at the horizon) and a flexible mode ``eta'' + 2 zeta w
  eta' + w^2 eta = -q''`` (base-excited by the axis);
- servo: PID on ``e = eps_cmd - measured`` plus acceleration feedforward,
  ``tau = J (eps_cmd'' + kp e + kd e' + ki int e)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.containers import namedview
from pydrake.math import cos, sin
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import check_value


@dataclass
class AntennaParams:
    """Example elevation axis and structure.

    ``J`` kg m^2; ``sag_amplitude`` S0 rad (sag ``S0 cos q``); ``mode_hz`` Hz
    and ``mode_zeta`` of the flexible mode; ``servo_hz`` Hz, the servo's
    bandwidth (its PID poles, kept well below the mode); ``filter_ratio``:
    the measurement filter's corner over ``servo_hz``.

    Attributes
    ----------
    J : float
        Axis inertia, kg m^2.
    sag_amplitude : float
        S0, rad.
    mode_hz : float
        The flexible mode, Hz.
    mode_zeta : float
        Its damping ratio.
    servo_hz : float
        Servo bandwidth, Hz.
    filter_ratio : float
        Measurement filter corner over ``servo_hz``.
    """

    J: float = 1.0e6
    sag_amplitude: float = math.radians(5e-3)
    mode_hz: float = 2.0
    mode_zeta: float = 0.02
    servo_hz: float = 0.3
    filter_ratio: float = 5.0

    def validate(self):
        for name in ("J", "mode_hz", "mode_zeta", "servo_hz", "filter_ratio"):
            check_value(f"antenna.{name}", getattr(self, name), "positive")
        check_value("antenna.sag_amplitude", self.sag_amplitude, "real")


#: The axis and reflector's state: gimbal angle and rate, flexible mode and rate.
AntennaState = namedview("AntennaState", ["q", "qdot", "eta", "etadot"])


@TemplateSystem.define("AntennaElevation_")
def AntennaElevation_(T):

    class Impl(LeafSystem_[T]):
        """Elevation axis and reflector: torque in, gimbal angle and boresight out.

        States ``[q, q', eta, eta']``. See the module docstring for the
        equations.

        .. pydrake_system::

            name: AntennaElevation
            input_ports:
            - torque
            output_ports:
            - gimbal_angle
            - boresight
            - boresight_acceleration

        Ports (SI): ``torque`` (N m); ``gimbal_angle`` q (rad);
        ``boresight`` ``[eps_b, eps_b']`` (rad, rad/s), from the state alone
        (the GREE's ``elevation`` input); ``boresight_acceleration``
        ``eps_b''`` (rad/s^2), which the torque drives at once (the GREE's
        ``elevation_acceleration`` input).

        Parameters
        ----------
        antenna : AntennaParams, optional
            The axis and structure (default ``AntennaParams()``).
        q0 : float
            The gimbal's starting angle, rad.
        """

        def _construct(self, antenna: AntennaParams | None = None, q0: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._a = AntennaParams() if antenna is None else antenna
            self._a.validate()
            self._q0 = float(q0)
            self._tau = self.DeclareVectorInputPort("torque", 1)
            self.DeclareContinuousState(BasicVector_[T](np.array([q0, 0.0, 0.0, 0.0])),
                                        1, 1, 2)
            self.DeclareVectorOutputPort("gimbal_angle", 1, self._calc_q,
                                         prerequisites_of_calc={self.xc_ticket()})
            self.DeclareVectorOutputPort("boresight", 2, self._calc_boresight,
                                         prerequisites_of_calc={self.xc_ticket()})
            self.DeclareVectorOutputPort("boresight_acceleration", 1,
                                         self._calc_boresight_acceleration)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._a, other._q0, converter=converter)

        def _accels(self, context):
            x = AntennaState(context.get_continuous_state_vector().CopyToVector())
            w = 2 * math.pi * self._a.mode_hz
            qdd = self._tau.Eval(context)[0] / self._a.J
            etadd = -qdd - 2 * self._a.mode_zeta * w * x.etadot - w * w * x.eta
            return x, qdd, etadd

        def DoCalcTimeDerivatives(self, context, derivatives):
            x, qdd, etadd = self._accels(context)
            derivatives.get_mutable_vector().SetFromVector(
                np.array([x.qdot, qdd, x.etadot, etadd]))

        def _calc_q(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(0))

        def _calc_boresight(self, context, output):
            x = AntennaState(context.get_continuous_state_vector().CopyToVector())
            S, q, qd = self._a.sag_amplitude, x.q, x.qdot
            output.SetFromVector(np.array([q + S * cos(q) + x.eta,
                                           qd - S * sin(q) * qd + x.etadot]))

        def _calc_boresight_acceleration(self, context, output):
            x, qdd, etadd = self._accels(context)
            S, q, qd = self._a.sag_amplitude, x.q, x.qdot
            output.SetAtIndex(0, qdd - S * (cos(q) * qd * qd + sin(q) * qdd) + etadd)

    return Impl


AntennaElevation = AntennaElevation_[None]


@TemplateSystem.define("ElevationServo_")
def ElevationServo_(T):

    class Impl(LeafSystem_[T]):
        """PID elevation servo with acceleration feedforward.

        ``tau = J (eps_cmd'' + kp e + kd e' + ki z)``, ``e = eps_cmd - 2
        eps_cmd' / w_f - m``, ``z' = e``, ``e' = eps_cmd' - m'``, where ``m``
        is the measured angle through a critically damped second order at
        ``w_f`` = ``filter_ratio`` x the servo bandwidth (``m'' = w_f^2
        (measured - m) - 2 w_f m'``; it starts at ``measured0``). The filter
        lags a ramp by ``2 eps_cmd' / w_f``, which ``e`` allows for, so a
        track is followed without offset. The torque depends on the states
        and the command only, so the loop has no algebraic part. Gains put
        the three closed-loop poles at ``-2 pi servo_hz``.

        .. pydrake_system::

            name: ElevationServo
            input_ports:
            - command
            - measured
            output_ports:
            - torque

        Ports (SI): ``command`` ``[eps, eps', eps'']`` (rad, rad/s, rad/s^2);
        ``measured`` the angle the loop closes on (rad); ``torque`` (N m).

        Parameters
        ----------
        antenna : AntennaParams, optional
            The axis and structure (default ``AntennaParams()``).
        measured0 : float
            The measurement filter's starting value, rad.
        """

        def _construct(self, antenna: AntennaParams | None = None,
                       measured0: float = 0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._a = AntennaParams() if antenna is None else antenna
            self._m0 = float(measured0)
            w = 2 * math.pi * self._a.servo_hz
            self._kd, self._kp, self._ki = 3 * w, 3 * w * w, w ** 3
            self._wf = self._a.filter_ratio * w
            self._cmd = self.DeclareVectorInputPort("command", 3)
            self._meas = self.DeclareVectorInputPort("measured", 1)
            self.DeclareContinuousState(BasicVector_[T](np.array([0.0, self._m0, 0.0])))
            self.DeclareVectorOutputPort(
                "torque", 1, self._calc,
                prerequisites_of_calc={self.xc_ticket(), self._cmd.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._a, other._m0, converter=converter)

        def _error(self, c, m):
            """``e``: the command, less the filter's ramp lag, less ``m``."""
            return c[0] - 2.0 * c[1] / self._wf - m

        def _calc(self, context, output):
            c = self._cmd.Eval(context)
            z, m, md = context.get_continuous_state_vector().CopyToVector()
            e = self._error(c, m)
            output.SetAtIndex(0, self._a.J * (c[2] + self._kp * e
                                              + self._kd * (c[1] - md) + self._ki * z))

        def DoCalcTimeDerivatives(self, context, derivatives):
            c = self._cmd.Eval(context)
            z, m, md = context.get_continuous_state_vector().CopyToVector()
            y = self._meas.Eval(context)[0]
            wf = self._wf
            derivatives.get_mutable_vector().SetFromVector(np.array(
                [self._error(c, m), md, wf * wf * (y - m) - 2 * wf * md]))

    return Impl


ElevationServo = ElevationServo_[None]
