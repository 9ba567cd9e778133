"""Hostile input to the native FMUs (issue 21), each finding of the campaign as a test that fails
without its fix: edited FMU states, extreme parameters, refused calls that must change nothing.

A serialized state's fields are found from the documented layout (docs/native.md, fmi2.c "FMU state"):
an 80-byte header (magic, version, size, FNV-1a checksum of the payload, GUID), then interface, phase,
time, the parameters and inputs in value-reference order, the states and the model's extra values.
An edit recomputes the checksum (unless the test is about the checksum), so that it reaches the
field validation behind it: the checksum catches corruption, the validation is the defence.
"""
import ctypes
import struct

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

from fmu_mount.fmus.variables import MAX_SUBSTEPS
from fmu_mount.build.native import table
from tests.support.fmi3_instance import Slave3
from tests.support.fmi2_instance import DISCARD, DT, OK, Instance, run

ERROR = 3
HEADER = 80
STRING_MAX = 256


def fnv1a(data: bytes) -> int:
    h = 2166136261
    for b in data:
        h = ((h ^ b) * 16777619) & 0xFFFFFFFF
    return h


def layout(model):
    """{field: (offset, struct format)} of a serialized state of ``model``."""
    rows = table(model)
    fields, at = {}, HEADER
    for name, fmt in (("interface", "<i"), ("phase", "<i"), ("time", "<d")):
        fields[name] = (at, fmt)
        at += struct.calcsize(fmt)
    for r in rows:
        if r.causality not in ("parameter", "input"):
            continue
        if r.type == "String":
            fields[r.name] = (at, "string")
            at += 4 + STRING_MAX
        else:
            fmt = "<d" if r.type == "Real" else "<i"
            fields[r.name] = (at, fmt)
            at += struct.calcsize(fmt)
    nx = sum(1 for r in rows if r.derivative_of is not None)
    for k in range(nx):
        fields[f"x[{k}]"] = (at + 8 * k, "<d")
    fields["extra"] = (at + 8 * nx, "<d")
    return fields


def edit(model, blob, field, value, checksum=True):
    """``blob`` with ``field`` set to ``value`` (a number, or bytes for a string field's 260 bytes)."""
    out = bytearray(blob)
    at, fmt = layout(model)[field]
    if fmt == "string":
        out[at:at + 4 + STRING_MAX] = value
    else:
        out[at:at + struct.calcsize(fmt)] = struct.pack(fmt, value)
    if checksum:
        out[12:16] = struct.pack("<I", fnv1a(bytes(out[HEADER:])))
    return bytes(out)


def read(model, blob, field):
    at, fmt = layout(model)[field]
    return struct.unpack_from(fmt, blob, at)[0]


@pytest.fixture
def cs(native_fmu_dir):
    """An FMI 2.0 Co-Simulation instance of a native FMU (``cs(stem)``), stepped 5 times."""
    made = []

    def make(stem, **parameters):
        inst = Instance(native_fmu_dir / f"{stem}.fmu", "hostile")
        made.append(inst)
        assert inst.init(**parameters) == OK
        run(inst, 5)
        return inst

    yield make
    for inst in made:
        inst.close()


def state_of(inst):
    s = inst.fmu.getFMUstate()
    blob = bytes(inst.fmu.serializeFMUstate(s))
    inst.fmu.freeFMUstate(s)
    return blob


def restore(inst, blob):
    """Status of deserialize + set of ``blob``."""
    try:
        s = inst.fmu.deSerializeFMUstate(blob)
    except Exception as e:
        return e.status
    status = inst.call(inst.fmu.setFMUstate, s)
    inst.fmu.freeFMUstate(s)
    return status


# (model, field, value, what the log line says): each refused with fmi2Error, the field named
HOSTILE_FIELDS = [
    ("HydraulicMount", "n_channels", 1000, "'n_channels' = 1000"),  # the stack and heap overflows
    ("HydraulicMount", "n_channels", 0, "'n_channels' = 0"),
    ("HydraulicMount", "K_r", float("nan"), "'K_r' = nan"),
    ("HydraulicMount", "C_u", -1.0, "'C_u' = -1"),
    ("HydraulicMount", "p_vapour", 2e5, "p_vapour"),  # a relation: p_vapour < p_atm
    ("HydraulicMount", "x", float("inf"), "'x' = inf"),
    ("HydraulicMount", "decoupler_mode", struct.pack("<I", 5) + b"bogus" + b"\0" * 251, "'decoupler_mode' = 'bogus'"),
    ("HydraulicMount", "decoupler_mode", struct.pack("<I", 3) + b"A" * 256, "terminating NUL"),  # no NUL
    ("HydraulicMount", "resistance_law", struct.pack("<I", 5) + b"paper\0x" + b"\0" * 249, "zeros after it"),
    ("HydraulicMount", "x[0]", float("nan"), "'x[0]' = nan"),
    ("HydraulicMount", "extra", float("inf"), "'extra[0]' = inf"),
    ("QuarterCar", "M_e", 0.0, "'M_e' = 0"),
    ("QuarterCar", "extra", -1.0, "G_dt"),
    ("RoadProfile", "length", 2.2e-308, "'length' = 2.2000000000000002e-308 m"),
    ("RoadProfile", "speed", 1e308, "'speed' = 1e+308"),
    ("RoadProfile", "seed", -1, "'seed' = -1"),
    ("RoadProfile", "n_max", 1e9, "'n_max' = 1000000000"),
    ("RoadProfile", "extra", 2.0 ** 58 + 64, "the time grid"),  # tb: the harmonic-count wrap was here
    ("RoadProfile", "time", 1e308, "'time' = 1e+308"),
    ("RoadProfile", "interface", 0, "interface Model Exchange"),  # a CS state made to look like ME
    ("QuarterCar", "phase", 1 << 2, "'phase' = 4"),  # Event Mode: an ME phase in a CS state
    ("QuarterCar", "phase", 3, "'phase' = 3"),  # two phase bits
    ("Powertrain", "n_mounts", 5, "'n_mounts' = 5"),  # the slot arrays hold 4
    ("Powertrain", "n_mounts", 0, "'n_mounts' = 0"),
    ("Powertrain", "n_mounts", -2147483648, "'n_mounts' = -2147483648"),
    ("Powertrain", "mass", float("nan"), "'mass' = nan"),
    ("Powertrain", "inertia_yz", float("inf"), "'inertia_yz' = inf"),
    ("Powertrain", "mount[3].k_y", float("-inf"), "'mount[3].k_y' = -inf"),
    ("Powertrain", "mount[1].F", float("nan"), "'mount[1].F' = nan"),  # an input
    ("Powertrain", "inertia_xy", 10.0, "is not positive definite"),  # det of the xx-xy block < 0
    ("Powertrain", "inertia_xz", 6.0, "is not positive definite"),  # each element in its range: det of xx-xz < 0
    ("Powertrain", "mount[1].hydraulic", 2, "'mount[1].hydraulic' = 2"),
    ("Powertrain", "mount[4].hydraulic", -1, "'mount[4].hydraulic' = -1"),
]
# the Powertrain's states are made with hydraulic z axes (their inputs F, F_rate drive the body)
START = {"Powertrain": {"mount[1].hydraulic": 1, "mount[2].hydraulic": 1}}


@pytest.mark.parametrize("stem,field,value,fragment", HOSTILE_FIELDS)
def test_edited_state_is_refused_naming_the_field_and_changes_nothing(cs, stem, field, value, fragment):
    inst = cs(stem, **START.get(stem, {}))
    blob = state_of(inst)
    assert restore(inst, blob) == OK  # the real state is accepted
    n = len(inst.messages)
    assert restore(inst, edit(stem, blob, field, value)) == ERROR
    assert any(fragment in m for m in inst.errors(n)), inst.errors(n)
    assert state_of(inst) == blob  # the instance kept its state
    assert inst.step(5 * DT) == OK


@pytest.mark.parametrize("stem", ["HydraulicMount", "QuarterCar", "RoadProfile", "Powertrain"])
def test_corrupted_truncated_and_foreign_states_are_refused(cs, stem):
    inst = cs(stem, **START.get(stem, {}))
    blob = state_of(inst)
    x = layout(stem)["time"][0]
    cases = {"checksum": blob[:x] + bytes([blob[x] ^ 1]) + blob[x + 1:],  # one bit, checksum not fixed
             "version": blob[:4] + struct.pack("<I", 1) + blob[8:],
             "GUID": blob[:16] + b"{other}" + blob[23:]}
    for what, bad in cases.items():
        n = len(inst.messages)
        assert restore(inst, bad) == ERROR, what
        assert any(what in m for m in inst.errors(n)), (what, inst.errors(n))
    for size in (0, 1, HEADER, len(blob) - 1, len(blob) + 1):
        n = len(inst.messages)
        assert restore(inst, (blob + b"\0")[:size]) == ERROR
        assert any(f"{size} bytes are not an FMU state" in m for m in inst.errors(n))
    assert state_of(inst) == blob


def test_forged_phase_cannot_reinitialise_a_stepped_instance(cs):
    """A stepped state with its phase byte set to Instantiated is not a state before initialisation
    (its states and step data are not the start values): refused, so EnterInitializationMode stays
    refused as after any step."""
    inst = cs("QuarterCar")
    blob = state_of(inst)
    n = len(inst.messages)
    assert restore(inst, edit("QuarterCar", blob, "phase", 1)) == ERROR
    assert any("before initialisation" in m for m in inst.errors(n)), inst.errors(n)
    assert inst.call(inst.fmu.enterInitializationMode) == ERROR


def test_model_exchange_instance_refuses_a_co_simulation_state(cs, native_fmu_dir, tmp_path):
    inst = cs("HydraulicMount")
    blob = state_of(inst)
    path = native_fmu_dir / "HydraulicMount.fmu"
    md = read_model_description(str(path))
    me = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "me")),
                   modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    me.instantiate()
    try:
        me.setupExperiment(startTime=0.0)
        me.enterInitializationMode()
        me.exitInitializationMode()
        with pytest.raises(Exception) as refused:
            me.deSerializeFMUstate(blob)
        assert refused.value.status == ERROR
        me.enterContinuousTimeMode()  # not stuck: the instance goes on
        dx = (ctypes.c_double * 7)()
        me.getDerivatives(dx, 7)
        assert list(dx) == [0.0] * 7
    finally:
        me.freeInstance()


@pytest.mark.parametrize("stem,parameters,bad_input", [
    ("HydraulicMount", {}, {"x": 1e305}),  # the linear mount: a new step matrix, then an overflow
    ("QuarterCar", {}, {"h": 1e305}),
])
def test_discarded_step_keeps_the_serialized_state_bit_for_bit(cs, stem, parameters, bad_input):
    """The step matrix for a new step size is built in scratch and kept only with the step (it was
    rebuilt before the finiteness check: the state after fmi2Discard differed in 34 and 132 bytes)."""
    inst = cs(stem, **parameters)
    assert inst.set(**bad_input) == OK
    before = state_of(inst)
    assert inst.step(5 * DT, 2 * DT) == DISCARD  # another step size: another step map
    assert state_of(inst) == before
    assert inst.step(5 * DT, 2 * DT) == DISCARD
    assert state_of(inst) == before


def test_a_step_over_the_substep_limit_is_refused_with_the_reason(cs):
    """fmi2DoStep(h = 100 s) would need 10^6 substeps of 1e-4 s (41 s under ASan): refused."""
    inst = cs("HydraulicMount")
    before = state_of(inst)
    assert inst.step(5 * DT, 100.0) == DISCARD
    assert f"needs more than {MAX_SUBSTEPS} substeps" in inst.errors()[-1]
    assert state_of(inst) == before


def test_restored_state_repeats_the_run_bit_for_bit(cs):
    """The re-derived data (step matrix of the stored step size, road grid) give the same numbers."""
    for stem in ("HydraulicMount", "QuarterCar", "RoadProfile", "Powertrain"):
        inst = cs(stem, **START.get(stem, {}))
        blob = state_of(inst)
        first = run(inst, 20, k0=5)
        assert restore(inst, blob) == OK
        assert run(inst, 20, k0=5) == first


# ------------------------------------------------------------------ extreme values, both runtimes
EXTREME = [("speed", 1e308), ("length", 2.2e-308), ("waviness", 1e3), ("n_max", 1e6)]


@pytest.mark.parametrize("name,value", EXTREME)
def test_extreme_road_parameters_are_refused_natively(native_fmu_dir, name, value):
    inst = Instance(native_fmu_dir / "RoadProfile.fmu", "road")
    try:
        assert inst.set(**{name: value}) == ERROR
        assert any(f"'{name}'" in m for m in inst.errors())
        assert inst.init() == OK
        assert all(v == v for v in inst.get("h", "hdot"))
    finally:
        inst.close()


@pytest.mark.parametrize("name,value", EXTREME)
def test_extreme_road_parameters_fail_initialisation_in_pythonfmu(fmu_dir, name, value):
    """pythonfmu 0.7.0 has no fmi2Error: the value is logged at once and exitInitializationMode fails
    (fmi2Fatal); no output is ever returned with OK from it."""
    inst = Instance(fmu_dir / "RoadProfile.fmu", "road")
    try:
        assert inst.set(**{name: value}) == OK
        assert any(f"'{name}'" in m for m in inst.errors())
        assert inst.init() != OK
    finally:
        inst.close(terminate=False)


@pytest.mark.parametrize("stem", ["RoadProfile", "Powertrain"])
def test_extreme_start_time_is_refused_in_both_runtimes(native_fmu_dir, fmu_dir, stem):
    """A start time beyond |t| <= TIME_MAX: fmi2Error from the native setupExperiment; the pythonfmu FMU
    (which cannot refuse there) logs it and fails initialisation, the Powertrain's too (it took any
    start time before)."""
    native = Instance(native_fmu_dir / f"{stem}.fmu", "road")
    try:
        assert native.call(native.fmu.setupExperiment, startTime=1e308) == ERROR
        assert "|startTime| <= 1000000000 s" in native.errors()[-1]
    finally:
        native.close(terminate=False)
    python = Instance(fmu_dir / f"{stem}.fmu", "road")
    try:
        assert python.init(t0=1e308) != OK
        assert any("start time 1e+308 s is invalid" in m for m in python.errors())
    finally:
        python.close(terminate=False)


# ------------------------------------------------------------------ FMI 3.0
@pytest.fixture
def mount3(native_fmi3_fmu_dir, tmp_path):
    s = Slave3(native_fmi3_fmu_dir / "HydraulicMount.fmu", tmp_path / "m3")
    yield s
    s.close()


def test_fmi3_array_set_is_atomic(mount3):
    """fmi3SetFloat64(channel_area, {5e-5, 0, 0, 0}): fmi3Error and no element written (element 1 kept
    its new value before)."""
    vr = (ctypes.c_uint32 * 1)(mount3.vr["channel_area"])
    names = [f"channel[{k}].area" for k in range(1, 5)]
    mount3.s.enterInitializationMode()
    _, before = mount3.get(*names)
    assert mount3.call("fmi3SetFloat64", vr, 1, (ctypes.c_double * 4)(5e-5, 0.0, 0.0, 0.0), 4) == ERROR
    assert mount3.get(*names) == (OK, before)
    both = (ctypes.c_uint32 * 2)(mount3.vr["K_r"], mount3.vr["C_u"])  # two scalars, the second refused
    _, kr = mount3.get("K_r")
    assert mount3.call("fmi3SetFloat64", both, 2, (ctypes.c_double * 2)(1e5, -1.0), 2) == ERROR
    assert mount3.get("K_r") == (OK, kr)


# (field, value, what the log line says) per model: the core validates an FMI 3.0 state as an FMI 2.0 one
FMI3_FIELDS = {
    "HydraulicMount": (("n_channels", 1000, "'n_channels'"), ("time", float("nan"), "'time'"),
                       ("interface", 0, "'interface'")),
    "Powertrain": (("n_mounts", 5, "'n_mounts' = 5"), ("inertia_xy", 10.0, "is not positive definite"),
                   ("mount[1].hydraulic", 2, "'mount[1].hydraulic' = 2"), ("mount[3].k_y", float("-inf"),
                                                                          "'mount[3].k_y' = -inf")),
}


@pytest.mark.parametrize("stem", FMI3_FIELDS)
def test_fmi3_edited_state_is_refused(native_fmi3_fmu_dir, tmp_path, stem):
    """fmi3DeserializeFMUState of an edited state: fmi3Error naming the field, and the instance steps on."""
    slave = Slave3(native_fmi3_fmu_dir / f"{stem}.fmu", tmp_path / "m3")
    s = slave.s
    try:
        s.enterInitializationMode()
        s.exitInitializationMode()
        for k in range(3):
            assert slave.step(k * DT, DT)[0] == OK
        state = s.getFMUState()
        blob = bytes(s.serializeFMUState(state))
        s.freeFMUState(state)
        for field, value, fragment in FMI3_FIELDS[stem]:
            n = len(slave.log)
            with pytest.raises(Exception) as refused:
                s.deserializeFMUState(edit(stem, blob, field, value))
            assert refused.value.status == ERROR
            said = [m for _, m in slave.log[n:]]
            assert any(fragment in m for m in said) and any("fmi3DeserializeFMUState: " in m for m in said), said
        assert slave.step(3 * DT, DT)[0] == OK
    finally:
        slave.close()
