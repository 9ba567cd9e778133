"""What the pythonfmu slaves share: the base class :class:`Slave` (loading the physics, registering the
variables of the model's table, parameter changes, FMU-state checks), bad-value messages, time checks,
and the pythonfmu 0.7.0 workarounds.

Shipped in every FMU's ``resources/`` beside the slave script (``fmu_mount.build``) and loaded by each
script from its own folder by location, once per script module (the few lines at the top of each
script; not registered in ``sys.modules``), like the physics package: no installed ``fmu_mount`` and no
other FMU's copy is ever used.  It imports nothing from ``fmu_mount``.

What pythonfmu 0.7.0 requires of a slave script (its ``findClass`` in ``PySlaveInstance.cpp``, and its
builder's ``get_model_class``), and so what each script keeps:

* the script is imported by its file stem, then run again at every ``fmi2Instantiate`` with the module's
  dict as globals and a fresh dict as locals; the class used is the one, among the classes left in those
  locals, whose MRO reaches ``Fmi2Slave`` deepest, taken from the module by that name.  So each script
  loads this file itself (no import of a shared name: the first FMU's copy would serve every other), once
  per module and FMU folder: from the script's folder at the import, from ``sys.path[0]`` on a re-run
  (pythonfmu has just put this FMU's resources there; ``__file__`` is the module's, which may be another
  FMU's of the same stem, even one built by another fmu-mount version).  Another FMU's support is loaded
  as a local of the re-run only, so the module's own (which its class's methods use) is never replaced;
  and the class body refers to no support name (``HOT_CALLS`` is a plain tuple), because a class body
  sees the module's globals, not the re-run's locals.  Each script ends with :func:`finish`
  (:func:`settle_rerun` on a re-run: pythonfmu gets the module's class, the documented module-cache
  defect of pythonfmu 0.7.0: a second FMU of the same stem runs the first one's class on its own
  resources; the re-run of either version's script in the other's module raises nothing, where a raise
  crashes the host in pythonfmu's C++).  A slave derives from :class:`Slave`: the MRO rule finds it
  (0.7.0's binary has no regex on the source, whatever older pythonfmu docs say);
* no ``from __future__`` import (pythonfmu may prepend code to the script);
* ``description`` and ``default_experiment`` as class attributes (pythonfmu's ``to_xml``).
"""
import ctypes
import hashlib
import importlib.util
import json
import math
import os
import sys

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu import __version__ as PYTHONFMU_VERSION
from pythonfmu.enums import Fmi2Status

PHYSICS_PACKAGE = "fmu_mount_physics"
# the start values the builder writes for a design variant, in resources/ (fmu_mount.fmus says the same)
START_VALUES_FILE = "start_values.json"
# A communication point is "the expected one" (the start time, or the last point plus the last step)
# within TIME_TOLERANCE of the step size plus 1e-12 of |t| (a master's k*dt grid and a running sum
# differ by a few ulps); anything else is a jump and is refused.
TIME_TOLERANCE = 1e-6
# A step within this relative distance of the previous one is the same step: a master's k*dt grid
# gives steps that differ in the last bits ((k+1)*dt - k*dt takes ~10 values over 1000 steps in
# fmpy), and reusing the previous value keeps one cached step map for a constant-step run.
SAME_STEP = 1e-9
# References that pin a slave module's dict against pythonfmu 0.7.0's releases at interpreter exit
# (see settle_rerun): far more than the releases measured there.
EXIT_PIN = 10_000



def import_by_path(name: str, path: str, package_dir: str | None = None):
    """Import the module (or package, with ``package_dir``) at ``path`` as ``name``, once per process."""
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(
            name, path, submodule_search_locations=[package_dir] if package_dir else None)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        try:
            spec.loader.exec_module(mod)
        except BaseException:
            del sys.modules[name]
            raise
    return mod


def load_physics(model: str, resources):
    """The physics package shipped in ``resources``, under a name unique to that folder.

    pythonfmu puts ``resources`` on ``sys.path``, but a plain ``import fmu_mount_physics`` would
    be cached process-wide: a second FMU (or a second extraction of this one) would silently run
    the first copy, whose folder may already be deleted.  Loading by location under a name derived
    from the folder keeps each FMU on its own copy.
    """
    if not resources:
        raise RuntimeError(f"{model}: no resources folder given; the physics ships in resources/")
    pkg_dir = os.path.realpath(os.path.join(resources, PHYSICS_PACKAGE))
    init = os.path.join(pkg_dir, "__init__.py")
    if not os.path.isfile(init):
        raise RuntimeError(f"{model}: {init} is missing; the FMU was built without its physics")
    key = PHYSICS_PACKAGE + "_" + hashlib.sha1(
        f"{pkg_dir}:{os.stat(init).st_mtime_ns}".encode()).hexdigest()[:16]
    return import_by_path(key, init, pkg_dir)


def start_overrides(resources, filename):
    """Start values written by the builder for a design variant (``resources/<filename>``)."""
    path = os.path.join(resources, filename) if resources else ""
    if path and os.path.isfile(path):
        with open(path) as f:
            return json.load(f)
    return {}


# ------------------------------------------------------------------ variable metadata
def with_attributes(var, **attrs):
    """Add FMI attributes pythonfmu does not write (unit, min, max) to ``var``'s type element."""
    attrs = {k: v for k, v in attrs.items() if v is not None}
    to_xml = var.to_xml

    def to_xml_with_attributes():
        el = to_xml()
        for k, v in attrs.items():
            el[0].set(k, v if isinstance(v, str) else (str(v) if isinstance(v, int) else f"{v:.16g}"))
        return el

    var.to_xml = to_xml_with_attributes
    return var


# The variable table (variables.py, shipped beside this file): its description helpers are the slaves'.
def _load_table():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "variables.py")
    name = "fmu_mount_variables_" + hashlib.sha1(f"{path}:{os.stat(path).st_mtime_ns}".encode()).hexdigest()[:16]
    return import_by_path(name, path)


table = _load_table()
# the limits of every FMU (variables.py says why): more substeps per step are refused, |time| beyond
# TIME_MAX too
MAX_SUBSTEPS = table.MAX_SUBSTEPS
TIME_MAX = table.TIME_MAX
range_text = table.range_text
describe = table.describe


def register_parameter(self, row, value):
    """Register the fixed parameter of table row ``row`` (variables.Variable) with start ``value``: its
    value in ``self._par``, set through ``self._set_parameter``, checked at once (:func:`note_parameter`)."""
    name = row.name
    self._par[name] = int(value) if row.type == "Integer" else value
    common = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                  description=row.description, getter=lambda: self._par[name],
                  setter=lambda val: self._set_parameter(name, val))
    if row.type == "Real":
        var = with_attributes(Real(name, start=value, **common), unit=row.unit, min=row.minimum, max=row.maximum)
    elif row.type == "Integer":
        var = with_attributes(Integer(name, start=int(value), **common), min=row.minimum, max=row.maximum)
    else:
        var = String(name, start=value, **common)
    self.register_variable(var, nested=False)
    self._note_parameter(name, self._par[name])


def register_io(self, row, getter, setter=None):
    """Register the continuous input (with ``setter``) or output of table row ``row``."""
    causality = Fmi2Causality.input if row.causality == "input" else Fmi2Causality.output
    extra = dict(start=row.start, setter=setter) if row.causality == "input" else {}
    self.register_variable(with_attributes(Real(row.name, causality=causality, variability=Fmi2Variability.continuous,
                                                description=row.description, getter=getter, **extra),
                                           unit=row.unit), nested=False)


def invalid(name, value, error) -> str:
    """'parameter NAME = VALUE UNIT is invalid: allowed is RANGE' from the physics' ParameterError."""
    unit = getattr(error, "unit", "")
    allowed = getattr(error, "allowed", None)
    return (f"parameter '{name}' = {value!r}{' ' + unit if unit and unit != '1' else ''} is invalid: "
            + (f"allowed is {allowed}" if allowed else str(error)))


# ------------------------------------------------------------------ methods every slave uses
def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
    """``Fmi2Slave.log`` with every '%' doubled.

    FMI hosts treat a log message as a printf format (fmpy's logger proxy does) and pythonfmu
    passes no arguments, so a '%s' in a logged value (a string parameter, say) would make the host
    read garbage or crash.
    """
    Fmi2Slave.log(self, str(msg).replace("%", "%%"), status, category)


def fatal(self, message):
    """Report an error before raising (pythonfmu turns the exception into fmi2Fatal).

    pythonfmu 0.7.0 forwards log messages only when the host enabled logging (fmpy's simulate_fmu
    does not by default) and reports the exception itself as "unknown error", so the message also
    goes to stderr.
    """
    self.log(message, Fmi2Status.error)
    print(message, file=sys.stderr, flush=True)


def note_parameter(self, name, value):
    """Check ``value`` on its own (``self._checks[name]``); record a problem in ``self._bad`` and log
    it (no exception: the setter stays OK)."""
    try:
        self._checks[name](value)
    except Exception as e:
        self._bad[name] = invalid(name, value, e)
        self.log(f"{type(self).__name__} ({self.instance_name}): {self._bad[name]}; exitInitializationMode "
                 "will fail unless a valid value is set first", Fmi2Status.error)
    else:
        self._bad.pop(name, None)


def refuse_fixed_parameter(self, name, value):
    """True if ``value`` re-sets parameter ``name`` unchanged after initialisation; raises (after
    reporting it) if it would change it; False before initialisation (the caller stores it)."""
    if not self._initialized:
        return False
    if value == self._par[name]:
        return True  # re-setting the same value changes nothing
    message = (f"{type(self).__name__} ({self.instance_name}): parameter '{name}' is fixed: it cannot be "
               "changed after initialisation")
    fatal(self, message)
    raise RuntimeError(message)


def build_checked(self, attr, construct):
    """``getattr(self, attr)``, constructed by ``construct()`` when None from valid parameters.

    A value that failed its own check (``self._bad``), or a combination the physics rejects
    (its ParameterError names the parameter, value, unit and allowed range), is reported by
    :func:`fatal` and raises: fmi2Fatal in pythonfmu 0.7.0.
    """
    built = getattr(self, attr)
    if built is None:
        problem = "; ".join(self._bad.values())
        if not problem:
            try:
                built = construct()
                setattr(self, attr, built)
            except Exception as e:
                problem = str(e)
        if problem:
            message = f"{type(self).__name__} ({self.instance_name}): invalid parameters: {problem}"
            fatal(self, message)
            raise ValueError(message)
    return built


def get_real_rows(self, vrs):
    """``get_real`` of a slave whose outputs are one list ``self._outputs()`` (cached in
    ``self._out``) indexed by ``self._output_rows`` (vr -> row); other Real variables through their
    getters (``self._real_getters``).  It keeps pythonfmu's references itself (see
    :func:`keep_on_raise`), as a hot method."""
    try:
        try:
            rows = [self._output_rows[vr] for vr in vrs]
        except KeyError:  # not only outputs: each variable's own getter
            getters = self._real_getters
            bad = [vr for vr in vrs if vr not in getters]
            if bad:
                raise TypeError(f"{type(self).__name__}: value reference {bad[0]} is not a Real variable") \
                    from None
            return [getters[vr]() for vr in vrs]
        out = self._out
        if out is None:
            out = self._outputs()
        return [out[i] for i in rows]
    except BaseException as error:
        raise kept(self, error)


get_real_rows.keeps_references = True


def finite_outputs(self, out):
    """``out`` (a list of output values) if every value is finite; else report it (:func:`fatal`) and
    raise: pythonfmu 0.7.0 has no fmi2Error, so a NaN or inf output is fmi2Fatal, never returned with OK."""
    if math.isfinite(sum(out)):
        return out
    message = (f"{type(self).__name__} ({self.instance_name}): the outputs are not finite at t = {self._t!r} s "
               f"({out}): check the parameters and inputs")
    fatal(self, message)
    raise ValueError(message)


def real_dispatch(self):
    """(value reference -> getter, value reference -> setter) of ``self``'s Real variables."""
    getters = {vr: var.getter for vr, var in self.vars.items() if isinstance(var, Real)}
    setters = {vr: var.setter for vr, var in self.vars.items() if isinstance(var, Real) and var.setter is not None}
    return getters, setters


# ------------------------------------------------------------------ states and steps
def state_from_bytes(data):
    """JSON state from bytes; a marker instead of an exception for bytes that are not a state
    (an exception in this static call could not be compensated like the others)."""
    try:
        state = json.loads(bytes(data).decode("utf-8"))
    except Exception as e:
        return {"invalid": f"the bytes are not a serialized FMU state of this FMU ({e})"}
    return state if isinstance(state, dict) else {"invalid": "the bytes are not a serialized FMU state"}


def check_state(self, state):
    """Raise (after reporting it) unless ``state`` has the keys of ``self._get_fmu_state()`` (a state
    of this FMU, as :func:`state_from_bytes` or a host gave it) and ``self._state_problem(state)`` finds
    nothing wrong in it."""
    if "invalid" in state or set(state) != set(self._get_fmu_state()):
        problem = state.get("invalid", "not an FMU state of this FMU")
    else:
        problem = self._state_problem(state)
    if problem:
        message = f"{type(self).__name__} ({self.instance_name}): setFMUstate: {problem}"
        fatal(self, message)
        raise ValueError(message)


def checked_start_time(self, value):
    """The start time of setup_experiment as a float.  One beyond |t| <= :data:`TIME_MAX` is a bad value
    (``self._bad["startTime"]``, logged): exitInitializationMode then fails, like a bad parameter, and the
    model (``self._model``) is built again, checked."""
    t = float(value)
    if abs(t) <= TIME_MAX:
        self._bad.pop("startTime", None)
        return t
    self._bad["startTime"] = (f"start time {t!r} s is invalid: allowed is a finite number with |startTime| <= "
                              f"{TIME_MAX:g} s")
    self.log(f"{type(self).__name__} ({self.instance_name}): setupExperiment: {self._bad['startTime']}; "
             "exitInitializationMode will fail", Fmi2Status.error)
    self._model = None
    return 0.0


def step_problem(t_expected, current_time, step_size):
    """Why a doStep(current_time, step_size) expected at ``t_expected`` must be refused, or None."""
    if not (math.isfinite(step_size) and step_size > 0.0):
        return f"communication step size {step_size!r} s is invalid: allowed is a finite number > 0 s"
    if not math.isfinite(current_time):
        return f"currentCommunicationPoint {current_time!r} s is not finite"
    if not abs(t_expected + step_size) <= TIME_MAX:
        return f"the step would end at {t_expected + step_size!r} s, beyond |time| <= {TIME_MAX:g} s"
    tol = TIME_TOLERANCE * step_size + 1e-12 * abs(t_expected)
    if not abs(current_time - t_expected) <= tol:
        return (f"currentCommunicationPoint {current_time!r} s does not follow the last communication point: "
                f"expected {t_expected!r} s (the start time, or the last point plus the last step size; "
                f"tolerance {tol:.3g} s)")
    return None


def step_refusal(self, current_time, step_size):
    """Why a doStep of a slave with an internal fixed step (``self._par["internal_step"]``) must be
    refused, or None: not initialised, a bad step or time (:func:`step_problem`), a pending bad input
    (``self._bad_inputs``), or more than :data:`MAX_SUBSTEPS` substeps."""
    if not self._initialized:
        return "the instance is not initialised (call exitInitializationMode first)"
    problem = step_problem(self._t, current_time, step_size)
    if problem is None and self._bad_inputs:
        problem = "; ".join(self._bad_inputs.values())
    if problem is None and step_size > MAX_SUBSTEPS * self._par["internal_step"]:
        problem = (f"communication step size {step_size!r} s needs more than {MAX_SUBSTEPS} substeps of "
                   f"internal_step = {self._par['internal_step']!r} s; use shorter steps or a larger "
                   "internal_step")
    return problem


def refuse_step(self, current_time, step_size, problem, unchanged="state, time and outputs stay"):
    """Log why doStep(current_time, step_size) is refused and return False (fmi2Discard); what the
    refusal leaves ``unchanged`` (a phrase) at the current time ``self._t``."""
    self.log(f"{type(self).__name__} ({self.instance_name}): doStep({current_time!r}, {step_size!r}) refused "
             f"(fmi2Discard); {unchanged} at t = {self._t!r} s: {problem}", Fmi2Status.error)
    return False


def refuse_input(self, name, value, kept):
    """Record and log the non-finite value of input ``name`` while its last finite value ``kept`` stays in
    use; doStep is refused until a finite value is set (``self._bad_inputs``)."""
    self._bad_inputs[name] = (f"input '{name}' = {value!r} {self._input_units[name]} is invalid: allowed is a "
                              f"finite number; the last finite value {kept!r} is kept")
    self.log(f"{type(self).__name__} ({self.instance_name}): {self._bad_inputs[name]} and doStep is refused "
             f"(fmi2Discard) until '{name}' is set to a finite value", Fmi2Status.error)


def same_step(self, step_size):
    """``step_size``, or the previous step ``self._dt`` if within :data:`SAME_STEP` of it."""
    if self._dt is not None and abs(step_size - self._dt) <= SAME_STEP * self._dt:
        return self._dt
    return float(step_size)


# ------------------------------------------------------------------ pythonfmu 0.7.0 workarounds
# pythonfmu 0.7.0 releases its references to the instance, to its log queue and to the class once
# when a call raises (handle_py_exception -> cleanPyObject, reported as fmi2Fatal) and again in
# fmi2FreeInstance.  The second release frees objects still in use, and the interpreter crashes
# later, in the garbage collector (seen here: a segfault in the next test after freeing an
# instance whose initialisation failed).  So every method pythonfmu calls takes one more
# reference to those three objects before an exception leaves it: a failed instance is leaked
# (a few kB) instead of corrupting the process.  See docs/hosts.md.
PYTHONFMU_CALLS = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step",
                   "terminate", "set_real", "set_integer", "set_boolean", "set_string", "get_real",
                   "get_integer", "get_boolean", "get_string", "_get_fmu_state", "_set_fmu_state")
RAISED = []  # (instance, log queue, class) once per exception pythonfmu saw


def kept(self, error):
    """``error``, once the references pythonfmu will release twice are taken (:data:`RAISED`): a method
    pythonfmu calls ends with ``except BaseException as error: raise kept(self, error)``."""
    RAISED.append((self, self.log_queue, type(self)))
    return error


def keep_on_raise(method):
    """``method`` taking the references pythonfmu will release twice when it raises."""
    def call(self, *args):
        try:
            return method(self, *args)
        except BaseException as error:
            raise kept(self, error)
    call.__name__, call.__doc__ = method.__name__, method.__doc__
    return call


def wrap_calls(cls, hot=()):
    """Wrap the methods pythonfmu calls in :func:`keep_on_raise`, except the hot ones, which append to
    :data:`RAISED` themselves when they raise (one Python call less per FMI call): those a class lists in
    ``HOT_CALLS``, those marked ``keeps_references`` and ``hot`` (how the scripts of FMUs built before
    the base class call this on pythonfmu's re-run in this module: see :func:`settle_rerun`)."""
    hot = set(hot) | set(getattr(cls, "HOT_CALLS", ()))
    for name in PYTHONFMU_CALLS:
        method = getattr(cls, name)
        if name not in hot and not getattr(method, "keeps_references", False):
            setattr(cls, name, keep_on_raise(method))


def settle_rerun(namespace_globals, namespace_locals, class_name):
    """The class pythonfmu 0.7.0 should use, on its re-run of a slave script.

    pythonfmu (findClass in PySlaveInstance.cpp) runs the whole script again at every
    fmi2Instantiate, with the module's dict as globals and a fresh dict as locals, keeps for ever a
    list of the MRO of every class it finds there (and their reprs), and releases the module's dict
    once more than it should.  Left alone, each instance leaks a copy of the class with all its
    methods (~190 kB for the mount) and the copies' references keep the over-released dict alive.
    So: hand pythonfmu the class made at import (the copy just made is garbage), leave no other
    class in the fresh namespace, and hold one reference to the dict per run (8 bytes), which keeps
    its count right while the process runs.  See docs/hosts.md.

    At interpreter exit the dict is released more often still: measured, at least 7 times more than
    the runs account for after tests/scenarios (its count was -7 when ``finalize_modules`` cleared the
    module, and the process crashed there); the path inside pythonfmu's C++ was not identified.  So the
    dict is also pinned once per process with :data:`EXIT_PIN` references that are never released: it
    stays alive until the process ends, which frees it with everything else.
    """
    for name, value in list(namespace_locals.items()):
        if isinstance(value, type):
            del namespace_locals[name]
    namespace_globals.setdefault("_PYTHONFMU_RUNS", []).append(namespace_globals)
    if PYTHONFMU_VERSION == "0.7.0" and not namespace_globals.get("_PYTHONFMU_EXIT_PIN"):
        namespace_globals["_PYTHONFMU_EXIT_PIN"] = EXIT_PIN
        dict_object = ctypes.py_object(namespace_globals)
        for _ in range(EXIT_PIN):
            ctypes.pythonapi.Py_IncRef(dict_object)
    return namespace_globals[class_name]


def finish(cls, namespace_globals, namespace_locals):
    """The slave class ``cls`` (the last statement of its script: ``X = finish(X, globals(), locals())``).

    At the import, ``cls`` with the methods pythonfmu calls wrapped (:func:`wrap_calls`); on pythonfmu's
    re-run of the script (``globals() is not locals()``), the class made at import
    (:func:`settle_rerun`)."""
    if namespace_globals is not namespace_locals:
        return settle_rerun(namespace_globals, namespace_locals, cls.__name__)
    wrap_calls(cls)
    return cls


# ------------------------------------------------------------------ the base class
class Slave(Fmi2Slave):
    """What every slave does alike.  ``__init__`` loads the physics (``self._phys``), registers the rows
    of the model's variable table (``variables.TABLES[class name]``, without the native-only rows: the
    value references are the row numbers) with the start values of ``resources/START_VALUES_FILE``, and
    sets the state every slave keeps: the time ``_t``, the step ``_dt`` last used, ``_initialized``, the
    model built from the parameters ``_model`` (None when they changed), the parameter values ``_par``
    and their checks ``_checks``, the bad parameters ``_bad`` and inputs ``_bad_inputs`` (name ->
    message), the inputs' units ``_input_units`` and the outputs' names ``_output_names`` (in table
    order), name -> value reference ``_vr``, value reference -> getter/setter of the Real variables and
    output value reference -> index in ``_outputs()`` (:func:`get_real_rows`).

    A slave's docstring is its FMU's ``description``.  It gives ``_construct()`` (its model from ``_par``),
    ``_outputs()`` (the outputs in table order) or its own ``_output_getter``, ``_get_input(name)`` and
    ``_set_input(name, value)`` if it has inputs, and ``_STALE``: what else a parameter change makes stale
    (set to None)."""

    author = "fmu-mount"
    _STALE = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.description = " ".join(cls.__doc__.split())  # the FMU's description: the class docstring

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        model = type(self).__name__
        self._phys = load_physics(model, self.resources)
        self._t, self._dt, self._initialized, self._model = 0.0, None, False, None
        self._par, self._bad, self._bad_inputs = {}, {}, {}
        rows = [r for r in table.TABLES[model](self._phys) if not r.native_only]
        self._checks = {r.name: r.spec.check for r in rows if r.causality == "parameter"}
        overrides = start_overrides(self.resources, START_VALUES_FILE)
        unknown = sorted(set(overrides) - set(self._checks))
        if unknown:
            raise RuntimeError(f"{model}: {START_VALUES_FILE} names unknown parameters {unknown}")
        self._input_units = {r.name: r.unit for r in rows if r.causality == "input"}
        outputs = [r.name for r in rows if r.causality == "output"]
        for row in rows:
            if row.causality == "input":
                register_io(self, row, lambda n=row.name: self._get_input(n),
                            lambda value, n=row.name: self._set_input(n, value))
            elif row.causality == "output":
                register_io(self, row, self._output_getter(outputs.index(row.name)))
            else:
                register_parameter(self, row, overrides.get(row.name, row.start))
        self._real_getters, self._real_setters = real_dispatch(self)
        self._vr = {var.name: vr for vr, var in self.vars.items()}  # name -> value reference
        self._output_names = tuple(outputs)
        self._output_rows = {self._vr[name]: i for i, name in enumerate(outputs)}

    def _output_getter(self, i):
        """The getter of the ``i``-th output."""
        return lambda: self._outputs()[i]

    def _set_parameter(self, name, value):
        if refuse_fixed_parameter(self, name, value):  # raises if it would change it
            return
        self._par[name] = value
        self._note_parameter(name, value)
        self._model = None
        for attr in self._STALE:
            setattr(self, attr, None)

    def _build(self):
        """The model of the current parameters (``self._model``, made by ``self._construct()``): see
        :func:`build_checked`."""
        return build_checked(self, "_model", self._construct)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t = checked_start_time(self, start_time)

    def _restore_parameters(self, state):
        """The start of ``_set_fmu_state``: ``state`` checked (:func:`check_state`) and its parameters
        restored (what they make stale cleared when they differ)."""
        self._check_state(state)
        if state["par"] != self._par:
            self._par = dict(state["par"])
            self._model = None
            for attr in self._STALE:
                setattr(self, attr, None)

    def _state_problem(self, state):
        """What is wrong in a restored FMU state with the right keys (:func:`check_state`), or None."""
        return None

    log = log
    _fatal = fatal
    _note_parameter = note_parameter
    get_real = get_real_rows
    _refusal = step_refusal
    _same_step = same_step
    _check_state = check_state
    _fmu_state_from_bytes = staticmethod(state_from_bytes)
