"""The physical disturbance model, the fused readouts and their scoring
(gree_drake.pointing, docs/disturbance.md)."""
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, Sine, VectorLogSink

from gree_drake.pointing import (READOUTS, AntennaDisturbance, GreeNoise, GyroParams,
                                 StructuralMode, davenport_psd, davenport_variance,
                                 fused_readout, gree_loop, gust_model, ka_wind_deflection,
                                 plant, pointing_run, score, structure_model)
from gree_drake.pointing.structure import STRUCTURE_OUTPUTS


@pytest.fixture(scope="module")
def loop():
    return gree_loop()


def test_davenport_variance_is_its_integral():
    # the u^2 term the linearized load leaves out: 3 % of the mean load
    assert davenport_variance(10.0) / 10.0 ** 2 == pytest.approx(0.03)
    f = np.logspace(-6, 4, 200001)
    for v in (5.0, 12.0):
        assert np.trapezoid(davenport_psd(f, v), f) == pytest.approx(davenport_variance(v),
                                                                     rel=2e-3)


@pytest.mark.parametrize("wind", [3.0, 5.0, 10.0, 15.0, 20.0])
def test_gust_fit_follows_davenport(wind):
    g = gust_model(wind)
    assert g.fit_error < (0.15 if wind in (5.0, 10.0, 15.0) else 0.2)   # the table's: 15 %
    A, G, c = g.state_space()
    from gree_drake.statespace import lyapunov
    var = c @ lyapunov(A, G @ G.T) @ c
    assert var == pytest.approx(davenport_variance(wind), rel=0.05)
    f = np.logspace(-3, 1, 50)
    assert np.allclose(g.psd(f), davenport_psd(f, wind), rtol=0.2)


def test_ka_wind_deflection_from_the_beam():
    # 70 deg lambda/D at 32 GHz on 34 m, 0.8 dB of a Gaussian beam
    assert math.degrees(ka_wind_deflection()) * 1e3 == pytest.approx(4.98, abs=0.01)


def test_the_lever_arms_amplify_rotation_58_to_290_times():
    d = AntennaDisturbance()
    gain = [m.lever_arm_m * (2 * math.pi * m.hz) ** 2 / 9.80665 for m in d.modes]
    assert min(gain) == pytest.approx(58, abs=0.5) and max(gain) == pytest.approx(290, abs=0.5)


def test_the_pointing_models_linearization_leaves_out_under_0_0068_mdeg():
    """The sag's curvature over a 660 s sidereal track from 0.5 rad, what
    the linearized pointing model (of the truth and the encoder alike) drops."""
    from gree_drake.pointing.scoring import SIDEREAL_RATE
    d = AntennaDisturbance()
    slope, offset = d.pointing_model(0.5)
    q = 0.5 + SIDEREAL_RATE * np.linspace(0.0, 660.0, 2001)
    exact = q + d.sag * np.cos(q)
    err = np.max(np.abs(exact - (slope * q + offset))) * 180 / math.pi * 1e3
    assert 0.0060 < err < 0.0068


def test_acceleration_is_the_translations_second_derivative():
    """The structure driven by a smooth gust record: y'' by differencing y
    twice equals the acceleration output."""
    d = AntennaDisturbance(wind_mps=10.0)
    m = structure_model(d, gust_input=True)
    b = DiagramBuilder()
    s = b.AddSystem(LinearSystem(m.A, m.B, m.C, m.D))
    u = b.AddSystem(Sine(np.array([1.0]), np.array([2 * math.pi * 1.7]), np.array([0.3]), 1))
    b.Connect(u.get_output_port(0), s.get_input_port())
    dt = 1e-4
    log = b.AddSystem(VectorLogSink(len(STRUCTURE_OUTPUTS), dt))
    b.Connect(s.get_output_port(), log.get_input_port())
    sim = Simulator(b.Build())
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.AdvanceTo(3.0)
    y = log.FindLog(sim.get_context()).data()
    k = STRUCTURE_OUTPUTS.index
    for pos, acc in (("translation", "acceleration"), ("flexure", "flexure_acceleration"),
                     ("sensor_rotation", "sensor_rotation_acceleration")):
        dd = (y[k(pos), 2:] - 2 * y[k(pos), 1:-1] + y[k(pos), :-2]) / dt ** 2
        a = y[k(acc), 1:-1]
        assert np.max(np.abs(dd - a)) < 1e-4 * np.max(np.abs(a))
    # and the rate is the first derivative
    for pos, rate in (("flexure", "flexure_rate"), ("sensor_rotation", "sensor_rotation_rate")):
        dr = (y[k(pos), 2:] - y[k(pos), :-2]) / (2 * dt)
        assert np.max(np.abs(dr - y[k(rate), 1:-1])) < 1e-5 * np.max(np.abs(dr))


def test_the_sensors_see_their_mountings_rotation_and_the_beam_its_own():
    """``sensor_ratio`` scales what the GREE and the gyro see of each mode
    (static part included) and leaves the boresight alone; at 1 the truth is
    the one where both see the beam's rotation."""
    import dataclasses
    loop = gree_loop()
    d = AntennaDisturbance(wind_mps=10.0)
    half = dataclasses.replace(d, modes=tuple(dataclasses.replace(m, sensor_ratio=0.5)
                                              for m in d.modes))
    p, q = plant(d, loop), plant(half, loop)
    S = p.blocks["structure"]
    gyro, bore = p.output_index("gyro"), p.output_index("boresight")
    assert np.allclose(q.C[gyro, S], 0.5 * p.C[gyro, S]) and np.allclose(q.C[bore], p.C[bore])
    assert np.allclose(p.C[gyro, S], p.C[bore, S])      # ratio 1: the beam's rotation
    assert q.C[gyro, p.blocks["mean"]][0] == pytest.approx(0.5)
    assert half.mean_sensor_rotation() == pytest.approx(0.5 * d.mean_flexure())
    ms = structure_model(half)
    assert np.allclose(ms.output_row("sensor_rotation"), 0.5 * ms.output_row("flexure"))
    with pytest.raises(ValueError, match=r"disturbance.modes\[0\].sensor_ratio"):
        AntennaDisturbance(modes=(StructuralMode(2.0, 0.02, 1.0, 1.0, sensor_ratio=3.0),))
    from gree_drake.pointing.robustness import scaled_modes
    with pytest.raises(ValueError, match="errors: sensor_ratio has 2 factors for 3 modes"):
        scaled_modes(d.modes, {"sensor_ratio": (1.0, 0.0)})


def test_calm_air_leaves_only_the_mean_offsets_zero():
    d = AntennaDisturbance(wind_mps=0.0)
    assert d.mean_flexure() == 0.0 and d.gust().n == 0


@pytest.mark.parametrize("kw, field", [
    ({"wind_mps": -1.0}, "disturbance.wind_mps"),
    ({"wind_mps": 60.0}, "disturbance.wind_mps"),
    ({"mode_scale": float("nan")}, "disturbance.mode_scale"),
    ({"modes": ()}, "disturbance.modes"),
    ({"modes": (StructuralMode(0.0, 0.02, 1.0, 1.0),)}, "disturbance.modes[0].hz"),
    ({"modes": ("mode",)}, "disturbance.modes[0]"),
])
def test_bad_disturbance_is_refused(kw, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        AntennaDisturbance(**kw)


def test_bad_sensor_parameters_are_refused():
    with pytest.raises(ValueError, match="gyro.arw"):
        GyroParams(arw=-1.0)
    with pytest.raises(ValueError, match="readout"):
        fused_readout(plant(AntennaDisturbance(), gree_loop()), "gyro")


@pytest.mark.parametrize("wind, scale", [(0.0, 1.0), (10.0, 0.0), (10.0, 1.0), (10.0, 10.0),
                                         (15.0, 1.0), (15.0, 10.0)])
def test_every_filter_builds_and_is_stable(loop, wind, scale):
    p = plant(AntennaDisturbance(wind_mps=wind, mode_scale=scale), loop)
    for name, sensors in READOUTS.items():
        if len(sensors) > 1:
            f = fused_readout(p, name)
            # calm air: the mean deflection is constant and undriven, its mode marginal
            assert np.max(np.abs(np.linalg.eigvals(f.A))) < (1.0 + 1e-12 if wind == 0 else 1.0)
            if (wind, scale, name) == (15.0, 10.0, "gree_encoder"):
                assert f.sigma > math.radians(2e-3)     # outside Ka band, as the table says
            else:
                assert 0 < f.sigma < math.radians(2e-3)


def test_fusion_error_matches_its_own_covariance(loop):
    """With the truth the filters' own model (no gusts slower than the
    filters keep, no GREE drift) at 10 m/s, the simulated rms error, pooled
    over four seeds of 300 scored seconds, is within 10 % of each filter's
    steady-state covariance."""
    d = AntennaDisturbance(wind_mps=10.0, slowest_gust_hz=3e-3)
    noise = GreeNoise(density=GreeNoise.report().density, drift_q=0.0)
    ms, predicted = {}, {}
    for seed in (1, 2, 3, 4):
        res = score(d, duration=400.0, settle=100.0, seed=seed, loop=loop, noise=noise,
                    readouts=["gree_encoder", "gree_gyro", "all"])
        for name, r in res.items():
            ms.setdefault(name, []).append(r.rms_mdeg ** 2)
            predicted[name] = r.predicted_rms_mdeg
    for name, values in ms.items():
        assert math.sqrt(np.mean(values)) == pytest.approx(predicted[name], rel=0.10), name


def _docs_table():
    """``{(modes, wind): {readout: (rms, peak, outside_ka, outside_source)}}``
    from the readout table of docs/disturbance.md (``*`` outside the strict
    criterion, ``**`` outside the DSN's 2 mdeg rms as well)."""
    import os
    import re
    path = os.path.join(os.path.dirname(__file__), "..", "docs", "disturbance.md")
    text = open(path, encoding="utf-8").read()
    names = ["encoder", "gree", "gree_encoder", "gree_gyro", "all"]
    out = {}
    for line in text.splitlines():
        m = re.match(r"\| (\d+)x \| (\d+) \| (.*) \|$", line)
        if m:
            cells = [c.strip() for c in m.group(3).split("|")]
            if not all("/" in c for c in cells):
                continue                      # the Ka-limit table
            out[(float(m.group(1)), float(m.group(2)))] = {
                n: (float(c.split("/")[0]), float(c.split("/")[1].rstrip(" *")),
                    c.endswith("*"), c.endswith("**"))
                for n, c in zip(names, cells)}
    return out


def test_shortened_table_reproduces_the_docs_table(loop):
    """The table's 10 m/s rows (modes 1x and 10x) again, from a shortened run
    (60 s scored): every readout on the same side of Ka band as the docs
    say, its rms within a factor of two of the docs' ten-minute figure, and
    the ordering: the fused readouts far below either sensor alone."""
    table = _docs_table()
    assert len(table) == 8
    from gree_drake.pointing import readout_table
    rows = readout_table(winds=(10.0,), duration=120.0, settle=60.0, seed=0)
    for r in rows:
        rms, peak, outside, outside_source = table[(r["mode_scale"], r["wind_mps"])][
            r["readout"]]
        assert r["within_ka"] == (not outside), r
        assert r["within_ka_source"] == (not outside_source), r
        assert 0.5 * rms < r["rms_mdeg"] < 2.0 * rms, r
    one = {r["readout"]: r for r in rows if r["mode_scale"] == 1.0}
    for name in ("gree_encoder", "gree_gyro", "all"):
        assert one[name]["rms_mdeg"] < 0.2 * one["encoder"]["rms_mdeg"]
    assert one["all"]["rms_mdeg"] < one["gree_encoder"]["rms_mdeg"]


def test_pointing_on_a_fused_readout_beats_the_encoder(loop):
    d = AntennaDisturbance(wind_mps=10.0)
    fused = pointing_run("all", d, duration=90.0, settle=60.0, loop=loop).figures()
    enc = pointing_run("encoder", d, duration=90.0, settle=60.0, loop=loop).figures()
    assert fused["readout_rms_mdeg"] < 0.2
    assert fused["pointing_rms_mdeg"] < enc["pointing_rms_mdeg"]


def test_doubling_agrees_with_drake_and_rescues_its_unstable_case(loop):
    """Where Drake's steady-state filter is stable (all three sensors, 10 m/s)
    the doubling solution is the same; at 15 m/s Drake's gain for the GREE
    and gyro is not stabilizing, and the readout's filter is the doubling one."""
    from gree_drake.pointing.fusion import READOUTS as R, _doubling, _radius, _riccati
    from gree_drake.pointing.fusion import filter_model
    for wind, name, ok in ((10.0, "all", True), (15.0, "gree_gyro", False)):
        p = plant(AntennaDisturbance(wind_mps=wind), loop)
        A, G, C, Dv, cb, _ = filter_model(p, R[name])
        W = G @ G.T
        W = 0.5 * (W + W.T) + np.diag(1e-12 * np.diag(W) + 1e-30)
        V = Dv @ Dv.T
        L1, P1 = _riccati(A, C, W, V)
        L2, P2 = _doubling(A, C, W, V)
        assert _radius(A, L2, C) < 1.0
        assert (_radius(A, L1, C) < 1.0) == ok
        if ok:
            assert math.sqrt(cb @ P2 @ cb) == pytest.approx(math.sqrt(cb @ P1 @ cb), rel=1e-4)
        f = fused_readout(p, name)
        assert np.max(np.abs(np.linalg.eigvals(f.A))) < 1.0


def test_the_linearized_gree_reads_what_the_gree_as_built_reads():
    """The acceleration record of the 10 m/s disturbance played into the
    GREE as built (hybrid friction, sampled LQG) and into its linearized loop:
    the readout errors agree to 2 %, and what differs adds under 0.05 mdeg
    rms to the fused readouts."""
    from gree_drake.pointing.nonlinear import linear_vs_nonlinear
    r = linear_vs_nonlinear(AntennaDisturbance(wind_mps=10.0), duration=8.0, settle=3.0)
    assert r["ratio"] == pytest.approx(1.0, abs=0.02)
    assert r["difference_rms_mdeg"] < 0.05 * r["linear_rms_mdeg"]
    assert r["added_gree_encoder_rms_mdeg"] < 0.05 and r["added_all_rms_mdeg"] < 0.05


def test_the_disturbance_drives_the_gree_diagram_by_port_name():
    """The disturbance's blocks wired into the GREE diagram by port name, a
    Davenport gust source at 10 m/s: the GREE's encoder angle follows the
    boresight plus the apparent tilt of the acceleration; the boresight is the
    gimbal plus the sag and the flexure."""
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink
    from gree_drake import build_gree_diagram
    from gree_drake.pointing.boresight import disturbance_diagram, gust_source
    d = AntennaDisturbance(wind_mps=10.0)
    b = DiagramBuilder()
    dist = b.AddSystem(disturbance_diagram(d))
    # a Dahl bearing is at rest wherever the random structure starts the boresight
    gree = b.AddSystem(build_gree_diagram(friction="dahl"))
    gim = b.AddSystem(ConstantVectorSource(np.array([0.5, 0.0, 0.0])))
    b.Connect(gim.get_output_port(), dist.GetInputPort("gimbal"))
    b.Connect(gust_source(b, d, 1e-3), dist.GetInputPort("gust"))
    for src, dst in (("boresight", "elevation"), ("boresight_acceleration",
                     "elevation_acceleration"), ("base_vibration", "base_vibration")):
        b.Connect(dist.GetOutputPort(src), gree.GetInputPort(dst))
    log = b.AddSystem(VectorLogSink(2, 1e-3))
    b.Connect(dist.GetOutputPort("boresight"), log.get_input_port())
    slog = b.AddSystem(VectorLogSink(len(STRUCTURE_OUTPUTS), 1e-3))
    b.Connect(dist.GetOutputPort("structure"), slog.get_input_port())
    glog = b.AddSystem(VectorLogSink(1, 1e-3))
    b.Connect(gree.GetOutputPort("encoder_angle"), glog.get_input_port())
    sim = Simulator(b.Build())
    sim.get_mutable_context().SetAccuracy(1e-4)
    sim.get_system().SetRandomContext(sim.get_mutable_context(), RandomGenerator(1))
    sim.AdvanceTo(0.5)
    ctx = sim.get_context()
    x = log.FindLog(ctx).data()[0]
    flex = slog.FindLog(ctx).data()[STRUCTURE_OUTPUTS.index("flexure")]
    assert np.allclose(x, 0.5 + d.sag * math.cos(0.5) + flex, rtol=0, atol=1e-15)
    assert np.std(flex) > 0 and abs(np.mean(flex) - d.mean_flexure()) < math.radians(2e-3)
    assert np.all(np.isfinite(glog.FindLog(ctx).data()))
    from gree_drake.pointing.boresight import Boresight
    assert Boresight(d.sag).ToAutoDiffXd() is not None      # linearizable


def test_the_command_writes_its_outputs_and_refuses_bad_input(tmp_path):
    import json
    import subprocess
    import sys
    run = lambda *args: subprocess.run([sys.executable, "-m", "gree_drake.pointing_study",
                                        *args], capture_output=True, text=True, timeout=600)
    out = tmp_path / "out"
    r = run("--duration", "20", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    data = json.loads((out / "pointing.json").read_text())
    assert set(data["runs"]) == set(READOUTS)
    assert (out / "pointing_spectra.png").stat().st_size > 0
    assert "servo reads" in r.stdout
    for args, field in ((("--wind", "-3"), "--wind"), (("--wind", "60"), "wind_mps"),
                        (("--duration", "1e9"), "--duration"), (("--seed", "-1"), "--seed"),
                        (("--mode-scale", "nan"), "--mode-scale")):
        r = run(*args, "--out", str(tmp_path / "bad"))
        assert r.returncode == 2 and field in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr


def test_the_two_ka_criteria_and_which_is_stricter():
    """The DSN's 2 mdeg rms (no peak) and this package's 0.5 rms / 2 peak:
    their edges, and the strict one within the source's everywhere."""
    from gree_drake.pointing import KA_CRITERIA, within_ka
    assert KA_CRITERIA == {"strict": (0.5, 2.0), "source": (2.0, math.inf)}
    assert within_ka(0.5, 2.0) and not within_ka(0.51, 1.0) and not within_ka(0.4, 2.01)
    assert within_ka(2.0, 50.0, "source") and not within_ka(2.01, 0.0, "source")
    grid = np.linspace(0.0, 3.0, 31)
    assert all(within_ka(r, p, "source") for r in grid for p in grid if within_ka(r, p))
    with pytest.raises(ValueError, match="criterion: unknown"):
        within_ka(1.0, 1.0, "loose")


def test_ka_limits_and_the_robustness_studies_run_and_say_what_the_docs_say(loop):
    """Shortened: the GREE alone leaves Ka band between calm air and 3 m/s,
    the fused readouts do not; reversing the lever arms leaves GREE + gyro's
    own error unchanged and makes GREE + encoder's worse; under each model
    error every fused readout stays within Ka band."""
    from gree_drake.pointing import ka_limits, lever_arm_sensitivity, model_error_study
    lim = ka_limits(winds=(0.0, 3.0), duration=90.0, settle=60.0)
    assert lim["gree"] == 3.0
    assert all(lim[n] is None for n in ("gree_encoder", "gree_gyro", "all"))
    with pytest.raises(ValueError, match="criterion: unknown option 'loose'"):
        ka_limits(winds=(0.0,), criterion="loose")
    sens = {(r["mode_scale"], r["lever_arms"], r["readout"]): r["predicted_rms_mdeg"]
            for r in lever_arm_sensitivity(mode_scales=(1.0,))}
    assert sens[(1.0, "reversed", "gree_gyro")] == pytest.approx(
        sens[(1.0, "as assumed", "gree_gyro")], rel=0.01)
    assert sens[(1.0, "reversed", "gree_encoder")] > 2 * sens[(1.0, "as assumed", "gree_encoder")]
    rows = model_error_study(duration=120.0, settle=60.0)
    assert len(rows) == 9 and all(r["within_ka"] for r in rows)


def test_a_model_drakes_riccati_solver_would_abort_on_goes_to_the_doubling_solution():
    """Drake's solver aborts the process (DRAKE_DEMAND) on a pair its
    detectability test refuses; the check runs first, in Python, and the
    stabilizing solution then comes from doubling."""
    from gree_drake.pointing import fusion
    A = np.diag([1.0, 0.5])                      # an undriven, unseen mode on the circle
    C = np.array([[0.0, 1.0]])
    W, V = np.diag([1e-30, 1.0]), np.array([[1.0]])
    assert fusion._riccati(A, C, W, V) is None
    L, P = fusion._steady_state(A, np.diag([0.0, 1.0]), C, np.array([[1.0]]))
    assert np.max(np.abs(np.linalg.eigvals(A - L @ C))) <= fusion.MARGINAL
    # a well-posed pair is Drake's: the same as doubling's
    A2, C2 = np.array([[0.9, 0.1], [0.0, 0.8]]), np.array([[1.0, 0.0]])
    W2 = np.eye(2)
    L2, P2 = fusion._riccati(A2, C2, W2, V)
    Ld, Pd = fusion._doubling(A2, C2, W2, V)
    assert np.allclose(P2, Pd, rtol=1e-8) and np.allclose(L2, Ld, rtol=1e-8)


def test_the_modes_lever_arms_come_from_the_gree_mount_geometry():
    """Each mode's horizontal travel at the GREE is the mount geometry's
    (``geometry.horizontal_travel``): the default GREE hangs below each centre at
    the track's start, the arm turned by pi reverses it, and at another
    elevation it follows ``-r sin(eps + mount_angle)``."""
    import dataclasses
    from gree_drake.geometry import horizontal_travel
    d = AntennaDisturbance()
    assert d.travels() == pytest.approx(tuple(m.lever_arm_m for m in d.modes), rel=1e-15)
    turned = dataclasses.replace(d, modes=tuple(
        dataclasses.replace(m, mount_angle=m.mount_angle + math.pi) for m in d.modes))
    assert turned.travels() == pytest.approx(tuple(-m.lever_arm_m for m in d.modes))
    high = dataclasses.replace(d, elevation=1.2)
    for m, r in zip(high.modes, high.travels()):
        assert r == pytest.approx(-m.lever_arm_m * math.sin(1.2 + m.mount_angle))
        assert r == pytest.approx(horizontal_travel(m.lever_arm_m, m.mount_angle, 1.2))
    m = structure_model(high)
    assert m.output_row("translation")[m.n_gust::2] == pytest.approx(list(high.travels()))
    with pytest.raises(ValueError, match="disturbance.elevation: must be within"):
        AntennaDisturbance(elevation=2.0)


def test_a_track_away_from_where_the_structure_is_evaluated_is_refused():
    """The truth's structure is linearized at ``disturbance.elevation``: a
    readout diagram on a track starting elsewhere is refused by name."""
    from gree_drake.pointing.scoring import readout_diagram
    from gree_drake.pointing.sensors import gree_loop
    p = plant(AntennaDisturbance(), gree_loop())
    with pytest.raises(ValueError, match=r"^eps0: the truth's structure is evaluated at "
                                         r"disturbance\.elevation = 0\.5 rad"):
        readout_diagram(p, eps0=0.7, duration=1.0)


def test_the_gyro_sensitivity_table_is_the_codes():
    """docs/disturbance.md's gyro table is ``gyro_sensitivity``'s figures (to
    three digits), and a worse gyro never helps."""
    import os
    import re
    from gree_drake.pointing import gyro_sensitivity
    rows = {(r["readout"], r["mode_scale"], r["arw_factor"], r["bias_factor"]):
            r["predicted_rms_mdeg"] for r in gyro_sensitivity()}
    path = os.path.join(os.path.dirname(__file__), "..", "docs", "disturbance.md")
    text = open(path, encoding="utf-8").read()
    columns = [(1.0, 1.0), (3.0, 1.0), (10.0, 1.0), (1.0, 10.0), (10.0, 10.0)]
    found = 0
    for line in text.splitlines():
        m = re.match(r"\| (GREE \+ gyro|all three), (\d+)x \| (.*) \|$", line)
        if m:
            name = "gree_gyro" if m.group(1) == "GREE + gyro" else "all"
            for (fa, fb), cell in zip(columns, m.group(3).split(" | ")):
                value = rows[(name, float(m.group(2)), fa, fb)]
                assert float(cell) == pytest.approx(value, rel=5e-3), (line, cell)
            found += 1
    assert found == 4
    for (name, s, fa, fb), v in rows.items():
        if fa < 10.0:
            assert rows[(name, s, {1.0: 3.0, 3.0: 10.0}[fa], fb)] > v
        if fb == 1.0:
            assert rows[(name, s, fa, 10.0)] >= v


def test_a_filter_designed_at_the_track_start_loses_at_80_deg_and_a_scheduled_one_does_not():
    """Shortened elevation study (80 deg, 60 s scored): GREE + encoder's error with
    the filter designed at 0.5 rad is several times its scheduled filter's own,
    GREE + gyro's is not; and at the design elevation the scheduled filter is
    the designed one."""
    from gree_drake.pointing import elevation_study
    from gree_drake.pointing.structure import TRACK_START
    rows = {r["readout"]: r for r in elevation_study(elevations=(math.radians(80.0),),
                                                      duration=120.0, settle=60.0)}
    assert rows["gree_encoder"]["rms_mdeg"] > 2.5 * rows["gree_encoder"]["scheduled_rms_mdeg"]
    assert rows["gree_gyro"]["rms_mdeg"] < 1.3 * rows["gree_gyro"]["scheduled_rms_mdeg"]
    at = elevation_study(elevations=(TRACK_START,), duration=70.0, settle=60.0)
    nominal = fused_readout(plant(AntennaDisturbance(), gree_loop()), "all").sigma
    own = next(r for r in at if r["readout"] == "all")["scheduled_rms_mdeg"]
    assert own == pytest.approx(math.degrees(nominal) * 1e3, rel=1e-12)


def test_wilson_intervals_and_the_seed_spread():
    """The Wilson interval's known values; the spread over two seeds holds a
    run per seed, which differ, and shares from the runs' own verdicts."""
    from gree_drake.pointing import seed_spread, wilson_interval
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    with pytest.raises(ValueError, match="n: must be > 0"):
        wilson_interval(0, 0)
    with pytest.raises(ValueError, match="seeds: needs at least one"):
        seed_spread(seeds=[])
    spread = seed_spread(AntennaDisturbance(wind_mps=10.0), seeds=(0, 1), duration=70.0,
                         settle=60.0, readouts=["gree_encoder", "gree"])
    enc = spread["gree_encoder"]
    assert len(enc["rms_mdeg"]) == 2 and enc["rms_mdeg"][0] != enc["rms_mdeg"][1]
    assert enc["worst_rms_mdeg"] == max(enc["rms_mdeg"])
    assert enc["median_rms_mdeg"] == pytest.approx(sum(enc["rms_mdeg"]) / 2)
    assert spread["gree"]["within_ka_source"][0] == 0.0     # the GREE alone: never
    assert spread["gree"]["within_ka_source"][1:] == pytest.approx(wilson_interval(0, 2))
