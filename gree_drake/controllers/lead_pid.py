"""A controller for the full Fig. 7 model: the report's PID with lead sections.

The report's PID (Eq. 10, designed by Eq. 12 on the reduced Fig. 10 model)
is unstable on the full model: the motor's L/R pole (555.6 rad/s) and the
accelerometer's double pole (2 kHz) turn its 76 deg phase margin into -41 deg
(``tests/test_loop.py``). :class:`LeadPid` keeps that PID and follows it with three lead
sections, one zero on each of those poles, so the loop is the reduced design's
up to poles pushed ``motor_lead_ratio`` and ``accel_lead_ratio`` times higher.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
from pydrake.common.containers import namedview
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params
from ..validation import POSITIVE, check_value
from .pid import DEFAULT_F_HZ, PidGains, as_gains, declare_controller_ports, design_pid


class LeadSection(NamedTuple):
    """``(1 + s/zero)/(1 + s/pole)``, unity DC gain; rad/s."""

    zero: float
    pole: float


class LeadPidDesign(NamedTuple):
    """The PID gains (Eq. 12) and the lead sections that follow them."""

    gains: PidGains
    leads: tuple

    #: The controller's kind (:data:`gree_drake.controllers.factory.DESIGNS`).
    kind = "lead_pid"

    def realize(self):
        """This design as a Drake System (:class:`LeadPid`)."""
        return LeadPid(self)

    def describe(self) -> str:
        """One line naming the controller, its gains and its leads."""
        g = self.gains
        leads = "; ".join(f"({z:.6g}, {p:.6g})" for z, p in self.leads)
        return (f"lead PID b1={g.b1:.6g}, b0={g.b0:.6g}, b_minus1={g.b_minus1:.6g}, "
                f"lead (zero, pole) rad/s {leads}")

    def transfer(self, f_hz) -> np.ndarray:
        """``H(s) prod (1 + s/z)/(1 + s/p)`` at ``f_hz`` (the controller
        without its feedback sign), V/V."""
        s = 2j * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float))
        b1, b0, bm1 = self.gains
        out = b1 * s + b0 + bm1 / s
        for z, p in self.leads:
            out = out * (1 + s / z) / (1 + s / p)
        return out


def design_lead_pid(params: GreeParams | None = None,
                    f_hz: Sequence[float] = DEFAULT_F_HZ,
                    motor_lead_ratio: float = 100.0,
                    accel_lead_ratio: float = 4.0) -> LeadPidDesign:
    """The full-model design: Eq. 12's PID and three lead sections.

    One section puts its zero on the motor pole ``R/L`` and its pole
    ``motor_lead_ratio`` times higher; two put their zeros on the
    accelerometer's double pole ``2 pi f_break`` and their poles
    ``accel_lead_ratio`` times higher. ``f_hz`` are Eq. 12's closed-loop
    break frequencies (Hz). The defaults meet the design targets on the full
    linear model (see ``tests/test_lead_pid.py`` and the README's design
    summary for what they give).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    f_hz : 3 floats
        Eq. 12's closed-loop break frequencies, Hz.
    motor_lead_ratio : float
        Pole over zero of the motor section, >= 1.
    accel_lead_ratio : float
        Pole over zero of each accelerometer section, >= 1.

    Returns
    -------
    LeadPidDesign
    """
    p = resolve_params(params)
    rm = check_value("motor_lead_ratio", motor_lead_ratio, POSITIVE)
    ra = check_value("accel_lead_ratio", accel_lead_ratio, POSITIVE)
    if rm < 1 or ra < 1:
        raise ValueError("motor_lead_ratio, accel_lead_ratio: must be >= 1 "
                         f"(got {rm!r}, {ra!r}); below 1 a section lags")
    pa = p.p_accel
    return LeadPidDesign(
        gains=design_pid(p, f_hz),
        leads=(LeadSection(p.p3, rm * p.p3), LeadSection(pa, ra * pa),
               LeadSection(pa, ra * pa)))


@TemplateSystem.define("LeadPid_")
def LeadPid_(T):

    class Impl(LeafSystem_[T]):
        """PID (Eq. 10) on the accelerometer voltage, then lead sections.

        States: the PID's integrator ``z`` (``z' = y``) and one state ``x_k``
        per section. With ``u_0 = b1 y' + b0 y + b_minus1 z``, section ``k``
        (zero ``z_k``, pole ``p_k``, rad/s) is::

            x_k' = -p_k x_k + u_{k-1}
            u_k  = (p_k / z_k) (u_{k-1} + (z_k - p_k) x_k)

        i.e. ``u_k / u_{k-1} = (1 + s/z_k)/(1 + s/p_k)``; the output is
        ``v_cmd = -u_n`` (negative feedback, as :class:`gree_drake.controllers.pid.Pid`).
        The same ports as the PID, so it drops into the same diagram
        (``build_gree_diagram(..., controller=LeadPid(design))``).

        .. pydrake_system::

            name: LeadPid
            input_ports:
            - accelerometer_voltage
            - accelerometer_voltage_rate
            output_ports:
            - voltage_command

        Ports (SI): ``accelerometer_voltage`` y (V);
        ``accelerometer_voltage_rate`` y' (V/s); ``voltage_command`` (V).
        """

        def _construct(self, design: LeadPidDesign | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            design = design_lead_pid() if design is None else design
            gains = as_gains(design.gains)
            leads = tuple(LeadSection(check_value(f"leads[{i}].zero", z, POSITIVE),
                                      check_value(f"leads[{i}].pole", p, POSITIVE))
                          for i, (z, p) in enumerate(design.leads))
            self._design = LeadPidDesign(gains, leads)
            self._State = namedview("LeadPidState",
                                    ["z"] + [f"lead{k}" for k in range(len(leads))])
            self.DeclareContinuousState(1 + len(leads))
            self._y_in, self._ydot_in = declare_controller_ports(
                self, self._calc_command)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._design, converter=converter)

        @property
        def design(self) -> LeadPidDesign:
            return self._design

        #: The controller's kind, as its design's.
        kind = "lead_pid"

        def describe(self) -> str:
            """One line naming the controller, its gains and its leads."""
            return self._design.describe()

        @property
        def state_view(self):
            """The ``namedview`` class of the state: ``z``, then ``lead0``, ``lead1``..."""
            return self._State

        def _chain(self, context):
            """Each section's input ``u_{k-1}`` and the final output ``u_n``."""
            # the layout of self.state_view: [z, lead0, lead1, ...] (indexed, not
            # viewed: this runs twice per evaluation and a view costs more than it)
            x = context.get_continuous_state_vector().CopyToVector()
            b1, b0, bm1 = self._design.gains
            u = (b1 * self._ydot_in.Eval(context)[0]
                 + b0 * self._y_in.Eval(context)[0] + bm1 * x[0])
            inputs = []
            for k, (z, p) in enumerate(self._design.leads):
                inputs.append(u)
                u = (p / z) * (u + (z - p) * x[1 + k])
            return x, inputs, u

        def _calc_command(self, context, output):
            output.SetAtIndex(0, -self._chain(context)[2])

        def DoCalcTimeDerivatives(self, context, derivatives):
            x, inputs, _ = self._chain(context)
            xdot = [self._y_in.Eval(context)[0]]
            for k, (z, p) in enumerate(self._design.leads):
                xdot.append(-p * x[1 + k] + inputs[k])
            derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

    return Impl


LeadPid = LeadPid_[None]
