"""Tests of the ISO 8608 road module (fmu_mount.physics.road)."""
from __future__ import annotations

import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest

from fmu_mount.physics._checks import ParameterError
from fmu_mount.physics.road import (GENERATOR_BAND, N0, ROAD_CLASSES, HarmonicRoad, RoadSpec,
                                    check_profile, filtered_white_noise, psd, sigma_band, welch)

EPS = np.finfo(float).eps

# A profile that is exactly periodic: n_min*length + 1/2 = 0.011*500 + 0.5 = 6.
# Sampled at ds = V dt = 0.16 m (spatial Nyquist 3.125 > 2.83 cycles/m): 3125
# samples per period.
PERIODIC_LENGTH = 500.0
SPEED = 20.0
DT = 8e-3
SAMPLES_PER_PERIOD = 3125
PERIODS = 20


def _one_period(spec: RoadSpec) -> np.ndarray:
    return HarmonicRoad(spec).height(np.arange(SAMPLES_PER_PERIOD) * DT)


# --- spectrum ---------------------------------------------------------------

def test_psd_at_n0_is_class_value_and_slope_is_minus_two():
    """G_d(n0) is the class's geometric-mean value for every class (exactly: (n0/n0)^-2 = 1),
    and the log-log slope is -w = -2 (a least-squares fit over 3 decades; 1e-12 is rounding)."""
    for name, value in ROAD_CLASSES.items():
        assert psd(N0, name) == value
    assert ROAD_CLASSES["C"] == 256e-6  # geometric mean, not the 512e-6 upper bound
    n = np.geomspace(0.01, 10.0, 50)
    slope = np.polyfit(np.log(n), np.log(psd(n, "C")), 1)[0]
    assert slope == pytest.approx(-2.0, abs=1e-12)
    assert psd(0.2, "D", waviness=3.0) == pytest.approx(1024e-6 / 8.0, rel=1e-15)


def test_psd_rejects_invalid_frequency_and_class():
    """n must be finite and > 0; the class one of A..H; errors name the parameter."""
    for bad in (0.0, -1.0, np.nan, [0.1, 0.0]):
        with pytest.raises(ParameterError, match="'n'"):
            psd(bad)
    with pytest.raises(ParameterError, match="road_class"):
        psd(0.1, "Z")


@pytest.mark.parametrize("w", [0.5, 1.0, 1.0 + 1e-9, 1.5, 2.0, 2.5, 3.0])
def test_sigma_band_matches_numerical_integral(w):
    """sigma_band^2 equals int G_d dn by the trapezoid rule on a 200001-point log grid
    (integrand G(e^u) e^u in u; trapezoid error ~ (du)^2/12 * O(1) ~ 1e-11 relative, so
    rel 1e-6 is a safe bound).  Covers the w = 1 log case and w next to 1."""
    n1, n2 = 0.011, 2.83
    u = np.linspace(math.log(n1), math.log(n2), 200001)
    n = np.exp(u)
    var = np.trapezoid(psd(n, "C", waviness=w) * n, u)
    assert sigma_band("C", n1, n2, waviness=w) ** 2 == pytest.approx(var, rel=1e-6)


def test_sigma_band_closed_form_for_w2():
    """For w = 2 the RMS is sqrt(G_d(n0) n0^2 (1/n1 - 1/n2)) (model notes 5), to rounding."""
    expected = math.sqrt(256e-6 * 0.01 * (1 / 0.05 - 1 / 2.0))
    assert sigma_band("C", 0.05, 2.0) == pytest.approx(expected, rel=1e-14)


# --- the harmonic generator ---------------------------------------------------

def test_harmonic_layout_follows_the_formula():
    """n_k = n_min + (k + 1/2)/length, N = floor((n_max - n_min) length), a_k = sqrt(2 G dn),
    phases from default_rng(seed).uniform(0, 2 pi, N): checked to rounding (1e-15)."""
    spec = RoadSpec(length=400.0, seed=7)
    road = HarmonicRoad(spec)
    count = math.floor((2.83 - 0.011) * 400.0)
    assert road.n_harmonics == spec.n_harmonics == count
    k = np.arange(count)
    np.testing.assert_allclose(road.n, 0.011 + (k + 0.5) / 400.0, rtol=1e-15)
    np.testing.assert_allclose(road.amplitude, np.sqrt(2 * psd(road.n, "C") / 400.0), rtol=1e-15)
    assert np.array_equal(road.phase, np.random.default_rng(7).uniform(0, 2 * np.pi, count))
    assert spec.period == math.inf           # 0.011*400 + 1/2 = 4.9: not periodic
    assert RoadSpec(length=PERIODIC_LENGTH).period == PERIODIC_LENGTH


def test_periodic_profile_repeats():
    """With n_min*length + 1/2 integral the profile repeats after `length`: the 7th period,
    evaluated directly, equals the 1st (to 1e-10 sigma: the phase omega t ~ 2e4 rad carries
    ~1e-12 rad of rounding).  This is what allows the class tests to tile one period."""
    road = HarmonicRoad(RoadSpec(length=PERIODIC_LENGTH, speed=SPEED))
    t = np.arange(SAMPLES_PER_PERIOD) * DT
    later = road.height(t + 6 * PERIODIC_LENGTH / SPEED)
    np.testing.assert_allclose(later, road.height(t), rtol=0, atol=1e-10 * road.sigma)


@pytest.mark.parametrize("road_class", list(ROAD_CLASSES))
def test_generated_profile_passes_check_for_every_class(road_class):
    """A class-X profile passes check_profile as class X: band-averaged PSD within 15 % over
    0.05-2 cycles/m and RMS within 5 % of sigma_band(0.011, 2.83).

    Record: 20 periods (10 km) of an exactly periodic 500 m profile, one period evaluated and
    tiled (legitimate: test_periodic_profile_repeats).  Over whole periods the harmonic
    amplitudes are deterministic, so the measured band errors are ~0.2 % (a Welch estimate of a
    random record would scatter by ~1/sqrt(B D)); 15 % / 5 % are the checker's defaults.
    Also: the exact `sigma` (sqrt(sum a_k^2/2)) is within 1 % of sigma_band over the generator
    band (its midpoint-rule error is ~0.15 % for dn = 1/500)."""
    seed = list(ROAD_CLASSES).index(road_class)
    spec = RoadSpec(road_class=road_class, speed=SPEED, length=PERIODIC_LENGTH, seed=seed)
    h = np.tile(_one_period(spec), PERIODS)
    problems, stats = check_profile(h, DT, SPEED, road_class)
    assert problems == []
    assert stats["psd_max_rel_error"] <= 0.15
    assert abs(stats["rms"] / stats["rms_target"] - 1) <= 0.05
    assert stats["rms_target"] == sigma_band(road_class, *GENERATOR_BAND)
    assert np.all(stats["bins"] >= 3) and stats["n_lo"][0] == 0.05 and stats["n_hi"][-1] == 2.0
    sigma = HarmonicRoad(spec).sigma
    assert sigma == pytest.approx(sigma_band(road_class, *GENERATOR_BAND), rel=0.01)
    # over whole periods the record's RMS is the exact sigma (2 n_min length is integral)
    assert stats["rms"] == pytest.approx(sigma, rel=1e-9)


def test_profile_scales_with_class():
    """Same seed, other class: the profile is scaled by sqrt(G_d(n0) ratio) (rel 1e-13)."""
    c = _one_period(RoadSpec(road_class="C", length=PERIODIC_LENGTH))
    e = _one_period(RoadSpec(road_class="E", length=PERIODIC_LENGTH))
    np.testing.assert_allclose(e, 4.0 * c, rtol=1e-13, atol=1e-16)


def test_determinism_same_seed_identical_other_seed_different():
    """Two roads from equal specs give bit-identical arrays; another seed gives another profile."""
    spec = RoadSpec(seed=3)
    t1, h1, r1 = HarmonicRoad(spec).sample(2.0, 1e-3)
    t2, h2, r2 = HarmonicRoad(RoadSpec(seed=3)).sample(2.0, 1e-3)
    assert np.array_equal(t1, t2) and np.array_equal(h1, h2) and np.array_equal(r1, r2)
    _, h3, _ = HarmonicRoad(RoadSpec(seed=4)).sample(2.0, 1e-3)
    assert not np.array_equal(h1, h3)
    assert np.max(np.abs(h1 - h3)) > 0.1 * HarmonicRoad(spec).sigma


_DIGEST_CODE = """
import hashlib, numpy as np
from fmu_mount.physics.road import HarmonicRoad, RoadSpec
t, h, r = HarmonicRoad(RoadSpec(road_class="D", seed=11)).sample(2.0, 1e-3)
print(hashlib.sha256(h.tobytes() + r.tobytes()).hexdigest())
"""


def test_determinism_across_processes():
    """An FMU rebuilds the profile from its spec in another process: a fresh interpreter gives
    bit-identical heights and rates (sha256 of the bytes)."""
    t, h, r = HarmonicRoad(RoadSpec(road_class="D", seed=11)).sample(2.0, 1e-3)
    here = hashlib.sha256(h.tobytes() + r.tobytes()).hexdigest()
    out = subprocess.run([sys.executable, "-c", _DIGEST_CODE], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == here


def test_sample_grid_is_k_dt():
    """sample() uses t_k = k dt exactly (no running sum) and includes t = duration."""
    t, h, r = HarmonicRoad().sample(0.3, 0.1)
    assert np.array_equal(t, np.arange(4) * 0.1)
    t, _, _ = HarmonicRoad().sample(1.0, 1e-3)
    assert t.size == 1001 and np.array_equal(t, np.arange(1001) * 1e-3)


def test_rate_is_derivative_of_height():
    """rate(t) equals the central difference (h(t+d) - h(t-d))/(2d), d = 1e-5 s.  Error bound:
    truncation d^2/6 max|h'''| <= d^2/6 sum a_k omega_k^3 plus rounding ~ 4 eps sum a_k / (2d)
    (phase rounding included); the bound is ~1e-7 of the rate scale sum a_k omega_k."""
    road = HarmonicRoad(RoadSpec(road_class="E", seed=5))
    t = np.linspace(0.0, 30.0, 101)
    d = 1e-5
    numeric = (road.height(t + d) - road.height(t - d)) / (2 * d)
    a, w = road.amplitude, road.omega
    bound = d ** 2 / 6 * np.sum(a * w ** 3) + 8 * EPS * np.sum(a * (1 + w * 31.0)) / (2 * d)
    assert bound < 1e-6 * np.sum(a * w)
    np.testing.assert_allclose(road.rate(t), numeric, rtol=0, atol=bound)


def test_scalar_path_equals_array_path_bit_for_bit():
    """Scalar evaluation (one FMU step) and the chunked array path use the same operations in
    the same order (elementwise, then numpy's pairwise row sum), so they agree bit for bit;
    height_and_rate equals height and rate; the array shape is kept."""
    road = HarmonicRoad(RoadSpec(length=2000.0, seed=9))
    assert road._chunk < 500  # several chunks below
    t = np.linspace(0.0, 90.0, 400)  # two chunks
    h_arr, r_arr = road.height_and_rate(t)
    h_sc = np.array([road.height(x) for x in t])
    r_sc = np.array([road.rate(x) for x in t])
    both = np.array([road.height_and_rate(x) for x in t])
    assert np.array_equal(h_arr, h_sc) and np.array_equal(r_arr, r_sc)
    assert np.array_equal(both[:, 0], h_sc) and np.array_equal(both[:, 1], r_sc)
    assert np.array_equal(road.height(t), h_arr) and np.array_equal(road.rate(t), r_arr)
    assert isinstance(road.height(1.0), float) and isinstance(road.height(np.float64(1.0)), float)
    assert road.height(t.reshape(20, 20)).shape == (20, 20)
    with pytest.raises(ParameterError, match="'t'"):
        road.height(math.nan)


@pytest.mark.parametrize("changes, name", [
    ({"road_class": "Z"}, "road_class"),
    ({"speed": 0.0}, "speed"),
    ({"speed": math.nan}, "speed"),
    ({"speed": -5.0}, "speed"),
    ({"length": 0.0}, "length"),
    ({"length": 1e9}, "length"),
    ({"n_min": 0.0}, "n_min"),
    ({"n_min": 3.0}, "n_max"),
    ({"n_min": 1.0, "n_max": 1.0}, "n_max"),
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"waviness": 0.0}, "waviness"),
])
def test_invalid_spec_raises_naming_parameter(changes, name):
    """Every invalid RoadSpec raises ParameterError whose message names the parameter."""
    with pytest.raises(ParameterError, match=f"'{name}'") as info:
        RoadSpec(**changes)
    assert info.value.name == name


# --- the checker ----------------------------------------------------------------

@pytest.fixture(scope="module")
def class_c_record():
    spec = RoadSpec(road_class="C", speed=SPEED, length=PERIODIC_LENGTH, seed=1)
    return np.tile(_one_period(spec), PERIODS)


def test_checker_flags_wrong_class(class_c_record):
    """A class-C profile checked as class D (4x the PSD, 2x the RMS) fails in every band and
    in RMS; so does a profile built with the common upper-bound mistake (512e-6 for C: 2x PSD)."""
    problems, stats = check_profile(class_c_record, DT, SPEED, "D")
    assert len(problems) == len(stats["n"]) + 1
    assert any("RMS" in p for p in problems) and all("class D" in p for p in problems)
    assert np.allclose(stats["psd_rel_error"], -0.75, atol=0.02)
    problems, stats = check_profile(math.sqrt(2.0) * class_c_record, DT, SPEED, "C")
    assert problems and np.allclose(stats["psd_rel_error"], 1.0, atol=0.03)


def test_checker_flags_short_record_and_validates(class_c_record):
    """A record shorter than 8 periods of the lowest band is reported; a band above the spatial
    Nyquist frequency or a bad class raises ParameterError."""
    problems, _ = check_profile(class_c_record[:800], DT, SPEED, "C")
    assert any("too short" in p for p in problems)
    with pytest.raises(ParameterError, match="'band'"):
        check_profile(class_c_record, DT, SPEED, band=(0.05, 3.2))
    with pytest.raises(ParameterError, match="road_class"):
        check_profile(class_c_record, DT, SPEED, "Q")


def test_hann_main_lobe_bias_on_steep_slope(class_c_record):
    """Hann leakage on the n^-2 slope biases low bins up by about 1/P^2, P = periods of n in a
    segment.  Measured on a 10 km periodic record, bins around 0.05 cycles/m: +6..+10 % at
    P = 4, ~+1.6 % at P = 8, and |bias| < 1.5 % (the record's own scatter) at the default
    P = 32; the default nperseg is 32 periods rounded up to a power of two."""
    def bias(periods):
        nperseg = int(round(periods / (0.05 * SPEED * DT)))
        f, s = welch(class_c_record, DT, nperseg)
        n, g = f / SPEED, SPEED * s
        k = int(np.argmin(np.abs(n - 0.05)))
        return float(np.mean(g[k - 1:k + 2] / psd(n[k - 1:k + 2], "C")) - 1)
    assert 0.06 < bias(4) < 0.10
    assert 0.005 < bias(8) < 0.03
    assert abs(bias(32)) < 0.015
    _, stats = check_profile(class_c_record, DT, SPEED)
    assert stats["nperseg"] == 4096 and stats["segment_length"] >= 32 / 0.05


def test_welch_equals_scipy():
    """The numpy Welch equals scipy.signal.welch (Hann, 50 % overlap, constant detrend, density,
    one-sided) for even and odd nperseg, to 1e-12 relative (FFT rounding)."""
    signal = pytest.importorskip("scipy.signal")
    x = np.random.default_rng(0).standard_normal(20000) + 0.3
    for nperseg in (1024, 1001, 20000):
        f, s = welch(x, 2e-3, nperseg)
        f_ref, s_ref = signal.welch(x, fs=500.0, nperseg=nperseg)
        np.testing.assert_allclose(f, f_ref, rtol=1e-14)
        np.testing.assert_allclose(s, s_ref, rtol=1e-12, atol=0)


# --- filtered white noise ------------------------------------------------------------

def test_filtered_white_noise_recursion_is_exact_ar1():
    """The blocked vectorised recursion equals a plain AR(1) filter (scipy lfilter) of the same
    noise to 1e-12 of the stationary RMS (block length keeps rho^-j <= 2^10)."""
    signal = pytest.importorskip("scipy.signal")
    spec = RoadSpec(speed=SPEED, seed=3)
    dt = 2e-3
    t, h = filtered_white_noise(spec, 200.0, dt)
    a = 2 * math.pi * 0.011 * SPEED
    sigma_s = 2 * math.pi * N0 * math.sqrt(256e-6 * SPEED) / (2 * math.sqrt(a))
    rho = math.exp(-a * dt)
    xi = np.random.default_rng(3).standard_normal(t.size)
    u = xi * sigma_s * math.sqrt(1 - rho ** 2)
    ref = signal.lfilter([1.0], [1.0, -rho], u[1:], zi=[rho * sigma_s * xi[0]])[0]
    assert h[0] == sigma_s * xi[0]
    np.testing.assert_allclose(h[1:], ref, rtol=0, atol=1e-12 * sigma_s)


def test_filtered_white_noise_spectrum_and_noise_variance():
    """Filtered white noise with discrete noise variance 1/(2 dt) (one-sided unit PSD) has the
    ISO level: over 0.2-2 cycles/m (where n00 = 0.011 changes G by < 0.4 %) the band-averaged
    PSD is within 5 % of the target, and the whole check passes with the default 15 %
    (40 km record: band scatter ~1/sqrt(B D) <= 4.4 %, OU roll-off -4.6 % at 0.05 cycles/m).
    Its RMS is the OU value b/(2 sqrt a) within 5 % (scatter of a 2000 s record with
    correlation time 1/a = 0.7 s: ~1.4 %), which is 1.255 x sigma_band(0.011, 2.83) because
    the OU spectrum keeps power below 0.011 cycles/m (variance G_d(n0) n0^2 pi / (2 n00)), so
    the checker's RMS item fails by design and is excluded here.  An Euler recursion driven
    by variance 1/dt (the common mistake) gives 2x the PSD."""
    signal = pytest.importorskip("scipy.signal")
    dt = 2e-3
    a = 2 * math.pi * 0.011 * SPEED
    spec = RoadSpec(road_class="C", speed=SPEED, seed=2)
    t, h = filtered_white_noise(spec, 40000.0 / SPEED, dt)
    problems, stats = check_profile(h, dt, SPEED, "C")
    assert [p for p in problems if not p.startswith("RMS")] == []
    sigma_s = 2 * math.pi * N0 * math.sqrt(256e-6 * SPEED) / (2 * math.sqrt(a))
    assert stats["rms"] == pytest.approx(sigma_s, rel=0.05)
    assert sigma_s / stats["rms_target"] == pytest.approx(
        math.sqrt(math.pi / (2 * 0.011) / (1 / 0.011 - 1 / 2.83)), rel=1e-12)
    high = stats["n"] > 0.2
    ratio = np.mean(stats["G_measured"][high] / stats["G_target"][high])
    assert ratio == pytest.approx(1.0, abs=0.05)
    b = 2 * math.pi * N0 * math.sqrt(256e-6 * SPEED)
    w = np.random.default_rng(2).standard_normal(t.size) * math.sqrt(1.0 / dt)
    euler = signal.lfilter([b * dt], [1.0, -(1.0 - a * dt)], w)
    _, stats_wrong = check_profile(euler, dt, SPEED, "C")
    ratio_wrong = np.mean(stats_wrong["G_measured"][high] / stats_wrong["G_target"][high])
    assert ratio_wrong == pytest.approx(2.0, rel=0.05)


def test_filtered_white_noise_requires_slope_two():
    """The OU filter has slope -2 only: a spec with waviness != 2 is refused."""
    with pytest.raises(ParameterError, match="waviness"):
        filtered_white_noise(RoadSpec(waviness=2.5), 1.0, 1e-3)
