"""HydraulicMount: the n-channel hydraulic engine mount as an FMI 2.0 co-simulation slave.

Thin slave: it declares variables and steps; every equation comes from the
copy of ``fmu_mount.physics`` shipped in this FMU's ``resources/`` as the
package ``fmu_mount_physics`` (imported from there under a per-FMU module
name, so no installed fmu_mount, and no other FMU's copy, is ever used).

Conventions (see docs/fmus.md):

* Inputs ``x`` (m) and ``v`` (m/s).  Over a communication step
  ``[t_k, t_k + dt]`` the displacement follows the first-order hold
  ``x(t_k + tau) = x_k + v_k tau`` (``MountStepper.advance``).
* Direct feedthrough: ``F`` and ``p1`` are computed when read, from the
  current state and the current displacement and rate, so a value read after
  the master sets new inputs reflects them.
* Outputs after a step: the internal displacement becomes the held
  ``x_k + v_k dt`` (the hold's value at the new time) and stays so until the
  master sets ``x`` again; the input variable ``x`` itself is never changed
  by the FMU (reading it returns the value the master set).
* FMU state (get/set/serialize) covers parameters, inputs, the held
  displacement, time, the full ODE state and any pending bad value, so a
  restored run repeats bit for bit.
* Validity (``fmu_mount.physics.validity``): the outputs ``Re_channel_max`` (from the state) and
  ``p1_min`` (the initial p1, then the lowest p1 at the communication points); at each communication
  point, a warning (fmi2Warning, category logStatusWarning) is logged once per instance per cause when
  p1_min falls below ``p_vapour - p_atm`` with the cavitation limit off, or a channel's Reynolds number
  exceeds 2300 with a laminar resistance law and no quadratic loss.  The status stays fmi2OK.  p1_min
  and the causes already warned are part of the FMU state.
* Bad values (see docs/hosts.md for the status each one yields): a setter
  never raises for a bad value.  A bad parameter (non-finite, out of range,
  unknown choice, n_channels outside 1..4) is stored, logged at once with
  fmi2Error severity (name, value, allowed range) and makes
  exitInitializationMode fail; pythonfmu 0.7.0 can report that only as
  fmi2Fatal.  A non-finite input is refused (the last finite value is
  kept and logged) and the next doStep returns fmi2Discard until a finite
  value is set.  doStep also returns fmi2Discard, leaving state, time and
  outputs untouched, for a step size that is not finite and > 0, a
  communication point that does not follow the last one, or a step whose
  result would not be finite.
"""
import importlib
import math
import os
import sys
from importlib.util import module_from_spec, spec_from_file_location

import numpy as np
from pythonfmu import DefaultExperiment
from pythonfmu.enums import Fmi2Status

# slave_support.py of this FMU (a re-run: sys.path[0]), once per module and folder: see its docstring
_here = os.path.abspath(sys.path[0] if globals() is not locals() else os.path.dirname(os.path.abspath(__file__)))
if os.path.dirname(getattr(globals().get("_support"), "__file__", "")) != _here:
    _spec = spec_from_file_location("fmu_mount_slave_support", os.path.join(_here, "slave_support.py"))
    _support = _spec.loader.exec_module(_module := module_from_spec(_spec)) or _module

N_MAX = _support.table.MOUNT_N_MAX  # channels


class HydraulicMount(_support.Slave):
    """Hydraulic engine mount with 1-4 parallel inertia channels and an optional decoupler (Lin 2023).
    Inputs x (top minus base, m) and v (m/s); over a step x follows the first-order hold x(t_k + tau) =
    x_k + v_k tau. F (transmitted force, tension positive) and p1 have direct feedthrough from x and v;
    after a step, outputs use the held x_k + v_k dt until the master sets x again. Re_channel_max and
    p1_min say where the run leaves the model's validity (a warning is logged once per cause)."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        phys = self._phys
        flat = importlib.import_module(phys.__name__ + ".flat")  # the flat parameter names
        self._validity = importlib.import_module(phys.__name__ + ".validity")
        if flat.N_MAX != N_MAX:
            raise RuntimeError(f"{type(self).__name__}: the physics allows {flat.N_MAX} channels, this slave {N_MAX}")
        # the outputs in table order: the physics' output matrix rows (F, F_rate, p1, p2, the channel flows,
        # q_d, V_d), then Re_channel_max and p1_min
        rows_out = list(self._output_names)
        if rows_out[-2:] != ["Re_channel_max", "p1_min"] or len(rows_out) != 8 + N_MAX:
            raise RuntimeError(f"{type(self).__name__}: the variable table's outputs {rows_out} are not the slave's")
        self.x = 0.0  # the inputs
        self.v = 0.0
        self._x_now = 0.0  # displacement used by the outputs: x, or the held x + v dt after a step
        self._z = None  # after initialisation: [state, x_now, v]
        self._z_spare = None  # the buffer the next step writes
        self._out = None  # the outputs for the current z (see _outputs), None when they must be recomputed
        self._O = None  # output matrix over z, rows as _outputs
        self._output_vector = None  # z -> outputs when they are not linear (the cavitation limit)
        self._fast = None  # (dt, same-step tolerance, time tolerance, step matrix) of the hot path
        self._p1_min = None  # after initialisation: the lowest p1 so far (Pa)
        self._warned = set()  # the validity causes already warned about (physics.validity's P1_CAUSE ...)
        self._input_slots = {self._vr["x"]: -2, self._vr["v"]: -1}  # vr -> index of the input in z

    _STALE = ("_fast", "_out")  # made stale by a parameter change, besides _model

    def _construct(self):
        phys = self._phys
        phys.check_choice("initial_state", self._par["initial_state"], ("zero", "equilibrium"))
        mount = phys.mount_from_flat(self._par, n_max=N_MAX)  # validates every value
        stepper = mount.stepper(self._par["internal_step"])
        # the physics' output matrix in the FMU's fixed rows: channels beyond n are 0
        O, n = mount.output_matrix(), mount.n_channels
        self._O = np.zeros((6 + N_MAX, O.shape[1]))
        self._O[:4 + n], self._O[4 + N_MAX:] = O[:4 + n], O[4 + n:]
        self._output_vector = None if mount.outputs_are_linear else self._fixed_rows(mount)
        # sum |z_k| below this keeps every output below 1e300 (|out_j| <= sum_k |O_jk| |z_k|)
        self._z_limit = 1e300 / max(1.0, float(np.abs(O).sum(axis=1).max()))
        self._limits = self._validity.validity_limits(mount)
        self._g_p1 = None  # (dt, the step matrix with the p1 row) of _step_with_p1
        self._set_watches()
        return mount, stepper

    # ------------------------------------------------------------ validity (physics.validity)
    def _set_watches(self):
        """The limits still to watch: p1 below ``_p1_watch`` (-inf once warned or with the cavitation limit),
        Re above ``_re_watch`` (inf once warned or with turbulence modelled)."""
        v, lim = self._validity, self._limits
        self._p1_watch = -math.inf if v.P1_CAUSE in self._warned else lim.p1
        self._re_watch = math.inf if v.REYNOLDS_CAUSE in self._warned else lim.reynolds

    def _reynolds(self, values):
        """Re_channel_max from ``values`` whose entries 1..n are the channel flows (the state, or the
        outputs from index 3 on)."""
        return max(f * abs(values[1 + i]) for i, f in enumerate(self._limits.reynolds_per_flow))

    def _observe(self, y, p1, t):
        """At the accepted communication point ``t`` with state ``y`` (a list) and upper-chamber pressure
        ``p1``: the running minimum of p1, and a warning once per cause when the run leaves the validity."""
        if p1 < self._p1_min:
            self._p1_min = p1
        if self._p1_min < self._p1_watch:
            self._warn(self._validity.P1_CAUSE, t, self._validity.p1_problem(self._p1_min, self._p1_watch))
        if self._re_watch < math.inf:
            re = self._reynolds(y)
            if re > self._re_watch:
                self._warn(self._validity.REYNOLDS_CAUSE, t, self._validity.reynolds_problem(re, self._re_watch))

    def _warn(self, cause, t, text):
        self._warned.add(cause)
        self._set_watches()
        self.log(f"{type(self).__name__} ({self.instance_name}): at t = {t:.10g} s the run leaves the model's "
                 f"validity: {text}; logged once per instance", Fmi2Status.warning)

    @staticmethod
    def _fixed_rows(mount):
        """z -> the outputs in the FMU's fixed rows (channels beyond n_channels are 0)."""
        n = mount.n_channels

        def outputs(z):
            o = mount.output_vector(z)
            return np.concatenate([o[:4 + n], np.zeros(N_MAX - n), o[4 + n:]])
        return outputs

    def _initial_state(self, mount):
        if self._par["initial_state"] == "equilibrium":
            return mount.equilibrium_state(self._x_now)
        return np.zeros(mount.n_states)

    def _state(self):
        """(mount, state) now; before initialisation the initial state for the current x."""
        mount, _ = self._build()
        if self._initialized:
            return mount, self._z[:mount.n_states]
        return mount, self._initial_state(mount)

    def exit_initialization_mode(self):
        mount, _ = self._build()  # validates; reports and raises if invalid
        self._set_state(self._initial_state(mount))
        self._initialized = True
        self._p1_min = self._outputs()[2]
        self._warned = set()
        self._set_watches()

    def _set_state(self, y):
        """The state buffer z = [y, x_now, v] (what the output and step matrices act on)."""
        self._z = np.concatenate([np.asarray(y, dtype=float), [self._x_now, self.v]])
        self._z_spare = np.empty_like(self._z)
        n = self._z.size - 2
        # the state parts and the slot after them (views): a step of the hot path writes the state and p1
        self._head, self._spare_head = self._z[:n + 1], self._z_spare[:n + 1]
        self._out = None

    # ------------------------------------------------------------ inputs
    def _get_input(self, name):
        return getattr(self, name)

    def _set_input(self, name, value):
        value = float(value)
        if not math.isfinite(value):
            return _support.refuse_input(self, name, value, getattr(self, name))
        if self._bad_inputs:
            self._bad_inputs.pop(name, None)
        setattr(self, name, value)
        if name == "x":
            self._x_now = value
        if self._z is not None:
            self._z[-2 if name == "x" else -1] = value
        self._out = None

    # ------------------------------------------------------------ outputs
    def _outputs(self):
        """[F, F_rate, p1, p2, q_channel[1..N_MAX], q_d, V_d, Re_channel_max, p1_min] now, computed once per
        change (before initialisation p1_min is the initial p1)."""
        out = self._out
        if out is None:
            if self._initialized:  # then the model is built (and its matrices with it)
                z = self._z
            else:
                mount, y = self._state()
                z = np.concatenate([y, [self._x_now, self.v]])
            if self._output_vector is None:  # the outputs are linear: the output matrix
                out = self._O.dot(z).tolist()
            else:  # the cavitation limit: the physics' outputs, in the FMU's fixed rows
                out = self._output_vector(z).tolist()
            out.append(self._reynolds(out[3:]))
            out.append(out[2] if self._p1_min is None else self._p1_min)
            out = self._out = _support.finite_outputs(self, out)
        return out

    # set_real, get_real and do_step are the hot path: they keep pythonfmu's references themselves (see
    # slave_support.keep_on_raise) rather than through a wrapper: one Python call less per FMI call
    HOT_CALLS = ("set_real", "do_step")  # and the base class's get_real

    def set_real(self, vrs, values):
        try:
            setters, z = self._real_setters, self._z
            for vr, value in zip(vrs, values):
                i = self._input_slots.get(vr)
                if i is not None and not self._bad_inputs and z is not None:
                    value = float(value)
                    if value - value == 0.0:  # finite: _set_input, inline
                        if i == -2:
                            self.x = self._x_now = value
                        else:
                            self.v = value
                        z[i] = value
                        self._out = None
                        continue
                setter = setters.get(vr)
                if setter is None:
                    raise TypeError(f"{type(self).__name__}: value reference {vr} is not a settable Real variable "
                                    "(an input or a parameter)")
                setter(value)
        except BaseException as error:
            raise _support.kept(self, error)

    # ------------------------------------------------------------ stepping
    def do_step(self, current_time, step_size):
        """One communication step; False (fmi2Discard) leaves state, time and outputs unchanged.

        The hot path (a linear mode, the step size of the last step, the expected time, finite inputs):
        ``z = [y, x, v]`` becomes ``[G z, x + v dt, v]`` with ``G`` the physics' composed RK4 step
        matrix (:meth:`MountStepper.step_matrix`: the same scheme as substep by substep, to rounding);
        the outputs ``O z`` (:meth:`HydraulicMount.output_matrix`) are computed when read, but p1 at the new
        point (for p1_min) comes with the step: ``G`` has one more row, ``O_p1 [G; x + v dt; v]``.  The step is
        refused unless ``sum |z_k|`` stays below ``1e300 / max_j sum_k |O_jk|``, which keeps the state
        finite and every output below 1e300.  Anything else takes :meth:`_checked_step`.
        """
        try:
            fast = self._fast
            if (fast is not None and abs(step_size - fast[0]) <= fast[1]
                    and abs(current_time - self._t) <= fast[2] and not self._bad_inputs):
                dt, G, z, z_new = fast[0], fast[3], self._z, self._z_spare
                v = self.v
                x_now = self._x_now + v * dt
                n = z.size - 2
                # G's last row gives p1 at the new point, written where x_now goes next
                G.dot(z, out=self._spare_head)  # ndarray.dot: about half the call overhead of @ here
                y = z_new.tolist()
                # the outputs are computed when read (the master usually sets x and v first); a
                # NaN, an inf or a size that could overflow an output makes the sum fail the test
                if sum(map(abs, y[:n])) + abs(x_now) + abs(v) <= self._z_limit:
                    z_new[n] = x_now
                    z_new[n + 1] = v
                    self._z, self._z_spare = z_new, z
                    self._head, self._spare_head = self._spare_head, self._head
                    self._x_now, self._out = x_now, None
                    self._t = current_time + step_size
                    self._observe(y, y[n], self._t)
                    return True
            return self._checked_step(current_time, step_size)
        except BaseException as error:
            raise _support.kept(self, error)

    def _checked_step(self, current_time, step_size):
        """A step off the hot path: refused if :func:`slave_support.step_refusal` or the size of the result
        says so; the step matrix for a linear mount (the same bits as the hot path), else the stepper."""
        problem = self._refusal(current_time, step_size)
        if problem is None:
            mount, stepper = self._build()
            dt = self._same_step(step_size)
            n = mount.n_states
            # first-order hold: the displacement at the new communication point
            x_now = self._x_now + self.v * dt
            if mount.is_linear:  # as the hot path, so that both give the same bits
                w = self._step_with_p1(stepper, dt).dot(self._z)
                y, p1 = w[:n], float(w[n])
            else:
                y = stepper.advance(self._z[:n], self._x_now, self.v, dt)
                p1 = float(mount.pressures(y, x_now)[0])
            z_new = np.concatenate([y, [x_now, self.v]])
            out = None  # computed when read
            # as the hot path: a NaN, an inf or a size that could overflow an output fails the test
            if not sum(map(abs, z_new.tolist())) <= self._z_limit:
                problem = (f"the state or the outputs would not be finite after the step (inputs x = "
                           f"{self._x_now!r} m, v = {self.v!r} m/s): check the inputs and internal_step = "
                           f"{self._par['internal_step']!r} s")
        if problem is not None:
            return _support.refuse_step(self, current_time, step_size, problem)
        self._z[:] = z_new
        self._x_now, self._dt, self._out = x_now, dt, out
        self._t = current_time + step_size
        self._observe(y.tolist(), p1, self._t)
        if mount.is_linear:  # the hot path for the next steps of this size
            self._fast = (dt, _support.SAME_STEP * dt, _support.TIME_TOLERANCE * dt, self._step_with_p1(stepper, dt))
        return True

    def _step_with_p1(self, stepper, dt):
        """The step matrix G of ``z = [y, x, v]`` with one more row: p1 at the new point, O_p1 [G z; x + v dt;
        v] (the hot path's p1 for p1_min; linear models only, whose p1 is a row of the output matrix)."""
        cached = self._g_p1
        if cached is None or cached[0] != dt:
            G = stepper.step_matrix(dt)
            n = G.shape[0]
            O_p1 = self._O[2]
            row = O_p1[:n] @ G
            row[n] += O_p1[n]
            row[n + 1] += O_p1[n] * dt + O_p1[n + 1]
            cached = self._g_p1 = (dt, np.vstack([G, row]))
        return cached[1]

    # ------------------------------------------------------------ FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "x": self.x, "v": self.v, "x_now": self._x_now, "t": self._t,
                "dt": self._dt,
                "initialized": self._initialized,
                "y": None if self._z is None else self._z[:-2].tolist(),
                "bad": dict(self._bad), "bad_inputs": dict(self._bad_inputs),
                "p1_min": self._p1_min, "warned": sorted(self._warned)}

    def _state_problem(self, state):
        """What is wrong with the validity part of an FMU state (p1_min, warned), or None."""
        p1_min, warned, causes = state["p1_min"], state["warned"], (self._validity.P1_CAUSE,
                                                                   self._validity.REYNOLDS_CAUSE)
        if not (p1_min is None or (isinstance(p1_min, float) and math.isfinite(p1_min))):
            return f"p1_min = {p1_min!r} is not a finite number (Pa)"
        if not (isinstance(warned, list) and all(c in causes for c in warned)):
            return f"warned = {warned!r} is not a list of the causes {list(causes)}"
        return None

    def _set_fmu_state(self, state):
        self._restore_parameters(state)
        self._initialized = False
        self.x, self.v, self._x_now, self._t = state["x"], state["v"], state["x_now"], state["t"]
        self._dt = state["dt"]
        self._fast = None
        self._bad, self._bad_inputs = dict(state["bad"]), dict(state["bad_inputs"])
        self._p1_min, self._warned = state["p1_min"], set(state["warned"])
        self._initialized = state["initialized"]
        if state["y"] is None:
            self._z = self._z_spare = self._out = None
        else:
            self._set_state(state["y"])
        if self._initialized:
            self._build()
            self._set_watches()


HydraulicMount = _support.finish(HydraulicMount, globals(), locals())
