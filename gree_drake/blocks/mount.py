"""Mount kinematics (Eq. 5): the GREE at ``l0`` from the elevation axis."""
from __future__ import annotations

import numpy as np
from pydrake.math import cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params


@TemplateSystem.define("MountKinematics_")
def MountKinematics_(T):

    class Impl(LeafSystem_[T]):
        """Base acceleration of the rotor axis from elevation motion and vibration.

        Eq. (5), report axes (x down along gravity, y horizontal), the rotor
        axis at ``l0 (cos eps, -sin eps)`` from the elevation axis::

            x0'' = x0v'' - l0 (sin(eps) eps'' + cos(eps) eps'^2)      (5a)
            y0'' = y0v'' - l0 (cos(eps) eps'' - sin(eps) eps'^2)      (5b)

        ``x0v'', y0v''`` (the report's primed ``x0'', y0''``) are the
        antenna's vibration acceleration at the GREE. A block of its own,
        so the rotor sees only the acceleration of its axis and ``l0 = 0``
        (the GREE on the elevation axis) leaves only the vibration.

        .. pydrake_system::

            name: MountKinematics
            input_ports:
            - elevation
            - elevation_acceleration
            - vibration
            output_ports:
            - base_acceleration

        Ports (SI): ``elevation`` ``[eps, eps']`` (rad, rad/s);
        ``elevation_acceleration`` ``eps''`` (rad/s^2); ``vibration`` ``[x0v'', y0v'']`` (m/s^2);
        ``base_acceleration`` ``[x0'', y0'']`` (m/s^2).

        Parameter: ``params.mass.l0`` (m).
        """

        def _construct(self, params: GreeParams | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._l0 = self._params.mass.l0
            self._eps_in = self.DeclareVectorInputPort("elevation", 2)
            self._acc_in = self.DeclareVectorInputPort("elevation_acceleration", 1)
            self._vib_in = self.DeclareVectorInputPort("vibration", 2)
            self.DeclareVectorOutputPort("base_acceleration", 2, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        @property
        def params(self) -> GreeParams:
            """A copy of the parameters the block was built with."""
            return self._params.copy()

        def _calc(self, context, output):
            e, ed = self._eps_in.Eval(context)
            edd = self._acc_in.Eval(context)[0]
            v = self._vib_in.Eval(context)
            s, c = sin(e), cos(e)
            l0 = self._l0
            output.SetFromVector(np.array([
                v[0] - l0 * (s * edd + c * ed * ed),
                v[1] - l0 * (c * edd - s * ed * ed)]))

    return Impl


MountKinematics = MountKinematics_[None]
