"""Sweep files: the typed top-level table, the swept keys and the cases they make.

A sweep file names a ``base`` scenario and the values to sweep: ``design``,
``parameter_set``, ``runtime`` and any ``TABLE.NAME`` key of the scenario's ``[mount]``, ``[car]``, ``[road]``,
``[excitation]`` or ``[solver]`` tables, as a product of lists (``[sweep]``)
and/or an explicit list of cases (``[[cases]]``).  A case is the base
scenario's TOML data with the case's values applied; each is validated as a
scenario here (:func:`fmu_mount.scenarios.parse_scenario`) and against the
FMUs by :func:`check_sweep`, before anything is run or written.  An error in a
case is re-anchored on the sweep key that caused it
(``sweep.excitation.discard_s[1] = 5.0 must be < duration_s (case ...)``).
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..physics import DESIGNS
from ..scenarios.loader import (ScenarioError, error_from_validation, load_scenario, parse_scenario, read_toml,
                                with_parameter_set)
from ..scenarios.schema import SCALAR_TEXT, Table, is_scalar

__all__ = ["Case", "Sweep", "SweepFile", "load_sweep", "parse_sweep", "check_sweep", "case_id_of", "canonical"]

TABLES = ("mount", "car", "road", "excitation", "solver")
TOP_KEYS = ("design", "parameter_set", "runtime")  # swept keys outside the tables


class SweepFile(Table):
    """The top level of a sweep file."""

    base: str  # the base scenario file, relative to the sweep file
    name: str | None = None
    description: str = ""
    keep_timeseries: bool = False
    sweep: dict[str, Any] = {}  # swept key -> list of values (product)
    cases: list[dict[str, Any]] = []  # explicit cases: swept key -> value

    @classmethod
    def unknown_key_hint(cls, key: str) -> str:
        return " (swept values go under [sweep] or [[cases]])" if key in ("designs", "design", *TABLES) else ""


@dataclass(frozen=True)
class Case:
    """One case: its id, readable label, swept ``values`` (key -> value), the scenario TOML ``data``
    it runs and the ``fingerprint`` of that data (a stored result is reused only if it matches)."""

    case_id: str
    label: str
    values: dict
    data: dict
    fingerprint: str
    where: dict = field(default_factory=dict, repr=False, compare=False)  # key -> sweep file location


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: base scenario, swept keys (``columns``, in order) and the cases."""

    source: str
    name: str
    description: str
    base: Path
    base_dir: Path
    keep_timeseries: bool
    kind: str
    columns: tuple
    cases: tuple = field(repr=False)

    def __len__(self):
        return len(self.cases)


# ------------------------------------------------------------------ keys, labels, ids
def _flatten(src, prefix, table) -> dict:
    """``{"road": {"seed": [1]}}`` (a dotted key or a sub-table in TOML) -> ``{"road.seed": [1]}``."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            if not v:
                raise ScenarioError(src, key, "is an empty table")
            out.update(_flatten(src, key, v))
        else:
            out[key] = v
    return out


def _check_key(src, path, key) -> None:
    if key in TOP_KEYS:
        return
    if key == "designs":
        raise ScenarioError(src, path, "unknown key; the swept design key is 'design' (one design per case)")
    table, dot, name = key.partition(".")
    if not dot or table not in TABLES or not name:
        raise ScenarioError(src, path, "unknown key; allowed: " + ", ".join(TOP_KEYS) + ", or TABLE.NAME with "
                            "TABLE one of "
                            + ", ".join(TABLES) + " (e.g. road.seed, mount.C_L)")


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _label_parts(values: dict) -> list[str]:
    names = [k.split(".", 1)[-1] for k in values]
    parts = []
    for (k, v), short in zip(values.items(), names):
        if k == "design":
            parts.append(_fmt(v))
        else:
            parts.append(f"{short if names.count(short) == 1 else k}={_fmt(v)}")
    return parts


def _case_label(values: dict) -> str:
    return "_".join(_label_parts(values)) or "base"


def canonical(obj) -> str:
    """The canonical JSON text of ``obj`` (sorted keys): what ids and fingerprints hash."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)


def case_id_of(values: dict) -> str:
    """Deterministic id: a readable label (whole ``name=value`` parts, at most 48 characters) and a
    hash of the values."""
    digest = hashlib.sha1(canonical(values).encode()).hexdigest()[:8]
    label = ""
    for part in _label_parts(values):
        part = re.sub(r"[^A-Za-z0-9._=+-]+", "-", part.replace("[", "").replace("]", "")).strip("-")
        if len(label) + len(part) + 1 > 48:
            break
        label = f"{label}_{part}" if label else part
    return f"{label}-{digest}" if label else digest


def _apply(base_data: dict, values: dict) -> dict:
    data = copy.deepcopy(base_data)
    for key, v in values.items():
        if key == "design":
            data["designs"] = [v]
            continue
        if key in TOP_KEYS:
            data[key] = v
            continue
        table, _, name = key.partition(".")
        data.setdefault(table, {})[name] = v
    return data


def _same(a, b) -> bool:
    """Equal values (1 and 1.0 are the same value; True and 1 are not)."""
    return isinstance(a, bool) == isinstance(b, bool) and a == b


def _message(exc: ScenarioError) -> str:
    return exc.message


def _located(exc: ScenarioError, src: str, where: dict, cid: str) -> ScenarioError:
    """Re-anchor a case's scenario error on the sweep key that caused it, if any."""
    key = exc.key or ""
    hit = next((w for k, w in where.items() if key == k or key.startswith(k + ".")
                or (k == "design" and key.startswith("designs"))), None)
    if hit is not None:
        return ScenarioError(src, hit, f"{_message(exc)} (case {cid})")
    return ScenarioError(exc.source, exc.key, _message(exc))


# ------------------------------------------------------------------ the swept values
def _axes(src, table: dict) -> dict:
    """``[sweep]``: key -> list of distinct scalar values."""
    axes = {}
    for key, values in _flatten(src, "", table).items():
        path = f"sweep.{key}"
        _check_key(src, path, key)
        if not isinstance(values, list):
            raise ScenarioError(src, path, f"= {values!r} must be a list of values (one per case)")
        if not values:
            raise ScenarioError(src, path, "is empty; give at least one value")
        for i, v in enumerate(values):
            if not is_scalar(v):
                raise ScenarioError(src, f"{path}[{i}]", f"= {v!r} {SCALAR_TEXT}")
            if any(_same(v, w) for w in values[:i]):
                raise ScenarioError(src, f"{path}[{i}]", f"= {v!r} repeats an earlier value")
        axes[key] = values
    return axes


def _listed(src, cases: list, axes: dict) -> list[dict]:
    """``[[cases]]``: each a dict key -> scalar, no key also in ``axes``; design in all or none."""
    listed = []
    for k, case in enumerate(cases):
        path = f"cases[{k}]"
        flat = {key[len(path) + 1:]: v for key, v in _flatten(src, path, case).items()}
        if not flat:
            raise ScenarioError(src, path, "is empty; give at least one value")
        for key, v in flat.items():
            _check_key(src, f"{path}.{key}", key)
            if key in axes:
                raise ScenarioError(src, f"{path}.{key}", "is also swept in [sweep]; a key goes in one of them")
            if not is_scalar(v):
                raise ScenarioError(src, f"{path}.{key}", f"= {v!r} {SCALAR_TEXT}")
        listed.append(flat)
    if listed and any("design" in c for c in listed) and not all("design" in c for c in listed):
        k = next(i for i, c in enumerate(listed) if "design" not in c)
        raise ScenarioError(src, f"cases[{k}].design", "is missing; give design in every case or in none")
    return listed


def _check_designs(src, axes: dict, listed: list, allowed: list) -> None:
    for i, d in enumerate(axes.get("design", [])):
        if d not in allowed:
            raise ScenarioError(src, f"sweep.design[{i}]", f"= {d!r} is unknown; allowed: " + ", ".join(allowed))
    for k, c in enumerate(listed):
        if "design" in c and c["design"] not in allowed:
            raise ScenarioError(src, f"cases[{k}].design", f"= {c['design']!r} is unknown; allowed: "
                                + ", ".join(allowed))


def _cases(src, base: Path, base_data: dict, axes: dict, listed: list, columns: list, keep: bool,
           implied=frozenset()) -> list[Case]:
    """Every combination of the axes with every listed case, each validated as a scenario.  ``implied``:
    designs the base scenario takes from its parameter file (not written into a case's data)."""
    cases, seen = [], set()
    combos = itertools.product(*[[(k, v) for v in vs] for k, vs in axes.items()])
    origins = list(enumerate(listed)) or [(None, {})]
    index = {k: {(type(v), v): i for i, v in enumerate(vs)} for k, vs in axes.items()}
    for combo in combos:
        for li, extra in origins:
            raw = dict(combo) | extra
            values = {k: raw[k] for k in columns if k in raw}
            where = {k: (f"sweep.{k}[{index[k][(type(v), v)]}]" if k in axes else f"cases[{li}].{k}")
                     for k, v in values.items()}
            cid = case_id_of(values)
            if cid in seen:
                raise ScenarioError(src, where[next(iter(extra))] if extra else "sweep",
                                    f"case {cid} repeats an earlier case")
            data = _apply(base_data, {k: v for k, v in values.items() if not (k == "design" and v in implied)})
            if not keep:  # only the summary metrics are kept: no plots, minimal time series
                data["outputs"] = dict(data.get("outputs", {}), plots=False, variables=["F"])
            try:
                s = parse_scenario(copy.deepcopy(data), f"{src} (case {cid})", base_dir=base.parent,
                                   default_name=base.stem)
            except ScenarioError as exc:
                raise _located(exc, src, where, cid) from None
            seen.add(cid)
            cases.append(Case(cid, _case_label(values), values, data, _fingerprint(data, s.parameter_file), where))
    return cases


def _fingerprint(data: dict, parameter_file=None) -> str:
    """The case's identity for reuse: its data, and the content (sha256) of the parameter file it names,
    as its parse read it (:attr:`Scenario.parameter_file`): a stored result is not reused after the file
    changed."""
    text = canonical(data) + (parameter_file.sha256 if parameter_file is not None else "")
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def parse_sweep(data: dict, source: str = "<sweep>", base_dir=".", default_name: str = "sweep",
                keep_timeseries=None, parameter_set=None) -> Sweep:
    """Validate the parsed TOML ``data`` of a sweep; raise ScenarioError naming ``source`` and the key.

    Every case is built and validated as a scenario here (no FMU needed); the parameter names and
    ranges against the FMUs are checked by :func:`check_sweep` (run_sweep does both before it writes).
    ``parameter_set`` (a name or a parameter file) replaces the base scenario's own.
    """
    src = source
    if not isinstance(data, dict):
        raise ScenarioError(src, "", "must be a table")
    try:
        top = SweepFile.model_validate(data)
    except ValidationError as exc:
        err = error_from_validation(src, exc)
        if err.key == "base" and "base" not in data:
            err = ScenarioError(src, "base", "is required: the base scenario file, relative to this file")
        raise err from None
    base = Path(base_dir) / top.base
    if not base.is_file():
        raise ScenarioError(src, "base", f"= {top.base!r}: no such file {str(base)!r}")
    scenario = load_scenario(base, parameter_set=parameter_set)  # errors name the base file
    axes = _axes(src, top.sweep)
    listed = _listed(src, top.cases, axes)
    # one design per case: the base's designs are an axis unless design is swept
    if "design" not in axes and not any("design" in c for c in listed):
        axes = {"design": list(scenario.designs), **axes}
    _check_designs(src, axes, listed, list(DESIGNS) + list(scenario.custom_designs))
    columns = list(axes) + [k for c in listed for k in c if k not in axes]
    columns = list(dict.fromkeys(["design"] + columns)) if "design" in columns else columns
    keep = top.keep_timeseries if keep_timeseries is None else bool(keep_timeseries)
    base_data = with_parameter_set(read_toml(base), parameter_set)
    implied = frozenset(scenario.designs) - set(DESIGNS) - set(base_data.get("custom_designs", {}))
    cases = _cases(src, base, base_data, axes, listed, columns, keep, implied)
    return Sweep(source=src, name=top.name or default_name, description=top.description, base=base,
                 base_dir=base.parent, keep_timeseries=keep, kind=scenario.kind, columns=tuple(columns),
                 cases=tuple(cases))


def load_sweep(path, *, keep_timeseries=None, parameter_set=None) -> Sweep:
    """Read and validate a sweep file; errors name the file and the key."""
    path = Path(path)
    return parse_sweep(read_toml(path), str(path), base_dir=path.parent, default_name=path.stem,
                       keep_timeseries=keep_timeseries, parameter_set=parameter_set)


def check_sweep(sweep: Sweep, fmu_dir) -> None:
    """Check every case's parameters against the FMUs (names, FMI types and ranges, mount physics)."""
    from ..cosim.coupled import FMU_FILES
    from ..scenarios.runner import check_parameters

    fmu_dir = Path(fmu_dir)
    needed = list(FMU_FILES.values()) if sweep.kind == "coupled" else [FMU_FILES["mount"]]
    missing = [n for n in needed if not (fmu_dir / n).is_file()]
    if missing:
        raise ScenarioError(sweep.source, "", f"FMU folder {str(fmu_dir)!r} lacks " + ", ".join(missing))
    for case in sweep.cases:  # the model descriptions are read once (cosim.master.model_description)
        s = parse_scenario(copy.deepcopy(case.data), f"{sweep.source} (case {case.case_id})",
                           base_dir=sweep.base_dir, default_name=sweep.base.stem)
        try:
            check_parameters(s, fmu_dir)
        except ScenarioError as exc:
            where = case.where or {k: f"sweep.{k}" for k in case.values}
            raise _located(exc, sweep.source, where, case.case_id) from None
