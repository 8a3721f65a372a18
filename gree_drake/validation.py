"""The package's validation API: one rule checker for numbers, one for options.

Every field check in the package goes through :func:`check_value` or
:func:`check_option`, so a bad value is refused with one shape of message:
``"<field>: <rule> (got <value>)"``.
"""
from __future__ import annotations

import math
import numbers
from typing import Any

#: Rules of :func:`check_value`.
POSITIVE = "positive"                 # > 0
NONNEGATIVE = "nonnegative"           # >= 0
REAL = "real"                         # any finite number
POSITIVE_OR_INF = "positive_or_inf"   # > 0, may be +inf (an absent limit)
AT_LEAST_ONE = "at_least_one"         # >= 1
RULES = (POSITIVE, NONNEGATIVE, REAL, POSITIVE_OR_INF, AT_LEAST_ONE)


def check_value(field: str, value: Any, rule: str) -> float:
    """``value`` as a float if it is a number obeying ``rule``, else a
    ``ValueError`` naming ``field`` and the rule.

    Parameters
    ----------
    field : str
        The field named in the error.
    value : object
    rule : str
        A rule name (``positive``, ``nonnegative``, ...).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{field}: must be a number (got {value!r})")
    v = float(value)
    if math.isnan(v):
        raise ValueError(f"{field}: must be a number (got NaN)")
    if rule == POSITIVE_OR_INF:
        if not v > 0.0:
            raise ValueError(f"{field}: must be > 0 or .inf (got {v!r})")
        return v
    if math.isinf(v):
        raise ValueError(f"{field}: must be finite (got {v!r})")
    if rule == POSITIVE and not v > 0.0:
        raise ValueError(f"{field}: must be > 0 (got {v!r})")
    if rule == NONNEGATIVE and not v >= 0.0:
        raise ValueError(f"{field}: must be >= 0 (got {v!r})")
    if rule == AT_LEAST_ONE and not v >= 1.0:
        raise ValueError(f"{field}: must be >= 1 (got {v!r})")
    if rule not in RULES:
        raise ValueError(f"{field}: unknown rule {rule!r}")
    return v


def check_value_within(field: str, value: Any, rule: str, lo: float, hi: float,
                       unit: str = "") -> float:
    """:func:`check_value`, and ``value`` within ``lo..hi`` (``unit``): the
    range the model is valid in; an absurd value that would run and report
    nonsense (an inertia of 1e300, an elevation of 1e300 deg) is refused
    naming ``field`` and the range. An infinite value that ``rule`` allows
    (an absent limit) passes.

    Parameters
    ----------
    field : str
        The field named in the error.
    value : object
    rule : str
        A rule name.
    lo, hi : float
        The range.
    unit : str
        The range's unit, for the message.
    """
    v = check_value(field, value, rule)
    if math.isfinite(v) and not lo <= v <= hi:
        raise ValueError(f"{field}: must be within {lo:g}..{hi:g}{' ' + unit if unit else ''}"
                         f", the range the model is valid in (got {v!r})")
    return v


def check_instance(field: str, value, cls: type, hint: str = ""):
    """``value`` if it is a ``cls``, else a ``TypeError`` naming ``field``,
    the type wanted and the one given (``hint``: how to make one).

    Parameters
    ----------
    field : str
        The argument named in the error.
    value : object
    cls : type
        The type wanted.
    hint : str
        Appended to the message (how to make a ``cls``).
    """
    if not isinstance(value, cls):
        article = "an" if cls.__name__[0] in "AEIOU" else "a"
        raise TypeError(f"{field}: must be {article} {cls.__name__}{hint} (got "
                        f"{type(value).__name__})")
    return value


def check_option(field: str, value, allowed) -> str:
    """``value`` if it is one of ``allowed``, else a ValueError naming ``field``.

    Parameters
    ----------
    field : str
        The field named in the error.
    value : object
    allowed : sequence
        The values allowed.
    """
    if value not in allowed:
        raise ValueError(f"{field}: unknown option {value!r} "
                         f"(one of {', '.join(allowed)})")
    return value
