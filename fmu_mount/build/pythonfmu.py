"""The pythonfmu FMUs: pack a slave of :mod:`fmu_mount.fmus`, complete its model description.

1. ``pythonfmu.builder.FmuBuilder.build_FMU`` packs the slave script, the shared slave plumbing and
   variable table, a copy of :mod:`fmu_mount.physics` as the resources package ``fmu_mount_physics``
   and, for a design variant, ``resources/start_values.json``;
2. :func:`complete_model_description` adds what pythonfmu 0.7.0 does not write: ``<UnitDefinitions>``
   (every unit used, with SI base-unit exponents from :data:`fmu_mount.physics.UNITS`) and a
   ``<ModelStructure>`` whose ``<Outputs>`` carry their real ``dependencies``/``dependenciesKind`` and
   whose ``<InitialUnknowns>`` list exactly the outputs (every output has initial="calculated"; there
   are no calculated parameters and no exposed states).  Units, ``min``/``max`` and descriptions are
   written by the slaves themselves from the physics ``Spec`` s;
3. :func:`fmu_mount.build.common.check_fmu` validates it; any problem fails the build.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from .._io import atomic_path
from ..fmus import PHYSICS_PACKAGE, START_VALUES_FILE, SUPPORT_FILE, TABLE_FILE, script_path, variables
from .common import BuildError, check_fmu, rewrite_zip, unit_definitions

__all__ = ["PHYSICS_DIR", "stage_physics", "complete_model_description", "build_python_fmu"]

PHYSICS_DIR = Path(__file__).resolve().parents[1] / "physics"


def _dependencies(model: str):
    """(INPUTS, OUTPUT_DEPENDENCIES, INITIAL_DEPENDENCIES) of ``model``, from its variable table."""
    from .. import physics

    return variables.io_dependencies(variables.TABLES[model](physics))


def stage_physics(stage: Path) -> Path:
    """Copy fmu_mount/physics to ``stage/fmu_mount_physics`` (no caches)."""
    dest = Path(stage) / PHYSICS_PACKAGE
    shutil.copytree(PHYSICS_DIR, dest, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dest


def complete_model_description(xml: bytes, model: str, *, extra_description: str = "") -> bytes:
    """Add UnitDefinitions and a complete ModelStructure to pythonfmu's modelDescription.xml."""
    inputs, output_dependencies, initial_dependencies = _dependencies(model)
    root = ET.fromstring(xml)
    for el in root.iter():  # drop minidom's pretty-print whitespace, re-indented below
        if el.text is not None and not el.text.strip():
            el.text = None
        if el.tail is not None and not el.tail.strip():
            el.tail = None
    if extra_description:
        root.set("description", (root.get("description", "") + " " + extra_description).strip())

    variables = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(variables)}  # FMI indices are 1-based

    # ---- UnitDefinitions, after CoSimulation (schema order)
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    units = unit_definitions(model, {sv[0].get("unit") for sv in variables if sv[0].get("unit")})
    pos = list(root).index(root.find("CoSimulation")) + 1
    root.insert(pos, units)

    # ---- ModelStructure
    outputs = [sv.get("name") for sv in variables if sv.get("causality") == "output"]
    parameters = [sv.get("name") for sv in variables if sv.get("causality") == "parameter"]
    problems = []
    declared = set(output_dependencies)
    if declared != set(outputs):
        problems.append(f"{model}: OUTPUT_DEPENDENCIES {sorted(declared)} do not match the outputs "
                        f"{sorted(outputs)}")
    for name, deps in output_dependencies.items():
        bad = [d for d in deps if d not in inputs]
        if bad:
            problems.append(f"{model}: output {name} depends on non-inputs {bad}")
    if problems:
        raise BuildError(problems)
    for old in root.findall("ModelStructure"):
        root.remove(old)
    structure = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(structure, "Outputs")
    for name in outputs:  # ordered by index, as pythonfmu registered them
        deps = sorted(output_dependencies[name].items(), key=lambda kv: index[kv[0]])
        ET.SubElement(outs, "Unknown", index=str(index[name]),
                      dependencies=" ".join(str(index[d]) for d, _ in deps),
                      dependenciesKind=" ".join(kind for _, kind in deps))
    # InitialUnknowns: outputs with initial approx/calculated (all of ours), calculated
    # parameters (none) and exposed states/derivatives (none in co-simulation here).
    # Knowns at initialisation are the inputs and the initial="exact" variables
    # (all parameters); each output depends on its declared inputs and on the parameters.
    if outputs:
        init = ET.SubElement(structure, "InitialUnknowns")
        for name in outputs:
            deps = sorted({index[d] for d in initial_dependencies.get(name, ())}
                          | {index[p] for p in parameters})
            ET.SubElement(init, "Unknown", index=str(index[name]),
                          dependencies=" ".join(map(str, deps)))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def build_python_fmu(model: str, out_dir, stem: str, start_values=None, extra_description: str = "",
                     physics_dir: Path | None = None) -> Path:
    """Build, complete and check ``<out_dir>/<stem>.fmu``, the pythonfmu FMU of ``model``;
    ``physics_dir``: an already staged physics copy (:func:`stage_physics`), else one is staged."""
    from pythonfmu.builder import FmuBuilder

    out_dir = Path(out_dir)
    with tempfile.TemporaryDirectory(prefix="fmu_mount_build_") as tmp:
        tmp = Path(tmp)
        physics = physics_dir or stage_physics(tmp)
        project = [physics, SUPPORT_FILE, TABLE_FILE]  # the shared slave plumbing and the variable table
        if start_values:
            (tmp / START_VALUES_FILE).write_text(json.dumps(start_values, indent=1) + "\n")
            project.append(tmp / START_VALUES_FILE)
        built = FmuBuilder.build_FMU(script_path(model), dest=tmp / f"{stem}.fmu", project_files=project,
                                     canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        with zipfile.ZipFile(built) as z:
            xml = z.read("modelDescription.xml")
        rewrite_zip(built, {"modelDescription.xml": complete_model_description(
            xml, model, extra_description=extra_description)})
        problems = check_fmu(built)
        if problems:
            raise BuildError([f"{stem}: {p}" for p in problems])
        with atomic_path(out_dir / f"{stem}.fmu") as part:
            shutil.copyfile(built, part)
    return out_dir / f"{stem}.fmu"
