"""Benchmark: our Drake diagram against a flat numpy model and a python-control peer.

Run: ``python benchmarks/bench.py [--quick] [--out bench.json]``. Needs scipy
(and python-control for the peer; skipped with a note when missing). Every
figure is measured in this one process, side by side; the JSON holds the table.

Cases:

- ``paper`` and ``physical`` scenarios as built in (hybrid friction), our
  simulator, fast path and plain path; ``physical`` is bounded by its wall
  budget (the table gives what it reached).
- The comparison at matched accuracy (each tool at the fastest of a few
  tolerances whose error history stays within 1e-3 mdeg of the reference)
  uses the ``paper`` scenario with the
  continuous Dahl friction (``i = 1``, equal to the hybrid model to 1e-6 Tc):
  the same equations written flat in numpy (:func:`flat_rhs`), integrated by
  ``scipy.integrate.solve_ivp`` with RK45, LSODA and Radau (a finite-
  difference Jacobian), and as one python-control ``nlsys`` run by
  ``input_output_response``. Accuracy: each run's elevation error against a
  tight reference (Radau at rtol 1e-11), within 1e-3 mdeg.
- Scaling: wall time of ours at 1, 10 and 60 s simulated, and at vibration
  record rates of 100, 200 and 800 Hz.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from gree_drake.controllers.pid import design_pid  # noqa: E402
from gree_drake.geometry import mount_acceleration  # noqa: E402
from gree_drake.simulation.scenarios import scenario  # noqa: E402
from gree_drake.simulation.scenarios import run_scenario  # noqa: E402
from gree_drake.simulation.settings import SimulationDivergedError  # noqa: E402
from gree_drake.files import write_json  # noqa: E402
from gree_drake.units import RAD_TO_MDEG  # noqa: E402
from gree_drake.simulation.playback import vibration_trajectory  # noqa: E402


def paper_dahl(duration):
    """The ``paper`` scenario with Dahl friction, error-controlled (steps up to 1 ms)."""
    sc = scenario("paper")
    sc.model = sc.model.with_changes(friction="dahl")
    sc.settings.duration = duration
    sc.settings.max_wall_seconds = 3600.0
    sc.settings.fixed_step, sc.settings.max_step = False, 1e-3
    return sc


# ---------------------------------------------------------------- flat numpy
def flat_model(sc):
    """The ``paper`` scenario's reduced model with Dahl friction as one numpy
    right-hand side ``f(t, x)``, ``x = [theta1, theta1', T_f, int v]``, built
    from the same parameters, elevation input and vibration spline."""
    p = sc.params
    b1, b0, bm1 = design_pid(p, sc.controller.f_hz)
    elev = sc.track.elevation_input()
    traj = vibration_trajectory(sc.vibration_record())
    J, kx, g, l0 = p.rotor_inertia, p.k_x, p.g, p.mass.l0
    angle, form = p.mass.mount_angle, sc.model.mount
    SF, R, kt, kv = p.accelerometer.SF, p.motor.R, p.motor.k_tau, p.motor.k_v
    Tc, tc = p.friction.Tc, p.friction.tau_c

    def vib_at(t):
        return np.asarray(traj.value(t)).reshape(-1)[:2]

    def rhs(t, x):
        th, thd, T, zi = x
        e, ed, edd = elev.at(t)
        vx, vy = vib_at(t)
        mx, my = mount_acceleration(l0, angle, e, ed, edd, form)   # Eq. 5, one home
        ax, ay = vx + mx, vy + my
        G = -kx * (g - ax) * math.sin(th) - kx * ay * math.cos(th)
        beta_dot = ed - thd
        v = SF * math.sin(th)
        vdot = SF * math.cos(th) * thd
        u = -(b1 * vdot + b0 * v + bm1 * zi)
        tau = kt * (u - kv * (thd - ed)) / R
        return np.array([thd, (G + tau + T) / J,
                         (Tc * beta_dot - T * abs(beta_dot)) / tc, v])

    return rhs, traj


def flat_hybrid_model(sc):
    """The ``paper`` scenario's reduced model with Eq. 8's hybrid friction,
    flat: ``f(t, x, mem)``, ``x = [theta1, theta1', int v]``, the memory
    ``mem = [beta_rev, T0, s]`` held outside and reset at each reversal (the
    rate's sign change, found by a terminal ``solve_ivp`` event); the same
    deadband as the Drake model's witness."""
    p = sc.params
    b1, b0, bm1 = design_pid(p, sc.controller.f_hz)
    elev = sc.track.elevation_input()
    traj = vibration_trajectory(sc.vibration_record())
    J, kx, g, l0 = p.rotor_inertia, p.k_x, p.g, p.mass.l0
    angle, form = p.mass.mount_angle, sc.model.mount
    SF, R, kt, kv = p.accelerometer.SF, p.motor.R, p.motor.k_tau, p.motor.k_v
    Tc, tc, dead = p.friction.Tc, p.friction.tau_c, p.friction.reversal_rate_deadband

    def torque(beta, mem):
        beta_rev, T0, s = mem
        return s * Tc + (T0 - s * Tc) * math.exp(-abs(s) * abs(beta - beta_rev) / tc)

    def rhs(t, x, mem):
        th, thd, zi = x
        e, ed, edd = elev.at(t)
        vx, vy = np.asarray(traj.value(t)).reshape(-1)[:2]
        mx, my = mount_acceleration(l0, angle, e, ed, edd, form)   # Eq. 5, one home
        ax, ay = vx + mx, vy + my
        G = -kx * (g - ax) * math.sin(th) - kx * ay * math.cos(th)
        v, vdot = SF * math.sin(th), SF * math.cos(th) * thd
        u = -(b1 * vdot + b0 * v + bm1 * zi)
        tau = kt * (u - kv * (thd - ed)) / R
        return np.array([thd, (G + tau + torque(e - th, mem)) / J, v])

    def witness(t, x, mem):
        beta_dot = elev.at(t)[1] - x[1]
        return dead - abs(beta_dot) if mem[2] == 0 else mem[2] * beta_dot + dead

    return rhs, witness, torque, elev


def run_scipy_hybrid(sc, method, rtol, atol, t_eval):
    """The flat hybrid model under ``solve_ivp``, restarted at each reversal."""
    from scipy.integrate import solve_ivp
    rhs, witness, torque, elev = flat_hybrid_model(sc)
    T = sc.settings.duration
    t, x = 0.0, np.zeros(3)
    bd0 = elev.at(0.0)[1]                 # as the memory's initialization event
    s0 = 0.0 if abs(bd0) <= sc.params.friction.reversal_rate_deadband else math.copysign(1.0, bd0)
    mem = [elev.at(0.0)[0], sc.params.friction.initial_torque, s0]
    ts, ys, reversals, nfev = [], [], 0, 0
    t0 = time.perf_counter()
    while t < T:
        event = lambda tt, xx: witness(tt, xx, mem)   # noqa: E731
        event.terminal, event.direction = True, -1
        te = t_eval[(t_eval >= t) & (t_eval <= T)]
        sol = solve_ivp(lambda tt, xx: rhs(tt, xx, mem), (t, T), x, method=method,
                        rtol=rtol, atol=atol, t_eval=te, events=event,
                        max_step=PEER_MAX_STEP)
        nfev += sol.nfev
        keep = sol.t < sol.t_events[0][0] if sol.status == 1 else np.ones(len(sol.t), bool)
        ts.append(sol.t[keep])
        ys.append(sol.y[0][keep])
        if sol.status != 1:
            break
        t, x = float(sol.t_events[0][0]), sol.y_events[0][0]
        beta, beta_dot = elev.at(t)[0] - x[0], elev.at(t)[1] - x[1]
        s_new = (1.0 if beta_dot > 0 else -1.0) if mem[2] == 0 else -mem[2]
        reversals += mem[2] != 0
        mem = [beta, torque(beta, mem), s_new]
        t = np.nextafter(t, np.inf)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "simulated_s": T, "derivative_evaluations": int(nfev),
            "steps": None, "status": "ok", "friction_reversals": int(reversals),
            "t": np.concatenate(ts), "error": np.concatenate(ys)}


#: The flat peers' largest step (s): that of the error-controlled runs they race.
PEER_MAX_STEP = 1e-3


def run_ours(sc, fast=True):
    sc.settings.execution = "monolithic" if fast else "python"
    t0 = time.perf_counter()
    status = "ok"
    try:
        r = run_scenario(sc)
    except SimulationDivergedError as e:
        r, status = e.result, e.reason
    wall = time.perf_counter() - t0
    s = r.summary
    return {"wall_s": wall, "simulated_s": float(r.t[-1]),
            "simulation_wall_s": s.get("wall_time_s"),        # without building the diagram
            "derivative_evaluations": s.get("derivative_evaluations"),
            "steps": s.get("integrator_steps"), "status": status,
            "friction_reversals": s.get("friction_reversals"),
            "peak_motor_voltage_V": s.get("peak_motor_voltage_V"),
            "t": r.t, "error": r.signals["elevation_error"]}


def run_scipy(sc, method, rtol, atol, t_eval):
    from scipy.integrate import solve_ivp
    rhs, _ = flat_model(sc)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, sc.settings.duration), np.zeros(4), method=method,
                    rtol=rtol, atol=atol, t_eval=t_eval, max_step=PEER_MAX_STEP)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "simulated_s": sc.settings.duration,
            "derivative_evaluations": int(sol.nfev), "steps": None,
            "status": "ok" if sol.success else sol.message, "t": sol.t, "error": sol.y[0]}


def run_control(sc, rtol, atol, t_eval):
    import control as ct
    rhs, _ = flat_model(sc)
    sys_ = ct.nlsys(lambda t, x, u, params: rhs(t, x), lambda t, x, u, params: x[:1],
                    states=4, inputs=0, outputs=1, name="gree_flat")
    t0 = time.perf_counter()
    resp = ct.input_output_response(sys_, t_eval, 0, np.zeros(4), solve_ivp_method="LSODA",
                                    solve_ivp_kwargs={"rtol": rtol, "atol": atol,
                                                      "max_step": PEER_MAX_STEP})
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "simulated_s": sc.settings.duration,
            "derivative_evaluations": None, "steps": None, "status": "ok",
            "t": resp.time, "error": np.asarray(resp.outputs).reshape(-1)}


def _err_vs(ref_t, ref_e, t, e):
    return float(np.max(np.abs(np.interp(ref_t, t, e) - ref_e))) * RAD_TO_MDEG


def builtin_rows(T, quick, physical_wall) -> dict:
    """The built-in scenarios as they are, fast and plain; ``physical`` with
    the continuous Dahl friction too (Eq. 8 is Dahl with i = 1: the whole
    loop compiles to one C++ system)."""
    rows = {}
    for name in ("paper", "physical"):
        for fast in (True, False):
            sc = scenario(name)
            sc.settings.duration = T
            if name == "physical":
                sc.settings.max_wall_seconds = 5.0 if quick else physical_wall
                if not fast:
                    sc.settings.max_wall_seconds /= 2
            rows[f"{name} ({'fast' if fast else 'plain'} path)"] = run_ours(sc, fast)
    for integ, acc in (("runge_kutta3", 1e-7), ("bogacki_shampine3", 1e-5)):
        sc = scenario("physical")
        sc.model = sc.model.with_changes(friction="dahl")
        sc.settings.duration = T
        sc.settings.integrator, sc.settings.accuracy = integ, acc
        sc.settings.max_wall_seconds = 5.0 if quick else physical_wall
        row = run_ours(sc, True)
        row["setting"] = f"{integ} {acc:g}"
        rows[f"physical, Dahl (fast, {integ.split('_')[0]})"] = row
    return rows


def candidates(T, t_eval) -> dict:
    """``{tool: [(setting, run)]}``: every tool at each of its tolerances on
    the paper scenario with Dahl friction (peers only where installed)."""
    def ours_at(integrator, accuracy, fast=True):
        sc = paper_dahl(T)
        sc.settings.integrator, sc.settings.accuracy = integrator, accuracy
        return run_ours(sc, fast)

    out = {"ours: Drake (paper, Dahl)": [
        (f"{i} {acc:g}", lambda i=i, acc=acc: ours_at(i, acc))
        for i, acc in (("runge_kutta3", 1e-7), ("runge_kutta3", 1e-6),
                       ("runge_kutta3", 1e-5), ("runge_kutta5", 1e-6),
                       ("runge_kutta3", 3e-5), ("runge_kutta5", 1e-5),
                       ("bogacki_shampine3", 1e-6), ("bogacki_shampine3", 1e-5),
                       ("bogacki_shampine3", 3e-5))],
        "ours, plain path (paper, Dahl)": [
        ("runge_kutta3 1e-07", lambda: ours_at("runge_kutta3", 1e-7, fast=False))]}
    try:
        import scipy  # noqa: F401
    except ImportError:
        return out
    for method in ("RK45", "LSODA", "Radau"):
        out[f"scipy solve_ivp {method}"] = [
            (f"rtol {r:g}", lambda m=method, r=r: run_scipy(paper_dahl(T), m, r,
                                                           r * 1e-4, t_eval))
            for r in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)]
    try:
        import control  # noqa: F401
    except ImportError:
        print("python-control not installed: its row is skipped")
        return out
    out["python-control nlsys (LSODA)"] = [
        (f"rtol {r:g}", lambda r=r: run_control(paper_dahl(T), r, r * 1e-4, t_eval))
        for r in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)]
    return out


def matched_rows(cands, ref, repeats: int = 1) -> dict:
    """Each tool at the fastest of its tolerances whose error history stays
    within 1e-3 mdeg of the reference ("matched accuracy"); a tool that never
    matches has no row. Each setting's wall time is the best of ``repeats``
    runs (a shared machine's runs vary by tens of per cent)."""
    rows = {}
    for case, tries in cands.items():
        best, tried = None, []
        for label, fn in tries:
            v = fn()
            for _ in range(repeats - 1):
                again = fn()
                if again["wall_s"] < v["wall_s"]:
                    v = again
            v["setting"] = label
            if ref is not None:
                v["max_error_vs_reference_mdeg"] = _err_vs(ref["t"], ref["error"], v["t"],
                                                           v["error"])
            tried.append({"setting": label, "wall_s": v["wall_s"],
                          "max_error_vs_reference_mdeg": v.get("max_error_vs_reference_mdeg")})
            if ref is not None and v["max_error_vs_reference_mdeg"] >= 1e-3:
                continue                  # not matched: not a candidate
            if best is None or v["wall_s"] < best["wall_s"]:
                best = v
        if best is not None:
            best["tried"] = tried
            rows[case] = best
    return rows


def paper_hybrid(duration, default_settings=False):
    """The ``paper`` scenario as built (hybrid friction); error-controlled
    (``runge_kutta3``, steps up to 1 ms) unless ``default_settings``."""
    sc = scenario("paper")
    sc.settings.duration = duration
    sc.settings.max_wall_seconds = 3600.0
    if not default_settings:
        sc.settings.fixed_step, sc.settings.max_step = False, 1e-3
    return sc


def default_label() -> str:
    """The ``paper`` scenario's own settings in words."""
    st = scenario("paper").settings
    return "default: " + (f"{st.integrator} {st.accuracy:g}" if st.error_controlled
                          else f"{st.integrator} fixed {st.max_step:g} s")


def hybrid_rows(T, t_eval) -> dict:
    """The hybrid case (the paper scenario as built: Eq. 8's memory reset at
    each reversal) at matched accuracy: ours on the fast path (the compiled
    loop beside the Python reversal memory) against the flat model under
    ``solve_ivp`` with a terminal event at each reversal and a restart,
    against a tight plain-path reference (runge_kutta3 at 1e-10)."""
    def ours_at(integrator, accuracy, fixed_step=None):
        sc = paper_hybrid(T, default_settings=integrator is None)
        if integrator is not None:          # None: the scenario's default settings
            sc.settings.integrator = integrator
            sc.settings.fixed_step = accuracy is None
            if accuracy is not None:
                sc.settings.accuracy, sc.settings.max_step = accuracy, 1e-3
            else:
                sc.settings.max_step = fixed_step
        return run_ours(sc, True)

    ref_sc = paper_hybrid(T)
    ref_sc.settings.accuracy = 1e-10
    ref = run_ours(ref_sc, False)
    cands = {"hybrid: ours, fast path (paper as built)": [
        (default_label(), lambda: ours_at(None, None))] + [
        (f"{i} fixed {h:g} s", lambda i=i, h=h: ours_at(i, None, h))
        for i, h in (("runge_kutta2", 5e-4), ("runge_kutta3", 2.5e-4), ("runge_kutta5", 1e-3))] + [
        (f"{i} {a:g}", lambda i=i, a=a: ours_at(i, a))
        for i, a in (("runge_kutta3", 1e-5), ("bogacki_shampine3", 3e-5))]}
    try:
        import scipy  # noqa: F401
    except ImportError:
        return matched_rows(cands, ref)
    for method in ("RK45", "LSODA"):
        cands[f"hybrid: scipy solve_ivp {method} + events"] = [
            (f"rtol {r:g}", lambda m=method, r=r: run_scipy_hybrid(paper_hybrid(T), m, r,
                                                                  r * 1e-4, t_eval))
            for r in (1e-3, 1e-4, 1e-5, 1e-6)]
    rows = matched_rows(cands, ref, repeats=3)
    for row in rows.values():
        row["reference_reversals"] = ref["friction_reversals"]
    return rows


def scaling(quick) -> dict:
    """Wall time against the simulated duration and the vibration record's rate."""
    out = {"duration": {}, "vibration_rate_hz": {}}
    for d in ((0.02, 0.05) if quick else (1.0, 10.0, 60.0)):
        sc = scenario("paper")
        sc.settings.duration = d
        out["duration"][str(d)] = run_ours(sc)["wall_s"]
    for fs in ((100.0, 200.0) if quick else (100.0, 200.0, 800.0)):
        sc = scenario("paper")
        sc.settings.duration = 0.05 if quick else 1.0
        sc.vibration.synthetic.sample_rate_hz = fs
        out["vibration_rate_hz"][str(fs)] = run_ours(sc)["wall_s"]
    return out


def report(rows) -> list:
    """Print the table (walls as ratios to ours) and return its rows."""
    ours = rows["ours: Drake (paper, Dahl)"]["wall_s"]
    print(f"{'case':<34} {'wall s':>8} {'sim s':>7} {'RTF':>8} {'evals':>9} {'steps':>8} "
          f"{'/ours':>7} {'err mdeg':>9}  status")
    table = []
    for k, v in rows.items():
        rtf = v["simulated_s"] / v["wall_s"] if v["wall_s"] > 0 else math.inf
        err = v.get("max_error_vs_reference_mdeg")
        ratio = v["wall_s"] / ours
        print(f"{k:<34} {v['wall_s']:8.3f} {v['simulated_s']:7.3f} {rtf:8.3f} "
              f"{v['derivative_evaluations'] or '-':>9} {v['steps'] or '-':>8} {ratio:7.2f} "
              f"{'-' if err is None else f'{err:.2e}':>9}  {v['status']}"
              f"{'  [' + v['setting'] + ']' if v.get('setting') else ''}")
        table.append({"case": k, **{kk: vv for kk, vv in v.items() if kk not in ("t", "error")},
                      "real_time_factor": rtf, "wall_ratio_to_ours": ratio})
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="tiny durations (the test suite checks the benchmark runs)")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--physical-wall", type=float, default=60.0,
                    help="wall budget of the physical scenario, s")
    ap.add_argument("--out", default="bench.json")
    a = ap.parse_args(argv)
    T = 0.05 if a.quick else a.duration
    rows = builtin_rows(T, a.quick, a.physical_wall)
    t_eval = np.arange(0.0, T + 1e-12, scenario("paper").settings.log_period)
    cands = candidates(T, t_eval)
    ref = None
    if "scipy solve_ivp Radau" in cands:
        ref = run_scipy(paper_dahl(T), "Radau", 1e-11, 1e-14, t_eval)
    else:
        print("scipy not installed: the flat-model rows and the accuracy check are skipped")
    rows.update(matched_rows(cands, ref))
    rows.update(hybrid_rows(T, t_eval))
    scale = scaling(a.quick)
    table = report(rows)
    print("scaling, wall s:", json.dumps(scale))
    write_json(a.out, {"duration_s": T, "rows": table, "scaling_wall_s": scale,
                   "accuracy_reference": "scipy Radau rtol 1e-11 atol 1e-14"})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

