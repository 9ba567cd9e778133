"""Scenario kind ``powertrain``: a rigid powertrain on up to four mounts, hydraulic ones as FMU instances.

The scenario's ``[powertrain]`` table and ``[[mounts]]`` array (:mod:`fmu_mount.scenarios.schema`)
become

* the parameters of one ``Powertrain.fmu`` instance named ``powertrain`` (mount ``k`` of the list in
  slot ``k``; :func:`powertrain_parameters`),
* one ``HydraulicMount.fmu`` instance per mount with ``hydraulic = true``, named after the mount, with
  its design's channels (a mount that names no design takes the channels of the scenario's parameter
  file if it gives them, else C1's), the scenario's parameter set and ``[mount]`` table and the mount's
  own ``mount`` table on top (:func:`hydraulic_parameters`), connected to its slot
  (:mod:`fmu_mount.cosim.powertrain`),
* the same system in the physics (:func:`physics_system`: :class:`fmu_mount.physics.Powertrain`),
  whose modes, torque-roll axis and frequency-domain solution (hydraulic axes at their exact K*)
  are the metrics the co-simulation does not give.

Metrics (``summary.json``, case ``powertrain``):

* ``modes_static``, ``modes_dynamic``: ``[{frequency_Hz, ked_percent: [x, y, z, rx, ry, rz]}, ...]``
  (:meth:`Powertrain.modes_static`, :meth:`Powertrain.modes_dynamic`);
* ``torque_roll_axis``: :func:`fmu_mount.physics.torque_roll_metric` (direction, the angle to the
  closest static mode's rotation axis, that mode and its frequency);
* ``transmitted_force_amplitude_N``: ``{mount: [x, y, z]}``, the first harmonic at the excitation
  frequency of the co-simulated force on the body, fitted (:func:`fmu_mount.physics.metrics.fit_harmonic`)
  over the whole excitation periods that end at the last output row and start at or after
  ``excitation.discard_s``; ``transmitted_force_amplitude_N_exact`` is the frequency-domain value
  beside it.

Files: ``timeseries_powertrain.csv`` (the ``[outputs]`` variables and every mount's force on the body,
``<mount>.F_body_x/y/z``), ``modes.md`` (both mode tables), ``isolation.csv`` (force amplitudes on the
body, 5-50 Hz at the run's torque, frequency domain) and with ``plots``: ``mount_forces.png`` (time
histories over the last 10 excitation periods) and ``isolation.png``.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .._io import progress_bar, staging_folder, write_columns, write_csv
from ..build import fmu_runtime
from ..cosim.fmi3_instance import fmi_version
from ..cosim.powertrain import FMU_FILES, POWERTRAIN, powertrain_cosimulation
from ..fmus.variables import AXES, INERTIA_ELEMENTS
from ..physics import ParameterError, Powertrain, PowertrainMount, mount_from_flat
from ..physics import isolation_curve, mode_table, torque_roll_metric
from ..physics.metrics import fit_harmonic
from .loader import Scenario, ScenarioError
from ._shared import check_fmu_parameters, model_variables, mount_parameters, publish, real_text

__all__ = ["CASE", "ISOLATION_HZ", "hydraulic_parameters", "powertrain_parameters", "physics_system", "ssp_system",
           "check_powertrain", "run_powertrain", "force_column", "steady_amplitudes"]

CASE = "powertrain"  # the one case of a powertrain scenario (summary.json's metrics key)
ISOLATION_HZ = (5.0, 50.0, 91)  # the isolation curve: 5 to 50 Hz in 0.5 Hz steps
PLOT_PERIODS = 10  # excitation periods shown in mount_forces.png


def hydraulic_parameters(s: Scenario, k: int) -> dict:
    """HydraulicMount FMU parameters of ``s.mounts[k]`` (hydraulic): its design's channels (the scenario's
    parameter file's geometry for a mount that names no design, :class:`fmu_mount.scenarios.loader.Scenario`),
    the scenario's ``[mount]`` (with its parameter set), the mount's ``mount`` table, ``internal_step``: what
    its FMU instance gets and what the frequency-domain reference (:func:`physics_system`) is built from."""
    entry = s.mounts[k]
    return mount_parameters(s, entry.design, entry.mount)


def powertrain_parameters(s: Scenario) -> dict:
    """Powertrain FMU parameters of the scenario (mount ``k`` of ``[[mounts]]`` in slot ``k + 1``)."""
    p = s.powertrain
    values = {"n_mounts": len(s.mounts), "mass": p.mass_kg, "torque_amplitude": p.torque_amplitude_n_m,
              "torque_frequency": p.torque_frequency_hz, "internal_step": s.solver.internal_step_s}
    values.update({f"inertia_{el}": p.inertia_kg_m2[i][j] for el, i, j in INERTIA_ELEMENTS})
    for k, m in enumerate(s.mounts, start=1):
        for prefix, vector in (("position", m.position_m), ("k", m.stiffness_n_per_m), ("c", m.damping_n_s_per_m)):
            values.update({f"mount[{k}].{prefix}_{a}": float(v) for a, v in zip(AXES, vector)})
        values[f"mount[{k}].hydraulic"] = int(m.hydraulic)
    return values


def _fmu_mounts(s: Scenario) -> dict:
    """{instance name: (slot, HydraulicMount FMU parameters)} of the hydraulic mounts."""
    return {m.name: (k + 1, hydraulic_parameters(s, k)) for k, m in enumerate(s.mounts) if m.hydraulic}


def physics_system(s: Scenario) -> Powertrain:
    """The scenario's system in the physics; ScenarioError naming the key of a value it refuses."""
    mounts = []
    for k, m in enumerate(s.mounts):
        hydraulic = None
        if m.hydraulic:
            try:
                hydraulic = mount_from_flat(hydraulic_parameters(s, k))
            except ParameterError as exc:
                raise ScenarioError(s.source, f"mounts[{k}].mount.{exc.name}", str(exc)) from None
        try:
            mounts.append(PowertrainMount(m.name, m.position_m, m.stiffness_n_per_m, m.damping_n_s_per_m, hydraulic))
        except ParameterError as exc:
            raise ScenarioError(s.source, f"mounts[{k}]", str(exc)) from None
    p = s.powertrain
    try:
        return Powertrain(p.mass_kg, p.inertia_kg_m2, tuple(mounts))
    except ParameterError as exc:
        raise ScenarioError(s.source, f"powertrain.{exc.name}", str(exc)) from None


def _variables(s: Scenario, fmu_dir) -> list:
    """(component, variable) of every ``[outputs] variables`` entry: ``name`` (a Powertrain output) or
    ``component.name`` (``powertrain`` or a hydraulic mount); ScenarioError naming an unknown one."""
    fmu_dir = Path(fmu_dir)
    comps = {POWERTRAIN: model_variables(fmu_dir / FMU_FILES["powertrain"])}
    mount_vars = model_variables(fmu_dir / FMU_FILES["mount"])
    comps.update({m.name: mount_vars for m in s.mounts if m.hydraulic})
    out = []
    for k, name in enumerate(s.outputs.variables):
        head, dot, rest = name.partition(".")
        if dot and head in comps:
            comp, var = head, rest
        elif dot and not name.startswith("mount["):  # the Powertrain's own names: mount[k].x ...
            raise ScenarioError(s.source, f"outputs.variables[{k}]", f"= {name!r}: no component {head!r} (a "
                                "hydraulic mount or powertrain); known: " + ", ".join(comps))
        else:
            comp, var = POWERTRAIN, name
        v = comps[comp].get(var)
        if v is None or v.causality not in ("output", "input"):
            raise ScenarioError(s.source, f"outputs.variables[{k}]", f"= {name!r}: {comp} has no output {var!r}")
        out.append((comp, var))
    return out


def force_column(mount: str, axis: str) -> str:
    """The time-series column of a mount's force on the body."""
    return f"{mount}.F_body_{axis}"


def check_powertrain(s: Scenario, fmu_dir) -> Powertrain:
    """Check the scenario against the FMUs and the physics before anything runs; the physics system."""
    fmu_dir = Path(fmu_dir)
    check_fmu_parameters(s.source, fmu_dir / FMU_FILES["powertrain"], [("powertrain", powertrain_parameters(s))])
    values = [("mount", s.mount)] + [(f"mounts[{k}].mount", m.mount) for k, m in enumerate(s.mounts)]
    check_fmu_parameters(s.source, fmu_dir / FMU_FILES["mount"], values)
    _variables(s, fmu_dir)
    return physics_system(s)


def steady_amplitudes(t, series: dict, frequency_hz: float, discard_s: float) -> dict:
    """{column: |first harmonic|} of each column of ``series`` over the whole periods of ``frequency_hz``
    ending at the last sample ``t[-1]`` and starting at or after ``discard_s`` (the samples of
    [t_end - n/f, t_end), so a sampled pure harmonic is fitted exactly)."""
    t = np.asarray(t, dtype=float)
    period = 1.0 / frequency_hz
    n = math.floor((t[-1] - discard_s) / period + 1e-9)
    if n < 1:
        raise ValueError(f"no whole period of {frequency_hz!r} Hz between discard_s = {discard_s!r} s and the "
                         f"end {t[-1]!r} s")
    start = t[-1] - n * period
    dt = t[1] - t[0]
    win = (t >= start - 1e-6 * dt) & (t < t[-1] - 1e-6 * dt)
    return {k: abs(fit_harmonic(t[win], np.asarray(y)[win], frequency_hz)[0]) for k, y in series.items()}


def _plots(stage: Path, s: Scenario, series: dict, curve: dict, freqs) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [m.name for m in s.mounts]
    # the last PLOT_PERIODS excitation periods (the settled window the amplitudes come from): a whole
    # run of a 25 Hz force is a solid band at this size and costs seconds to draw; the CSV has it all
    t = np.asarray(series["time"])
    shown = t >= t[-1] - PLOT_PERIODS / s.powertrain.torque_frequency_hz - 1e-9
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.4 * len(names)), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        for a in AXES:
            ax.plot(t[shown], np.asarray(series[force_column(name, a)])[shown], lw=0.8, label=a)
        ax.set_ylabel(f"{name} (N)")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3, title="force on the body")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"{s.name}: mount forces on the body (co-simulation, the last {PLOT_PERIODS} periods)")
    fig.tight_layout()
    fig.savefig(stage / "mount_forces.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name in names:
        for i, a in enumerate(AXES):
            ax.semilogy(freqs, curve[name][:, i], lw=1, label=f"{name} {a}")
    ax.axvline(s.powertrain.torque_frequency_hz, color="k", lw=0.6, ls="--")
    ax.set(xlabel="frequency (Hz)", ylabel="force amplitude on the body (N)",
           title=f"{s.name}: isolation at T0 = {s.powertrain.torque_amplitude_n_m:g} N m (frequency domain, exact K*)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(stage / "isolation.png", dpi=110)
    plt.close(fig)
    return ["mount_forces.png", "isolation.png"]


def run_powertrain(s: Scenario, out_dir, fmu_dir, *, show_progress: bool = True) -> dict:
    """Run a ``powertrain`` scenario with the FMUs in ``fmu_dir``; write the results into ``out_dir``
    (staged, moved into place when the whole run succeeded); returns the summary."""
    fmu_dir, out_dir = Path(fmu_dir), Path(out_dir)
    system = check_powertrain(s, fmu_dir)
    e, p, dt = s.excitation, s.powertrain, s.communication_step
    probes = _variables(s, fmu_dir)
    forces = [(POWERTRAIN, f"mount[{k}].F_body_{a}") for k in range(1, len(s.mounts) + 1) for a in AXES]
    sim = powertrain_cosimulation(fmu_dir, powertrain_parameters(s), _fmu_mounts(s), step_size=dt,
                                  algorithm=s.solver.master)
    bar = progress_bar(f"{s.name} [{CASE}]") if show_progress else None
    wall0 = time.perf_counter()
    r = sim.run(e.duration_s, probes + [f for f in forces if f not in probes],
                output_every=int(round(s.outputs.interval_s / dt)), progress=bar)
    wall = time.perf_counter() - wall0
    series = {"time": r["time"]}
    series.update({f"{c}.{v}" if c != POWERTRAIN else v: r[f"{c}.{v}"] for c, v in probes})
    for k, m in enumerate(s.mounts, start=1):
        series.update({force_column(m.name, a): r[f"{POWERTRAIN}.mount[{k}].F_body_{a}"] for a in AXES})

    f = p.torque_frequency_hz
    amplitudes = steady_amplitudes(r["time"], {c: series[c] for c in series if ".F_body_" in c}, f, e.discard_s)
    exact = system.frequency_response(f, p.torque_amplitude_n_m).force_amplitudes
    static, dynamic = system.modes_static(), system.modes_dynamic()
    metrics = {
        "modes_static": [m.as_dict() for m in static],
        "modes_dynamic": [m.as_dict() for m in dynamic],
        "torque_roll_axis": torque_roll_metric(system, static),
        "transmitted_force_amplitude_N": {m.name: [amplitudes[force_column(m.name, a)] for a in AXES]
                                          for m in s.mounts},
        "transmitted_force_amplitude_N_exact": {n: [float(v) for v in a] for n, a in exact.items()},
    }
    metrics = {k: v for k, v in metrics.items() if k in s.outputs.metrics or k.endswith("_exact")}
    freqs = np.linspace(*ISOLATION_HZ)
    curve = isolation_curve(system, freqs, p.torque_amplitude_n_m)

    with staging_folder(out_dir, ".staging-") as stage:
        files = [f"timeseries_{CASE}.csv", "modes.md", "isolation.csv"]
        write_columns(stage / files[0], series)
        (stage / "modes.md").write_text(
            f"# {s.name}: rigid-body modes\n\n## modes_static (hydraulic axes at K*(0))\n\n{mode_table(static)}\n\n"
            f"## modes_dynamic (hydraulic axes at Re K*(f) at each mode's frequency)\n\n{mode_table(dynamic)}\n")
        head = ["frequency_hz"] + [force_column(m.name, a) + "_amplitude_n" for m in s.mounts for a in AXES]
        rows = [[fi] + [curve[m.name][i, j] for m in s.mounts for j in range(3)] for i, fi in enumerate(freqs)]
        write_csv(stage / "isolation.csv", head, rows, cell="{:.10g}".format)
        if s.outputs.plots:
            files += _plots(stage, s, series, curve, freqs)
        powertrain_fmu = fmu_dir / FMU_FILES["powertrain"]
        summary = {"scenario": s.name, "source": s.source, "kind": s.kind, "description": s.description,
                   "designs": [m.design for m in s.mounts if m.hydraulic], "cases": [CASE],
                   "mounts": [m.model_dump() for m in s.mounts], "simulated_time_s": e.duration_s,
                   "wall_time_s": wall, "communication_step_s": dt, "internal_step_s": s.solver.internal_step_s,
                   "master": s.solver.master, "runtime": fmu_runtime(powertrain_fmu),
                   "fmi_version": fmi_version(powertrain_fmu), "metrics": {CASE: metrics},
                   "files": files + ["summary.json"]}
        return publish(stage, out_dir, summary)


def ssp_system(s: Scenario) -> tuple:
    """(system, parameters) of the SSP package of a powertrain scenario (:func:`fmu_mount.scenarios.ssp.
    write_ssp`): components ``powertrain`` and one per hydraulic mount, named after it, the connections of
    :func:`fmu_mount.cosim.powertrain.connections`, every parameter the scenario sets bound.  The torque is
    a parameter of the Powertrain FMU, so the whole system is expressible in SSP 1.0."""
    from ..cosim.powertrain import connections, order

    mounts = _fmu_mounts(s)
    slots = {name: k for name, (k, _) in mounts.items()}
    files = {POWERTRAIN: FMU_FILES["powertrain"], **{name: FMU_FILES["mount"] for name in mounts}}
    p = s.powertrain
    system = {"order": order(slots), "files": files, "connections": connections(slots), "name": s.name,
              "system": "powertrain",
              "description": (f"fmu-mount powertrain system of scenario {s.name!r}: a rigid powertrain on "
                              f"{len(s.mounts)} mounts, hydraulic: {', '.join(mounts) or 'none'}; fixed-step "
                              "co-simulation"),
              "system_description": "powertrain <-> hydraulic mounts (connections of fmu_mount.cosim.powertrain)",
              "experiment": {"case": CASE, "design": " ".join(f"{m.name}={m.design}" for m in s.mounts if m.hydraulic),
                             "torqueAmplitude": real_text(p.torque_amplitude_n_m),
                             "torqueFrequency": real_text(p.torque_frequency_hz)}}
    params = {POWERTRAIN: powertrain_parameters(s), **{name: params for name, (_, params) in mounts.items()}}
    return system, params
