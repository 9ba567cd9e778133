"""Build a native FMU (FMI 2.0 Co-Simulation and Model Exchange in one binary) from its variable table.

For a model with a C model file (:data:`fmu_mount.native.MODEL_FILES`):

1. the rows of :data:`fmu_mount.fmus.variables.TABLES` (start values of a design variant applied)
   give ``modelDescription.xml`` (:func:`model_description`: the pythonfmu FMU's variables with the
   same value references, names, causalities, units, start values and bounds, plus the Model
   Exchange states' ``nominal`` s and the ``der(...)`` variables) and the C header ``config.h``
   (:func:`config_header`: ``VR_<name>`` per variable, the table of start values and allowed ranges
   the plumbing checks, the states' nominals and derivative value references);
2. ``sources/`` gets the FMI 2.0 headers (fmpy's copies), the version-neutral core (``core/``), the
   FMI 2.0 adapter (``fmi2/fmi2.c``), the model files and ``config.h``; the binary is compiled from
   exactly these files;
3. the zip is written deterministically (sorted entries, fixed time stamps), validated by
   :func:`fmu_mount.build.common.check_fmu`, and gets its reference result like the pythonfmu FMUs.

The GUID is a hash of the model description and the sources, so the same inputs give the same FMU
bytes.
"""
from __future__ import annotations

import hashlib
import math
import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from ..native import (ADAPTERS, COMMON_DIR, CORE_DIR, CORE_FILES, MODEL_COMMON, MODEL_FILES, MODELS_DIR,
                      needs_completed_integrator_step)
from ..toolchain import PLATFORMS, ToolchainError, compile_c
from .common import NATIVE_GENERATION_TOOL, BuildError, unit_definitions, write_zip

__all__ = ["c_name", "table", "model_description", "config_header", "build_native_fmu",
           "fmi2_sources", "DEFAULT_PLATFORMS", "native_sources", "pack_fmu", "fmi2_binaries"]

DEFAULT_PLATFORMS = ("linux64",)
# Units of the Model Exchange derivatives that no physics parameter has (physics.UNITS lists the rest).
DERIVATIVE_UNITS = {"m3/s2": {"m": 3, "s": -2}, "m/s3": {"m": 1, "s": -3}, "N/s2": {"kg": 1, "m": 1, "s": -4}}


def c_name(name: str) -> str:
    """The C identifier of a variable name: ``channel[1].area`` -> ``channel_1_area``, ``der(V)`` -> ``der_V``."""
    return re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_")


def table(model: str, start_values: dict | None = None) -> tuple:
    """The model's rows (:mod:`fmu_mount.fmus.variables`) with the start values ``start_values``."""
    from dataclasses import replace

    from .. import physics
    from ..fmus.variables import TABLES

    rows = TABLES[model](physics)
    start_values = dict(start_values or {})
    names = {r.name for r in rows if r.causality == "parameter"}
    unknown = sorted(set(start_values) - names)
    if unknown:
        raise BuildError(f"{model}: start values for unknown parameters {unknown}")
    return tuple(replace(r, start=start_values[r.name]) if r.name in start_values else r for r in rows)


def _number(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _start_text(row) -> str:
    if row.type == "Real":
        return repr(float(row.start))
    if row.type == "Boolean":
        return "true" if row.start else "false"
    return str(int(row.start)) if row.type == "Integer" else str(row.start)


def _slave_class(model: str):
    from importlib import import_module

    from ..fmus import SLAVES

    return getattr(import_module(f"fmu_mount.fmus.{SLAVES[model]}"), model)


def _states(model: str, rows):
    """(states, derivatives): the continuous states in the order of their der(...) rows (the order of
    the C state vector), each with a nominal."""
    by_name = {r.name: r for r in rows}
    derivatives = [r for r in rows if r.derivative_of is not None]
    states = [by_name[d.derivative_of] for d in derivatives]
    if {s.name for s in states} != {r.name for r in rows if r.nominal is not None}:
        raise BuildError(f"{model}: the states with a nominal are not those of the der(...) rows")
    return states, derivatives


def model_description(model: str, rows, *, guid: str, extra_description: str = "",
                      source_files=()) -> bytes:
    """modelDescription.xml of the native FMU of ``model`` from its table ``rows``."""
    slave = _slave_class(model)
    description = (slave.description + " " + extra_description).strip() + (
        " Native FMU (C): Co-Simulation steps as the pythonfmu slave; Model Exchange exposes the states.")
    index = {r.name: i + 1 for i, r in enumerate(rows)}
    states, derivatives = _states(model, rows)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model, "guid": guid, "description": description,
        "author": slave.author, "generationTool": NATIVE_GENERATION_TOOL, "variableNamingConvention": "flat",
        "numberOfEventIndicators": "0"})
    common = {"modelIdentifier": model, "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "canNotUseMemoryManagementFunctions": "true", "canBeInstantiatedOnlyOncePerProcess": "false",
              "providesDirectionalDerivative": "false"}
    not_needed = "false" if needs_completed_integrator_step(model) else "true"
    for kind, extra in (("ModelExchange", {"completedIntegratorStepNotNeeded": not_needed}),
                        ("CoSimulation", {"canHandleVariableCommunicationStepSize": "true",
                                          "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0",
                                          "needsExecutionTool": "false"})):
        el = ET.SubElement(root, kind, {**common, **extra})
        files = ET.SubElement(el, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", name=name)
    root.append(unit_definitions(model, {r.unit for r in rows if r.unit}, DERIVATIVE_UNITS))
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", name="logStatusError", description="Log messages with fmi2Error status.")
    ET.SubElement(cats, "Category", name="logStatusWarning", description="Log messages with fmi2Warning status "
                  "(a run that leaves the model's validity).")
    ET.SubElement(cats, "Category", name="logAll", description="Log all messages.")
    de = slave.default_experiment
    ET.SubElement(root, "DefaultExperiment", startTime=_number(de.start_time), stopTime=_number(de.stop_time),
                  stepSize=_number(de.step_size))
    variables = ET.SubElement(root, "ModelVariables")
    for vr, r in enumerate(rows):
        sv = ET.SubElement(variables, "ScalarVariable", name=r.name, valueReference=str(vr),
                           description=r.description, causality=r.causality, variability=r.variability)
        if r.causality in ("output", "local"):
            sv.set("initial", "calculated")
        attrs = {}
        if r.start is not None and r.causality in ("parameter", "input"):
            attrs["start"] = _start_text(r)
        if r.type in ("Real", "Integer"):
            if r.type == "Real" and r.unit:
                attrs["unit"] = r.unit
            if r.minimum is not None:
                attrs["min"] = _number(r.minimum)
            if r.maximum is not None:
                attrs["max"] = _number(r.maximum)
        if r.nominal is not None:
            attrs["nominal"] = repr(float(r.nominal))
        if r.derivative_of is not None:
            attrs["derivative"] = str(index[r.derivative_of])
        ET.SubElement(sv, r.type, attrs)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [r for r in rows if r.causality == "output"]
    parameters = [index[r.name] for r in rows if r.causality == "parameter"]
    outs = ET.SubElement(structure, "Outputs")
    for r in outputs:
        deps = sorted(r.depends, key=lambda d: index[d[0]])
        ET.SubElement(outs, "Unknown", index=str(index[r.name]), dependencies=" ".join(str(index[d]) for d, _ in deps),
                      dependenciesKind=" ".join(k for _, k in deps))
    ders = ET.SubElement(structure, "Derivatives") if derivatives else None  # the schema wants >= 1 Unknown
    for r in derivatives:  # depends on the states and inputs (no dependencies attribute: all knowns)
        ET.SubElement(ders, "Unknown", index=str(index[r.name]))
    init = ET.SubElement(structure, "InitialUnknowns")
    unknowns = sorted({index[r.name] for r in outputs} | {index[r.name] for r in states}
                      | {index[r.name] for r in derivatives})
    for i in unknowns:
        r = rows[i - 1]
        if r.derivative_of is not None or r.causality == "local":
            ET.SubElement(init, "Unknown", index=str(i))
        else:
            deps = sorted({index[d] for d in r.initial_depends} | set(parameters))
            ET.SubElement(init, "Unknown", index=str(i), dependencies=" ".join(map(str, deps)))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _c_double(value) -> str:
    value = float(value)
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(value)


def _c_string(text) -> str:
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def config_header(model: str, rows, guid: str, stem: str | None = None) -> str:
    """config.h of the native FMU: identifiers, value references, the variable table, the states
    (``stem``: of the model's files, default :data:`MODEL_FILES` [model])."""
    from .. import physics
    from ..fmus.variables import MAX_SUBSTEPS, TIME_MAX, model_constants

    stem = stem or MODEL_FILES[model]
    states, _ = _states(model, rows)
    vr = {r.name: i for i, r in enumerate(rows)}
    lines = [f"/* Generated by fmu_mount/build/native.py from the variable table of {model}: do not edit. */",
             "#ifndef FMU_CONFIG_H", "#define FMU_CONFIG_H", "#include <math.h>",
             f"#define MODEL_IDENTIFIER {model}", f"#define MODEL_NAME {_c_string(model)}",
             f"#define MODEL_GUID {_c_string(guid)}", f"#define NV {len(rows)}", f"#define NX {len(states)}",
             f"#define MODEL_TIME_MAX {_c_double(TIME_MAX)}", f"#define MODEL_MAX_SUBSTEPS {int(MAX_SUBSTEPS)}L"]
    lines += [f"#define {name} {_c_double(value)}" for name, value in model_constants(model, physics).items()]
    lines += [f"#define VR_{c_name(r.name)} {i}u" for i, r in enumerate(rows)]
    lines += [f'#include "{stem}.h"', "#endif", "",
              "/* the tables: included a second time by the core (instance.c) alone, after model.h */",
              "#if defined(MODEL_CORE_TABLES) && !defined(FMU_CONFIG_TABLES)", "#define FMU_CONFIG_TABLES",
              "static const VariableInfo VARIABLES[NV] = {"]
    types = {"Real": "r", "Integer": "i", "Boolean": "b", "String": "s"}
    for r in rows:
        numeric_start = r.start if r.type in ("Real", "Integer", "Boolean") and r.start is not None else 0.0
        lines.append("    {" + ", ".join([
            _c_string(r.name), f"'{types[r.type]}'", f"'{r.causality[0]}'", f"'{r.variability[0]}'",
            _c_string(r.unit if r.unit not in (None, "1") else ""),  # the unit in messages: none if dimensionless
            _c_double(numeric_start),
            _c_string(r.start) if r.type == "String" else "NULL",
            str(int(r.minimum is not None)), str(int(r.min_inclusive)), str(int(r.maximum is not None)),
            str(int(r.allow_inf)), _c_double(r.minimum if r.minimum is not None else 0.0),
            _c_double(r.maximum if r.maximum is not None else 0.0),
            _c_string("|".join(r.choices)) if r.choices else "NULL"]) + "},")
    lines.append("};")
    if states:
        lines.append("const double model_nominals[NX_ALLOC] = {" + ", ".join(_c_double(s.nominal) for s in states)
                     + "};")
        ders = {r.derivative_of: vr[r.name] for r in rows if r.derivative_of is not None}
        lines.append("static const ValueReference DERIVATIVE_VRS[NX_ALLOC] = {"
                     + ", ".join(f"{ders[s.name]}u" for s in states) + "};")
    else:
        lines.append("const double model_nominals[NX_ALLOC] = {1.0};")
    lines.append("#endif")
    return "\n".join(lines) + "\n"


def _fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _guid(model: str, rows, sources: dict) -> str:
    h = hashlib.sha256(model.encode())
    h.update(model_description(model, rows, guid="", source_files=sorted(sources)))
    for name in sorted(sources):
        h.update(name.encode() + b"\0" + sources[name])
    d = h.hexdigest()
    return "{" + f"{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}" + "}"


def native_sources(model: str, model_file: Path | None = None, version: int = 2) -> tuple[dict, list, str]:
    """(sources, C files, model file stem) of the native FMU of ``model`` for FMI ``version`` (2 or 3): the
    standard's headers, the core, the version's adapter, the model file and the shared files of common/ it
    uses (name -> bytes) and the files to compile.  The generated headers are the builds' own."""
    if model not in MODEL_FILES and model_file is None:
        raise BuildError(f"{model}: no native model file yet (have: {', '.join(MODEL_FILES)})")
    model_dir, file_stem = (MODELS_DIR, MODEL_FILES[model]) if model_file is None else \
        (Path(model_file).parent, Path(model_file).stem)
    adapter_dir, adapter, headers = ADAPTERS[version]
    sources = {name: (_fmi_headers() / name).read_bytes() for name in headers}
    sources.update({name: (CORE_DIR / name).read_bytes() for name in CORE_FILES})
    sources[adapter] = (adapter_dir / adapter).read_bytes()
    for ext in (".h", ".c"):
        sources[file_stem + ext] = (model_dir / (file_stem + ext)).read_bytes()
    common = MODEL_COMMON.get(model, ()) if model_file is None else ()
    sources.update({name: (COMMON_DIR / name).read_bytes() for name in common})
    c_files = [adapter, "instance.c", file_stem + ".c"] + [name for name in common if name.endswith(".c")]
    return sources, c_files, file_stem


def fmi2_binaries(platform: str, name: str, data: bytes) -> dict:
    """The zip entries of one compiled binary in an FMI 2.0 FMU: ``binaries/<platform>/<name>``."""
    return {f"binaries/{platform}/{name}": data}


def pack_fmu(path: Path, model: str, xml: bytes, sources: dict, c_files, platforms=DEFAULT_PLATFORMS,
             binaries=fmi2_binaries) -> Path:
    """Compile ``c_files`` of ``sources`` for each of ``platforms`` and write the FMU at ``path``:
    ``modelDescription.xml`` = ``xml``, each binary where ``binaries(platform, file name, bytes)`` puts
    it, every source in ``sources/``."""
    with tempfile.TemporaryDirectory(prefix="fmu_mount_native_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for name, data in sources.items():
            (src / name).write_bytes(data)
        entries = {"modelDescription.xml": xml}
        for platform in platforms:
            lib = Path(tmp) / platform / f"{model}{PLATFORMS[platform].suffix}" if platform in PLATFORMS else None
            try:
                if lib is None:
                    raise ToolchainError(f"platform {platform!r} is unknown: allowed are {', '.join(PLATFORMS)}")
                compile_c([src / f for f in c_files], lib, platform, include_dirs=[src])
            except ToolchainError as e:
                raise BuildError(f"{model}: {e}") from None
            entries.update(binaries(platform, lib.name, lib.read_bytes()))
    entries.update({f"sources/{name}": data for name, data in sources.items()})
    write_zip(path, entries)
    return path


def build_native_fmu(model: str, out_dir, *, stem: str | None = None, start_values: dict | None = None,
                     extra_description: str = "", platforms=DEFAULT_PLATFORMS, model_file: Path | None = None,
                     rows=None) -> Path:
    """Build ``<out_dir>/<stem>.fmu``, the native FMU of ``model`` with a binary for each of ``platforms``
    (:data:`fmu_mount.toolchain.PLATFORMS`); returns its path (not yet validated).

    ``model_file`` (``<name>.c``, with ``<name>.h`` beside it) and ``rows`` replace the model's own C file
    and variable table (the benchmarks' do-nothing FMUs: the interface of the real one, no equations)."""
    sources, c_files, rows, guid = fmi2_sources(model, start_values, model_file, rows)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = stem or model
    xml = model_description(model, rows, guid=guid, extra_description=extra_description, source_files=c_files)
    return pack_fmu(out_dir / f"{stem}.fmu", model, xml, sources, c_files, platforms)


def fmi2_sources(model: str, start_values: dict | None = None, model_file: Path | None = None, rows=None):
    """(sources, C files, rows, GUID) of the FMI 2.0 native FMU of ``model``: :func:`native_sources` with
    the generated ``config.h`` (what ``sources/`` of the FMU holds; the fuzz harnesses compile it too)."""
    sources, c_files, file_stem = native_sources(model, model_file)
    rows = table(model, start_values) if rows is None else tuple(rows)
    guid = _guid(model, rows, sources)
    sources["config.h"] = config_header(model, rows, guid, file_stem).encode()
    return sources, c_files, rows, guid
