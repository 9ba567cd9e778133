"""One validation helper for every physical value (python-control style).

Every public constructor in :mod:`fmu_mount.physics` funnels its numbers
through :func:`check_real` / :func:`check_choice`, so an invalid value always
raises :class:`ParameterError` naming the parameter, the value, its unit and
the allowed range.  This module imports nothing but the standard library and
numpy because a copy of the physics package ships inside every FMU.
"""
from __future__ import annotations

import math
from typing import Iterable

import numpy as np

__all__ = ["ParameterError", "check_real", "check_int", "check_choice", "check_vector"]


class ParameterError(ValueError):
    """A physical parameter or input is out of its allowed range.

    Attributes ``name``, ``value`` and ``allowed`` hold the offending
    parameter's name, the value given and a text describing what is allowed.
    """

    def __init__(self, name: str, value, allowed: str, unit: str = ""):
        self.name = name
        self.value = value
        self.allowed = allowed
        self.unit = unit
        unit_txt = f" {unit}" if unit and unit != "1" else ""
        super().__init__(f"parameter '{name}' = {value!r}{unit_txt} is invalid: allowed is {allowed}")


def _range_text(minimum, maximum, min_inclusive, max_inclusive, unit):
    parts = []
    if minimum is not None:
        parts.append(f"{'>=' if min_inclusive else '>'} {minimum:g}")
    if maximum is not None:
        parts.append(f"{'<=' if max_inclusive else '<'} {maximum:g}")
    text = "a finite number" + (" " + " and ".join(parts) if parts else "")
    if unit and unit != "1":
        text += f" (in {unit})"
    return text


def check_real(name: str, value, *, minimum: float | None = None, maximum: float | None = None,
               min_inclusive: bool = False, max_inclusive: bool = True, unit: str = "",
               allow_inf: bool = False) -> float:
    """Return ``value`` as a float after checking it is finite and in range.

    ``minimum`` is exclusive unless ``min_inclusive``; ``maximum`` is
    inclusive unless ``max_inclusive`` is False.  ``allow_inf`` admits +inf
    (used for an infinitely compliant lower chamber in the equivalent model).
    """
    allowed = _range_text(minimum, maximum, min_inclusive, max_inclusive, unit)
    if isinstance(value, bool):
        raise ParameterError(name, value, allowed, unit)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, unit) from None
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise ParameterError(name, value, allowed, unit)
    if minimum is not None and (v < minimum or (v == minimum and not min_inclusive)):
        raise ParameterError(name, value, allowed, unit)
    if maximum is not None and (v > maximum or (v == maximum and not max_inclusive)):
        raise ParameterError(name, value, allowed, unit)
    return v


def check_int(name: str, value, *, minimum: int | None = None, maximum: int | None = None,
              odd: bool = False) -> int:
    """Return ``value`` as an int, checking it is integral and within [minimum, maximum]."""
    parts = []
    if minimum is not None:
        parts.append(f">= {minimum}")
    if maximum is not None:
        parts.append(f"<= {maximum}")
    allowed = ("an odd integer" if odd else "an integer") + (" " + " and ".join(parts) if parts else "")
    if isinstance(value, bool):
        raise ParameterError(name, value, allowed)
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed) from None
    if not math.isfinite(f) or f != int(f):
        raise ParameterError(name, value, allowed)
    i = int(f)
    if (minimum is not None and i < minimum) or (maximum is not None and i > maximum) or (odd and i % 2 == 0):
        raise ParameterError(name, value, allowed)
    return i


def check_choice(name: str, value, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices`` (strings), else raise."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


def check_vector(name: str, value, *, length: int | None = None, finite: bool = True,
                 ndim: int = 1) -> np.ndarray:
    """Return ``value`` as a float array of the given ``ndim`` (and ``length`` along axis 0)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"an array of numbers with {ndim} dimension(s)") from None
    if arr.ndim != ndim:
        raise ParameterError(name, f"array of shape {arr.shape}", f"an array with {ndim} dimension(s)")
    if length is not None and arr.shape[0] != length:
        raise ParameterError(name, f"array of shape {arr.shape}", f"length {length} along the first axis")
    if finite and not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ParameterError(name, f"array containing {bad}", "finite values only")
    return arr
