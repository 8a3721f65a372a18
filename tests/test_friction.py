"""Bearing friction: Eq. 8 (hybrid) against the continuous Dahl model, slopes, chatter."""
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer, Sine, VectorLogSink

from blockcheck import SymbolicBlock, assert_same_expression
from gree_drake import GreeParams
from gree_drake.blocks.bearing import BearingFriction
from gree_drake.blocks.friction import DahlFriction, HybridDahlFriction, make_friction

P = GreeParams()
TC, TAU = P.friction.Tc, P.friction.tau_c


def run_motion(amplitudes, freqs_hz, phases, duration, params=None,
               models=("hybrid", "dahl"), accuracy=1e-10, max_step=None):
    """beta(t) = sum a_k sin(w_k t + phi_k) into BearingFriction blocks.

    The logs publish every ``max_step`` (default a twentieth of the fastest
    period): a diagram with no continuous state is not integrated, so only
    its events bound the steps the witness is checked over.
    """
    params = params or GreeParams()
    n = len(amplitudes)
    b = DiagramBuilder()
    sine = b.AddSystem(Sine(np.asarray(amplitudes, float),
                            2 * np.pi * np.asarray(freqs_hz, float),
                            np.asarray(phases, float)))
    mux = b.AddSystem(Multiplexer([1, 1]))
    for i in range(2):
        s = b.AddSystem(MatrixGain(np.ones((1, n))))
        b.Connect(sine.get_output_port(i), s.get_input_port())
        b.Connect(s.get_output_port(), mux.get_input_port(i))
    h = max_step or 0.05 / max(max(freqs_hz), 1.0)
    logs, blocks = {}, {}
    for m in models:
        f = b.AddSystem(BearingFriction(params, friction=m))
        b.Connect(mux.get_output_port(), f.get_input_port())
        log = b.AddSystem(VectorLogSink(1, h))
        b.Connect(f.GetOutputPort("torque"), log.get_input_port())
        logs[m], blocks[m] = log, f
    mlog = b.AddSystem(VectorLogSink(2, h))
    b.Connect(mux.get_output_port(), mlog.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(accuracy)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.get_mutable_integrator().set_maximum_step_size(h)
    sim.get_mutable_integrator().request_initial_step_size_target(h)
    sim.Initialize()
    sim.AdvanceTo(duration)
    out = {m: logs[m].FindLog(ctx).data()[0] for m in models}
    motion = mlog.FindLog(ctx)
    count = None
    if "hybrid" in models:
        count = blocks["hybrid"].GetOutputPort("reversals").Eval(
            blocks["hybrid"].GetMyContextFromRoot(ctx))[0]
    return motion.sample_times(), motion.data(), out, count, sim


def sign_changes(rate):
    s = np.sign(rate)
    s = s[s != 0]
    return int(np.sum(s[1:] != s[:-1]))


def test_hybrid_equals_dahl_under_a_sinusoid_with_many_reversals():
    t, motion, T, count, _ = run_motion([10 * TAU], [10.0], [0.0], 2.0)
    assert np.max(np.abs(T["hybrid"] - T["dahl"])) < 1e-6 * TC
    # Reversals: the rate a w cos(w t) changes sign at t = (k + 1/2)/20 s.
    expected = int(np.floor(2.0 * 20.0 - 0.5)) + 1
    assert expected == 40
    assert count == expected
    assert sign_changes(motion[1]) == expected
    # The loop really saturates: the torque comes within 1e-4 Tc of +/- Tc.
    assert np.max(T["hybrid"]) > TC * (1 - 1e-4)


def test_hybrid_equals_dahl_under_a_random_phase_multisine():
    rng = np.random.default_rng(42)
    amps = TAU * rng.uniform(1.0, 8.0, 5)
    freqs = rng.uniform(1.0, 25.0, 5)
    phases = rng.uniform(0, 2 * np.pi, 5)
    t, motion, T, count, _ = run_motion(amps, freqs, phases, 2.0)
    assert np.max(np.abs(T["hybrid"] - T["dahl"])) < 1e-6 * TC
    # Count the rate's sign changes on a fine grid of the same analytic motion.
    tf = np.linspace(0.0, 2.0, 2_000_001)
    rate = np.sum(amps[:, None] * 2 * np.pi * freqs[:, None]
                  * np.cos(2 * np.pi * freqs[:, None] * tf + phases[:, None]), axis=0)
    assert count == sign_changes(rate)
    assert count > 40


@pytest.mark.parametrize("T0", [-0.8 * TC, 0.0, 0.5 * TC])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_any_starting_torque_from_rest(T0, direction):
    """At rest with T(0) = T0; motion starts either way: hybrid == Dahl."""
    p = GreeParams()
    p.friction.initial_torque = T0
    # beta = a (1 - cos w t): starts at rest (rate 0), then moves `direction`.
    t, motion, T, count, _ = run_motion(
        [direction * 6 * TAU, direction * 6 * TAU], [0.0, 4.0],
        [math.pi / 2, -math.pi / 2], 1.0, params=p)
    assert motion[1][0] == pytest.approx(0.0, abs=1e-15)
    assert T["hybrid"][0] == pytest.approx(T0, abs=1e-15)
    assert np.max(np.abs(T["hybrid"] - T["dahl"])) < 1e-6 * TC
    # The rate 6 tau_c w sin(w t) reverses at t = k/8 s, k = 1..7 (t = 1 s is
    # the end); leaving rest at t = 0 is not a reversal.
    assert count == 7


def test_slope_at_origin_and_after_reversal_from_saturation():
    """ERRATA: Tc/tau_c from T(0) = 0; 2 Tc/tau_c right after a reversal from +Tc."""
    h = HybridDahlFriction(Tc=TC, tau_c=TAU)
    db = 1e-10
    fresh = [0.0, 0.0, 1.0, 0.0]                 # beta_rev 0, T0 0, s = +1
    assert h.torque(db, 1.0, [], fresh) / db == pytest.approx(TC / TAU, rel=1e-6)
    reversed_from_sat = [0.0, TC, -1.0, 1.0]     # T0 = +Tc, now moving -
    slope = (h.torque(-db, -1.0, [], reversed_from_sat) - TC) / (-db)
    assert slope == pytest.approx(2 * TC / TAU, rel=1e-6)
    # The same slopes from the continuous model's dT/dbeta = (dT/dt) / beta'.
    dahl = DahlFriction(Tc=TC, tau_c=TAU)
    assert dahl.derivatives(0.0, 1.0, [0.0], [])[0] == pytest.approx(TC / TAU)
    assert dahl.derivatives(0.0, -1.0, [TC], [])[0] / -1.0 == pytest.approx(2 * TC / TAU)
    # And from a simulated loop: 25 tau_c swings saturate; right after the
    # first reversal the measured slope is 2 Tc/tau_c (to the sampling).
    t, motion, T, _, _ = run_motion([25 * TAU], [1.0], [0.0], 0.5, models=("hybrid",),
                                    max_step=1e-4)
    beta_rev = 25 * TAU                      # the peak at t = 0.25 s
    T_rev = TC * (1 - 2 * math.exp(-25.0))   # all but saturated there
    excursion = beta_rev - motion[0]
    near = (t > 0.25) & (excursion > 1e-9) & (excursion < 0.004 * TAU)
    assert np.count_nonzero(near) >= 3
    secant = (T["hybrid"][near] - T_rev) / (motion[0][near] - beta_rev)
    assert secant == pytest.approx(2 * TC / TAU * np.ones_like(secant), rel=3e-3)


def test_dahl_material_factor_shapes():
    """Fig. 8: every i has slope Tc/tau_c at the origin; larger i saturates faster."""
    Ts = []
    for i in (1.0, 1.5, 2.0, 3.0):
        d = DahlFriction(Tc=TC, tau_c=TAU, i=i)
        assert d.derivatives(0.0, 1.0, [0.0], [])[0] == pytest.approx(TC / TAU)
        T_half = d.derivatives(0.0, 1.0, [0.5 * TC], [])[0] / (TC / TAU)
        assert T_half == pytest.approx(0.5 ** i)
        Ts.append(T_half)
    assert Ts == sorted(Ts, reverse=True)
    p = GreeParams()
    p.friction.material_factor = 2.0
    _, _, T, _, _ = run_motion([20 * TAU], [5.0], [0.0], 0.4, params=p, models=("dahl",))
    assert np.max(np.abs(T["dahl"])) < TC and np.max(T["dahl"]) > 0.95 * TC


def test_dahl_symbolic_equation():
    b = SymbolicBlock(BearingFriction(P, friction="dahl"))
    (T,) = b.x
    beta, rate = b.u["motion"]
    from pydrake.symbolic import abs as sabs
    assert_same_expression(b.xdot()[0], (TC * rate - T * sabs(rate)) / TAU, b.variables())


def test_chatter_near_zero_rate_finishes_with_bounded_work():
    """A rate dithering around zero at 2 kHz: every reversal is followed, the
    work per reversal is bounded, and a dither inside the deadband makes none."""
    rate_amp = 1e-4                           # rad/s, well above the 1e-7 deadband
    f = 2000.0
    # beta = -(a/w) cos(w t): the rate a sin(w t) starts at 0 and reverses at
    # t = k/(2f), k = 1..399 in 0.1 s.
    _, motion, T, count, sim = run_motion([rate_amp / (2 * np.pi * f)], [f],
                                          [-np.pi / 2], 0.1, models=("hybrid",),
                                          accuracy=1e-8)
    assert count == 399
    steps = sim.get_integrator().get_num_steps_taken()
    assert np.all(np.isfinite(T["hybrid"]))
    # Inside the deadband: no reversal events.
    small = 0.5 * GreeParams().friction.reversal_rate_deadband
    _, _, T2, count2, sim2 = run_motion([small / (2 * np.pi * f)], [f], [-np.pi / 2],
                                        0.1, models=("hybrid",), accuracy=1e-8)
    assert count2 == 0
    # The work the reversals cost over the same steps without them is bounded
    # per reversal (the event isolation), never runaway.
    base = sim2.get_integrator().get_num_steps_taken()
    assert steps - base < 40 * count
    # The torque retraces its branch: bounded by 2 Tc/tau_c times the excursion.
    excursion = 2 * small / (2 * np.pi * f)
    assert np.max(np.abs(T2["hybrid"])) <= 2 * TC / TAU * excursion


def test_make_friction_names():
    assert make_friction("hybrid", P).name == "hybrid"
    assert make_friction("dahl", P).num_states == 1
    with pytest.raises(ValueError, match="^friction: unknown option"):
        make_friction("coulomb", P)


def test_hybrid_block_converts_scalar_types():
    f = BearingFriction(P, friction="hybrid")
    assert f.ToAutoDiffXd() is not None and f.ToSymbolic() is not None
