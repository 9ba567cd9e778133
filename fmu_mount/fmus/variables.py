"""The variable table of each FMU: one :class:`Variable` row per FMI variable, declared once.

The same rows feed

* the pythonfmu slaves' ``register_variable`` calls (in this order, so that the value references
  are the row numbers), the ``<ModelStructure>`` their builder completes, and ``docs/fmus.md``;
* the native FMUs (:mod:`fmu_mount.build.native`): their ``modelDescription.xml``, and the generated
  C header with the value references, start values and the allowed range of every parameter, which
  the C core checks (``fmu_mount/native/core/instance.c``).

A parameter row is made from its physics ``Spec`` (:func:`from_spec`): unit, default, description
and allowed range come from ``fmu_mount.physics.parameters`` alone, so a parameter added there
appears in both runtimes without a second edit.  Rows marked ``native_only`` are the Model Exchange
states and derivatives that only the native FMUs expose.

Shipped in every pythonfmu FMU's ``resources/`` beside ``slave_support.py`` (which loads it by
location); it imports nothing from ``fmu_mount``: the functions take the physics package as an
argument.
"""
from dataclasses import dataclass

__all__ = ["TIME_MAX", "MAX_SUBSTEPS",
           "Variable", "from_spec", "range_text", "describe", "mount_io", "hydraulic_mount", "car_io", "quarter_car", "road_io",
           "road_profile", "ROAD_UNITS", "TABLES", "io_dependencies", "POWERTRAIN_N_MAX", "POWERTRAIN_COORDINATES",
           "INERTIA_ELEMENTS", "AXES", "powertrain_io", "powertrain", "model_constants"]

# Limits of every FMU, both runtimes (the native build writes them into config.h as MODEL_TIME_MAX and
# MODEL_MAX_SUBSTEPS; the pythonfmu slaves read them here):
TIME_MAX = 1e9
"""Largest |time| (s) an FMU accepts: start time, communication points, Model Exchange time and the time
of a restored FMU state (31.7 years of simulated time).  With the road's bounds (omega = 2 pi n V <=
2 pi 100 1/m 1000 m/s) the phases omega t stay below 1e15 rad, finite and reducible, and t + h keeps
about 1e-7 s of resolution."""
MAX_SUBSTEPS = 10 ** 5
"""Largest number of internal substeps of one communication step: 10 s at the default internal_step
1e-4 s.  A step needing more is refused (fmi2Discard, with the reason): it would run for seconds (the
C mount's linear step map costs 9 RK4 runs of the step: about 0.1 s at this limit, 41 s under
AddressSanitizer at the former 10^6) and is almost surely a unit mistake of the master."""


@dataclass(frozen=True)
class Variable:
    """One FMI variable.  ``minimum``/``maximum`` are the physics' bounds (``min_inclusive``: FMI's
    ``min`` attribute is inclusive, a quantity that must be > 0 is written ``min="0"`` and says so in
    its description).  ``depends``: an output's direct dependencies on the inputs at communication
    points, ``((input, dependenciesKind), ...)``; ``initial_depends``: the inputs it depends on in
    Initialization Mode (besides the parameters).  ``nominal``: a continuous state of the native
    Model Exchange interface; ``derivative_of``: the state a ``der(...)`` row is the derivative of."""

    name: str
    type: str  # "Real" | "Integer" | "String" | "Boolean"
    causality: str  # "parameter" | "input" | "output" | "local"
    variability: str  # "fixed" | "tunable" | "continuous" | "discrete"
    description: str
    unit: str | None = None
    start: object = None
    minimum: float | None = None
    min_inclusive: bool = True
    maximum: float | None = None
    allow_inf: bool = False
    choices: tuple = ()
    depends: tuple = ()
    initial_depends: tuple = ()
    nominal: float | None = None
    derivative_of: str | None = None
    native_only: bool = False
    spec: object = None  # the physics Spec of a parameter row (its check() validates a value)


def range_text(spec) -> str:
    """The allowed range of a physics Spec (or a Variable), as words for a description."""
    lo = getattr(spec, "minimum", None)
    hi = getattr(spec, "maximum", None)
    parts = []
    if lo is not None:
        parts.append(f"{'>=' if spec.min_inclusive else '>'} {lo:.10g}")
    if hi is not None:
        parts.append(f"<= {hi:.10g}")
    text = "must be " + " and ".join(parts) if parts else ""
    if getattr(spec, "allow_inf", False):
        text += " (inf allowed)"
    return text


def describe(text, unit=None, spec=None) -> str:
    """``text [unit]; must be ...``: a variable's description with its unit and allowed range."""
    if unit is not None:
        text = f"{text} [{'dimensionless' if unit == '1' else unit}]"
    extra = range_text(spec) if spec is not None else ""
    return text + (f"; {extra}" if extra else "")


def from_spec(spec, name=None, description=None, start=None, unit=None) -> Variable:
    """The fixed parameter row of a physics Spec (``name``/``description``/``start``/``unit`` override its
    own)."""
    name = name or spec.name
    unit = unit or spec.unit
    start = spec.default if start is None else start
    text = description or spec.description
    if spec.kind == "choice":
        return Variable(name, "String", "parameter", "fixed", f"{text}; one of: " + ", ".join(spec.choices),
                        start=start, choices=tuple(spec.choices), spec=spec)
    if spec.kind == "int":
        return Variable(name, "Integer", "parameter", "fixed", describe(text + " (integer)", None, spec),
                        start=int(start), minimum=spec.minimum, maximum=spec.maximum, spec=spec)
    return Variable(name, "Real", "parameter", "fixed", describe(text, unit, spec), unit, start,
                    spec.minimum, spec.min_inclusive, spec.maximum, spec.allow_inf, spec=spec)


def _setting(phys, name, default, unit, text, *, minimum=None, min_inclusive=False, maximum=None, kind="real",
             choices=()):
    """A Spec for an FMU setting that is not a physics parameter (internal_step, initial_state ...)."""
    return phys.Spec(name, default, unit or "1", text, "fmu-mount", minimum, min_inclusive, maximum, kind, choices)


def _internal_step(phys):
    return from_spec(_setting(phys, "internal_step", 1e-4, "s", "maximum internal RK4 substep; a communication "
                              "step is split into equal substeps no longer than this", minimum=0.0))


# ------------------------------------------------------------------ HydraulicMount
MOUNT_N_MAX = 4
# (input, dependenciesKind) of each output.  F = K_r x + B_r v + A_p p1 is linear in v; p1 (so F) is
# linear in x only without the cavitation limit (p1 = (A_p x - V)/C_u, else a smooth limit of it), and
# F_rate = K_r v + A_p s(x) (A_p v - flow)/C_u depends on x through the limit's slope s: "dependent"
# where the factor is not a fixed parameter for every setting of the parameter cavitation.
_MOUNT_OUTPUTS = (
    ("F", "N", "transmitted force F = K_r x + B_r v + A_p p1 [N], tension positive; direct feedthrough from "
     "x and v", (("x", "dependent"), ("v", "fixed")), ("x", "v")),
    ("F_rate", "N/s", "rate of the transmitted force dF/dt = K_r v + A_p dp1/dt [N/s] (without B_r dv/dt, "
     "which needs the acceleration); lets a vehicle hold F to first order over a step; direct feedthrough "
     "from x and v", (("x", "dependent"), ("v", "dependent")), ("x", "v")),
    ("p1", "Pa", "upper-chamber pressure [Pa]; direct feedthrough from x", (("x", "dependent"),), ("x",)),
    ("p2", "Pa", "lower-chamber pressure [Pa]", (), ("x",)),
)


# The validity outputs (physics.validity), after the outputs above (their rows in the slave's output list);
# neither has direct feedthrough: Re_channel_max is a function of the state (the channel flows), p1_min is
# updated at accepted points only (communication points; completed integrator steps in Model Exchange), not
# when x is set.  In Initialization Mode p1_min is the initial p1, a function of x.
_MOUNT_VALIDITY = (
    ("Re_channel_max", "1", "largest Reynolds number of the channels in use now, 4 rho |q| / (pi D eta) with D "
     "the diameter of a circular channel of the channel's area [dimensionless]; above 2300 the flow is no longer "
     "laminar: with a laminar resistance_law and channel_loss_coefficient = 0 the model is outside its validity "
     "there (a warning is logged once)", ()),
    ("p1_min", "Pa", "lowest upper-chamber pressure p1 so far: the initial p1, then the minimum over the "
     "communication points (Model Exchange: the completed integrator steps) [Pa]; below p_vapour - p_atm with "
     "cavitation off the model is outside its validity (a warning is logged once)", ("x",)),
)


def mount_io() -> tuple:
    """The HydraulicMount's inputs and outputs (the first rows of :func:`hydraulic_mount`)."""
    rows = [
        Variable("x", "Real", "input", "continuous", "relative displacement of the mount, top minus base [m]; "
                 "held as x + v*tau over a communication step (first-order hold)", "m", 0.0),
        Variable("v", "Real", "input", "continuous", "rate of x [m/s]; slope of the first-order hold and input "
                 "of the rubber damping B_r v", "m/s", 0.0),
    ]
    rows += [Variable(name, "Real", "output", "continuous", text, unit, depends=deps, initial_depends=init)
             for name, unit, text, deps, init in _MOUNT_OUTPUTS]
    rows += [Variable(f"q_channel[{k}]", "Real", "output", "continuous", f"volume flow through inertia channel "
                      f"{k}, upper to lower chamber [m3/s]; 0 when n_channels < {k}", "m3/s", nominal=1e-5)
             for k in range(1, MOUNT_N_MAX + 1)]
    rows += [
        Variable("q_d", "Real", "output", "continuous", "volume flow through the decoupler, upper to lower "
                 "chamber [m3/s]; 0 when decoupler_mode is off", "m3/s", nominal=1e-5),
        Variable("V_d", "Real", "output", "continuous", "volume displaced by the decoupler [m3]; 0 when "
                 "decoupler_mode is off", "m3", nominal=1e-8),
    ]
    rows += [Variable(name, "Real", "output", "continuous", text, unit, initial_depends=init)
             for name, unit, text, init in _MOUNT_VALIDITY]
    return tuple(rows)


def hydraulic_mount(phys) -> tuple:
    """The HydraulicMount rows, in value-reference order (``phys``: the physics package)."""
    MP, DP, geo = phys.MountParameters, phys.DecouplerParameters, phys.CHANNEL_DEFAULTS
    decoupler_names = {f: (f if f.endswith("_d") else f"decoupler_{f}") for f in DP.SPECS}  # physics.flat
    rows = list(mount_io())
    rows += [from_spec(s) for s in MP.SPECS.values()]
    rows += [from_spec(s, decoupler_names[f]) for f, s in DP.SPECS.items()]
    rows.append(from_spec(_setting(phys, "n_channels", 1, None, f"number of parallel inertia channels used "
                                   f"(1..{MOUNT_N_MAX}); channel[k] for k > n_channels is ignored", minimum=1,
                                   min_inclusive=True, maximum=MOUNT_N_MAX, kind="int")))
    for k in range(1, MOUNT_N_MAX + 1):
        for attr in ("area", "length"):
            spec = geo[attr]
            text = spec.description.replace("one inertia channel", f"inertia channel {k}")
            rows.append(from_spec(spec, f"channel[{k}].{attr}", f"{text} (used when n_channels >= {k})"))
    rows.append(from_spec(_setting(phys, "resistance_law", "poiseuille", None, "channel resistance law: "
                                   "poiseuille (laminar Hagen-Poiseuille, R = 8 pi eta L/A^2), paper (R = pi^3 "
                                   "eta L/(2 A^2), reproduces Lin 2023's damping ratios) or blasius (Poiseuille up "
                                   "to Re 2300, the Blasius turbulent friction factor 0.3164 Re^-0.25 from Re 4000, "
                                   "a smooth transition between; amplitude-dependent)", kind="choice",
                                   choices=tuple(phys.RESISTANCE_LAWS))))
    rows.append(from_spec(_setting(phys, "initial_state", "zero", None, "initial state: zero (states zero, "
                                   "chambers unloaded: the static equilibrium at x = 0) or equilibrium (static "
                                   "equilibrium at the x set at initialisation)", kind="choice",
                                   choices=("zero", "equilibrium"))))
    rows.append(_internal_step(phys))
    # Model Exchange (native only): the volume state and the derivatives of the 7 states
    rows.append(Variable("V", "Real", "local", "continuous", "volume moved from the upper to the lower chamber "
                         "[m3] (state; p1 = (A_p x - V)/C_u, p2 = V/C_L)", "m3", nominal=1e-8, native_only=True))
    states = ["V"] + [f"q_channel[{k}]" for k in range(1, MOUNT_N_MAX + 1)] + ["q_d", "V_d"]
    units = {"V": "m3/s", "V_d": "m3/s"}
    rows += [Variable(f"der({s})", "Real", "local", "continuous", f"time derivative of {s} [{units.get(s, 'm3/s2')}]",
                      units.get(s, "m3/s2"), derivative_of=s, native_only=True) for s in states]
    return tuple(rows)


# ------------------------------------------------------------------ QuarterCar
# M_e a_e = F_exc - F;  M_b a_c = F - susp;  M_w a_w = susp - K_t (z_w - h) - B_t (v_w - hdot)
# (each linear in its inputs with fixed-parameter factors; the gravity term is a constant).
_FRAME = ("deviation from the static equilibrium (start = equilibrium) or absolute from the unloaded springs "
          "(start = rest)")
_CAR_INPUTS = (
    ("F", "N", "mount force, tension positive (F > 0 pulls the engine down and the body up) [N]; over a step "
     "F + F_rate*tau"),
    ("F_rate", "N/s", "rate of the mount force [N/s], the slope of its first-order hold over a step (connect "
     "the mount's F_rate; 0 holds F constant)"),
    ("h", "m", "road height under the tyre [m]; over a step h + hdot*tau"),
    ("hdot", "m/s", "rate of the road height [m/s]: the slope of its first-order hold (0 holds h constant) and "
     "the input of the tyre damping B_t"),
    ("F_exc", "N", "excitation force on the engine, upward positive [N]; held constant over a communication "
     "step"),
)
# name, unit, description, depends, initial_depends, nominal (states of Model Exchange)
_CAR_OUTPUTS = (
    ("x_e", "m", f"engine displacement, upward positive, {_FRAME} [m]", (), (), 1e-3),
    ("y_c", "m", f"body displacement, upward positive, {_FRAME} [m]", (), (), 1e-3),
    ("z_w", "m", f"wheel displacement, upward positive, {_FRAME} [m]", (), (), 1e-3),
    ("v_e", "m/s", "engine velocity, upward positive [m/s]", (), (), 1e-2),
    ("v_c", "m/s", "body velocity, upward positive [m/s]", (), (), 1e-2),
    ("v_w", "m/s", "wheel velocity, upward positive [m/s]", (), (), 1e-2),
    ("a_e", "m/s2", "engine acceleration [m/s2]; direct feedthrough from F and F_exc",
     (("F", "fixed"), ("F_exc", "fixed")), ("F", "F_exc"), None),
    ("a_c", "m/s2", "body acceleration [m/s2]; direct feedthrough from F", (("F", "fixed"),), ("F",), None),
    ("a_w", "m/s2", "wheel acceleration [m/s2]; direct feedthrough from h and hdot",
     (("h", "fixed"), ("hdot", "fixed")), ("h", "hdot"), None),
    ("x", "m", "mount displacement x = x_e - y_c (top minus base), the mount's input [m]; state only, no direct "
     "feedthrough", (), (), None),
    ("v", "m/s", "mount rate v = v_e - v_c, the mount's input [m/s]; state only, no direct feedthrough", (), (),
     None),
)


def car_io() -> tuple:
    """The QuarterCar's inputs and outputs (the first rows of :func:`quarter_car`)."""
    rows = [Variable(n, "Real", "input", "continuous", d, u, 0.0) for n, u, d in _CAR_INPUTS]
    rows += [Variable(n, "Real", "output", "continuous", d, u, depends=deps, initial_depends=init, nominal=nom)
             for n, u, d, deps, init, nom in _CAR_OUTPUTS]
    return tuple(rows)


def quarter_car(phys) -> tuple:
    """The QuarterCar rows, in value-reference order; the Model Exchange states are x_e, y_c, z_w, v_e,
    v_c, v_w in this order (their der(...) rows, native only, come last)."""
    rows = list(car_io()) + [from_spec(s) for s in phys.QuarterCarParameters.SPECS.values()]
    rows.append(_internal_step(phys))
    units = {"m": "m/s", "m/s": "m/s2"}
    rows += [Variable(f"der({r.name})", "Real", "local", "continuous", f"time derivative of {r.name} "
                      f"[{units[r.unit]}]", units[r.unit], derivative_of=r.name, native_only=True)
             for r in rows if r.nominal is not None]
    return tuple(rows)


# ------------------------------------------------------------------ RoadProfile
# FMI unit of each RoadSpec field (the physics writes spatial frequencies as "cycles/m"; the FMU
# declares the SI unit 1/m).
ROAD_UNITS = {"speed": "m/s", "length": "m", "n_min": "1/m", "n_max": "1/m", "waviness": "1"}


def road_io() -> tuple:
    """The RoadProfile's outputs (no inputs)."""
    return (Variable("h", "Real", "output", "continuous", "road height at the current time [m]", "m"),
            Variable("hdot", "Real", "output", "continuous", "rate of the road height, exact time derivative of "
                     "h [m/s]", "m/s"))


def road_profile(phys) -> tuple:
    """The RoadProfile rows, in value-reference order (``phys``: the physics package)."""
    from importlib import import_module

    specs = import_module(phys.__name__ + ".road").RoadSpec.SPECS
    rows = list(road_io())
    for name, spec in specs.items():
        unit = ROAD_UNITS.get(name) if spec.kind == "real" else None
        text = spec.description
        if unit == "1/m" and "cycles" not in text:
            text += ", in cycles per metre"
        rows.append(from_spec(spec, description=text, unit=unit))
    return tuple(rows)


# ------------------------------------------------------------------ Powertrain
# A 6-DOF rigid powertrain on up to 4 mounts (issue 19; the physics is fmu_mount/physics/powertrain.py,
# the stepping fmu_mount/native/models/powertrain.c and fmu_mount/fmus/powertrain_fmu.py).
# q = (x, y, z, theta_x, theta_y, theta_z) about the centre of gravity, vehicle axes (x forward, y left,
# z up); a mount at r from the CG deflects by d = [I, -skew(r)] q (powertrain minus body: the body is fixed).
POWERTRAIN_N_MAX = 4  # = physics.powertrain.MAX_MOUNTS (checked by the table)
POWERTRAIN_COORDINATES = (("x", "m", "translation of the centre of gravity along x (forward)"),
                          ("y", "m", "translation of the centre of gravity along y (left)"),
                          ("z", "m", "translation of the centre of gravity along z (up)"),
                          ("theta_x", "rad", "small rotation about x"),
                          ("theta_y", "rad", "small rotation about y (the crank axis of a transverse engine)"),
                          ("theta_z", "rad", "small rotation about z"))
_RATE_NAMES = ("v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z")
_RATE_UNITS = {"m": "m/s", "rad": "rad/s"}
_ACCEL_UNITS = {"m/s": "m/s2", "rad/s": "rad/s2"}
INERTIA_ELEMENTS = (("xx", 0, 0), ("yy", 1, 1), ("zz", 2, 2), ("xy", 0, 1), ("xz", 0, 2), ("yz", 1, 2))
AXES = ("x", "y", "z")
# slot parameter -> (the physics' PowertrainMount field, what one component is)
_SLOT_VECTORS = (("position", "position_m", "{a} of mount {k}'s point from the centre of gravity"),
                 ("k", "stiffness_n_per_m", "rubber stiffness of mount {k} along {a}"),
                 ("c", "damping_n_s_per_m", "rubber viscous damping of mount {k} along {a}"))


def powertrain_io() -> tuple:
    """The Powertrain's inputs and outputs (the first rows of :func:`powertrain`)."""
    rows = []
    for k in range(1, POWERTRAIN_N_MAX + 1):
        rows += [Variable(f"mount[{k}].F", "Real", "input", "continuous", f"force of the hydraulic z axis of mount "
                          f"{k} (a HydraulicMount's F, tension positive: F > 0 pulls the powertrain down and the "
                          f"body up) [N]; over a step F + F_rate*tau; used when mount[{k}].hydraulic = 1", "N", 0.0),
                 Variable(f"mount[{k}].F_rate", "Real", "input", "continuous", f"rate of mount[{k}].F [N/s], the "
                          "slope of its first-order hold over a step (connect the HydraulicMount's F_rate; 0 holds F "
                          "constant)", "N/s", 0.0)]
    for name, unit, text in POWERTRAIN_COORDINATES:
        rows.append(Variable(name, "Real", "output", "continuous", f"{text}, deviation from the static equilibrium "
                             f"[{unit}]; state only", unit, nominal=1e-4))
    for (name, unit, _), rate in zip(POWERTRAIN_COORDINATES, _RATE_NAMES):
        rows.append(Variable(rate, "Real", "output", "continuous", f"rate of {name} [{_RATE_UNITS[unit]}]; state "
                             "only", _RATE_UNITS[unit], nominal=1e-2))
    rows.append(Variable("torque", "Real", "output", "continuous", "excitation torque about y acting on the "
                         "powertrain, T = torque_amplitude sin(2 pi torque_frequency t) [N.m]", "N.m"))
    for k in range(1, POWERTRAIN_N_MAX + 1):
        rows += [Variable(f"mount[{k}].x", "Real", "output", "continuous", f"z deflection of mount {k}, powertrain "
                          "minus body (the HydraulicMount's input x) [m]; state only, no direct feedthrough; 0 when "
                          f"n_mounts < {k}", "m"),
                 Variable(f"mount[{k}].v", "Real", "output", "continuous", f"rate of mount[{k}].x (the "
                          "HydraulicMount's input v) [m/s]; state only", "m/s")]
        for a in AXES:
            feed = ((f"mount[{k}].F", "fixed"),) if a == "z" else ()
            rows.append(Variable(f"mount[{k}].F_body_{a}", "Real", "output", "continuous", f"force of mount {k} on "
                                 f"the body along {a} [N] (k_{a} d_{a} + c_{a} d_{a}'; the input mount[{k}].F for a "
                                 "hydraulic z axis); minus the force on the powertrain; 0 when n_mounts < "
                                 f"{k}", "N", depends=feed, initial_depends=tuple(d for d, _ in feed)))
    return tuple(rows)


def powertrain(phys) -> tuple:
    """The Powertrain rows, in value-reference order; the Model Exchange states are the 6 coordinates then
    their 6 rates (their der(...) rows, native only, come last).  The physical parameters are the physics'
    ``POWERTRAIN_SPECS`` (one component of a vector each); start values: the issue 19 example
    (``EXAMPLE_MOUNTS``, all rubber: a hydraulic axis needs a HydraulicMount connected)."""
    from dataclasses import replace
    from importlib import import_module

    pt = import_module(phys.__name__ + ".powertrain")
    if pt.MAX_MOUNTS != POWERTRAIN_N_MAX:
        raise RuntimeError(f"Powertrain: the physics allows {pt.MAX_MOUNTS} mounts, the table {POWERTRAIN_N_MAX}")
    specs = pt.POWERTRAIN_SPECS

    def spec_row(key, name, start, text):
        return from_spec(replace(specs[key], name=name), name, text, start)

    S = lambda *a, **kw: from_spec(_setting(phys, *a, **kw))  # noqa: E731
    rows = list(powertrain_io())
    rows.append(S("n_mounts", len(pt.EXAMPLE_MOUNTS), None, f"number of mount slots used (1..{POWERTRAIN_N_MAX}); "
                  "mount[k] for k > n_mounts is ignored", minimum=1, min_inclusive=True, maximum=POWERTRAIN_N_MAX,
                  kind="int"))
    rows.append(spec_row("mass_kg", "mass", specs["mass_kg"].default, specs["mass_kg"].description))
    inertia = specs["inertia_kg_m2"]
    for el, i, j in INERTIA_ELEMENTS:
        text = (f"element {el} of the {inertia.description}" + ("" if i == j else
                f"; minus the product of inertia, -integral of {el[0]} {el[1]} dm") + "; the tensor is checked "
                "at the end of initialisation")
        rows.append(S(f"inertia_{el}", inertia.default[i][j], inertia.unit, text, minimum=0.0 if i == j else None))
    rows.append(spec_row("torque_n_m", "torque_amplitude", specs["torque_n_m"].default, specs["torque_n_m"].description
                         + " about y"))
    rows.append(spec_row("frequency_hz", "torque_frequency", specs["frequency_hz"].default,
                         "frequency f of the excitation torque"))
    for k in range(1, POWERTRAIN_N_MAX + 1):
        example = pt.EXAMPLE_MOUNTS[k - 1][1:] if k <= len(pt.EXAMPLE_MOUNTS) else ((0.0,) * 3,) * 3
        for (prefix, key, text), values in zip(_SLOT_VECTORS, example):
            for i, a in enumerate(AXES):
                rows.append(spec_row(key, f"mount[{k}].{prefix}_{a}", values[i], text.format(a=a, k=k)
                                     + (f" (not used when mount[{k}].hydraulic = 1)" if prefix != "position"
                                        and a == "z" else "")))
        rows.append(S(f"mount[{k}].hydraulic", 0, None, f"1: mount {k}'s z axis is an external HydraulicMount "
                      f"(outputs mount[{k}].x, v; inputs mount[{k}].F, F_rate), 0: rubber k_z, c_z", minimum=0,
                      min_inclusive=True, maximum=1, kind="int"))
    rows.append(_internal_step(phys))
    states = [r for r in rows if r.nominal is not None]
    rows += [Variable(f"der({r.name})", "Real", "local", "continuous", f"time derivative of {r.name} "
                      f"[{_RATE_UNITS.get(r.unit) or _ACCEL_UNITS[r.unit]}]",
                      _RATE_UNITS.get(r.unit) or _ACCEL_UNITS[r.unit], derivative_of=r.name, native_only=True)
             for r in states]
    return tuple(rows)


def model_constants(model: str, phys) -> dict:
    """{C name: value} of the constants of a model's rules that its C file needs (the native build writes
    them into config.h), each defined once in the physics ``phys``."""
    if model == "Powertrain":
        from importlib import import_module

        return {"PT_INERTIA_MIN_RATIO": import_module(phys.__name__ + ".powertrain").INERTIA_MIN_RATIO}
    return {}


TABLES = {"HydraulicMount": hydraulic_mount, "QuarterCar": quarter_car, "RoadProfile": road_profile,
          "Powertrain": powertrain}


def io_dependencies(rows) -> tuple:
    """(INPUTS, OUTPUT_DEPENDENCIES, INITIAL_DEPENDENCIES) of a table, in the form the builder reads."""
    rows = [r for r in rows if not r.native_only]
    inputs = tuple(r.name for r in rows if r.causality == "input")
    outputs = {r.name: dict(r.depends) for r in rows if r.causality == "output"}
    initial = {r.name: tuple(r.initial_depends) for r in rows if r.causality == "output" and r.initial_depends}
    return inputs, outputs, initial
