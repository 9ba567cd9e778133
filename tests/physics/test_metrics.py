"""Metrics: definitions checked on signals with known values."""
import numpy as np
import pytest

from fmu_mount.physics import ParameterError
from fmu_mount.physics.metrics import T_a, T_xe_yc, overshoot, peak, rms, settling_time, undershoot


def test_rms_and_peak_of_sine():
    """A whole number of periods of A sin: RMS = A/sqrt 2 (to rounding of the sum), peak = A (sampled at the crest)."""
    t = np.arange(4000) / 4000
    y = 3.0 * np.sin(2 * np.pi * 5 * t)
    assert rms(y) == pytest.approx(3 / np.sqrt(2), rel=1e-12)
    assert peak(y) == pytest.approx(3.0, rel=1e-12)


def test_overshoot_and_settling_of_second_order_step():
    """Unit step of a z = 0.2 second-order system: overshoot exp(-pi z / sqrt(1 - z^2)) = 0.5266;
    2 % settling near 4/(z w) (the envelope bound); sampled finely enough for 1e-4 accuracy."""
    z, w = 0.2, 10.0
    t = np.linspace(0, 10, 200001)
    wd = w * np.sqrt(1 - z * z)
    y = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t))
    assert overshoot(y, 1.0) == pytest.approx(np.exp(-np.pi * z / np.sqrt(1 - z * z)), abs=1e-4)
    ts = settling_time(t, y, 1.0, 0.02)
    assert 1.5 < ts < 4 / (z * w) * 1.05
    assert undershoot(y, 1.0) > 0
    assert overshoot(np.minimum(y, 1.0), 1.0) == 0.0


def test_transmissibilities():
    a_b = np.sin(np.linspace(0, 20, 1000))
    assert T_a(2 * a_b, a_b) == pytest.approx(2.0)
    assert T_xe_yc(1.5 * a_b, a_b) == pytest.approx(0.5)
    with pytest.raises(ParameterError, match="y"):
        rms([])
    with pytest.raises(ParameterError, match="final"):
        overshoot([0, 1], 0.0)


def test_fit_harmonic_recovers_amplitude_and_phase():
    """Whole periods of 2.5 sin(w t + 0.7) + 0.3: the least-squares fit is exact (rounding)."""
    from fmu_mount.physics.metrics import fit_harmonic

    t = np.arange(2000) * 1e-4
    y = 2.5 * np.sin(2 * np.pi * 15 * t + 0.7) + 0.3
    amp, offset = fit_harmonic(t, y, 15.0)
    assert abs(amp) == pytest.approx(2.5, rel=1e-12)
    assert np.angle(amp) == pytest.approx(0.7, abs=1e-12)
    assert offset == pytest.approx(0.3, abs=1e-12)
