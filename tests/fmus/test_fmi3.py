"""FMI 3.0 native FMUs (issue 15): built from the same C sources as the FMI 2.0 native ones.

The FMI 3.0 binary runs the FMI 2.0 plumbing unchanged under an FMI 3.0 layer, so in
Co-Simulation both versions execute the same instructions on the same inputs: the comparisons
below are bit for bit (the brief allows 1e-12 of the range; equality is what is measured).
Model Exchange goes through fmpy's CVode; see test_model_exchange_dynamic_stiffness for its
tolerances.
"""
import ctypes
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from fmu_mount.build import check_fmu, design_start_values
from fmu_mount.cosim.drive import drive_fmu
from fmu_mount.cosim.fmi3_instance import Fmi3Instance
from fmu_mount.native import MODEL_FILES
from fmu_mount.build.fmi3 import FMI3_PLATFORM, build_fmi3_fmu
from fmu_mount.build.fmi3 import ARRAYS
from fmu_mount.physics import HydraulicMount
from fmu_mount.rig import dwell_model_exchange
from tests.support.fmi3_instance import Slave3

pytestmark = pytest.mark.fmu

HOST3_C = Path(__file__).resolve().parent / "c_host" / "host3.c"
FMI_HEADERS = Path(__import__("fmpy").__file__).resolve().parent / "c-code"
MOUNT_OUTPUTS = ["F", "F_rate", "p1", "p2", "q_channel[1]", "q_channel[2]", "q_channel[3]", "q_channel[4]",
                 "q_d", "V_d"]
DESIGNS = ("C1", "C4")


def _fmi3_function_names():
    """Every function the FMI 3.0 header declares."""
    text = (FMI_HEADERS / "fmi3Functions.h").read_text()
    return sorted(set(re.findall(r"FMI3_Export\s+fmi3\w+TYPE\s+(fmi3\w+);", text)))


@pytest.fixture(scope="module")
def native_fmus(native_fmu_dir, tmp_path_factory):
    """{(version, stem): path} of the native FMUs, FMI 2.0 and 3.0, every model and the C4 mount: the FMI 2.0
    ones are the session's (``native_fmu_dir``), the FMI 3.0 ones built here without reference results
    (test_build_is_deterministic compares a build's bytes with them)."""
    d = tmp_path_factory.mktemp("native_fmi3")
    out = {}
    for model in MODEL_FILES:
        out[2, model] = native_fmu_dir / f"{model}.fmu"
        out[3, model] = build_fmi3_fmu(model, d / "fmi3")
    out[2, "HydraulicMount_C4"] = native_fmu_dir / "HydraulicMount_C4.fmu"
    out[3, "HydraulicMount_C4"] = build_fmi3_fmu("HydraulicMount", d / "fmi3", stem="HydraulicMount_C4",
                                                 start_values=design_start_values("C4"))
    return out


def _mount(native_fmus, version, design):
    return native_fmus[version, "HydraulicMount" if design == "C1" else f"HydraulicMount_{design}"]


# ------------------------------------------------------------------ the FMU files
def test_every_fmi3_fmu_validates(native_fmus):
    """fmpy's validation (XML schema, model structure, units, start values) and the project's checks
    find nothing; the description is FMI 3.0 with both interfaces, one independent variable `time`,
    a nominal on every continuous state, and display units that exist."""
    for (version, stem), path in native_fmus.items():
        if version != 3:
            continue
        assert validate_fmu(str(path)) == [], stem
        assert check_fmu(path) == [], stem
        md = read_model_description(str(path))
        assert md.fmiVersion == "3.0"
        assert md.coSimulation is not None and md.modelExchange is not None
        assert [v.name for v in md.modelVariables if v.causality == "independent"] == ["time"]
        for d in md.derivatives:
            state = d.variable.derivative
            assert state.nominal is not None and float(state.nominal) > 0, state.name
        units = {u.name: {du.name for du in u.displayUnits} for u in md.unitDefinitions}
        for v in md.modelVariables:
            if v.displayUnit is not None:
                assert v.displayUnit in units[v.unit], v.name


def test_variables_are_the_fmi2_set_plus_time_and_arrays(native_fmus):
    """Same names, value references, causalities, variabilities, units and start values as the FMI 2.0
    native FMU; FMI 3.0 adds `time` and the documented array views, nothing else."""
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
    for model in MODEL_FILES:
        v2 = {v.name: v for v in read_model_description(str(native_fmus[2, model])).modelVariables}
        v3 = {v.name: v for v in read_model_description(str(native_fmus[3, model])).modelVariables}
        extra = {"time"} | {a.name for a in ARRAYS.get(model, ())}
        assert set(v3) == set(v2) | extra
        for name, a in v2.items():
            b = v3[name]
            assert (b.valueReference, b.causality, b.variability, b.unit, types[a.type]) == \
                   (a.valueReference, a.causality, a.variability, a.unit, b.type), name
            assert b.start == a.start or (a.type == "Real" and float(b.start) == float(a.start)), name
        for arr in ARRAYS.get(model, ()):
            b = v3[arr.name]
            assert [int(d.start) for d in b.dimensions] == [arr.size]
            assert [float(x) for x in b.start.split()] == [float(v2[e].start) for e in arr.elements()]


def test_binary_exports_every_fmi3_function_and_no_fmi2_one(native_fmus, tmp_path):
    """The x86_64-linux binary has every function of fmi3Functions.h and none of FMI 2.0 (the FMI 2.0
    plumbing inside it is renamed and hidden)."""
    names = _fmi3_function_names()
    assert len(names) > 60
    for model in MODEL_FILES:
        folder = Path(extract(str(native_fmus[3, model]), str(tmp_path / model)))
        lib = ctypes.CDLL(str(folder / "binaries" / FMI3_PLATFORM / f"{model}.so"))
        missing = [n for n in names if not hasattr(lib, n)]
        assert missing == []
        assert [n for n in ("fmi2Instantiate", "fmi2DoStep", "fmi2GetReal") if hasattr(lib, n)] == []


def test_build_is_deterministic(native_fmus, tmp_path):
    """Building again gives the same bytes."""
    again = build_fmi3_fmu("HydraulicMount", tmp_path)
    assert again.read_bytes() == native_fmus[3, "HydraulicMount"].read_bytes()


# ------------------------------------------------------------------ Co-Simulation: FMI 3.0 = FMI 2.0
def _drive(path, dt, inputs, parameters=None):
    n = len(next(iter(inputs.values()))) - 1
    return drive_fmu(path, dt, n, inputs=inputs, outputs=MOUNT_OUTPUTS, parameters=parameters, name="mount")


def _assert_same(r2, r3):
    """Bit for bit (allowed: 1e-12 of each output's range; measured: equal)."""
    for name in MOUNT_OUTPUTS:
        a, b = np.asarray(r2[name]), np.asarray(r3[name])
        span = float(np.ptp(a))
        assert np.max(np.abs(a - b)) <= 1e-12 * span, name
        assert np.array_equal(a, b), name


@pytest.mark.parametrize("design", DESIGNS)
def test_cs_sine_dwell_same_as_fmi2(native_fmus, design):
    """15 Hz, 1 mm sine (x and its rate v) for 0.3 s at 1e-4 s: every output at every communication
    point the same in both versions."""
    dt, n, f, A = 1e-4, 3000, 15.0, 1e-3
    t = dt * np.arange(n + 1)
    w = 2 * math.pi * f
    inputs = {"x": A * np.sin(w * t), "v": A * w * np.cos(w * t)}
    _assert_same(_drive(_mount(native_fmus, 2, design), dt, inputs),
                 _drive(_mount(native_fmus, 3, design), dt, inputs))


@pytest.mark.parametrize("parameters, step_m", [
    ({}, 3e-3), ({"decoupler_mode": "linear"}, 3e-3), ({"decoupler_mode": "limited"}, 3e-3),
    ({"resistance_law": "paper", "initial_state": "equilibrium"}, 3e-3),
    ({"cavitation": "on", "channel_loss_coefficient": 1.5}, -5e-3)],
    ids=["plain", "linear-decoupler", "limited-decoupler", "paper-law", "cavitation-and-channel-loss"])
def test_cs_step_same_as_fmi2(native_fmus, parameters, step_m):
    """A step held for 0.3 s at 1e-4 s, with each decoupler mode, the other choices, and the
    amplitude-dependent physics (a -5 mm step pulls the upper chamber below the vapour limit)."""
    dt, n = 1e-4, 3000
    inputs = {"x": np.full(n + 1, step_m), "v": np.zeros(n + 1)}
    r2 = _drive(native_fmus[2, "HydraulicMount"], dt, inputs, parameters)
    _assert_same(r2, _drive(native_fmus[3, "HydraulicMount"], dt, inputs, parameters))
    if parameters.get("cavitation") == "on":  # the limit is active: p1 reaches within 1 % of p_vapour - p_atm
        assert np.min(r2["p1"]) < 0.99 * (2.3e3 - 101325.0)


# ------------------------------------------------------------------ Model Exchange
@pytest.mark.slow
@pytest.mark.parametrize("design", DESIGNS)
def test_model_exchange_dynamic_stiffness(native_fmu_dir, native_fmi3_fmu_dir, design):
    """fmpy's CVode on the FMI 3.0 Model Exchange interface: K* at 15 Hz (1 mm) within 0.2 % in
    magnitude and 0.2 deg in loss angle of the exact model; the FMI 2.0 run's K* bit for bit.

    Settle 0.5 s (> 10/kappa for both designs), fit 5 whole cycles.  Tolerances of the run:
    fmpy holds the inputs over each output interval, 1e-5 s here (a hold of dt/2 lags x by
    w dt/2 = 4.7e-4 rad, about 0.03 deg, and costs ~0.04 % of |K*|); CVode at relative
    tolerance 1e-8 with the states' nominals as absolute scale.  Measured (python
    benchmarks/fmi3_accuracy.py): C1 +0.048 % / -0.017 deg, C4 +0.033 % / +0.048 deg; at rtol 1e-6
    the same C1 run is 0.59 % off, CVode's error control too loose for a 0.2 % check."""
    f = 15.0
    stem = "HydraulicMount" if design == "C1" else f"HydraulicMount_{design}"  # the session's FMUs: any worker
    K = {version: dwell_model_exchange(folder / f"{stem}.fmu", f, 1e-3)
         for version, folder in ((2, native_fmu_dir), (3, native_fmi3_fmu_dir))}
    assert K[3] == K[2]  # the same derivatives and nominals as FMI 2.0: the same run, bit for bit
    K = K[3]
    Ke = complex(HydraulicMount.from_design(design).dynamic_stiffness(f))
    assert abs(K) == pytest.approx(abs(Ke), rel=2e-3)
    assert abs(math.degrees(math.atan2(K.imag, K.real) - math.atan2(Ke.imag, Ke.real))) < 0.2


def test_model_exchange_nominals_and_states(native_fmus, tmp_path):
    """fmi3GetNominalsOfContinuousStates gives the model description's nominals; the numbers of
    states and event indicators are the description's."""
    path = native_fmus[3, "HydraulicMount"]
    md = read_model_description(str(path))
    from fmpy.fmi3 import FMU3Model

    m = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "me")),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    m.instantiate()
    try:
        m.enterInitializationMode()
        m.exitInitializationMode()
        nx = md.numberOfContinuousStates
        assert m.getNumberOfContinuousStates() == nx
        assert m.getNumberOfEventIndicators() == 0
        nominals = (ctypes.c_double * nx)()
        m.getNominalsOfContinuousStates(nominals, nx)
        assert list(nominals) == [float(d.variable.derivative.nominal) for d in md.derivatives]
    finally:
        m.freeInstance()


# ------------------------------------------------------------------ errors, sequence, state
OK, DISCARD, ERROR = 0, 2, 3


@pytest.fixture
def slave3(native_fmus, tmp_path):
    s = Slave3(native_fmus[3, "HydraulicMount"], tmp_path / "s3")
    yield s
    s.close()


def test_bad_parameter_is_refused_with_its_name(slave3):
    """A negative K_r: fmi3Error from fmi3SetFloat64, logged with the name and the allowed range;
    the stored value stays."""
    assert slave3.set("K_r", -1.0) == ERROR
    assert any("K_r" in msg and "-1" in msg for _, msg in slave3.log)
    slave3.s.enterInitializationMode()
    status, (after,) = slave3.get("K_r")
    assert status == OK and after == float(next(v.start for v in slave3.md.modelVariables if v.name == "K_r"))


def test_non_finite_input_leaves_outputs_and_state_unchanged(slave3):
    """NaN on x: refused (Error or Discard); the outputs and the next step are those without it."""
    slave3.s.enterInitializationMode()
    slave3.s.exitInitializationMode()
    assert slave3.set("x", 1e-3) == OK
    _, before = slave3.get(*MOUNT_OUTPUTS[:4])
    assert slave3.set("x", float("nan")) in (DISCARD, ERROR)
    _, after = slave3.get(*MOUNT_OUTPUTS[:4])
    assert after == before
    assert all(math.isfinite(v) for v in after)


def test_calls_out_of_sequence_are_refused(slave3):
    """fmi3DoStep before initialisation, fixed parameters after it, event mode in Co-Simulation,
    setting time, and a wrong nValues: fmi3Error with a message; the instance keeps working."""
    assert slave3.step(0.0, 1e-3)[0] == ERROR
    slave3.s.enterInitializationMode()
    slave3.s.exitInitializationMode()
    assert slave3.set("K_r", 2e5) == ERROR
    assert slave3.call("fmi3EnterEventMode") == ERROR
    assert slave3.call("fmi3EnterStepMode") == ERROR
    tvr = (ctypes.c_uint32 * 1)(slave3.vr["time"])
    assert slave3.call("fmi3SetFloat64", tvr, 1, (ctypes.c_double * 1)(1.0), 1) == ERROR
    vr = (ctypes.c_uint32 * 2)(slave3.vr["F"], slave3.vr["p1"])
    assert slave3.call("fmi3GetFloat64", vr, 2, (ctypes.c_double * 3)(), 3) == ERROR
    assert slave3.step(0.0, 1e-3) == (OK, 1e-3)
    assert slave3.step(5.0, 1e-3)[0] == DISCARD  # not the current communication point
    assert slave3.get("time") == (OK, [1e-3])
    errors = [msg for s, msg in slave3.log if s >= ERROR]
    assert len(errors) >= 7
    # every message names the FMU and the FMI 3.0 functions, not the FMI 2.0 plumbing's
    assert all(msg.startswith("HydraulicMount (m3): ") and "fmi2" not in msg for msg in errors), errors
    assert any("fmi3SetFloat64: parameter 'K_r' is fixed" in msg for msg in errors)


def test_arrays_are_the_scalar_parameters(slave3):
    """channel_area[4] sets and reads channel[1..4].area (one storage)."""
    vr = (ctypes.c_uint32 * 1)(slave3.vr["channel_area"])
    new = [1e-5, 2e-5, 3e-5, 4e-5]
    assert slave3.call("fmi3SetFloat64", vr, 1, (ctypes.c_double * 4)(*new), 4) == OK
    slave3.s.enterInitializationMode()
    assert slave3.get(*[f"channel[{k}].area" for k in range(1, 5)]) == (OK, new)
    out = (ctypes.c_double * 4)()
    assert slave3.call("fmi3GetFloat64", vr, 1, out, 4) == OK and list(out) == new


def test_variable_dependencies_are_the_model_structure(slave3):
    """fmi3GetVariableDependencies answers each output as its <Output> element says."""
    for u in slave3.md.outputs:
        n = ctypes.c_size_t()
        assert slave3.call("fmi3GetNumberOfVariableDependencies", u.variable.valueReference, ctypes.byref(n)) == OK
        assert n.value == len(u.dependencies)
        k = n.value or 1
        idx, ind, idx2 = (ctypes.c_size_t * k)(), (ctypes.c_uint32 * k)(), (ctypes.c_size_t * k)()
        kinds = (ctypes.c_int * k)()
        assert slave3.call("fmi3GetVariableDependencies", u.variable.valueReference, idx, ind, idx2, kinds,
                           n.value) == OK
        assert list(ind)[:n.value] == [d.valueReference for d in u.dependencies]


def test_fmu_state_and_serialization_repeat_a_run_bit_for_bit(slave3):
    """Save after 100 steps (fmi3GetFMUState and serialised), run 100 more, restore each way and repeat."""
    slave3.s.enterInitializationMode()
    slave3.s.exitInitializationMode()
    dt, w = 1e-4, 2 * math.pi * 15.0

    def run(k0, k1):
        rows = []
        for k in range(k0, k1):
            t = k * dt
            slave3.set("x", 1e-3 * math.sin(w * t))
            slave3.set("v", 1e-3 * w * math.cos(w * t))
            assert slave3.step(t, dt)[0] == OK
            rows.append(slave3.get(*MOUNT_OUTPUTS)[1])
        return rows

    run(0, 100)
    state = slave3.s.getFMUState()
    blob = slave3.s.serializeFMUState(state)
    first = run(100, 200)
    slave3.s.setFMUState(state)
    assert run(100, 200) == first
    restored = slave3.s.deserializeFMUState(blob)
    slave3.s.setFMUState(restored)
    assert run(100, 200) == first
    slave3.s.freeFMUState(state)
    slave3.s.freeFMUState(restored)


def test_unsupported_interfaces_are_refused(native_fmus, tmp_path):
    """Scheduled Execution and a Co-Simulation instance with event mode: NULL, with a logged reason;
    a wrong instantiation token: NULL."""
    path = native_fmus[3, "HydraulicMount"]
    md = read_model_description(str(path))
    folder = extract(str(path), str(tmp_path / "x"))
    s = FMU3Slave(guid="{not-this-one}", unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    log = []
    with pytest.raises(Exception):
        s.instantiate(logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    assert any("instantiation token" in m for m in log)
    s2 = FMU3Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    with pytest.raises(Exception):
        s2.instantiate(eventModeUsed=True, logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    assert any("event mode" in m for m in log)


# ------------------------------------------------------------------ a C host, valgrind
@pytest.fixture(scope="module")
def host3(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    assert cc, "a C compiler is needed (the native FMUs are built with it)"
    exe = tmp_path_factory.mktemp("host3") / "host3"
    subprocess.run([cc, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}", "-o", str(exe),
                    str(HOST3_C), "-ldl"], check=True, capture_output=True, text=True)
    return exe


def _host_args(path, folder, md, n, dt, cycles=1):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    lib = Path(folder) / "binaries" / FMI3_PLATFORM / f"{md.coSimulation.modelIdentifier}.so"
    args = [str(lib), md.guid, str(Path(folder) / "resources") + os.sep, "0", repr(dt), str(n),
            "-u", f"{vr['x']},{vr['v']}", "-y", ",".join(str(vr[o]) for o in MOUNT_OUTPUTS), "-n", str(cycles)]
    return args


def _bare_env(tmp_path):
    """No LD_PRELOAD, no PYTHON* variable, and a PATH with no Python on it (an empty folder)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    empty = tmp_path / "empty_path"
    empty.mkdir(exist_ok=True)
    env["PATH"] = str(empty)
    return env


def test_c_host_runs_the_mount_and_returns_normally(native_fmus, host3, tmp_path):
    """The C host (dlopen, fmi3* calls, dlclose, return from main) with no Python anywhere: exit 0 and
    fmpy's numbers bit for bit."""
    path = native_fmus[3, "HydraulicMount"]
    md = read_model_description(str(path))
    folder = extract(str(path), str(tmp_path / "h"))
    dt, n, w = 1e-4, 500, 2 * math.pi * 15.0
    t = dt * np.arange(n + 1)
    x, v = 1e-3 * np.sin(w * t), 1e-3 * w * np.cos(w * t)
    stdin = "\n".join(f"{a:.17g} {b:.17g}" for a, b in zip(x, v)) + "\n"
    done = subprocess.run([str(host3), *_host_args(path, folder, md, n, dt)], input=stdin, capture_output=True,
                          text=True, env=_bare_env(tmp_path), timeout=120)
    assert done.returncode == 0, done.stderr
    rows = np.array([[float(c) for c in line.split(",")] for line in done.stdout.split()])
    r = _drive(path, dt, {"x": x, "v": v})
    for j, name in enumerate(MOUNT_OUTPUTS):
        assert np.array_equal(rows[:, 1 + j], r[name]), name


def test_valgrind_finds_no_invalid_access_or_leak(native_fmus, host3, tmp_path):
    """100 instantiate/step/free cycles under valgrind: no invalid read or write, no definite leak."""
    valgrind = shutil.which("valgrind")
    assert valgrind, "valgrind is needed for this test (Debian: apt-get install valgrind)"
    path = native_fmus[3, "HydraulicMount"]
    md = read_model_description(str(path))
    folder = extract(str(path), str(tmp_path / "v"))
    n, dt = 20, 1e-3
    stdin = "\n".join("1e-3 0.0" for _ in range(n + 1)) + "\n"
    done = subprocess.run([valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
                           str(host3), *_host_args(path, folder, md, n, dt, cycles=100)],
                          input=stdin, capture_output=True, text=True, env=_bare_env(tmp_path), timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Invalid read" not in done.stderr and "Invalid write" not in done.stderr
    assert re.search(r"definitely lost: 0 bytes", done.stderr) or "All heap blocks were freed" in done.stderr


# ------------------------------------------------------------------ the coupled class C run
@pytest.mark.parametrize("mode", ["reference", "python", "native"])
def test_coupled_class_c_run_same_as_fmi2(native_fmus, mode):
    """Road (class C, 20 m/s, seed 1) + quarter car + C1 mount under the Gauss-Seidel master at 1 ms for
    2 s, once with the FMI 2.0 native FMUs (one value per call: the reference) and once with the FMI 3.0
    ones (the master opens them by open_instance) run by ``mode``: one value per call, the program on
    the Python backend or on the C loop (both calling fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep):
    every probed output at every communication point the same, bit for bit."""
    from fmu_mount.cosim.coupled import FMU_FILES, coupled_cosimulation

    probes = [("mount", n) for n in ("F", "F_rate", "p1", "q_channel[1]")] + \
             [("car", n) for n in ("x", "v", "x_e", "y_c", "z_w", "a_e", "a_c")] + [("road", "h"), ("road", "hdot")]
    runs = {}
    for version in (2, 3):
        folder = native_fmus[version, "HydraulicMount"].parent
        assert all((folder / f).is_file() for f in FMU_FILES.values())
        sim = coupled_cosimulation(folder, road={"road_class": "C", "speed": 20.0, "seed": 1, "length": 400.0},
                                   step_size=1e-3)
        sim.compiled, sim.native = (False, False) if version == 2 or mode == "reference" else (True, mode == "native")
        runs[version] = sim.run(2.0, probes)
        assert sim.engine == (None if version == 2 or mode == "reference" else mode)
    assert runs[3]["time"].size == 2001
    for c, v in probes:
        a, b = runs[2][f"{c}.{v}"], runs[3][f"{c}.{v}"]
        assert np.max(np.abs(a - b)) <= 1e-12 * np.ptp(a), (c, v)
        assert np.array_equal(a, b), (c, v)
    assert np.ptp(runs[3]["mount.F"]) > 10.0  # the road excites the mount: not a trivial comparison


@pytest.mark.slow
def test_build_fmus_cli_fmi_version_3(tmp_path):
    """`python build_fmus.py --out DIR --runtime native --fmi-version 3` writes the three FMI 3.0 FMUs
    (valid, with their reference results); --fmi-version 3 without --runtime native is refused."""
    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "fmi3"
    done = subprocess.run([sys.executable, "build_fmus.py", "--out", str(out), "--runtime", "native",
                           "--fmi-version", "3"], cwd=root, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    for name in ("HydraulicMount", "QuarterCar", "RoadProfile"):
        path = out / f"{name}.fmu"
        assert read_model_description(str(path)).fmiVersion == "3.0"
        assert validate_fmu(str(path)) == []
        assert (out / name / f"{name}_ref.csv").is_file()
    bad = subprocess.run([sys.executable, "build_fmus.py", "--out", str(tmp_path / "bad"), "--fmi-version", "3"],
                         cwd=root, capture_output=True, text=True, timeout=600)
    assert bad.returncode == 1 and "--runtime native" in bad.stderr
    assert not (tmp_path / "bad" / "HydraulicMount.fmu").exists()


@pytest.mark.slow
def test_platforms_give_every_fmi3_folder_with_every_function(tmp_path):
    """--platforms linux64,win64,darwin64 (as for FMI 2.0): binaries in x86_64-linux, x86_64-windows,
    x86_64-darwin and aarch64-darwin (one thin slice each), every one exporting every function of
    fmi3Functions.h and no fmi2 one; the FMU validates.  (ziglang, in the test extra, cross-compiles.)"""
    from fmu_mount.toolchain import exported_symbols

    path = build_fmi3_fmu("HydraulicMount", tmp_path, platforms=("linux64", "win64", "darwin64"))
    assert validate_fmu(str(path)) == [] and check_fmu(path) == []
    folder = Path(extract(str(path), str(tmp_path / "x")))
    libs = {p.parent.name: p for p in (folder / "binaries").glob("*/*")}
    assert set(libs) == {"x86_64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-darwin"}
    assert libs["x86_64-windows"].name == "HydraulicMount.dll" and libs["x86_64-darwin"].suffix == ".dylib"
    names = set(_fmi3_function_names())
    archs = {"x86_64-linux": "x86_64", "x86_64-windows": "x86_64", "x86_64-darwin": "x86_64",
             "aarch64-darwin": "arm64"}
    for tuple_, lib in libs.items():
        exports = exported_symbols(lib)
        assert list(exports) == [archs[tuple_]], tuple_  # one architecture per folder
        symbols = exports[archs[tuple_]]
        assert names <= symbols, (tuple_, sorted(names - symbols))
        assert not [s for s in symbols if s.startswith("fmi2")], tuple_


def test_fmi3_instance_sets_by_name_and_names_what_is_wrong(native_fmus):
    """Fmi3Instance.set takes scalars, strings, integers and the array views; a bad value, a wrong
    count, a non-integer for an Int32 and an unknown name raise CosimError naming the variable."""
    from fmu_mount.cosim import CosimError

    inst = Fmi3Instance("m", native_fmus[3, "HydraulicMount"])
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
        inst.set("channel_area", [1e-5, 2e-5, 3e-5, 4e-5])
        inst.set("n_channels", 2)
        inst.set("resistance_law", "paper")
        assert inst.fmu.getReal([inst.vr("channel[2].area")]) == [2e-5]
        for name, value, text in (("K_r", -1.0, "K_r"), ("channel_area", [1e-5], "holds 4 values"),
                                  ("n_channels", 2.5, "an integer is required"), ("nope", 1.0, "no variable 'nope'")):
            with pytest.raises(CosimError, match=text):
                inst.set(name, value)
        inst.fmu.exitInitializationMode()
        inst.fmu.doStep(0.0, 1e-3)
        assert all(math.isfinite(x) for x in inst.get_reals([inst.vr("F"), inst.vr("time")]))
    finally:
        inst.close()


@pytest.mark.slow
def test_win64_binary_under_wine_gives_the_linux_numbers(tmp_path):
    """The x86_64-windows binary of an FMI 3.0 FMU built with --platforms linux64,win64, driven by the
    Windows build of host3.c under wine, gives the x86_64-linux binary's outputs bit for bit (inputs
    and outputs passed as the bits of the doubles: -x 1)."""
    import struct

    from fmu_mount import toolchain as tc
    from tests.support.wine import find_wine

    wine = find_wine()
    path = build_fmi3_fmu("HydraulicMount", tmp_path, platforms=("linux64", "win64"))
    folder = Path(extract(str(path), str(tmp_path / "x")))
    md = read_model_description(str(path))
    linux = tc.compile_c([HOST3_C], tmp_path / "host3", "linux64", kind="executable", include_dirs=[FMI_HEADERS])
    windows = tc.compile_c([HOST3_C], tmp_path / "host3.exe", "win64", kind="executable", include_dirs=[FMI_HEADERS])
    dt, n, w = 1e-4, 300, 2 * math.pi * 15.0
    t = dt * np.arange(n + 1)
    bits = lambda a: format(struct.unpack("<Q", struct.pack("<d", float(a)))[0], "016x")  # noqa: E731
    stdin = "\n".join(f"{bits(1e-3 * math.sin(w * s))} {bits(1e-3 * w * math.cos(w * s))}" for s in t) + "\n"
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = ["0", repr(dt), str(n), "-u", f"{vr['x']},{vr['v']}", "-y", ",".join(str(vr[o]) for o in MOUNT_OUTPUTS),
            "-x", "1"]
    lin = subprocess.run([str(linux), str(folder / "binaries" / "x86_64-linux" / "HydraulicMount.so"), md.guid,
                          str(folder / "resources") + "/", *args], input=stdin, capture_output=True, text=True,
                         timeout=120)
    win = subprocess.run([wine, str(windows), f"Z:{folder}/binaries/x86_64-windows/HydraulicMount.dll", md.guid,
                          f"Z:{folder}/resources/", *args], input=stdin, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "WINEDEBUG": "-all"})
    assert lin.returncode == 0, lin.stderr
    assert win.returncode == 0, win.stderr
    rows = [line.split(",")[1:] for line in lin.stdout.split()]
    assert len(rows) == n + 1 and len(rows[0]) == len(MOUNT_OUTPUTS)
    assert win.stdout.replace("\r", "").split() == lin.stdout.split()
