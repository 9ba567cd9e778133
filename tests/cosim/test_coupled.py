"""Co-simulation of road + quarter car + mount against the monolithic reference of the same physics."""
import numpy as np
import pytest

from fmu_mount.cosim.coupled import coupled_cosimulation, monolithic_reference

pytestmark = pytest.mark.fmu

ROAD = {"road_class": "C", "speed": 20.0, "seed": 1}
REF_DT = 5e-5  # reference grid: exact for inputs linear between samples; road interpolation error
# at 57 Hz (n_max V) is (w dt)^2/8 ~ 4e-4 of the smallest harmonics, ~1e-6 of the RMS response


def rel_rms_error(r, ref, key_cosim, key_ref, dt):
    every = int(round(dt / REF_DT))
    a = r[key_cosim]
    b = ref[key_ref][::every][:a.size]
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


@pytest.fixture(scope="module")
def reference():
    return monolithic_reference(3.0, REF_DT, road=ROAD)


def run(fmu_dir, dt, T=3.0, algorithm="gauss-seidel"):
    sim = coupled_cosimulation(fmu_dir, road=ROAD, step_size=dt, algorithm=algorithm)
    return sim.run(T, [("mount", "F"), ("car", "a_e")])


def test_converges_to_monolithic_reference(fmu_dir, reference):
    """Class C road, 3 s: RMS error of F and of the engine acceleration, relative to their RMS.

    Targets: < 1 % at 1 ms and < 0.1 % at 0.1 ms (the brief), and convergence at least first order
    (log-log slope >= 0.9 between 1 ms and 0.25 ms; the couplings hold F and h to first order
    via their rates, so the measured slope is above 1)."""
    errors = {}
    for dt in (1e-3, 5e-4, 2.5e-4):
        r = run(fmu_dir, dt)
        errors[dt] = (rel_rms_error(r, reference, "mount.F", "F", dt),
                      rel_rms_error(r, reference, "car.a_e", "a_e", dt))
    for k in range(2):
        slope = np.log2(errors[1e-3][k] / errors[2.5e-4][k]) / 2
        assert slope >= 0.9, (errors, slope)
    assert max(errors[1e-3]) < 0.01, errors
    r = run(fmu_dir, 1e-4, T=1.5)
    fine = (rel_rms_error(r, reference, "mount.F", "F", 1e-4), rel_rms_error(r, reference, "car.a_e", "a_e", 1e-4))
    assert max(fine) < 0.001, fine


def test_gauss_seidel_not_worse_than_jacobi(fmu_dir, reference):
    """At 1 ms the Gauss-Seidel order (vehicle, mount, force fed back) is at least as accurate as
    Jacobi (both first-order schemes; GS uses the vehicle's new motion in the mount's step)."""
    gs = rel_rms_error(run(fmu_dir, 1e-3, 1.0), reference, "mount.F", "F", 1e-3)
    ja = rel_rms_error(run(fmu_dir, 1e-3, 1.0, "jacobi"), reference, "mount.F", "F", 1e-3)
    assert gs <= ja * 1.05, (gs, ja)
