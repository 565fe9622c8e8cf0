"""Checks of arguments that Rust would otherwise refuse with a bare ``OverflowError`` or
``TypeError``: a ``ValueError`` naming the argument and the task instead."""

from __future__ import annotations

import numbers
from typing import Any


def whole(value: Any, name: str, task: str, minimum: int = 1) -> int:
    """``value`` as an ``int`` if it is a whole number of at least ``minimum`` (a bool is not)."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        or value < minimum
        or value >= 2**64
    ):
        raise ValueError(
            f"task `{task}`: {name}={value!r}: a whole number, at least {minimum}"
        )
    return int(value)
