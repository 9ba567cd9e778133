"""The fixed-step master: time grid, consistent start, labelled rows, named errors."""
import numpy as np
import pytest

from fmu_mount.cosim import Component, Connection, CoSimulation, CosimError
from fmu_mount.cosim.coupled import coupled_cosimulation

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_time_is_k_dt_and_rows_are_labelled(fmu_dir, algorithm):
    """Row k is at exactly k*dt (computed, not summed) and holds the values after the exchange at t_k.

    Connected values agree in every row, except that Jacobi transfers all outputs read *before* any input
    is set (as libcosim does), so the car's F is the mount's force at the held displacement; Gauss-Seidel
    transfers in order, so there the force fed back reflects the new displacement."""
    sim = coupled_cosimulation(fmu_dir, road={"seed": 3}, step_size=1e-3, algorithm=algorithm)
    r = sim.run(0.3, [("road", "h"), ("car", "h"), ("car", "x"), ("mount", "x"), ("mount", "F"), ("car", "F")])
    assert np.array_equal(r["time"], 1e-3 * np.arange(301))
    # after every exchange the connected values agree: the rows are consistent snapshots at t_k
    np.testing.assert_array_equal(r["road.h"], r["car.h"])
    np.testing.assert_array_equal(r["car.x"], r["mount.x"])
    if algorithm == "gauss-seidel":
        np.testing.assert_array_equal(r["mount.F"], r["car.F"])
    else:
        assert not np.array_equal(r["mount.F"], r["car.F"])


def test_consistent_start_with_gravity(fmu_dir):
    """Car started at rest under gravity with the mount in 'equilibrium' initial state at x = 0: before
    the first step the coupling values are already exchanged (F of the mount reaches the car)."""
    sim = coupled_cosimulation(fmu_dir, car={"start": "rest"}, mount={"initial_state": "equilibrium"},
                               step_size=1e-3)
    r = sim.run(0.01, [("mount", "F"), ("car", "F"), ("car", "x"), ("mount", "x")])
    assert r["car.F"][0] == r["mount.F"][0] and r["car.x"][0] == r["mount.x"][0]


def test_configuration_errors_are_named(fmu_dir):
    comp = Component("mount", str(fmu_dir / "HydraulicMount.fmu"))
    with pytest.raises(CosimError, match="step_size"):
        CoSimulation([comp], [], 0.0)
    with pytest.raises(CosimError, match="algorithm"):
        CoSimulation([comp], [], 1e-3, algorithm="newton")
    with pytest.raises(CosimError, match="unknown component 'car'"):
        CoSimulation([comp], [Connection("car", "x", "mount", "x")], 1e-3)
    with pytest.raises(CosimError, match="unique"):
        CoSimulation([comp, comp], [], 1e-3)
    sim = CoSimulation([comp], [], 1e-3)
    with pytest.raises(CosimError, match="whole number of steps"):
        sim.run(0.0105, [("mount", "F")])
    with pytest.raises(CosimError, match="no variable 'G'"):
        CoSimulation([comp], [], 1e-3).run(0.01, [("mount", "G")])
    with pytest.raises(CosimError, match="does not exist"):
        CoSimulation([Component("m", "/nonexistent.fmu")], [], 1e-3).run(0.01, [("m", "F")])
