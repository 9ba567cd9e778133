"""fit_mount: honest standard errors, refused parameter choices, time series against the table."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fmu_mount.fit import FitError, MeasuredTable, fit_mount, read_time_series
from fmu_mount.fit.estimate import model_stiffness
from fmu_mount.physics.amplitude import harmonic_balance
from fmu_mount.physics.flat import mount_from_flat
from fmu_mount.physics.mount import loss_angle_deg

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from make_rig_data import AMPLITUDES, FREQUENCIES, TRUE_VALUES  # noqa: E402

FREE = ("K_r", "B_r", "C_u", "C_L", "eta", "channel_loss_coefficient")


def noisy_table(K, f, X, rng, sigma_k=0.01, sigma_deg=0.5):
    return MeasuredTable(f, X, np.abs(K) * (1 + sigma_k * rng.standard_normal(f.size)),
                         loss_angle_deg(K) + sigma_deg * rng.standard_normal(f.size))


@pytest.fixture(scope="module")
def grid():
    f, X = np.tile(FREQUENCIES, len(AMPLITUDES)), np.repeat(AMPLITUDES, FREQUENCIES.size)
    return f, X, model_stiffness(TRUE_VALUES, f, X, amplitude_model="describing")


@pytest.mark.slow
def test_standard_errors_are_honest(grid):
    """Monte Carlo: 16 noise draws on the describing-function model (data and fit the same model, so the
    scatter is noise only), fitted from the truth.  The pulls (fitted - true)/se of 6 parameters x 16 draws
    have RMS 1 if the standard errors are honest; its sampling error at 96 (correlated) pulls is about 0.1,
    so 0.7-1.35 is a ~3-sigma band.  The residual variance factor averages 1 (sigma 0.13/4 at 114 dof)."""
    f, X, K = grid
    rng = np.random.default_rng(2026)
    pulls, s2 = [], []
    for _ in range(16):
        r = fit_mount(noisy_table(K, f, X, rng), base_values=TRUE_VALUES, free=FREE, amplitude_model="describing")
        pulls += [(p["value"] - TRUE_VALUES[n]) / p["standard_error"] for n, p in r.parameters.items()]
        s2.append(r.model["residual_variance_factor"])
    rms = math.sqrt(np.mean(np.square(pulls)))
    assert 0.7 < rms < 1.35, rms
    assert 0.85 < np.mean(s2) < 1.15


def test_recovery_from_two_x_off_with_the_fast_model(grid):
    """From every free value 2x off (alternately up and down): the same optimum as from the truth, and
    each parameter within 3 standard errors of the truth."""
    f, X, K = grid
    table = noisy_table(K, f, X, np.random.default_rng(7))
    start = {**TRUE_VALUES, **{n: TRUE_VALUES[n] * (2.0 if k % 2 else 0.5) for k, n in enumerate(FREE)}}
    r = fit_mount(table, base_values=start, free=FREE, amplitude_model="describing")
    r0 = fit_mount(table, base_values=TRUE_VALUES, free=FREE, amplitude_model="describing")
    for n, p in r.parameters.items():
        assert p["value"] == pytest.approx(r0.parameters[n]["value"], rel=1e-6), n
        assert abs(p["value"] - TRUE_VALUES[n]) < 3 * p["standard_error"], n


def test_a_free_start_of_zero_starts_at_a_documented_value(grid):
    f, X, K = grid
    table = noisy_table(K, f, X, np.random.default_rng(3))
    r = fit_mount(table, base_values={**TRUE_VALUES, "channel_loss_coefficient": 0.0}, free=FREE,
                  amplitude_model="describing")
    assert r.parameters["channel_loss_coefficient"]["start"] == 1.0
    assert abs(r.parameters["channel_loss_coefficient"]["value"] - 1.2) < 3 * r.parameters[
        "channel_loss_coefficient"]["standard_error"]


@pytest.mark.parametrize("free, match", [
    (("A_p", "C_u", "C_L", "rho", "eta", "channel_loss_coefficient"), "A_p cannot be fitted together with"),
    (("K_r", "I_d"), "decoupler is off"),
    (("K_r", "K_r"), "each parameter once"),
    (("n_channels",), "not fittable"),
    (("cavitation",), "not fittable"),
    (("channel[1].area",), "not fittable"),
    (("stiffness",), "unknown parameter"),
])
def test_refused_parameter_choices(grid, free, match):
    f, X, K = grid
    with pytest.raises(FitError, match=match):
        fit_mount(MeasuredTable(f, X, np.abs(K), loss_angle_deg(K)), base_values=TRUE_VALUES, free=free)


def test_an_infinite_start_is_refused(grid):
    f, X, K = grid
    with pytest.raises(FitError, match="'C_L': its start inf is not finite"):
        fit_mount(MeasuredTable(f, X, np.abs(K), loss_angle_deg(K)), base_values={**TRUE_VALUES, "C_L": math.inf},
                  free=("K_r", "C_L"))


def test_a_combination_the_jacobian_cannot_separate_is_refused():
    """A lower chamber so compliant that A_p^2/C_L is 1e-10 of K_r: A_p, C_u, rho and eta are then exactly
    degenerate except through C_L (fixed), which the structural rule lets through (C_L is fixed); the
    Jacobian's singular values catch it."""
    values = {**TRUE_VALUES, "C_L": 1e3, "channel_loss_coefficient": 0.0}
    f = FREQUENCIES
    K = model_stiffness(values, f, 1e-3)
    with pytest.raises(FitError, match="cannot separate A_p, C_u, rho, eta"):
        fit_mount(MeasuredTable(f, np.full(f.size, 1e-3), np.abs(K), loss_angle_deg(K)), base_values=values,
                  free=("A_p", "C_u", "rho", "eta"))


def test_too_few_points_and_no_convergence(grid):
    f, X, K = grid
    small = MeasuredTable(f[:5], X[:5], np.abs(K[:5]), loss_angle_deg(K[:5]), source="small.csv")
    with pytest.raises(FitError, match=r"small.csv: 5 points, fewer than the 6 free parameters"):
        fit_mount(small, base_values=TRUE_VALUES, free=FREE)
    table = noisy_table(K, f, X, np.random.default_rng(1))
    start = {**TRUE_VALUES, "K_r": 2 * TRUE_VALUES["K_r"]}
    with pytest.raises(FitError, match="no convergence"):
        fit_mount(table, base_values=start, free=FREE, amplitude_model="describing", max_nfev=2)


def record(mount, f, X, cycles=16):
    """A dwell record: the steady periodic response of the harmonic balance (32 harmonics, sampled at its
    256 points per period, tiled over ``cycles``) plus a start-up transient of 30 % of the force amplitude
    at 1.37 f decaying as exp(-f t), which the reader must skip (after its 10 settling cycles it is
    1.4e-5 of the force; without the skip it would shift K* by about 1e-2)."""
    sol = harmonic_balance(mount, f, X)
    n = sol.t.size
    t = np.arange(cycles * n + 1) / (n * f)
    F = np.resize(sol.outputs[0], t.size)
    F = F + 0.3 * abs(sol.K) * X * np.exp(-f * t) * np.sin(2 * math.pi * 1.37 * f * t)
    return t, X * np.sin(2 * math.pi * f * t), F


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    """10 dwells (5 frequencies x 0.3, 1 mm) of the example mount as time_s,x_m,F_N files."""
    from fmu_mount._io import write_csv

    folder = tmp_path_factory.mktemp("records")
    mount = mount_from_flat(TRUE_VALUES)
    points = [(f, X) for X in (3e-4, 1e-3) for f in (3.0, 9.0, 14.0, 20.0, 35.0)]
    for k, (f, X) in enumerate(points):
        t, x, F = record(mount, f, X)
        write_csv(folder / f"dwell_{k:02d}.csv", ["time_s", "x_m", "F_N"], zip(t, x, F), cell=lambda v: repr(float(v)))
    return folder, points


def test_record_first_harmonic_matches_the_harmonic_balance(records):
    """The reader skips the transient and finds the steady first harmonic: within 1e-5 of the harmonic
    balance in |K*| and 1e-3 deg; the estimated frequency and amplitude within 1e-7."""
    folder, points = records
    table = read_time_series(folder)
    mount = mount_from_flat(TRUE_VALUES)
    for i, (f, X) in enumerate(points):
        K = harmonic_balance(mount, f, X).K
        assert table.frequency_hz[i] == pytest.approx(f, rel=1e-7)
        assert table.amplitude_m[i] == pytest.approx(X, rel=1e-7)
        assert table.stiffness_n_per_m[i] == pytest.approx(abs(K), rel=1e-5)
        assert table.loss_angle_deg[i] == pytest.approx(float(loss_angle_deg(K)), abs=1e-3)


def test_time_series_and_table_give_the_same_fit(records):
    """The same dwells as records and as a table of their harmonic-balance first harmonics, fitted from the
    same start (2x off): the same values within 1e-4 (the records' transient leaves ~1e-5)."""
    folder, points = records
    f, X = map(np.array, zip(*points))
    K = model_stiffness(TRUE_VALUES, f, X, harmonics=32)
    free = ("K_r", "C_u", "eta", "channel_loss_coefficient")
    start = {**TRUE_VALUES, "K_r": 6.4e5, "C_u": 2.25e-11, "eta": 0.06, "channel_loss_coefficient": 0.6}
    a = fit_mount(read_time_series(folder), base_values=start, free=free)
    b = fit_mount(MeasuredTable(f, X, np.abs(K), loss_angle_deg(K)), base_values=start, free=free)
    for n in free:
        assert a.parameters[n]["value"] == pytest.approx(b.parameters[n]["value"], rel=1e-4), n
        assert b.parameters[n]["value"] == pytest.approx(TRUE_VALUES[n], rel=1e-4), n


@pytest.mark.parametrize("extra, free, model, match", [
    ({"decoupler_mode": "limited"}, FREE, "describing", "with decoupler_mode 'limited': the describing function "
                                                        "models neither"),
    ({"cavitation": "on"}, FREE, "describing", "with cavitation 'on': the describing function models neither"),
    ({}, ("K_r", "cavitation_width"), "harmonic_balance", "'cavitation_width': cavitation is 'off', not 'on'"),
    ({"decoupler_mode": "linear"}, ("K_r", "decoupler_free_volume"), "harmonic_balance",
     "'decoupler_free_volume': decoupler_mode is 'linear', not 'limited'"),
])
def test_terms_the_fit_does_not_model_are_refused(grid, extra, free, model, match):
    f, X, K = grid
    with pytest.raises(FitError, match=match):
        fit_mount(MeasuredTable(f, X, np.abs(K), loss_angle_deg(K)), base_values={**TRUE_VALUES, **extra}, free=free,
                  amplitude_model=model)


def test_an_infinitely_compliant_lower_chamber_is_written():
    """C_L = inf (fixed) is a valid mount: fit.json writes it as "inf", parameters.toml as TOML's inf."""
    import json
    import tomllib

    from fmu_mount.fit import parameter_set_toml

    values = {**TRUE_VALUES, "C_L": math.inf, "channel_loss_coefficient": 0.0}
    K = model_stiffness(values, FREQUENCIES, 1e-3)
    r = fit_mount(MeasuredTable(FREQUENCIES, np.full(FREQUENCIES.size, 1e-3), np.abs(K), loss_angle_deg(K)),
                  base_values={**values, "K_r": 4e5}, free=("K_r", "C_u", "eta"))
    assert json.loads(r.to_json())["values"]["C_L"] == "inf"
    assert tomllib.loads(parameter_set_toml(r.values))["C_L"] == math.inf
    assert r.parameters["K_r"]["value"] == pytest.approx(TRUE_VALUES["K_r"], rel=1e-9)
