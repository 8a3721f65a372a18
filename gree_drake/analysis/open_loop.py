"""The GREE's open-loop plant as a linear model with named channels, from Drake's linearization.

:func:`plant_model` linearizes the Fig. 7 blocks with the loop open at the
motor (``build_gree_diagram(break_loop=True)``) and keeps the plant's states
(the report's controller, still in that diagram, is dropped):

    x' = A x + B_u u + B_eps [eps, eps', eps''] + B_vib [x0v'', y0v'']
             + B_noise n + B_torque tau_d
    [accelerometer_voltage, encoder_angle, elevation_error]
       = C x + D_eps [eps, eps', eps'']

``u`` is the drive voltage (V), ``n`` the sensor's tilt noise (rad, added
before its filter), ``tau_d`` a torque on the rotor (N m: friction not in
the model, for instance). The state is the blocks' (``states``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from ..diagram.build import ModelOptions, build_gree_diagram
from ..diagram.elevation import stacked_elevation
from ..diagram.options import as_built, resolve_options
from ..params import GreeParams, resolve_params
from ..statespace import StateSpace, signal_names
from .linear import LinearModel, drake_linearize, operating_context

#: The measured and performance outputs of :func:`plant_model`, in order.
PLANT_OUTPUTS = ("accelerometer_voltage", "encoder_angle", "elevation_error")


@dataclass(frozen=True, eq=False, repr=False)
class PlantModel(StateSpace):
    """The linear open-loop GREE (see the module docstring); SI units: a
    :class:`~gree_drake.statespace.StateSpace` whose inputs are the drive
    voltage ``motor_voltage_command`` (V), the elevation ``elevation[0..2]``
    (``[eps, eps', eps'']``), the base vibration ``base_vibration[0..1]``
    (m/s^2), the sensor noise ``sensor_noise`` (rad) and a torque on the
    rotor ``torque`` (N m), whose outputs are :data:`PLANT_OUTPUTS` and whose
    states are the blocks' (``block.state``).

    ``B_u``, ``B_eps``, ``B_vib``, ``B_noise``, ``B_torque`` are ``B``'s
    columns of each input, ``D_eps`` ``D``'s of the elevation (the only
    feedthrough).

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    params : GreeParams
        What it was built with.
    options : ModelOptions
        How it was modelled.
    """

    params: GreeParams = None
    options: ModelOptions = None

    def columns(self, port: str) -> list:
        """The input indices of ``port``'s signals (``port`` or ``port[k]``)."""
        return [k for k, s in enumerate(self.inputs) if s == port or s.startswith(port + "[")]

    B_u = property(lambda self: self.B[:, self.columns("motor_voltage_command")])
    B_eps = property(lambda self: self.B[:, self.columns("elevation")])
    B_vib = property(lambda self: self.B[:, self.columns("base_vibration")])
    B_noise = property(lambda self: self.B[:, self.columns("sensor_noise")])
    B_torque = property(lambda self: self.B[:, self.columns("torque")])
    D_eps = property(lambda self: self.D[:, self.columns("elevation")])

    def residualized(self) -> dict:
        """The plant with the accelerometer's states residualized (their
        derivatives set to zero: the sensor as its static gain, exact at DC):
        ``A``, ``B_u``, ``B_eps``, ``B_vib``, ``B_noise``, ``B_torque`` on the
        slow states ``names`` (indices ``slow``), and the accelerometer voltage
        ``C_v x + D_v_eps eps + D_v_vib vib + D_v_noise n + D_v_torque tau``."""
        fast = [k for k, s in enumerate(self.states) if s.startswith("accelerometer.")]
        slow = [k for k in range(self.nstates) if k not in fast]
        Aff_inv = np.linalg.inv(self.A[np.ix_(fast, fast)])
        Asf = self.A[np.ix_(slow, fast)]
        cv = self.output_row("accelerometer_voltage")
        out = {"slow": slow, "names": tuple(self.states[k] for k in slow),
               "A": self.A[np.ix_(slow, slow)] - Asf @ Aff_inv @ self.A[np.ix_(fast, slow)]}
        # x_fast = -Aff^-1 (Afs x + B_fast u): the voltage and the slow states' share
        x_f = -Aff_inv @ self.A[np.ix_(fast, slow)]
        out["C_v"] = (cv[slow] + cv[fast] @ x_f)[None, :]
        for key, Bm in (("u", self.B_u), ("eps", self.B_eps), ("vib", self.B_vib),
                        ("noise", self.B_noise), ("torque", self.B_torque)):
            bf = -Aff_inv @ Bm[fast]
            out[f"B_{key}"] = Bm[slow] + Asf @ bf
            out[f"D_v_{key}"] = (cv[fast] @ bf)[None, :]
        if np.any(out["D_v_u"]):
            raise AssertionError("plant: the residualized sensor reads the drive at once")
        return out


def plant_model(params: GreeParams | None = None,
                options: ModelOptions | None = None) -> PlantModel:
    """The open-loop plant at rest (see the module docstring).

    ``options`` default to the full model with the physical sensor and the
    linear bearing spring (Eq. 9, the Dahl model's slope at a reversal); the
    hybrid friction cannot be linearized. Needs ``fidelity="full"`` and the
    one-body rotor, with no compensation (a controller's business).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    options : ModelOptions, optional
        Default the full model, physical sensor, linear bearing spring.

    Returns
    -------
    PlantModel
        The open-loop plant's matrices and state names.
    """
    p = resolve_params(params)
    opts = as_built().linear_twin() if options is None else resolve_options(options)
    if opts.fidelity != "full" or opts.bodies != "one_body" or opts.compensation != "none":
        raise ValueError("options: the plant model needs fidelity='full', "
                         "bodies='one_body' and compensation='none'")
    if opts.friction == "hybrid":
        raise ValueError("options.friction: 'hybrid' has discrete state and cannot "
                         "be linearized; use 'linear' (its slope at a reversal) or 'none'")
    d = build_gree_diagram(p, options=opts, break_loop=True, noise_input=True)
    keep, names = _plant_states(d)
    d = stacked_elevation(d)        # the same state, in its order
    lin = _linearize_all(d)
    cols = np.cumsum([0] + [d.GetInputPort(u).size() for u in PLANT_INPUTS])
    block = {u: slice(cols[k], cols[k + 1]) for k, u in enumerate(PLANT_INPUTS)}
    A = lin.A[np.ix_(keep, keep)]
    B = {u: lin.B[keep, block[u]] for u in PLANT_INPUTS}
    C = lin.C[:, keep]
    D_eps = lin.D[:, block["elevation"]]
    for u in ("motor_voltage_command", "base_vibration", "sensor_noise"):
        if np.any(lin.D[:, block[u]]):
            raise AssertionError(f"plant: unexpected feedthrough from {u}")
    i = names.index("motor.current")
    B_torque = A[:, i:i + 1] / p.motor.k_tau         # a torque acts as k_tau i does
    B_torque[i] = 0.0
    ports = PLANT_INPUTS + ("torque",)
    inputs = sum((signal_names(u, d.GetInputPort(u).size() if u != "torque" else 1)
                  for u in ports), ())
    zero = {u: np.zeros((C.shape[0], B[u].shape[1] if u in B else 1)) for u in ports}
    return PlantModel(A=A, B=np.hstack([B[u] for u in PLANT_INPUTS] + [B_torque]), C=C,
                      D=np.hstack([D_eps if u == "elevation" else zero[u] for u in ports]),
                      states=tuple(names), inputs=inputs, outputs=PLANT_OUTPUTS,
                      params=p, options=opts)


#: The open-loop diagram's inputs, in the order of :func:`_linearize_all`'s columns.
PLANT_INPUTS = ("motor_voltage_command", "elevation", "base_vibration", "sensor_noise")


def _linearize_all(d):
    """One Drake ``Linearize`` of ``d`` from all of :data:`PLANT_INPUTS`
    (stacked) to all of :data:`PLANT_OUTPUTS` (stacked), at rest: ``d``
    wrapped with a demultiplexer and a multiplexer (one call instead of one a
    pair of ports). The wrapper's state is ``d``'s, in its order."""
    b = DiagramBuilder()
    inner = b.AddNamedSystem("plant", d)
    sizes = [d.GetInputPort(u).size() for u in PLANT_INPUTS]
    demux = b.AddNamedSystem("inputs", Demultiplexer(sizes))
    mux = b.AddNamedSystem("outputs", Multiplexer([d.GetOutputPort(y).size()
                                                   for y in PLANT_OUTPUTS]))
    for k, u in enumerate(PLANT_INPUTS):
        b.Connect(demux.get_output_port(k), inner.GetInputPort(u))
    for k, y in enumerate(PLANT_OUTPUTS):
        b.Connect(inner.GetOutputPort(y), mux.get_input_port(k))
    b.ExportInput(demux.get_input_port(), "inputs")
    b.ExportOutput(mux.get_output_port(), "outputs")
    w = b.Build()
    w.set_name(d.get_name())
    ctx = w.CreateDefaultContext()
    w.get_input_port(0).FixValue(ctx, np.zeros(sum(sizes)))
    lin = drake_linearize(w, ctx, input_port_index=w.get_input_port(0).get_index(),
                     output_port_index=w.get_output_port(0).get_index(),
                     equilibrium_check_tolerance=1e-6)
    return LinearModel(A=np.array(lin.A()), B=np.array(lin.B()), C=np.array(lin.C()),
                       D=np.array(lin.D()))


def _plant_states(d):
    """Indices and names of the continuous states of every subsystem of the
    open-loop diagram but its ``controller``."""
    ctx = operating_context(d)
    x = ctx.get_mutable_continuous_state_vector()
    owner = np.empty(x.size(), dtype=object)
    for system in d.GetSystems():
        k = system.num_continuous_states()
        if k == 0:
            continue
        x.SetFromVector(np.zeros(x.size()))
        system.GetMyMutableContextFromRoot(ctx).get_mutable_continuous_state_vector() \
            .SetFromVector(np.arange(1, k + 1, dtype=float))
        v = x.CopyToVector()
        for j in np.nonzero(v)[0]:
            owner[j] = (system.get_name(), int(v[j]) - 1)
    keep = [j for j in range(x.size()) if owner[j][0] != "controller"]
    # each block names its own state (``state_names``); others by index
    labels = {s.get_name(): tuple(getattr(s, "state_names", ())) for s in d.GetSystems()}
    names = [f"{owner[j][0]}.{labels[owner[j][0]][owner[j][1]]}"
             if owner[j][1] < len(labels[owner[j][0]]) else
             f"{owner[j][0]}.{owner[j][1]}" for j in keep]
    return keep, names
