"""Co-simulation accuracy against the monolithic reference (the README's table).

    python benchmarks/cosim_accuracy.py [--fmu-dir build/fmus] [--duration 3]

Runs road + quarter car + C1 mount on the class C road (20 m/s, seed 1) with
both masters at several communication steps and prints the RMS error of the
mount force and of the engine acceleration relative to their RMS, against the
exact response of the same linear physics (fmu_mount.cosim.coupled).
"""
import argparse
import time

import numpy as np

from fmu_mount.build import ensure_fmus
from fmu_mount.cosim.coupled import coupled_cosimulation, monolithic_reference

REF_DT = 5e-5


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default="build/fmus")
    ap.add_argument("--duration", type=float, default=3.0)
    args = ap.parse_args()
    fmu_dir = ensure_fmus(args.fmu_dir)
    road = {"road_class": "C", "speed": 20.0, "seed": 1}
    ref = monolithic_reference(args.duration, REF_DT, road=road)
    print(f"class C road, 20 m/s, {args.duration:g} s; reference: exact, step {REF_DT:g} s")
    print(f"{'master':13s} {'step (s)':>9s} {'err F':>10s} {'err a_e':>10s} {'wall (s)':>9s}")
    for alg in ("gauss-seidel", "jacobi"):
        for dt in (1e-3, 5e-4, 2.5e-4, 1e-4):
            t0 = time.perf_counter()
            r = coupled_cosimulation(fmu_dir, road=road, step_size=dt, algorithm=alg).run(
                args.duration, [("mount", "F"), ("car", "a_e")])
            wall = time.perf_counter() - t0
            every = int(round(dt / REF_DT))
            errs = []
            for key, name in (("mount.F", "F"), ("car.a_e", "a_e")):
                b = ref[name][::every][:r[key].size]
                errs.append(np.sqrt(np.mean((r[key] - b) ** 2)) / np.sqrt(np.mean(b ** 2)))
            print(f"{alg:13s} {dt:9.1e} {errs[0]:10.2e} {errs[1]:10.2e} {wall:9.2f}")


if __name__ == "__main__":
    main()
