"""The built FMUs: validity, model-description completeness, references, design variants.

Everything here reads the FMUs the session fixture ``fmu_dir`` built (one
subprocess run of build_fmus.py with --design C4 --design C9); nothing is
simulated except where a test says so.
"""
import re
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.util import read_csv, read_ref_opt_file
from fmpy.validation import validate_fmu

from fmu_mount import build
from fmu_mount.fmus import MODELS, PHYSICS_PACKAGE, SLAVES, START_VALUES_FILE, script_path
from fmu_mount.physics import CHANNEL_DEFAULTS, UNITS, MountParameters, design_channels

pytestmark = pytest.mark.fmu

STEMS = MODELS + ("HydraulicMount_C4", "HydraulicMount_C9")
MODEL_OF = {stem: stem.split("_")[0] for stem in STEMS}


def _md(fmu_dir, stem):
    return read_model_description(str(fmu_dir / f"{stem}.fmu"))


def _var(md, name):
    return next(v for v in md.modelVariables if v.name == name)


@pytest.mark.parametrize("stem", STEMS)
def test_validate_fmu_is_clean(fmu_dir, stem):
    """fmpy's validator (schema, names, causality/variability/initial, units, ModelStructure and
    InitialUnknowns) and the project's own checks find nothing: an exact, empty list."""
    path = fmu_dir / f"{stem}.fmu"
    assert validate_fmu(str(path)) == []
    assert build.check_fmu(path) == []


@pytest.mark.parametrize("stem", STEMS)
def test_units_and_descriptions(fmu_dir, stem):
    """Every Real input, output and parameter has a unit that UnitDefinitions defines, with the
    SI base-unit exponents of fmu_mount.physics.UNITS; every variable has a description, and a
    Real's description names its unit (in brackets). Exact string/dict comparisons."""
    md = _md(fmu_dir, stem)
    defined = {u.name: u for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit, v.name
            assert v.unit in defined, (v.name, v.unit)
            label = "dimensionless" if v.unit == "1" else v.unit
            assert f"[{label}]" in v.description, (v.name, v.description)
    for name, unit in defined.items():
        base = unit.baseUnit
        exps = {k: getattr(base, k) for k in build.BASE_UNITS if getattr(base, k, 0)} if base else {}
        assert exps == UNITS[name], name
    # only the units used are defined
    assert set(defined) == {v.unit for v in md.modelVariables if v.unit}


def test_output_units(fmu_dir):
    """The outputs carry the SI units the brief lists (N, Pa, m3/s, m3, m, m/s, m/s2): exact."""
    mount = _md(fmu_dir, "HydraulicMount")
    want = {"F": "N", "F_rate": "N/s", "p1": "Pa", "p2": "Pa", "q_channel[1]": "m3/s", "q_channel[4]": "m3/s",
            "q_d": "m3/s", "V_d": "m3"}
    assert {n: _var(mount, n).unit for n in want} == want
    car = _md(fmu_dir, "QuarterCar")
    want = {"x_e": "m", "v_c": "m/s", "a_w": "m/s2", "x": "m", "v": "m/s", "F": "N", "h": "m",
            "hdot": "m/s", "F_exc": "N", "F_rate": "N/s"}
    assert {n: _var(car, n).unit for n in want} == want
    road = _md(fmu_dir, "RoadProfile")
    assert (_var(road, "h").unit, _var(road, "hdot").unit, _var(road, "n_min").unit) == ("m", "m/s", "1/m")


def test_min_on_positive_quantities(fmu_dir):
    """Areas, lengths, masses, compliances, stiffnesses and the internal step have min = 0 (FMI
    min is inclusive; the description says "> 0" and the physics rejects 0); bounded values carry
    their max; n_channels is 1..4. Exact values from the XML."""
    mount = _md(fmu_dir, "HydraulicMount")
    for name in ["K_r", "A_p", "C_u", "C_L", "rho", "eta", "I_d", "R_d", "internal_step"] + [
            f"channel[{k}].{a}" for k in range(1, 5) for a in ("area", "length")]:
        v = _var(mount, name)
        assert float(v.min) == 0.0, name
        assert "must be > 0" in v.description, name
    assert float(_var(mount, "B_r").min) == 0.0 and "must be >= 0" in _var(mount, "B_r").description
    assert float(_var(mount, "decoupler_closure_width").max) == 1.0
    n = _var(mount, "n_channels")
    assert (n.type, n.variability, int(n.min), int(n.max)) == ("Integer", "fixed", 1, 4)
    car = _md(fmu_dir, "QuarterCar")
    for name in ("M_e", "M_b", "M_w", "K_u", "K_t", "internal_step"):
        assert float(_var(car, name).min) == 0.0, name
    road = _md(fmu_dir, "RoadProfile")
    seed = _var(road, "seed")
    assert (seed.type, seed.variability, int(seed.min), int(seed.max)) == ("Integer", "fixed", 0, 2**31 - 1)
    for name in ("speed", "n_min", "n_max"):
        assert float(_var(road, name).min) == 0.0, name
    # the bounds that keep the road's arithmetic representable (issue 21, physics.road.RoadSpec)
    assert float(_var(road, "length").min) == 1.0 and "must be >= 1" in _var(road, "length").description
    assert [float(_var(road, name).max) for name in ("speed", "n_min", "n_max", "waviness")] == [1000.0, 100.0,
                                                                                                 100.0, 5.0]


@pytest.mark.parametrize("stem,stop", [("HydraulicMount", 1.0), ("QuarterCar", 5.0), ("RoadProfile", 20.0),
                                       ("HydraulicMount_C4", 1.0)])
def test_default_experiment(fmu_dir, stem, stop):
    """DefaultExperiment startTime 0, stepSize 0.001 s and the per-model stopTime: exact."""
    de = _md(fmu_dir, stem).defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, stop, 0.001)


def _deps(md):
    return {u.variable.name: ([d.name for d in u.dependencies], u.dependenciesKind) for u in md.outputs}


def test_mount_dependencies(fmu_dir):
    """F depends directly on x and v, F_rate on x and v, p1 on x; everything else on the state only
    (dependencies=""). Exact."""
    deps = _deps(_md(fmu_dir, "HydraulicMount"))
    # x enters F, p1 and F_rate through the cavitation limit when it is on: "dependent"
    assert deps["F"] == (["x", "v"], ["dependent", "fixed"])
    assert deps["F_rate"] == (["x", "v"], ["dependent", "dependent"])
    assert deps["p1"] == (["x"], ["dependent"])
    for name in ["p2", "q_d", "V_d"] + [f"q_channel[{k}]" for k in range(1, 5)]:
        assert deps[name] == ([], []), name


def test_car_dependencies(fmu_dir):
    """The car's x, v (and positions, velocities) depend on no input (dependencies=""), so the
    mount-car loop has no algebraic loop; the accelerations depend on their inputs. Exact."""
    deps = _deps(_md(fmu_dir, "QuarterCar"))
    for name in ("x", "v", "x_e", "y_c", "z_w", "v_e", "v_c", "v_w"):
        assert deps[name] == ([], []), name
    assert deps["a_e"] == (["F", "F_exc"], ["fixed", "fixed"])
    assert deps["a_c"] == (["F"], ["fixed"])
    assert deps["a_w"] == (["h", "hdot"], ["fixed", "fixed"])
    road = _deps(_md(fmu_dir, "RoadProfile"))
    assert road == {"h": ([], []), "hdot": ([], [])}


def test_initial_unknowns(fmu_dir):
    """InitialUnknowns are exactly the outputs (all initial="calculated"; no calculated parameters);
    their dependencies are the inputs they need at initialisation plus the parameters: F needs x and
    v, the car's x, v need no input (no false algebraic loop at initialisation either). Exact."""
    for stem in MODELS:
        md = _md(fmu_dir, stem)
        outputs = [v for v in md.modelVariables if v.causality == "output"]
        assert [u.variable for u in md.initialUnknowns] == outputs
        params = {v.name for v in md.modelVariables if v.causality == "parameter"}
        for u in md.initialUnknowns:
            names = {d.name for d in u.dependencies}
            assert params <= names, u.variable.name
    mount = {u.variable.name: {d.name for d in u.dependencies} for u in _md(fmu_dir, "HydraulicMount").initialUnknowns}
    assert {"x", "v"} <= mount["F"] and "v" not in mount["p2"]
    car = {u.variable.name: {d.name for d in u.dependencies} for u in _md(fmu_dir, "QuarterCar").initialUnknowns}
    inputs = {"F", "F_rate", "h", "hdot", "F_exc"}
    assert not (car["x"] | car["v"]) & inputs
    assert car["a_e"] & inputs == {"F", "F_exc"}


def test_variabilities_and_flags(fmu_dir):
    """Inputs/outputs are continuous, parameters fixed (Integers never continuous), String
    parameters are allowed; the capability flags are those the FMUs honour (FMU state implemented,
    variable steps handled, no input derivatives), and model identifiers equal the model names."""
    for stem in STEMS:
        md = _md(fmu_dir, stem)
        cs = md.coSimulation
        assert cs.modelIdentifier == md.modelName == MODEL_OF[stem]
        assert (cs.canGetAndSetFMUstate, cs.canSerializeFMUstate) == (True, True)
        assert cs.canHandleVariableCommunicationStepSize is True and cs.canInterpolateInputs is False
        for v in md.modelVariables:
            if v.causality in ("input", "output"):
                assert v.variability == "continuous", v.name
            else:
                assert (v.causality, v.variability) == ("parameter", "fixed"), v.name
    strings = {v.name for v in _md(fmu_dir, "HydraulicMount").modelVariables if v.type == "String"}
    assert strings == {"decoupler_mode", "resistance_law", "initial_state", "cavitation"}


def test_variable_names(fmu_dir):
    """The variable sets the brief asks for: exact name lists (inputs, outputs) and parameter
    coverage of every physics Spec."""
    from fmu_mount.physics import DecouplerParameters, QuarterCarParameters
    from fmu_mount.physics.road import RoadSpec

    def names(md, causality):
        return [v.name for v in md.modelVariables if v.causality == causality]

    mount = _md(fmu_dir, "HydraulicMount")
    assert names(mount, "input") == ["x", "v"]
    assert names(mount, "output") == (["F", "F_rate", "p1", "p2"] + [f"q_channel[{k}]" for k in range(1, 5)]
                                      + ["q_d", "V_d", "Re_channel_max", "p1_min"])
    params = set(names(mount, "parameter"))
    assert set(MountParameters.SPECS) <= params
    assert {f if f.endswith("_d") else f"decoupler_{f}" for f in DecouplerParameters.SPECS} <= params
    assert {"n_channels", "resistance_law", "initial_state", "internal_step"} <= params
    car = _md(fmu_dir, "QuarterCar")
    assert names(car, "input") == ["F", "F_rate", "h", "hdot", "F_exc"]
    assert names(car, "output") == ["x_e", "y_c", "z_w", "v_e", "v_c", "v_w", "a_e", "a_c", "a_w", "x", "v"]
    assert set(names(car, "parameter")) == set(QuarterCarParameters.SPECS) | {"internal_step"}
    road = _md(fmu_dir, "RoadProfile")
    assert names(road, "input") == [] and names(road, "output") == ["h", "hdot"]
    assert set(names(road, "parameter")) == set(RoadSpec.SPECS)


@pytest.mark.parametrize("stem", STEMS)
def test_references_inside_and_beside(fmu_dir, stem):
    """Cross-check files exist beside the FMU (<out>/<stem>/) and, byte-identical, inside it under
    documentation/; fmpy's cross-check readers accept them; the opt file matches the default
    experiment; ref.csv has time then every output on the k*dt grid; files are < 1 MB."""
    md = _md(fmu_dir, stem)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    has_inputs = any(v.causality == "input" for v in md.modelVariables)
    names = [f"{stem}_ref.csv", f"{stem}_ref.opt"] + ([f"{stem}_in.csv"] if has_inputs else [])
    with zipfile.ZipFile(fmu_dir / f"{stem}.fmu") as z:
        inside = {n: z.read(f"documentation/{n}") for n in names}
        assert "documentation/index.html" in z.namelist()
    for n in names:
        beside = fmu_dir / stem / n
        assert beside.read_bytes() == inside[n], n
        assert beside.stat().st_size < 1_000_000, n
    opt = read_ref_opt_file(str(fmu_dir / stem / f"{stem}_ref.opt"))
    de = md.defaultExperiment
    assert (opt["StartTime"], opt["StopTime"], opt["StepSize"]) == (
        float(de.startTime), float(de.stopTime), float(de.stepSize))
    ref = read_csv(str(fmu_dir / stem / f"{stem}_ref.csv"))
    assert list(ref.dtype.names) == ["time"] + outputs
    n = round((opt["StopTime"] - opt["StartTime"]) / opt["StepSize"])
    assert len(ref) == n + 1
    assert max(abs(ref["time"][k] - k * opt["StepSize"]) for k in range(0, n + 1, 97)) < 1e-12
    if has_inputs:
        inp = read_csv(str(fmu_dir / stem / f"{stem}_in.csv"))
        assert list(inp.dtype.names)[0] == "time" and len(inp) == n + 1


def test_design_start_values(fmu_dir):
    """--design C4/C9 FMUs carry that design's n_channels and channel geometry as start values
    (read with fmpy.read_model_description), unused channels keep the base geometry, and the base
    FMU is C1. Exact float comparison: the same numbers written with 16 significant digits."""
    mp = MountParameters()
    for stem, design in (("HydraulicMount", "C1"), ("HydraulicMount_C4", "C4"), ("HydraulicMount_C9", "C9")):
        md = _md(fmu_dir, stem)
        chans = design_channels(design, rho=mp.rho, eta=mp.eta)
        assert int(_var(md, "n_channels").start) == len(chans)
        for k in range(1, 5):
            area = chans[k - 1].area if k <= len(chans) else CHANNEL_DEFAULTS["area"].default
            length = chans[k - 1].length if k <= len(chans) else CHANNEL_DEFAULTS["length"].default
            assert float(_var(md, f"channel[{k}].area").start) == area, (stem, k)
            assert float(_var(md, f"channel[{k}].length").start) == length, (stem, k)
        if design != "C1":
            assert f"design {design}" in md.description
            assert md.guid != _md(fmu_dir, "HydraulicMount").guid
    assert build.design_start_values("C4")["n_channels"] == 2


def test_physics_shipped_in_resources(fmu_dir):
    """Each FMU ships the physics package under its unique name (no __pycache__), the slave script,
    the plumbing the slaves share (slave_support.py) and pythonfmu; the design variants also ship start_values.json, the base FMUs do not."""
    for stem in STEMS:
        with zipfile.ZipFile(fmu_dir / f"{stem}.fmu") as z:
            names = set(z.namelist())
        pkg = f"resources/{PHYSICS_PACKAGE}/"
        for f in ("__init__.py", "mount.py", "quarter_car.py", "road.py", "_checks.py"):
            assert pkg + f in names, (stem, f)
        assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)
        assert f"resources/{SLAVES[MODEL_OF[stem]]}.py" in names
        assert "resources/slave_support.py" in names  # the shared plumbing, beside the script
        assert "resources/pythonfmu/fmi2slave.py" in names
        assert (f"resources/{START_VALUES_FILE}" in names) == (stem != MODEL_OF[stem])


def test_slave_sources_follow_pythonfmu_rules():
    """pythonfmu 0.7.0 imports the script by its stem and its binary takes, of the classes the script
    leaves in its namespace, the one whose MRO reaches Fmi2Slave deepest (its builder: the unique
    deepest Fmi2Slave subclass of the module): exactly one class per script, a slave class named like
    the model, unique stems, no `from __future__` (pythonfmu may prepend code), no fmu_mount import,
    and the shared support's constants agree with fmu_mount.fmus."""
    import importlib

    from pythonfmu import Fmi2Slave

    assert len(set(SLAVES.values())) == len(SLAVES)
    for model in MODELS:
        src = script_path(model).read_text()
        assert re.findall(r"^class (\w+)\(", src, re.M) == [model]
        assert not re.search(r"^from __future__", src, re.M)
        assert not re.search(r"^\s*(import|from) fmu_mount", src, re.M)
        mod = importlib.import_module(f"fmu_mount.fmus.{SLAVES[model]}")
        slaves = [name for name, value in vars(mod).items() if isinstance(value, type) and issubclass(value, Fmi2Slave)]
        assert slaves == [model]
        assert (mod._support.PHYSICS_PACKAGE, mod._support.START_VALUES_FILE) == (PHYSICS_PACKAGE, START_VALUES_FILE)


def test_docs_generated(fmu_dir):
    """--docs writes one table per FMU with every variable of the final model description."""
    text = (fmu_dir / "fmus.md").read_text()
    for stem in MODELS:
        assert f"## {stem} " in text
        for v in _md(fmu_dir, stem).modelVariables:
            assert f"| {v.name} | {v.causality} |" in text, v.name


def test_check_fmu_reports_missing_unit_and_structure(fmu_dir, tmp_path):
    """The build's checker is not vacuous: removing F's unit, or an InitialUnknown, from a copy of
    the mount FMU produces problems (validate_fmu for the structure, the project check for the
    unit)."""
    src = fmu_dir / "HydraulicMount.fmu"
    with zipfile.ZipFile(src) as z:
        xml = z.read("modelDescription.xml")
    root = ET.fromstring(xml)
    f_var = next(sv for sv in root.iter("ScalarVariable") if sv.get("name") == "F")
    del f_var[0].attrib["unit"]
    broken = tmp_path / "no_unit.fmu"
    _copy_with(src, broken, ET.tostring(root, encoding="UTF-8", xml_declaration=True))
    assert any("F has no unit" in p for p in build.check_fmu(broken))

    root = ET.fromstring(xml)
    init = root.find("ModelStructure/InitialUnknowns")
    init.remove(init[0])
    broken = tmp_path / "no_initial.fmu"
    _copy_with(src, broken, ET.tostring(root, encoding="UTF-8", xml_declaration=True))
    problems = validate_fmu(str(broken))
    assert any("InitialUnknowns" in p for p in problems)
    assert build.check_fmu(broken) == problems


def _copy_with(src: Path, dst: Path, xml: bytes):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            data = xml if info.filename == "modelDescription.xml" else zin.read(info)
            zout.writestr(info.filename, data)


def test_unknown_design_is_rejected(tmp_path):
    """build_all refuses an unknown design before building anything (BuildError naming it)."""
    with pytest.raises(build.BuildError, match="C10"):
        build.build_all(tmp_path, designs=["C10"])
    assert list(tmp_path.iterdir()) == []
