"""The GREE as built, written as a user would without Drake: ``python benchmarks/realistic_peer.py``.

The ``realistic`` scenario by hand in numpy/scipy: the sampled LQG (its
design's matrices, the estimator, the drive limit and the Dahl friction
observer) stepped sample by sample at 2 kHz; between samples the continuous
plant (one-body rotor with the physical sensor 1 cm above the elevation axis,
the inductive motor with its 48 V drive and relative back EMF, the
second-order accelerometer, Eq. 8's hybrid bearing friction) integrated by
``scipy.integrate.solve_ivp`` with a terminal event at each bearing reversal
and a restart. The same parameters, elevation input and vibration record
(the same cubic spline) as the scenario.

Before it runs, its right-hand side is checked against the plain Python
blocks' derivatives at random states (so the two are the same model). It
then runs side by side with ours (``run_scenario``, the scenario's default
settings, the best of ``--repeats`` runs each) and with ours at a tight
accuracy, and writes ``benchmarks/realistic_peer.json``: the readout and
elevation errors of each (rms, peak) and the wall times.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def peer_model(sc):
    """``(rhs, witness, torque, eps_at)`` of the realistic plant, flat numpy.

    State ``x = [theta1, theta1', i, v, v']``; ``mem = [beta_rev, T0, s]``
    (Eq. 8's memory); ``V`` the drive voltage held over the sample."""
    from scipy.interpolate import CubicSpline

    from gree_drake.geometry import mount_acceleration
    p = sc.params
    rec = sc.vibration_record()
    spline = CubicSpline(rec.t, np.vstack([rec.ax, rec.ay]), axis=1,
                         bc_type=((1, np.zeros(2)), (1, np.zeros(2))))
    elev = sc.track.elevation_input()
    J, M, g, l0, Ls = p.rotor_inertia, p.k_x, p.g, p.mass.l0, p.sensor_lever_arm
    angle, form = p.mass.mount_angle, sc.model.mount
    R, Lm, kt, kv = p.motor.R, p.motor.L, p.motor.k_tau, p.motor.k_v
    Vmax = p.motor.voltage_limit
    SF, w = p.accelerometer.SF, 2 * math.pi * p.accelerometer.f_break_hz
    Tc, tc, delta = p.friction.Tc, p.friction.tau_c, p.friction.reversal_rate_deadband

    def torque(beta, mem):
        beta_rev, T0, s = mem
        return s * Tc + (T0 - s * Tc) * math.exp(-abs(s) * abs(beta - beta_rev) / tc)

    def rhs(t, x, mem, V):
        th, thd, i, v, vd = x
        e, ed, edd = elev.at(t)
        vx, vy = spline(t)
        mx, my = mount_acceleration(l0, angle, e, ed, edd, form)   # Eq. 5, one home
        ax, ay = vx + mx, vy + my
        st, ct = math.sin(th), math.cos(th)
        Tf = torque(e - th, mem)
        thdd = (kt * i + Tf - M * ay * ct - M * (g - ax) * st) / J
        tilt = (1 - ax / g) * st + Ls * thdd / g + ay * ct / g
        Vs = min(max(V, -Vmax), Vmax)
        return [thd, thdd, (Vs - R * i - kv * (thd - ed)) / Lm, vd,
                w * w * (SF * tilt - v) - 2 * w * vd]

    def witness(t, x, mem):
        bd = elev.at(t)[1] - x[1]
        return delta - abs(bd) if mem[2] == 0 else mem[2] * bd + delta

    return rhs, witness, torque, elev.at


class PeerObserver:
    """The sampled Dahl friction observer, by hand (its module docstring's rule)."""

    def __init__(self, design, model_torque):
        f = design.observer_params.friction
        self.Tc, self.tc, self.deadband = f.Tc, f.tau_c, design.observer_deadband
        self.T_init = f.initial_torque
        self.k, self.zero = design.design_spring, design.encoder_zero
        self.started = False

    def _torque(self, beta, beta_rev, T0, s):
        return s * self.Tc + (T0 - s * self.Tc) * math.exp(-abs(s) * abs(beta - beta_rev)
                                                           / self.tc)

    def correction(self, beta):
        """Read ``beta``: the torque correction now; the state is kept."""
        if not self.started:
            self.prev, self.rev, self.T0, self.s = beta, beta, self.T_init, 0.0
            self.started = True
        step = beta - self.prev
        if abs(step) > self.deadband:
            if self.s == 0 or self.s * step < 0:          # a reversal at the anchor
                T_at = self._torque(self.prev, self.rev, self.T0, self.s)
                self.rev, self.T0 = self.prev, T_at
                self.s = (1.0 if step > 0 else -1.0) if self.s == 0 else -self.s
            self.prev = beta
        return self._torque(beta, self.rev, self.T0, self.s) - self.k * (beta - self.zero)


def run_peer(sc, design, rtol, atol, method="LSODA"):
    """The realistic loop, sample by sample; returns the logged figures."""
    from scipy.integrate import solve_ivp
    rhs, witness, torque, eps_at = peer_model(sc)
    Ad, Bd, G = design.update_matrices()
    m = design.A.shape[0]
    limit = design.voltage_limit
    h, T = design.period, sc.settings.duration
    n = int(round(T / h))
    log_every = int(round(sc.settings.log_period / h))
    obs = PeerObserver(design, torque)
    z = np.zeros(Ad.shape[0])
    x = np.zeros(5)
    e0, ed0, _ = eps_at(0.0)
    bd0 = ed0 - x[1]
    mem = [e0, sc.params.friction.initial_torque,
           0.0 if abs(bd0) <= sc.params.friction.reversal_rate_deadband
           else math.copysign(1.0, bd0)]
    ro, er, reversals, nfev = [], [], 0, 0
    t0 = time.perf_counter()
    for k in range(n + 1):
        t = k * h
        eps = eps_at(t)[0]
        beta = eps - x[0]
        if k % log_every == 0:            # logged before the sample's update
            ro.append(z[m + 1] + design.encoder_zero - eps)
            er.append(x[0])
        if k == n:
            break
        y = np.array([x[3], beta - design.encoder_zero])
        Tcorr = obs.correction(beta)
        c = float(np.clip((G @ np.concatenate([z, y, [Tcorr]]))[0], -limit, limit))
        z = Ad @ z + Bd @ np.concatenate([y, [c, Tcorr]])
        V = z[m]                          # the register applied over the sample
        ta = t
        while True:
            event = lambda tt, xx: witness(tt, xx, mem)   # noqa: E731
            event.terminal, event.direction = True, -1
            sol = solve_ivp(lambda tt, xx: rhs(tt, xx, mem, V), (ta, t + h), x,
                            method=method, rtol=rtol, atol=atol, events=event)
            nfev += sol.nfev
            x = sol.y[:, -1]
            if sol.status != 1:
                break
            ta = float(sol.t_events[0][0])
            x = sol.y_events[0][0]
            b, bd = eps_at(ta)[0] - x[0], eps_at(ta)[1] - x[1]
            s_new = (1.0 if bd > 0 else -1.0) if mem[2] == 0 else -mem[2]
            reversals += mem[2] != 0
            mem = [b, torque(b, mem), s_new]
            ta = float(np.nextafter(ta, np.inf))
    wall = time.perf_counter() - t0
    ro, er = np.array(ro), np.array(er)
    mdeg = 180e3 / math.pi
    return {"wall_s": wall, "rhs_evaluations": nfev, "reversals": reversals,
            "readout_error_rms_mdeg": float(np.sqrt(np.mean(ro ** 2))) * mdeg,
            "readout_error_peak_mdeg": float(np.max(np.abs(ro))) * mdeg,
            "rms_error_mdeg": float(np.sqrt(np.mean(er ** 2))) * mdeg,
            "peak_error_mdeg": float(np.max(np.abs(er))) * mdeg}


def check_model(sc, trials: int = 5) -> float:
    """The peer's right-hand side against the plain Python blocks' derivatives
    (the plant with its hybrid memory set) at random states and times;
    returns the largest relative gap."""
    from gree_drake.diagram.build import NO_CONTROLLER, build_gree_diagram
    from gree_drake.simulation.playback import vibration_trajectory
    rhs, _, _, eps_at = peer_model(sc)
    d = build_gree_diagram(sc.params, options=sc.model, controller=NO_CONTROLLER)
    traj = vibration_trajectory(sc.vibration_record())
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(trials):
        ctx = d.CreateDefaultContext()
        t = float(rng.uniform(0.0, sc.settings.duration))
        x = 1e-3 * rng.standard_normal(5)
        V = float(rng.uniform(-5, 5))
        mem = [eps_at(t)[0] + 1e-4 * rng.standard_normal(), 1e-3, 1.0]
        ctx.SetContinuousState(x)
        rotor = d.GetSubsystemByName("rotor")
        rctx = rotor.GetMyMutableContextFromRoot(ctx)
        rctx.get_mutable_discrete_state(0).SetFromVector(mem + [0.0])
        d.GetInputPort("elevation").FixValue(ctx, np.array(eps_at(t))[:2])
        d.GetInputPort("elevation_acceleration").FixValue(ctx, np.array(eps_at(t))[2:])
        d.GetInputPort("base_vibration").FixValue(ctx, np.asarray(traj.value(t)).ravel())
        d.GetInputPort("motor_voltage_command").FixValue(ctx, [V])
        ref = d.EvalTimeDerivatives(ctx).CopyToVector()
        got = np.array(rhs(t, x, mem, V))
        worst = max(worst, float(np.max(np.abs(got - ref)) / (1 + np.max(np.abs(ref)))))
    return worst


def main(argv=None) -> int:
    from gree_drake.simulation.scenarios import run_scenario, scenario
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "realistic_peer.json"))
    a = ap.parse_args(argv)
    sc = scenario("realistic")
    sc.settings.duration = a.duration
    design = sc.controller.design(sc.params.copy(), sc.track.elevation_input().eps0)
    gap = check_model(sc)
    print(f"peer right-hand side against the Python blocks: {gap:.2e} relative")
    if gap > 1e-9:
        raise SystemExit("the peer is not the same model")
    rows = {}

    def ours(label, **settings):
        best = None
        for _ in range(a.repeats):
            s = scenario("realistic")
            s.settings.duration = a.duration
            for k, v in settings.items():
                setattr(s.settings, k, v)
            r = run_scenario(s).summary
            if best is None or r["wall_time_s"] < best["wall_s"]:
                best = {"wall_s": r["wall_time_s"], "steps": r["integrator_steps"],
                        "reversals": r["friction_reversals"],
                        **{k: r[k] for k in ("readout_error_rms_mdeg", "readout_error_peak_mdeg",
                                             "rms_error_mdeg", "peak_error_mdeg")}}
        rows[label] = best
        print(label, json.dumps(best), flush=True)

    ours("ours, default settings")
    ours("ours, runge_kutta3 1e-7 (tight)", integrator="runge_kutta3", accuracy=1e-7,
         max_step=1e-3, sensor_substeps=0)
    for rtol in (1e-3, 1e-4, 1e-6, 1e-8):
        best = None
        for _ in range(1 if rtol < 1e-6 else a.repeats):
            r = run_peer(sc, design, rtol, rtol * 1e-4)
            if best is None or r["wall_s"] < best["wall_s"]:
                best = r
        rows[f"peer: numpy + solve_ivp LSODA with events, rtol {rtol:g}"] = best
        print(f"peer rtol {rtol:g}", json.dumps(best), flush=True)
    out = {"duration_s": a.duration, "model_check_relative_gap": gap, "rows": rows}
    sys.path.insert(0, HERE)
    from gree_drake.files import write_json
    write_json(a.out, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
