"""Fixed-step integrators: measured convergence order against exact solutions (diffrax style)."""
import math

import numpy as np
import pytest

from fmu_mount.physics import EULER, HEUN, INTEGRATORS, RK4, ParameterError, get_integrator, integrate
from fmu_mount.physics.integrators import linear_step_matrices, substeps


def _oscillator(t, y):
    # damped oscillator y'' + 2 z w y' + w^2 y = cos(3 t): smooth, non-autonomous
    w, z = 5.0, 0.1
    return np.array([y[1], -w * w * y[0] - 2 * z * w * y[1] + math.cos(3 * t)])


def _exact_oscillator(T):
    from scipy.integrate import solve_ivp

    sol = solve_ivp(_oscillator, (0, T), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("scheme", [EULER, HEUN, RK4], ids=lambda s: s.name)
def test_measured_order_matches_declared(scheme):
    """Global error at T = 2 s against a 1e-13-accurate reference for h = T/N, N = 200 .. 1600:
    the log2 slope of the error must equal the declared order within 0.3 (asymptotic range: h w <= 0.05)."""
    T = 2.0
    ref = _exact_oscillator(T)
    Ns = [200, 400, 800, 1600]
    errs = []
    for N in Ns:
        _, Y = integrate(_oscillator, [1.0, 0.0], 0.0, T / N, N, scheme)
        errs.append(np.linalg.norm(Y[-1] - ref))
    slopes = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(slopes - scheme.order) < 0.3), (scheme.name, errs, slopes)


def test_time_grid_is_computed_not_summed():
    """integrate() returns t0 + k*dt exactly (no accumulated rounding after 10^5 steps)."""
    t, _ = integrate(lambda t, y: -y, [1.0], 0.1, 1e-3, 100000, EULER)
    assert t[-1] == 0.1 + 1e-3 * 100000


@pytest.mark.parametrize("scheme", [EULER, HEUN, RK4], ids=lambda s: s.name)
def test_linear_step_matrices_reproduce_the_scheme(scheme):
    """For y' = A y + B (u0 + r tau) the composed matrices equal n substeps of the scheme to rounding."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) - 3 * np.eye(4)
    B = rng.normal(size=(4, 2))
    y0, u0, r = rng.normal(size=4), rng.normal(size=2), rng.normal(size=2)
    h, n = 0.01, 7
    M, N0, N1 = linear_step_matrices(A, B, h, scheme, n)
    y = y0.copy()
    for j in range(n):
        y = scheme.step(lambda tau, yy: A @ yy + B @ (u0 + r * (j * h + tau)), 0.0, y, h)
    np.testing.assert_allclose(M @ y0 + N0 @ u0 + N1 @ r, y, rtol=1e-12, atol=1e-13)


def test_substeps_cover_the_step():
    """Substeps are equal, at most max_step, and dt == max_step gives exactly one."""
    assert substeps(1e-3, 1e-3) == (1, 1e-3)
    n, h = substeps(1e-3, 3e-4)
    assert n == 4 and h == pytest.approx(2.5e-4) and h <= 3e-4


def test_registry():
    assert set(INTEGRATORS) == {"euler", "heun", "rk4"}
    assert get_integrator("rk4") is RK4
    with pytest.raises(ParameterError, match="integrator"):
        get_integrator("rk45")
