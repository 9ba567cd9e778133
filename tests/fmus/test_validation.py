"""FMUs run through fmpy, held to the physics core's exact references (issue: validation).

Communication steps and tolerances: the mount FMU advances its linear ODE with RK4 substeps of at
most ``internal_step`` (default 1e-4 s) under the first-order hold x_k + v_k tau.  Over 1-50 Hz the
fastest dynamics are the channel modes (<= 250 rad/s for C9), so h*w <= 0.025 and the RK4 error is
~(h w)^4/120 ~ 1e-9 relative; the hold error of a sine sampled at dt = 1e-4 s is O((w dt)^2) on the
input *between* samples but is exact at the samples for the state (the hold is integrated exactly
for the given v).  The bounds below are the brief's (0.2 %, 0.2 deg, 0.5 %), far above these.
"""
import math

import numpy as np
import pytest

from fmu_mount.cosim.drive import drive_fmu
from fmu_mount.physics import (DecouplerParameters, HarmonicRoad, HydraulicMount, QuarterCar, RoadSpec,
                               design_flat_values, exact_response, mount_from_flat)
from fmu_mount import rig
from fmu_mount.physics.metrics import peak, rms
from fmu_mount.validation import check_profile

pytestmark = pytest.mark.fmu
FREQS = [1.0, 3.0, 7.0, 12.0, 16.0, 22.0, 35.0, 50.0]


def dwell(fmu, f, A, *, parameters=None, outputs=None):
    """Sine dwell on the virtual rig: settle >= 0.5 s and >= 3 cycles, fit 2 whole cycles (dt = 1e-4 s)."""
    d = rig.dwell(fmu, f, A, parameters=parameters, dt=1e-4, settle_cycles=3, measure_cycles=2, min_settle_s=0.5)
    return d.K, d


@pytest.mark.slow
@pytest.mark.parametrize("design", ["C1", "C4", "C9"])
def test_sine_dwell_matches_exact_dynamic_stiffness(fmu_dir, design):
    """|K*| within 0.2 % and loss angle within 0.2 deg at 8 frequencies in 1-50 Hz (dt = 1e-4 s).

    C4 and C9 run the design FMUs built with --design (their start values carry the channels).
    The settling time 0.5 s is > 10/kappa for every design (kappa >= 25 1/s with Poiseuille)."""
    fmu = fmu_dir / ("HydraulicMount.fmu" if design == "C1" else f"HydraulicMount_{design}.fmu")
    exact = HydraulicMount.from_design(design)
    for f in FREQS:
        K, _ = dwell(fmu, f, 1e-3)
        Ke = complex(exact.dynamic_stiffness(f))
        assert abs(K) == pytest.approx(abs(Ke), rel=2e-3), f
        assert abs(math.degrees(math.atan2(K.imag, K.real) - math.atan2(Ke.imag, Ke.real))) < 0.2, f


def test_step_response_matches_exact_linear_response(fmu_dir):
    """3 mm step at t = 0 on C1 (the input set before initialisation ends, state zero): peak within
    0.5 % and RMS within 0.2 % of the exact discretised response (matrix exponential, held input)."""
    dt, n, A = 1e-4, 3000, 3e-3
    r = drive_fmu(fmu_dir / "HydraulicMount.fmu", dt, n, inputs={"x": np.full(n + 1, A), "v": np.zeros(n + 1)},
                  outputs=["F"])
    m = HydraulicMount.from_design("C1")
    _, z = exact_response(m.state_space(), r["time"], np.c_[np.full(n + 1, A), np.zeros(n + 1)], hold="zoh")
    assert peak(r["F"]) == pytest.approx(peak(z[:, 0]), rel=5e-3)
    assert rms(r["F"]) == pytest.approx(rms(z[:, 0]), rel=2e-3)
    # far tighter in fact: the same linear ODE, RK4 at h w ~ 0.01
    np.testing.assert_allclose(r["F"], z[:, 0], rtol=0, atol=1e-6 * peak(z[:, 0]))


def test_internal_step_convergence_shows_rk4_order(fmu_dir):
    """Error of F against the exact response with the FMU's own first-order hold (hold='ramp'), for
    internal_step = 4e-4, 2e-4, 1e-4 s at a 2 ms communication step: log2 slopes 4 within 0.3."""
    dt, n, f, A = 2e-3, 100, 12.0, 1e-3
    t = dt * np.arange(n + 1)
    w = 2 * math.pi * f
    x, v = A * np.sin(w * t), A * w * np.cos(w * t)
    params = design_flat_values("C4")
    m = mount_from_flat(params)
    _, z = exact_response(m.state_space(), t, np.c_[x, v], hold="ramp", slope=np.c_[v, 0 * v])
    steps = [4e-4, 2e-4, 1e-4]
    errs = []
    for h in steps:
        r = drive_fmu(fmu_dir / "HydraulicMount.fmu", dt, n, parameters={**params, "internal_step": h},
                      inputs={"x": x, "v": v}, outputs=["F"])
        errs.append(np.max(np.abs(r["F"] - z[:, 0])))
    slopes = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(slopes - 4) < 0.3), (errs, slopes)


def test_linear_decoupler_matches_exact(fmu_dir):
    """decoupler_mode = linear: sine dwells match the exact K* with the decoupler path (0.2 %, 0.2 deg).

    The decoupler mode (~700 rad/s) needs h w = 0.07 at 1e-4 s: RK4 error ~1e-7, inside the bounds."""
    exact = HydraulicMount.from_design("C1", decoupler=DecouplerParameters(mode="linear"))
    for f in (2.0, 10.0, 40.0):
        K, _ = dwell(fmu_dir / "HydraulicMount.fmu", f, 1e-3, parameters={"decoupler_mode": "linear"})
        Ke = complex(exact.dynamic_stiffness(f))
        assert abs(K) == pytest.approx(abs(Ke), rel=2e-3)
        assert abs(math.degrees(math.atan2(K.imag, K.real) - math.atan2(Ke.imag, Ke.real))) < 0.2


@pytest.mark.slow
def test_limited_decoupler_amplitude_dependence_and_flow_share(fmu_dir):
    """decoupler_mode = limited: |K*| at 15 Hz differs by more than 5 % between 0.1 mm and 1 mm, and the
    decoupler moves under 10 % of the channel volume (mean |q_d| / mean |q_channel|) at 5 Hz / 3 mm and
    15 Hz / 1.5 mm, as Fig. 2 states (measured ~2 % and ~5 %: docs).  Physical thresholds, not numerics."""
    fmu = fmu_dir / "HydraulicMount.fmu"
    par = {"decoupler_mode": "limited"}
    K_small, _ = dwell(fmu, 15.0, 1e-4, parameters=par)
    K_large, _ = dwell(fmu, 15.0, 1e-3, parameters=par)
    assert abs(abs(K_large) / abs(K_small) - 1) > 0.05
    for f, A in ((5.0, 3e-3), (15.0, 1.5e-3)):
        _, d = dwell(fmu, f, A, parameters=par)
        assert d.decoupler_flow_share < 0.10, (f, A, d.decoupler_flow_share)


def test_quarter_car_with_prescribed_force_matches_physics(fmu_dir):
    """QuarterCar driven by a prescribed mount force (held over each 1 ms step, as the FMU holds inputs):
    equals the exact response of the car's state space with a zero-order hold to 1e-6 of the peak
    (RK4 at 1e-4 s on modes <= 80 rad/s: ~1e-10)."""
    dt, n = 1e-3, 2000
    t = dt * np.arange(n + 1)
    F = 100.0 * np.sin(2 * np.pi * 3.0 * t)
    r = drive_fmu(fmu_dir / "QuarterCar.fmu", dt, n, inputs={"F": F}, outputs=["x_e", "y_c", "z_w", "a_e", "x"])
    ss = QuarterCar().state_space()
    u = np.c_[F, np.zeros((n + 1, 3))]
    _, z = exact_response(ss, t, u, hold="zoh")
    for name in ("x_e", "y_c", "z_w", "a_e", "x"):
        ref = z[:, ss.output_index(name)]
        np.testing.assert_allclose(r[name], ref, rtol=0, atol=1e-6 * np.max(np.abs(ref)), err_msg=name)


def test_road_profile_fmu_passes_iso8608_check(fmu_dir):
    """RoadProfile (class C, 20 m/s, 500 m: periodic) over 6 periods at 8 ms: the ISO 8608 check passes
    (averaged PSD within 15 % over 0.05-2 cycles/m, RMS within 5 %) and h equals the generator."""
    spec = {"road_class": "C", "speed": 20.0, "length": 500.0, "seed": 7}
    dt = 8e-3
    n = int(round(6 * 500.0 / 20.0 / dt))
    r = drive_fmu(fmu_dir / "RoadProfile.fmu", dt, n, parameters=spec, outputs=["h", "hdot"])
    problems, stats = check_profile(r["h"], dt, 20.0, "C")
    assert problems == [], problems
    road = HarmonicRoad(RoadSpec(**spec))
    np.testing.assert_allclose(r["h"], road.height(r["time"]), rtol=0, atol=1e-12)
