"""The paper's equivalent model: where it is exact, where it is not, its printed numbers, closed forms."""
import math

import numpy as np
import pytest

from fmu_mount.physics import HydraulicMount, MountParameters, exact_response
from fmu_mount.physics.equivalent import EquivalentModel


def eq(design, law="poiseuille", **params):
    return EquivalentModel.from_mount(HydraulicMount.from_design(design, law=law,
                                                                 params=MountParameters(**params)))


@pytest.mark.parametrize("design", ["C1", "C4", "C6", "C9"])
def test_exact_for_identical_channels_with_infinite_lower_chamber(design):
    """Identical channels, C_L -> inf and B_r = 0 (the paper's two neglects): K22 equals the exact K*.

    Both are the same rational function then, so agreement is to rounding (1e-12 relative).
    """
    m = HydraulicMount.from_design(design, params=MountParameters(C_L=math.inf, B_r=0.0))
    e = EquivalentModel.from_mount(m)
    f = np.geomspace(0.1, 200, 300)
    np.testing.assert_allclose(e.dynamic_stiffness(f), m.dynamic_stiffness(f), rtol=1e-12)


def test_close_to_exact_when_lower_chamber_is_much_softer():
    """With the paper's C_L = 87 C_u the equivalent C1 is within ~3 % of the exact K* over 1-50 Hz.

    This is the size of the neglected k2/k1 = C_u/C_L ~ 1.2 % acting near resonance; the bound 3 %
    is what the notes' statement "K22 matches K33 when C_L >> C_u" should mean here.
    """
    m = HydraulicMount.from_design("C1", params=MountParameters(B_r=0.0))
    e = EquivalentModel.from_mount(m)
    f = np.linspace(1, 50, 200)
    rel = np.abs(e.dynamic_stiffness(f) - m.dynamic_stiffness(f)) / np.abs(m.dynamic_stiffness(f))
    assert rel.max() < 0.03


def test_approximate_for_channels_of_different_area():
    """C2 (areas A_i and A_i/2) has two channel time constants I/R; one equivalent channel cannot
    represent both: even with C_L = inf and B_r = 0 the difference exceeds 1 % somewhere in 1-50 Hz,
    while C6 (same areas) stays at rounding level (1e-12)."""
    params = MountParameters(C_L=math.inf, B_r=0.0)
    f = np.linspace(1, 50, 400)
    for design, expect_exact in (("C2", False), ("C6", True)):
        m = HydraulicMount.from_design(design, params=params)
        rel = np.abs(EquivalentModel.from_mount(m).dynamic_stiffness(f) - m.dynamic_stiffness(f)) / np.abs(
            m.dynamic_stiffness(f))
        if expect_exact:
            assert rel.max() < 1e-12
        else:
            assert rel.max() > 0.01


def test_equivalent_values_of_c1():
    """C1 with rho = 1000 kg/m^3: w2 = 100 rad/s and lambda = 2 xi2 w2 (identities, rounding)."""
    e = eq("C1")
    assert e.omega2 == pytest.approx(100.0, rel=1e-12)
    assert e.lam == pytest.approx(2 * e.xi2 * e.omega2, rel=1e-12)
    assert e.xi2 == pytest.approx(0.2513, abs=5e-5)  # Poiseuille, notes section 2
    assert e.omega1 < e.omega2


@pytest.mark.parametrize("law", ["poiseuille", "paper"])
@pytest.mark.parametrize("attr", ["xi2", "xi2_with_lower_chamber"])
def test_damping_ratio_ratios(law, attr):
    """xi2 ~ R_eq/sqrt(I_eq): halving the length of two channels (C4) halves it, doubling the
    channel (C6) divides it by sqrt 2, under either law and either stiffness (exact identities)."""
    c1, c4, c6 = (getattr(eq(d, law), attr) for d in ("C1", "C4", "C6"))
    assert c4 / c1 == pytest.approx(0.5, rel=1e-12)
    assert c6 / c1 == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_paper_printed_damping_ratios_reproduced_with_paper_law_and_both_chambers():
    """The paper prints xi2 = 0.154, 0.077, 0.1090 (C1, C4, C6).  The 'paper' resistance law with both
    chamber stiffnesses gives them to the printed digits (+-0.5 in the last printed digit); eq. (14)
    as written (k1 only) gives 0.1550 / 0.0775 / 0.1096, which the paper did not print."""
    printed = {"C1": (0.154, 5e-4), "C4": (0.077, 5e-4), "C6": (0.1090, 5e-5)}
    for d, (value, tol) in printed.items():
        assert eq(d, "paper").xi2_with_lower_chamber == pytest.approx(value, abs=tol)
    assert eq("C1", "paper").xi2 == pytest.approx(0.1550, abs=5e-5)


def test_c4_c8_and_c5_c9_are_the_same_channel_bank():
    """Under the paper's own equations C4 and C8 have I_eq = I/4, R_eq = R/4 and C5 and C9 I/3, R/3:
    identical equivalent models (rounding), although the paper reports different results for them."""
    for a, b in (("C4", "C8"), ("C5", "C9")):
        ea, eb = eq(a), eq(b)
        assert ea.I_eq == pytest.approx(eb.I_eq, rel=1e-12)
        assert ea.R_eq == pytest.approx(eb.R_eq, rel=1e-12)


@pytest.mark.parametrize("design,law", [("C1", "poiseuille"), ("C4", "paper"), ("C9", "paper")])
def test_closed_form_step_equals_exact_discretisation(design, law):
    """Eqs. (21)-(22) equal the exact discretised response of eqs. (11)-(12) to a held step.

    Both are exact (matrix exponential vs closed form): agreement to 1e-9 of the force scale.
    """
    e = eq(design, law)
    A = 3e-3
    t = np.linspace(0, 12 / e.kappa, 2001)  # e^-12: settled
    _, z = exact_response(e.state_space(), t, np.c_[np.full_like(t, A), 0 * t], hold="zoh")
    closed = e.step_response(t, A)
    scale = A * (e.K_r + e.k1)
    np.testing.assert_allclose(closed, z[:, 0], atol=1e-9 * scale)
    assert closed[0] == pytest.approx(scale, rel=1e-12)  # instantaneous jump of the blocked fluid
    assert closed[-1] == pytest.approx(A * e.K_r, rel=1e-3)  # settles to the rubber (C_L neglected)


def _with_sine_generator(ss, A, w):
    """Append the exosystem x1' = w x2, x2' = -w x1 (x1 = A sin wt) driving input x: the sine is then
    part of the state and the exact discretisation is exact for it too (no input interpolation)."""
    from fmu_mount.physics import LinearSystem

    n = ss.n_states
    Aa = np.zeros((n + 2, n + 2))
    Aa[:n, :n] = ss.A
    Aa[:n, n] = ss.B[:, 0]
    Aa[n, n + 1], Aa[n + 1, n] = w, -w
    Ca = np.zeros((ss.C.shape[0], n + 2))
    Ca[:, :n] = ss.C
    Ca[:, n] = ss.D[:, 0]
    sys = LinearSystem(Aa, np.zeros((n + 2, 1)), Ca, np.zeros((ss.C.shape[0], 1)))
    y0 = np.zeros(n + 2)
    y0[n + 1] = A
    return sys, y0


@pytest.mark.parametrize("f_hz", [2.0, 10.0, 30.0])
def test_closed_form_sine_equals_exact_discretisation(f_hz):
    """Sine from rest (steady state + transient, by residues) equals the exact discretised response of
    eqs. (11)-(12) driven by an exact sine generator.  Both exact: 1e-9 of the force scale."""
    e = eq("C1", "paper")
    A = 3e-4
    w = 2 * np.pi * f_hz
    t = np.linspace(0, 12 / e.kappa, 4001)
    sys, y0 = _with_sine_generator(e.state_space(), A, w)
    _, z = exact_response(sys, t, np.zeros((t.size, 1)), hold="zoh", y0=y0)
    closed = e.sine_response(t, A, f_hz)
    scale = A * abs(e.K22_s(1j * w))
    np.testing.assert_allclose(closed, z[:, 0], atol=1e-9 * scale)
    # after 10 time constants 1/kappa only the steady state remains (e^-10 ~ 5e-5 of the transient)
    late = t > 10 / e.kappa
    assert late.sum() > 500
    np.testing.assert_allclose(closed[late], e.sine_steady_state(t[late], A, f_hz), atol=1e-3 * scale)


def test_overdamped_closed_forms():
    """xi2 > 1 (a long thin channel): real poles; the same closed forms still match the exact model."""
    m = HydraulicMount.from_geometry([(5e-6, 0.3)])
    e = EquivalentModel.from_mount(m)
    assert e.xi2 > 1
    t = np.linspace(0, 0.5, 501)
    _, z = exact_response(e.state_space(), t, np.c_[np.full_like(t, 1e-3), 0 * t], hold="zoh")
    np.testing.assert_allclose(e.step_response(t, 1e-3), z[:, 0], atol=1e-9 * 1e-3 * (e.K_r + e.k1))
