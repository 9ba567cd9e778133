"""Native FMUs (fmu_mount/native): validation, agreement with the pythonfmu FMUs, Model Exchange under
CVode, bad values, call sequence, FMU state, and hosts without Python (the C host, valgrind, libcosim).

The native FMUs come from the ``native_fmu_dir`` session fixture (``build_fmus.py --runtime native``),
the pythonfmu FMUs from ``fmu_dir``.  Tolerances:

* native vs pythonfmu, 1e-9 of each output's range: both step the same RK4 substeps on the same
  first-order hold; the pythonfmu linear path composes the substeps into one matrix, so the two
  differ by rounding only (measured: below 1e-13 of the range);
* Model Exchange under fmpy's CVode at rtol 1e-8, |K*| within 0.2 % and the loss angle within
  0.2 deg of the exact K*: fmpy sets the inputs once per output interval (1e-5 s here, a phase lag
  of w dt/2, 0.01 deg at 30 Hz) and CVode integrates past each output point with the old input, an
  error that shrinks with its tolerance (measured at rtol 1e-6, C1 at 15 Hz: 0.9 %; at rtol 1e-8, the
  six cases of the test: at most 0.092 % and 0.070 deg).
"""
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from hypothesis import given, settings
from hypothesis import strategies as st

from fmu_mount.fmus.variables import MAX_SUBSTEPS
from fmu_mount.native import MODEL_FILES
from fmu_mount.physics.parameter_sets import parameter_set
from tests.support import c_host
from tests.support.c_host import Extracted, fmpy_rows, run_host, sample_inputs
from tests.support.fmi2_instance import BAD_PARAMETERS, DISCARD, DT, NAN, OK, Instance, run

pytestmark = pytest.mark.fmu

ERROR = 3
ROOT = Path(__file__).resolve().parents[2]
C_HOST = Path(__file__).resolve().parent / "c_host"


def source_files(path):
    """{interface: [file names]} of the <SourceFiles> in the model description of the FMU at ``path``."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return {kind: [f.get("name") for f in root.find(kind).find("SourceFiles")]
            for kind in ("CoSimulation", "ModelExchange")}


def native_stems(native_fmu_dir):
    return sorted(p.stem for p in native_fmu_dir.glob("*.fmu"))


# ------------------------------------------------------------------ the FMU files
def test_native_fmus_validate_and_carry_their_sources(native_fmu_dir):
    """fmpy's validation and the project's checks find nothing; CS and ME in one binary that needs only
    libc and libm; sources/ holds every file listed in <SourceFiles>, and compiles; no Python inside."""
    from fmu_mount.build import check_fmu

    stems = native_fmu_dir.glob("*.fmu")
    for path in stems:
        assert check_fmu(path) == [], path.name
        md = read_model_description(str(path))
        assert md.coSimulation is not None and md.modelExchange is not None
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
        assert not [n for n in names if n.endswith(".py") or n.startswith("resources/")], names
        files = source_files(path)
        assert files["CoSimulation"] == files["ModelExchange"]
        assert files["CoSimulation"] and all(f"sources/{f}" in names for f in files["CoSimulation"])
        assert md.numberOfContinuousStates == len(md.derivatives)  # RoadProfile: none
        nominals = [float(v.nominal) for v in md.modelVariables if v.nominal is not None]
        assert len(nominals) == md.numberOfContinuousStates


def test_native_binary_needs_only_libc_and_libm(native_fmu_dir, tmp_path):
    """The ELF's NEEDED entries (readelf) are libc and libm alone; it exports every fmi2 function
    (toolchain.missing_exports) and nothing else."""
    from fmu_mount.toolchain import exported_symbols, missing_exports

    readelf = shutil.which("readelf")
    assert readelf, "readelf (binutils, installed with the C compiler) is needed"
    for path in native_fmu_dir.glob("*.fmu"):
        d = Path(extract(str(path), str(tmp_path / path.stem)))
        lib = d / "binaries" / "linux64" / f"{read_model_description(str(path)).coSimulation.modelIdentifier}.so"
        out = subprocess.run([readelf, "-W", "-d", str(lib)], capture_output=True, text=True,
                             check=True).stdout
        needed = sorted(line.split("[")[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line)
        assert needed == ["libc.so.6", "libm.so.6"], needed
        assert missing_exports(lib) == []  # every one of the 44 fmi2 functions (CS and ME)
        exported = set().union(*exported_symbols(lib).values())
        assert all(s.startswith("fmi2") for s in exported), sorted(exported)


def test_native_build_is_deterministic(tmp_path):
    """Two builds of the same inputs give the same bytes (fixed zip time stamps, GUID from the contents)."""
    from fmu_mount.build import build_fmu

    a = build_fmu("HydraulicMount", tmp_path / "a", runtime="native", reference=False)
    b = build_fmu("HydraulicMount", tmp_path / "b", runtime="native", reference=False)
    assert a.read_bytes() == b.read_bytes()


def test_sources_compile_to_an_equivalent_binary(native_fmu_dir, tmp_path):
    """The sources/ of the FMU alone (as a tool would use them for another platform) compile, and the
    library they give steps exactly as the shipped one."""
    from fmu_mount.toolchain import compile_c

    path = native_fmu_dir / "HydraulicMount.fmu"
    d = Path(extract(str(path), str(tmp_path / "x")))
    lib = d / "binaries" / "linux64" / "HydraulicMount.so"
    rebuilt = tmp_path / "HydraulicMount.so"
    compile_c([d / "sources" / f for f in source_files(path)["CoSimulation"]], rebuilt, include_dirs=[d / "sources"])
    shutil.copyfile(rebuilt, lib)  # the rebuilt library in place of the shipped one
    inputs = sample_inputs(["x", "v"], 50)
    fresh = Path(extract(str(path), str(tmp_path / "y")))
    assert fmpy_rows(path, d, 50, {}, inputs) == fmpy_rows(path, fresh, 50, {}, inputs)


# ------------------------------------------------------------------ native vs pythonfmu
def _sine(t, amplitude=1.5e-3, f=15.0):
    w = 2 * math.pi * f
    return amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)


def _step(t, amplitude=1e-3):
    return np.where(t > 0, amplitude, 0.0), np.zeros_like(t)


# (FMU stem, start values, input): C1 and C4, decoupler off/linear/limited, both laws, both initial states
AGREEMENT = [
    ("HydraulicMount", {}, _sine),
    ("HydraulicMount", {}, _step),
    ("HydraulicMount_C4", {}, _sine),
    ("HydraulicMount_C4", {"decoupler_mode": "limited", "initial_state": "equilibrium"}, _sine),
    ("HydraulicMount", {"decoupler_mode": "linear", "resistance_law": "paper"}, _step),
    ("HydraulicMount", {"decoupler_mode": "limited", "n_channels": 3, "channel[2].area": 2e-5}, _sine),
    ("HydraulicMount", {"decoupler_mode": "limited", "internal_step": 3e-4}, _step),
    # the amplitude-dependent terms (issue 12): quadratic channel loss and the cavitation limit
    ("HydraulicMount", {**parameter_set("nvh")}, _sine),
    ("HydraulicMount_C4", {"channel_loss_coefficient": 1.5, "cavitation": "on", "cavitation_width": 2e4}, _sine),
    ("HydraulicMount", {"cavitation": "on"}, lambda t: _step(t, -4e-3)),
]


@pytest.mark.parametrize("stem,start,make_input", AGREEMENT,
                         ids=["C1-sine", "C1-step", "C4-sine", "C4-limited-equilibrium", "C1-linear-paper-step",
                              "3ch-limited", "C1-limited-step-coarse", "C1-nvh", "C4-loss-cavitation",
                              "C1-cavitation-rebound-step"])
def test_native_equals_pythonfmu(fmu_dir, native_fmu_dir, stem, start, make_input):
    """Every output at every communication point of a 0.3 s run at 1 ms within 1e-9 of its range."""
    t = np.arange(301) * 1e-3
    x, v = make_input(t)
    sig = np.zeros(len(t), dtype=[("time", float), ("x", float), ("v", float)])
    sig["time"], sig["x"], sig["v"] = t, x, v
    md = read_model_description(str(fmu_dir / f"{stem}.fmu"))
    outputs = [o.name for o in md.modelVariables if o.causality == "output"]
    kw = dict(stop_time=0.3, output_interval=1e-3, input=sig, output=outputs, start_values=start)
    a = simulate_fmu(str(fmu_dir / f"{stem}.fmu"), **kw)
    b = simulate_fmu(str(native_fmu_dir / f"{stem}.fmu"), **kw)
    assert np.array_equal(a["time"], b["time"])
    for o in outputs:
        scale = max(np.ptp(a[o]), 1e-300)
        assert np.max(np.abs(a[o] - b[o])) <= 1e-9 * scale, o


def _run_both(fmu_dir, native_fmu_dir, stem, start, inputs, duration=0.3, dt=1e-3):
    """(pythonfmu result, native result, outputs) of the same fmpy run of ``stem``."""
    md = read_model_description(str(fmu_dir / f"{stem}.fmu"))
    outputs = [o.name for o in md.modelVariables if o.causality == "output"]
    kw = dict(stop_time=duration, output_interval=dt, input=inputs, output=outputs, start_values=start)
    return (simulate_fmu(str(fmu_dir / f"{stem}.fmu"), **kw), simulate_fmu(str(native_fmu_dir / f"{stem}.fmu"), **kw),
            outputs)


def _assert_close(a, b, names, rel=1e-9):
    assert np.array_equal(a["time"], b["time"])
    for o in names:
        scale = max(np.ptp(a[o]), 1e-300)
        assert np.max(np.abs(a[o] - b[o])) <= rel * scale, (o, np.max(np.abs(a[o] - b[o])) / scale)


@pytest.mark.parametrize("start", [{}, {"start": "rest", "M_e": 55.5, "B_t": 50.0}], ids=["equilibrium", "rest"])
def test_native_quarter_car_equals_pythonfmu(fmu_dir, native_fmu_dir, start):
    """Both start modes, every input driven (the first-order holds F + F_rate tau, h + hdot tau):
    every output within 1e-9 of its range."""
    t = np.arange(301) * 1e-3
    sig = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in ("F", "F_rate", "h", "hdot", "F_exc")])
    w = 2 * math.pi * 7.0
    sig["time"], sig["F"], sig["F_rate"] = t, 150 * np.sin(w * t), 150 * w * np.cos(w * t)
    sig["h"], sig["hdot"], sig["F_exc"] = 5e-3 * np.sin(2 * w * t), 1e-2 * w * np.cos(2 * w * t), 30 * np.cos(w * t)
    a, b, outputs = _run_both(fmu_dir, native_fmu_dir, "QuarterCar", start, sig)
    _assert_close(a, b, outputs)


@pytest.mark.parametrize("start", [{}, {"road_class": "E", "seed": 7, "speed": 13.0}], ids=["C", "E-seed7"])
def test_native_road_equals_pythonfmu(fmu_dir, native_fmu_dir, start):
    a, b, outputs = _run_both(fmu_dir, native_fmu_dir, "RoadProfile", start, None, duration=2.0)
    _assert_close(a, b, outputs)


@pytest.mark.parametrize("mount", [{}, {"decoupler_mode": "limited"}], ids=["C1", "C1-limited"])
def test_native_coupled_class_c_run_equals_pythonfmu(fmu_dir, native_fmu_dir, mount):
    """The class C coupled run (road, car and mount under the project's master, 1 s at 1 ms): every probe
    at every communication point within 1e-9 of its range."""
    from fmu_mount.cosim.coupled import coupled_cosimulation

    probes = [("mount", "F"), ("mount", "p1"), ("mount", "x"), ("car", "x_e"), ("car", "a_c"), ("car", "z_w"),
              ("road", "h")]
    runs = []
    for folder in (fmu_dir, native_fmu_dir):
        sim = coupled_cosimulation(folder, mount=mount, road={"road_class": "C", "speed": 20.0, "seed": 1})
        try:
            runs.append(sim.run(1.0, probes))
        finally:
            sim.close()
    _assert_close(runs[0], runs[1], [f"{c}.{v}" for c, v in probes])


# ------------------------------------------------------------------ Model Exchange
@pytest.mark.slow
@pytest.mark.parametrize("f", [10.0, 30.0])
@pytest.mark.parametrize("design", ["C1", "C4", "C9"])
def test_model_exchange_under_cvode_gives_the_exact_stiffness(native_fmu_dir, design, f):
    """First harmonic of F over 4 periods after 0.5 s of a 0.1 mm sine at 10 and 30 Hz, integrated by
    fmpy's CVode (rtol 1e-8, output interval 1e-5 s): |K*| within 0.2 %, loss angle within 0.2 deg.
    (One test per design and frequency: each run is its own, so the six can run on any worker.)"""
    from fmu_mount.physics import HydraulicMount

    stem = "HydraulicMount" if design == "C1" else f"HydraulicMount_{design}"
    path = native_fmu_dir / f"{stem}.fmu"
    exact = HydraulicMount.from_design(design)
    X, dt = 1e-4, 1e-5
    w, T = 2 * math.pi * f, 0.5 + 4 / f
    t = np.arange(int(round(T / dt)) + 1) * dt
    sig = np.zeros(len(t), dtype=[("time", float), ("x", float), ("v", float)])
    sig["time"], sig["x"], sig["v"] = t, X * np.sin(w * t), X * w * np.cos(w * t)
    r = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                     stop_time=T, output_interval=dt, input=sig, output=["F"])
    last = r["time"] > T - 4 / f + dt / 2  # 4 periods: 4/(f dt) samples, a whole number
    tt, F = r["time"][last], r["F"][last]
    K = 2 * (np.mean(F * np.sin(w * tt)) + 1j * np.mean(F * np.cos(w * tt))) / X
    Ke = complex(exact.dynamic_stiffness(f))
    assert abs(abs(K) / abs(Ke) - 1) < 2e-3, (f, abs(K), abs(Ke))
    assert abs(math.degrees(np.angle(K) - np.angle(Ke))) < 0.2, f


def test_nominals_from_the_fmu(native_fmu_dir, tmp_path):
    """fmi2GetNominalsOfContinuousStates gives the model description's nominals, state by state (volumes
    1e-8 m3, flows 1e-5 m3/s: the size of the states at a 0.1 mm excitation)."""
    from ctypes import c_double
    from fmpy.fmi2 import FMU2Model

    path = native_fmu_dir / "HydraulicMount.fmu"
    md = read_model_description(str(path))
    assert md.numberOfContinuousStates == 7
    expected = [float(d.variable.derivative.nominal) for d in md.derivatives]  # the states, in order
    assert expected == [1e-8, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-8]
    me = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "x")),
                   modelIdentifier="HydraulicMount", instanceName="me")
    me.instantiate()
    try:
        got = (c_double * 7)()
        me.getNominalsOfContinuousStates(got, 7)
        assert list(got) == expected
    finally:
        me.freeInstance()


# ------------------------------------------------------------------ bad values and call sequence
@pytest.fixture(scope="module")
def native_unzipped(native_fmu_dir, tmp_path_factory):
    return {stem: extract(str(native_fmu_dir / f"{stem}.fmu"), str(tmp_path_factory.mktemp(stem)))
            for stem in native_stems(native_fmu_dir)}


def native(native_fmu_dir, native_unzipped, stem="HydraulicMount", name="inst"):
    return Instance(native_fmu_dir / f"{stem}.fmu", name, unzipdir=native_unzipped[stem])


# the bad parameter values of the pythonfmu tests, for the models that have a C model file
NATIVE_BAD = [case for case in BAD_PARAMETERS if case[0] in MODEL_FILES]


@pytest.mark.parametrize("stem,name,value,allowed", NATIVE_BAD, ids=[f"{c[0]}-{c[1]}-{c[2]}" for c in NATIVE_BAD])
def test_bad_parameter_is_refused_by_the_setter(native_fmu_dir, native_unzipped, stem, name, value, allowed):
    """fmi2Error from the setter, a message naming the variable and the allowed range, the value kept;
    initialisation then succeeds with the kept value (the pythonfmu FMUs fail it instead)."""
    inst = native(native_fmu_dir, native_unzipped, stem)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        status = inst.set(**{name: value})
        assert status == ERROR
        text = inst.errors()[-1]
        assert f"'{name}'" in text and allowed in text, text
        inst.fmu.enterInitializationMode()
        assert inst.call(inst.fmu.exitInitializationMode) == OK
        kept = inst.get_value(name)
        start = next(v.start for v in inst.md.modelVariables if v.name == name)
        assert str(kept) == str(start) or float(kept) == float(start)
    finally:
        inst.close()


def test_relation_between_parameters_fails_initialisation(native_fmu_dir, native_unzipped):
    """p_vapour < p_atm, which no single range states: fmi2ExitInitializationMode returns fmi2Error with a
    message naming both, and leaves the instance in Initialization Mode, where valid values initialise."""
    inst = native(native_fmu_dir, native_unzipped)
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        assert inst.set(p_vapour=2e5) == OK  # in its own range (>= 0)
        inst.fmu.enterInitializationMode()
        assert inst.call(inst.fmu.exitInitializationMode) == ERROR
        assert any("'p_vapour' = 200000 Pa" in m and "p_atm" in m for m in inst.errors()), inst.errors()
        assert inst.set(p_vapour=2.3e3) == OK
        assert inst.call(inst.fmu.exitInitializationMode) == OK
    finally:
        inst.close()


def test_non_finite_input_is_refused_and_changes_nothing(native_fmu_dir, native_unzipped):
    """fmi2SetReal(x = NaN or inf) returns fmi2Error and keeps the last value; the run continues bit for
    bit as a run that never saw it."""
    ref = native(native_fmu_dir, native_unzipped, name="ref")
    inst = native(native_fmu_dir, native_unzipped)
    try:
        assert ref.init() == OK and inst.init() == OK
        expected = run(ref, 30)

        def poke(k):
            if k in (5, 17):
                assert inst.set(x=NAN) == ERROR
                assert inst.set(v=math.inf) == ERROR
                assert "input 'x' = nan m is invalid" in inst.errors()[-2]

        assert run(inst, 30, hook=poke) == expected
    finally:
        ref.close()
        inst.close()


def test_bad_steps_are_discarded_and_change_nothing(native_fmu_dir, native_unzipped):
    ref = native(native_fmu_dir, native_unzipped, name="ref")
    inst = native(native_fmu_dir, native_unzipped)
    try:
        assert ref.init() == OK and inst.init() == OK
        expected = run(ref, 20)
        rows = run(inst, 10)
        before = inst.get(*inst.outputs)
        for t, h in ((10 * DT, 0.0), (10 * DT, -DT), (10 * DT, NAN), (11 * DT, DT), (NAN, DT), (10 * DT, 1e3)):
            assert inst.step(t, h) == DISCARD, (t, h)
            assert inst.get(*inst.outputs) == before
        assert "does not follow the last communication point" in " ".join(inst.errors())
        assert f"needs more than {MAX_SUBSTEPS} substeps" in " ".join(inst.errors())
        rows += run(inst, 10, k0=10)
        assert rows == expected
    finally:
        ref.close()
        inst.close()


def test_calls_out_of_sequence_are_refused(native_fmu_dir, native_unzipped):
    """As the FMI 2.0 state machine says: fmi2Error with a message, and the instance stays usable."""
    inst = native(native_fmu_dir, native_unzipped)
    try:
        assert inst.call(inst.fmu.doStep, 0.0, DT) == ERROR  # before initialisation
        assert inst.call(inst.fmu.getReal, [inst.vr["F"]]) == ERROR  # Instantiated: no get
        assert inst.call(inst.fmu.exitInitializationMode) == ERROR
        assert "is not allowed in Instantiated" in inst.errors()[-1]
        assert inst.init() == OK
        assert inst.call(inst.fmu.enterInitializationMode) == ERROR
        assert inst.set(K_r=3e5) == ERROR  # fixed parameter after initialisation
        assert "is fixed" in inst.errors()[-1]
        assert inst.set(F=1.0) == ERROR  # an output
        assert inst.call(inst.fmu.setReal, [10_000], [1.0]) == ERROR  # no such value reference
        assert inst.step(0.0) == OK
        inst.fmu.terminate()
        assert inst.step(DT) == ERROR
        assert inst.call(inst.fmu.reset) == OK  # back to Instantiated with the start values
        assert inst.init() == OK and inst.step(0.0) == OK
    finally:
        inst.close()


def test_fmu_state_repeats_a_run_bit_for_bit(native_fmu_dir, native_unzipped):
    """getFMUstate / setFMUstate into the same instance, and serialize / deserialize into another
    instance (limited decoupler, nonlinear): the continued runs are equal bit for bit."""
    inst = native(native_fmu_dir, native_unzipped)
    other = native(native_fmu_dir, native_unzipped, name="other")
    try:
        params = {"decoupler_mode": "limited", "n_channels": 2}
        assert inst.init(**params) == OK and other.init() == OK
        run(inst, 15)
        state = inst.fmu.getFMUstate()
        first = run(inst, 25, k0=15)
        inst.fmu.setFMUstate(state)
        assert run(inst, 25, k0=15) == first
        inst.fmu.setFMUstate(state)
        data = inst.fmu.serializeFMUstate(state)
        restored = other.fmu.deSerializeFMUstate(data)
        other.fmu.setFMUstate(restored)
        assert run(other, 25, k0=15) == first
        assert other.call(other.fmu.deSerializeFMUstate, bytes(len(data))) == ERROR  # not a state
        other.fmu.freeFMUstate(restored)
        inst.fmu.freeFMUstate(state)
    finally:
        inst.close()
        other.close()


# ------------------------------------------------------------------ hosts without Python
def _bare_env(tmp_path):
    """No LD_PRELOAD, no PYTHON* variables, and a PATH with nothing on it (no Python)."""
    empty = tmp_path / "empty_path"
    empty.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    env["PATH"] = str(empty)
    return env


@pytest.fixture(scope="module")
def c_programs(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    assert cc, "a C compiler is needed (the native FMUs are built with it)"
    d = tmp_path_factory.mktemp("c_programs")
    import fmpy

    headers = Path(fmpy.__file__).resolve().parent / "c-code"  # the FMI 2.0 headers, for cycles.c
    for name in ("host", "cycles"):
        subprocess.run([cc, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-I", str(headers), "-o",
                        str(d / name), str(C_HOST / f"{name}.c"), "-ldl", "-lm"], check=True, capture_output=True,
                       text=True)
    return d


@pytest.mark.parametrize("parameters", [{}, {"decoupler_mode": "limited", "resistance_law": "paper",
                                             "n_channels": 2}], ids=["mount", "mount-limited"])
def test_c_host_without_python_matches_fmpy(native_fmu_dir, c_programs, tmp_path, parameters):
    """The C host with no LD_PRELOAD and no Python on PATH, unloading the library (dlclose) and
    returning normally from main: exit status 0, and every output equal to fmpy's bit for bit."""
    n = 150
    fmu = Extracted(native_fmu_dir / "HydraulicMount.fmu", tmp_path / "x")
    inputs = sample_inputs(fmu.inputs, n)
    original = c_host.python_env
    c_host.python_env = lambda style="path": _bare_env(tmp_path)
    try:
        out, rows = run_host(c_programs / "host", fmu, n, parameters=parameters, inputs=inputs, extra=("-e",))
    finally:
        c_host.python_env = original
    assert out.returncode == 0, out.stderr
    assert rows == fmpy_rows(native_fmu_dir / "HydraulicMount.fmu", fmu.dir, n, parameters, inputs)


def test_valgrind_100_cycles(native_fmu_dir, c_programs, tmp_path):
    """valgrind (memcheck) over 100 instantiate/initialise/step/state/free cycles: no invalid read or
    write, no definitely lost block, and every call returned what it should (exit 0)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:  # .ci/run installs it; on a developer machine without it, say what to install
        message = "valgrind is not installed: apt-get install valgrind (Debian) runs this test"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    fmu = Extracted(native_fmu_dir / "HydraulicMount.fmu", tmp_path / "x")
    out = subprocess.run([valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
                          str(c_programs / "cycles"), str(fmu.lib), fmu.md.guid, "100", "20", str(fmu.vr["x"]),
                          str(fmu.vr["F"])], capture_output=True, text=True, env=_bare_env(tmp_path), timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in out.stderr
    assert "definitely lost: 0 bytes" in out.stderr or "no leaks are possible" in out.stderr


def test_libcosim_runs_the_native_mount(native_fmu_dir, tmp_path):
    """libcosim (libcosimpy) loads the native FMU, steps it with a 1 ms base step and reads F, which
    equals fmpy's run with the same (zero) inputs and x set as a start value."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    path = native_fmu_dir / "HydraulicMount.fmu"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    execution = CosimExecution.from_step_size(step_size=int(1e6))  # ns
    slave = execution.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name="mount"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    assert execution.real_initial_value(slave, vr["x"], 1e-3)
    n = 100
    assert execution.step(n)
    F = observer.last_real_values(slave, [vr["F"], vr["p1"]])
    sig = np.zeros(2, dtype=[("time", float), ("x", float), ("v", float)])
    sig["time"] = [0.0, 1.0]
    sig["x"] = 1e-3
    ref = simulate_fmu(str(path), stop_time=n * 1e-3, output_interval=1e-3, input=sig, output=["F", "p1"])
    assert F[0] == pytest.approx(ref["F"][-1], rel=1e-12)
    assert F[1] == pytest.approx(ref["p1"][-1], rel=1e-12)


# ------------------------------------------------------------------ runs with either runtime
def test_scenario_runtime_key_and_cli_option(native_fmu_dir, fmu_dir, tmp_path, capsys):
    """A scenario's runtime key selects the native FMUs, --runtime overrides it, summary.json records the
    runtime of the FMUs that ran, and both runtimes give the same metrics (to 1e-9 relative: the FMUs
    agree to rounding); an unknown runtime is an error naming the key."""
    from fmu_mount.cli import main
    from fmu_mount.scenarios import ScenarioError, load_scenario

    text = (ROOT / "scenarios" / "step_c1.toml").read_text()
    native_file = tmp_path / "native.toml"
    native_file.write_text('runtime = "native"\n' + text)
    assert load_scenario(native_file).runtime == "native"
    summaries = {}
    for label, args in (("native", [str(native_file), "--fmu-dir", str(native_fmu_dir)]),
                        ("python", [str(native_file), "--runtime", "python", "--fmu-dir", str(fmu_dir)])):
        out = tmp_path / label
        assert main(["run", *args, "-o", str(out), "--quiet"]) == 0
        capsys.readouterr()
        summaries[label] = json.loads((out / "summary.json").read_text())
        assert summaries[label]["runtime"] == label
    for case, metrics in summaries["python"]["metrics"].items():
        for name, value in metrics.items():
            assert summaries["native"]["metrics"][case][name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
    bad = tmp_path / "bad.toml"
    bad.write_text('runtime = "java"\n' + text)
    with pytest.raises(ScenarioError, match="runtime.*'java'.*'python', 'native'"):
        load_scenario(bad)


# ------------------------------------------------------------------ random calls never crash the host
_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e308, -1e-320]))
_CALLS = st.lists(st.one_of(
    st.tuples(st.just("real"), st.integers(-2, 60), _VALUES),
    st.tuples(st.just("int"), st.integers(-2, 60), st.integers(-2 ** 31, 2 ** 31 - 1)),
    st.tuples(st.just("string"), st.integers(-2, 60), st.text(max_size=300)),
    st.tuples(st.just("step"), _VALUES, _VALUES),
    st.tuples(st.just("get"), st.integers(-2, 60), st.just(0.0)),
    st.tuples(st.just("phase"), st.sampled_from(["setup", "enter", "exit", "terminate", "reset"]), st.just(0.0)),
), max_size=25)


@settings(max_examples=40, deadline=None)
@given(calls=_CALLS)
def test_random_calls_return_a_status_and_never_crash(native_fmu_dir, native_unzipped, calls):
    """Any sequence of sets (any value reference, any value: NaN, inf, subnormal, long strings), steps
    (any time and size), gets and phase changes, in any order: every call returns a status (fmi2Fatal
    never), and the process lives on (a crash would end the test run)."""
    from ctypes import c_char_p, c_double, c_int, c_uint

    inst = native(native_fmu_dir, native_unzipped, name="fuzz")
    f = inst.fmu
    lib = f.dll
    try:
        for kind, a, b in calls:
            if kind == "real":
                status = lib.fmi2SetReal(f.component, (c_uint * 1)(a % 2 ** 32), 1, (c_double * 1)(b))
            elif kind == "int":
                status = lib.fmi2SetInteger(f.component, (c_uint * 1)(a % 2 ** 32), 1, (c_int * 1)(b))
            elif kind == "string":
                status = lib.fmi2SetString(f.component, (c_uint * 1)(a % 2 ** 32), 1,
                                           (c_char_p * 1)(b.encode("utf-8", "replace")))
            elif kind == "step":
                status = lib.fmi2DoStep(f.component, c_double(a), c_double(b), 1)
            elif kind == "get":
                status = lib.fmi2GetReal(f.component, (c_uint * 1)(a % 2 ** 32), 1, (c_double * 1)())
            else:
                status = {"setup": lambda: lib.fmi2SetupExperiment(f.component, 0, c_double(0), c_double(0), 0,
                                                                   c_double(0)),
                          "enter": lambda: lib.fmi2EnterInitializationMode(f.component),
                          "exit": lambda: lib.fmi2ExitInitializationMode(f.component),
                          "terminate": lambda: lib.fmi2Terminate(f.component),
                          "reset": lambda: lib.fmi2Reset(f.component)}[a]()
            assert status in (OK, 1, DISCARD, ERROR), (kind, a, b, status)
    finally:
        inst.close(terminate=False)


def test_build_error_is_one_line_and_writes_nothing(tmp_path):
    """A platform that cannot be built (no compiler for it, or an unknown one) is found before anything
    is built: exit status 1, one line naming the problem, no output folder."""
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "build_fmus.py", "--runtime", "native", "--platforms", "linux64,amiga",
                           "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [
        "FMU build failed: platform 'amiga' is unknown: allowed are linux64, win64, darwin64"]
    assert not out.exists()
