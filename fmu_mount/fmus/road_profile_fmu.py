"""RoadProfile: an ISO 8608 harmonic road profile h(t) as an FMI 2.0 co-simulation slave.

Thin slave: the profile is ``fmu_mount_physics.road.HarmonicRoad`` built from
a ``RoadSpec`` of the parameters, from the copy of ``fmu_mount.physics``
shipped in ``resources/`` (loaded by ``slave_support.load_physics``).
The same spec (class, speed, length, seed, band, waviness) gives the same
profile as the physics generator: bit for bit where the FMU uses the scalar
path, to rounding on the grid path (below).

* No inputs; outputs ``h`` (m) and ``hdot`` (m/s) are the exact harmonic
  sum and its time derivative at the current communication point.
* Cost of a step: while the master keeps its step size, the outputs come
  from ``HarmonicRoad.on_grid(t_b, dt)`` (a ``GridEvaluator``): batches of
  1024 grid points computed at once by one matrix product, each batch
  anchored exactly at its first point, so a step is a list index plus the
  amortised batch (~1 us for the default 1127 harmonics, against ~35 us for
  the scalar sum).  The values equal ``HarmonicRoad.height_and_rate(t_b +
  k dt)`` to that path's own rounding (~1e-13 of the profile's RMS at
  t = 20 s; see the GridEvaluator docstring) and depend only on (t_b, dt,
  k), so a restored state continues bit for bit.  The first 64 points of a
  grid and the start time before the first step use the scalar path.
  Memory: tables of 16 N (64 + 16) bytes (1.44 MB by default, ~1.2 MB more
  while a batch is computed); long profiles get smaller blocks, so that the
  tables stay within 2 MiB (the scalar path when that is too small).
  ``do_step`` with the last step size at the expected time and ``get_real``
  (a dict of getters) do no formatting and no numpy.
* Time bookkeeping: while the master keeps a constant step, the current
  time is ``t_b + k dt`` (never a running sum), so it equals a master's
  ``k * dt`` grid exactly; a new step size starts a new base (a jump in time is refused).
* FMU state covers parameters, the time bookkeeping and any pending bad
  value.
* Bad values (docs/hosts.md): a bad parameter is stored, logged at once and
  makes exitInitializationMode fail (fmi2Fatal, the only failure status
  pythonfmu 0.7.0 has there); doStep returns fmi2Discard, changing nothing,
  for a step size that is not finite and > 0 or a communication point that
  does not follow the last one.
"""
import importlib
import math
import os
import sys
from importlib.util import module_from_spec, spec_from_file_location

from pythonfmu import DefaultExperiment, Fmi2Causality, Real

# slave_support.py of this FMU (a re-run: sys.path[0]), once per module and folder: see its docstring
_here = os.path.abspath(sys.path[0] if globals() is not locals() else os.path.dirname(os.path.abspath(__file__)))
if os.path.dirname(getattr(globals().get("_support"), "__file__", "")) != _here:
    _spec = spec_from_file_location("fmu_mount_slave_support", os.path.join(_here, "slave_support.py"))
    _support = _spec.loader.exec_module(_module := module_from_spec(_spec)) or _module


class RoadProfile(_support.Slave):
    """ISO 8608 road profile as a sum of harmonics h(s) = sum a_k cos(2 pi n_k s + phi_k) at s = speed *
    t, with random phases from the seed (same profile as fmu_mount.physics.road.HarmonicRoad for the same
    parameters). Outputs the exact h and hdot at the current communication point; no inputs."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._now = None  # (h, hdot) at the current time, computed when first read
        self._grid = None  # GridEvaluator of (road, tb, dt), made when first read on a grid
        self._road_mod = importlib.import_module(self._phys.__name__ + ".road")
        self._tb, self._k = 0.0, 0
        # value reference -> zero-argument getter returning a float, for get_real's dispatch
        self._real_getters = {vr: var.getter if var.causality == Fmi2Causality.output
                              else (lambda g=var.getter: float(g()))
                              for vr, var in self.vars.items() if isinstance(var, Real)}

    def _output_getter(self, i):
        return (self._get_h, self._get_hdot)[i]

    _STALE = ("_grid", "_now")  # made stale by a parameter change, besides _model

    def _construct(self):
        """The HarmonicRoad of the current parameters (RoadSpec validates them)."""
        return self._road_mod.HarmonicRoad(self._road_mod.RoadSpec(**self._par))

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time)
        self._tb, self._dt, self._k = self._t, None, 0
        self._grid = None
        self._now = None

    def exit_initialization_mode(self):
        self._build()  # validates; reports and raises if invalid
        self._initialized = True

    # ------------------------------------------------------------ outputs
    def _get_h(self):
        now = self._now
        return (now if now is not None else self._values())[0]

    def _get_hdot(self):
        now = self._now
        return (now if now is not None else self._values())[1]

    def _values(self):
        """(h, hdot) at the current time, kept until the time changes.

        On a grid (after a step): the GridEvaluator of (road, tb, dt) at index k, made again
        whenever one of the three is not the current one (after a new step size, a parameter
        change, setFMUstate); before the first step (and if t were not tb + k dt): the scalar
        path at t.  Both are the harmonic sum at t to rounding.
        """
        if self._dt is None:
            now = self._build().height_and_rate(self._t)
        else:
            grid = self._grid
            if grid is None or grid.road is not self._model or grid.t_base != self._tb or grid.dt != self._dt:
                grid = self._grid = self._build().on_grid(self._tb, self._dt)
            if grid.t_base + self._k * grid.dt == self._t:  # grid.time(k), inlined
                now = grid.height_and_rate(self._k)
            else:
                now = self._model.height_and_rate(self._t)
        if not (math.isfinite(now[0]) and math.isfinite(now[1])):  # no NaN with OK: fmi2Fatal instead
            message = (f"{type(self).__name__} ({self.instance_name}): the outputs are not finite at t = {self._t!r} s "
                       f"(h, hdot = {now[0]!r}, {now[1]!r}): check the parameters")
            self._fatal(message)
            raise ValueError(message)
        self._now = now
        return now

    def get_real(self, vrs):
        """Values of the Real variables ``vrs`` (floats): a dict of getters, no type checks."""
        getters = self._real_getters
        values = []
        try:
            for vr in vrs:  # a plain loop: cheaper than a list comprehension's function call
                values.append(getters[vr]())
            return values
        except KeyError:
            bad = [vr for vr in vrs if vr not in getters]
            if not bad:
                raise
            message = (f"{type(self).__name__} ({self.instance_name}): getReal: value reference {bad[0]!r} is not "
                       "a Real variable of this model")
            self._fatal(message)
            raise TypeError(message) from None

    # ------------------------------------------------------------ stepping
    def do_step(self, current_time, step_size):
        """One communication step; False (fmi2Discard) leaves the time unchanged.

        Hot path: the step size of the last step and exactly the expected time (what
        ``_checked_step`` would accept and continue on the same grid, with nothing to check):
        k + 1, t = tb + k dt; the outputs are computed when read.
        """
        if step_size == self._dt and current_time == self._t and self._initialized:
            k = self._k = self._k + 1
            self._t = self._tb + k * step_size
            self._now = None
            return True
        return self._checked_step(current_time, step_size)

    def _checked_step(self, current_time, step_size):
        if not self._initialized:
            problem = "the instance is not initialised (call exitInitializationMode first)"
        else:
            problem = _support.step_problem(self._t, current_time, step_size)
        if problem is not None:
            return _support.refuse_step(self, current_time, step_size, problem, "the time stays")
        dt = self._dt
        if (dt is not None and abs(step_size - dt) <= _support.SAME_STEP * dt
                and abs(current_time - (self._tb + self._k * dt)) <= _support.SAME_STEP * max(abs(current_time), dt)):
            self._k += 1
        else:  # first step, new step size (or a point off the grid within the tolerance): new base
            self._tb, self._dt, self._k = float(current_time), float(step_size), 1
        self._t = self._tb + self._k * self._dt
        self._now = None
        return True

    # ------------------------------------------------------------ FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "t": self._t, "tb": self._tb, "dt": self._dt, "k": self._k,
                "initialized": self._initialized, "bad": dict(self._bad)}

    def _set_fmu_state(self, state):
        self._restore_parameters(state)
        self._t, self._tb, self._dt, self._k = state["t"], state["tb"], state["dt"], state["k"]
        self._bad = dict(state["bad"])
        self._initialized = state["initialized"]
        self._now = None  # the grid is kept if (road, tb, dt) are the same: see _values


RoadProfile = _support.finish(RoadProfile, globals(), locals())
