"""The sensors other than the GREE as Drake ``LeafSystem`` s with named
ports: the gimbal encoder behind its pointing model, and the rate gyro with
its scale factor, bias and the Earth rate's residual. The GREE as built is
:func:`gree_drake.pointing.antenna_diagram.gree_sensor`. A sensor reads the truth's
signals by port name (:data:`gree_drake.pointing.antenna_diagram.TRUTH_SIGNALS`),
takes its unit noise on ``noise`` and puts out ``reading``.
"""
from __future__ import annotations

import math

import numpy as np
from pydrake.math import cos
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..units import SIDEREAL_RATE
from .antenna_blocks import state_of
from .sensors import EncoderParams, GyroParams


@TemplateSystem.define("EncoderSensor_")
def EncoderSensor_(T):

    class Impl(LeafSystem_[T]):
        """The gimbal encoder behind its pointing model: ``q + S0 cos(q) + r +
        sigma n`` (the model's sag term added back, its residual ``r``
        constant over a track, the quantization's white noise).

        .. pydrake_system::

            name: EncoderSensor
            input_ports:
            - gimbal
            - noise
            output_ports:
            - reading

        Ports (SI): ``gimbal`` ``[q, q']`` (rad, rad/s); ``noise`` n, a unit
        sample; ``reading`` (rad). The encoder sees neither the flexure nor the
        alidade's tilt.

        Parameters
        ----------
        encoder : EncoderParams, optional
            Its noise.
        sag : float
            The pointing model's ``S0``, rad.
        residual : float
            This track's pointing-model residual, rad (a draw of
            ``encoder.model_residual``).
        """

        def _construct(self, encoder: EncoderParams | None = None, sag: float = 0.0,
                       residual: float = 0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._e, self._s, self._r = encoder or EncoderParams(), float(sag), float(residual)
            self._g = self.DeclareVectorInputPort("gimbal", 2)
            self._n = self.DeclareVectorInputPort("noise", 1)
            self.DeclareVectorOutputPort("reading", 1, self._calc)
            self.noise_kinds = ("sample",)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._e, other._s, other._r, converter=converter)

        def _calc(self, context, output):
            q = self._g.Eval(context)[0]
            output.SetAtIndex(0, q + self._s * cos(q) + self._r
                              + self._e.noise * self._n.Eval(context)[0])

    return Impl


EncoderSensor = EncoderSensor_[None]

#: The Earth's rotation rate, rad/s.
EARTH_RATE = SIDEREAL_RATE


def earth_rate_on_axis(latitude: float, azimuth: float) -> float:
    """The Earth rate's component about a horizontal elevation axis, rad/s:
    ``Omega cos(lat) sin(az)`` (the axis points to ``az + 90 deg``; zero
    looking north or south).

    Parameters
    ----------
    latitude, azimuth : float
        rad.
    """
    return EARTH_RATE * math.cos(latitude) * math.sin(azimuth)


@TemplateSystem.define("GyroSensor_")
def GyroSensor_(T):

    class Impl(LeafSystem_[T]):
        """A rate gyro on the reflector, read as the integral of its rate.

        ``theta' = (1 + k) eps_s' + b + b_c + Omega + arw n_1``,
        ``b' = -b / tau + sigma sqrt(2 / tau) n_2``, reading ``theta + s n_3``:
        ``k`` the scale factor's error, ``b`` the Gauss-Markov bias, ``b_c``
        the rate bias constant over a track, ``Omega`` what is left of the
        Earth rate about the axis after its compensation.

        .. pydrake_system::

            name: GyroSensor
            input_ports:
            - sensor_elevation
            - noise
            output_ports:
            - reading

        Ports (SI): ``sensor_elevation`` ``[eps_s, eps_s']`` of its mounting
        (rad, rad/s); ``noise`` ``[n_1, n_2, n_3]``, unit white noise
        (intensity 1) and a unit sample; ``reading`` (rad). States ``[theta,
        b]``.

        Parameters
        ----------
        gyro : GyroParams, optional
            ARW, bias, output noise.
        theta0 : float
            The integrated angle's start, rad.
        scale_factor : float
            ``k``.
        constant_bias : float
            ``b_c``, rad/s (a draw of ``gyro.constant_bias``).
        earth_rate : float
            ``Omega``, rad/s (0: compensated exactly).
        """

        def _construct(self, gyro: GyroParams | None = None, theta0: float = 0.0,
                       scale_factor: float = 0.0, constant_bias: float = 0.0,
                       earth_rate: float = 0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._p = gyro or GyroParams()
            self._args = (float(theta0), float(scale_factor), float(constant_bias),
                          float(earth_rate))
            self._e = self.DeclareVectorInputPort("sensor_elevation", 2)
            self._n = self.DeclareVectorInputPort("noise", 3)
            self.DeclareContinuousState(BasicVector_[T](np.array([self._args[0], 0.0])))
            self.DeclareVectorOutputPort("reading", 1, self._calc)
            self.noise_kinds = ("white", "white", "sample")

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._p, *other._args, converter=converter)

        def rest_state(self, eps_s):
            """The state reading ``eps_s`` with no bias: ``[eps_s, 0]``."""
            return np.array([float(eps_s), 0.0])

        def DoCalcTimeDerivatives(self, context, derivatives):
            p, (_, k, bc, om) = self._p, self._args
            _, b = state_of(context)
            n = self._n.Eval(context)
            rate = self._e.Eval(context)[1]
            tau = p.bias_time_s
            derivatives.get_mutable_vector().SetFromVector(np.array([
                (1 + k) * rate + b + bc + om + p.arw * n[0],
                -b / tau + p.bias_instability * math.sqrt(2 / tau) * n[1]]))

        def _calc(self, context, output):
            output.SetAtIndex(0, state_of(context)[0]
                              + self._p.angle_noise * self._n.Eval(context)[2])

    return Impl


GyroSensor = GyroSensor_[None]
