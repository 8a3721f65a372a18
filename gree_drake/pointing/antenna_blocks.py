"""The antenna's structure as Drake ``LeafSystem`` s with named ports: the
modes under the gust, and the wind's torque on the elevation axis. The drive
and its servo are :mod:`.drive`, the sensors :mod:`.sensor_blocks`.

:mod:`gree_drake.pointing.antenna_diagram` wires them, with the gust source and the
GREE as built, into one diagram; :func:`~gree_drake.pointing.antenna_diagram.
linearized_structure` is Drake's ``Linearize`` of the structure, the model
:mod:`gree_drake.pointing.truth` and the filters are built on. Parameters and
their sources (or the ranges studied where there is none) are in
docs/disturbance.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..scalar import absolute
from ..validation import check_value, check_value_within
from .structure import AntennaDisturbance

#: Air density at sea level in the ISA, kg/m^3 (Goldstone's 1 km is ~10 % less).
AIR_DENSITY = 1.225


def state_of(context):
    """A context's continuous state as a vector.

    Parameters
    ----------
    context : Context
        A leaf system's context.
    """
    return context.get_continuous_state_vector().CopyToVector()


def _dot(a, b):
    """``sum a_i b_i`` for any Drake scalar (no numpy matmul on objects)."""
    return sum(ai * bi for ai, bi in zip(a, b))


@TemplateSystem.define("ModalStructure_")
def ModalStructure_(T):

    class Impl(LeafSystem_[T]):
        """The reflector's modes under the gust, seen at the beam and at the
        sensors' mounting (:mod:`gree_drake.pointing.structure`'s equation).

        ``q_i'' = -w_i^2 q_i - 2 zeta_i w_i q_i' + w_i^2 s phi_i (2 V / V_ref^2) u``;
        the GREE's horizontal travel ``sum r_i(eps) q_i`` with ``r_i`` the
        mount's travel at the axis's elevation ``eps`` (the geometry follows
        the antenna; its acceleration is taken as ``sum r_i(eps) q_i''``,
        quasi-static in ``eps``). Each output adds the mean wind's static part.

        .. pydrake_system::

            name: ModalStructure
            input_ports:
            - gust
            - elevation
            output_ports:
            - flexure
            - sensor_rotation
            - translation
            - acceleration

        Ports (SI): ``gust`` u (m/s); ``elevation`` the axis angle (rad);
        ``flexure`` the boresight's ``[sum q_i, its rate, acceleration]``
        (rad, rad/s, rad/s^2); ``sensor_rotation`` the same of ``sum
        sensor_ratio_i q_i``; ``translation`` (m) and ``acceleration``
        (m/s^2), the GREE's horizontal motion. States ``[q_1, q_1', q_2, ...]``.

        Parameters
        ----------
        disturbance : AntennaDisturbance
            The structure and the wind.
        """

        def _construct(self, disturbance: AntennaDisturbance | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            d = self._d = disturbance or AntennaDisturbance()
            k_w = 2.0 * d.wind_mps / d.reference_wind_mps ** 2
            self._w = np.array([2 * math.pi * m.hz for m in d.modes])
            self._zeta = np.array([m.zeta for m in d.modes])
            self._force = self._w ** 2 * d.mode_scale * d.static_deflection * k_w * np.array(
                [m.share for m in d.modes])
            self._ratio = np.array([m.sensor_ratio for m in d.modes])
            self._mean = d.load_ratio * d.static_deflection * np.array([m.share for m in d.modes])
            self._gust = self.DeclareVectorInputPort("gust", 1)
            self._eps = self.DeclareVectorInputPort("elevation", 1)
            self.DeclareContinuousState(BasicVector_[T](np.zeros(2 * len(d.modes))))
            self.DeclareVectorOutputPort("flexure", 3, self._calc_flexure)
            self.DeclareVectorOutputPort("sensor_rotation", 3, self._calc_sensor)
            self.DeclareVectorOutputPort("translation", 1, self._calc_translation)
            self.DeclareVectorOutputPort("acceleration", 1, self._calc_acceleration)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._d, converter=converter)

        def _modes(self, context):
            """``(q, q', q'')`` of every mode."""
            x = state_of(context)
            q, qd = x[0::2], x[1::2]
            u = self._gust.Eval(context)[0]
            return q, qd, -self._w ** 2 * q - 2 * self._zeta * self._w * qd + self._force * u

        def _travels(self, context):
            eps = self._eps.Eval(context)[0]
            return [m.travel(eps) for m in self._d.modes]

        def DoCalcTimeDerivatives(self, context, derivatives):
            _, qd, qdd = self._modes(context)
            derivatives.get_mutable_vector().SetFromVector(np.ravel(np.column_stack([qd, qdd])))

        def _calc_flexure(self, context, output):
            q, qd, qdd = self._modes(context)
            output.SetFromVector(np.array([self._d.mean_flexure() + sum(q), sum(qd),
                                           sum(qdd)]))

        def _calc_sensor(self, context, output):
            q, qd, qdd = self._modes(context)
            r = self._ratio
            output.SetFromVector(np.array([self._d.mean_sensor_rotation() + _dot(r, q),
                                           _dot(r, qd), _dot(r, qdd)]))

        def _calc_translation(self, context, output):
            q, _, _ = self._modes(context)
            r = self._travels(context)
            output.SetAtIndex(0, sum(ri * (qi + si) for ri, qi, si in
                                     zip(r, q, self._mean)))

        def _calc_acceleration(self, context, output):
            _, _, qdd = self._modes(context)
            output.SetAtIndex(0, sum(ri * ai for ri, ai in zip(self._travels(context), qdd)))

    return Impl


ModalStructure = ModalStructure_[None]


@dataclass(frozen=True)
class WindTorqueParams:
    """The wind's moment about the elevation axis, ``tau = 1/2 rho C_m A D
    (V + u)|V + u|``, ``A = pi D^2 / 4``.

    Attributes
    ----------
    moment_coefficient : float
        ``C_m``: no source was found for a 34 m dish's elevation moment
        coefficient; docs/disturbance.md studies a range.
    dish_m : float
        ``D``, m.
    air_density : float
        ``rho``, kg/m^3.
    """

    moment_coefficient: float = 0.1
    dish_m: float = 34.0
    air_density: float = AIR_DENSITY

    def __post_init__(self):
        check_value_within("wind_torque.moment_coefficient", self.moment_coefficient,
                           "nonnegative", 0.0, 2.0)
        check_value("wind_torque.dish_m", self.dish_m, "positive")
        check_value("wind_torque.air_density", self.air_density, "positive")

    @property
    def gain(self) -> float:
        """``1/2 rho C_m A D``, N m s^2/m^2."""
        return 0.5 * self.air_density * self.moment_coefficient * math.pi * self.dish_m ** 3 / 4

    def slope(self, wind_mps: float) -> float:
        """``d tau / d u`` at the mean wind ``V``: ``2 gain V``, N m s/m.

        Parameters
        ----------
        wind_mps : float
            m/s.
        """
        return 2.0 * self.gain * wind_mps


@TemplateSystem.define("WindTorque_")
def WindTorque_(T):

    class Impl(LeafSystem_[T]):
        """The wind's moment on the elevation axis (:class:`WindTorqueParams`).

        .. pydrake_system::

            name: WindTorque
            input_ports:
            - gust
            output_ports:
            - torque

        Ports (SI): ``gust`` u (m/s); ``torque`` (N m), the dynamic pressure's
        moment, its mean included.

        Parameters
        ----------
        wind_mps : float
            The mean wind ``V``, m/s.
        params : WindTorqueParams, optional
            The coefficient and the dish.
        """

        def _construct(self, wind_mps: float = 10.0, params: WindTorqueParams | None = None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._v, self._p = float(wind_mps), params or WindTorqueParams()
            self._u = self.DeclareVectorInputPort("gust", 1)
            self.DeclareVectorOutputPort("torque", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._v, other._p, converter=converter)

        def _calc(self, context, output):
            v = self._v + self._u.Eval(context)[0]
            output.SetAtIndex(0, self._p.gain * v * absolute(v))

    return Impl


WindTorque = WindTorque_[None]


