"""The structure's linear model as Drake's ``Linearize`` of its blocks: the
gust filter (:mod:`.wind`) and the modes
(:class:`~gree_drake.pointing.antenna_blocks.ModalStructure`) at the
track's elevation. It equals the hand-built matrices
(:func:`~gree_drake.pointing.structure.structure_model`) to rounding (the
tests hold them to 1e-12 of themselves). The truth and the filters are still
built on the hand-built matrices: the fused readouts' Kalman designs amplify
rounding, so a rounding-level change of the model moves their figures (by
less than 1e-3 of themselves for a member of the uncertainty set, tested),
and the committed results were computed from those.
"""
from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Linearize, LinearSystem,
                                        Multiplexer, PassThrough)

from .antenna_blocks import ModalStructure
from .structure import (STRUCTURE_OUTPUTS, AntennaDisturbance, StructureModel,
                        structure_names)

def structure_diagram(d: AntennaDisturbance, gust_input: bool = False):
    """The gust filter and the modes as one Diagram: input ``gust_noise``
    (unit white noise, one per gust component) or, with ``gust_input``,
    ``gust`` (m/s); output ``structure``, :data:`STRUCTURE_OUTPUTS` stacked;
    the geometry at ``d.elevation``.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    gust_input : bool
        The gust is the input (a measured anemometer record).
    """
    b = DiagramBuilder()
    Ag, Gg, cg = d.gust().state_space()
    if gust_input:
        gust = b.AddNamedSystem("gust", PassThrough(1))
        b.ExportInput(gust.get_input_port(), "gust")
    elif Ag.shape[0] == 0:
        gust = b.AddNamedSystem("gust", ConstantVectorSource(np.zeros(1)))
    else:
        gust = b.AddNamedSystem("gust", LinearSystem(Ag, Gg, cg[None, :],
                                                     np.zeros((1, Gg.shape[1]))))
        b.ExportInput(gust.get_input_port(), "gust_noise")
    st = b.AddNamedSystem("modes", ModalStructure(d))
    el = b.AddNamedSystem("elevation", ConstantVectorSource(np.array([d.elevation])))
    b.Connect(gust.get_output_port(), st.GetInputPort("gust"))
    b.Connect(el.get_output_port(), st.GetInputPort("elevation"))
    mux = b.AddNamedSystem("outputs", Multiplexer([3, 1, 1, 1, 3]))
    for k, port in enumerate((st.GetOutputPort("flexure"), st.GetOutputPort("translation"),
                              st.GetOutputPort("acceleration"), gust.get_output_port(),
                              st.GetOutputPort("sensor_rotation"))):
        b.Connect(port, mux.get_input_port(k))
    b.ExportOutput(mux.get_output_port(), "structure")
    return b.Build()


def linearized_structure(d: AntennaDisturbance, gust_input: bool = False) -> StructureModel:
    """The structure's model for ``d``: :func:`structure_diagram` linearized
    by Drake at rest (exact: the modes are linear in the gust; the geometry
    is taken at ``d.elevation``), the outputs' offsets its outputs there.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    gust_input : bool
        The gust (m/s) is the input, in place of the gust filter driven by
        white noise.
    """
    diagram = structure_diagram(d, gust_input)
    ctx = diagram.CreateDefaultContext()
    n_in = diagram.num_input_ports()
    if n_in:
        diagram.get_input_port().FixValue(ctx, np.zeros(diagram.get_input_port().size()))
    y0 = diagram.get_output_port().Eval(ctx).copy()
    lin = Linearize(diagram, ctx)
    n = lin.num_states()
    B, D = lin.B(), lin.D()
    if not n_in:
        B, D = np.zeros((n, 0)), np.zeros((len(STRUCTURE_OUTPUTS), 0))
    ng = 0 if gust_input else d.gust().state_space()[0].shape[0]
    states, inputs = structure_names(ng, len(d.modes), gust_input, B.shape[1])
    return StructureModel(A=lin.A(), B=B, C=lin.C(), D=D, states=states, inputs=inputs,
                          outputs=STRUCTURE_OUTPUTS, y0=y0, n_gust=ng)


__all__ = ["structure_diagram", "linearized_structure"]
