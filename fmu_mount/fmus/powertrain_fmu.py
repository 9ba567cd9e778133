"""Powertrain: a rigid powertrain (6 DOF) on up to four mounts (issue 19) as an FMI 2.0 co-simulation slave.

Thin slave: variables and stepping only.  The system matrices (M, the rubber K and C, the deflection
matrices T_k = [I, -skew(r_k)]) are the physics' ``fmu_mount_physics.powertrain.Powertrain`` of the
parameters (:func:`system_matrices`); the equations (derived in ``fmu_mount/physics/powertrain.py``;
``fmu_mount/native/models/powertrain.c`` is the native FMU of the same table, stepping the same way):

    M q'' = -K q - C q' - sum_{k hydraulic} t_k^T F_k + (0, 0, 0, 0, T(t), 0)^T,  T = T0 sin(2 pi f t),

q = (x, y, z, theta_x, theta_y, theta_z) about the centre of gravity (vehicle axes), t_k the z row of
T_k, F_k the HydraulicMount's force (tension positive) on a hydraulic slot.

* Inputs ``mount[k].F``, ``mount[k].F_rate``: over a communication step the force follows the
  first-order hold ``F_k + F_rate_k tau``.
* Outputs: q and q' (state only), the torque, per slot the z deflection ``mount[k].x`` and rate
  ``mount[k].v`` (a HydraulicMount's inputs, no direct feedthrough) and the force on the body
  ``mount[k].F_body_x/y/z`` (the input F on a hydraulic z axis).
* Stepping: ``ceil(dt/internal_step)`` equal RK4 substeps (4th order), the torque at the stage times.
* Bad values as the other slaves (docs/hosts.md): a parameter out of range or an inertia tensor that is
  not positive definite fails exitInitializationMode (fmi2Fatal in pythonfmu 0.7.0) with a message
  naming it; a non-finite input is refused and doStep returns fmi2Discard until a finite value is set.
"""
import importlib
import math
import os
import sys
from importlib.util import module_from_spec, spec_from_file_location

import numpy as np
from pythonfmu import DefaultExperiment

# slave_support.py of this FMU (a re-run: sys.path[0]), once per module and folder: see its docstring
_here = os.path.abspath(sys.path[0] if globals() is not locals() else os.path.dirname(os.path.abspath(__file__)))
if os.path.dirname(getattr(globals().get("_support"), "__file__", "")) != _here:
    _spec = spec_from_file_location("fmu_mount_slave_support", os.path.join(_here, "slave_support.py"))
    _support = _spec.loader.exec_module(_module := module_from_spec(_spec)) or _module

_T = _support.table
INPUTS, OUTPUT_DEPENDENCIES, INITIAL_DEPENDENCIES = _T.io_dependencies(_T.powertrain_io())
N_MAX = _T.POWERTRAIN_N_MAX
STATE_NAMES = tuple(r.name for r in _T.powertrain_io() if r.nominal is not None)  # q, then q'


def system_matrices(phys, par):
    """(Minv, K, C, T, hydraulic) of the parameters ``par`` (FMU names), from the physics' ``Powertrain``
    (``phys``: the physics package): the inverse mass matrix, the rubber stiffness and damping (hydraulic
    z axes left out), the deflection matrices T_k (3 x 6) and the hydraulic flags of the ``n_mounts``
    used slots.  The physics' ParameterError (a ValueError) names a bad value, e.g. an inertia tensor
    that is not positive definite."""
    pt = importlib.import_module(phys.__name__ + ".powertrain")
    placeholder = phys.mount_from_flat({})  # marks a hydraulic z axis; its stiffness is set to 0 below
    mounts, hydraulic = [], []
    for k in range(1, par["n_mounts"] + 1):
        vec = lambda prefix: tuple(par[f"mount[{k}].{prefix}_{a}"] for a in _T.AXES)  # noqa: E731
        hyd = par[f"mount[{k}].hydraulic"] == 1
        mounts.append(pt.PowertrainMount(f"mount{k}", vec("position"), vec("k"), vec("c"),
                                         placeholder if hyd else None))
        hydraulic.append(hyd)
    J = [[0.0] * 3 for _ in range(3)]
    for el, i, j in _T.INERTIA_ELEMENTS:
        J[i][j] = J[j][i] = par[f"inertia_{el}"]
    system = pt.Powertrain(par["mass"], J, mounts)
    K = system.stiffness_matrix({name: 0.0 for name in system.hydraulic_names})
    T = [system.deflection_matrix(i) for i in range(len(mounts))]
    return np.linalg.inv(system.mass_matrix()), K, system.damping_matrix(), T, hydraulic


def linear_system(phys, par):
    """(A, B, e, O, D) of the parameters ``par`` (FMU names): the linear system y' = A y + B F(tau) + e T(t)
    (y = (q, q'), F the 4 slot forces) and the outputs O y + D F (the torque apart)."""
    Minv, K, C, T, hydraulic = system_matrices(phys, par)
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    A[6:, :6] = -Minv @ K
    A[6:, 6:] = -Minv @ C
    B = np.zeros((12, N_MAX))
    for k, (Tk, hyd) in enumerate(zip(T, hydraulic)):
        if hyd:
            B[6:, k] = -Minv @ Tk[2]
    e = np.zeros(12)
    e[6:] = Minv[:, 4]
    names = list(OUTPUT_DEPENDENCIES)
    O, D = np.zeros((len(names), 12)), np.zeros((len(names), N_MAX))
    for i, s in enumerate(STATE_NAMES):
        O[names.index(s), i] = 1.0
    for k, (Tk, hyd) in enumerate(zip(T, hydraulic)):
        slot = f"mount[{k + 1}]"
        O[names.index(f"{slot}.x"), :6] = Tk[2]
        O[names.index(f"{slot}.v"), 6:] = Tk[2]
        for a, axis in enumerate(_T.AXES):
            row = names.index(f"{slot}.F_body_{axis}")
            if a == 2 and hyd:
                D[row, k] = 1.0
            else:
                O[row, :6] = par[f"{slot}.k_{axis}"] * Tk[a]
                O[row, 6:] = par[f"{slot}.c_{axis}"] * Tk[a]
    return A, B, e, O, D


def torque(par, t):
    """The excitation torque T0 sin(2 pi f t) about y at time t (N.m)."""
    return par["torque_amplitude"] * math.sin(2.0 * math.pi * par["torque_frequency"] * t)


def rk4_advance(system, torque, y, t, dt, internal_step, F0, rate):
    """The state after a communication step dt from y at time t: ``ceil(dt/internal_step)`` equal RK4
    substeps of ``system`` (:func:`linear_system`) with the slot forces ``F0 + rate tau`` and the torque
    ``torque(t)`` at the stage times."""
    A, B, e = system[:3]
    n = max(1, math.ceil(dt / internal_step * (1.0 - 1e-9)))
    h = dt / n
    f = lambda tau, yy: A @ yy + B @ (F0 + rate * tau) + e * torque(t + tau)  # noqa: E731
    for j in range(n):
        tj = j * h
        k1 = f(tj, y)
        k2 = f(tj + 0.5 * h, y + 0.5 * h * k1)
        k3 = f(tj + 0.5 * h, y + 0.5 * h * k2)
        k4 = f(tj + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


class Powertrain(_support.Slave):
    """Rigid powertrain, 6 DOF about its centre of gravity (vehicle axes x forward, y left, z up), on 1-4
    mounts with rubber spring-dampers per axis; a mount's z axis may be an external HydraulicMount
    (outputs mount[k].x, v; inputs its F, F_rate, held F + F_rate*tau over a step). Excitation: torque
    about y, T0 sin(2 pi f t). Outputs the coordinates, their rates and each mount's force on the body."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._y = np.zeros(len(STATE_NAMES))
        self._u = {name: 0.0 for name in INPUTS}
        self._out = None

    _STALE = ("_out",)  # made stale by a parameter change, besides _model

    def _construct(self):
        return linear_system(self._phys, self._par)

    def exit_initialization_mode(self):
        self._build()  # validates; reports and raises if invalid
        self._y[:] = 0.0
        self._initialized = True
        self._out = None

    # ------------------------------------------------------------ inputs / outputs
    def _get_input(self, name):
        return self._u[name]

    def _set_input(self, name, value):
        value = float(value)
        if not math.isfinite(value):
            return _support.refuse_input(self, name, value, self._u[name])
        self._bad_inputs.pop(name, None)
        self._u[name] = value
        self._out = None

    def _forces(self, key="F"):
        return np.array([self._u[f"mount[{k}].{key}"] for k in range(1, N_MAX + 1)])

    def _torque(self, t):
        return torque(self._par, t)

    def _outputs(self):
        out = self._out
        if out is None:
            _, _, _, O, D = self._build()
            out = O @ self._y + D @ self._forces()
            out[list(OUTPUT_DEPENDENCIES).index("torque")] = self._torque(self._t)
            out = self._out = out.tolist()
        return out

    def set_real(self, vrs, values):
        for vr, value in zip(vrs, values):
            setter = self._real_setters.get(vr)
            if setter is None:
                raise TypeError(f"{type(self).__name__}: value reference {vr} is not a settable Real variable")
            setter(value)

    # ------------------------------------------------------------ stepping
    def do_step(self, current_time, step_size):
        """``ceil(dt/internal_step)`` RK4 substeps with the forces held to first order; False
        (fmi2Discard) leaves state, time and outputs unchanged."""
        problem = self._refusal(current_time, step_size)
        if problem is None:
            dt = self._same_step(step_size)
            y = rk4_advance(self._build(), self._torque, self._y.copy(), self._t, dt, self._par["internal_step"],
                            self._forces(), self._forces("F_rate"))
            if not np.all(np.isfinite(y)):
                problem = ("the state would not be finite after the step: check the mount forces (inputs "
                           f"mount[k].F, F_rate) and internal_step = {self._par['internal_step']!r} s")
        if problem is not None:
            return _support.refuse_step(self, current_time, step_size, problem)
        self._y = y
        self._dt, self._out = dt, None
        self._t = current_time + step_size
        return True

    # ------------------------------------------------------------ FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "u": dict(self._u), "t": self._t, "dt": self._dt,
                "initialized": self._initialized, "y": self._y.tolist(),
                "bad": dict(self._bad), "bad_inputs": dict(self._bad_inputs)}

    def _set_fmu_state(self, state):
        self._restore_parameters(state)
        self._u = {name: float(state["u"][name]) for name in INPUTS}
        self._t, self._dt, self._out = state["t"], state["dt"], None
        self._y = np.array(state["y"], dtype=float)
        self._bad, self._bad_inputs = dict(state["bad"]), dict(state["bad_inputs"])
        self._initialized = state["initialized"]


Powertrain = _support.finish(Powertrain, globals(), locals())
