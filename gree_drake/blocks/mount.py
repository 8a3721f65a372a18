"""Mount kinematics (Eq. 5): the GREE at ``l0`` from the elevation axis."""
from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..geometry import check_mount, mount_acceleration
from ..params import GreeParams, resolve_params


@TemplateSystem.define("MountKinematics_")
def MountKinematics_(T):

    class Impl(LeafSystem_[T]):
        """Base acceleration of the rotor axis from elevation motion and vibration.

        The rotor axis is a point fixed to the reflector at ``l0`` from the
        elevation axis, its radius at ``mount_angle`` from the boresight
        (:mod:`gree_drake.geometry`), ``a = eps + mount_angle``; report axes
        (x down along gravity, y horizontal)::

            x0'' = x0v'' + l0 (-cos(a) eps'' + sin(a) eps'^2)
            y0'' = y0v'' + l0 (-sin(a) eps'' - cos(a) eps'^2)

        At the report's geometry (``mount_angle = -pi/2``) this is Eq. (5a)
        and Eq. (5b) with (5b)'s sign turned, ``y0'' = y0v'' + l0 (cos(eps)
        eps'' - sin(eps) eps'^2)``: the point turns with the reflector, in the
        sense of ``theta1`` and the encoder's ``beta = eps - theta1``.
        ``form="eq5_printed"`` is Eq. (5) as printed, ``y0'' = y0v'' - l0
        (cos(eps) eps'' - sin(eps) eps'^2)`` (docs/errata.md), for the
        report's geometry only. ``x0v'', y0v''`` (the report's primed ``x0'',
        y0''``) are the antenna's vibration acceleration at the GREE. A block
        of its own, so the rotor sees only the acceleration of its axis and
        ``l0 = 0`` (the GREE on the elevation axis) leaves only the vibration.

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

        Parameters: ``params.mass.l0`` (m), ``params.mass.mount_angle`` (rad);
        ``form`` ``"rigid"`` (default) or ``"eq5_printed"``
        (``ModelOptions.mount``).
        """

        def _construct(self, params: GreeParams | None = None, form: str = "rigid",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            check_mount(form, self._params.mass.mount_angle)
            self._form = form
            self._eps_in = self.DeclareVectorInputPort("elevation", 2)
            self._acc_in = self.DeclareVectorInputPort("elevation_acceleration", 1)
            self._vib_in = self.DeclareVectorInputPort("vibration", 2)
            self.DeclareVectorOutputPort("base_acceleration", 2, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._form, converter=converter)

        @property
        def params(self) -> GreeParams:
            """A copy of the parameters the block was built with."""
            return self._params.copy()

        @property
        def form(self) -> str:
            """``"rigid"`` or ``"eq5_printed"``."""
            return self._form

        def _calc(self, context, output):
            eps, eps_dot = self._eps_in.Eval(context)
            eps_ddot = self._acc_in.Eval(context)[0]
            vib = self._vib_in.Eval(context)
            m = self._params.mass
            ax, ay = mount_acceleration(m.l0, m.mount_angle, eps, eps_dot, eps_ddot,
                                        self._form)
            output.SetFromVector(np.array([vib[0] + ax, vib[1] + ay]))

    return Impl


MountKinematics = MountKinematics_[None]
