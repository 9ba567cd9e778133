"""Response metrics, with the definitions written down.

The paper names its metrics without defining them; these are ours:

* ``rms(y)``: sqrt(mean(y^2)) over the samples given (uniform grid; the caller
  chooses the window, e.g. after the start-up transient);
* ``peak(y)``: max |y|;
* ``overshoot(y, final)``: (max y - final) / |final - initial|, the
  classical relative overshoot of a rising response (0 when it never exceeds
  its final value); ``undershoot`` the same below the final value after the
  peak;
* ``settling_time(t, y, final, band)``: the first time after which
  |y - final| stays within ``band * |final - initial|`` (nan if it never does);
* ``T_a``: acceleration transmissibility from the body to the engine,
  RMS(engine acceleration) / RMS(body acceleration);
* ``T_xe_yc``: relative-displacement transmissibility,
  RMS(x_e - y_c) / RMS(y_c): the mount's relative travel per unit body motion.

The paper reports T_a of 25-39 and T_xe-yc of 0.26-0.76 without saying what
they divide; no consistent reading of its quarter car reproduces T_a's size,
so the report compares orderings, not values.
"""
from __future__ import annotations

import numpy as np

from ._checks import ParameterError, check_real, check_vector

__all__ = ["rms", "peak", "overshoot", "undershoot", "settling_time", "T_a", "T_xe_yc", "fit_harmonic"]


def rms(y) -> float:
    y = check_vector("y", y)
    if y.size == 0:
        raise ParameterError("y", "empty array", "at least one sample")
    return float(np.sqrt(np.mean(y * y)))


def peak(y) -> float:
    y = check_vector("y", y)
    return float(np.max(np.abs(y)))


def overshoot(y, final: float, initial: float = 0.0) -> float:
    y = check_vector("y", y)
    span = abs(check_real("final", final, unit="") - check_real("initial", initial, unit=""))
    if span == 0:
        raise ParameterError("final", final, "a final value different from the initial value")
    return float(max(np.max(y) - final, 0.0) / span)


def undershoot(y, final: float, initial: float = 0.0) -> float:
    y = check_vector("y", y)
    span = abs(final - initial)
    if span == 0:
        raise ParameterError("final", final, "a final value different from the initial value")
    after = y[int(np.argmax(y)):]
    return float(max(final - np.min(after), 0.0) / span)


def settling_time(t, y, final: float, band: float = 0.02, initial: float = 0.0) -> float:
    t = check_vector("t", t)
    y = check_vector("y", y, length=t.size)
    band = check_real("band", band, minimum=0.0)
    tol = band * abs(final - initial)
    outside = np.nonzero(np.abs(y - final) > tol)[0]
    if outside.size == 0:
        return float(t[0])
    k = outside[-1]
    return float(t[k + 1]) if k + 1 < t.size else float("nan")


def T_a(a_engine, a_body) -> float:
    return rms(a_engine) / rms(a_body)


def T_xe_yc(x_e, y_c) -> float:
    x_e = check_vector("x_e", x_e)
    y_c = check_vector("y_c", y_c, length=x_e.size)
    return rms(x_e - y_c) / rms(y_c)


def fit_harmonic(t, y, frequency_hz: float):
    """Least-squares fit y ~ a sin(w t) + b cos(w t) + c over the samples given.

    Returns the complex amplitude ``a + j b`` (y's fundamental is
    ``|a + j b| sin(w t + arg(a + j b))``) and the offset ``c``.
    For a sine input ``x = X sin(w t)``, the dynamic stiffness is ``(a + j b)/X``.
    Use whole periods: the fit is then exact for a pure harmonic.
    """
    t = check_vector("t", t)
    y = check_vector("y", y, length=t.size)
    w = 2 * np.pi * check_real("frequency_hz", frequency_hz, minimum=0.0, unit="Hz")
    M = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef = np.linalg.lstsq(M, y, rcond=None)[0]
    return complex(coef[0], coef[1]), float(coef[2])
