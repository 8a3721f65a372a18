"""The closed loop's stability at rest, checked when a GREE diagram is built:
:func:`loop_poles` and :class:`UnstableLoopWarning`."""
from __future__ import annotations

import math
import warnings

import numpy as np
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize


class UnstableLoopWarning(UserWarning):
    """A GREE diagram was built whose closed loop is unstable at rest: its
    linearization has poles in the right half plane (``poles``, rad/s).

    Parameters
    ----------
    message : str
        What was built, and its poles.
    poles : array_like
        Its closed-loop poles at rest, rad/s.
    """

    def __init__(self, message, poles=()):
        super().__init__(message)
        self.poles = np.asarray(poles)


def loop_poles(diagram) -> np.ndarray | None:
    """The closed-loop poles (rad/s) of a continuous GREE diagram at rest
    (state and inputs zero), from Drake's ``Linearize``; ``None`` when it
    has discrete or abstract state or a block without AutoDiff.

    Parameters
    ----------
    diagram : Diagram
        A GREE diagram.
    """
    ctx = diagram.CreateDefaultContext()
    if not ctx.has_only_continuous_state() or ctx.num_continuous_states() == 0:
        return None
    for i in range(diagram.num_input_ports()):
        diagram.get_input_port(i).FixValue(ctx, np.zeros(diagram.get_input_port(i).size()))
    try:
        lin = Linearize(diagram, ctx, InputPortSelection.kNoInput,
                        OutputPortSelection.kNoOutput, equilibrium_check_tolerance=math.inf)
    except RuntimeError:
        return None
    return np.linalg.eigvals(np.array(lin.A()))


def warn_if_unstable(diagram, name, regime="", hint=""):
    """Warn (:class:`UnstableLoopWarning`) if ``diagram``'s loop has a pole in the right half plane at rest.

    Parameters
    ----------
    diagram : Diagram or None
        A closed-loop GREE diagram (None: nothing to check).
    name : str
        Its name, for the message.
    regime : str
        Which bearing regime the poles are of, for the message.
    hint : str
        What to do about it, for the message.
    """
    poles = None if diagram is None else loop_poles(diagram)
    if poles is None:
        return
    # a real part under 1e-6 of the pole's size is zero to rounding: marginal
    # (the physical sensor's blind mode at sqrt(g/L)), not unstable
    unstable = poles.real > 1e-6 * np.maximum(1.0, np.abs(poles))
    if not np.any(unstable):
        return
    bad = sorted({complex(float(f"{q.real:.3g}"), round(abs(q.imag), 1)) for q in poles[unstable]},
                 key=lambda q: -q.real)
    text = ", ".join(f"{q.real:+.3g}" + (f" +/- {q.imag:.4g}j" if q.imag else "")
                     for q in bad)
    warnings.warn(UnstableLoopWarning(
        f"{name}: this closed loop is unstable{' ' + regime if regime else ''}: "
        f"poles at {text} rad/s" + (f" ({hint})" if hint else ""),
        poles=poles), stacklevel=3)
