"""QuarterCar: engine, body and wheel (Lin 2023 eq. 23) as an FMI 2.0 co-simulation slave.

Thin slave: variables and stepping only; the equations are
``fmu_mount_physics.quarter_car.QuarterCar`` from the copy of
``fmu_mount.physics`` shipped in ``resources/`` (loaded by
``slave_support.load_physics``).

* Inputs ``F`` (mount force, N, tension positive), ``F_rate`` (its rate,
  N/s), ``h`` (road height, m), ``hdot`` (its rate, m/s) and ``F_exc``
  (engine force, N).  Over a communication step the force and the road
  follow the first-order hold ``F_k + F_rate_k tau`` and ``h_k + hdot_k
  tau`` (``QuarterCarStepper``); with ``F_rate`` and ``hdot`` left at 0 this
  is the zero-order hold.  ``F_exc`` is held constant.
* ``x``, ``v`` (the mount's inputs, x_e - y_c and v_e - v_c) and the
  positions and velocities depend on the state only: no direct feedthrough,
  so the loop with the mount has no algebraic loop.  The accelerations have
  direct feedthrough from the force and road inputs.
* Stepping: ``QuarterCar.stepper(internal_step)`` of the physics (RK4
  substeps; one cached matrix-vector product per step in equilibrium
  coordinates, equal to stepping to rounding).
* FMU state covers parameters, inputs, time, the ODE state and any pending
  bad value.
* Bad values (docs/hosts.md): a bad parameter is stored, logged at once and
  makes exitInitializationMode fail (fmi2Fatal, the only failure status
  pythonfmu 0.7.0 has there); a non-finite input is refused (the last
  finite value is kept, logged) and the next doStep returns fmi2Discard
  until a finite value is set; doStep also returns fmi2Discard, changing
  nothing, for a step size that is not finite and > 0, a communication
  point that does not follow the last one, or a non-finite result.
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


class QuarterCar(_support.Slave):
    """Quarter car carrying the engine on one mount (Lin 2023 eq. 23): engine x_e, body y_c, wheel z_w,
    upward positive. Inputs F (mount force, tension positive) with its rate F_rate, road h with its rate
    hdot, and engine force F_exc; over a step F and h follow the first-order hold F + F_rate*tau, h +
    hdot*tau (rates 0: zero-order hold) and F_exc is held. Outputs x = x_e - y_c and v = v_e - v_c feed
    the mount and depend on the state only; accelerations have direct feedthrough."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._qc = importlib.import_module(self._phys.__name__ + ".quarter_car")
        if self._output_names != self._qc.CAR_OUTPUT_NAMES:
            raise RuntimeError(f"{type(self).__name__}: the physics' outputs {self._qc.CAR_OUTPUT_NAMES} are not "
                               f"this slave's {self._output_names}")
        # z = [state, F, h, hdot, F_exc, F_rate, 1] (QuarterCar.MATRIX_VECTOR_NAMES): what the physics'
        # output and step matrices act on; the state part is the initial state until initialisation
        names = self._qc.QuarterCar.MATRIX_VECTOR_NAMES
        self._zi = {name: names.index(name) for name in self._input_units}
        self._z = np.zeros(len(names))
        self._z[-1] = 1.0
        self._z_spare = self._z.copy()  # the buffer the next step writes (inputs kept equal in both)
        self._head, self._spare_head = self._z[:6], self._z_spare[:6]  # their state parts (views)
        self._out = None  # outputs (table order) for the current z, None when stale
        self._O = None  # output matrix over z
        self._fast = None  # (dt, same-step tolerance, time tolerance, step matrix) of the hot path
        self._input_slots = {self._vr[name]: i for name, i in self._zi.items()}  # vr -> index in z

    _STALE = ("_fast", "_out")  # made stale by a parameter change, besides _model

    def _construct(self):
        phys = self._phys
        params = phys.QuarterCarParameters(**{n: self._par[n] for n in phys.QuarterCarParameters.SPECS})
        car = self._qc.QuarterCar(params)
        stepper = car.stepper(self._par["internal_step"])
        self._O = car.output_matrix()  # outputs over z
        return car, stepper

    def exit_initialization_mode(self):
        car, _ = self._build()  # validates; reports and raises if invalid
        self._z[:6] = self._z_spare[:6] = car.initial_state()
        self._initialized = True
        self._out = None

    # ------------------------------------------------------------ inputs / outputs
    @property
    def _u(self):
        """The inputs by name (from z, where they live)."""
        return {name: float(self._z[i]) for name, i in self._zi.items()}

    def _get_input(self, name):
        return float(self._z[self._zi[name]])

    def _set_input(self, name, value):
        value = float(value)
        if not math.isfinite(value):
            return _support.refuse_input(self, name, value, self._u[name])
        if self._bad_inputs:
            self._bad_inputs.pop(name, None)
        i = self._zi[name]
        self._z[i] = self._z_spare[i] = value
        self._out = None

    def _outputs(self):
        """The outputs (table order) now, computed once per change."""
        out = self._out
        if out is None:
            if self._model is None:
                self._build()  # and its output matrix
            out = _support.finite_outputs(self, self._O.dot(self._z).tolist())
            self._out = out
        return out

    # set_real, get_real and do_step are the hot path: they keep pythonfmu's references themselves (see
    # slave_support.keep_on_raise) rather than through a wrapper: one Python call less per FMI call
    HOT_CALLS = ("set_real", "do_step")  # and the base class's get_real

    def set_real(self, vrs, values):
        try:
            slots, z, zs = self._input_slots, self._z, self._z_spare
            for vr, value in zip(vrs, values):
                i = slots.get(vr)
                if i is not None and not self._bad_inputs:
                    value = float(value)
                    if value - value == 0.0:  # finite: the input's setter, inline
                        z[i] = zs[i] = value
                        continue
                setter = self._real_setters.get(vr)
                if setter is None:
                    raise TypeError(f"{type(self).__name__}: value reference {vr} is not a settable Real variable "
                                    "(an input or a parameter)")
                setter(value)
            self._out = None
        except BaseException as error:
            raise _support.kept(self, error)


    # ------------------------------------------------------------ stepping
    def do_step(self, current_time, step_size):
        """One communication step; False (fmi2Discard) leaves state, time and outputs unchanged.

        The hot path (start = equilibrium, the step size of the last step, the expected time, finite
        inputs): the state part of ``z`` becomes ``G z`` with ``G`` the physics' composed RK4 step
        matrix over the first-order-hold inputs (:meth:`QuarterCarStepper.step_matrix`: the same
        scheme as substep by substep, to rounding), and the outputs ``O z``
        (:meth:`QuarterCar.output_matrix`), whose finiteness covers the state (every state is an
        output).  Anything else takes :meth:`_checked_step`.
        """
        try:
            fast = self._fast
            if (fast is not None and abs(step_size - fast[0]) <= fast[1]
                    and abs(current_time - self._t) <= fast[2] and not self._bad_inputs):
                z, z_new = self._z, self._z_spare
                fast[3].dot(z, out=self._spare_head)  # ndarray.dot: about half the call overhead of @ here
                out = self._O.dot(z_new).tolist()
                if math.isfinite(sum(out)):
                    self._z, self._z_spare = z_new, z
                    self._head, self._spare_head = self._spare_head, self._head
                    self._out = out
                    self._t = current_time + step_size
                    return True
            return self._checked_step(current_time, step_size)
        except BaseException as error:
            raise _support.kept(self, error)

    def _checked_step(self, current_time, step_size):
        """Any step the hot path does not take: checked first; the step matrix from the equilibrium (as the
        hot path, bit for bit), the substeps of the stepper from the unloaded springs."""
        problem = self._refusal(current_time, step_size)
        if problem is None:
            car, stepper = self._build()
            u = self._u
            dt = self._same_step(step_size)
            z_new = self._z.copy()
            if car.params.start == "equilibrium":  # as the hot path, so that both give the same bits
                z_new[:6] = stepper.step_matrix(dt).dot(self._z)
            else:
                z_new[:6] = stepper.advance(self._z[:6], np.array([u["F"], u["h"], u["hdot"], u["F_exc"]]),
                                            np.array([u["F_rate"], u["hdot"], 0.0, 0.0]), dt)
            # a NaN or inf anywhere makes the sum non-finite; every state is an output
            out = self._O.dot(z_new).tolist()
            if not math.isfinite(sum(out)):
                problem = (f"the state or the outputs would not be finite after the step (inputs {u}): check "
                           f"the inputs and internal_step = {self._par['internal_step']!r} s")
        if problem is not None:
            return _support.refuse_step(self, current_time, step_size, problem)
        self._z[:6] = self._z_spare[:6] = z_new[:6]
        self._dt, self._out = dt, out
        self._t = current_time + step_size
        if car.params.start == "equilibrium":  # the hot path for the next steps of this size
            self._fast = (dt, _support.SAME_STEP * dt, _support.TIME_TOLERANCE * dt, stepper.step_matrix(dt))
        return True

    # ------------------------------------------------------------ FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "u": dict(self._u), "t": self._t, "dt": self._dt,
                "initialized": self._initialized,
                "y": self._z[:6].tolist() if self._initialized else None,
                "bad": dict(self._bad), "bad_inputs": dict(self._bad_inputs)}

    def _set_fmu_state(self, state):
        self._restore_parameters(state)
        self._t, self._dt = state["t"], state["dt"]
        self._fast = self._out = None
        for name in self._zi:
            self._z[self._zi[name]] = self._z_spare[self._zi[name]] = float(state["u"][name])
        if state["y"] is not None:
            self._z[:6] = self._z_spare[:6] = state["y"]
        else:
            self._z[:6] = self._z_spare[:6] = 0.0  # the initial state (zeros in both start modes)
        self._bad, self._bad_inputs = dict(state["bad"]), dict(state["bad_inputs"])
        self._initialized = state["initialized"]


QuarterCar = _support.finish(QuarterCar, globals(), locals())
