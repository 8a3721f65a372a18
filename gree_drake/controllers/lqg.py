"""A sampled LQG controller: a Kalman predictor, a state-feedback gain and the drive limit, at a fixed rate.

At each sample ``t_k = k h`` it reads ``y_k = [accelerometer_voltage,
encoder_angle]`` and, on its design model ``z[k+1] = A z[k] + B c[k]`` whose
last element is the command the drive applies over ``[t_k, t_k+1)``::

    f_k = q_k + M (y_k - C q_k)                  (the filtered estimate)
    c_k = sat(-K f_k, voltage_limit)              (the command, computed now)
    q_k+1 = A f_k + B c_k                         (the prediction)
    r_k+1 = last element of q_k                   (applied one sample later)

``voltage_command`` is ``r``: the command computed at ``t_k`` reaches the drive
at ``t_k+1``, one sample of computation delay, held over the sample (a
zero-order hold). The estimator is fed the saturated command it actually
sent, so its disturbance estimate (the integral action) does not wind up on
the drive limit: observer-based anti-windup.

.. pydrake_system::

    name: SampledLqg
    input_ports:
    - accelerometer_voltage
    - encoder_angle
    output_ports:
    - voltage_command
    - estimate

``estimate`` is ``q`` (the design model's predicted state, layout
``SampledLqg.state_names``). The design is
:func:`gree_drake.analysis.sampled.design_lqg`; this module only realizes it.
Built from Drake's C++ primitives (a discrete ``LinearSystem``, a
``MatrixGain`` and a ``Saturation``), so it costs no Python per sample.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, MatrixGain, Multiplexer, Saturation

from ..validation import POSITIVE, POSITIVE_OR_INF, check_value


@dataclass(frozen=True)
class SampledLqg:
    """A sampled LQG design (see the module docstring): ``period`` s; ``A``,
    ``B``, ``C`` the design model (M states, the last the applied command);
    ``M`` the filter's measurement-update gain (M x 2), ``K`` the gain (1 x M),
    ``voltage_limit`` V; ``state_names`` the layout; ``description`` one line."""

    period: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    M: np.ndarray
    K: np.ndarray
    voltage_limit: float
    state_names: tuple
    description: str = ""

    def validate(self) -> None:
        check_value("period", self.period, POSITIVE)
        check_value("voltage_limit", self.voltage_limit, POSITIVE_OR_INF)
        m = self.A.shape[0]
        for name, shape in (("A", (m, m)), ("B", (m, 1)), ("C", (2, m)), ("M", (m, 2)),
                            ("K", (1, m))):
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"{name}: shape {got}, needs {shape}")
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name}: must be finite")
        if len(self.state_names) != m:
            raise ValueError(f"state_names: {len(self.state_names)} names for {m} states")

    @property
    def sample_hz(self) -> float:
        return 1.0 / self.period

    def update_matrices(self):
        """The realization's discrete ``LinearSystem``: state ``[q, r]``, input
        ``[y (2), c (1)]``; and the gain ``raw = G [q, r, y]`` before the limit."""
        m = self.A.shape[0]
        I_MC = np.eye(m) - self.M @ self.C
        Ad = np.zeros((m + 1, m + 1))
        Ad[:m, :m] = self.A @ I_MC
        Ad[m, m - 1] = 1.0                                   # r+ = the applied command
        Bd = np.zeros((m + 1, 3))
        Bd[:m, :2] = self.A @ self.M
        Bd[:m, 2:] = self.B
        G = np.hstack([-self.K @ I_MC, np.zeros((1, 1)), -self.K @ self.M])
        return Ad, Bd, G


def sampled_lqg_system(design: SampledLqg, name: str = "SampledLqg"):
    """The Drake Diagram realizing ``design`` (ports: the module docstring)."""
    design.validate()
    Ad, Bd, G = design.update_matrices()
    m = design.A.shape[0]
    b = DiagramBuilder()
    y = b.AddNamedSystem("measurements", Multiplexer([1, 1]))
    core = b.AddNamedSystem("estimator", LinearSystem(
        Ad, Bd, np.eye(m + 1), np.zeros((m + 1, 3)), time_period=design.period))
    state_and_y = b.AddNamedSystem("state_and_measurements", Multiplexer([m + 1, 2]))
    gain = b.AddNamedSystem("gain", MatrixGain(G))
    limit = design.voltage_limit if math.isfinite(design.voltage_limit) else 1e300
    sat = b.AddNamedSystem("drive_limit", Saturation([-limit], [limit]))
    into_core = b.AddNamedSystem("measurements_and_command", Multiplexer([2, 1]))
    b.Connect(core.get_output_port(), state_and_y.get_input_port(0))
    b.Connect(y.get_output_port(), state_and_y.get_input_port(1))
    b.Connect(state_and_y.get_output_port(), gain.get_input_port())
    b.Connect(gain.get_output_port(), sat.get_input_port())
    b.Connect(y.get_output_port(), into_core.get_input_port(0))
    b.Connect(sat.get_output_port(), into_core.get_input_port(1))
    b.Connect(into_core.get_output_port(), core.get_input_port())
    select_r = np.zeros((1, m + 1))
    select_r[0, m] = 1.0
    select_q = np.hstack([np.eye(m), np.zeros((m, 1))])
    r = b.AddNamedSystem("command_register", MatrixGain(select_r))
    q = b.AddNamedSystem("prediction", MatrixGain(select_q))
    b.Connect(core.get_output_port(), r.get_input_port())
    b.Connect(core.get_output_port(), q.get_input_port())
    b.ExportInput(y.get_input_port(0), "accelerometer_voltage")
    b.ExportInput(y.get_input_port(1), "encoder_angle")
    b.ExportOutput(r.get_output_port(), "voltage_command")
    b.ExportOutput(q.get_output_port(), "estimate")
    d = b.Build()
    d.set_name(name)
    return d
