"""Scalar helpers that work for float, AutoDiffXd and symbolic Expression."""
from __future__ import annotations

import math

from pydrake.symbolic import Expression, if_then_else


def saturate(x, limit: float):
    """``x`` clipped to ``[-limit, limit]``; ``limit = inf`` returns ``x``.

    For an Expression the result is an ``if_then_else``; for AutoDiffXd a
    clipped value has zero derivative, as the true function does there.
    """
    if math.isinf(limit):
        return x
    if isinstance(x, Expression):
        return if_then_else(x > limit, Expression(limit),
                            if_then_else(x < -limit, Expression(-limit), x))
    if x > limit:
        return x * 0.0 + limit
    if x < -limit:
        return x * 0.0 - limit
    return x
