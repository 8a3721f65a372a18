"""What watches a run: the simulator's monitor (finiteness, the error and current
bounds, the wall budget, drive chatter), on a user's own simulator too
(:func:`attach_monitor`), and the progress bar."""
from __future__ import annotations

import _thread
import math
import sys
import signal
import threading
import time
from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import EventStatus

from .settings import SimulationSettings


#: The monitor checks output bounds and wall time every this many steps.
MONITOR_STRIDE = 8


class Failure(NamedTuple):
    """Why a run stopped: its ``status`` (the summary's: ``"diverged"``,
    ``"saturated"``, ``"wall_budget"`` or ``"interrupted"``) and a message.

    Attributes
    ----------
    status : str
        The summary's status.
    message : str
        What happened, and when.
    """

    status: str
    message: str

    def __str__(self) -> str:
        return self.message


class Monitor:
    """A Drake simulator monitor for a GREE subsystem ``gree`` of ``diagram``.

    Called at every step (``settings.monitor: step``, and
    :func:`attach_monitor`) or between pieces of the run
    (``settings.monitor: periodic``, :meth:`check`: no Python on the per-step
    path). Every call: the state finite. Every :data:`MONITOR_STRIDE`-th
    per-step call (a port evaluation costs about as much as a step of the
    compiled loop; a runaway grows over many steps), and at every periodic
    check: ``elevation_error`` within
    ``settings.error_bound``, ``motor_current`` within
    ``settings.current_bound`` and the wall clock since ``wall0`` within
    ``settings.max_wall_seconds``; and, with a finite ``voltage_limit`` (V),
    whether the drive sat at the limit for over 90 % of the last
    ``settings.saturation_window`` s while the steps (one call a step) came
    faster than ``settings.saturation_step_rate`` per simulated second: a
    loop chattering at its limit (checked at every check in the window). A
    failure returns ``EventStatus.Failed`` with the reason, which stops the
    simulator (per step), or the reason (periodic).

    Parameters
    ----------
    diagram : Diagram
        The simulated diagram.
    gree : System
        Its GREE subsystem.
    settings : SimulationSettings
        Bounds, wall budget, saturation window.
    wall0 : float
        ``time.perf_counter()`` at the start of the run, s.
    progress : callable, optional
        Called with the simulated time at each check.
    voltage_limit : float
        The drive's limit, V (inf: no chatter check).
    log : tuple, optional
        ``(VectorLogSink, {"elevation_error": row, "motor_current": row})``:
        the periodic check also scans the rows logged since the last one.
    """

    SATURATED = "drive chatters at its voltage limit"
    INTERRUPTED = "interrupted (Ctrl-C or SIGTERM)"

    def __init__(self, diagram, gree, settings: SimulationSettings, wall0: float,
                 progress=None, voltage_limit: float = math.inf, log=None):
        self.diagram, self.gree, self.st, self.wall0 = diagram, gree, settings, wall0
        #: ``(VectorLogSink, {name: row})``: the periodic check scans the rows
        #: logged since the last one, so a spike between checks is caught.
        self.log, self._scanned = log, 0
        # name -> (subsystem, its output port, element): what the checks read
        self.probes = getattr(gree, "probes", None) or {
            name: (gree, gree.GetOutputPort(name), 0)
            for name in ("elevation_error", "motor_current", "motor_voltage")}
        self.limit = voltage_limit
        self.progress, self.calls = progress, 0
        self.window = None                    # (t0, calls0, samples, saturated)
        #: What the per-step monitor stopped the run for (a :class:`Failure`).
        self.failure = None

    def __call__(self, root_context):
        """The per-step monitor (``Simulator.set_monitor``); what it stopped
        the run for stays in :attr:`failure`."""
        failure = self._finite(root_context)
        self.calls += 1
        if failure is None and not (self.calls - 1) % MONITOR_STRIDE:
            failure = self._bounds(root_context)
        if failure is None:
            return EventStatus.Succeeded()
        self.failure = failure
        return EventStatus.Failed(self.diagram, failure.message)

    def check(self, root_context, steps: int) -> Failure | None:
        """The periodic monitor: every check at once, ``steps`` the
        integrator's steps so far (for the chatter's step rate). Returns the
        :class:`Failure`, or None."""
        self.calls = steps
        if time.monotonic() - self.wall0 > self.st.max_wall_seconds:
            return Failure("wall_budget", f"wall-clock budget of {self.st.max_wall_seconds:g}"
                           f" s exceeded at t = {root_context.get_time():.6g} s")
        return (self._finite(root_context) or self._logged_bounds(root_context)
                or self._bounds(root_context))

    def _logged_bounds(self, root_context) -> Failure | None:
        """The bounds on every row logged since the last check (a view of the
        log, no copy): the first row past a bound, or None."""
        if self.log is None:
            return None
        sink, rows = self.log
        log = sink.FindLog(root_context)
        data, t = log.data()[:, self._scanned:], log.sample_times()[self._scanned:]
        self._scanned = log.num_samples()
        for name, bound, unit in (("elevation_error", self.st.error_bound, "rad"),
                                  ("motor_current", self.st.current_bound, "A")):
            past = ~(np.abs(data[rows[name]]) <= bound)
            if np.any(past):
                k = int(np.argmax(past))
                return Failure("diverged", f"{name.replace('_', ' ')} {data[rows[name], k]:.4g}"
                               f" {unit} exceeds the bound {bound:g} {unit} at t = "
                               f"{t[k]:.6g} s (logged)")
        return None

    def _finite(self, root_context):
        t = root_context.get_time()
        if self.progress is not None:
            self.progress.update(t)
        x = root_context.get_continuous_state_vector().CopyToVector()
        peak = float(np.max(np.abs(x), initial=0.0))   # (no BLAS call: its threads spin)
        if not peak < 1e154:                   # NaN, inf, or past 1e154: diverged
            return Failure("diverged", f"non-finite state at t = {t:.6g} s")
        return None

    def _bounds(self, root_context):
        t = root_context.get_time()
        st = self.st
        e, i = self._read("elevation_error", root_context), self._read("motor_current", root_context)
        if not (abs(e) <= st.error_bound):
            return Failure("diverged", f"elevation error {e:.4g} rad exceeds the bound "
                           f"{st.error_bound:g} rad at t = {t:.6g} s")
        if not (abs(i) <= st.current_bound):
            return Failure("diverged", f"motor current {i:.4g} A exceeds the bound "
                           f"{st.current_bound:g} A at t = {t:.6g} s")
        if time.monotonic() - self.wall0 > st.max_wall_seconds:
            return Failure("wall_budget", f"wall-clock budget of {st.max_wall_seconds:g} s "
                           f"exceeded at t = {t:.6g} s")
        if math.isfinite(self.limit):
            return self._check_saturation(t, abs(self._read("motor_voltage", root_context)))
        return None

    def _read(self, name, root_context) -> float:
        system, port, k = self.probes[name]
        return port.Eval(system.GetMyContextFromRoot(root_context))[k]

    def _check_saturation(self, t, v):
        if self.window is None:
            self.window = (t, self.calls, 0, 0)
        t0, calls0, samples, saturated = self.window
        samples, saturated = samples + 1, saturated + (v >= self.limit * (1 - 1e-9))
        self.window = (t0, calls0, samples, saturated)
        span = t - t0
        if span < self.st.saturation_window:
            return None
        self.window = None
        rate = (self.calls - calls0) / span
        if saturated > 0.9 * samples and rate > self.st.saturation_step_rate:
            return Failure("saturated",
                f"the {self.SATURATED} of +/-{self.limit:g} V: at the limit in "
                f"{100 * saturated / samples:.1f} % of the {span * 1e3:.3g} ms to "
                f"t = {t:.6g} s, with {rate:.3g} integrator steps per simulated "
                "second there (the loop demands more than the drive gives, and the "
                "integrator crawls through the chattering corner); what was "
                "simulated up to here is kept")
        return None

    def close(self):
        if self.progress is not None:
            self.progress.close()


class Watchdog:
    """The wall budget where the monitor cannot reach: a timer thread that,
    ``grace`` past ``limit_s`` s, interrupts the main thread (at its next
    Python instruction: a Python block, witness or monitor inside the step),
    for a step that never ends, and again each second until the step gives way
    (an interrupt that lands in code that swallows it is not the last). A
    context manager; :attr:`fired` says whether it did. Armed in the main
    thread only (a worker's thread is not interrupted).

    Parameters
    ----------
    limit_s : float
        The wall budget, s.
    """

    def __init__(self, limit_s: float):
        self.limit_s = float(limit_s)
        self.after_s = 1.2 * self.limit_s + 1.0
        self.fired = False
        self._timer = None
        self._closed = False

    def _fire(self):
        if self._closed:
            return
        self.fired = True
        _thread.interrupt_main()
        # an interrupt can be lost (it lands in code that swallows it): repeat
        # it each second until the step gives way
        self._start(1.0)

    def _start(self, after_s: float):
        self._timer = threading.Timer(after_s, self._fire)
        self._timer.daemon = True
        self._timer.start()

    def __enter__(self):
        self._saved = None
        if threading.current_thread() is threading.main_thread() and math.isfinite(
                self.after_s):
            # interrupt_main does nothing where SIGINT is not Python's (a process
            # started in the background has it ignored): Python's while armed
            if signal.getsignal(signal.SIGINT) in (signal.SIG_IGN, signal.SIG_DFL, None):
                self._saved = signal.signal(signal.SIGINT, signal.default_int_handler)
            self._start(self.after_s)
        return self

    def __exit__(self, *exc):
        self._closed = True
        if self._timer is not None:
            self._timer.cancel()
        if self._saved is not None:
            signal.signal(signal.SIGINT, self._saved)
        return False

    def failure(self, t: float) -> Failure:
        """The run's :class:`Failure` once fired, at simulated time ``t`` s."""
        return Failure("wall_budget", f"wall-clock budget of {self.limit_s:g} s exceeded "
                                      f"inside one step (stopped {self.after_s:.3g} s in, at "
                                      f"t = {t:.6g} s)")


def attach_monitor(simulator, gree, settings: SimulationSettings | None = None,
                   voltage_limit: float = float("inf")) -> "Monitor":
    """Put :class:`Monitor` on a user's ``simulator``, watching the GREE
    subsystem ``gree`` of its diagram with ``settings``' bounds and wall
    budget (the wall clock starts now). A run it stops raises ``RuntimeError``
    from ``AdvanceTo`` with the reason; the logs up to there stay in the
    context. Returns the monitor.

    Parameters
    ----------
    simulator : Simulator
        The user's simulator.
    gree : System
        The GREE subsystem of its diagram.
    settings : SimulationSettings, optional
        The bounds and the wall budget.
    voltage_limit : float
        The drive's limit, V (inf: no chatter check).

    Returns
    -------
    Monitor
        The monitor set on ``simulator``.
    """
    st = SimulationSettings() if settings is None else settings
    st.validate()
    monitor = Monitor(simulator.get_system(), gree, st, time.monotonic(),
                      voltage_limit=voltage_limit)
    simulator.set_monitor(monitor)
    return monitor


class ProgressBar:
    """A one-line progress bar on stderr, shown once a run takes 2 s.

    Parameters
    ----------
    duration : float
        The run's simulated length, s.
    wall0 : float
        ``time.monotonic()`` at its start, s.
    """

    def __init__(self, duration, wall0):
        self.duration, self.wall0, self.last, self.shown = duration, wall0, 0.0, False

    def update(self, t):
        now = time.monotonic()
        if now - self.wall0 < 2.0 or now - self.last < 0.2:
            return
        self.last, self.shown = now, True
        frac = min(max(float(t) / self.duration, 0.0), 1.0)
        n = int(30 * frac)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  "
                         f"t = {float(t):.3f} s  wall {now - self.wall0:.0f} s")
        sys.stderr.flush()

    def close(self):
        if self.shown:
            sys.stderr.write("\n")
