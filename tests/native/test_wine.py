"""The win64 build runs, under wine, and gives the linux64 build's numbers bit for bit.

Each native FMU's own sources/ (the session's native build, ``native_fmu_dir``; as listed in its model
description) are cross-compiled for win64 with ziglang (fmu_mount.toolchain), and so is the C host
tests/fmus/c_host/host.c.  Debian's
wine64 runs the Windows host against the DLL (WINEDEBUG=-all, the FMU folder as Z:/abs/path); the
linux64 host runs against the FMU's linux64 binary with the same arguments and input rows.  Both
read the inputs and print every output as the bits of the doubles (-x: the Windows C runtime's
%.17g and strtod are not always exact in the 17th digit, glibc's are); the outputs must be equal.  They are: every
operation is an IEEE 754 one, compiled without contraction (toolchain.C_FLAGS), and the road's
sin, cos and pow come from common/detmath.c instead of the two C libraries (whose results differ in
the last bit: with them the road differed by ~1e-16 relative).

wine is installed by .ci/run when it is missing (apt-get install wine64); on a developer machine
without it this module is skipped with that instruction (in CI, CI=true, it fails instead).
"""
import math
import os
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmu_mount import toolchain as tc
from tests.support.wine import find_wine

pytestmark = [pytest.mark.fmu, pytest.mark.slow]  # each test runs wine
HOST_C = Path(__file__).resolve().parents[1] / "fmus" / "c_host" / "host.c"


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    wine = find_wine()
    d = tmp_path_factory.mktemp("hosts")
    linux = tc.compile_c([HOST_C], d / "host", "linux64", kind="executable")
    windows = tc.compile_c([HOST_C], d / "host.exe", "win64", kind="executable")
    return wine, linux, windows


def _unpack(fmu_dir, model, folder):
    fmu = fmu_dir / f"{model}.fmu"
    root = folder / model
    with zipfile.ZipFile(fmu) as z:
        z.extractall(root)
    md = ET.parse(root / "modelDescription.xml").getroot()
    sources = [root / "sources" / f.get("name") for f in md.find("CoSimulation/SourceFiles")]
    dll = tc.compile_c(sources, root / "binaries" / "win64" / f"{model}.dll", "win64",
                       include_dirs=[root / "sources"])
    assert tc.missing_exports(dll) == []
    vr = {v.get("name"): v.get("valueReference") for v in md.iter("ScalarVariable")}
    outputs = [v.get("valueReference") for v in md.iter("ScalarVariable") if v.get("causality") == "output"]
    return root, md.get("guid"), vr, outputs


def _parse(text):
    """The host's rows, printed with -x (the bits of each double in hexadecimal), as doubles."""
    rows = [line.split(",") for line in text.replace("\r", "").strip().splitlines()[1:]]
    return np.array([[int(x, 16) for x in row] for row in rows], dtype=np.uint64).view(float)


def _run_both(hosts, root, model, guid, args, stdin=""):
    wine, linux, windows = hosts
    lin = subprocess.run([str(linux), str(root / "binaries" / "linux64" / f"{model}.so"), guid,
                          (root / "resources").as_uri(), *args, "-x", "-e"],
                         input=stdin, capture_output=True, text=True, timeout=120)
    env = {**os.environ, "WINEDEBUG": "-all"}
    win_root = "Z:" + root.as_posix()
    win = subprocess.run([wine, str(windows), f"{win_root}/binaries/win64/{model}.dll", guid,
                          f"file:///{win_root}/resources", *args, "-x", "-e"],
                         input=stdin, capture_output=True, text=True, timeout=300, env=env)
    assert lin.returncode == 0, lin.stderr
    assert win.returncode == 0, win.stderr
    a, b = _parse(lin.stdout), _parse(win.stdout)
    assert a.shape == b.shape and a.shape[0] > 1
    return a, b


def test_road_profile_bit_for_bit(hosts, native_fmu_dir, tmp_path):
    root, guid, vr, outputs = _unpack(native_fmu_dir, "RoadProfile", tmp_path)
    args = ["0", "0.001", "3000", "-y", ",".join(outputs), "-s", f"{vr['road_class']}=D", "-i", f"{vr['seed']}=17"]
    a, b = _run_both(hosts, root, "RoadProfile", guid, args)
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("start", ["equilibrium", "rest"])
def test_quarter_car_bit_for_bit(hosts, native_fmu_dir, tmp_path, start):
    root, guid, vr, outputs = _unpack(native_fmu_dir, "QuarterCar", tmp_path)
    inputs = ["F", "F_rate", "h", "hdot", "F_exc"]
    rows = []
    for k in range(2001):
        t = k * 1e-3
        values = np.array([300 * math.sin(44 * t), 300 * 44 * math.cos(44 * t), 0.01 * math.sin(9 * t),
                           0.09 * math.cos(9 * t), 50.0 if t > 0.3 else 0.0])
        rows.append(" ".join(f"0x{b:016x}" for b in values.view(np.uint64)))  # the bits (host -x)
    args = ["0", "0.001", "2000", "-s", f"{vr['start']}={start}", "-u", ",".join(vr[n] for n in inputs),
            "-y", ",".join(outputs)]
    a, b = _run_both(hosts, root, "QuarterCar", guid, args, "\n".join(rows) + "\n")
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("parameters", [{}, {"resistance_law": "paper", "decoupler_mode": "linear"}],
                         ids=["C1", "paper-linear"])
def test_hydraulic_mount_bit_for_bit(hosts, native_fmu_dir, tmp_path, parameters):
    """The mount without its smooth limits (the limited decoupler and cavitation call the C library's
    exp and log1p, whose last bits differ between the two C libraries: measured 5.4e-16 of the range
    of the outputs with decoupler_mode = limited)."""
    root, guid, vr, outputs = _unpack(native_fmu_dir, "HydraulicMount", tmp_path)
    rows = []
    for k in range(2001):
        t = k * 1e-3
        values = np.array([0.002 * math.sin(2 * math.pi * 8 * t), 0.002 * 2 * math.pi * 8 * math.cos(2 * math.pi * 8 * t)])
        rows.append(" ".join(f"0x{b:016x}" for b in values.view(np.uint64)))
    args = ["0", "0.001", "2000", "-u", f"{vr['x']},{vr['v']}", "-y", ",".join(outputs)]
    for name, value in parameters.items():
        args += ["-s", f"{vr[name]}={value}"]
    a, b = _run_both(hosts, root, "HydraulicMount", guid, args, "\n".join(rows) + "\n")
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))
