"""The error budget (issue 7, item 3): each term traceable, their RSS, the CLI."""
import json
import math

import numpy as np
import pytest

from gree_drake.error_budget import terms as bd
from gree_drake.error_budget.drift import BiasDrift
from exact_hold import balanced_zoh
from gree_drake.error_budget.noise_path import noisy_run
from gree_drake.simulation.scenarios import scenario
from gree_drake.error_budget.sensor_noise import density_from_rms
from gree_drake.simulation.scenarios import run_scenario

MDEG = math.radians(1e-3)


def _physical_unlimited():
    sc = scenario("physical")
    sc.params.motor.voltage_limit = math.inf
    return sc


@pytest.mark.parametrize("name", ["paper", "physical"])
@pytest.mark.parametrize("readout_hz", [None, 10.0])
def test_lyapunov_variance_equals_the_frequency_integral(name, readout_hz):
    """Two routes to the noise term agree: sigma^2 = C P C' and the
    integral of D^2 |H|^2 over frequency."""
    path = bd.noise_path(scenario(name)).with_readout(readout_hz)
    D = density_from_rms()
    f = np.concatenate([[0.0], np.logspace(-4, 7, 40000)])
    integral = math.sqrt(np.trapezoid(np.abs(path.response(f)) ** 2 * D ** 2, f))
    assert path.white_noise_rms(D) == pytest.approx(integral, rel=1e-3)


def test_the_loop_nulls_a_sensor_bias_into_the_reading():
    # DC gain 1 from sensed tilt error to elevation error: drift passes whole.
    assert bd.noise_path(scenario("paper")).dc_gain() == pytest.approx(1.0, abs=1e-9)


def test_simulated_noisy_loop_is_the_linear_noise_path():
    """The simulator's closed loop under the seeded noise equals the exact
    zero-order-hold propagation of the linearized noise path fed the same
    samples, to 1e-9 rad: the analysis describes the run."""
    sc = _physical_unlimited()
    t, n, e = noisy_run(sc, 0.01, seed=1)
    p = bd.noise_path(sc)
    Phi, G = balanced_zoh(p.A, p.B, 1e-4)    # the stiff loop: the exact hold
    x, y = np.zeros((p.A.shape[0], 1)), []
    held = np.concatenate([n[1:], [0.0]])   # the log at t_k shows the sample ending there
    for k in range(len(t)):
        y.append((p.C @ x).item())
        x = Phi @ x + G * held[k]
    assert np.max(np.abs(e)) > 10 * MDEG * 1e-3   # the noise did move it
    assert np.max(np.abs(np.array(y) - e)) < 1e-9


def test_the_lead_pid_turns_sensor_noise_into_megavolts():
    """The lead PID's high-frequency gain: white sensor noise alone asks the
    +/-48 V drive for about a megavolt rms; with the limit the loop is far
    from the linear prediction within 10 ms."""
    term = bd.noise_term(scenario("physical"))
    assert term.inputs["drive_saturates"]
    assert term.inputs["drive_voltage_rms_V"] > 1e5
    assert "optimistic" in term.inputs["note"]
    # What a slow readout sees (the mean over 10-20 ms): the saturated loop
    # creeps away; the linear one averages its noise out.
    _, _, e_lim = noisy_run(scenario("physical"), 0.02, seed=1)
    _, _, e_lin = noisy_run(_physical_unlimited(), 0.02, seed=1)
    late = slice(len(e_lim) // 2, None)
    assert abs(np.mean(e_lim[late])) > 1.0 * MDEG
    assert abs(np.mean(e_lim[late])) > 5 * abs(np.mean(e_lin[late]))


def test_drift_term_is_the_random_walk_spread_at_the_horizon():
    horizon = 7 * bd.DAY
    drift, trend = bd.drift_terms(horizon)
    d = BiasDrift.fit_to_report()
    ends = [d.sample(horizon, horizon / 4, seed=s)[1][-1] - d.trend * horizon / d.trend_period
            for s in range(4000)]
    assert drift.value == pytest.approx(np.std(ends), rel=0.05)
    assert trend.value == pytest.approx(math.radians(0.2e-3) * 7 / 27)


def test_calibration_term_is_the_spread_of_what_calibration_leaves():
    eps0 = math.radians(45.0)
    sigma = 0.1 * MDEG
    term = bd.calibration_term(eps0, sigma)
    realized = [bd.calibration_term(eps0, sigma, bd.CalibrationCampaign(seed=s))
                .inputs["realized_error_at_eps0_mdeg"] for s in range(400)]
    assert term.mdeg == pytest.approx(np.std(realized), rel=0.15)
    assert abs(np.mean(realized)) < 3 * np.std(realized) / math.sqrt(400)


def test_budget_terms_add_up_and_each_names_its_source():
    sc = scenario("paper")
    sc.settings.duration = 0.3
    result = run_scenario(sc)
    b = bd.error_budget(sc, horizon_days=7.0, result=result)
    names = [t.name for t in b.terms]
    assert names == ["noise", "drift", "trend", "dynamic", "calibration"]
    assert b.rss == pytest.approx(math.sqrt(sum(t.value ** 2 for t in b.terms)))
    assert b.total == pytest.approx(3 * b.rss)
    e = result.signals["elevation_error"]
    assert b.term("dynamic").value == pytest.approx(float(np.sqrt(np.mean(e ** 2))))
    assert b.term("noise").value == pytest.approx(
        bd.noise_path(sc).with_readout(10.0).white_noise_rms(density_from_rms()))
    for t in b.terms:
        assert t.source and t.value >= 0
    d = b.to_dict()
    assert d["total_mdeg"] == pytest.approx(b.total / MDEG)
    for band, req in bd.REQUIREMENTS_MDEG.items():
        assert d["requirements"][band]["met"] == (b.total / MDEG <= req)


def test_analysis_diagram_is_noise_free_and_continuous():
    d, _ = bd.analysis_diagram(scenario("physical"))
    assert d.CreateDefaultContext().has_only_continuous_state()


def test_budget_cli(tmp_path, capsys):
    from gree_drake.budget import main
    out = tmp_path / "b.json"
    assert main(["--duration", "0.2", "--horizon-days", "1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert [t["name"] for t in data["terms"]][0] == "noise"
    assert "Ka-band" in capsys.readouterr().out
    assert main(["--horizon-days", "-1"]) == 2
    assert "--horizon-days: must be > 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:              # argparse: not a scenario
        main(["--scenario", "nope"])
    assert e.value.code == 2


def test_noise_and_allan_plots(tmp_path):
    from gree_drake import plots
    from gree_drake.figures import save
    rng = np.random.default_rng(0)
    tilt = rng.normal(scale=density_from_rms() * math.sqrt(1e4 / 2), size=8192)
    for path in (save(plots.noise_spectrum(tilt=tilt), str(tmp_path / "n.png")),
                 save(plots.allan(), str(tmp_path / "a.png"))):
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_noise_input_port_and_its_limits():
    from gree_drake import build_gree_diagram
    full = build_gree_diagram(noise_input=True)
    assert full.GetInputPort("sensor_noise").size() == 1
    assert build_gree_diagram(fidelity="reduced", noise_input=True).GetInputPort(
        "sensor_noise").size() == 2
    assert not build_gree_diagram().HasInputPort("sensor_noise")
    with pytest.raises(ValueError, match="noise_input: not offered"):
        build_gree_diagram(sensor="physical", bodies="two_body", noise_input=True)
