"""Physical parameters: defaults, SI units, sources and validation.

Every number the models use is declared once here as a :class:`Spec` (name,
default, unit, description, source, allowed range).  The parameter dataclasses
validate themselves against their specs on construction, and the FMUs read
the same specs to write units, descriptions and ``min`` attributes into their
model descriptions, so a value's meaning is stated in one place only.

Sources: "Lin 2023" is the paper's appendix; "assumption" marks a value the
paper does not give (see docs and ``../shared/notes/model.md``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ._checks import check_choice, check_int, check_real

__all__ = ["Spec", "MountParameters", "DecouplerParameters", "QuarterCarParameters",
           "CHANNEL_DEFAULTS", "DECOUPLER_MODES", "chamber_stiffness", "RESISTANCE_LAWS_NAMES", "UNITS", "spec_of"]


@dataclass(frozen=True)
class Spec:
    """Declaration of one parameter."""

    name: str
    default: object
    unit: str
    description: str
    source: str
    minimum: float | None = None
    min_inclusive: bool = False
    maximum: float | None = None
    kind: str = "real"  # "real" | "int" | "choice"
    choices: tuple = ()
    allow_inf: bool = False

    def check(self, value):
        if self.kind == "choice":
            return check_choice(self.name, value, self.choices)
        if self.kind == "int":
            return check_int(self.name, value, minimum=self.minimum, maximum=self.maximum,
                             odd=self.name.endswith("exponent"))
        return check_real(self.name, value, minimum=self.minimum, maximum=self.maximum,
                          min_inclusive=self.min_inclusive, unit=self.unit, allow_inf=self.allow_inf)


# FMI 2.0 unit definitions: unit name -> exponents of the SI base units
# (kg, m, s, A, K, mol, cd, rad).  Every unit used by a Spec or an FMU
# variable is listed here; build_fmus writes them as <UnitDefinitions>.
UNITS = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3},
    "N.s/m": {"kg": 1, "s": -1},
    "m2": {"m": 2},
    "m3": {"m": 3},
    "m3/s": {"m": 3, "s": -1},
    "m5/N": {"kg": -1, "m": 4, "s": 2},
    "kg": {"kg": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "kg/m4": {"kg": 1, "m": -4},
    "kg/(s.m4)": {"kg": 1, "m": -4, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "Pa/m3": {"kg": 1, "m": -4, "s": -2},
    "1/m": {"m": -1},
    "Hz": {"s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "deg": {"rad": 1},
    "1": {},
}

RESISTANCE_LAWS_NAMES = ("poiseuille", "paper")
DECOUPLER_MODES = ("off", "linear", "limited")

_LIN = "Lin 2023, appendix"

# The inertia channel of design C1 (the base of every catalogue design).
CHANNEL_DEFAULTS = {
    "area": Spec("area", 3.0e-5, "m2", "cross-sectional area of one inertia channel", _LIN, 0.0),
    "length": Spec("length", 0.100, "m", "length of one inertia channel", _LIN, 0.0),
}


def chamber_stiffness(A_p: float, C: float) -> float:
    """Stiffness A_p^2/C (N/m) of a chamber of compliance C seen through the piston; 0 for C = inf."""
    return 0.0 if math.isinf(C) else A_p ** 2 / C


class _Validated:
    """Base of the parameter dataclasses: validates every field against its Spec.

    Subclasses list their specs in ``_SPEC_LIST``; ``SPECS`` maps names to
    specs.  ``_check_relations`` (optional) checks constraints between fields.
    """

    _SPEC_LIST: tuple = ()
    SPECS: dict = {}

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        cls.SPECS = {s.name: s for s in cls._SPEC_LIST}

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, self.SPECS[f.name].check(getattr(self, f.name)))

    def replace(self, **changes):
        """A copy with ``changes`` applied (and validated)."""
        unknown = sorted(set(changes) - set(self.SPECS))
        if unknown:
            from ._checks import ParameterError
            raise ParameterError(unknown[0], changes[unknown[0]],
                                 f"a parameter of {type(self).__name__}: " + ", ".join(self.SPECS))
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class MountParameters(_Validated):
    """Rubber, chambers and fluid of the hydraulic mount (SI units)."""

    _SPEC_LIST = (
        Spec("K_r", 2.5e5, "N/m", "static stiffness of the main rubber spring", _LIN, 0.0),
        Spec("B_r", 100.0, "N.s/m", "viscous damping of the main rubber spring", _LIN, 0.0, True),
        Spec("A_p", 2.5e-3, "m2", "equivalent piston area of the upper chamber", _LIN, 0.0),
        Spec("C_u", 3.0e-11, "m5/N", "volumetric compliance of the upper chamber", _LIN, 0.0),
        Spec("C_L", 2.6e-9, "m5/N", "volumetric compliance of the lower chamber (inf: infinitely "
             "compliant, the equivalent model's limit)", _LIN, 0.0, allow_inf=True),
        Spec("rho", 1000.0, "kg/m3", "fluid density", "assumption: not given in Lin 2023 (gives "
             "omega2 = 100 rad/s for C1); glycol-water is about 1065", 0.0),
        Spec("eta", 0.06, "Pa.s", "dynamic viscosity of the fluid", _LIN, 0.0),
    )
    K_r: float = 2.5e5
    B_r: float = 100.0
    A_p: float = 2.5e-3
    C_u: float = 3.0e-11
    C_L: float = 2.6e-9
    rho: float = 1000.0
    eta: float = 0.06

    @property
    def k1(self) -> float:
        """Upper-chamber stiffness A_p^2/C_u (N/m)."""
        return chamber_stiffness(self.A_p, self.C_u)

    @property
    def k2(self) -> float:
        """Lower-chamber stiffness A_p^2/C_L (N/m); 0 for an infinitely compliant chamber."""
        return chamber_stiffness(self.A_p, self.C_L)

    @property
    def static_stiffness(self) -> float:
        """K*(0) = K_r + A_p^2/(C_u + C_L) (N/m)."""
        return self.K_r + (0.0 if math.isinf(self.C_L) else self.A_p ** 2 / (self.C_u + self.C_L))


@dataclass(frozen=True)
class DecouplerParameters(_Validated):
    """The decoupler membrane channel, in one of three modes.

    * ``off``: no decoupler (the paper's sections 3-4);
    * ``linear``: an always-open channel (I_d, R_d), as in eq. (1);
    * ``limited``: the same channel whose displaced volume ``V_d`` is limited
      to about +-``free_volume`` by a smooth stop: an added pressure
      ``p_stop = stop_stiffness * free_volume * phi(V_d / free_volume)`` with
      ``phi(u) = w [softplus((u - 1)/w) - softplus((-u - 1)/w)]`` and
      ``w = closure_width``: nearly zero inside the free travel, slope
      ``stop_stiffness`` beyond it, infinitely differentiable (so a
      fixed-step RK4 keeps its order) and of bounded stiffness (so the step
      needed stays fixed).  Where engaged (``phi'(u)``, 0 in the free travel,
      1 beyond) the stop also adds the resistance
      ``2 stop_damping_ratio sqrt(stop_stiffness I_d)``: without it the
      closed decoupler rings at its stop (about 590 Hz, 2 % damping).  This
      makes the mount amplitude-dependent.
    """

    _SPEC_LIST = (
        Spec("mode", "off", "1", "decoupler model: off, linear or limited", "fmu-mount", kind="choice",
             choices=DECOUPLER_MODES),
        Spec("I_d", 7.5e4, "kg/m4", "fluid inertance of the decoupler channel", _LIN, 0.0),
        Spec("R_d", 1.17e7, "kg/(s.m4)", "linear fluid resistance of the decoupler channel", _LIN, 0.0),
        Spec("free_volume", 1.0e-7, "m3", "volume the decoupler displaces before it closes (limited mode)",
             "assumption: not given in Lin 2023; 2 cm2 membrane x 0.5 mm gap", 0.0),
        Spec("stop_stiffness", 1.0e12, "Pa/m3", "pressure per volume of the decoupler's stop beyond its "
             "free travel (limited mode)", "assumption: about 30 x 1/C_u, closes the decoupler", 0.0),
        Spec("closure_width", 0.1, "1", "width of the smooth closure as a fraction of the free volume "
             "(limited mode)", "assumption", 0.0, False, 1.0),
        Spec("stop_damping_ratio", 0.5, "1", "damping ratio of the decoupler against its stop (limited "
             "mode): the stop adds a resistance 2 zeta sqrt(stop_stiffness I_d) where engaged",
             "assumption: an elastomer-lined stop absorbs the impact", 0.0, True),
    )
    mode: str = "off"
    I_d: float = 7.5e4
    R_d: float = 1.17e7
    free_volume: float = 1.0e-7
    stop_stiffness: float = 1.0e12
    closure_width: float = 0.1
    stop_damping_ratio: float = 0.5


@dataclass(frozen=True)
class QuarterCarParameters(_Validated):
    """Engine, body and wheel of the quarter car (eq. 23); typical values, assumed.

    The paper gives none of these; the defaults are typical passenger-car
    values for one corner and one mount (``../shared/notes/model.md``, 2).
    """

    _A = "assumption: typical value, not given in Lin 2023"
    _SPEC_LIST = (
        Spec("M_e", 50.0, "kg", "engine mass carried by this mount", _A, 0.0),
        Spec("M_b", 320.0, "kg", "body (sprung) mass of the quarter car", _A, 0.0),
        Spec("M_w", 40.0, "kg", "wheel (unsprung) mass", _A, 0.0),
        Spec("K_u", 2.0e4, "N/m", "suspension stiffness", _A, 0.0),
        Spec("B_u", 1.5e3, "N.s/m", "suspension damping", _A, 0.0, True),
        Spec("K_t", 2.0e5, "N/m", "tyre vertical stiffness", _A, 0.0),
        Spec("B_t", 0.0, "N.s/m", "tyre vertical damping (Lin 2023 eq. 23 has none)", _A, 0.0, True),
        Spec("g", 9.81, "m/s2", "gravitational acceleration (used only when start is 'rest')",
             "standard gravity", 0.0, True),
        Spec("start", "equilibrium", "1", "equilibrium: coordinates are deviations from the static "
             "equilibrium under gravity and preload, which cancel; rest: absolute coordinates from the "
             "unloaded springs, gravity acts, all start at zero", "fmu-mount", kind="choice",
             choices=("equilibrium", "rest")),
    )
    del _A
    M_e: float = 50.0
    M_b: float = 320.0
    M_w: float = 40.0
    K_u: float = 2.0e4
    B_u: float = 1.5e3
    K_t: float = 2.0e5
    B_t: float = 0.0
    g: float = 9.81
    start: str = "equilibrium"

    @property
    def gravity(self) -> float:
        """The acceleration of gravity the equations use: 0 in equilibrium coordinates."""
        return self.g if self.start == "rest" else 0.0


def spec_of(cls, name: str) -> Spec:
    """The Spec of parameter ``name`` of a parameter class."""
    return cls.SPECS[name]
