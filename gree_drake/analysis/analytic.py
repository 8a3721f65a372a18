"""The report's closed-form error response, Eq. (11), on the reduced model."""
from __future__ import annotations

import math

import numpy as np

from ..controllers.pid import PidGains, design_pid
from ..geometry import check_mount, horizontal_travel
from ..params import GreeParams, resolve_params
from ..validation import check_option


def analytic_error_response(params: GreeParams | None = None,
                            gains: PidGains | tuple | None = None,
                            f_hz=(1.0,), back_emf: str = "absolute",
                            inertia: str = "eq7", mount: bool | str = False,
                            elevation: float = 0.0) -> np.ndarray:
    """The reduced-model error response ``theta1/eps`` in closed form.

    ``back_emf="absolute"`` is the report's Eq. (11)::

        theta1/eps = k k_r s / (s^3 + [2 zeta omega_N + K b1] s^2
                                    + [K b0 + omega_N^2] s + K b_minus1)

    with ``K = k_tau SF k_r / R`` and the Eq. (7) ``k_r``. With
    ``back_emf="relative"`` (stator on the housing) the back EMF also couples
    the housing's motion into the rotor and the numerator becomes
    ``k_r (k + c s) s``, ``c = k_tau k_v / R``.

    ``inertia="eq7"`` uses Eq. (7)'s ``k_r = 1/(I1 + m1 l1^2)`` and
    ``omega0^2 = m1 l1 g k_r``; ``inertia="block"`` uses the rotor block's
    exact ``k_r = 1/J`` and ``omega0^2 = k_x g / J`` (the accelerometer mass
    included, see :class:`gree_drake.blocks.rotor.Rotor`). The gains are used as
    given either way.

    ``mount`` adds what Eq. (11) leaves out of Eq. (5): at ``l0`` from the
    elevation axis the tangential acceleration moves the rotor axis
    horizontally by ``r eps''`` and drives the rotor's imbalance, adding
    ``-k_x r s^2`` to ``k + ...`` in the numerator (ideal tilt sensor;
    ``elevation`` eps0 rad). ``mount=True`` or ``"rigid"``: the point fixed
    to the reflector, ``r`` its horizontal travel
    (:func:`gree_drake.geometry.horizontal_travel`, ``l0 cos(eps0)`` at the
    report's geometry); ``"eq5_printed"``: Eq. (5) as printed, ``r = -l0
    cos(eps0)``.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    gains : PidGains or 3-tuple, optional
        The PID's ``b1, b0, b_minus1`` (default Eq. 12 at 0.01/500/500 Hz).
    f_hz : array_like
        Frequencies, Hz.
    back_emf : {'absolute', 'relative'}
        Where the back EMF comes from (as ``ModelOptions.back_emf``).
    inertia : {'eq7', 'block'}
        ``eq7`` the report's Eq. 7 rotor (the accelerometer mass dropped),
        ``block`` the one-body rotor block's (with it kept).
    mount : bool or {'rigid', 'eq5_printed'}
        Include the mount kinematics' ``l0 eps''`` term (``True``: ``"rigid"``).
    elevation : float
        Operating elevation, rad.

    Returns
    -------
    ndarray
        Complex ``theta1/eps`` at each frequency.
    """
    check_option("back_emf", back_emf, ("absolute", "relative"))
    check_option("inertia", inertia, ("eq7", "block"))
    p = resolve_params(params)
    b1, b0, bm1 = design_pid(p) if gains is None else PidGains(*gains)
    s = 2j * math.pi * np.atleast_1d(np.asarray(f_hz, dtype=float))
    mo = p.motor
    if inertia == "eq7":
        k_r, w0sq = p.k_r, p.omega0 ** 2
    else:
        k_r, w0sq = 1.0 / p.rotor_inertia, p.k_x * p.g / p.rotor_inertia
    c = mo.k_tau * mo.k_v / mo.R          # back-EMF damping, N m s/rad
    K = mo.k_tau * p.accelerometer.SF * k_r / mo.R
    den = (s ** 3 + (c * k_r + K * b1) * s ** 2
           + (K * b0 + w0sq + p.k * k_r) * s + K * bm1)
    spring = p.k + (c * s if back_emf == "relative" else 0.0)
    if mount is not False:
        form = "rigid" if mount is True else mount
        check_mount(form, p.mass.mount_angle)
        travel = horizontal_travel(p.mass.l0, p.mass.mount_angle, elevation, form)
        spring = spring - p.k_x * travel * s ** 2
    num = k_r * spring * s
    return num / den
