"""Strict loader for scenario files (TOML).

A scenario says what to run (``kind``), on which mount designs, with which
parameter set and overrides, excitation, solver settings, outputs and metrics.
The format is documented in ``docs/scenarios.md``; its single source of truth
is the typed models of :mod:`fmu_mount.scenarios.schema` (every key, type,
default and range declared once).

The loader is strict: an unknown key, a wrong type, an unknown design or an
out-of-range value raises :class:`ScenarioError` whose message names the file,
the key path, the value and what is allowed
(``scenarios/x.toml: excitation.amplitude_m = -1.0 must be a finite number > 0``).
Nothing is written before a scenario has loaded cleanly.  Names of FMU
parameters in ``[mount]``, ``[car]`` and ``[road]`` are checked against the
FMUs' model descriptions by the runner, before it writes anything.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel, ValidationError

from ..physics import DESIGNS, mount_flat_defaults
from ..physics.parameter_sets import ParameterFile, is_parameter_file, parameter_set
from .schema import KINDS, METRICS, SCENARIO_FILE, Solver, Variant

__all__ = ["KINDS", "Scenario", "ScenarioError", "load_scenario", "parse_scenario", "read_toml", "METRICS",
           "error_from_validation", "with_parameter_set"]


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the file and the key."""

    def __init__(self, source: str, key: str, message: str):
        self.source, self.key, self.message = source, key, message
        # "x.toml: designs[0] = 'C10' is unknown; ...": a message about the key's value follows the key
        sep = " " if message.startswith("= ") else ": "
        super().__init__(f"{source}: {key}{sep}{message}" if key else f"{source}: {message}")


# ---------------------------------------------------------------- pydantic errors -> ScenarioError
_EXPECTED = {"float_type": "a number", "int_type": "an integer", "string_type": "a string",
             "bool_type": "a boolean", "list_type": "a list", "dict_type": "a table", "model_type": "a table",
             "model_attributes_type": "a table"}


def _key_path(loc) -> str:
    """``("excitation", "frequencies_hz", 1)`` -> ``excitation.frequencies_hz[1]``."""
    key = ""
    for part in loc:
        key = f"{key}[{part}]" if isinstance(part, int) else (f"{key}.{part}" if key else str(part))
    return key


def _below(key: str, at: str) -> str:
    if not at:
        return key
    return key + at if at.startswith("[") or not key else f"{key}.{at}"


def error_from_validation(source: str, exc: ValidationError, *, strip: int = 0) -> ScenarioError:
    """The first problem of a pydantic ``ValidationError`` as a ScenarioError naming file, key, value and
    what is allowed; ``strip`` leading location parts are dropped (the union's tag)."""
    err = exc.errors(include_url=False)[0]
    kind, value, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    if kind.startswith("union_tag_"):
        if kind == "union_tag_not_found":
            return ScenarioError(source, "kind", "is required; allowed: " + ", ".join(KINDS))
        tag = value.get("kind") if isinstance(value, dict) else ctx.get("tag")
        return ScenarioError(source, "kind", f"= {tag!r} must be one of " + ", ".join(map(repr, KINDS)))
    key = _key_path(err["loc"][strip:])
    if kind == "scenario":
        return ScenarioError(source, _below(key, ctx["at"]), ctx["text"])
    if kind == "missing":
        return ScenarioError(source, key, "is required")
    if kind in _EXPECTED:
        return ScenarioError(source, key, f"= {value!r} must be {_EXPECTED[kind]}, got {type(value).__name__}")
    if kind == "literal_error":
        allowed = ctx["expected"].rsplit(" or ", 1)
        return ScenarioError(source, key, f"= {value!r} must be one of " + ", ".join(allowed))
    return ScenarioError(source, key, f"= {value!r}: {err['msg']}")


# ---------------------------------------------------------------- scenario
@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    ``excitation``, ``solver`` and ``outputs`` are the kind's typed models (attributes:
    ``s.excitation.duration_s``); ``outputs.interval_s`` is filled in (default: the communication
    step).  ``mount`` holds the mount's FMU parameters: the flat overrides of ``parameter_set``
    (:data:`fmu_mount.physics.parameter_sets.PARAMETER_SETS`) with the file's ``[mount]`` on top;
    ``car`` and ``road`` the other FMUs' parameters.  ``custom_designs`` maps each custom design to
    its (area, length) channels; ``runtime`` is the FMU runtime asked for (``python`` or ``native``).
    ``parameter_file`` is the parameter file ``parameter_set`` names (its values and sha256, read once
    by the parse), None for a named set.

    A parameter file's channel geometry (``n_channels``, ``channel[k].area/length``) is one design,
    named after the file: the scenario's one design unless it lists ``designs`` (which replace the
    geometry and keep the file's other values); in kind ``powertrain`` the design of every hydraulic
    mount that names none (a mount's own ``design`` keeps its channels and takes the file's other values).
    """

    source: str
    name: str
    description: str
    kind: str
    designs: tuple
    custom_designs: dict
    mount: dict
    car: dict
    road: dict
    excitation: BaseModel
    solver: Solver
    outputs: BaseModel
    variants: tuple[Variant, ...] = ()
    base_dir: Path = field(default=Path("."))
    parameter_set: str = "paper"
    runtime: str = "python"
    powertrain: BaseModel | None = None  # kind powertrain: its [powertrain] table
    mounts: tuple = ()  # kind powertrain: its [[mounts]] (schema.MountEntry), each with its design resolved
    parameter_file: ParameterFile | None = None

    @property
    def communication_step(self) -> float:
        return self.solver.communication_step_s

    def frequencies(self):
        """Dwell frequencies (Hz) of a sine_dwell scenario."""
        import numpy as np

        e = self.excitation
        if e.frequencies_hz is not None:
            return [float(f) for f in e.frequencies_hz]
        space = np.geomspace if e.spacing == "log" else np.linspace
        return [float(f) for f in space(e.f_min_hz, e.f_max_hz, e.points)]

    def dwell_points(self):
        """(frequency_hz, amplitude_m) of every dwell: the product of frequencies and amplitudes
        (amplitude-major) or, with ``pairing = "zip"``, the pairs in order."""
        amps = self.excitation.amplitude_m
        amps = amps if isinstance(amps, list) else [amps]
        freqs = self.frequencies()
        if self.excitation.pairing == "zip":
            return list(zip(freqs, amps))
        return [(f, a) for a in amps for f in freqs]

    def cases(self):
        """(case label, design, variant mount overrides) for every design x variant."""
        if not self.variants:
            return [(d, d, {}) for d in self.designs]
        return [(f"{d}-{v.label}" if len(self.designs) > 1 else v.label, d, v.mount)
                for d in self.designs for v in self.variants]

    def channels_of(self, design: str):
        """(area, length) pairs of a custom design, or None for a catalogue design."""
        return self.custom_designs.get(design)


def parse_scenario(data: dict, source: str = "<scenario>", base_dir=".", default_name: str = "scenario") -> Scenario:
    """Validate the parsed TOML ``data`` of a scenario; raise ScenarioError naming ``source`` and the key."""
    if not isinstance(data, dict):
        raise ScenarioError(source, "", f"must be a table, got {type(data).__name__}")
    try:
        m = SCENARIO_FILE.validate_python(data, context={"base_dir": Path(base_dir)})
    except ValidationError as exc:
        raise error_from_validation(source, exc, strip=1) from None  # loc[0] is the kind (the union's tag)
    outputs = m.outputs
    if outputs.interval_s is None:
        outputs = outputs.model_copy(update={"interval_s": m.solver.communication_step_s})
    designs, custom = tuple(m.designs), {n: tuple(d.channels) for n, d in m.custom_designs.items()}
    mounts = tuple(getattr(m, "mounts", ()))
    pfile = m.parameter_set if isinstance(m.parameter_set, ParameterFile) else None  # read by the schema
    set_values = dict(pfile.values) if pfile else parameter_set(m.parameter_set)
    geometry = {k: set_values.pop(k) for k in list(set_values)
                if pfile and (k == "n_channels" or k.startswith("channel["))}
    if geometry and "designs" not in m.model_fields_set:
        # a parameter file with channel geometry (a fitted mount) is a design named after the file: the
        # scenario's one design, and a powertrain's for each hydraulic mount that names none; designs
        # listed in the scenario (a mount's own design) replace its geometry instead
        name = Path(pfile.path).stem
        name = name if name not in DESIGNS and name not in custom else f"{name}_file"
        g = {**mount_flat_defaults(), **geometry}
        custom[name] = tuple((g[f"channel[{k}].area"], g[f"channel[{k}].length"])
                             for k in range(1, g["n_channels"] + 1))
        designs = (name,)
        mounts = tuple(e.model_copy(update={"design": name}) if e.hydraulic and "design" not in e.model_fields_set
                       else e for e in mounts)
    return Scenario(source=source, name=m.name or default_name, description=m.description, kind=m.kind,
                    designs=designs, custom_designs=custom,
                    mount={**set_values, **m.mount}, car=dict(m.car), road=dict(m.road),
                    excitation=m.excitation, solver=m.solver, outputs=outputs, variants=tuple(m.variants),
                    base_dir=Path(base_dir), parameter_set=pfile.path if pfile else m.parameter_set,
                    runtime=m.runtime, powertrain=getattr(m, "powertrain", None), mounts=mounts,
                    parameter_file=pfile)


def read_toml(path, src: str | None = None) -> dict:
    """Parse a TOML file; unreadable, non-UTF-8 or malformed files raise ScenarioError naming ``src``."""
    path = Path(path)
    src = str(path) if src is None else src
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(src, "", "no such file") from None
    except OSError as exc:
        raise ScenarioError(src, "", f"cannot be read: {exc.strerror}") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ScenarioError(src, "", f"is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(src, "", f"is not valid TOML: {exc}") from None


def with_parameter_set(data: dict, parameter_set=None) -> dict:
    """Scenario ``data`` with its ``parameter_set`` replaced by ``parameter_set`` (a set name, or a
    parameter file's path relative to the current folder, as a command-line option gives it); the
    data unchanged for None."""
    if parameter_set is None or not isinstance(data, dict):
        return data
    value = str(Path(parameter_set).resolve()) if is_parameter_file(parameter_set) else parameter_set
    return {**data, "parameter_set": value}


def load_scenario(path, *, parameter_set=None) -> Scenario:
    """Read and validate a scenario file; errors name the file and the key.  ``parameter_set``
    (a name or a parameter file) replaces the file's own (:func:`with_parameter_set`)."""
    path = Path(path)
    return parse_scenario(with_parameter_set(read_toml(path), parameter_set), str(path), base_dir=path.parent,
                          default_name=path.stem)
