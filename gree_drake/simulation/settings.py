"""What a closed-loop run is told (integration settings) and what it gives back."""
from __future__ import annotations

import html
from dataclasses import dataclass, field

import numpy as np

from ..validation import POSITIVE, POSITIVE_OR_INF, check_value, check_value_within

#: Logged diagram outputs and their CSV column names: the signal's name and
#: its SI unit.
LOGGED = (("encoder_angle", "encoder_angle_rad"),
          ("elevation_error", "elevation_error_rad"),
          ("motor_voltage", "motor_voltage_V"),
          ("motor_current", "motor_current_A"),
          ("accelerometer_voltage", "accelerometer_voltage_V"),
          ("friction_torque", "friction_torque_Nm"),
          ("readout", "readout_rad"))

#: The loosest accuracy accepted: past it an error-controlled scheme's
#: results stop meaning anything for a mdeg-level instrument (the paper
#: scenario's error is already 4e-3 mdeg off a tight reference at 1e-4).
MAX_ACCURACY = 1e-3
#: The tightest accuracy, past double precision's reach (1e-300 ended in exit 3).
MIN_ACCURACY = 1e-14
#: The longest simulated time between the periodic monitor's checks, s.
MAX_MONITOR_PERIOD = 10.0
#: The most fixed steps a run may take (a step so small the run never ends;
#: the longest run, MAX_DURATION, at a 0.1 ms step).
MAX_FIXED_STEPS = 1e10
#: The fewest rows a run logs: the summary's figures are the log's.
MIN_LOG_ROWS = 10
#: The longest run, s (11.6 days).
MAX_DURATION = 1e6

#: Bytes the loggers hold per logged row (12 values and 9 sample times, at
#: 8 bytes, twice over while a log grows); ``settings.max_log_bytes`` bounds it.
LOG_BYTES_PER_ROW = 2 * 8 * 21

#: How a run is monitored (``settings.monitor``).
#: The executions a run offers (:class:`gree_drake.diagram.options.Execution`'s
#: ``compiled`` keeps the hybrid memory as a Python witness: embed it instead).
RUN_EXECUTIONS = ("monolithic", "python")
MONITORS = ("periodic", "step")

#: Drake schemes without error control: they run at ``max_step``.
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")


@dataclass
class SimulationSettings:
    """How to integrate.

    ``duration`` simulated s; ``integrator`` a Drake scheme name
    (``GetIntegrationSchemes()``); ``accuracy`` the target accuracy of an
    error-controlled scheme (the default 1e-7 resolves the paper scenario's
    error to better than 1e-3 mdeg, ``tests/test_scenarios.py``);
    ``event_accuracy`` the Context accuracy Drake isolates witness events
    (friction reversals) with: a window of ``0.01 x event_accuracy`` s (1 us
    by default; with it the hybrid and continuous friction models agree
    within 1e-6 Tc in the closed loop, ``tests/test_simulate.py``);
    ``max_step`` s (the step of a fixed-step scheme); ``log_period`` s;
    ``error_bound`` rad, the elevation error past which the run is stopped as
    diverged; ``current_bound`` A, the motor current likewise (a runaway loop
    shows there first); ``max_wall_seconds`` s; ``saturation_window`` s and
    ``saturation_step_rate`` steps per simulated s: a run whose drive sits at
    its voltage limit for over 90 % of a window while the integrator needs
    more steps per simulated second than that (a saturated loop chattering at
    the limit: it would crawl to the wall budget) is stopped there, status
    ``"saturated"`` (``saturation_step_rate: .inf`` never stops);
    ``max_log_bytes``: a run whose logs would need more memory than this
    (``duration / log_period`` rows) is refused before it starts; ``execution``:
    the diagram's ``execution`` (:class:`gree_drake.diagram.options.Execution`),
    ``"monolithic"`` (the default: the blocks compiled to Drake C++ primitives,
    :mod:`gree_drake.diagram.compile`; with continuous friction the whole loop
    is one C++ system) or ``"python"`` (the Python blocks); the same
    trajectories to 1e-9 rad over one step sequence (``tests/test_fast.py``);
    ``monitor``: ``"periodic"`` (default) checks the run between pieces of
    ``monitor_period`` simulated s (halved saturation windows, with a drive
    limit), so no Python runs on the per-step path; ``"step"`` checks at every
    integrator step (finiteness every step, the rest every
    :data:`~gree_drake.simulation.monitor.MONITOR_STRIDE`); ``sensor_substeps``:
    with a sampled controller, the one-body rotor at full fidelity and no
    compensation, realize the accelerometer as a discrete system exact for a
    tilt linear over each of this many sub-periods of the controller's
    sample (:func:`gree_drake.diagram.flat.sampled_sensor`), which takes
    its 2 kHz double pole out of the integrated state (0, the default: the
    accelerometer integrated with the rest); ``fixed_step``: run an
    error-controlled scheme (``runge_kutta3``, ...) at ``max_step`` without
    error control (the schemes of :data:`FIXED_STEP_SCHEMES` always are).

    Attributes
    ----------
    duration : float
        Simulated s.
    accuracy : float
        Target accuracy of an error-controlled scheme.
    integrator : str
        Drake scheme name.
    event_accuracy : float
        Context accuracy for witness isolation.
    max_step : float
        s (the step of a fixed-step run).
    log_period : float
        s.
    error_bound : float
        rad.
    current_bound : float
        A.
    max_wall_seconds : float
        s.
    saturation_window : float
        s.
    saturation_step_rate : float
        Steps per simulated s.
    max_log_bytes : float
        bytes.
    execution : {'monolithic', 'python'}
        The blocks compiled, or as Python.
    monitor : {'periodic', 'step'}
        How the run is checked.
    monitor_period : float
        Simulated s between periodic checks.
    sensor_substeps : int
        Sub-periods of a sampled sensor (0: integrated).
    fixed_step : bool
        Run an error-controlled scheme at ``max_step``.
    """

    duration: float = 3.0
    accuracy: float = 1e-7
    integrator: str = "runge_kutta3"
    event_accuracy: float = 1e-4
    max_step: float = 1e-3
    log_period: float = 1e-3
    error_bound: float = 0.1
    current_bound: float = 100.0
    max_wall_seconds: float = 600.0
    saturation_window: float = 2e-3
    saturation_step_rate: float = field(default=1e6, metadata={"rule": POSITIVE_OR_INF})
    max_log_bytes: float = 8e9
    execution: str = "monolithic"
    monitor: str = "periodic"
    monitor_period: float = 0.02
    sensor_substeps: int = 0
    fixed_step: bool = False

    def validate(self) -> None:
        from pydrake.systems.analysis import GetIntegrationSchemes
        if self.integrator not in GetIntegrationSchemes():
            raise ValueError(f"settings.integrator: unknown scheme {self.integrator!r} "
                             f"(one of {', '.join(GetIntegrationSchemes())})")
        for name in ("duration", "accuracy", "event_accuracy", "max_step",
                     "current_bound", "log_period", "error_bound", "max_wall_seconds",
                     "saturation_window"):
            check_value(f"settings.{name}", getattr(self, name), POSITIVE)
        check_value("settings.saturation_step_rate", self.saturation_step_rate,
                    POSITIVE_OR_INF)
        check_value("settings.monitor_period", self.monitor_period, POSITIVE)
        check_value_within("settings.duration", self.duration, POSITIVE, 0.0, MAX_DURATION,
                           "s")
        if not isinstance(self.fixed_step, bool):
            raise ValueError(f"settings.fixed_step: must be true or false (got "
                             f"{self.fixed_step!r})")
        if (isinstance(self.sensor_substeps, bool) or not isinstance(self.sensor_substeps, int)
                or not 0 <= self.sensor_substeps <= 64):
            raise ValueError("settings.sensor_substeps: must be an integer from 0 to 64 "
                             f"(got {self.sensor_substeps!r})")
        if self.execution not in RUN_EXECUTIONS:
            raise ValueError(f"settings.execution: unknown {self.execution!r} (one of "
                             f"{', '.join(RUN_EXECUTIONS)}: the blocks compiled to C++, or the "
                             "Python blocks)")
        if self.monitor not in MONITORS:
            raise ValueError(f"settings.monitor: unknown {self.monitor!r} "
                             f"(one of {', '.join(MONITORS)})")
        check_value("settings.max_log_bytes", self.max_log_bytes, POSITIVE)
        for name in ("accuracy", "event_accuracy"):
            if getattr(self, name) < MIN_ACCURACY:
                raise ValueError(f"settings.{name}: must be >= {MIN_ACCURACY:g} (got "
                                 f"{getattr(self, name):g}): tighter than double precision "
                                 "reaches")
        if self.monitor_period > MAX_MONITOR_PERIOD:
            raise ValueError(f"settings.monitor_period: must be <= {MAX_MONITOR_PERIOD:g} s "
                             f"(got {self.monitor_period:g}): the monitor's checks would wait "
                             "for the run's end")
        if not self.error_controlled and self.duration / self.max_step > MAX_FIXED_STEPS:
            raise ValueError(f"settings.max_step: {self.max_step:g} s fixed steps over "
                             f"{self.duration:g} s are {self.duration / self.max_step:.3g} steps, "
                             f"over the {MAX_FIXED_STEPS:g} a run may take")
        if self.accuracy > MAX_ACCURACY:
            raise ValueError(f"settings.accuracy: must be <= {MAX_ACCURACY:g} (got "
                             f"{self.accuracy:g}); looser results mean nothing at mdeg")
        if self.log_period * MIN_LOG_ROWS > self.duration * (1 + 1e-9):
            raise ValueError(f"settings.log_period: must be <= settings.duration / "
                             f"{MIN_LOG_ROWS} ({self.duration / MIN_LOG_ROWS:g} s) (got "
                             f"{self.log_period:g} s): the summary's peaks and rms are of "
                             f"the logged rows, and fewer than {MIN_LOG_ROWS} miss the peak")
        rows = self.duration / self.log_period
        if rows * LOG_BYTES_PER_ROW > self.max_log_bytes:
            raise ValueError(
                f"settings.duration: {self.duration:g} s logged every {self.log_period:g} s "
                f"is {rows:.3g} rows, about {rows * LOG_BYTES_PER_ROW:.3g} bytes of logs, "
                f"past settings.max_log_bytes ({self.max_log_bytes:.3g}): lengthen "
                "settings.log_period or shorten the run")

    def check_period(self, voltage_limit: float = float("inf")) -> float:
        """Simulated s between the periodic monitor's checks: ``monitor_period``,
        at most half the saturation window when the drive has a limit."""
        if voltage_limit != float("inf"):
            return min(self.monitor_period, 0.5 * self.saturation_window)
        return self.monitor_period

    def simulator_config(self):
        """These settings' integration as a Drake ``SimulatorConfig``: apply it
        to a simulator of one's own diagram with ``ApplySimulatorConfig`` to
        integrate an embedded GREE as :func:`~gree_drake.simulation.run.simulate`
        would (``scenario("realistic").settings.simulator_config()`` for the
        GREE as built; build it with ``sensor_substeps=settings.sensor_substeps``).

        Returns
        -------
        pydrake.systems.analysis.SimulatorConfig
        """
        from pydrake.systems.analysis import SimulatorConfig
        self.validate()
        return SimulatorConfig(integration_scheme=self.integrator, max_step_size=self.max_step,
                               accuracy=self.accuracy,
                               use_error_control=self.error_controlled,
                               target_realtime_rate=0.0, publish_every_time_step=False)

    @property
    def error_controlled(self) -> bool:
        return self.integrator not in FIXED_STEP_SCHEMES and not self.fixed_step

    @classmethod
    def for_model(cls, options=None, controller=None, **changes) -> "SimulationSettings":
        """The integration ``benchmarks/accuracy.py`` chose for a model like
        ``options`` (ModelOptions) closed by ``controller`` (a realized
        controller, a design or None), the other fields at their defaults
        and ``changes`` applied: what :func:`~gree_drake.simulation.run.simulate`
        runs when given no settings. The cheapest setting within 1 % (rms,
        peak) or 1e-3 mdeg of a tight reference:

        - a sampled controller with the sensor it can sample (one-body rotor,
          full fidelity, no compensation): ``runge_kutta2``, one step a
          sample, the accelerometer sampled exactly (``sensor_substeps=1``;
          ``realistic``'s setting);
        - the report's PID on the reduced model (Fig. 10):
          ``bogacki_shampine3`` at accuracy 1e-5 (``paper``'s);
        - any other loop: ``radau3`` at accuracy 1e-4 (the full model's poles
          out to ~7e4 rad/s hold an explicit scheme to ~28,000 steps a
          simulated second; the row of ``simulate()``'s own defaults).

        Parameters
        ----------
        options : ModelOptions, optional
            The model (default ``ModelOptions()``).
        controller : optional
            The controller: a System, a design with a ``period`` (a sampled
            LQG) or None (continuous).
        **changes
            Any field, overriding the choice.

        Returns
        -------
        SimulationSettings
        """
        from ..diagram.options import resolve_options
        opts = resolve_options(options)
        period = _sample_period(controller)
        samples_sensor = (opts.bodies, opts.fidelity, opts.compensation) == (
            "one_body", "full", "none")
        if period is not None and samples_sensor:
            chosen = dict(integrator="runge_kutta2", max_step=period, sensor_substeps=1)
        elif opts.fidelity == "reduced" and getattr(controller, "kind", None) == "pid":
            chosen = dict(integrator="bogacki_shampine3", accuracy=1e-5)
        else:
            chosen = dict(integrator="radau3", accuracy=1e-4)
        return cls(**{**chosen, **changes})


def _sample_period(controller) -> float | None:
    """A sampled controller's period, s (None: continuous or none)."""
    if controller is None:
        return None
    period = getattr(controller, "period", None)
    if isinstance(period, float):
        return period
    if hasattr(controller, "num_discrete_state_groups") and \
            controller.num_discrete_state_groups() > 0:
        attr = controller.GetUniquePeriodicDiscreteUpdateAttribute()
        return attr.period_sec() if attr is not None else None
    return None


#: What a result's short repr and table show first: (summary key, label, unit).
RESULT_FIGURES = (("status", "status", ""), ("simulated_s", "simulated", "s"),
                  ("peak_error_mdeg", "peak error", "mdeg"),
                  ("rms_error_mdeg", "rms error", "mdeg"),
                  ("readout_error_rms_mdeg", "readout error rms", "mdeg"),
                  ("peak_motor_voltage_V", "peak motor voltage", "V"),
                  ("friction_reversals", "friction reversals", ""),
                  ("wall_time_s", "wall time", "s"))


@dataclass(repr=False)
class SimulationResult:
    """Logged signals (SI) and summary figures of one run.

    Attributes
    ----------
    t : ndarray
        Log times, s.
    eps : ndarray
        The elevation input eps at those times, rad.
    signals : dict
        Each logged output (:data:`LOGGED`'s ports and the vibration), SI.
    summary : dict
        The run's figures (what ``summary.json`` holds).
    """

    t: np.ndarray
    eps: np.ndarray
    signals: dict
    summary: dict = field(default_factory=dict)

    def to_pandas(self):
        """The logs as a pandas ``DataFrame``: one row a log time (the index,
        ``time``, s), a column for ``eps`` and for each signal by its name
        (SI). Needs pandas.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd
        return pd.DataFrame({"eps": self.eps, **self.signals},
                            index=pd.Index(self.t, name="time"))

    def plot(self, axes=None, *, ax=None):
        """The disturbance and the elevation error (the report's Fig. 13
        style); ``axes`` (or ``ax``): two Axes to draw on. Returns the Figure."""
        from ..figures import axes_given
        from .response_plot import response_figure      # matplotlib on first use
        return response_figure(self, axes_given(axes, ax))

    def _figures(self):
        s = self.summary
        return [(label, s[key], unit) for key, label, unit in RESULT_FIGURES if key in s]

    def __repr__(self) -> str:
        head = ", ".join(f"{label}={_fmt(v)}{' ' + unit if unit else ''}"
                         for label, v, unit in self._figures()[:5])
        return (f"<SimulationResult {self.summary.get('scenario', '')!s}: {len(self.t)} rows, "
                f"{len(self.signals)} signals; {head}>")

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><td>{html.escape(label)}</td><td>{html.escape(_fmt(v))}</td>"
                       f"<td>{unit}</td></tr>" for label, v, unit in self._figures())
        return (f"<b>SimulationResult</b> {html.escape(str(self.summary.get('scenario', '')))}"
                f": {len(self.t)} rows of {len(self.signals)} signals"
                f"<table>{rows}</table>")


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


class SimulationDivergedError(RuntimeError):
    """The closed loop left its bounds, produced a non-finite state, or ran
    past its wall-clock budget, or chattered at its drive limit. ``result``
    holds what was simulated until then; ``reason`` is ``"diverged"``,
    ``"wall_budget"``, ``"saturated"`` or ``"interrupted"`` (Ctrl-C).

    Parameters
    ----------
    message : str
        What stopped the run.
    result : SimulationResult, optional
        What was simulated until then.
    reason : {'diverged', 'wall_budget', 'saturated', 'interrupted'}
        Why it stopped.
    """

    def __init__(self, message, result=None, reason="diverged"):
        super().__init__(message)
        self.result = result
        self.reason = reason
