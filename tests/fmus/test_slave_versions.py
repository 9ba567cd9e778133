"""Two pythonfmu FMUs of one slave script in one host process, of this and of an earlier fmu-mount version.

pythonfmu 0.7.0 imports a slave script by its file stem once per process and runs it again at every
fmi2Instantiate with that module's dict as globals and a fresh dict as locals (its findClass; see
fmu_mount/fmus/slave_support.py).  So the script of a second FMU with the same stem (another design, a
fitted mount, an FMU built by another fmu-mount version) runs in the first one's module, and an exception
there crashes the host in pythonfmu's C++ (measured: a segfault in fmi2Instantiate when an FMU built at
8f07395 and one built with the base class of slave_support met in one fmpy process, either order).

These tests run findClass's steps in a child process (a crash or an exception fails the test, and the test
process keeps no slave module): import the first FMU's script from its resources folder, put the second
FMU's folder first on sys.path, run the second script in the first module, and check that nothing raised,
that the locals hold exactly one Fmi2Slave subclass, the module's own class (the one pythonfmu then takes
by name), and that the module's support was not replaced (its class's methods keep their own).
``data/previous/`` holds the slave script, support and variable table of an FMU built at 8f07395 (before
the base class), as data (``.txt``).
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

PREVIOUS = Path(__file__).resolve().parent / "data" / "previous"
STEM = "hydraulic_mount_fmu"

FIND_CLASS = r"""
import importlib, json, sys
from pythonfmu import Fmi2Slave
first, second, stem = sys.argv[1:4]
sys.path.insert(0, first)
module = importlib.import_module(stem)
support = module.__dict__.get("_support")
sys.path.insert(0, second)
found = {}
exec(compile(open(f"{second}/{stem}.py").read(), stem, "exec"), module.__dict__, found)
classes = [name for name, value in found.items() if isinstance(value, type) and issubclass(value, Fmi2Slave)]
print(json.dumps({"classes": classes, "own": [found[n] is getattr(module, n) for n in classes],
                  "support_kept": module.__dict__.get("_support") is support}))
"""


def _resources(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder / "resources"


def _previous(folder: Path) -> Path:
    folder.mkdir()
    for text in PREVIOUS.glob("*.py.txt"):
        shutil.copy(text, folder / text.name[:-len(".txt")])
    return folder


@pytest.fixture
def folders(fmu_dir, tmp_path):
    return {"previous": _previous(tmp_path / "previous"),
            "current": _resources(fmu_dir / "HydraulicMount.fmu", tmp_path / "current"),
            "current, another FMU": _resources(fmu_dir / "HydraulicMount_C4.fmu", tmp_path / "c4")}


@pytest.mark.parametrize("first,second", [("previous", "current"), ("current", "previous"),
                                          ("current", "current, another FMU"), ("current", "current")])
def test_a_second_fmus_script_runs_in_the_first_ones_module_without_raising(folders, first, second):
    done = subprocess.run([sys.executable, "-c", FIND_CLASS, str(folders[first]), str(folders[second]), STEM],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found == {"classes": ["HydraulicMount"], "own": [True], "support_kept": True}, found
