"""The scenario file format as typed pydantic models (one declaration per key).

A scenario file is one of five models, chosen by its ``kind`` (a pydantic
discriminated union): ``sine_dwell``, ``sine``, ``step``, ``csv`` (the mount
alone) and ``coupled`` (road, quarter car and mount).  Each declares its keys
with type, default and range; the kind fixes the ``[excitation]`` table and the
metrics and default variables of ``[outputs]``.  Models are strict (an integer
is a number, but a boolean is neither, and nothing is coerced from a string)
and refuse unknown keys.

A check that needs more than one value (``internal_step_s <= communication_step_s``,
designs that exist, run length) is a model validator of the smallest model that
holds the values.  Every failure is a :func:`problem`: its text says what the
value must be, its ``at`` the key below the model that is wrong, so that
:mod:`fmu_mount.scenarios.loader` can name the full key path
(``excitation.step_time_s``).  The format is documented in ``docs/scenarios.md``.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, TypeAdapter, ValidationInfo, create_model
from pydantic import field_validator, model_validator
from pydantic_core import PydanticCustomError

from ..physics import DESIGNS
from ..physics.parameter_sets import (PARAMETER_SETS, ParameterFile, ParameterFileError, is_parameter_file,
                                      load_parameter_file)

__all__ = ["read_input_table", "KINDS", "METRICS", "DEFAULT_VARIABLES", "DEFAULT_METRICS", "MAX_STEPS", "SCENARIO_FILE",
           "Solver", "Variant", "CustomDesign", "Table", "problem", "is_scalar", "SCALAR_TEXT"]

KINDS = ("sine_dwell", "sine", "step", "csv", "coupled", "powertrain")

# Metrics each kind can compute (definitions: fmu_mount/physics/metrics.py and docs/scenarios.md).
METRICS = {
    "sine_dwell": ("dynamic_stiffness", "loss_angle", "decoupler_flow_share", "peak_F", "rms_F"),
    "sine": ("rms_F", "peak_F"),
    "step": ("rms_F", "peak_F", "overshoot_F", "undershoot_F", "settling_time_F", "final_F"),
    "csv": ("rms_F", "peak_F"),
    "coupled": ("rms_F", "peak_F", "T_a", "T_xe_yc", "rms_a_e", "rms_a_c", "rms_x", "peak_x"),
    "powertrain": ("modes_static", "modes_dynamic", "torque_roll_axis", "transmitted_force_amplitude_N"),
}
DEFAULT_VARIABLES = {
    "sine_dwell": ("x", "v", "F"),
    "sine": ("x", "v", "F"),
    "step": ("x", "F"),
    "csv": ("x", "v", "F"),
    "coupled": ("x", "v", "F", "x_e", "y_c", "z_w", "a_e", "a_c", "h"),
    "powertrain": ("torque", "x", "y", "z", "theta_x", "theta_y", "theta_z"),  # + every mount's force on the body
}
DEFAULT_METRICS = {
    "sine_dwell": ("dynamic_stiffness", "loss_angle"),
    "sine": ("peak_F", "rms_F"),
    "step": ("rms_F", "peak_F", "overshoot_F", "final_F"),
    "csv": ("rms_F", "peak_F"),
    "coupled": ("rms_F", "T_a", "T_xe_yc", "rms_a_e"),
    "powertrain": METRICS["powertrain"],
}

# A run of more communication steps than this is refused (it would need ~1 GB per output column):
# a typo such as duration_s = 2e9 fails at once instead of exhausting memory.
MAX_STEPS = 100_000_000


def problem(text: str, at: str = "") -> PydanticCustomError:
    """A validation failure: ``text`` says what is wrong or allowed, ``at`` the key (``name``,
    ``[k]``, ``a.b``) below the model or value being validated, "" for the value itself."""
    return PydanticCustomError("scenario", "{text}", {"text": text, "at": at})


def _check(test, text: str):
    """A value check: ``test(v)`` true, else the problem ``= v text``."""
    def check(v):
        if not test(v):
            raise problem(f"= {v!r} {text}")
        return v
    return AfterValidator(check)


def _finite(v) -> bool:
    return math.isfinite(v)


Positive = Annotated[float, _check(lambda v: v > 0 and _finite(v), "must be a finite number > 0")]
NonNegative = Annotated[float, _check(lambda v: v >= 0 and _finite(v), "must be a finite number >= 0")]
Finite = Annotated[float, _check(_finite, "must be a finite number")]


def _between(lo: int, hi: int):
    return Annotated[int, _check(lambda v: lo <= v <= hi, f"must be between {lo} and {hi}")]


SCALAR_TEXT = "must be a finite number, an integer, a string or a boolean"


def is_scalar(v) -> bool:
    """A value an FMU parameter can take: bool, int, str or a finite float."""
    return isinstance(v, (bool, int, str)) or (isinstance(v, float) and math.isfinite(v))


Scalar = Annotated[Any, _check(is_scalar, SCALAR_TEXT)]
Parameters = dict[str, Scalar]  # FMU parameters by name (names checked against the FMUs by the runner)


class Table(BaseModel):
    """A TOML table: strict types, unknown keys refused with the allowed ones named."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @classmethod
    def unknown_key_hint(cls, key: str) -> str:
        """Extra text for the unknown ``key`` (a table may point to where such a key goes)."""
        return ""

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            unknown = sorted(str(k) for k in data if k not in cls.model_fields)
            if unknown:
                raise problem("unknown key; allowed: " + ", ".join(cls.model_fields)
                              + cls.unknown_key_hint(unknown[0]), at=unknown[0])
        return data


# ---------------------------------------------------------------- [excitation], one per kind
def _amplitudes(v):
    """``amplitude_m`` of a sine dwell: a number > 0 or a non-empty list of them."""
    values = v if isinstance(v, list) else [v]
    if isinstance(v, list) and not v:
        raise problem("is empty")
    for k, a in enumerate(values):
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not (a > 0 and math.isfinite(a)):
            raise problem(f"= {a!r} must be a finite number > 0", at=f"[{k}]" if isinstance(v, list) else "")
    return [float(a) for a in v] if isinstance(v, list) else float(v)


class SineDwellExcitation(Table):
    amplitude_m: Annotated[Any, AfterValidator(_amplitudes)]
    pairing: Literal["product", "zip"] = "product"
    frequencies_hz: list[Positive] | None = None
    f_min_hz: Positive | None = None
    f_max_hz: Positive | None = None
    points: _between(1, 10_000) = 10
    spacing: Literal["log", "linear"] = "log"
    settle_cycles: _between(0, 100_000) = 10
    settle_min_s: NonNegative = 0.0
    measure_cycles: _between(1, 100_000) = 5

    @model_validator(mode="after")
    def _frequencies(self):
        listed = self.frequencies_hz is not None
        ranged = self.f_min_hz is not None or self.f_max_hz is not None
        if listed == ranged:
            raise problem("give either frequencies_hz or f_min_hz and f_max_hz")
        if listed and not self.frequencies_hz:
            raise problem("is empty", at="frequencies_hz")
        if not listed:
            if self.f_min_hz is None or self.f_max_hz is None:
                raise problem("f_min_hz and f_max_hz go together")
            if self.f_min_hz >= self.f_max_hz and self.points > 1:
                raise problem(f"= {self.f_max_hz!r} must be > f_min_hz ({self.f_min_hz!r})", at="f_max_hz")
        if self.pairing == "zip":
            n_amp = len(self.amplitude_m) if isinstance(self.amplitude_m, list) else 1
            n_f = len(self.frequencies_hz) if listed else self.points
            if n_amp != n_f:
                raise problem(f"has {n_amp} values; pairing 'zip' needs one per frequency ({n_f})",
                              at="amplitude_m")
        return self

    def run_length_s(self) -> float:
        f_low = min(self.frequencies_hz) if self.frequencies_hz is not None else self.f_min_hz
        return max((self.settle_cycles + self.measure_cycles) / f_low,
                   self.settle_min_s + self.measure_cycles / f_low)


class SineExcitation(Table):
    amplitude_m: Positive
    frequency_hz: Positive
    duration_s: Positive


def _before_end(table, key: str):
    """``key`` (a time in s) must fall inside the run: < ``duration_s``."""
    value = getattr(table, key)
    if value >= table.duration_s:
        raise problem(f"= {value!r} must be < duration_s ({table.duration_s!r})", at=key)
    return table


class StepExcitation(Table):
    amplitude_m: Finite
    step_time_s: NonNegative = 0.0
    duration_s: Positive

    @model_validator(mode="after")
    def _step_inside(self):
        return _before_end(self, "step_time_s")


def read_input_table(path) -> dict:
    """The input columns of a ``csv`` scenario's file: ``time`` (first, from 0, increasing), ``x`` and an
    optional ``v``, as arrays; raises ValueError saying what is wrong with the file's content."""
    import csv

    import numpy as np

    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = [h.strip() for h in next(reader, None) or []]
        if not header or header[0] != "time" or "x" not in header:
            raise ValueError(f"header {','.join(header)!r}: needs the columns time (first), x and optionally v")
        rows = [row for row in reader if row]
    for k, row in enumerate(rows, 2):
        if len(row) != len(header):
            raise ValueError(f"line {k}: {len(row)} values for {len(header)} columns")
    try:
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    except ValueError as exc:
        raise ValueError(f"not a number: {exc}") from None
    if data.shape[0] < 2 or not np.all(np.isfinite(data)):
        raise ValueError("needs at least 2 rows of finite numbers")
    if data[0, 0] != 0.0 or np.any(np.diff(data[:, 0]) <= 0):
        raise ValueError("time must start at 0 and increase")
    return {name: data[:, header.index(name)] for name in ("time", "x", "v") if name in header}


class CsvExcitation(Table):
    file: str

    @field_validator("file")
    @classmethod
    def _readable(cls, v: str, info: ValidationInfo) -> str:
        """The file, relative to the scenario's folder (``base_dir`` of the validation context), read and
        checked here: a bad input file fails the scenario before anything is built or written."""
        path = Path((info.context or {}).get("base_dir", ".")) / v
        if not path.is_file():
            raise problem(f"= {v!r}: no such file {str(path)!r}")
        try:
            read_input_table(path)
        except (ValueError, OSError, UnicodeDecodeError) as exc:
            raise problem(f"= {v!r}: {str(path)!r}: {exc}") from None
        return str(path)


class CoupledExcitation(Table):
    duration_s: Positive
    engine_force_amplitude_n: NonNegative = 0.0
    engine_force_frequency_hz: NonNegative = 0.0
    discard_s: NonNegative = 0.0

    @model_validator(mode="after")
    def _discard_inside(self):
        return _before_end(self, "discard_s")


# ---------------------------------------------------------------- the other tables
class Solver(Table):
    communication_step_s: Positive = 1e-3
    internal_step_s: Positive = 1e-4
    master: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"

    @model_validator(mode="after")
    def _internal_within_communication(self):
        if self.internal_step_s > self.communication_step_s:
            raise problem(f"= {self.internal_step_s!r} must be <= solver.communication_step_s "
                          f"({self.communication_step_s!r})", at="internal_step_s")
        return self


def _outputs_model(kind: str) -> type[Table]:
    """``[outputs]`` of a kind: its metrics are the allowed ones, its defaults the kind's."""
    return create_model(
        f"Outputs_{kind}", __base__=Table,
        variables=(list[str], list(DEFAULT_VARIABLES[kind])),
        interval_s=(Positive | None, None),  # None: the communication step (filled by the loader)
        metrics=(list[Literal[METRICS[kind]]], list(DEFAULT_METRICS[kind])),
        plots=(bool, True))


def _channel(ch):
    if not (isinstance(ch, list) and len(ch) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in ch)):
        raise problem(f"= {ch!r} must be [area_m2, length_m]")
    if not all(c > 0 and math.isfinite(c) for c in ch):
        raise problem(f"= {ch!r}: area and length must be finite and > 0")
    return (float(ch[0]), float(ch[1]))


class CustomDesign(Table):
    channels: list[Annotated[Any, AfterValidator(_channel)]]
    description: str = ""

    @field_validator("channels")
    @classmethod
    def _count(cls, v):
        if not 1 <= len(v) <= 4:
            raise problem(f"has {len(v)} channels; allowed 1 to 4 (the HydraulicMount FMU's n_channels range)")
        return v


def _known_parameter_set(name: str, info: ValidationInfo) -> str | ParameterFile:
    """A named set (returned as its name), or a parameter file relative to the scenario's folder, read
    and validated here, once per scenario parse (a bad file fails the scenario before anything runs):
    returned as the :class:`ParameterFile` itself (its resolved path, values and sha256), which the
    loader and the sweep's fingerprint take from here instead of reading the file again."""
    if is_parameter_file(name):
        path = (Path((info.context or {}).get("base_dir", ".")) / name).resolve()
        try:
            return load_parameter_file(path)
        except ParameterFileError as exc:
            raise problem(f"= {name!r}: {exc}") from None
    if name not in PARAMETER_SETS:
        raise problem(f"= {name!r} must be one of " + ", ".join(map(repr, PARAMETER_SETS))
                      + ", or a parameter file (*.toml, relative to the scenario)")
    return name


class Variant(Table):
    label: str
    mount: Parameters = {}


# ---------------------------------------------------------------- the scenario, one model per kind
class _Scenario(Table):
    name: str | None = None
    description: str = ""
    designs: list[str] = ["C1"]
    custom_designs: dict[str, CustomDesign] = {}
    variants: list[Variant] = []
    # a string in the file; validated: the set's name or the ParameterFile it names (_known_parameter_set)
    parameter_set: Annotated[str, AfterValidator(_known_parameter_set)] = "paper"
    runtime: Literal["python", "native"] = "python"
    mount: Parameters = {}
    car: Parameters = {}
    road: Parameters = {}
    solver: Solver = Solver()

    @model_validator(mode="after")
    def _consistent(self):
        for name in self.custom_designs:
            if name in DESIGNS:
                raise problem(f"{name!r} is a catalogue design; choose another name", at=f"custom_designs.{name}")
        if not self.designs:
            raise problem("is empty; give at least one design", at="designs")
        allowed = list(DESIGNS) + list(self.custom_designs)
        for k, d in enumerate(self.designs):
            if d not in allowed:
                raise problem(f"= {d!r} is unknown; allowed: " + ", ".join(allowed), at=f"designs[{k}]")
        if len(set(self.designs)) != len(self.designs):
            raise problem(f"= {self.designs!r} lists a design twice", at="designs")
        labels = [v.label for v in self.variants]
        if len(set(labels)) != len(labels):
            raise problem(f"labels {labels!r} repeat; each must be unique", at="variants")
        if self.kind != "coupled":
            for table in ("car", "road"):
                if getattr(self, table):
                    raise problem(f"is only used by kind 'coupled', not {self.kind!r}", at=table)
        dt = self.solver.communication_step_s
        if self.kind == "sine_dwell":
            length, key = self.excitation.run_length_s(), "excitation"
        elif self.kind in ("sine", "step", "coupled", "powertrain"):
            length, key = self.excitation.duration_s, "excitation.duration_s"
        else:
            length, key = 0.0, ""
        if length / dt > MAX_STEPS:
            raise problem(f"asks for {length / dt:.3g} communication steps of {dt!r} s; at most "
                          f"{MAX_STEPS:.0e} are allowed", at=key)
        interval = self.outputs.interval_s
        if interval is not None:
            ratio = interval / dt
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                raise problem(f"= {interval!r} must be a whole multiple of solver.communication_step_s ({dt!r})",
                              at="outputs.interval_s")
        return self


# ---------------------------------------------------------------- kind powertrain (issue 19)
class PowertrainExcitation(Table):
    duration_s: Positive
    discard_s: NonNegative = 0.0  # settling time left out of the transmitted-force amplitudes

    @model_validator(mode="after")
    def _discard_inside(self):
        return _before_end(self, "discard_s")


def _vector3(check, text):
    """A list of three numbers, each passing ``check``."""
    def validate(v):
        if not (isinstance(v, list) and len(v) == 3
                and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)):
            raise problem(f"= {v!r} must be a list of 3 numbers [x, y, z]")
        for k, c in enumerate(v):
            if not (math.isfinite(c) and check(c)):
                raise problem(f"= {c!r} must be a finite number{text}", at=f"[{k}]")
        return tuple(float(c) for c in v)
    return Annotated[Any, AfterValidator(validate)]


def _inertia(v):
    """A 3x3 matrix of finite numbers (kg m^2), as rows; symmetry and positive definiteness are the
    physics' check (:class:`fmu_mount.physics.Powertrain`, run by the powertrain runner before anything)."""
    if not (isinstance(v, list) and len(v) == 3 and all(isinstance(r, list) and len(r) == 3 for r in v)
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)
                    for r in v for c in r)):
        raise problem(f"= {v!r} must be a 3x3 matrix of finite numbers [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], "
                      "[Ixz, Iyz, Izz]] (kg m^2)")
    return tuple(tuple(float(c) for c in r) for r in v)


Position = _vector3(lambda c: True, "")
StiffnessVector = _vector3(lambda c: c >= 0, " >= 0 (N/m)")
DampingVector = _vector3(lambda c: c >= 0, " >= 0 (N s/m)")


class PowertrainTable(Table):
    mass_kg: Positive
    inertia_kg_m2: Annotated[Any, AfterValidator(_inertia)]
    torque_amplitude_n_m: NonNegative
    torque_frequency_hz: Positive


class MountEntry(Table):
    name: str
    position_m: Position
    stiffness_n_per_m: StiffnessVector
    damping_n_s_per_m: DampingVector
    hydraulic: bool = False
    design: str = "C1"  # unless given: the scenario's parameter file's channels if it has them (the loader)
    mount: Parameters = {}

    @model_validator(mode="after")
    def _hydraulic_settings(self):
        if not self.name.isidentifier() or self.name == "powertrain":
            raise problem(f"= {self.name!r} must be an identifier (letters, digits, _) other than 'powertrain'",
                          at="name")
        if self.design not in DESIGNS:
            raise problem(f"= {self.design!r} is unknown; allowed: " + ", ".join(DESIGNS), at="design")
        if not self.hydraulic and (self.mount or "design" in self.model_fields_set):
            raise problem("applies to a hydraulic mount only; set hydraulic = true",
                          at="mount" if self.mount else "design")
        return self


class _PowertrainScenario(_Scenario):
    powertrain: PowertrainTable
    mounts: list[MountEntry]

    @model_validator(mode="after")
    def _mount_list(self):
        from ..fmus.variables import POWERTRAIN_N_MAX

        for key in ("designs", "custom_designs", "variants"):  # each [[mounts]] entry names its design
            if key in self.model_fields_set:
                raise problem("is not used by kind 'powertrain' (give each hydraulic mount its design in "
                              "[[mounts]])", at=key)
        if not 1 <= len(self.mounts) <= POWERTRAIN_N_MAX:
            raise problem(f"has {len(self.mounts)} entries; the Powertrain FMU supports 1 to {POWERTRAIN_N_MAX} "
                          "mounts (its n_mounts range)", at="mounts")
        names = [m.name for m in self.mounts]
        for k, name in enumerate(names):
            if name in names[:k]:
                raise problem(f"= {name!r} repeats; each mount name must be unique", at=f"mounts[{k}].name")
        return self


_BASES = {"powertrain": _PowertrainScenario}
_EXCITATIONS = {"sine_dwell": SineDwellExcitation, "sine": SineExcitation, "step": StepExcitation,
                "csv": CsvExcitation, "coupled": CoupledExcitation, "powertrain": PowertrainExcitation}
_OUTPUTS = {kind: _outputs_model(kind) for kind in KINDS}
_BY_KIND = {
    kind: create_model(f"Scenario_{kind}", __base__=_BASES.get(kind, _Scenario),
                       kind=(Literal[kind], ...),
                       excitation=(_EXCITATIONS[kind], ...),
                       outputs=(_OUTPUTS[kind], _OUTPUTS[kind]()))
    for kind in KINDS}
# The generated models are module attributes under their names, so that a Scenario pickles (the
# report runs its sections in worker processes).
globals().update({m.__name__: m for m in (*_OUTPUTS.values(), *_BY_KIND.values())})
# The file: one of the kinds, chosen by its "kind" key.
SCENARIO_FILE = TypeAdapter(Annotated[Union[tuple(_BY_KIND.values())], Field(discriminator="kind")])
