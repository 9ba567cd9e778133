"""Running the built FMUs: same numbers as the physics, feedthrough, holds, FMU state, runtime needs.

Every comparison with the physics uses the same code path (the FMU steps
with a copy of fmu_mount.physics), so the tolerances are rounding-level:
bit-identical where the operations are the same, 1e-12 relative where fmpy
or a matrix-form step reorders floating-point operations.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import venv

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmu_mount.build import fmu_runtime
from fmu_mount.physics import RK4, DecouplerParameters, HydraulicMount, MountParameters, QuarterCarParameters
from fmu_mount.physics.integrators import substeps
from fmu_mount.physics.quarter_car import QuarterCar
from fmu_mount.physics.road import HarmonicRoad, RoadSpec

pytestmark = pytest.mark.fmu

DT = 1e-3


def _sine_input(n, amplitude=1e-3, f=5.0, dt=DT):
    t = dt * np.arange(n + 1)
    w = 2 * math.pi * f
    sig = np.zeros(n + 1, dtype=[("time", float), ("x", float), ("v", float)])
    sig["time"], sig["x"], sig["v"] = t, amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)
    return sig


def _mount_reference(mount, sig, dt=DT, max_step=1e-4, y0=None):
    """Python stepping in fmpy's order: row 0 after initialisation; row k+1 after the step from
    t_k with (x_k, v_k), read before new inputs are set, i.e. at the held x_k + v_k dt."""
    stepper = mount.stepper(max_step)
    y = np.zeros(mount.n_states) if y0 is None else y0
    x, v = sig["x"], sig["v"]
    rows = [mount.outputs(y, x[0], v[0])]
    forces = [mount.force(y, x[0], v[0])]
    for k in range(len(sig) - 1):
        y = stepper.advance(y, x[k], v[k], dt)
        xh = x[k] + v[k] * dt
        rows.append(mount.outputs(y, xh, v[k]))
        forces.append(mount.force(y, xh, v[k]))
    out = np.array(rows)
    out[:, 0] = forces
    return out


class Slave:
    """A thin FMU2Slave wrapper: set/get by name, messages collected from the FMU's logger."""

    def __init__(self, path, name="inst"):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.type = {v.name: v.type for v in self.md.modelVariables}
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def set(self, **values):
        for name, value in values.items():
            kind = self.type[name]
            if kind == "Real":
                self.fmu.setReal([self.vr[name]], [value])
            elif kind == "Integer":
                self.fmu.setInteger([self.vr[name]], [value])
            else:
                self.fmu.setString([self.vr[name]], [value])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def init(self, t0=0.0, **values):
        self.fmu.setupExperiment(startTime=t0)
        self.set(**{k: v for k, v in values.items() if k not in ("x", "v")})
        self.fmu.enterInitializationMode()
        self.set(**{k: v for k, v in values.items() if k in ("x", "v")})
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


# ------------------------------------------------------------------ mount
def test_mount_matches_physics_stepping(any_fmu_dir):
    """fmpy.simulate_fmu with a 5 Hz, 1 mm sine returns finite F, p1, p2, q equal to
    HydraulicMount().force/outputs stepped in Python with mount.stepper(1e-4) in the same order.
    The FMU runs the same code on the same floats (its step map is reused for fmpy's last-bit step
    variations, as the Python reference uses one dt), so the result is bit-identical; asserted
    at 1e-12 relative to the signal's peak to stay robust to harmless reordering."""
    fmu_dir = any_fmu_dir  # both runtimes
    sig = _sine_input(300)
    names = ["F", "p1", "p2", "q_channel[1]", "q_channel[2]"]
    res = simulate_fmu(str(fmu_dir / "HydraulicMount.fmu"), stop_time=sig["time"][-1], output_interval=DT,
                       input=sig, output=names)
    ref = _mount_reference(HydraulicMount(), sig)
    assert len(res) == len(sig)
    for j, name in enumerate(names[:4]):
        assert np.all(np.isfinite(res[name]))
        scale = np.max(np.abs(ref[:, j]))
        assert np.max(np.abs(res[name] - ref[:, j])) <= 1e-12 * scale, name
    assert np.all(res["q_channel[2]"] == 0.0)  # n_channels = 1
    assert np.max(np.abs(res["F"])) > 100.0  # a real response, not zeros
    print("mount F bit-identical:", np.array_equal(res["F"], ref[:, 0]))


def test_mount_design_variant_runs_its_own_design(any_fmu_dir):
    """HydraulicMount_C4 (design start values) simulated in the same process as HydraulicMount
    gives from_design("C4") stepping (1e-12 relative, same code path) and differs from C1: no
    module-cache mix-up between two FMUs with the same model name and slave script."""
    fmu_dir = any_fmu_dir  # both runtimes
    sig = _sine_input(200, f=20.0)
    r1 = simulate_fmu(str(fmu_dir / "HydraulicMount.fmu"), stop_time=sig["time"][-1], output_interval=DT,
                      input=sig, output=["F"])
    r4 = simulate_fmu(str(fmu_dir / "HydraulicMount_C4.fmu"), stop_time=sig["time"][-1], output_interval=DT,
                      input=sig, output=["F", "q_channel[2]"])
    ref4 = _mount_reference(HydraulicMount.from_design("C4"), sig)
    assert np.max(np.abs(r4["F"] - ref4[:, 0])) <= 1e-12 * np.max(np.abs(ref4[:, 0]))
    assert np.max(np.abs(r4["F"] - r1["F"])) > 1.0  # C4 is not C1
    assert np.max(np.abs(r4["q_channel[2]"])) > 0.0


def test_mount_limited_decoupler_matches_physics(any_fmu_dir):
    """The nonlinear (limited decoupler, RK4 substeps on rhs) path and the 'paper' law, set through
    start values, match the Python stepper at 1e-12 relative (same code, same floats)."""
    fmu_dir = any_fmu_dir  # both runtimes
    sig = _sine_input(150, amplitude=0.5e-3, f=30.0)
    start = {"decoupler_mode": "limited", "resistance_law": "paper"}
    res = simulate_fmu(str(fmu_dir / "HydraulicMount.fmu"), stop_time=sig["time"][-1], output_interval=DT,
                       input=sig, output=["F", "V_d", "q_d"], start_values=start)
    mount = HydraulicMount.from_design("C1", law="paper", decoupler=DecouplerParameters(mode="limited"))
    ref = _mount_reference(mount, sig)
    for j, name in ((0, "F"), (4, "q_d"), (5, "V_d")):
        scale = np.max(np.abs(ref[:, j]))
        assert scale > 0, name
        assert np.max(np.abs(res[name] - ref[:, j])) <= 1e-12 * scale, name


def test_mount_direct_feedthrough_and_hold(any_fmu_dir):
    """F reads the inputs when read: setting x changes F at once by (K_r + A_p^2/C_u) dx, setting v
    by B_r dv (state unchanged, linear in the inputs: 1e-9 relative for the subtraction). After
    doStep, outputs use the held x + v dt (bit-identical to setting x to that value), and the input
    x still reads the value the master set (exact)."""
    fmu_dir = any_fmu_dir  # both runtimes
    s = Slave(fmu_dir / "HydraulicMount.fmu")
    try:
        s.init(x=0.0, v=0.0)
        s.set(x=2e-4, v=0.05)
        s.fmu.doStep(0.0, DT)
        s.set(x=3e-4, v=0.02)
        (f0,) = s.get("F")
        s.set(x=4e-4)
        (f1,) = s.get("F")
        p = MountParameters()
        assert f1 - f0 == pytest.approx((p.K_r + p.A_p ** 2 / p.C_u) * 1e-4, rel=1e-9)
        s.set(v=0.07)
        (f2,) = s.get("F")
        assert f2 - f1 == pytest.approx(p.B_r * 0.05, rel=1e-9)
        s.fmu.doStep(DT, DT)
        f_after, x_read = s.get("F", "x")
        assert x_read == 4e-4  # the input is the master's
        s.set(x=4e-4 + 0.07 * DT)  # the hold's value at the new time
        assert s.get("F") == [f_after]
    finally:
        s.close()


def test_mount_initial_state(any_fmu_dir):
    """initial_state="equilibrium" starts at the static equilibrium of the x set in initialisation:
    F = K*(0) x = (K_r + A_p^2/(C_u + C_L)) x and stays there with x held (1e-9 relative, and no
    flow beyond rounding; the equilibrium is exact up to rounding, which the stiff chamber
    amplifies a little over 50 steps). "zero" starts unloaded: F(0) = (K_r + A_p^2/C_u) x."""
    fmu_dir = any_fmu_dir  # both runtimes
    p = MountParameters()
    x = 1e-3
    s = Slave(fmu_dir / "HydraulicMount.fmu", "eq")
    try:
        s.init(initial_state="equilibrium", x=x, v=0.0)
        assert s.get("F")[0] == pytest.approx(p.static_stiffness * x, rel=1e-12)
        for k in range(50):
            s.set(x=x, v=0.0)
            s.fmu.doStep(k * DT, DT)
        assert s.get("F")[0] == pytest.approx(p.static_stiffness * x, rel=1e-9)
        # no flow beyond rounding: 1e-12 of the flow scale A_p x / dt
        assert abs(s.get("q_channel[1]")[0]) <= 1e-12 * p.A_p * x / DT
    finally:
        s.close()
    s = Slave(fmu_dir / "HydraulicMount.fmu", "zero")
    try:
        s.init(x=x, v=0.0)
        assert s.get("F")[0] == pytest.approx((p.K_r + p.A_p ** 2 / p.C_u) * x, rel=1e-12)
    finally:
        s.close()


def test_mount_invalid_parameter_is_reported(fmu_dir, capfd):
    """An invalid parameter (K_r = 0) fails initialisation (pythonfmu 0.7.0 can only say fmi2Fatal).
    The message names the parameter, its value, unit and allowed range, and reaches the host's
    logger when logging is on, and stderr in any case (pythonfmu forwards no log message when the
    host leaves logging off, fmpy's default, and reports the exception as "unknown error")."""
    messages = []

    def logger(component, instance, status, category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException):
        simulate_fmu(str(fmu_dir / "HydraulicMount.fmu"), stop_time=0.01, output_interval=DT,
                     start_values={"K_r": 0.0}, logger=logger, debug_logging=True)
    errors = [m for status, m in messages if status == 3]  # fmi2Error
    assert any("'K_r' = 0.0 N/m" in m and "> 0" in m for m in errors), messages
    capfd.readouterr()
    with pytest.raises(FMICallException):
        simulate_fmu(str(fmu_dir / "QuarterCar.fmu"), stop_time=0.01, output_interval=DT,
                     start_values={"M_e": -1.0})
    assert "'M_e' = -1.0 kg" in capfd.readouterr().err


@pytest.mark.parametrize("stem,start", [("HydraulicMount", {}), ("HydraulicMount", {"decoupler_mode": "limited"}),
                                        ("QuarterCar", {}), ("QuarterCar", {"start": "rest"}),
                                        ("RoadProfile", {})])
def test_fmu_state_repeats_bit_for_bit(any_fmu_dir, stem, start):
    """getFMUstate/setFMUstate and serialize/deserialize restore the full state (parameters, inputs,
    hold, time, ODE state): the continuation after a restore equals the first one exactly (both
    runtimes; the pythonfmu FMUs serialize as JSON)."""
    fmu_dir = any_fmu_dir
    s = Slave(fmu_dir / f"{stem}.fmu")
    md = s.md
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    try:
        s.init(**start)

        def run(k0, n):
            rows = []
            for k in range(k0, k0 + n):
                for j, name in enumerate(inputs):
                    s.set(**{name: 1e-3 * math.sin(0.3 * k + j) * (100.0 if name in ("F", "F_exc") else 1.0)})
                s.fmu.doStep(k * DT, DT)
                rows.append(s.get(*outputs))
            return rows

        run(0, 20)
        state = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(state)
        first = run(20, 30)
        s.fmu.setFMUstate(state)
        assert run(20, 30) == first
        restored = s.fmu.deSerializeFMUstate(blob)
        s.fmu.setFMUstate(restored)
        assert run(20, 30) == first
        if fmu_runtime(fmu_dir / f"{stem}.fmu") == "python":
            assert json.loads(bytes(blob))  # the serialized state is plain JSON
        s.fmu.freeFMUstate(state)
        s.fmu.freeFMUstate(restored)
    finally:
        s.close()


# ------------------------------------------------------------------ road
def test_road_matches_physics_generator(any_fmu_dir):
    """RoadProfile's h and hdot at the output times k*dt equal HarmonicRoad(RoadSpec(...)) at the
    same times, for the defaults and for another class/seed/speed set through start values. The FMU
    evaluates the same harmonic sum at the same k*dt (its time bookkeeping is t_b + k dt), so the
    values are bit-identical; asserted at 1e-12 relative to the peak."""
    fmu_dir = any_fmu_dir  # both runtimes
    for start in ({}, {"road_class": "D", "seed": 7, "speed": 15.0}):
        res = simulate_fmu(str(fmu_dir / "RoadProfile.fmu"), stop_time=0.5, output_interval=DT,
                           start_values=start, output=["h", "hdot"])
        road = HarmonicRoad(RoadSpec(**start))
        t = DT * np.arange(len(res))
        assert np.array_equal(res["time"], t)
        h, r = road.height(t), road.rate(t)
        assert np.max(np.abs(res["h"] - h)) <= 1e-12 * np.max(np.abs(h))
        assert np.max(np.abs(res["hdot"] - r)) <= 1e-12 * np.max(np.abs(r))
        print("road h bit-identical:", np.array_equal(res["h"], h))


# ------------------------------------------------------------------ quarter car
def test_quarter_car_zero_inputs_stay_at_equilibrium(any_fmu_dir):
    """In equilibrium coordinates, zero inputs keep every output exactly 0 (the step map applied to
    a zero state and zero inputs gives exact zeros)."""
    fmu_dir = any_fmu_dir  # both runtimes
    res = simulate_fmu(str(fmu_dir / "QuarterCar.fmu"), stop_time=0.5, output_interval=DT)
    md = read_model_description(str(fmu_dir / "QuarterCar.fmu"))
    for v in md.modelVariables:
        if v.causality == "output":
            assert np.all(res[v.name] == 0.0), v.name


def test_quarter_car_matches_rk4_stepping(any_fmu_dir):
    """With a 2 Hz F_exc sine and a 7 Hz road (h held to first order with its rate hdot, F and F_exc
    held; F_rate is 0), the FMU (linear step map composed from RK4 substeps) equals RK4 substeps of
    QuarterCar.rhs in Python to rounding: 1e-10 relative to each signal's peak (the matrix form
    reorders the operations; errors stay ~1e-13 over 300 steps)."""
    fmu_dir = any_fmu_dir  # both runtimes
    n = 300
    t = DT * np.arange(n + 1)
    sig = np.zeros(n + 1, dtype=[("time", float), ("F", float), ("h", float), ("hdot", float), ("F_exc", float)])
    w = 2 * math.pi * 7.0
    sig["time"], sig["F_exc"] = t, 20.0 * np.sin(2 * math.pi * 2.0 * t)
    sig["h"], sig["hdot"], sig["F"] = 5e-3 * np.sin(w * t), 5e-3 * w * np.cos(w * t), 3.0 * np.cos(9.0 * t)
    names = ["x_e", "y_c", "z_w", "v_e", "v_c", "v_w", "a_e", "a_c", "a_w", "x", "v"]
    res = simulate_fmu(str(fmu_dir / "QuarterCar.fmu"), stop_time=t[-1], output_interval=DT, input=sig,
                       output=names)
    car = QuarterCar(QuarterCarParameters())
    n_sub, hs = substeps(DT, 1e-4)
    y = car.initial_state()
    rows = []
    for k in range(n + 1):
        u = (sig["F"][max(k - 1, 0)], sig["h"][max(k - 1, 0)], sig["hdot"][max(k - 1, 0)],
             sig["F_exc"][max(k - 1, 0)])
        if k > 0:
            for j in range(n_sub):
                def f(tau, yy, t0=j * hs):  # first-order hold of h: h_k + hdot_k (t0 + tau)
                    return car.rhs(yy, u[0], u[1] + u[2] * (t0 + tau), u[2], u[3])
                y = RK4.step(f, 0.0, y, hs)
        rows.append(list(y) + list(car.accelerations(y, *u)) + list(car.mount_input(y)))
    ref = np.array(rows)
    for j, name in enumerate(names):
        scale = np.max(np.abs(ref[:, j]))
        assert scale > 0, name
        assert np.max(np.abs(res[name] - ref[:, j])) <= 1e-10 * scale, name
    assert np.all(res["x"] == res["x_e"] - res["y_c"])


def test_quarter_car_rest_start_free_fall(any_fmu_dir):
    """start = rest with zero inputs: gravity acts and the engine, carried by no mount force,
    falls freely: a_e = -g exactly and x_e = -g t^2/2 (RK4 is exact on a quadratic; 1e-12
    relative for rounding)."""
    fmu_dir = any_fmu_dir  # both runtimes
    res = simulate_fmu(str(fmu_dir / "QuarterCar.fmu"), stop_time=0.1, output_interval=DT,
                       start_values={"start": "rest"}, output=["x_e", "a_e", "v_e"])
    g = QuarterCarParameters().g
    t = res["time"]
    assert np.all(res["a_e"] == -g)
    assert np.max(np.abs(res["x_e"] + 0.5 * g * t ** 2)) <= 1e-12 * 0.5 * g * t[-1] ** 2
    assert np.max(np.abs(res["v_e"] + g * t)) <= 1e-12 * g * t[-1]


# ------------------------------------------------------------------ runtime needs
@pytest.mark.slow
def test_fmus_run_with_only_fmpy_and_numpy(fmu_dir, tmp_path):
    """In a fresh venv with only fmpy==0.3.32 and numpy (no fmu_mount, no scipy asked for), each
    FMU simulates its default experiment with finite outputs; importing fmu_mount fails there; no
    scipy or fmu_mount module is loaded by running the FMUs; and the mount's result equals the
    shipped reference to the reference's 12 significant digits (1e-9 of the peak, allowing for a
    different numpy build)."""
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False, clear=True)  # not even pip in it: this pip installs into it
    py = env_dir / "bin" / "python"
    clean_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", "--no-compile",
                    "fmpy==0.3.32", "numpy"], check=True, env=clean_env, cwd=tmp_path)
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for stem in ("HydraulicMount", "QuarterCar", "RoadProfile", "HydraulicMount_C4"):
        shutil.copy(fmu_dir / f"{stem}.fmu", fmus)
    shutil.copy(fmu_dir / "HydraulicMount" / "HydraulicMount_ref.csv", fmus)
    shutil.copy(fmu_dir / "HydraulicMount" / "HydraulicMount_in.csv", fmus)
    script = textwrap.dedent("""
        import sys
        import numpy as np
        from fmpy import simulate_fmu
        from fmpy.util import read_csv
        try:
            import fmu_mount
        except ImportError:
            pass
        else:
            raise SystemExit("fmu_mount is importable: " + fmu_mount.__file__)
        for stem in ("HydraulicMount", "QuarterCar", "RoadProfile", "HydraulicMount_C4"):
            inp = read_csv(stem.split("_")[0] + "_in.csv") if stem == "HydraulicMount" else None
            res = simulate_fmu(stem + ".fmu", input=inp, output_interval=1e-3,
                               stop_time=None if stem != "RoadProfile" else 2.0)
            for name in res.dtype.names:
                assert np.all(np.isfinite(res[name])), (stem, name)
            print(stem, len(res), "rows")
            if stem == "HydraulicMount":
                ref = read_csv("HydraulicMount_ref.csv")
                for name in ref.dtype.names[1:]:
                    scale = max(np.max(np.abs(ref[name])), 1e-300)
                    assert np.max(np.abs(res[name] - ref[name])) <= 1e-9 * scale, name
        bad = [m for m in sys.modules if m == "scipy" or m.startswith("scipy.") or m.startswith("fmu_mount.")
               or m == "fmu_mount"]
        assert not bad, bad
        print("ok")
    """)
    (fmus / "check.py").write_text(script)
    out = subprocess.run([str(py), "check.py"], cwd=fmus, env=clean_env, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip().endswith("ok"), out.stdout
