"""Small helpers shared by the blocks."""
from __future__ import annotations

from .params import GreeParams


def resolve_params(params: GreeParams | None) -> GreeParams:
    """A validated private copy of ``params`` (Tables 1-2 when None)."""
    p = GreeParams() if params is None else params
    p.validate()
    return p.copy()


def check_option(field: str, value, allowed) -> str:
    """``value`` if it is one of ``allowed``, else a ValueError naming ``field``."""
    if value not in allowed:
        raise ValueError(f"{field}: unknown option {value!r} "
                         f"(one of {', '.join(allowed)})")
    return value
