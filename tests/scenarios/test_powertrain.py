"""Scenario kind ``powertrain`` (issue 19): the co-simulated idle forces against the frequency-domain
solution, the modes in summary.json against the physics and an independent eigen solution, and every
bad input as one line with exit code 2.

Why the co-simulation can be held to 1 % / 2 %: the shipped scenarios step at 1e-4 s (the mounts'
internal RK4 step), where the Gauss-Seidel coupling with the forces held to first order (F + F_rate
tau) is within about 0.03 % of the frequency-domain solution (measured: 1e-3 s gives up to 0.9 %, 5e-4 s
0.3 %: the coupling error falls with the step).  The run is 8 s, the amplitudes are fitted over the
100 whole periods of 25 Hz after discard_s = 4 s: the start-up transient of the lightly damped rubber
modes has decayed there to below 0.05 % of the steady forces (a 4 s run with 2 s discarded left 0.3 %).
"""
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from fmu_mount.cli import main
from fmu_mount.physics import idle_example
from fmu_mount.physics.powertrain import COORDINATES
from fmu_mount.scenarios import load_scenario
from fmu_mount.scenarios.powertrain import CASE
from fmu_mount.scenarios.runner import run_scenario

pytestmark = pytest.mark.fmu

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = {"powertrain_idle": ("engine",), "powertrain_two_hydraulic": ("engine", "transmission")}


@pytest.fixture(scope="module", params=sorted(SCENARIOS))
def run(request, native_fmu_dir, tmp_path_factory):
    name = request.param
    out = tmp_path_factory.mktemp(name)
    summary = run_scenario(load_scenario(ROOT / "scenarios" / f"{name}.toml"), out, native_fmu_dir,
                           show_progress=False)
    return name, summary, out


def test_idle_forces_match_the_frequency_domain_solution(run):
    """Hydraulic main axes within 1 %, every other component above 2 N within 2 % (issue 19)."""
    name, summary, _ = run
    hydraulic = SCENARIOS[name]
    exact = idle_example(hydraulic).frequency_response(25.0, 40.0).force_amplitudes
    cosim = summary["metrics"][CASE]["transmitted_force_amplitude_N"]
    assert set(cosim) == {"engine", "transmission", "torque_rod"}
    checked = 0
    for mount, amps in cosim.items():
        for axis, (a, e) in enumerate(zip(amps, exact[mount])):
            if axis == 2 and mount in hydraulic:
                assert a == pytest.approx(e, rel=0.01), (mount, axis)
            elif e > 2.0:
                assert a == pytest.approx(e, rel=0.02), (mount, axis)
            else:
                continue
            checked += 1
    assert checked >= 5
    assert summary["metrics"][CASE]["transmitted_force_amplitude_N_exact"] == {
        n: pytest.approx(list(v), rel=1e-12) for n, v in exact.items()}


def test_modes_in_summary_are_the_physics_and_an_independent_eigen_solution(run):
    name, summary, out = run
    pt = idle_example(SCENARIOS[name])
    metrics = summary["metrics"][CASE]
    assert metrics["modes_static"] == [m.as_dict() for m in pt.modes_static()]
    assert metrics["modes_dynamic"] == [m.as_dict() for m in pt.modes_dynamic()]
    # independent: scipy's generalized symmetric eigensolver on (K, M) with K*(0) on the hydraulic axes
    K, M = pt.stiffness_matrix(), pt.mass_matrix()
    lam, phi = scipy.linalg.eigh(K, M)
    for mode, lam_j, phi_j in zip(metrics["modes_static"], lam, phi.T):
        assert mode["frequency_Hz"] == pytest.approx(math.sqrt(lam_j) / (2 * math.pi), rel=2e-3)
        ked = 100 * phi_j * (M @ phi_j) / (phi_j @ M @ phi_j)
        assert np.max(np.abs(np.array(mode["ked_percent"]) - ked)) < 1.0
    tra = metrics["torque_roll_axis"]
    direction = np.linalg.solve(pt.inertia, [0.0, 1.0, 0.0])
    assert tra["direction"] == pytest.approx(list(direction / np.linalg.norm(direction)), abs=1e-12)
    table = (out / "modes.md").read_text()
    assert f"{metrics['modes_static'][0]['frequency_Hz']:.3f}" in table and "modes_dynamic" in table


def test_run_folder_holds_the_time_series_and_the_isolation_curve(run):
    name, summary, out = run
    assert set(summary["files"]) == {"timeseries_powertrain.csv", "modes.md", "isolation.csv", "mount_forces.png",
                                     "isolation.png", "summary.json"}
    assert all((out / f).is_file() for f in summary["files"])
    head = (out / "timeseries_powertrain.csv").read_text().split("\n", 1)[0].split(",")
    assert head[:2] == ["time", "torque"] and "engine.F_body_z" in head and "torque_rod.F_body_x" in head
    data = np.loadtxt(out / "isolation.csv", delimiter=",", skiprows=1)
    assert data[0, 0] == 5.0 and data[-1, 0] == 50.0
    at25 = data[np.argmin(np.abs(data[:, 0] - 25.0))]
    assert at25[3] == pytest.approx(summary["metrics"][CASE]["transmitted_force_amplitude_N_exact"]["engine"][2],
                                    rel=1e-9)
    assert summary["runtime"] == "native" and summary["cases"] == [CASE]


# ------------------------------------------------------------------ bad input: one line, exit 2
def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


IDLE = (ROOT / "scenarios" / "powertrain_idle.toml").read_text()
FIFTH = """
[[mounts]]
name = "extra{k}"
position_m = [0.0, 0.0, 0.0]
stiffness_n_per_m = [1.0, 1.0, 1.0]
damping_n_s_per_m = [0.0, 0.0, 0.0]
"""
BAD = {
    "five mounts": (IDLE.replace("[excitation]", FIFTH.format(k=1) + FIFTH.format(k=2) + "\n[excitation]"),
                    "mounts: has 5 entries; the Powertrain FMU supports 1 to 4"),
    "singular inertia": (_edit(IDLE, "[-0.6, 0.0, 6.0]]", "[-0.6, 0.0, 0.05]]"),
                         "powertrain.inertia_kg_m2"),
    "not symmetric": (_edit(IDLE, "[-0.6, 0.0, 6.0]]", "[0.6, 0.0, 6.0]]"), "powertrain.inertia_kg_m2"),
    "not a matrix": (_edit(IDLE, "[-0.6, 0.0, 6.0]]", "[-0.6, 0.0]]"), "powertrain.inertia_kg_m2 = "),
    "zero mass": (_edit(IDLE, "mass_kg = 150.0", "mass_kg = 0.0"), "powertrain.mass_kg = 0.0 must be a finite number > 0"),
    "negative stiffness": (_edit(IDLE, "[2.5e5, 3.0e4, 3.0e4]", "[2.5e5, -3.0e4, 3.0e4]"),
                           "mounts[2].stiffness_n_per_m[1] = -30000.0 must be a finite number >= 0 (N/m)"),
    "duplicate name": (_edit(IDLE, 'name = "torque_rod"', 'name = "engine"'),
                       "mounts[2].name = 'engine' repeats"),
    "unknown mount in an output": (IDLE + 'variables = ["gearbox.F"]\n',
                                   "outputs.variables[0] = 'gearbox.F': no component 'gearbox'"),
    "rubber mount in an output": (IDLE + 'variables = ["transmission.F"]\n',
                                  "outputs.variables[0] = 'transmission.F': no component 'transmission'"),
    "unknown mount parameter": (_edit(IDLE, 'design = "C1"', 'design = "C1"\nmount = {K_rr = 1.0}'),
                                "mounts[0].mount.K_rr: is not a parameter of HydraulicMount.fmu"),
    "bad mount parameter value": (_edit(IDLE, 'design = "C1"', 'design = "C1"\nmount = {C_u = 0.0}'),
                                  "mounts[0].mount.C_u"),
    "design of a rubber mount": (_edit(IDLE, "[120.0, 100.0, 200.0]", '[120.0, 100.0, 200.0]\ndesign = "C4"'),
                                 "mounts[1].design: applies to a hydraulic mount only"),
    "unknown design": (_edit(IDLE, 'design = "C1"', 'design = "C10"'), "mounts[0].design = 'C10' is unknown"),
    "designs of another kind": ('designs = ["C4"]\n' + IDLE, "designs: is not used by kind 'powertrain'"),
    "discard after the end": (_edit(IDLE, "discard_s = 4.0", "discard_s = 8.0"),
                              "excitation.discard_s = 8.0 must be < duration_s"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_naming_key_and_value_exit_2(case, tmp_path, native_fmu_dir, capsys):
    text, fragment = BAD[case]
    tomllib.loads(text)  # the file is valid TOML: the error is the scenario's
    path = tmp_path / "bad.toml"
    path.write_text(text)
    code = main(["run", str(path), "-o", str(tmp_path / "out"), "--fmu-dir", str(native_fmu_dir), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"fmu-mount: error: {path}: ") and fragment in err, err
    assert not (tmp_path / "out" / "summary.json").exists()


def test_coordinates_of_the_ked_are_the_fmus():
    """The KED's coordinate order is the Powertrain FMU's state order."""
    from fmu_mount.fmus.variables import POWERTRAIN_COORDINATES

    assert [c.replace("theta_", "r") for c, _, _ in POWERTRAIN_COORDINATES] == list(COORDINATES)


def test_the_two_runtimes_co_simulate_the_same_system(fmu_dir, native_fmu_dir):
    """The pythonfmu FMUs (Powertrain and HydraulicMount) give the native run to rounding (0.2 s of the
    two-hydraulic system; both step the same schemes)."""
    from fmu_mount.cosim.powertrain import powertrain_cosimulation
    from fmu_mount.scenarios.powertrain import _fmu_mounts, powertrain_parameters

    s = load_scenario(ROOT / "scenarios" / "powertrain_two_hydraulic.toml")
    probes = [("powertrain", f"mount[{k}].F_body_{a}") for k in (1, 2, 3) for a in "xyz"] + [("engine", "p1")]
    runs = [powertrain_cosimulation(d, powertrain_parameters(s), _fmu_mounts(s), step_size=1e-4).run(0.2, probes)
            for d in (fmu_dir, native_fmu_dir)]
    for c, v in probes:
        key = f"{c}.{v}"
        scale = np.max(np.abs(runs[1][key]))
        assert scale > 0 and np.max(np.abs(runs[0][key] - runs[1][key])) <= 1e-9 * scale, key


# ------------------------------------------------------------------ a scenario-level parameter file
# A fitted file's channel geometry differs from C1's (two channels) and one other value (B_r) is the file's:
# in the two-hydraulic system at 25 Hz the engine's z force is 7.0 N with this geometry and 20.2 N with C1's
# (frequency domain).
FILE_GEOMETRY = [(5e-5, 0.08), (2e-5, 0.12)]
FILE_B_R = 120.0


def _two_hydraulic_on_a_file(tmp_path, values) -> Path:
    """powertrain_two_hydraulic with ``parameter_set = "fitted.toml"`` (``values``), the engine mount naming
    no design, the transmission keeping its own C4."""
    from fmu_mount.physics.parameter_sets import parameter_file_text

    (tmp_path / "fitted.toml").write_text(parameter_file_text(values))
    text = (ROOT / "scenarios" / "powertrain_two_hydraulic.toml").read_text()
    text = _edit(text, 'runtime = "native"', 'runtime = "native"\nparameter_set = "fitted.toml"')
    text = _edit(text, 'hydraulic = true\ndesign = "C1"\n', "hydraulic = true\n")
    path = tmp_path / "on_file.toml"
    path.write_text(text)
    return path


def _reference(engine, transmission):
    """The two-hydraulic example with these HydraulicMounts on the engine and transmission z axes."""
    from fmu_mount.physics import Powertrain, PowertrainMount
    from fmu_mount.physics.powertrain import EXAMPLE_MOUNTS, POWERTRAIN_SPECS

    hydraulic = {"engine": engine, "transmission": transmission}
    mounts = tuple(PowertrainMount(n, r, k, c, hydraulic.get(n)) for n, r, k, c in EXAMPLE_MOUNTS)
    return Powertrain(POWERTRAIN_SPECS["mass_kg"].default, POWERTRAIN_SPECS["inertia_kg_m2"].default, mounts)


def test_a_mount_naming_no_design_takes_the_parameter_files_geometry(tmp_path):
    """The rig scenarios' rule, per mount: the file's channels are the design of a hydraulic mount that names
    none; a mount's own design keeps its channels; the file's other values apply to both.  The FMU instances
    (and the SSP package) and the frequency-domain system get the same parameters."""
    from fmu_mount.physics import design_flat_values, geometry_flat_values, mount_from_flat
    from fmu_mount.scenarios.powertrain import hydraulic_parameters, physics_system, ssp_system

    geometry = geometry_flat_values(FILE_GEOMETRY)
    s = load_scenario(_two_hydraulic_on_a_file(tmp_path, {**geometry, "B_r": FILE_B_R}))
    assert [m.design for m in s.mounts] == ["fitted", "C4", "C1"]
    assert s.custom_designs["fitted"] == tuple(FILE_GEOMETRY)
    engine, transmission = hydraulic_parameters(s, 0), hydraulic_parameters(s, 1)
    assert {k: engine[k] for k in geometry} == geometry and engine["B_r"] == FILE_B_R
    c4 = design_flat_values("C4")
    assert {k: transmission[k] for k in c4} == c4 and transmission["B_r"] == FILE_B_R
    _, params = ssp_system(s)
    assert params["engine"] == engine and params["transmission"] == transmission
    exact = physics_system(s).frequency_response(25.0, 40.0).force_amplitudes
    ref = _reference(mount_from_flat({**geometry, "B_r": FILE_B_R}), mount_from_flat({**c4, "B_r": FILE_B_R}))
    for name, amps in ref.frequency_response(25.0, 40.0).force_amplitudes.items():
        np.testing.assert_allclose(exact[name], amps, rtol=1e-12, err_msg=name)
    # only the file's geometry changes (B_r stays): the engine's force changes with it
    c1 = load_scenario(_two_hydraulic_on_a_file(tmp_path, {**design_flat_values("C1"), "B_r": FILE_B_R}))
    assert c1.mounts[0].design == "fitted"
    engine_c1 = physics_system(c1).frequency_response(25.0, 40.0).force_amplitudes["engine"][2]
    assert engine_c1 > 2 * exact["engine"][2]


def test_the_parameter_files_geometry_is_co_simulated(tmp_path, native_fmu_dir):
    """The co-simulated forces with the file's geometry on the engine mount agree with the frequency-domain
    solution of the same system (the tolerances of test_idle_forces_match_the_frequency_domain_solution) and
    differ from the C1 engine mount's."""
    from fmu_mount.physics import geometry_flat_values

    s = load_scenario(_two_hydraulic_on_a_file(tmp_path, {**geometry_flat_values(FILE_GEOMETRY), "B_r": FILE_B_R}))
    summary = run_scenario(s, tmp_path / "out", native_fmu_dir, show_progress=False)
    metrics = summary["metrics"][CASE]
    cosim, exact = metrics["transmitted_force_amplitude_N"], metrics["transmitted_force_amplitude_N_exact"]
    for mount in ("engine", "transmission"):
        assert cosim[mount][2] == pytest.approx(exact[mount][2], rel=0.01), mount
    for mount, amps in cosim.items():
        for axis, (a, e) in enumerate(zip(amps, exact[mount])):
            if e > 2.0:
                assert a == pytest.approx(e, rel=0.02), (mount, axis)
    c1_engine = idle_example(("engine", "transmission")).frequency_response(25.0, 40.0).force_amplitudes["engine"][2]
    assert cosim["engine"][2] < c1_engine / 2
    assert summary["designs"] == ["fitted", "C4"]
