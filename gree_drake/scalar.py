"""Scalar helpers that work for float, AutoDiffXd and symbolic Expression."""
from __future__ import annotations

import math

from pydrake.symbolic import Expression, if_then_else


def saturate(x, limit: float):
    """``x`` clipped to ``[-limit, limit]``; ``limit = inf`` returns ``x``.

    For an Expression the result is an ``if_then_else``; for AutoDiffXd a
    clipped value has zero derivative, as the true function does there.

    Parameters
    ----------
    x : float, AutoDiffXd or Expression
    limit : float
        > 0, or inf.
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


def absolute(x):
    """``|x|`` for float, AutoDiffXd and Expression.

    At exactly 0 the derivative is 0, the mean of the one-sided slopes +/-1
    (so a linearization at rest takes neither direction's branch).

    Parameters
    ----------
    x : float, AutoDiffXd or Expression
    """
    if isinstance(x, Expression):
        from pydrake.symbolic import abs as sym_abs
        return sym_abs(x)
    if x > 0:
        return x
    if x < 0:
        return -x
    return x * 0.0


def sign(x):
    """``sgn(x)`` (0 at 0) with zero derivative, for every scalar type.

    Parameters
    ----------
    x : float, AutoDiffXd or Expression
    """
    if isinstance(x, Expression):
        return if_then_else(x > 0, Expression(1.0),
                            if_then_else(x < 0, Expression(-1.0), Expression(0.0)))
    if x > 0:
        return x * 0.0 + 1.0
    if x < 0:
        return x * 0.0 - 1.0
    return x * 0.0


def clamp_nonnegative(x):
    """``max(x, 0)`` for every scalar type.

    Parameters
    ----------
    x : float, AutoDiffXd or Expression
    """
    if isinstance(x, Expression):
        return if_then_else(x > 0, x, Expression(0.0))
    return x if x > 0 else x * 0.0


def where(condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false``, for every
    scalar type: a ``symbolic.Formula`` condition gives an ``if_then_else``
    Expression, a bool (float or AutoDiffXd comparisons) picks one.

    Parameters
    ----------
    condition : bool or Formula
    if_true, if_false : scalar
    """
    from pydrake.symbolic import Formula
    if isinstance(condition, Formula):
        return if_then_else(condition, _as_expression(if_true), _as_expression(if_false))
    return if_true if condition else if_false


def _as_expression(x):
    return x if isinstance(x, Expression) else Expression(float(x))
