"""What every FMU build shares: the error type, deterministic zips, units, the checks, the runtimes.

* :class:`BuildError`: the one exception of the build layer, listing the problems;
* :func:`write_zip`: the one zip writer (sorted new entries, fixed time stamps, atomic replace), used
  to pack a native FMU and to rewrite a pythonfmu FMU's model description and documentation;
* :func:`unit_definitions`: ``<UnitDefinitions>`` with the SI base-unit exponents of
  :data:`fmu_mount.physics.UNITS` (FMI 2.0 and 3.0 write them alike);
* :func:`check_fmu`: fmpy's validation plus this project's rules (a list of problems, empty = fine);
* the runtimes: :func:`fmu_runtime` (read from a built FMU), :func:`resolve_runtime` and the default
  FMU folders.

``min`` for strictly positive quantities: FMI's ``min`` is inclusive, so a quantity that must be > 0
gets ``min="0"`` and its description says "must be > 0"; the physics rejects exactly 0 with a
ParameterError naming the parameter.
"""
from __future__ import annotations

import math
import os
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

from .._io import atomic_path
from ..physics import DESIGNS, UNITS, check_choice, design_flat_values

__all__ = ["BuildError", "ZIP_DATE", "BASE_UNITS", "write_zip", "rewrite_zip", "unit_definitions", "check_fmu",
           "design_start_values", "NATIVE_GENERATION_TOOL", "RUNTIMES", "FMI_VERSIONS", "FMU_NAMES",
           "DEFAULT_FMU_DIRS", "FMI3_FMU_DIR", "fmu_runtime", "resolve_runtime", "default_fmu_dir",
           "check_fmi_version"]

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
# Units whose SI factor is not 1 (UNITS holds exponents only).
UNIT_FACTORS = {"deg": math.pi / 180.0}
ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the time stamp of every zip entry the build writes

FMU_NAMES = ("HydraulicMount.fmu", "QuarterCar.fmu", "RoadProfile.fmu", "Powertrain.fmu")
RUNTIMES = ("python", "native")
# The default FMU folder of each runtime (pythonfmu FMUs, native FMUs).
# build_fmus.py's default output folder of each runtime; the commands' default is the same folder name in the
# user cache (default_fmu_dir)
DEFAULT_FMU_DIRS = {"python": Path("build/fmus"), "native": Path("build/fmus-native")}
FMI_VERSIONS = (2, 3)  # 3: native FMUs only (pythonfmu 0.7.0 writes FMI 2.0)
FMI3_FMU_DIR = Path("build/fmus-native-fmi3")  # the default folder of the FMI 3.0 native FMUs
NATIVE_GENERATION_TOOL = "fmu-mount (native)"  # the generationTool of the native FMUs' model descriptions


class BuildError(RuntimeError):
    """The build failed; ``problems`` lists what is wrong."""

    def __init__(self, problems):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("FMU build failed:\n  " + "\n  ".join(self.problems))


def write_zip(path, entries: dict[str, bytes], *, keep_from=None, mode: int | None = None) -> Path:
    """Write the zip ``path`` atomically: the entries of the zip ``keep_from`` that ``entries`` does not
    replace (their time stamps and attributes kept, in their order), then ``entries`` sorted by name,
    each with :data:`ZIP_DATE` (mode 0o755 under ``binaries/``, else 0o644): the same inputs give the
    same bytes.  ``mode``: the file's permission bits (default: a new file's under the umask)."""
    path = Path(path)
    with atomic_path(path, mode=mode) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
            if keep_from is not None:
                with zipfile.ZipFile(keep_from) as src:
                    for info in src.infolist():
                        if info.filename not in entries:
                            dst.writestr(info, src.read(info), zipfile.ZIP_DEFLATED)
            for name in sorted(entries):
                info = zipfile.ZipInfo(name, ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
                dst.writestr(info, entries[name])
    return path


def rewrite_zip(path, replace: dict[str, bytes]) -> None:
    """Add or replace the entries ``replace`` of the zip at ``path`` (atomically, its mode kept)."""
    write_zip(path, replace, keep_from=path, mode=os.stat(path).st_mode & 0o777)


def design_start_values(design: str) -> dict:
    """Start values of the mount FMU for catalogue design ``design`` (C1-C9).

    ``n_channels`` and ``channel[k].area/length`` from :func:`fmu_mount.physics.design_flat_values`
    (the FMU's flat names); unused channels keep the base geometry (the FMU's defaults).
    """
    from ..fmus.variables import MOUNT_N_MAX

    return design_flat_values(check_choice("design", design, DESIGNS), n_max=MOUNT_N_MAX)


def unit_definitions(model: str, used, extra=None) -> ET.Element:
    """``<UnitDefinitions>`` of the units ``used``, with SI base-unit exponents from physics.UNITS
    (and ``extra``: more units of the same form)."""
    used = sorted(used)
    units_known = {**UNITS, **(extra or {})}
    unknown = [u for u in used if u not in units_known]
    if unknown:
        raise BuildError([f"{model}: unit(s) {unknown} are not in fmu_mount.physics.UNITS"])
    units = ET.Element("UnitDefinitions")
    for u in used:
        unit = ET.SubElement(units, "Unit", name=u)
        base = {k: str(v) for k, v in units_known[u].items()}
        base = {k: base[k] for k in BASE_UNITS if k in base}
        if u in UNIT_FACTORS:
            base["factor"] = repr(UNIT_FACTORS[u])
        ET.SubElement(unit, "BaseUnit", base)
    return units


def check_fmu(path) -> list[str]:
    """fmpy's validation plus this project's rules; an empty list means the FMU is fine."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    path = str(path)
    problems = list(validate_fmu(path))
    if problems:
        return problems
    md = read_model_description(path)
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if not v.description:
            problems.append(f"variable {v.name} has no description")
        if v.type == "Real" and v.causality in ("input", "output", "parameter"):
            if not v.unit:
                problems.append(f"Real {v.causality} {v.name} has no unit")
            elif v.unit not in units:
                problems.append(f"unit {v.unit} of {v.name} is not in UnitDefinitions")
        if v.type == "Integer" and v.variability not in ("fixed", "tunable", "discrete", "constant"):
            problems.append(f"Integer {v.name} has variability {v.variability}")
    for u in md.outputs:
        if u.dependencies is None:
            problems.append(f"output {u.variable.name} declares no dependencies")
    de = md.defaultExperiment
    if de is None or de.stepSize is None or de.stopTime is None:
        problems.append("no DefaultExperiment with stopTime and stepSize")
    return problems


def check_fmi_version(runtime: str, fmi_version) -> None:
    """Raise :class:`BuildError` unless ``fmi_version`` is 2, or 3 with the native runtime."""
    if fmi_version not in FMI_VERSIONS:
        raise BuildError([f"fmi_version = {fmi_version!r}: allowed are 2 and 3"])
    if fmi_version == 3 and runtime != "native":
        raise BuildError([f"fmi_version = 3 with runtime = {runtime!r}: FMI 3.0 FMUs are built for the native "
                          "runtime only (pythonfmu 0.7.0 writes FMI 2.0); use --runtime native"])


def fmu_runtime(fmu_path) -> str:
    """"native" or "python": the runtime of the FMU at ``fmu_path``, read from its model description's
    generationTool (the native FMI 3.0 FMUs': "fmu-mount (native, FMI 3.0)")."""
    with zipfile.ZipFile(fmu_path) as z:
        tool = ET.fromstring(z.read("modelDescription.xml")).get("generationTool", "")
    return "native" if tool == NATIVE_GENERATION_TOOL or tool.startswith("fmu-mount (native, ") else "python"


def resolve_runtime(runtime=None, fmu_dir=None, scenario_runtime=None) -> tuple[str, Path]:
    """(runtime, FMU folder): the runtime given (a command-line option), else the scenario's, else
    "python"; the folder given, else that runtime's default (COMMON contract 4)."""
    runtime = check_choice("runtime", runtime or scenario_runtime or "python", RUNTIMES)
    return runtime, Path(fmu_dir) if fmu_dir is not None else default_fmu_dir(runtime)


def default_fmu_dir(runtime: str = "python") -> Path:
    """The FMU folder of ``runtime`` ("python" or "native") that commands use without ``--fmu-dir``: in the
    user cache (:func:`fmu_mount.cache.fmu_cache_dir`), never the working directory.  build_fmus.py's own
    default output stays :data:`DEFAULT_FMU_DIRS` (``build/`` of the project)."""
    from ..cache import fmu_cache_dir

    return fmu_cache_dir(DEFAULT_FMU_DIRS[check_choice("runtime", runtime, RUNTIMES)].name)
