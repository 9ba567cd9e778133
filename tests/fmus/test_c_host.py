"""The FMUs in a non-Python host: tests/fmus/c_host/host.c, compiled with the system C compiler.

The host dlopens binaries/linux64/<id>.so, instantiates with the resource location
``file:///abs/path/resources`` (three slashes), sets start values, initialises, sets inputs,
steps and prints every output with %.17g.  It runs with LD_PRELOAD of the shared libpython of
this interpreter (the FMU binary does not link it) and with the Python environment found either
through PATH (this venv's bin first) or PYTHONHOME + PYTHONPATH, as docs/hosts.md describes.
The printed values must equal fmpy's for the same calls bit for bit.
"""
import math
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from tests.fmus.test_robustness import DT, OK, Instance

pytestmark = pytest.mark.fmu

HOST_C = Path(__file__).resolve().parent / "c_host" / "host.c"


def _libpython():
    """The shared libpython of this interpreter, or None (a static build has none)."""
    libdir = Path(sysconfig.get_config_var("LIBDIR") or "/nonexistent")
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        if name and ".so" in name and (libdir / name).is_file():
            return libdir / name
    return None


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH: the C host cannot be built")
    if _libpython() is None:
        pytest.skip("this Python has no shared libpython (built without --enable-shared): a C host "
                    "cannot load the FMUs")
    exe = tmp_path_factory.mktemp("c_host") / "host"
    subprocess.run([cc, "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(HOST_C), "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


def python_env(style="path"):
    """Environment for a C host: LD_PRELOAD of libpython plus PATH, or PYTHONHOME + PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    env["LD_PRELOAD"] = str(_libpython())
    if style == "path":
        env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    else:
        env["PYTHONHOME"] = sys.base_prefix
        env["PYTHONPATH"] = os.pathsep.join(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    return env


class Extracted:
    def __init__(self, fmu_path, where):
        self.md = read_model_description(str(fmu_path))
        self.dir = Path(extract(str(fmu_path), str(where)))
        ident = self.md.coSimulation.modelIdentifier
        self.lib = self.dir / "binaries" / "linux64" / f"{ident}.so"
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.type = {v.name: v.type for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def uri(self, kind="three"):
        res = str(self.dir / "resources")
        return {"three": "file://" + res, "one": "file:" + res, "localhost": "file://localhost" + res,
                "plain": res}[kind]


def run_host(host, fmu, n, *, parameters=None, inputs=None, uri="three", env="path", extra=(), timeout=120):
    """(completed process, rows of floats) of the C host over n steps of DT."""
    args = [str(host), str(fmu.lib), fmu.md.guid, fmu.uri(uri), "0", repr(DT), str(n)]
    for name, value in (parameters or {}).items():
        flag = {"Real": "-r", "Integer": "-i", "String": "-s"}[fmu.type[name]]
        args += [flag, f"{fmu.vr[name]}={value if isinstance(value, str) else repr(value)}"]
    if fmu.inputs:
        args += ["-u", ",".join(str(fmu.vr[i]) for i in fmu.inputs)]
    args += ["-y", ",".join(str(fmu.vr[o]) for o in fmu.outputs), *extra]
    stdin = "".join(" ".join(repr(float(inputs[k][j])) for j in range(len(fmu.inputs))) + "\n"
                    for k in range(n + 1)) if fmu.inputs else ""
    out = subprocess.run(args, input=stdin, capture_output=True, text=True, env=python_env(env),
                         timeout=timeout)
    lines = out.stdout.strip().splitlines()
    rows = [[float(x) for x in line.split(",")[1:]] for line in lines[1:]]
    return out, rows


def fmpy_rows(fmu_path, unzipdir, n, parameters, inputs):
    """The same calls as the C host, through fmpy."""
    inst = Instance(fmu_path, "fmpy", unzipdir=str(unzipdir))
    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.set(**(parameters or {}))
        inst.fmu.enterInitializationMode()
        rows = []
        for k in range(n + 1):
            if inst.inputs:
                inst.fmu.setReal([inst.vr[i] for i in inst.inputs], list(map(float, inputs[k])))
            if k == 0:
                inst.fmu.exitInitializationMode()
            rows.append(inst.get(*inst.outputs))
            if k < n:
                assert inst.step(k * DT) == OK
        return rows
    finally:
        inst.close()


def _inputs(names, n):
    return [[(100.0 if name in ("F", "F_exc") else 1e-3) * math.sin(0.21 * k + j) for j, name in enumerate(names)]
            for k in range(n + 1)]


CASES = [
    ("HydraulicMount", {}),
    ("HydraulicMount", {"decoupler_mode": "limited", "resistance_law": "paper", "n_channels": 2}),
    ("QuarterCar", {"start": "rest", "M_e": 55.5}),
    ("RoadProfile", {"road_class": "D", "seed": 3, "speed": 17.5}),
]


@pytest.mark.parametrize("stem,parameters", CASES, ids=["mount", "mount-limited", "car-rest", "road"])
def test_c_host_matches_fmpy_bit_for_bit(fmu_dir, host, tmp_path, stem, parameters):
    """Every output of 150 steps, printed by the C host with %.17g, equals fmpy's (exactly: the same
    Python code runs on the same doubles, only the host differs); exit status 0."""
    n = 150
    fmu = Extracted(fmu_dir / f"{stem}.fmu", tmp_path / "x")
    inputs = _inputs(fmu.inputs, n)
    out, rows = run_host(host, fmu, n, parameters=parameters, inputs=inputs)
    assert out.returncode == 0, out.stderr[-3000:]
    assert len(rows) == n + 1
    assert rows == fmpy_rows(fmu_dir / f"{stem}.fmu", fmu.dir, n, parameters, inputs)
    assert any(abs(v) > 0 for row in rows for v in row)


def test_c_host_with_pythonhome_and_pythonpath(fmu_dir, host, tmp_path):
    """The other way to find the environment: PYTHONHOME (the base interpreter) + PYTHONPATH (this
    venv's site-packages, for numpy) instead of PATH; same numbers."""
    n = 50
    fmu = Extracted(fmu_dir / "HydraulicMount.fmu", tmp_path / "x")
    inputs = _inputs(fmu.inputs, n)
    out_home, rows_home = run_host(host, fmu, n, inputs=inputs, env="home")
    out_path, rows_path = run_host(host, fmu, n, inputs=inputs, env="path")
    assert out_home.returncode == 0 and out_path.returncode == 0, out_home.stderr[-2000:]
    assert rows_home == rows_path and len(rows_home) == n + 1


def test_c_host_sees_the_documented_status_codes(fmu_dir, host, tmp_path):
    """From C: a bad parameter gives fmi2Fatal (4) at fmi2ExitInitializationMode with the logged
    message naming it; a NaN input gives fmi2Discard (2) from fmi2DoStep with the message; the
    '%' in a value arrives literally through the host's vfprintf."""
    fmu = Extracted(fmu_dir / "HydraulicMount.fmu", tmp_path / "x")
    inputs = _inputs(fmu.inputs, 5)
    out, _ = run_host(host, fmu, 5, parameters={"K_r": float("nan")}, inputs=inputs)
    assert out.returncode == 14, out.stderr
    assert "STATUS fmi2ExitInitializationMode 4 fmi2Fatal" in out.stderr
    assert "parameter 'K_r' = nan N/m is invalid: allowed is a finite number > 0" in out.stderr
    inputs[3][0] = float("nan")
    out, rows = run_host(host, fmu, 5, parameters={"resistance_law": "paper"}, inputs=inputs)
    assert out.returncode == 12, out.stderr
    assert "STATUS fmi2DoStep 2 fmi2Discard" in out.stderr and "input 'x' = nan m is invalid" in out.stderr
    assert len(rows) == 4 and all(math.isfinite(v) for row in rows for v in row)
    out, _ = run_host(host, fmu, 1, parameters={"initial_state": "%s%n%s 50%"}, inputs=inputs)
    assert out.returncode == 14 and "parameter 'initial_state' = '%s%n%s 50%' is invalid" in out.stderr


def test_resource_uri_variants(fmu_dir, host, tmp_path):
    """file:///abs (three slashes) and a plain /abs path work.  file:/abs and file://localhost/abs
    crash pythonfmu 0.7.0's fmi2Instantiate (it strips only a literal 'file://', then calls a NULL
    class object in C++ before any Python code of the FMU runs: nothing in the FMU can guard it).
    Those two run in a subprocess and their outcome is recorded, not asserted."""
    fmu = Extracted(fmu_dir / "RoadProfile.fmu", tmp_path / "x")
    outcome = {}
    for kind in ("three", "plain", "one", "localhost"):
        out, rows = run_host(host, fmu, 3, uri=kind)
        rc = out.returncode
        outcome[kind] = (f"killed by {signal.Signals(-rc).name}" if rc < 0 else f"exit {rc}", len(rows))
    print("resource location outcomes:", outcome)
    assert outcome["three"] == ("exit 0", 4) and outcome["plain"] == ("exit 0", 4)
    for kind in ("one", "localhost"):
        assert outcome[kind][1] == 0  # never a wrong result: no rows at all


def test_normal_exit_outcome_is_recorded(fmu_dir, host, tmp_path):
    """With -e the host returns from main, which runs pythonfmu 0.7.0's library exit code (it
    releases its interpreter state after the C++ runtime destroyed it: a use after free, see
    docs/hosts.md).  The numbers are all printed before that; record whether the process then
    aborts (it did on this machine, with numpy's bundled libgfortran reporting the damaged heap)."""
    fmu = Extracted(fmu_dir / "HydraulicMount.fmu", tmp_path / "x")
    n = 5
    inputs = _inputs(fmu.inputs, n)
    out, rows = run_host(host, fmu, n, inputs=inputs, extra=("-e",))
    rc = out.returncode
    print("normal exit:", f"killed by {signal.Signals(-rc).name}" if rc < 0 else f"exit {rc}",
          out.stderr.strip().splitlines()[-1:])
    assert len(rows) == n + 1
