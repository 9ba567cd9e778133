"""The scenario runner on FMI 3.0 FMUs (issue 15): `fmu-mount run SCENARIO --fmu-dir <FMI 3.0 folder>`.

The FMI 3.0 native FMUs run the FMI 2.0 plumbing unchanged under an FMI 3.0 layer (docs/fmi3.md), so
the same inputs give the same outputs bit for bit; the runner opens them through
``open_instance`` (``drive_fmu`` for the step and the sine dwells, the master for the coupled run, on
its default backend, the C loop calling fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep).  Each test
runs one scenario kind on the FMI 2.0 native FMUs and on the FMI 3.0 ones and compares every series
the runner returns, at every communication point: equality is asserted (the issue allows 1e-12 of
the range; that bound is asserted too, so a failure says which one broke).
"""
import json
from pathlib import Path

import numpy as np
import pytest

from fmu_mount.build import FMI3_FMU_DIR, ensure_fmus
from fmu_mount.cosim.fmi3_instance import fmi_version
from fmu_mount.scenarios import load_scenario
from fmu_mount.scenarios.runner import RUNNERS, mount_parameters, run_scenario

pytestmark = pytest.mark.fmu

STEP = """
name = "step_fmi3"
description = "3 mm step on C1 at 0.02 s, 0.2 s"
kind = "step"
designs = ["C1"]
[excitation]
amplitude_m = 3e-3
step_time_s = 0.02
duration_s = 0.2
[solver]
communication_step_s = 1e-4
internal_step_s = 1e-4
[outputs]
variables = ["x", "v", "F", "F_rate", "p1", "p2", "q_d"]
metrics = ["rms_F", "peak_F", "overshoot_F", "final_F"]
"""

DWELL = """
name = "dwell_fmi3"
description = "sine dwells at 10 and 30 Hz, 0.3 mm, on C1 and C4"
kind = "sine_dwell"
designs = ["C1", "C4"]
[excitation]
amplitude_m = 3e-4
f_min_hz = 10.0
f_max_hz = 30.0
points = 2
spacing = "log"
settle_cycles = 3
measure_cycles = 2
[solver]
communication_step_s = 1e-4
internal_step_s = 1e-4
[outputs]
metrics = ["dynamic_stiffness", "loss_angle", "peak_F"]
"""

COUPLED = """
name = "class_c_fmi3"
description = "C1 in the quarter car on a class C road at 20 m/s, 2 s"
kind = "coupled"
designs = ["C1"]
[road]
road_class = "C"
speed = 20.0
seed = 1
length = 400.0
[excitation]
duration_s = 2.0
engine_force_amplitude_n = 40.0
engine_force_frequency_hz = 17.0
discard_s = 0.5
[solver]
communication_step_s = 1e-3
internal_step_s = 1e-4
master = "gauss-seidel"
[outputs]
variables = ["x", "v", "F", "x_e", "y_c", "z_w", "a_e", "a_c", "h"]
interval_s = 1e-3
metrics = ["rms_F", "T_a", "rms_a_e", "rms_a_c"]
"""


def _scenario(tmp_path: Path, text: str):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return load_scenario(path)


def _series(scenario, fmu_dir):
    """{case: (series, metrics)} of the scenario's kind runner on the FMUs of ``fmu_dir`` (the arrays
    the runner writes, before the CSV's 12 digits)."""
    out = {}
    for case, design, overrides in scenario.cases():
        series, metrics, _, _ = RUNNERS[scenario.kind](scenario, Path(fmu_dir), case,
                                                       mount_parameters(scenario, design, overrides),
                                                       lambda done, total: None)
        out[case] = (series, metrics)
    return out


def _assert_same(runs2, runs3, min_range_F):
    assert runs2.keys() == runs3.keys()
    for case in runs2:
        (s2, m2), (s3, m3) = runs2[case], runs3[case]
        assert s2.keys() == s3.keys()
        for name in s2:
            a, b = np.asarray(s2[name]), np.asarray(s3[name])
            assert a.shape == b.shape and a.size > 1, (case, name)
            assert np.max(np.abs(a - b)) <= 1e-12 * np.ptp(a), (case, name)
            assert np.array_equal(a, b), (case, name)
        assert m2 == m3, case
        F = np.asarray(s3[next(k for k in s3 if k.endswith("F"))])
        assert np.ptp(F) > min_range_F, case  # the FMUs were excited: not a comparison of zeros


@pytest.mark.parametrize("text,min_range_F", [(STEP, 100.0), (DWELL, 10.0), (COUPLED, 10.0)],
                         ids=["step", "sine_dwell", "coupled_class_c"])
def test_runner_gives_the_fmi2_outputs_bit_for_bit(native_fmu_dir, native_fmi3_fmu_dir, tmp_path, text,
                                                   min_range_F):
    """Step (3 mm, C1, 0.2 s), sine dwells (10 and 30 Hz, C1 and C4) and the coupled class C run (2 s,
    with engine force): every series and metric of the FMI 3.0 run equals the FMI 2.0 run's."""
    s = _scenario(tmp_path, text)
    _assert_same(_series(s, native_fmu_dir), _series(s, native_fmi3_fmu_dir), min_range_F)


def test_run_scenario_records_runtime_and_fmi_version(native_fmu_dir, native_fmi3_fmu_dir, tmp_path):
    """`run_scenario` (what `fmu-mount run` calls) on the FMI 3.0 folder: summary.json says runtime
    "native", fmi_version "3.0" (the FMI 2.0 folder: "2.0"), and the written time series is the FMI
    2.0 run's, byte for byte."""
    s = _scenario(tmp_path, STEP)
    files = {}
    for version, folder in (("2.0", native_fmu_dir), ("3.0", native_fmi3_fmu_dir)):
        out = tmp_path / f"out-{version}"
        summary = run_scenario(s, out, folder, show_progress=False)
        written = json.loads((out / "summary.json").read_text())
        assert (summary["runtime"], summary["fmi_version"]) == ("native", version)
        assert (written["runtime"], written["fmi_version"]) == ("native", version)
        files[version] = (out / "timeseries_C1.csv").read_bytes()
    assert files["2.0"] == files["3.0"]


@pytest.mark.slow
def test_the_fmi3_folder_is_built_with_fmi3_fmus(tmp_path, monkeypatch):
    """`fmu-mount run ... --fmu-dir build/fmus-native-fmi3` on a machine without that folder builds the
    FMI 3.0 native FMUs there (not the default runtime's FMI 2.0 ones)."""
    monkeypatch.chdir(tmp_path)
    folder = ensure_fmus(FMI3_FMU_DIR, "python")
    for name in ("HydraulicMount.fmu", "QuarterCar.fmu", "RoadProfile.fmu"):
        assert fmi_version(folder / name) == "3.0", name
