"""How the DSN-structured servo's pointing moves with its unsourced figures:
the drive's inertia and locked-rotor frequency, the loops' bandwidths, and
the wind's moment coefficient on the axis, one at a time on the nominal
antenna (:func:`~gree_drake.pointing.expected_servo.dsn_pointing`, filters
designed on the nominal antenna).
"""
from __future__ import annotations

from .antenna_blocks import WindTorqueParams
from .drive import DriveParams, design_dsn_servo, dsn_drive_model
from .expected_servo import expected_pointing
from .fusion import fused_readout
from .truth import plant
from .sensors import gree_loop
from .structure import AntennaDisturbance
from .uncertainty import SERVO_READOUTS

#: The nominal figures (each an assumption, no source found) and the values
#: each is run over: ``{factor: (nominal, values)}``.
DSN_FACTORS = {"inertia": (1.0e7, (3.0e6, 1.0e7, 3.0e7)),
               "locked_rotor_hz": (4.0, (2.0, 4.0, 8.0)),
               "rate_hz": (1.0, (0.5, 1.0, 2.0)),
               "position_hz": (0.3, (0.1, 0.3, 0.6)),
               "moment_coefficient": (0.1, (0.0, 0.05, 0.1, 0.3))}


def dsn_case(factor: str | None = None, value: float | None = None) -> dict:
    """``{"drive", "rate_hz", "position_hz", "wind_torque"}``: the nominal
    DSN servo case with ``factor`` set to ``value``.

    Parameters
    ----------
    factor : str, optional
        Of :data:`DSN_FACTORS`.
    value : float, optional
        Its value.
    """
    case = {k: v[0] for k, v in DSN_FACTORS.items()}
    if factor is not None:
        if factor not in DSN_FACTORS:
            raise ValueError(f"factor: must be one of {', '.join(DSN_FACTORS)} "
                             f"(got {factor!r})")
        case[factor] = float(value)
    drive = DriveParams(inertia=case["inertia"], locked_rotor_hz=case["locked_rotor_hz"])
    return {"drive": drive, "rate_hz": case["rate_hz"], "position_hz": case["position_hz"],
            "wind_torque": WindTorqueParams(moment_coefficient=case["moment_coefficient"])}


def dsn_one_factor(d: AntennaDisturbance | None = None, duration: float = 660.0,
                   settle: float = 60.0, grid_s: float = 10.0) -> list:
    """Rows ``{"factor", "value", readout: pointing rms mdeg}`` over
    :data:`DSN_FACTORS`, on ``d`` (default the nominal antenna at 10 m/s), the
    filters designed on it.

    Parameters
    ----------
    d : AntennaDisturbance, optional
        The antenna.
    duration, settle : float
        The track and its start-up left out, s.
    grid_s : float
        The window is sampled this often, s.
    """
    d = d or AntennaDisturbance()
    p = plant(d, gree_loop())
    filters = {r: fused_readout(p, r) for r in SERVO_READOUTS if r != "encoder"}
    rows = []
    for factor, (_, values) in DSN_FACTORS.items():
        for v in values:
            c = dsn_case(factor, v)
            gains = design_dsn_servo(c["drive"], c["rate_hz"], c["position_hz"])
            model = dsn_drive_model(p.dt, c["drive"], gains,
                                    c["wind_torque"].slope(d.wind_mps))
            row = {"factor": factor, "value": v}
            for r in SERVO_READOUTS:
                row[r] = expected_pointing(p, p, r, filters.get(r), duration, settle,
                                           grid_s=grid_s, drive=model)
            rows.append(row)
    return rows


def dsn_one_factor_table(rows: list) -> str:
    """:func:`dsn_one_factor`'s rows as a Markdown table (mdeg, 3 figures).

    Parameters
    ----------
    rows : list of dict
        The rows.
    """
    head = "| factor | value | " + " | ".join(SERVO_READOUTS) + " |"
    lines = [head, "| --- | --- | " + " | ".join("---" for _ in SERVO_READOUTS) + " |"]
    for r in rows:
        lines.append(f"| {r['factor']} | {r['value']:g} | "
                     + " | ".join(f"{r[k]:.3g}" for k in SERVO_READOUTS) + " |")
    return "\n".join(lines)


__all__ = ["DSN_FACTORS", "dsn_case", "dsn_one_factor", "dsn_one_factor_table"]
