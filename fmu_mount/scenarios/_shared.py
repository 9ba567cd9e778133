"""What the scenario runners and the SSP writer share: the FMUs' variables, the parameter check against
them, a mount's FMU parameters, publishing a finished run and the xs:double text (one module below all of them, so none imports
another's internals)."""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..cosim.fmi3_instance import fmi2_type
from ..physics import design_flat_values, geometry_flat_values
from .loader import Scenario, ScenarioError

__all__ = ["model_variables", "check_fmu_parameters", "mount_parameters", "publish", "real_text"]


def model_variables(fmu_path):
    """{name: variable} of the FMU's model description (read once per file: cosim.master's cache)."""
    from ..cosim.master import model_description

    return {v.name: v for v in model_description(fmu_path).modelVariables}


def check_fmu_parameters(source: str, fmu_path, values) -> None:
    """Check the names, FMI types and ranges of ``values`` [(key prefix, {parameter: value})] against the
    parameters of the FMU at ``fmu_path``; ScenarioError naming ``source`` and ``prefix.parameter``."""
    fmu_path = Path(fmu_path)
    params = {n: v for n, v in model_variables(fmu_path).items() if v.causality == "parameter"}
    for prefix, key, value in [(p, k, v) for p, vals in values for k, v in vals.items()]:
        path = f"{prefix}.{key}"
        if key not in params:
            raise ScenarioError(source, path, "is not a parameter of " + fmu_path.name
                                + "; allowed: " + ", ".join(params))
        var = params[key]
        ok = {"Real": isinstance(value, (int, float)) and not isinstance(value, bool),
              "Integer": isinstance(value, int) and not isinstance(value, bool),
              "String": isinstance(value, str), "Boolean": isinstance(value, bool)}.get(fmi2_type(var), False)
        if not ok:
            raise ScenarioError(source, path, f"= {value!r} must be of FMI type {var.type}")
        if fmi2_type(var) in ("Real", "Integer"):
            lo = None if var.min is None else float(var.min)
            hi = None if var.max is None else float(var.max)
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                unit = f" {var.unit}" if var.unit and var.unit != "1" else ""
                allowed = " and ".join(t for t in (lo is not None and f">= {_number(lo)}{unit}",
                                                   hi is not None and f"<= {_number(hi)}{unit}") if t)
                raise ScenarioError(source, path, f"= {value!r} must be {allowed}")


def mount_parameters(scenario: Scenario, design: str, overrides=None) -> dict:
    """FMU parameters of the mount for one design (custom, a parameter file's, or of the catalogue) of the
    scenario: the design's channels, the scenario's ``mount`` (its parameter set with ``[mount]`` on top),
    then ``overrides`` (a variant's, or a powertrain mount's own ``mount`` table), and ``internal_step``."""
    chans = scenario.channels_of(design)
    values = geometry_flat_values(chans) if chans else design_flat_values(design)
    values.update(scenario.mount)
    values.update(overrides or {})
    values["internal_step"] = scenario.solver.internal_step_s
    return values


def _number(v: float) -> str:
    """A bound as written in the model description: 2147483647, 0, 0.001 (no float noise, no '.0')."""
    text = repr(float(v))
    return text[:-2] if text.endswith(".0") else text


def publish(stage: Path, out_dir: Path, summary: dict) -> dict:
    """Write ``summary.json`` into the staging folder, then move every file of ``summary["files"]``
    into ``out_dir`` (the last step of a run: nothing is there before the whole run succeeded)."""
    with open(stage / "summary.json", "w") as fh:
        json.dump(summary, fh, indent=2, allow_nan=True)
    for name in summary["files"]:
        os.replace(stage / name, out_dir / name)
    return summary


def real_text(value: float) -> str:
    """Shortest round-trip decimal (Python repr) of a finite double: valid xs:double."""
    return repr(float(value))
