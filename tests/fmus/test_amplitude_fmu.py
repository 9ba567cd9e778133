"""The HydraulicMount FMU with the amplitude-dependent terms against the physics core's first-harmonic
stiffness.  The FMU folder comes from the ``mount_fmu_dir`` fixture (by default the session's
pythonfmu FMUs): override it to run the same test on another build of HydraulicMount.fmu (e.g. the
native FMUs in build/fmus-native/)."""
import math

import numpy as np
import pytest

from fmu_mount.physics import mount_from_flat
from fmu_mount.physics.amplitude import harmonic_balance
from fmu_mount.rig import dwell


@pytest.fixture(scope="module")
def mount_fmu_dir(fmu_dir):
    return fmu_dir


@pytest.mark.parametrize("flat", [{"channel_loss_coefficient": 1.5},
                                  {"channel_loss_coefficient": 1.5, "cavitation": "on"}],
                         ids=["K=1.5", "K=1.5+cavitation"])
@pytest.mark.slow
def test_sine_dwell_matches_the_amplitude_stiffness(mount_fmu_dir, flat):
    """1 mm sine dwells (communication step = internal step 1e-4 s, 0.5 s and >= 10 cycles to settle,
    5 cycles fitted) agree with the harmonic balance within the issue's 0.5 % and 0.5 deg
    (measured: 7e-6 and 2e-4 deg: RK4 at 1e-4 s and the 32-harmonic balance are both far inside)."""
    m = mount_from_flat(flat)
    for f in (5.0, 15.0, 40.0):
        r = dwell(mount_fmu_dir / "HydraulicMount.fmu", f, 1e-3, parameters=flat, dt=1e-4, settle_cycles=10,
                  min_settle_s=0.5)
        s = harmonic_balance(m, f, 1e-3)
        assert abs(r.dynamic_stiffness_n_per_m / s.dynamic_stiffness_n_per_m - 1) < 5e-3, f
        assert abs(r.loss_angle_deg - s.loss_angle_deg) < 0.5, f


def test_zero_loss_coefficient_set_explicitly_is_bit_identical(mount_fmu_dir):
    """channel_loss_coefficient = 0 and cavitation = off set on the FMU give the default run's bits."""
    kw = dict(dt=1e-3, settle_cycles=2, measure_cycles=2)
    a = dwell(mount_fmu_dir / "HydraulicMount.fmu", 10.0, 1e-3, **kw)
    b = dwell(mount_fmu_dir / "HydraulicMount.fmu", 10.0, 1e-3, parameters={
        "channel_loss_coefficient": 0.0, "cavitation": "off", "p_atm": 9e4}, **kw)
    assert np.array_equal(a.trace["F"], b.trace["F"])


def test_cavitation_limit_in_the_fmu(mount_fmu_dir):
    """A 3 mm, 15 Hz dwell with cavitation on: p1 never falls below p_vapour - p_atm (to 1e-6 Pa,
    the rounding of p1 near the limit), where the linear mount's p1 reaches about -5e5 Pa."""
    from fmu_mount.cosim.drive import drive_fmu

    flat = {"cavitation": "on"}
    w = 2 * math.pi * 15.0
    t = 1e-4 * np.arange(4001)
    res = drive_fmu(mount_fmu_dir / "HydraulicMount.fmu", 1e-4, 4000, parameters=flat,
                    inputs={"x": 3e-3 * np.sin(w * t), "v": 3e-3 * w * np.cos(w * t)}, outputs=["p1"],
                    name="HydraulicMount")
    p_min = mount_from_flat(flat).params.p_min
    assert res["p1"].min() >= p_min - 1e-6 and res["p1"].min() < p_min + 1e3
