"""Build the FMI 3.0 native FMU of a model from the same C sources as its FMI 2.0 one.

The binary is compiled from

* the model file (``models/<stem>.c``: the equations, the one place they are written),
* the version-neutral core (``core/instance.c``: every rule of an FMU), as in the FMI 2.0 build,
* the FMI 3.0 adapter (``fmi3/fmi3.c``), every fmi3 function over the core (the FMI 2.0 build has
  ``fmi2/fmi2.c`` in its place),

with ``config.h`` of the FMI 2.0 build (:func:`fmu_mount.build.native.config_header`) and
``fmi3_config.h`` (:func:`config_header`), both from the variable table.  ``modelDescription.xml``
is :func:`model_description`;
``sources/buildDescription.xml`` lists the sources (FMI 3.0 keeps them out of the model
description).  Co-Simulation and Model Exchange are one binary per platform,
``binaries/x86_64-linux/<id>.so`` by default; ``--platforms`` as for FMI 2.0 adds
``x86_64-windows/<id>.dll`` (win64) and ``x86_64-darwin`` / ``aarch64-darwin/<id>.dylib`` (darwin64:
the two slices of the universal build, one per folder).
The zip is deterministic (the FMI 2.0 build's writer) and the instantiation token a hash of the
inputs, so the same sources give the same bytes.

The rows of :mod:`fmu_mount.fmus.variables` (value reference = row number) describe every variable
of a native FMU once.  The FMI 2.0 build writes its ``modelDescription.xml`` and ``config.h`` from
them; this module writes, from the same rows,

* the FMI 3.0 ``modelDescription.xml`` (:func:`model_description`): the FMI 2.0 variable set as
  ``Float64``/``Int32``/``Boolean``/``String`` with units and display units, a ``nominal`` on every
  continuous state, the independent variable ``time`` (FMI 3.0 requires one), the array views of
  :data:`ARRAYS`, and a ``ModelStructure`` with ``Output``, ``ContinuousStateDerivative`` and
  ``InitialUnknown`` (dependencies by value reference, as FMI 3.0 has them);
* ``fmi3_config.h`` (:func:`config_header`): the value reference of ``time``, the array views as
  lists of FMI 2.0 value references, and the dependency table that ``fmi3GetVariableDependencies``
  answers from (the same lists as the model structure).

Value references: the table's rows keep theirs (0..NV-1), so an FMI 3.0 and an FMI 2.0 FMU of one
model share them; ``time`` is NV and the arrays follow (NV+1, ...).

Array views (:data:`ARRAYS`): ``channel_area[4]`` and ``channel_length[4]`` are the four
``channel[k].area`` / ``channel[k].length`` parameters as one FMI 3.0 array each: the same storage,
so setting the array sets the scalars and the other way round (the last set wins).  They read
better in tools that show FMI 3.0 arrays as one parameter; the scalars stay for the FMI 2.0 names.

Display units (:data:`DISPLAY_UNITS`): FMI's rule ``value_display = factor * value + offset``; a
variable gets the first display unit of its unit as its ``displayUnit``.  The numbers stay SI.
"""
from __future__ import annotations

import copy
import math
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

from .common import BuildError, unit_definitions
from .native import (DEFAULT_PLATFORMS, DERIVATIVE_UNITS, _guid, _slave_class, native_sources,
                     pack_fmu, table)
from .native import config_header as fmi2_config_header

__all__ = ["ARRAYS", "DISPLAY_UNITS", "Array", "time_vr", "arrays_of", "model_description", "config_header",
           "FMI3_PLATFORM", "FMI3_TUPLES", "build_fmi3_fmu", "build_description", "fmi3_binaries",
           "fmi3_sources"]

# unit -> ((display unit, factor), ...): value in the display unit = factor * SI value
DISPLAY_UNITS = {
    "m": (("mm", 1e3),),
    "m/s": (("mm/s", 1e3),),
    "m/s2": (("g_n", 1.0 / 9.80665),),
    "s": (("ms", 1e3),),
    "N": (("kN", 1e-3),),
    "N/s": (("kN/s", 1e-3),),
    "N/m": (("N/mm", 1e-3),),
    "Pa": (("kPa", 1e-3), ("bar", 1e-5)),
    "m2": (("mm2", 1e6),),
    "m3": (("cm3", 1e6),),
    "m3/s": (("l/min", 6e4),),
}


class Array:
    """An FMI 3.0 array view over scalar rows: ``name`` with elements ``element.format(k)``, k = 1..size."""

    def __init__(self, name: str, element: str, size: int, description: str):
        self.name, self.element, self.size, self.description = name, element, size, description

    def elements(self) -> list[str]:
        return [self.element.format(k) for k in range(1, self.size + 1)]


ARRAYS = {
    "HydraulicMount": (
        Array("channel_area", "channel[{}].area", 4, "cross-section areas of inertia channels 1..4 [m2]: "
              "element k-1 is channel[k].area (one storage: setting either sets both)"),
        Array("channel_length", "channel[{}].length", 4, "lengths of inertia channels 1..4 [m]: element k-1 is "
              "channel[k].length (one storage: setting either sets both)"),
    ),
}

_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
_KINDS = {"dependent": 5, "constant": 1, "fixed": 2, "tunable": 3, "discrete": 4}  # fmi3DependencyKind


def time_vr(rows) -> int:
    """Value reference of the independent variable ``time``: the first after the table's."""
    return len(rows)


def arrays_of(model: str, rows) -> list[tuple[int, Array, list[int]]]:
    """(value reference, array, element value references) of the model's array views."""
    vr = {r.name: i for i, r in enumerate(rows)}
    out = []
    for j, a in enumerate(ARRAYS.get(model, ())):
        missing = [e for e in a.elements() if e not in vr]
        if missing:
            raise BuildError(f"{model}: array {a.name}: no variable {missing[0]!r} in the table")
        out.append((time_vr(rows) + 1 + j, a, [vr[e] for e in a.elements()]))
    return out


def _number(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    x = float(x)
    if math.isinf(x):
        return "INF" if x > 0 else "-INF"
    return repr(x)


def _states(rows) -> list[int]:
    """Value references of the continuous states, in the order of their derivatives."""
    vr = {r.name: i for i, r in enumerate(rows)}
    return [vr[r.derivative_of] for r in rows if r.derivative_of]


def _structure(model: str, rows) -> dict:
    """{"outputs": [(vr, deps, kinds)], "derivatives": [...], "initial": [...]} by value reference, as
    the FMI 2.0 build declares them (fmu_mount.build.native.model_description): an output's
    dependencies are the inputs it depends on at communication points; a derivative depends on all
    knowns (deps None); an initial unknown that is an output on its initial inputs and every
    parameter (the array views included), a state or derivative on all knowns."""
    vr = {r.name: i for i, r in enumerate(rows)}
    states = set(_states(rows))
    parameters = [i for i, r in enumerate(rows) if r.causality == "parameter"]
    parameters += [avr for avr, _, _ in arrays_of(model, rows)]
    outputs, derivatives, initial = [], [], []
    for i, r in enumerate(rows):
        if r.causality == "output":
            deps = sorted(((vr[name], kind) for name, kind in r.depends))
            outputs.append((i, [d for d, _ in deps], [k for _, k in deps]))
            initial.append((i, sorted({vr[name] for name in r.initial_depends} | set(parameters)), None))
        elif r.derivative_of:
            derivatives.append((i, None, None))
            initial.append((i, None, None))
        elif i in states:
            initial.append((i, None, None))
    initial.sort(key=lambda u: u[0])
    return {"outputs": outputs, "derivatives": derivatives, "initial": initial}


def _variable(parent, r, index: int, states: set, derivative_vr: dict):
    tag = _TYPES.get(r.type)
    if tag is None:
        raise BuildError(f"variable {r.name!r}: type {r.type!r} has no FMI 3.0 counterpart")
    a = {"name": r.name, "valueReference": str(index), "description": r.description, "causality": r.causality,
         "variability": r.variability}
    calculated = r.causality == "output" or index in states or r.derivative_of
    if calculated:
        a["initial"] = "calculated"
    if tag == "Float64":
        if r.unit is not None:
            a["unit"] = r.unit
            if r.unit in DISPLAY_UNITS:
                a["displayUnit"] = DISPLAY_UNITS[r.unit][0][0]
        if r.derivative_of:
            a["derivative"] = str(derivative_vr[r.derivative_of])
        if r.minimum is not None:
            a["min"] = _number(float(r.minimum))
        if r.maximum is not None:
            a["max"] = _number(float(r.maximum))
        if r.nominal is not None:
            a["nominal"] = _number(float(r.nominal))
        elif index in states:
            raise BuildError(f"continuous state {r.name!r} has no nominal in the variable table")
    elif tag == "Int32":
        if r.minimum is not None:
            a["min"] = str(int(r.minimum))
        if r.maximum is not None:
            a["max"] = str(int(r.maximum))
    if r.start is not None and not calculated and tag != "String":
        a["start"] = _number(r.start) if tag != "Boolean" else ("true" if r.start else "false")
    el = ET.SubElement(parent, tag, a)
    if tag == "String" and r.start is not None and not calculated:
        ET.SubElement(el, "Start", value=str(r.start))
    return el


def model_description(model: str, rows, *, guid: str, description: str, unit_definitions: ET.Element,
                      default_experiment: dict | None = None, author: str = "",
                      generation_tool: str = "fmu-mount (native, FMI 3.0)") -> bytes:
    """The FMI 3.0 ``modelDescription.xml`` of ``model`` (Model Exchange and Co-Simulation, model
    identifier ``model``) from its variable table ``rows``.  ``unit_definitions``: the
    ``<UnitDefinitions>`` element of the FMI 2.0 build (``fmu_mount.build.common.unit_definitions``), which
    gets the display units; ``default_experiment``: startTime/stopTime/stepSize."""
    rows = list(rows)
    names = [r.name for r in rows]
    if len(set(names)) != len(names):
        raise BuildError(f"{model}: variable names are not unique")
    derivative_vr = {}
    vr = {r.name: i for i, r in enumerate(rows)}
    for i, r in enumerate(rows):
        if r.derivative_of:
            if r.derivative_of not in vr:
                raise BuildError(f"{model}: {r.name} is the derivative of unknown variable {r.derivative_of!r}")
            derivative_vr[r.derivative_of] = vr[r.derivative_of]
    states = set(_states(rows))
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": model, "instantiationToken": guid, "description": description,
        "author": author, "generationTool": generation_tool, "variableNamingConvention": "flat"})
    common = {"modelIdentifier": model, "canGetAndSetFMUState": "true", "canSerializeFMUState": "true"}
    from ..native import needs_completed_integrator_step

    ET.SubElement(root, "ModelExchange", {**common, "needsCompletedIntegratorStep":
                                          "true" if needs_completed_integrator_step(model) else "false"})
    ET.SubElement(root, "CoSimulation", {**common, "canHandleVariableCommunicationStepSize": "true",
                                         "hasEventMode": "false", "providesIntermediateUpdate": "false",
                                         "canReturnEarlyAfterIntermediateUpdate": "false"})
    for unit in unit_definitions:  # FMI 2.0 and 3.0 write units alike; 3.0 gets display units here
        for name, factor in DISPLAY_UNITS.get(unit.get("name"), ()):
            ET.SubElement(unit, "DisplayUnit", name=name, factor=repr(factor))
    root.append(unit_definitions)
    ET.SubElement(root, "LogCategories")
    for cat, text in (("logStatusError", "errors: bad values, calls out of sequence, refused steps"),
                      ("logStatusWarning", "warnings (a run that leaves the model's validity)"),
                      ("logAll", "every message (with debug logging on)")):
        ET.SubElement(root[-1], "Category", name=cat, description=text)
    if default_experiment:
        ET.SubElement(root, "DefaultExperiment", {k: _number(v) for k, v in default_experiment.items()})
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", {"name": "time", "valueReference": str(time_vr(rows)),
                                         "causality": "independent", "variability": "continuous", "unit": "s",
                                         "description": "simulation time [s]"})
    for i, r in enumerate(rows):
        _variable(variables, r, i, states, derivative_vr)
    for avr, a, elements in arrays_of(model, rows):
        first = rows[elements[0]]
        el = _variable(variables, first, avr, states, derivative_vr)
        el.set("name", a.name)
        el.set("description", a.description)
        el.set("start", " ".join(_number(rows[e].start) for e in elements))
        ET.SubElement(el, "Dimension", start=str(a.size))
    structure = ET.SubElement(root, "ModelStructure")
    s = _structure(model, rows)
    for tag, key in (("Output", "outputs"), ("ContinuousStateDerivative", "derivatives"),
                     ("InitialUnknown", "initial")):
        for i, deps, kinds in s[key]:
            a = {"valueReference": str(i)}
            if deps is not None:
                a["dependencies"] = " ".join(map(str, deps))
                if kinds is not None:
                    a["dependenciesKind"] = " ".join(kinds)
            ET.SubElement(structure, tag, a)
    ET.indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def config_header(model: str, rows) -> str:
    """``fmi3_config.h``: what fmu_mount/native/fmi3/fmi3.c needs beyond config.h (the same as the FMI 2.0 build's)."""
    arrays = arrays_of(model, rows)
    s = _structure(model, rows)
    dependents = [u for key in ("outputs", "derivatives") for u in s[key] if u[1] is not None]
    # an output listed with dependencies; other unknowns depend on all knowns and are not listed
    lines = [f"/* Generated by fmu_mount/build/fmi3.py from the variable table of {model}. */",
             "#ifndef FMU_MOUNT_FMI3_CONFIG_H", "#define FMU_MOUNT_FMI3_CONFIG_H", "",
             f"#define FMI3_VR_TIME {time_vr(rows)}u", "#define FMI3_NZ 0",
             f"#define FMI3_N_ARRAYS {len(arrays)}",
             f"#define FMI3_MAX_ARRAY {max([a.size for _, a, _ in arrays] + [1])}",
             f"#define FMI3_N_DEPENDENTS {len(dependents)}", "",
             "typedef struct { fmi3ValueReference vr; size_t first, size; } Fmi3Array;",
             "typedef struct { fmi3ValueReference vr; size_t first, n; } Fmi3Dependent;", ""]
    elements, first = [], 0
    entries = []
    for avr, a, el in arrays:
        entries.append(f"    {{{avr}u, {first}, {a.size}}}, /* {a.name} */")
        elements += el
        first += a.size
    lines.append("static const Fmi3Array FMI3_ARRAYS[] = {")
    lines += entries or ["    {0u, 0, 0} /* none */"]
    lines.append("};")
    lines.append("static const ValueReference FMI3_ARRAY_ELEMENTS[] = {"
                 + (", ".join(f"{e}u" for e in elements) or "0u") + "};")
    independents, kinds, entries, first = [], [], [], 0
    for vr, deps, ks in dependents:
        entries.append(f"    {{{vr}u, {first}, {len(deps)}}}, /* {rows[vr].name} */")
        independents += deps
        kinds += [_KINDS[k] for k in (ks or ["dependent"] * len(deps))]
        first += len(deps)
    lines.append("static const Fmi3Dependent FMI3_DEPENDENTS[] = {")
    lines += entries or ["    {0u, 0, 0} /* none */"]
    lines.append("};")
    lines.append("static const fmi3ValueReference FMI3_INDEPENDENTS[] = {"
                 + (", ".join(f"{d}u" for d in independents) or "0u") + "};")
    lines.append("static const int FMI3_KINDS[] = {" + (", ".join(map(str, kinds)) or "0") + "};")
    lines += ["", "#endif", ""]
    return "\n".join(lines)

FMI3_PLATFORM = "x86_64-linux"  # FMI 3.0 platform tuple of the binary built with the C compiler on PATH
# --platforms name (the FMI 2.0 folder, fmu_mount.toolchain.PLATFORMS) -> FMI 3.0 platform tuples,
# each with the Mach-O architecture of its slice (darwin64 is built as one universal binary; FMI 3.0
# has a folder per architecture and gets each slice on its own)
FMI3_TUPLES = {"linux64": (("x86_64-linux", None),), "win64": (("x86_64-windows", None),),
               "darwin64": (("x86_64-darwin", "x86_64"), ("aarch64-darwin", "arm64"))}
_MACHO_CPU = {"x86_64": 0x01000007, "arm64": 0x0100000C}


def build_description(model: str, c_files) -> bytes:
    """``sources/buildDescription.xml``: one source file set compiling to the model identifier."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model)
    files = ET.SubElement(config, "SourceFileSet", language="C99")
    for name in c_files:
        ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(config, "Library", name="m")
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _slice(data: bytes, arch: str) -> bytes:
    """The ``arch`` slice of a universal (fat) Mach-O, stored unchanged in it (its code signature kept)."""
    magic, n = struct.unpack_from(">II", data, 0)
    if magic != 0xCAFEBABE:
        raise BuildError(f"the darwin64 binary is not a universal Mach-O (magic {magic:#x})")
    for k in range(n):
        cpu, _, offset, size, _ = struct.unpack_from(">IIIII", data, 8 + 20 * k)
        if cpu == _MACHO_CPU[arch]:
            return data[offset:offset + size]
    raise BuildError(f"the darwin64 binary has no {arch} slice")


def fmi3_binaries(platform: str, name: str, data: bytes) -> dict:
    """The zip entries of one compiled binary in an FMI 3.0 FMU: ``binaries/<tuple>/<name>`` per
    platform tuple of :data:`FMI3_TUPLES`."""
    return {f"binaries/{folder}/{name}": data if arch is None else _slice(data, arch)
            for folder, arch in FMI3_TUPLES[platform]}


def build_fmi3_fmu(model: str, out_dir, *, stem: str | None = None, start_values: dict | None = None,
                   extra_description: str = "", platforms=DEFAULT_PLATFORMS) -> Path:
    """Build ``<out_dir>/<stem>.fmu``, the FMI 3.0 native FMU of ``model``; returns its path (not yet
    validated: :func:`fmu_mount.build.common.check_fmu`).  ``platforms``: as for FMI 2.0 (linux64, win64,
    darwin64), written to the FMI 3.0 folders of :data:`FMI3_TUPLES`."""
    sources, c_files, xml = fmi3_sources(model, start_values, extra_description)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return pack_fmu(out_dir / f"{stem or model}.fmu", model, xml, sources, c_files, platforms, fmi3_binaries)


def fmi3_sources(model: str, start_values: dict | None = None, extra_description: str = ""):
    """(sources, C files, modelDescription.xml) of the FMI 3.0 native FMU of ``model``: what ``sources/``
    of the FMU holds (the generated headers included; the fuzz harnesses compile it too)."""
    sources, c_files, file_stem = native_sources(model, version=3)
    rows = table(model, start_values)
    slave = _slave_class(model)
    de = slave.default_experiment
    description = (slave.description + " " + extra_description).strip() + (
        " Native FMU (C), FMI 3.0: Co-Simulation steps as the pythonfmu slave; Model Exchange exposes the states.")
    units = unit_definitions(model, {r.unit for r in rows if r.unit} | {"s"}, DERIVATIVE_UNITS)  # "s": time

    def describe(token):
        return model_description(model, rows, guid=token, description=description,
                                 unit_definitions=copy.deepcopy(units), author=slave.author,
                                 default_experiment={"startTime": de.start_time, "stopTime": de.stop_time,
                                                     "stepSize": de.step_size})

    # the token hashes the sources and both descriptions (the FMI 3.0 one without its token)
    token = _guid(model, rows, {**sources, "fmi3 modelDescription.xml": describe("")})
    sources["config.h"] = fmi2_config_header(model, rows, token, file_stem).encode()
    sources["fmi3_config.h"] = config_header(model, rows).encode()
    sources["buildDescription.xml"] = build_description(model, c_files)
    return sources, c_files, describe(token)
