"""The gust spectra and admittance, the readouts' expected error computed
exactly (against a step-by-step recursion and against simulated seeds), and
the uncertainty set: its draws, its run on dask, its summary, and the
committed results against the code."""
import dataclasses
import json
import math
import os

import numpy as np
import pytest

from gree_drake.pointing.expected import window_average, closed_system, expected_scores, \
    initial_moments
from gree_drake.pointing.fusion import READOUTS, fused_readout
from gree_drake.pointing.truth import plant
from gree_drake.pointing.scoring import score
from gree_drake.units import SIDEREAL_RATE
from gree_drake.pointing.sensors import gree_loop
from gree_drake.pointing.structure import AntennaDisturbance, structure_model
from gree_drake.pointing.uncertainty import (FACTORS, FUSED, METRICS, UncertaintySpec,
                                             evaluate, member_truth, metric, run_member)
from gree_drake.pointing.uncertainty_run import (load_rows, ranking, ranking_markdown,
                                                 run_uncertainty, summarize_set, set_table_markdown,
                                                 verdict_effects)
from gree_drake.pointing.wind import (admittance, davenport_psd, gust_model, gust_psd,
                                      kaimal_psd, kaimal_variance)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "docs", "pointing", "uncertainty")
NAMES = list(READOUTS)


@pytest.fixture(scope="module")
def loop():
    return gree_loop()


def test_kaimal_variance_by_quadrature():
    f = np.logspace(-7, 4, 200001)
    for v in (5.0, 12.0):
        assert np.trapezoid(kaimal_psd(f, v), f) == pytest.approx(kaimal_variance(v), rel=2e-3)


def test_admittance_limits():
    """A point gust is not filtered; a large structure filters gusts shorter
    than itself: at 2 f L / V = 1 the power is a quarter."""
    assert np.all(admittance([0.1, 2.0], 10.0, 0.0) == 1.0)
    assert admittance([10.0 / (2 * 30.0)], 10.0, 30.0)[0] == pytest.approx(0.25)
    assert admittance([2.0], 10.0, 30.0)[0] < 2e-3


@pytest.mark.parametrize("spectrum,size", [("kaimal", 0.0), ("davenport", 30.0),
                                           ("kaimal", 10.0)])
def test_gust_fit_follows_its_target(spectrum, size):
    """The fit (third-order components with an admittance) is within its
    reported error of the target over the band, within 3 % at the modes, and
    its state-space realization makes the spectrum it reports."""
    g = gust_model(10.0, spectrum=spectrum, admittance_m=size)
    assert g.fit_error < 0.2
    f = np.logspace(math.log10(5e-4), math.log10(20.0), 50)
    target = gust_psd(f, 10.0, spectrum=spectrum, admittance_m=size)
    assert np.max(np.abs(g.psd(f) / target - 1)) <= g.fit_error + 1e-9
    modes = np.array([1.9, 2.1, 3.0])
    assert np.allclose(g.psd(modes), gust_psd(modes, 10.0, spectrum=spectrum,
                                              admittance_m=size), rtol=0.03)
    A, G, c = g.state_space()
    for fi in (0.01, 2.0):
        H = c @ np.linalg.solve(2j * math.pi * fi * np.eye(A.shape[0]) - A, G)
        assert 2 * np.sum(np.abs(H) ** 2) == pytest.approx(g.psd([fi])[0], rel=1e-9)


def test_gust_fit_converges_where_columns_are_redundant():
    """Two of the set's members: a small admittance leaves the third-order
    columns nearly redundant, where the plain active-set method cycled."""
    for v, size in ((12.809477265525814, 0.20716924801524317),
                    (7.72944329200655, 0.17677211378718027)):
        g = gust_model(v, spectrum="kaimal", admittance_m=size)
        assert g.fit_error < 0.05


def test_davenport_fit_unchanged_without_admittance():
    g = gust_model(10.0)
    assert not g.lowpass3 and not g.bandpass3
    assert g.psd([2.0])[0] == pytest.approx(davenport_psd([2.0], 10.0)[0], rel=0.01)


def test_admittance_cuts_the_gree_acceleration():
    """A 30 m structure at 10 m/s: the modes' drive at 2 Hz falls to a few %
    of a point gust's, and with it the GREE's acceleration."""
    def accel_rms(d):
        m = structure_model(d)
        from gree_drake.statespace import lyapunov
        P = lyapunov(m.A, m.B @ m.B.T)
        c = m.output_row("acceleration")
        return math.sqrt(c @ P @ c)
    point = accel_rms(AntennaDisturbance())
    wide = accel_rms(AntennaDisturbance(admittance_m=30.0))
    assert 0.01 < wide / point < 0.1


def test_disturbance_refuses_bad_spectrum_and_size():
    with pytest.raises(ValueError, match="disturbance.spectrum"):
        AntennaDisturbance(spectrum="von karman")
    with pytest.raises(ValueError, match="disturbance.admittance_m"):
        AntennaDisturbance(admittance_m=-1.0)


def _setup(loop, truth, design):
    pt, pd = plant(truth, loop), plant(design, loop)
    return pt, pd, {k: fused_readout(pd, k) for k in FUSED}


def test_expected_matches_a_step_by_step_recursion(loop):
    """Carried in jumps of 2^j samples and sampled on a grid, the moments
    are the sample-by-sample recursion's (a mismatched truth: the sensors
    turn by 0.8 of the beam)."""
    nom = AntennaDisturbance()
    truth = dataclasses.replace(nom, modes=tuple(dataclasses.replace(m, sensor_ratio=0.8)
                                                 for m in nom.modes))
    pt, pd, f = _setup(loop, truth, nom)
    names = ["encoder", "gree_encoder"]
    f = {"gree_encoder": f["gree_encoder"]}
    dur, settle, h = 0.6, 0.3, pt.dt
    A, B, Ce, De, _ = closed_system(pt, f, names)
    slope, offset = truth.pointing_model(truth.elevation)
    m, P = initial_moments(pt, pd, f, names, slope * truth.elevation + offset,
                           slope * SIDEREAL_RATE)
    Q, direct, ms = B @ B.T, np.sum(De * De, axis=1), []
    for k in range(int(round(dur / h)) + 1):
        if k >= round(settle / h):
            mu = Ce @ m
            ms.append(mu * mu + np.einsum("ij,jk,ik->i", Ce, P, Ce) + direct)
        m, P = A @ m, A @ P @ A.T + Q
    ref = np.sqrt(window_average(np.arange(len(ms), dtype=float), np.array(ms)))
    ref = np.degrees(ref) * 1e3
    exact = expected_scores(pt, pd, f, names, dur, settle, grid_s=h)
    coarse = expected_scores(pt, pd, f, names, dur, settle, grid_s=0.05)
    for i, n in enumerate(names):
        assert exact[n].rms_mdeg == pytest.approx(ref[i], rel=1e-9)
        assert coarse[n].rms_mdeg == pytest.approx(ref[i], rel=1e-3)


def test_matched_expected_is_the_filters_own_covariance(loop):
    """Truth and design the same: each filter's expected rms over the run
    is within 5 % of its own steady-state covariance (the filter's model
    merges and drops a few slow states, the truth does not)."""
    nom = AntennaDisturbance()
    pt, pd, f = _setup(loop, nom, nom)
    e = expected_scores(pt, pd, f, NAMES, 660.0, 60.0)
    for k in FUSED:
        assert e[k].rms_mdeg == pytest.approx(math.degrees(f[k].sigma) * 1e3, rel=0.05)
    assert e["encoder"].mean_mdeg == pytest.approx(-math.degrees(nom.mean_flexure()) * 1e3,
                                                   rel=1e-6)


def test_expected_is_what_simulated_seeds_scatter_about(loop):
    """A truth the nominal filters were not designed on (the sensors turn by
    0.8 of the beam, the modes 5 % higher): the mean square of simulated
    runs over 8 seeds is the expected one within 3 standard errors, for every
    readout (slow gusts cut, so that 8 seeds say something)."""
    nom = AntennaDisturbance(slowest_gust_hz=0.01)
    truth = dataclasses.replace(nom, modes=tuple(
        dataclasses.replace(m, sensor_ratio=0.8, hz=1.05 * m.hz) for m in nom.modes))
    pt, pd, f = _setup(loop, truth, nom)
    dur, settle = 90.0, 30.0
    e = expected_scores(pt, pd, f, NAMES, dur, settle, grid_s=1.0)
    runs = [score(truth, dur, settle, seed, loop, design=nom) for seed in range(8)]
    for k in NAMES:
        ms = np.array([r[k].rms_mdeg ** 2 for r in runs])
        se = ms.std(ddof=1) / math.sqrt(len(ms))
        assert abs(ms.mean() - e[k].rms_mdeg ** 2) < 3 * se + 1e-3 * ms.mean(), k


def test_spec_draws_alone_and_round_trips():
    spec = UncertaintySpec(samples=12, seed=3)
    again = UncertaintySpec.from_plain(json.loads(json.dumps(spec.to_plain())))
    assert again == spec
    assert spec.draw(7) == UncertaintySpec(samples=50, seed=3).draw(7)
    assert spec.draw(7) != UncertaintySpec(samples=12, seed=4).draw(7)
    d = spec.draw(7)
    assert set(d) == set(FACTORS) | {"mode_scale"}
    assert [spec.draw(i)["mode_scale"] for i in range(4)] == [1.0, 10.0, 1.0, 10.0]
    for name, (kind, *args) in FACTORS.items():
        v = d[name]
        if kind in ("uniform", "log_uniform"):
            assert args[0] <= v <= args[1]
        elif kind == "signed":
            assert args[0] <= abs(v) <= args[1]
        else:
            assert v in args
    spec.check_draws()


@pytest.mark.parametrize("kw,field", [({"samples": 0}, "samples"), ({"seed": -1}, "seed"),
                                      ({"settle": 700.0}, "settle"),
                                      ({"wind_mps": 35.0}, "wind_mps"),
                                      ({"mode_scales": ()}, "mode_scales"),
                                      ({"duration": -1.0}, "duration")])
def test_spec_refuses_bad_input(kw, field):
    with pytest.raises(ValueError, match=field):
        UncertaintySpec(**kw)


def test_member_truth_follows_its_draw():
    spec = UncertaintySpec(samples=40)
    i = next(i for i in range(40) if spec.draw(i)["lever_2"] < 0)
    d = spec.draw(i)
    truth, gyro, encoder = member_truth(spec, d)
    nom = spec.nominal(d["mode_scale"])
    m2, n2 = truth.modes[1], nom.modes[1]
    assert m2.lever_arm_m == pytest.approx(n2.lever_arm_m * -d["lever_2"])
    assert m2.mount_angle == pytest.approx(n2.mount_angle + math.pi)
    assert m2.hz == pytest.approx(n2.hz * d["hz_factor"])
    assert m2.sensor_ratio == d["ratio_2"]
    assert truth.wind_mps == pytest.approx(10.0 * d["wind_factor"])
    assert truth.elevation == pytest.approx(math.radians(d["elevation_deg"]))
    assert (truth.spectrum, truth.admittance_m) == (d["spectrum"], d["admittance_m"])
    from gree_drake.pointing.sensors import GyroParams
    assert gyro.arw == pytest.approx(GyroParams().arw * d["arw_factor"])
    assert gyro.constant_bias == pytest.approx(math.radians(d["gyro_bias_deg_h"]) / 3600)
    assert encoder.model_residual == pytest.approx(math.radians(d["pointing_residual_mdeg"]) / 1e3)


def test_a_failing_member_is_a_row(monkeypatch):
    spec = UncertaintySpec(samples=2, duration=70.0)
    row = run_member(spec.to_plain(), 5)           # outside the set: the draw refuses it
    assert row["status"] == "error" and "index" in row["message"]
    import gree_drake.pointing.uncertainty as u

    def broken(spec, index):
        raise RuntimeError("a bug")
    monkeypatch.setattr(u, "evaluate", broken)
    row = run_member(spec.to_plain(), 1)
    assert row["status"] == "error" and row["message"] == "RuntimeError: a bug"
    assert row["vary.mode_scale"] == 10.0


def test_verdict_effects_rank_the_deciding_factor_first():
    """Synthetic rows where only the elevation decides the verdict."""
    rng = np.random.default_rng(0)
    rows = []
    for i in range(200):
        d = UncertaintySpec(samples=200).draw(i)
        rows.append({"index": i, "status": "ok", **{f"vary.{k}": v for k, v in d.items()},
                     "x": 1.0 + 2.0 * (d["elevation_deg"] > 45.0) + 0.1 * rng.random()})
    e = verdict_effects(rows, "x", 2.0)
    assert ranking(e)[0] == "elevation_deg"
    assert ranking(e, "correlation")[0] == "elevation_deg"
    assert e["elevation_deg"]["share_low"] == 1.0 and e["elevation_deg"]["share_high"] < 0.1


def test_run_on_dask_resumes_and_summarizes(tmp_path, loop):
    """Four members on a local cluster, then resumed to six: the rows are
    each member's alone, the summary's shares count them."""
    out = str(tmp_path / "set")
    spec = UncertaintySpec(samples=4, duration=70.0, settle=60.0)
    s = run_uncertainty(spec, out, workers=2)
    assert s["finished"] == 4 and s["errors"] == 0
    more = UncertaintySpec(samples=6, duration=70.0, settle=60.0)
    s = run_uncertainty(more, out, workers=1, resume=True)
    rows = load_rows(out, more)
    assert [r["index"] for r in rows] == list(range(6))
    alone = evaluate(more, 5)            # here, where BLAS may run other kernels
    for k in METRICS[:-1]:
        assert rows[5][k] == pytest.approx(alone[k], rel=1e-8)
    g = s["groups"]["1x"]
    ones = [r for r in rows if r["vary.mode_scale"] == 1.0]
    assert g["members"] == len(ones) == 3
    w = g["readouts"]["gree_gyro"]["nominal"]["within_source"]
    assert w["within"] == sum(r[metric("gree_gyro")] <= 2.0 for r in ones)
    with pytest.raises(ValueError, match="another spec"):
        run_uncertainty(UncertaintySpec(samples=6, duration=80.0), out, resume=True)
    for name in ("results.csv", "spec.json", "summary.json", "uncertainty.png"):
        assert os.path.exists(os.path.join(out, name))


#: Each committed set, its least size, and the docs' table of it.
COMMITTED = {"uncertainty": (1000, {}),
             "mounting": (600, {"readouts": ("gree", "gree_encoder", "gree_gyro", "all"),
                                "designs": ("nominal",)}),
             "servo": (400, {"designs": ("pointing",)}),
             "robust": (400, {"readouts": FUSED, "designs": ("nominal", "inflated")}),
             "dsn_servo": (400, {"designs": ("dsn",)})}


#: How far a member's figures move under rounding alone, at most (the
#: fused readouts' Kalman designs amplify it; measured up to 2.5e-4).
ROUNDING_RTOL = 1e-3


def test_figures_move_under_rounding_within_the_committed_tolerance(monkeypatch):
    """The fused readouts' Kalman designs amplify rounding: the structure's
    A perturbed by 1e-15 of itself moves member 0's figures, but by less
    than ROUNDING_RTOL (measured: up to 2.5e-4, GREE + gyro)."""
    import sys
    pl = sys.modules["gree_drake.pointing.truth"]
    cache = sys.modules["gree_drake.pointing.uncertainty"]._design
    spec = UncertaintySpec(samples=2)
    base = evaluate(spec, 0)
    exact = pl.structure_model
    rng = np.random.default_rng(1)

    def perturbed(d, gust_input=False):
        m = exact(d, gust_input)
        return dataclasses.replace(m, A=m.A * (1 + 1e-15 * rng.standard_normal(m.A.shape)))

    monkeypatch.setattr(pl, "structure_model", perturbed)
    cache.cache_clear()
    try:
        moved = evaluate(spec, 0)
    finally:
        cache.cache_clear()
    for k in spec.metrics():
        if k != "wall_time_s":
            assert moved[k] == pytest.approx(base[k], rel=ROUNDING_RTOL), k


@pytest.mark.parametrize("folder", list(COMMITTED))
def test_committed_results_are_the_codes(folder):
    """Each set in docs/pointing: its rows are what the code computes for
    two of its members (to 1e-6 on this machine's arithmetic: a rounding-level
    change of the model moves them further, see the test above), its summary
    is its rows', and the docs' tables are its summary's."""
    where = os.path.join(ROOT, "docs", "pointing", folder)
    with open(os.path.join(where, "spec.json")) as f:
        spec = UncertaintySpec.from_plain(json.load(f))
    least, kw = COMMITTED[folder]
    rows = load_rows(where, spec)
    assert len(rows) == spec.samples >= least
    assert all(r["status"] == "ok" for r in rows)
    for i in (0, spec.samples - 1):
        alone = evaluate(spec, i)
        for k in spec.metrics():
            if k != "wall_time_s":
                assert rows[i][k] == pytest.approx(alone[k], rel=1e-6), (i, k)
    with open(os.path.join(where, "summary.json")) as f:
        summary = json.load(f)
    again = summarize_set(spec, rows)
    assert json.loads(json.dumps(again["groups"])) == summary["groups"]
    with open(os.path.join(ROOT, "docs", "disturbance.md")) as f:
        docs = f.read()
    assert set_table_markdown(summary, **kw) in docs
    if folder == "uncertainty":
        assert ranking_markdown(summary) in docs
        assert ranking_markdown(summary, by="rms") in docs
        assert set_table_markdown(summary, "strict", readouts=FUSED, designs=("nominal",)) in docs


def test_mounts_draw_and_build():
    spec = UncertaintySpec(samples=12, mounts=("vertex", "wheel", "axis"))
    assert [spec.draw(i)["mount"] for i in range(6)] == ["vertex", "vertex", "wheel", "wheel",
                                                          "axis", "axis"]
    assert spec.to_plain()["mounts"] == ["vertex", "wheel", "axis"]
    assert "mounts" not in UncertaintySpec(samples=2).to_plain()
    assert UncertaintySpec.from_plain(spec.to_plain()) == spec
    from gree_drake.pointing.uncertainty import MOUNTS
    i = next(i for i in range(12) if spec.draw(i)["mount"] == "axis"
             and spec.draw(i)["lever_1"] < 0)
    d = spec.draw(i)
    truth, _, _ = member_truth(spec, d)
    r, angle = MOUNTS["axis"]
    assert truth.modes[0].lever_arm_m == pytest.approx(r * -d["lever_1"])
    assert truth.modes[0].mount_angle == angle          # the geometry's sign, not the draw's
    with pytest.raises(ValueError, match="mounts"):
        UncertaintySpec(mounts=("roof",))


def test_the_gree_reads_past_the_pointing_models_residual():
    """The encoder's pointing-model residual adds its square to the encoder
    alone's mean square exactly, and almost nothing to GREE + encoder: the
    GREE's absolute reference."""
    from gree_drake.pointing.uncertainty import one_factor
    spec = UncertaintySpec(samples=1)
    r0, r1 = one_factor(spec, "pointing_residual_mdeg", [0.0, 1.4])
    e0, e1 = r0[metric("encoder")], r1[metric("encoder")]
    assert e1 ** 2 - e0 ** 2 == pytest.approx(1.4 ** 2, rel=1e-6)
    assert r1[metric("gree_encoder")] == pytest.approx(r0[metric("gree_encoder")], rel=0.02)
    with pytest.raises(ValueError, match="factor"):
        one_factor(spec, "colour", [1])


def test_committed_one_factor_table_is_the_codes():
    from gree_drake.pointing.uncertainty import one_factor_table
    with open(os.path.join(RESULTS, "spec.json")) as f:
        spec = UncertaintySpec.from_plain(json.load(f))
    with open(os.path.join(RESULTS, "one_factor.md")) as f:
        committed = f.read().strip()
    assert one_factor_table(spec) == committed
    with open(os.path.join(ROOT, "docs", "disturbance.md")) as f:
        assert committed in f.read()


def test_a_gree_hung_as_a_free_pendulum_reads_no_swing(loop):
    """One mode, undamped but for 1e-4, calm air: hung at r = g / w^2 below
    the mode's centre the GREE is a free pendulum and reads almost none of
    the swing (``q (1 - r w^2 / g)`` and the damping's ``2 zeta q``); at the
    centre it reads the swing itself."""
    from gree_drake.pointing.structure import G, StructuralMode
    hz = 0.3
    w = 2 * math.pi * hz
    swings = {}
    for r in (G / w ** 2, 0.0):
        mode = StructuralMode(hz, 1e-4, 1.0, r)
        d = AntennaDisturbance(wind_mps=0.0, modes=(mode,))
        p = plant(d, loop)
        x = np.zeros(p.A.shape[0])
        s = p.blocks["structure"]
        x[s.start] = math.radians(1e-3)              # a 1 mdeg swing
        bore, gree = [], []
        for _ in range(int(20.0 / p.dt)):
            bore.append(p.output_row("boresight") @ x)
            gree.append(p.output_row("gree") @ x)
            x = p.A @ x
        tail = slice(len(gree) // 2, None)
        swings[r] = np.ptp(gree[tail]) / np.ptp(bore[tail])
    assert swings[G / w ** 2] < 0.01
    assert swings[0.0] > 0.5


def test_gyro_noise_is_its_stated_random_walk(loop):
    """The gyro's angle: after T s its variance is ``ARW^2 T`` (the bias
    instability made negligible), and a constant rate bias ``b`` walks it by
    ``b T``."""
    from gree_drake.pointing.sensors import GyroParams
    gyro = GyroParams(bias_instability=1e-15, angle_noise=1e-15, constant_bias=1e-6)
    p = plant(AntennaDisturbance(wind_mps=0.0), loop, gyro=gyro)
    W, Gc = p.blocks["walk"].start, p.blocks["gyro_constant"].start
    sub = [W, p.blocks["bias"].start, Gc]
    A, B = p.A[np.ix_(sub, sub)], p.B[sub, :p.n_noise]
    n = int(round(100.0 / p.dt))
    P = np.zeros((3, 3))
    P[2, 2] = gyro.constant_bias ** 2
    m = np.array([0.0, 0.0, gyro.constant_bias])
    for _ in range(n):
        P, m = A @ P @ A.T + B @ B.T, A @ m
    assert P[0, 0] - (gyro.constant_bias * 100.0) ** 2 == pytest.approx(gyro.arw ** 2 * 100.0,
                                                                         rel=1e-6)
    assert m[0] == pytest.approx(gyro.constant_bias * 100.0, rel=1e-9)


def test_expected_pointing_is_what_simulated_servo_runs_scatter_about(loop):
    """The servo closed on all three sensors, a truth the filter was not
    designed on (sensors at 0.9 of the beam): the mean square of five
    simulated pointing runs is the expected one within 3 standard errors;
    the encoder alone's too."""
    from gree_drake.pointing.expected_servo import expected_pointing
    from gree_drake.pointing.servo_study import pointing_run
    nom = AntennaDisturbance(slowest_gust_hz=0.01)
    truth = dataclasses.replace(nom, modes=tuple(dataclasses.replace(m, sensor_ratio=0.9)
                                                 for m in nom.modes))
    pt, pd, f = _setup(loop, truth, nom)
    for r, filt in (("all", f["all"]), ("encoder", None)):
        e = expected_pointing(pt, pd, r, filt, 90.0, 30.0, grid_s=1.0)
        ms = []
        for seed in range(5):
            run = pointing_run(r, truth, duration=90.0, settle=30.0, seed=seed, loop=loop,
                               design=nom)
            ms.append(run.figures()["pointing_rms_mdeg"] ** 2)
        ms = np.array(ms)
        se = ms.std(ddof=1) / math.sqrt(len(ms))
        assert abs(ms.mean() - e ** 2) < 3 * se + 1e-3 * ms.mean(), r


def test_the_dsn_servo_set_scores_what_the_diagram_points():
    """A set with the DSN servo adds its columns, and a member's column is
    :func:`dsn_pointing` of its truth; the spec round-trips."""
    from gree_drake.pointing.expected_servo import dsn_pointing
    from gree_drake.pointing.uncertainty import DSN_METRICS
    spec = UncertaintySpec(samples=2, dsn_servo=True, duration=60.0, settle=10.0)
    assert spec.metrics()[-len(DSN_METRICS):] == DSN_METRICS
    assert UncertaintySpec.from_plain(spec.to_plain()) == spec
    row = evaluate(spec, 0)
    assert all(row[k] > 0 for k in DSN_METRICS)
    nominal = UncertaintySpec(samples=2, duration=60.0, settle=10.0)
    assert all(k not in evaluate(nominal, 0) for k in DSN_METRICS)
    from gree_drake.pointing.uncertainty import member_truth
    truth, gyro, encoder = member_truth(spec, spec.draw(0))
    pt = plant(truth, gree_loop(), gyro=gyro, encoder=encoder)
    assert row["encoder_dsn_rms_mdeg"] == pytest.approx(
        dsn_pointing(pt, pt, "encoder", None, 60.0, 10.0, grid_s=10.0), rel=1e-6)


def test_servo_and_inflated_specs_add_their_columns():
    from gree_drake.pointing.uncertainty import INFLATED_METRICS, SERVO_METRICS
    spec = UncertaintySpec(samples=2, servo=True)
    assert spec.metrics() == METRICS + SERVO_METRICS
    assert UncertaintySpec.from_plain(spec.to_plain()) == spec
    plain = UncertaintySpec(samples=2).to_plain()
    assert "servo" not in plain and "inflated" not in plain
    spec = UncertaintySpec(samples=2, inflated=10.0)
    assert spec.metrics() == METRICS + INFLATED_METRICS
    assert UncertaintySpec.from_plain(spec.to_plain()) == spec
    with pytest.raises(ValueError, match="inflated"):
        UncertaintySpec(inflated=0.5)


def test_the_command_runs_a_set_and_refuses_bad_input(tmp_path):
    import subprocess
    import sys
    run = lambda *args: subprocess.run([sys.executable, "-m", "gree_drake.pointing_uncertainty",
                                        *args], capture_output=True, text=True, timeout=600)
    out = tmp_path / "out"
    r = run("--samples", "4", "--duration", "10", "--workers", "1", "--one-factor",
            "--mounts", "vertex,axis", "--servo", "--dsn-servo", "--inflate", "10", "--out",
            str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "4 of 4 members (0 failed)" in r.stdout and "what moves the verdict" in r.stdout
    for case in ("vertex, 1x", "axis, 10x"):        # every option's columns in the table
        for design in ("inflated", "pointing", "dsn"):
            assert f"| {case} | all | {design} |" in r.stdout, (case, design)
    for name in ("results.csv", "spec.json", "summary.json", "uncertainty.png",
                 "one_factor.md"):
        assert (out / name).stat().st_size > 0
    assert "| hz_factor | 0.5 |" in (out / "one_factor.md").read_text()
    for args, field in ((("--samples", "0"), "samples"), (("--wind", "35"), "wind_mps"),
                        (("--wind", "-1"), "--wind"), (("--mounts", "roof"), "mounts"),
                        (("--workers", "0"), "--workers"), (("--duration", "-1"), "--duration"),
                        (("--inflate", "0.5"), "inflated"),
                        (("--seed", "-2"), "seed")):
        r = run(*args, "--out", str(tmp_path / "bad"))
        assert r.returncode == 2 and field in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr


def test_the_committed_sets_agree_where_they_overlap():
    """Member i is member i in any set of the same seed: the servo set's
    readout columns are the full set's first rows, to the last digit."""
    def rows(folder):
        where = os.path.join(ROOT, "docs", "pointing", folder)
        with open(os.path.join(where, "spec.json")) as f:
            return load_rows(where, UncertaintySpec.from_plain(json.load(f)))
    full = rows("uncertainty")
    for folder in ("servo", "robust", "dsn_servo"):
        part = rows(folder)
        assert len(part) < len(full)
        for a, b in zip(full, part):
            for k in METRICS[:-1]:
                assert a[k] == b[k], (folder, a["index"], k)


def test_readme_figures_are_the_sets():
    with open(os.path.join(RESULTS, "summary.json")) as f:
        g = json.load(f)["groups"]

    def within(case, r):
        w = g[case]["readouts"][r]["nominal"]["within_source"]
        return f"{w['within']} of {w['of']}" if w["within"] else "none"
    claim = (f"GREE + gyro stays within 2 mdeg rms on {within('1x', 'gree_gyro')} at 1x and "
             f"{within('10x', 'gree_gyro')} at 10x; the encoder alone on "
             f"{within('1x', 'encoder').split(' of ')[0]} and {within('10x', 'encoder')}.")
    with open(os.path.join(ROOT, "README.md")) as f:
        readme = " ".join(f.read().split())
    assert claim in readme


def test_the_docs_claims_about_the_sets_worst_members():
    """Two claims of docs/disturbance.md read off the committed rows: all
    three's five worst members at each amplitude draw Kaimal gusts with an
    admittance under 3.5 m; near the axis the GREE's rms follows the static
    deflection its mounting does not turn by."""
    from gree_drake.pointing.structure import DEFAULT_MODES
    from gree_drake.sweeps.results import rank_correlation

    def rows(folder):
        where = os.path.join(ROOT, "docs", "pointing", folder)
        with open(os.path.join(where, "spec.json")) as f:
            return load_rows(where, UncertaintySpec.from_plain(json.load(f)))
    full = rows("uncertainty")
    for scale in (1.0, 10.0):
        worst = sorted((r for r in full if r["vary.mode_scale"] == scale),
                       key=lambda r: -r[metric("all")])[:5]
        assert all(r["vary.spectrum"] == "kaimal" and r["vary.admittance_m"] < 3.5
                   for r in worst)
    with open(os.path.join(ROOT, "docs", "disturbance.md")) as f:
        docs = " ".join(f.read().split())
    axis = [r for r in rows("mounting") if r["vary.mount"] == "axis"]
    rho = []
    for scale in (1.0, 10.0):
        g = [r for r in axis if r["vary.mode_scale"] == scale]
        gap = [abs(sum(m.share * (1 - r[f"vary.ratio_{i}"])
                       for i, m in enumerate(DEFAULT_MODES, 1))) * r["vary.wind_factor"] ** 2
               for r in g]
        rho.append(rank_correlation(gap, [r[metric("gree")] for r in g]))
    assert f"rank correlation of {rho[0]:.2f} at 1x and {rho[1]:.2f} at 10x" in docs
