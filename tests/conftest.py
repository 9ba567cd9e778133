"""Shared fixtures.

``fmu_dir``, ``native_fmu_dir`` and ``native_fmi3_fmu_dir`` build the FMUs once per test run, in a
subprocess (a pythonfmu build imports the slave scripts by their file stem; building in the test
process would leave those modules cached there), into a folder of the run's temporary directory.
Under pytest-xdist (``make test`` runs ``-n auto``) that folder is shared by the workers: the first
worker to need it builds it under a file lock, the others wait for it and reuse it.

How ``make test`` spreads the tests over the xdist workers (``--dist loadgroup --no-loadscope-reorder``,
:func:`pytest_collection_modifyitems`): a module is one unit of work (one worker runs it, so its module
fixtures are computed once), except a test marked ``slow`` that needs no module-, class- or
package-scoped fixture, which is a unit by itself (any worker may take it, beside the rest of its
module); the units holding a ``slow`` test are handed out first, the rest in collection order, so no
long unit starts when the other worker has nothing left to do.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from filelock import FileLock

ROOT = Path(__file__).resolve().parents[1]
BUILT_DESIGNS = ("C4", "C9")


def _shared_scope(item) -> bool:
    """Whether ``item`` uses a fixture shared by the tests of a module, class or package (autouse ones
    aside: they are cheap set-ups that run again on another worker)."""
    return any(defs[-1].scope in ("module", "class", "package") and not getattr(defs[-1], "_autouse", False)
               for defs in item._fixtureinfo.name2fixturedefs.values() if defs)


def pytest_collection_modifyitems(config, items):
    """Units of work for pytest-xdist's loadgroup scheduling and their order (module docstring)."""
    units = {}
    for item in items:
        alone = item.get_closest_marker("slow") is not None and not _shared_scope(item)
        unit = item.nodeid if alone else item.nodeid.split("::", 1)[0]
        if not alone:
            item.add_marker(pytest.mark.xdist_group(unit))
        units.setdefault(unit, []).append(item)
    slow = {u: any(i.get_closest_marker("slow") for i in members) for u, members in units.items()}
    items[:] = [i for u in sorted(units, key=lambda u: not slow[u]) for i in units[u]]


def _built_once(tmp_path_factory, name: str, options, docs: bool = False) -> Path:
    """``build_fmus.py OPTIONS --out <run temp>/<name>`` (and ``--docs <that folder>/fmus.md``), run once
    per test run (all xdist workers)."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the run's folder, above every worker's own
    folder, done = root / name, root / f"{name}.done"
    with FileLock(str(root / f"{name}.lock")):
        if not done.is_file():
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir()
            docs_option = ["--docs", str(folder / "fmus.md")] if docs else []
            subprocess.run([sys.executable, "build_fmus.py", *options, *docs_option, "--out", str(folder)],
                           check=True, cwd=ROOT)
            done.write_text("")
    return folder


def _designs():
    return [option for design in BUILT_DESIGNS for option in ("--design", design)]


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Folder with HydraulicMount.fmu, QuarterCar.fmu, RoadProfile.fmu, HydraulicMount_C4/C9.fmu,
    their reference folders and ``fmus.md``."""
    return _built_once(tmp_path_factory, "fmus", _designs(), docs=True)


@pytest.fixture(scope="session")
def native_fmu_dir(tmp_path_factory) -> Path:
    """Folder with the native FMUs (``build_fmus.py --runtime native``) of every model that has a C model
    file, and HydraulicMount_C4/C9.fmu."""
    return _built_once(tmp_path_factory, "fmus_native", ["--runtime", "native", *_designs()])


@pytest.fixture(scope="session")
def native_fmi3_fmu_dir(tmp_path_factory) -> Path:
    """Folder with the FMI 3.0 native FMUs (``build_fmus.py --runtime native --fmi-version 3``) of every
    model that has a C model file, and HydraulicMount_C4.fmu."""
    return _built_once(tmp_path_factory, "fmus_native_fmi3", ["--runtime", "native", "--fmi-version", "3",
                                                              "--design", "C4"])


@pytest.fixture(params=["python", "native"])
def any_fmu_dir(request) -> Path:
    """The pythonfmu FMUs' folder (``fmu_dir``) or the native FMUs' (``native_fmu_dir``): a test taking
    it holds for both runtimes."""
    return request.getfixturevalue("fmu_dir" if request.param == "python" else "native_fmu_dir")


# fmpy's logger proxy (fmpy.logging.addLoggerProxy) formats printf-style messages in C and forwards
# them to ONE process-wide Python logger: the one of the last callbacks it was given.  A test that
# passes its own logger (simulate_fmu(logger=...), an Instance with its own callbacks) leaves that
# target pointing at a ctypes callback that is freed when the run or instance ends; the next message
# of any FMU in the process then calls freed memory (measured: a segfault in the powertrain test
# after the validity tests' dwells).  After every test the target is a live fmpy default logger again.
_DEFAULT_CALLBACKS = []


@pytest.fixture(autouse=True)
def _fmpy_logger_target_alive():
    yield
    from ctypes import byref

    from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free, printLogMessage)
    from fmpy.logging import addLoggerProxy

    if not _DEFAULT_CALLBACKS:
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(printLogMessage)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _DEFAULT_CALLBACKS.append(cb)
    addLoggerProxy(byref(_DEFAULT_CALLBACKS[0]))
