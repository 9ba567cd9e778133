#!/usr/bin/env python
"""Speed of ``fmu-mount fit`` and the cost of its amplitude models (issue 18; docs/fit.md).

    .venv/bin/python benchmarks/fit.py [--repeats N] [--data FILE]

(1) wall and CPU time of ``fit_mount`` on the shipped example (60 points at 4 amplitudes, 6 free
    parameters, every start value 2x off the truth), with the default model (describing function
    plus harmonic-balance defect correction) and with the describing function alone; the number of
    model evaluations and harmonic-balance corrections; the goal is < 10 s (must be < 30 s);
(2) the amplitude models' cost per point at the true parameters: the describing function (one
    vectorised call over the 60 points / 60), the harmonic balance with the fit's 16 harmonics from
    the linear solution (cold) and from the solution at a frequency 0.1 % apart (warm), and with 32;
(3) the describing function's deviation from the harmonic balance (32 harmonics) on those points;
(4) the recovery (true, fitted +- standard error, pull) of the default fit and of the describing
    function alone, and the default fit's parameter set's prediction of the held-out points (examples/rig_two_channel_holdout.csv, noise-free);
(5) the cavitation case: the example mount with the cavitation limit on, 60 points at 0.3-3 mm from the
    time-domain reference (tests/fit/data/rig_cavitation.csv): the fit of the same 6 parameters from 2x off
    (one run: the harmonic balance is the model), its recovery, the harmonic balance's cost per point with the
    limit on, and how far the describing function without the limit is from it;
(6) the travel-limited decoupler's harmonic balance: its cost per point with the nvh set's terms on the example
    mount (16 and 32 harmonics, cold and warm) and the 16-harmonic error against 64;
(7) the travel-limited decoupler's fit: the example mount with the nvh terms, 24 points at 0.2-1 mm from the
    time-domain reference (tests/fit/data/rig_decoupler.csv), K_r, C_u and decoupler_free_volume from 2x off
    (one run; 32 harmonics, the harmonic balance is the model) and its recovery.

Prints one Markdown table on stdout (median of the repeats; CPU time is the stable figure on a
shared machine), with the machine's load average.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from make_rig_data import TRUE_VALUES  # noqa: E402
from make_rig_data import two_x_off  # noqa: E402

sys.path.insert(0, str(ROOT / "tests" / "fit"))
from make_cavitation_data import DATA as CAVITATION_DATA  # noqa: E402
from make_cavitation_data import TRUE_VALUES as CAVITATION_VALUES  # noqa: E402
from make_decoupler_data import DATA as DECOUPLER_DATA  # noqa: E402
from make_decoupler_data import TRUE_VALUES as DECOUPLER_VALUES  # noqa: E402

from fmu_mount._blas import single_blas_thread  # noqa: E402
from fmu_mount.fit import fit_mount, model_stiffness, read_measured  # noqa: E402
from fmu_mount.physics import ParameterError  # noqa: E402
from fmu_mount.physics.amplitude import harmonic_balance  # noqa: E402
from fmu_mount.physics.describing import describing_stiffness  # noqa: E402
from fmu_mount.physics.flat import mount_from_flat  # noqa: E402
from fmu_mount.physics.mount import loss_angle_deg  # noqa: E402
from fmu_mount.physics.parameter_sets import parameter_set  # noqa: E402

FREE = ("K_r", "B_r", "C_u", "C_L", "eta", "channel_loss_coefficient")


def timed(fn, repeats):
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def deviation(K, K_ref) -> str:
    """The largest |K| deviation (%) and loss-angle deviation (deg) of K from K_ref."""
    return (f"{100 * np.max(np.abs(np.abs(K) / np.abs(K_ref) - 1)):.3f} % / "
            f"{np.max(np.abs(loss_angle_deg(K) - loss_angle_deg(K_ref))):.3f} deg")


def hb_cost(mount, f, X, harmonics, repeats):
    """CPU time per point (ms) of the harmonic balance, cold and warm (from the solution at a frequency 0.1 % apart),
    K (nan where Newton fails) and the number of points where it fails."""
    def cold_solves():
        out = []
        for fk, Xk in zip(f, X):
            try:
                out.append(harmonic_balance(mount, fk, Xk, harmonics=harmonics))
            except ParameterError:
                out.append(None)
        return out

    with single_blas_thread():
        _, cold, sols = timed(cold_solves, repeats)
        ok = [(fk, Xk, s) for fk, Xk, s in zip(f, X, sols) if s is not None]
        _, warm, _ = timed(lambda: [harmonic_balance(mount, fk * 1.001, Xk, harmonics=harmonics, start=s.coefficients)
                                    for fk, Xk, s in ok], repeats)
    K = np.array([complex("nan") if s is None else s.K for s in sols])
    return 1e3 * cold / len(f), 1e3 * warm / max(len(ok), 1), K, len(f) - len(ok)


def recovery_rows(tag, r, truth) -> list:
    """Per free parameter: true, fitted +- se and the pull; then the residual RMS and variance factor."""
    rows = [(f"{tag}: {name}: true {truth[name]:.6g}, fitted +- se (pull)",
             f"{p['value']:.6g} +- {p['standard_error']:.3g} ({(p['value'] - truth[name]) / p['standard_error']:+.2f})",
             "within 3 se") for name, p in r.parameters.items()]
    rows.append((f"{tag}: residual RMS, residual variance factor",
                 f"{r.residual_rms['stiffness_percent']:.3f} % / {r.residual_rms['loss_angle_deg']:.3f} deg, "
                 f"{r.model['residual_variance_factor']:.3f}", "~1 % / 0.5 deg, ~1"))
    return rows


def cavitation_rows(repeats) -> list:
    table = read_measured(CAVITATION_DATA)
    start = two_x_off(CAVITATION_VALUES, FREE)
    wall, cpu, r = timed(lambda: fit_mount(table, base_values=start, free=FREE), 1)
    rows = [(f"(5) cavitation: fit, {table.points} points at 0.3-3 mm, {len(FREE)} free, start 2x off, "
             f"harmonic balance direct ({r.model['evaluations']} model evaluations, Jacobians included; one run)",
             f"{wall:.2f} s wall / {cpu:.2f} s CPU", "< 10 s (must be < 30 s)")]
    rows += recovery_rows("(5) cavitation", r, CAVITATION_VALUES)
    mount = mount_from_flat(CAVITATION_VALUES)
    f, X = table.frequency_hz, table.amplitude_m
    cold, warm, K_hb, _ = hb_cost(mount, f, X, 16, repeats)
    rows.append(("(5) cavitation: harmonic balance per point, 16 harmonics, cold / warm (frequency 0.1 % apart)",
                 f"{cold:.2f} / {warm:.2f} ms CPU", ""))
    K_df = describing_stiffness(mount_from_flat({**CAVITATION_VALUES, "cavitation": "off"}), f, X)
    rows.append(("(5) cavitation: the describing function without the limit - the harmonic balance, largest deviation "
                 "(the stage-1 model's error)", deviation(K_df, K_hb), ""))
    return rows


DECOUPLER_FREE = ("K_r", "C_u", "decoupler_free_volume")


def decoupler_fit_rows() -> list:
    table = read_measured(DECOUPLER_DATA)
    start = two_x_off(DECOUPLER_VALUES, DECOUPLER_FREE)
    wall, cpu, r = timed(lambda: fit_mount(table, base_values=start, free=DECOUPLER_FREE), 1)
    rows = [(f"(7) limited decoupler: fit, {table.points} points at 0.2-1 mm, {len(DECOUPLER_FREE)} free, start 2x "
             f"off, harmonic balance direct, {r.model['harmonics']} harmonics ({r.model['evaluations']} model "
             "evaluations, Jacobians included; one run)", f"{wall:.2f} s wall / {cpu:.2f} s CPU", "documented")]
    return rows + recovery_rows("(7) limited decoupler", r, DECOUPLER_VALUES)


def decoupler_rows(repeats) -> list:
    values = {**TRUE_VALUES, **parameter_set("nvh")}
    mount = mount_from_flat(values)
    table = read_measured(ROOT / "examples" / "rig_two_channel.csv")
    f, X = table.frequency_hz, table.amplitude_m
    rows = []
    K = {}
    for H in (16, 32):
        cold, warm, K[H], failed = hb_cost(mount, f, X, H, max(1, repeats // 3))
        rows.append((f"(6) nvh terms (limited decoupler, cavitation, K = 1.5) on the example mount, {table.points} "
                     f"points: harmonic balance per point, {H} harmonics, cold / warm (points where Newton fails)",
                     f"{cold:.1f} / {warm:.1f} ms CPU ({failed})", ""))
    with single_blas_thread():
        K64 = np.array([harmonic_balance(mount, fk, Xk, harmonics=64).K for fk, Xk in zip(f, X)])
    rows.append(("(6) nvh terms: harmonic balance with 16 / 32 harmonics - 64, largest deviation (where they converge)",
                 "; ".join(deviation(K[H][np.isfinite(K[H])], K64[np.isfinite(K[H])]) for H in (16, 32)), ""))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each timing (median; default 3)")
    ap.add_argument("--data", default=str(ROOT / "examples" / "rig_two_channel.csv"),
                    help="measured table (default the shipped example)")
    args = ap.parse_args(argv)
    table = read_measured(args.data)
    start = two_x_off(TRUE_VALUES, FREE)
    rows = []
    fit_mount(table, base_values=start, free=FREE, amplitude_model="describing")  # imports, warm caches
    results = {}
    for model in ("harmonic_balance", "describing"):
        results[model] = wall, cpu, r = timed(
            lambda: fit_mount(table, base_values=start, free=FREE, amplitude_model=model), args.repeats)
        rows.append((f"(1) fit, {table.points} points, {len(FREE)} free, start 2x off, model {model} "
                     f"({r.model['evaluations']} model evaluations, Jacobians included, {r.model['corrections']} "
                     "harmonic-balance corrections)",
                     f"{wall:.2f} s wall / {cpu:.2f} s CPU", "< 10 s (must be < 30 s)"))
    mount = mount_from_flat(TRUE_VALUES)
    f, X = table.frequency_hz, table.amplitude_m
    n = f.size
    wall, cpu, K_df = timed(lambda: describing_stiffness(mount, f, X), max(args.repeats, 20))
    rows.append(("(2) describing function per point (one call over the points)", f"{1e6 * cpu / n:.1f} us CPU", ""))
    cold, warm, _, _ = hb_cost(mount, f, X, 16, args.repeats)
    rows.append(("(2) harmonic balance per point, 16 harmonics, cold / warm start (frequency 0.1 % apart)",
                 f"{cold:.2f} / {warm:.2f} ms CPU", ""))
    with single_blas_thread():
        wall, cpu, sols32 = timed(lambda: [harmonic_balance(mount, fk, Xk) for fk, Xk in zip(f, X)], args.repeats)
    rows.append(("(2) harmonic balance per point, 32 harmonics, cold start", f"{1e3 * cpu / n:.2f} ms CPU", ""))
    K_hb = np.array([s.K for s in sols32])
    dk = np.abs(K_df) / np.abs(K_hb) - 1
    worst = int(np.argmax(np.abs(dk)))
    rows.append(("(3) describing function - harmonic balance, largest deviation of the stiffness / loss angle "
                 f"(worst at {f[worst]:.3g} Hz, {1e3 * X[worst]:g} mm)", deviation(K_df, K_hb), ""))
    r, r_df = results["harmonic_balance"][2], results["describing"][2]
    for name, p in r.parameters.items():
        q = r_df.parameters[name]
        rows.append((f"(4) {name}: true {TRUE_VALUES[name]:.6g}, fitted +- se (pull); describing function alone",
                     f"{p['value']:.6g} +- {p['standard_error']:.3g} ({(p['value'] - TRUE_VALUES[name]) / p['standard_error']:+.2f}); "
                     f"{q['value']:.6g} +- {q['standard_error']:.3g} ({(q['value'] - TRUE_VALUES[name]) / q['standard_error']:+.2f})",
                     "within 3 se"))
    held = read_measured(ROOT / "examples" / "rig_two_channel_holdout.csv")
    K = model_stiffness(r.values, held.frequency_hz, held.amplitude_m)
    rows.append((f"(4) the fitted parameter set on the {held.points} held-out points: largest deviation of the "
                 "stiffness / loss angle",
                 f"{100 * np.max(np.abs(np.abs(K) / held.stiffness_n_per_m - 1)):.3f} % / "
                 f"{np.max(np.abs(loss_angle_deg(K) - held.loss_angle_deg)):.3f} deg", "1.5 % / 1 deg"))
    rows += cavitation_rows(args.repeats) + decoupler_rows(args.repeats) + decoupler_fit_rows()
    print(f"{platform.node()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, numpy {np.__version__}, "
          f"load average {os.getloadavg()[0]:.2f}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    print("| item | measured | goal |\n|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
