"""The readouts scored over an uncertainty set: the filters designed on the
nominal model only, each member of the set a truth drawn from the ranges no
source fixes (:data:`FACTORS`), its expected error over a track computed
exactly (:mod:`gree_drake.pointing.expected`), on the sweep engine's
dask.distributed workers (:func:`run_uncertainty`: resumable, a progress
line, ``scheduler=`` for a cluster).

Each member is scored with two designs: ``nominal`` (every fused readout's
filter designed once on the nominal antenna at
:data:`~gree_drake.pointing.structure.TRACK_START`) and ``scheduled`` (the
filter designed on the nominal structure at the member's own elevation and
mean wind, which an elevation encoder and an anemometer give). The set is
scored for both Ka criteria's rms limits (the 2 mdeg of the DSN's source,
and this package's 0.5); no peak, which needs a realization.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..validation import check_value, check_value_within
from .expected import expected_scores
from .fusion import READOUTS, fused_readout
from .truth import plant
from .sensors import EncoderParams, GreeNoise, GyroParams, gree_loop
from .structure import TRACK_START, AntennaDisturbance

#: The set's factors: ``{name: (kind, lo, hi)}``. ``uniform`` and
#: ``log_uniform`` between ``lo`` and ``hi``; ``signed`` a magnitude uniform
#: in ``lo..hi`` with a sign + or - alike (a lever arm's sign puts the GREE on
#: the other side of the mode's centre); ``choice`` one of the entries.
#: ``wind_factor`` scales the nominal mean wind, ``hz_factor`` every mode's
#: frequency, ``zeta_factor`` every mode's damping, ``lever_i`` and
#: ``ratio_i`` mode ``i``'s lever arm and sensor-to-beam ratio;
#: ``admittance_m`` the structure's effective size (0: a point gust);
#: ``arw_factor`` the gyro's angle random walk over its datasheet class's;
#: ``pointing_residual_mdeg`` the encoder's pointing-model residual in
#: elevation (rms, constant over a track: 1.4 mdeg with the DSN's
#: track-level compensation and 4.5 without it, IPN Progress Report 42-164);
#: ``gyro_bias_deg_h`` the gyro's rate bias constant over a track (rms; no
#: source: from a scale factor's error at the sidereal rate to a 5 % residual
#: of the 12 deg/h horizontal Earth rate at Goldstone).
FACTORS = {
    "wind_factor": ("uniform", 0.7, 1.3),
    "hz_factor": ("uniform", 0.9, 1.1),
    "zeta_factor": ("log_uniform", 0.5, 2.0),
    "lever_1": ("signed", 0.5, 1.5),
    "lever_2": ("signed", 0.5, 1.5),
    "lever_3": ("signed", 0.5, 1.5),
    "ratio_1": ("uniform", 0.7, 1.3),
    "ratio_2": ("uniform", 0.7, 1.3),
    "ratio_3": ("uniform", 0.7, 1.3),
    "spectrum": ("choice", "davenport", "kaimal"),
    "admittance_m": ("uniform", 0.0, 30.0),
    "arw_factor": ("log_uniform", 1.0, 10.0),
    "elevation_deg": ("uniform", 10.0, 80.0),
    "pointing_residual_mdeg": ("uniform", 0.0, 4.5),
    "gyro_bias_deg_h": ("log_uniform", 0.001, 1.0),
}
#: Where the GREE (and the gyro beside it) can be mounted, for the mounting
#: study: ``{name: (distance from the elevation axis m, angle of its radius
#: from the boresight rad)}`` with every mode taken as a rotation about the
#: elevation axis (the drive's locked-rotor mode is; no source gives the
#: others' centres). ``assumed``: the modes' own lever arms and centres of
#: :data:`~gree_drake.pointing.structure.DEFAULT_MODES`. The distances are
#: assumptions (no drawing of a 34 m antenna was found): the reflector's
#: vertex 3 m in front of the axis on the boresight (above the axis at any
#: elevation above 0), the elevation wheel's rim 6 m from it and below it at
#: 45 deg elevation, and 1 cm below the axis. Each member's ``lever_i``
#: magnitude scales the distance; the sign is the geometry's.
MOUNTS = {"assumed": None, "vertex": (3.0, 0.0), "wheel": (6.0, -0.75 * math.pi),
          "axis": (0.01, -0.75 * math.pi)}
#: The most members a set holds, and the most a robust design inflates the
#: GREE's noise by.
MAX_MEMBERS, MAX_INFLATE = 100_000, 1e6
#: The set samples each member's expected error every this many s: against
#: 0.5 s it moves the figures by 2e-4 of themselves at most (three members
#: checked; the tests check one).
GRID_S = 10.0
#: The readouts scored, and the fused ones a design applies to.
FUSED = tuple(k for k, v in READOUTS.items() if len(v) > 1)
DESIGNS = ("nominal", "scheduled")
#: The row's numbers: each readout's expected rms under the nominal design,
#: each fused readout's under the scheduled one, and the member's wall time.
METRICS = tuple(f"{r}_rms_mdeg" for r in READOUTS) + tuple(
    f"{r}_scheduled_rms_mdeg" for r in FUSED) + ("wall_time_s",)
#: The readouts the servo is closed on with ``servo=True``, and their columns:
#: the expected pointing error's rms (:mod:`.expected_servo`, the example's
#: axis and 0.3 Hz servo), the filters of the nominal design.
SERVO_READOUTS = ("encoder",) + FUSED
SERVO_METRICS = tuple(f"{r}_pointing_rms_mdeg" for r in SERVO_READOUTS)
#: With ``dsn_servo``: the pointing error with the DSN-structured servo
#: (:mod:`.drive`, its nominal drive and gains) on the flexible drive, the
#: wind's torque on the axis included, closed on each of them.
DSN_METRICS = tuple(f"{r}_dsn_rms_mdeg" for r in SERVO_READOUTS)
#: With ``inflated``: each fused readout's rms under a robust design, its
#: filter designed on the nominal antenna with the GREE's white noise
#: inflated (the filter trusts the GREE's fast reading, where the
#: acceleration it reads as tilt lives, less).
INFLATED_METRICS = tuple(f"{r}_inflated_rms_mdeg" for r in FUSED)


def metric(readout: str, design: str = "nominal") -> str:
    """The row column of ``readout``'s rms under ``design``.

    Parameters
    ----------
    readout : str
        Of :data:`~gree_drake.pointing.fusion.READOUTS`.
    design : {'nominal', 'scheduled', 'inflated', 'pointing'}
        The filter's design (a single sensor has only ``nominal``), or
        ``pointing``: the pointing error with the servo closed on it.
    """
    return f"{readout}_rms_mdeg" if design == "nominal" else f"{readout}_{design}_rms_mdeg"


@dataclass(frozen=True)
class UncertaintySpec:
    """The set: ``samples`` members drawn from :data:`FACTORS` (member ``i``
    from ``numpy.random.default_rng([seed, i])``, so it is the same alone or
    in any run), its modes' amplitude ``mode_scales[i % len]``.

    Attributes
    ----------
    samples : int
        Members.
    seed : int
        The set's seed.
    wind_mps : float
        The nominal mean wind, m/s.
    duration, settle : float
        Each member's track, s, and its start-up left out.
    mode_scales : tuple of float
        The modes' amplitudes, a share of the members each.
    mounts : tuple of str
        Where the GREE is mounted (:data:`MOUNTS`), a share of the members
        each (after the mode scales: member ``i`` takes mount
        ``(i // len(mode_scales)) % len(mounts)``).
    servo : bool
        Also the pointing error with the servo closed on each of
        :data:`SERVO_READOUTS` (:data:`SERVO_METRICS`).
    dsn_servo : bool
        Also with the DSN-structured servo (:data:`DSN_METRICS`).
    inflated : float
        With a factor above 1, also a robust design: the filters designed with
        the GREE's white-noise density times it (:data:`INFLATED_METRICS`);
        0 (the default) for none.
    """

    samples: int = 2000
    seed: int = 0
    wind_mps: float = 10.0
    duration: float = 660.0
    settle: float = 60.0
    mode_scales: tuple = (1.0, 10.0)
    mounts: tuple = ("assumed",)
    servo: bool = False
    inflated: float = 0.0
    dsn_servo: bool = False
    vary: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.samples, int) or not 1 <= self.samples <= MAX_MEMBERS:
            raise ValueError(f"samples: must be an integer in 1..{MAX_MEMBERS} (got "
                             f"{self.samples!r})")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed: must be a non-negative integer (got {self.seed!r})")
        check_value("wind_mps", self.wind_mps, "positive")
        check_value("duration", self.duration, "positive")
        check_value("settle", self.settle, "nonnegative")
        if self.settle >= self.duration:
            raise ValueError(f"settle: must be below duration {self.duration:g} s "
                             f"(got {self.settle:g})")
        if self.wind_mps * FACTORS["wind_factor"][2] > 40.0:
            raise ValueError(f"wind_mps: the set draws up to {FACTORS['wind_factor'][2]:g}x "
                             f"it, past 40 m/s (got {self.wind_mps:g})")
        scales = tuple(float(s) for s in self.mode_scales)
        if not scales:
            raise ValueError("mode_scales: needs at least one")
        for s in scales:
            check_value("mode_scales", s, "nonnegative")
        object.__setattr__(self, "mode_scales", scales)
        mounts = tuple(self.mounts)
        bad = [m for m in mounts if m not in MOUNTS]
        if not mounts or bad:
            raise ValueError(f"mounts: each must be one of {', '.join(MOUNTS)} (got "
                             f"{list(mounts)})")
        object.__setattr__(self, "mounts", mounts)
        if self.inflated != 0:
            check_value_within("inflated", self.inflated, "real", 1.0, MAX_INFLATE)
        vary = {**FACTORS, "mode_scale": ("grid",) + scales}
        if mounts != ("assumed",):
            vary["mount"] = ("grid",) + mounts
        object.__setattr__(self, "vary", vary)

    def to_plain(self) -> dict:
        """The spec as plain data (what a worker is sent, and ``spec.json``)."""
        out = {"kind": "pointing_uncertainty", "samples": self.samples, "seed": self.seed,
               "wind_mps": self.wind_mps, "duration": self.duration, "settle": self.settle,
               "mode_scales": list(self.mode_scales),
               "factors": {k: list(v) for k, v in FACTORS.items()}}
        if self.mounts != ("assumed",):
            out["mounts"] = list(self.mounts)
        if self.servo:
            out["servo"] = True
        if self.inflated:
            out["inflated"] = self.inflated
        if self.dsn_servo:
            out["dsn_servo"] = True
        return out

    def metrics(self) -> tuple:
        """The rows' numeric columns: :data:`METRICS`, with ``servo``
        :data:`SERVO_METRICS`, with ``inflated`` :data:`INFLATED_METRICS`."""
        return (METRICS + (SERVO_METRICS if self.servo else ())
                + (INFLATED_METRICS if self.inflated else ())
                + (DSN_METRICS if self.dsn_servo else ()))

    @classmethod
    def from_plain(cls, data: dict) -> "UncertaintySpec":
        """The spec :meth:`to_plain` gave.

        Parameters
        ----------
        data : dict
            Plain data.
        """
        return cls(samples=data["samples"], seed=data["seed"], wind_mps=data["wind_mps"],
                   duration=data["duration"], settle=data["settle"],
                   mode_scales=tuple(data["mode_scales"]),
                   mounts=tuple(data.get("mounts", ("assumed",))),
                   servo=bool(data.get("servo", False)),
                   inflated=float(data.get("inflated", 0.0)),
                   dsn_servo=bool(data.get("dsn_servo", False)))

    def draw(self, index: int) -> dict:
        """``{factor: value}`` of member ``index``, ``mode_scale`` with them.

        Parameters
        ----------
        index : int
            The member.
        """
        if not 0 <= index < self.samples:
            raise ValueError(f"index: must be in 0..{self.samples - 1} (got {index})")
        rng = np.random.default_rng([self.seed, index])
        out = {}
        for name, (kind, *args) in FACTORS.items():
            if kind == "uniform":
                out[name] = float(rng.uniform(args[0], args[1]))
            elif kind == "log_uniform":
                out[name] = float(math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))))
            elif kind == "signed":
                size = float(rng.uniform(args[0], args[1]))
                out[name] = size if rng.integers(0, 2) else -size
            else:
                out[name] = args[int(rng.integers(0, len(args)))]
        n = len(self.mode_scales)
        out["mode_scale"] = self.mode_scales[index % n]
        if "mount" in self.vary:
            out["mount"] = self.mounts[(index // n) % len(self.mounts)]
        return out

    def check_draws(self, indices=None) -> None:
        """Every member in ``indices`` (default all) builds a valid truth
        (no Drake, no fit)."""
        for i in range(self.samples) if indices is None else indices:
            member_truth(self, self.draw(i))

    def nominal(self, mode_scale: float, mount: str = "assumed") -> AntennaDisturbance:
        """The nominal antenna the filters are designed on, the GREE at ``mount``.

        Parameters
        ----------
        mode_scale : float
            The modes' amplitude.
        mount : str
            Of :data:`MOUNTS`.
        """
        d = AntennaDisturbance(wind_mps=self.wind_mps, mode_scale=mode_scale)
        if MOUNTS[mount] is None:
            return d
        r, angle = MOUNTS[mount]
        return dataclasses.replace(d, modes=tuple(
            dataclasses.replace(m, lever_arm_m=r, mount_angle=angle) for m in d.modes))


#: The one-factor curves the docs show, past the set's ranges where no source
#: bounds a factor: ``{factor: values}``.
ONE_FACTOR_VALUES = {"hz_factor": (0.5, 0.75, 1.0, 1.5, 2.0),
                     "zeta_factor": (0.25, 1.0, 4.0),
                     "admittance_m": (0.0, 5.0, 15.0, 30.0, 60.0),
                     "pointing_residual_mdeg": (0.0, 1.4, 4.5),
                     "gyro_bias_deg_h": (0.0, 0.01, 0.1, 1.0)}


def one_factor_table(spec: UncertaintySpec, values=None, mode_scale: float = 1.0) -> str:
    """A Markdown table of :func:`one_factor` over ``values`` (default
    :data:`ONE_FACTOR_VALUES`): each fused readout's expected rms (mdeg)
    under the nominal design, and the GREE alone.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    values : dict, optional
        ``{factor: values}``.
    mode_scale : float
        The modes' amplitude.
    """
    cols = ("encoder", "gree") + FUSED
    lines = ["| factor | value | " + " | ".join(cols) + " |", "|" + " --- |" * (len(cols) + 2)]
    for f, vs in (values or ONE_FACTOR_VALUES).items():
        for r in one_factor(spec, f, vs, mode_scale):
            lines.append(f"| {f} | {r[f]:g} | "
                         + " | ".join(f"{r[metric(c)]:.3g}" for c in cols) + " |")
    return "\n".join(lines)


def member_truth(spec: UncertaintySpec, drawn: dict):
    """``(AntennaDisturbance, GyroParams, EncoderParams)``: the truth of the
    member that drew ``drawn``.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    drawn : dict
        :meth:`UncertaintySpec.draw`'s.
    """
    mount = drawn.get("mount", "assumed")
    nominal = spec.nominal(drawn["mode_scale"], mount)
    modes = []
    for i, m in enumerate(nominal.modes, 1):
        lever = drawn[f"lever_{i}"]
        flip = lever < 0 and MOUNTS[mount] is None        # a mount's sign is its geometry's
        modes.append(dataclasses.replace(
            m, hz=m.hz * drawn["hz_factor"], zeta=m.zeta * drawn["zeta_factor"],
            lever_arm_m=m.lever_arm_m * abs(lever),
            mount_angle=m.mount_angle + (math.pi if flip else 0.0),
            sensor_ratio=drawn[f"ratio_{i}"]))
    truth = dataclasses.replace(
        nominal, wind_mps=spec.wind_mps * drawn["wind_factor"], modes=tuple(modes),
        spectrum=drawn["spectrum"], admittance_m=drawn["admittance_m"],
        elevation=math.radians(drawn["elevation_deg"]))
    gyro = GyroParams()
    gyro = dataclasses.replace(gyro, arw=gyro.arw * drawn["arw_factor"],
                               constant_bias=math.radians(drawn["gyro_bias_deg_h"]) / 3600.0)
    encoder = EncoderParams(model_residual=math.radians(drawn["pointing_residual_mdeg"]) / 1e3)
    return truth, gyro, encoder


@functools.lru_cache(maxsize=1)
def _loop():
    """The GREE as built, linearized once a process (building it anew each
    member holds on to Drake memory: 6.5 MB a member, measured)."""
    return gree_loop()


@functools.lru_cache(maxsize=8)
def _design(nominal: AntennaDisturbance, inflate: float = 1.0):
    """The plant and filters designed on ``nominal``, the GREE's white noise
    times ``inflate`` (kept: one per worker)."""
    noise = GreeNoise.report()
    p = plant(nominal, _loop(), noise=dataclasses.replace(noise, density=noise.density * inflate))
    return p, {k: fused_readout(p, k) for k in FUSED}


def evaluate(spec: UncertaintySpec, index: int) -> dict:
    """Member ``index``'s row: every readout's expected rms under both
    designs (:data:`METRICS`).

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    index : int
        The member.
    """
    t0 = time.perf_counter()
    drawn = spec.draw(index)
    row = {"index": index, "status": "ok", "message": None,
           **{f"vary.{k}": v for k, v in drawn.items()}, **evaluate_drawn(spec, drawn)}
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def evaluate_drawn(spec: UncertaintySpec, drawn: dict) -> dict:
    """``{metric: rms mdeg}`` (:data:`METRICS` but the wall time) of the
    member that drew ``drawn``.

    Parameters
    ----------
    spec : UncertaintySpec
        The set (its nominal wind, track and mounts).
    drawn : dict
        A draw, as :meth:`UncertaintySpec.draw` gives.
    """
    truth, gyro, encoder = member_truth(spec, drawn)
    pt = plant(truth, _loop(), gyro=gyro, encoder=encoder)
    design = spec.nominal(drawn["mode_scale"], drawn.get("mount", "assumed"))
    pd, filters = _design(design)
    names = list(READOUTS)
    nominal = expected_scores(pt, pd, filters, names, spec.duration, spec.settle,
                              grid_s=GRID_S)
    sched = dataclasses.replace(design, wind_mps=truth.wind_mps, elevation=truth.elevation)
    ps, fs = _design(sched)
    own = expected_scores(pt, ps, fs, list(FUSED), spec.duration, spec.settle, grid_s=GRID_S)
    out = {**{metric(r): nominal[r].rms_mdeg for r in names},
           **{metric(r, "scheduled"): own[r].rms_mdeg for r in FUSED}}
    if spec.servo:
        from .expected_servo import expected_pointing
        for r in SERVO_READOUTS:
            out[metric(r, "pointing")] = expected_pointing(
                pt, pd, r, filters.get(r), spec.duration, spec.settle, grid_s=GRID_S)
    if spec.dsn_servo:
        from .expected_servo import dsn_pointing
        for r in SERVO_READOUTS:
            out[metric(r, "dsn")] = dsn_pointing(pt, pd, r, filters.get(r), spec.duration,
                                                 spec.settle, grid_s=GRID_S)
    if spec.inflated:
        pi, fi = _design(design, spec.inflated)
        rob = expected_scores(pt, pi, fi, list(FUSED), spec.duration, spec.settle,
                              grid_s=GRID_S)
        out.update({metric(r, "inflated"): rob[r].rms_mdeg for r in FUSED})
    return out


#: The nominal draw: every factor at the nominal antenna's value.
NOMINAL_DRAW = {"wind_factor": 1.0, "hz_factor": 1.0, "zeta_factor": 1.0, "lever_1": 1.0,
                "lever_2": 1.0, "lever_3": 1.0, "ratio_1": 1.0, "ratio_2": 1.0,
                "ratio_3": 1.0, "spectrum": "davenport", "admittance_m": 0.0,
                "arw_factor": 1.0, "elevation_deg": math.degrees(TRACK_START),
                "pointing_residual_mdeg": 0.0, "gyro_bias_deg_h": 0.0}


def one_factor(spec: UncertaintySpec, factor: str, values, mode_scale: float = 1.0,
               mount: str = "assumed") -> list:
    """Rows ``{factor: value, metric: rms mdeg, ...}``: the nominal antenna
    with ``factor`` alone set to each of ``values``, which may reach past the
    set's range (how the verdicts move where no source bounds a factor).

    Parameters
    ----------
    spec : UncertaintySpec
        The set (its nominal wind and track).
    factor : str
        Of :data:`FACTORS`.
    values : sequence
        Its values.
    mode_scale : float
        The modes' amplitude.
    mount : str
        Of :data:`MOUNTS`.
    """
    if factor not in FACTORS:
        raise ValueError(f"factor: must be one of {', '.join(FACTORS)} (got {factor!r})")
    rows = []
    for v in values:
        drawn = {**NOMINAL_DRAW, factor: v, "mode_scale": float(mode_scale), "mount": mount}
        rows.append({factor: v, **evaluate_drawn(spec, drawn)})
    return rows


def run_member(plain: dict, index: int) -> dict:
    """:func:`evaluate` on a worker, from the spec as plain data; a failure is
    the row's ``error`` status and message, never a raise.

    Parameters
    ----------
    plain : dict
        :meth:`UncertaintySpec.to_plain`'s.
    index : int
        The member.
    """
    spec = UncertaintySpec.from_plain(plain)
    try:
        return evaluate(spec, index)
    except Exception as e:                        # a row, not a crash
        try:
            drawn = spec.draw(index)
        except ValueError:
            drawn = {}
        return {"index": index, "status": "error", "message": f"{type(e).__name__}: {e}",
                **{f"vary.{k}": v for k, v in drawn.items()}}
