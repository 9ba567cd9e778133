"""Run a validated scenario with fmpy and write its results atomically.

Single-FMU kinds (``sine_dwell``, ``step``, ``csv``) drive HydraulicMount.fmu
through :func:`fmu_mount.cosim.drive.drive_fmu`; ``coupled`` runs road, quarter
car and mount through the fixed-step master (:mod:`fmu_mount.cosim`).

Results in the output folder (all written to a staging folder first and moved
into place only when the whole run succeeded):

* ``timeseries_<design>.csv``: "time" first, then the variables, named as in
  the model descriptions (qualified ``car.a_e`` etc. for coupled runs);
* ``frequency_response.csv`` (sine dwells): fitted and exact K*, loss angle;
* ``summary.json``: scenario, designs, ``runtime`` (of the FMUs run: python or native), ``fmi_version``
  ("2.0" or "3.0", of the mount FMU), ``resistance_law`` (per case), ``simulated_time_s``, ``wall_time_s`` (of
  the simulations: instantiation, initialisation, stepping, metrics; not the writing of these files and plots)
  and the metrics per design;
* PNG plots: time traces; for sine dwells, |K*| and loss angle against
  frequency in the style of the paper's figures.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .._io import progress_bar, staging_folder, write_columns, write_csv
from ..build import fmu_runtime
from ..cosim.coupled import FMU_FILES, coupled_cosimulation
from ..cosim.drive import drive_fmu
from ..cosim.fmi3_instance import fmi_version
from ..physics import ParameterError, mount_from_flat
from ..physics import metrics as M
from ..physics.flat import mount_flat_defaults
from ._shared import check_fmu_parameters, model_variables, mount_parameters, publish
from .loader import Scenario, ScenarioError
from .schema import read_input_table

__all__ = ["run_scenario", "check_parameters", "mount_parameters"]


def check_parameters(scenario: Scenario, fmu_dir) -> None:
    """Check the [mount], [car] and [road] names and value types against the FMUs' model descriptions."""
    tables = {"mount": "mount"} if scenario.kind != "coupled" else {"mount": "mount", "car": "car", "road": "road"}
    for table, comp in tables.items():
        values = [(table, getattr(scenario, table))]
        if table == "mount":
            values += [(f"variants[{k}].mount", v.mount) for k, v in enumerate(scenario.variants)]
        check_fmu_parameters(scenario.source, Path(fmu_dir) / FMU_FILES[comp], values)
    # the physics validates the values too (ranges the FMI min cannot express, e.g. > 0)
    for label, design, overrides in scenario.cases():
        try:
            mount_from_flat(mount_parameters(scenario, design, overrides))
        except ParameterError as exc:
            raise ScenarioError(scenario.source, f"mount.{exc.name}", f"{exc} (case {label})") from None


# ------------------------------------------------------------------ kinds
def _run_sine_dwell(s: Scenario, fmu_dir, case, params, progress):
    from ..rig import dwell

    e = s.excitation
    mount = mount_from_flat(params)
    rows, traces, simulated = [], [], 0.0
    points = s.dwell_points()
    for i, (f, A) in enumerate(points):
        d = dwell(fmu_dir / FMU_FILES["mount"], f, A, parameters=params, dt=s.communication_step,
                  settle_cycles=e.settle_cycles, measure_cycles=e.measure_cycles,
                  min_settle_s=e.settle_min_s,
                  n_channels=mount.n_channels,
                  progress=lambda k, total, i=i: progress(i * total + k, len(points) * total))
        simulated += d.simulated_s
        row = {"case": case, "frequency_hz": f, "amplitude_m": A,
               "dynamic_stiffness_n_per_m": d.dynamic_stiffness_n_per_m, "loss_angle_deg": d.loss_angle_deg,
               "peak_F_n": d.peak_F_n, "rms_F_n": d.rms_F_n, "decoupler_flow_share": d.decoupler_flow_share}
        if mount.is_linear:
            Ke = complex(mount.dynamic_stiffness(f))
            row["exact_dynamic_stiffness_n_per_m"] = abs(Ke)
            row["exact_loss_angle_deg"] = math.degrees(math.atan2(Ke.imag, Ke.real))
        rows.append(row)
        n_tr = len(d.trace["time"])
        traces.append(d.trace | {"frequency_hz": np.full(n_tr, f), "amplitude_m": np.full(n_tr, A)})
    keys = ["time", "frequency_hz", "amplitude_m", "x", "v", "F", "q_d"] + [f"q_channel[{k}]" for k in range(1, mount.n_channels + 1)]
    series = {k: np.concatenate([tr[k] for tr in traces]) for k in keys}
    names = {"dynamic_stiffness": "dynamic_stiffness_n_per_m", "loss_angle": "loss_angle_deg",
             "peak_F": "peak_F_n", "rms_F": "rms_F_n", "decoupler_flow_share": "decoupler_flow_share"}
    metrics = {names[m]: [row[names[m]] for row in rows] for m in s.outputs.metrics}
    metrics["frequency_hz"] = [f for f, _ in points]
    metrics["amplitude_m"] = [a for _, a in points]
    return series, metrics, rows, simulated


def _input_series(s: Scenario, dt: float):
    e = s.excitation
    if s.kind == "sine":
        n = int(round(e.duration_s / dt))
        t = dt * np.arange(n + 1)
        w = 2 * math.pi * e.frequency_hz
        return n, {"x": e.amplitude_m * np.sin(w * t), "v": e.amplitude_m * w * np.cos(w * t)}
    if s.kind == "step":
        n = int(round(e.duration_s / dt))
        t = dt * np.arange(n + 1)
        x = np.where(t >= e.step_time_s - 1e-12 * dt, e.amplitude_m, 0.0)
        return n, {"x": x, "v": np.zeros_like(x)}
    # csv: columns time, x[, v] (checked when the scenario loaded); resampled linearly onto the solver grid
    table = read_input_table(e.file)
    tt = table["time"]
    n = int(math.floor(tt[-1] / dt + 1e-9))
    t = dt * np.arange(n + 1)
    x = np.interp(t, tt, table["x"])
    if "v" in table:
        v = np.interp(t, tt, table["v"])
    else:  # slope of the linear interpolation: the first-order hold then reproduces it exactly
        v = np.append(np.diff(x) / dt, 0.0)
    return n, {"x": x, "v": v}


def _run_mount_input(s: Scenario, fmu_dir, case, params, progress):
    dt = s.communication_step
    n, inputs = _input_series(s, dt)
    outputs = [v for v in s.outputs.variables if v not in ("x", "v")]
    r = drive_fmu(fmu_dir / FMU_FILES["mount"], dt, n, parameters=params, inputs=inputs,
                  outputs=outputs or ["F"], name=f"mount[{case}]", progress=progress)
    series = {"time": r["time"], **{k: r[k] for k in s.outputs.variables if k in r}}
    if "F" not in series:
        series["F"] = r["F"]
    F = r["F"]
    metrics = {}
    if s.kind == "step":
        A = s.excitation.amplitude_m
        after = r["time"] >= s.excitation.step_time_s - 1e-12
        Fa = F[after]
        initial = float(F[~after][-1]) if np.any(~after) else 0.0
        # the value the step response settles to: the static force K(0) A (not the last sample,
        # which still carries the channel oscillation when the run is short)
        final = initial + mount_from_flat(params).params.static_stiffness * A
        for m in s.outputs.metrics:
            metrics[m] = {
                "rms_F": lambda: M.rms(Fa), "peak_F": lambda: M.peak(Fa), "final_F": lambda: final,
                "overshoot_F": lambda: M.overshoot(Fa, final, initial),
                "undershoot_F": lambda: M.undershoot(Fa, final, initial),
                "settling_time_F": lambda: M.settling_time(r["time"][after], Fa, final, 0.02, initial),
            }[m]()
        metrics["amplitude_m"] = A
    else:
        for m in s.outputs.metrics:
            metrics[m] = {"rms_F": M.rms, "peak_F": M.peak}[m](F)
    return series, metrics, None, n * dt


def _resolve_coupled_outputs(s: Scenario, fmu_dir):
    comps = {c: model_variables(Path(fmu_dir) / f) for c, f in FMU_FILES.items()}
    resolved = []
    for k, name in enumerate(s.outputs.variables):
        if "." in name and name.split(".", 1)[0] in comps:
            comp, var = name.split(".", 1)
            if var not in comps[comp]:
                raise ScenarioError(s.source, f"outputs.variables[{k}]", f"= {name!r}: {comp} has no {var!r}")
        else:
            owners = [c for c in ("mount", "car", "road") if c in comps and name in comps[c]
                      and comps[c][name].causality == "output"]
            if not owners:
                raise ScenarioError(s.source, f"outputs.variables[{k}]", f"= {name!r} is not an output of "
                                    "the mount, car or road FMU")
            comp, var = owners[0], name
        resolved.append((comp, var))
    needed = [("mount", "F"), ("car", "a_e"), ("car", "a_c"), ("car", "x_e"), ("car", "y_c"), ("car", "x")]
    return resolved + [p for p in needed if p not in resolved]


def _run_coupled(s: Scenario, fmu_dir, case, params, progress):
    e = s.excitation
    dt = s.communication_step
    probes = _resolve_coupled_outputs(s, fmu_dir)
    sim = coupled_cosimulation(fmu_dir, mount=params,
                               car={**s.car, "internal_step": s.solver.internal_step_s}, road=s.road,
                               step_size=dt, algorithm=s.solver.master,
                               engine=(e.engine_force_amplitude_n, e.engine_force_frequency_hz))
    every = int(round(s.outputs.interval_s / dt))
    r = sim.run(e.duration_s, probes, output_every=every, progress=progress)
    win = r["time"] >= e.discard_s - 1e-12
    get = lambda c, v: r[f"{c}.{v}"][win]  # noqa: E731
    fns = {
        "rms_F": lambda: M.rms(get("mount", "F")), "peak_F": lambda: M.peak(get("mount", "F")),
        "T_a": lambda: M.T_a(get("car", "a_e"), get("car", "a_c")),
        "T_xe_yc": lambda: M.T_xe_yc(get("car", "x_e"), get("car", "y_c")),
        "rms_a_e": lambda: M.rms(get("car", "a_e")), "rms_a_c": lambda: M.rms(get("car", "a_c")),
        "rms_x": lambda: M.rms(get("car", "x")), "peak_x": lambda: M.peak(get("car", "x")),
    }
    metrics = {m: fns[m]() for m in s.outputs.metrics}
    names = ["time"] + [f"{c}.{v}" for c, v in probes[:len(s.outputs.variables)]]
    return {k: r[k] for k in names}, metrics, None, e.duration_s


RUNNERS = {"sine_dwell": _run_sine_dwell, "sine": _run_mount_input, "step": _run_mount_input,
           "csv": _run_mount_input, "coupled": _run_coupled}


# ------------------------------------------------------------------ output
def case_file_stem(case: str) -> str:
    """A file-name-safe form of a case label (``I_eq x0.5`` -> ``I_eq_x0.5``)."""
    import re

    return re.sub(r"[^A-Za-z0-9._=-]+", "_", case)


def _plots(stage: Path, s: Scenario, results: dict, rows) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    if s.kind == "sine_dwell":
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
        for case, design, overrides in s.cases():
            rs = [r for r in rows if r["case"] == case]
            for A in sorted({r["amplitude_m"] for r in rs}):
                ra = [r for r in rs if r["amplitude_m"] == A]
                if len(ra) < 2:
                    continue
                f = [r["frequency_hz"] for r in ra]
                lab = case if len({r["amplitude_m"] for r in rs}) == 1 else f"{case} {A * 1e3:g} mm"
                (line,) = a1.plot(f, [r["dynamic_stiffness_n_per_m"] / 1e3 for r in ra], "o", label=f"{lab} FMU")
                a2.plot(f, [r["loss_angle_deg"] for r in ra], "o", color=line.get_color())
                if "exact_dynamic_stiffness_n_per_m" in ra[0]:
                    ff = np.geomspace(min(f), max(f), 300)
                    K = mount_from_flat(mount_parameters(s, design, overrides)).dynamic_stiffness(ff)
                    a1.plot(ff, np.abs(K) / 1e3, "-", color=line.get_color(), label=f"{lab} exact")
                    a2.plot(ff, np.degrees(np.arctan2(K.imag, K.real)), "-", color=line.get_color())
        a1.set(xlabel="frequency (Hz)", ylabel="dynamic stiffness |K*| (kN/m)")
        a2.set(xlabel="frequency (Hz)", ylabel="loss angle (deg)")
        for a in (a1, a2):
            a.grid(True, alpha=0.3)
        if a1.get_legend_handles_labels()[0]:
            a1.legend(fontsize=8)
        fig.suptitle(f"{s.name}: sine dwells")
        fig.tight_layout()
        fig.savefig(stage / "frequency_response.png", dpi=110)
        plt.close(fig)
        files.append("frequency_response.png")
    traces = {"coupled": [("mount.F", "F (N)"), ("car.a_e", "engine acceleration (m/s^2)"),
                          ("car.x", "mount deflection x (m)")]}.get(s.kind, [("F", "F (N)"), ("x", "x (m)")])
    fig, axes = plt.subplots(len(traces), 1, figsize=(10, 2.6 * len(traces)), sharex=True)
    for case, (series, _) in results.items():
        for ax, (key, label) in zip(axes, traces):
            if key in series:
                ax.plot(series["time"], series[key], lw=0.8, label=case)
                ax.set_ylabel(label)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(s.name)
    fig.tight_layout()
    fig.savefig(stage / "time_traces.png", dpi=110)
    plt.close(fig)
    files.append("time_traces.png")
    return files


def run_scenario(s: Scenario, out_dir, fmu_dir, *, show_progress: bool = True) -> dict:
    """Run scenario ``s`` with the FMUs in ``fmu_dir`` and write the results into ``out_dir``."""
    if s.kind == "powertrain":  # its own system: fmu_mount.scenarios.powertrain
        from .powertrain import run_powertrain

        return run_powertrain(s, out_dir, fmu_dir, show_progress=show_progress)
    fmu_dir = Path(fmu_dir)
    out_dir = Path(out_dir)
    check_parameters(s, fmu_dir)
    with staging_folder(out_dir, ".staging-") as stage:
        results, all_rows, metrics = {}, [], {}
        simulated = 0.0
        wall0 = time.perf_counter()
        cases = s.cases()
        for case, design, overrides in cases:
            bar = progress_bar(f"{s.name} [{case}]") if show_progress else (lambda done, total: None)
            params = mount_parameters(s, design, overrides)
            series, met, rows, sim_t = RUNNERS[s.kind](s, fmu_dir, case, params, bar)
            results[case] = (series, met)
            metrics[case] = met
            simulated += sim_t
            if rows:
                all_rows.extend(rows)
        wall = time.perf_counter() - wall0  # the simulations; writing and plotting their results come after
        files = [f"timeseries_{case_file_stem(c)}.csv" for c, _, _ in cases]
        for (case, _, _), name in zip(cases, files):
            write_columns(stage / name, results[case][0])
        if all_rows:
            keys = list(dict.fromkeys(k for row in all_rows for k in row))
            write_csv(stage / "frequency_response.csv", keys, ([row.get(k, "nan") for k in keys] for row in all_rows))
            files.append("frequency_response.csv")
        if s.outputs.plots:
            files += _plots(stage, s, results, all_rows)
        summary = {"scenario": s.name, "source": s.source, "kind": s.kind, "description": s.description,
                   "designs": list(s.designs), "cases": [c for c, _, _ in cases],
                   "variants": [v.model_dump() for v in s.variants],
                   "simulated_time_s": simulated, "wall_time_s": wall,
                   "communication_step_s": s.communication_step,
                   "internal_step_s": s.solver.internal_step_s, "master": s.solver.master,
                   "runtime": fmu_runtime(fmu_dir / FMU_FILES["mount"]),
                   "fmi_version": fmi_version(fmu_dir / FMU_FILES["mount"]),
                   # the law of each case's mount (the FMU's default unless the scenario sets one)
                   "resistance_law": {c: mount_parameters(s, d, o).get("resistance_law",
                                                                       mount_flat_defaults()["resistance_law"])
                                      for c, d, o in cases},
                   "metrics": metrics, "files": files + ["summary.json"]}
        return publish(stage, out_dir, summary)
