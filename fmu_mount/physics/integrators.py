"""Fixed-step explicit integrators, each declaring its order of accuracy.

Plain Python/numpy, usable inside an FMU.  Every scheme integrates
``dy/dt = f(t, y)`` over one step ``h`` and is exposed as an
:class:`Integrator` whose ``order`` the convergence tests measure against an
exact solution (global error ~ h**order).

:func:`linear_step_matrices` applies a scheme to the *linear* system
``dy/dt = A y + B (u0 + r tau)`` with matrix-valued states: because every
explicit Runge-Kutta step is linear in ``(y, u0, r)`` for such a system, the
result is three matrices ``M, N0, N1`` with

    y(h) = M y + N0 u0 + N1 r

that reproduce the scheme's own result to rounding (not the exact
exponential).  Composing them over ``n`` substeps gives the map of one
communication step; the FMUs use it to step linear models at the cost of one
matrix-vector product without changing what the scheme computes.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["Integrator", "EULER", "HEUN", "RK4", "INTEGRATORS", "get_integrator", "integrate",
           "linear_step_matrices", "substeps"]


def _euler(f, t, y, h):
    return y + h * f(t, y)


def _heun(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + h, y + h * k1)
    return y + 0.5 * h * (k1 + k2)


def _rk4(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
    k4 = f(t + h, y + h * k3)
    return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass(frozen=True)
class Integrator:
    """A one-step scheme ``step(f, t, y, h) -> y_next`` and its order."""

    name: str
    order: int
    step: Callable


EULER = Integrator("euler", 1, _euler)
HEUN = Integrator("heun", 2, _heun)
RK4 = Integrator("rk4", 4, _rk4)
INTEGRATORS = {i.name: i for i in (EULER, HEUN, RK4)}


def get_integrator(name: str) -> Integrator:
    from ._checks import check_choice

    return INTEGRATORS[check_choice("integrator", name, INTEGRATORS)]


def substeps(dt: float, max_step: float) -> tuple[int, float]:
    """Number of equal substeps of at most ``max_step`` covering ``dt``, and their size.

    A relative slack of 1e-9 keeps ``dt == max_step`` at one substep despite
    rounding.
    """
    n = max(1, int(np.ceil(dt / max_step * (1.0 - 1e-9))))
    return n, dt / n


def integrate(f, y0, t0: float, dt: float, n_steps: int, integrator: Integrator = RK4):
    """Integrate ``n_steps`` steps of size ``dt`` from ``t0``; returns (t, Y).

    Time at step k is ``t0 + k*dt`` (never a running sum).
    """
    y = np.array(y0, dtype=float)
    Y = np.empty((n_steps + 1,) + y.shape)
    Y[0] = y
    for k in range(n_steps):
        y = integrator.step(f, t0 + k * dt, y, dt)
        Y[k + 1] = y
    return t0 + dt * np.arange(n_steps + 1), Y


def linear_step_matrices(A, B, h: float, integrator: Integrator = RK4, n_sub: int = 1):
    """Matrices (M, N0, N1) of ``n_sub`` steps of ``integrator`` on ``dy/dt = A y + B (u0 + r tau)``.

    The step is applied to identity blocks (the scheme is linear in y, u0 and
    r), then composed: after substep j the ramp input is ``u0 + r (j h)``,
    i.e. a new ``u0`` of ``u0 + j h r``.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    # augmented linear system z = [y; u0; r] with u(tau) = u0 + r tau:
    # dy = A y + B u0 + B r tau ; the explicit time dependence is handled by
    # carrying tau in f.
    def f_y(tau, Y):  # Y has columns [state block | u0 block | r block]
        return A @ Y[0] + B @ Y[1] + tau * (B @ Y[2]), np.zeros_like(Y[1]), np.zeros_like(Y[2])

    def f(tau, Z):
        dy, du, dr = f_y(tau, (Z[:n], Z[n:n + m], Z[n + m:]))
        return np.vstack([dy, du, dr])

    Z0 = np.eye(n + 2 * m)
    Z1 = integrator.step(f, 0.0, Z0, h)
    M1, N01, N11 = Z1[:n, :n], Z1[:n, n:n + m], Z1[:n, n + m:]
    # compose n_sub substeps: substep j starts with u0_j = u0 + j h r
    M = np.eye(n)
    N0 = np.zeros((n, m))
    N1 = np.zeros((n, m))
    for j in range(n_sub):
        # y_{j+1} = M1 y_j + N01 (u0 + j h r) + N11 r
        M, N0, N1 = M1 @ M, M1 @ N0 + N01, M1 @ N1 + N01 * (j * h) + N11
    return M, N0, N1
