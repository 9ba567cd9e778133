"""Inertia channels: geometry -> inertance and resistance, and the C1-C9 catalogue.

A channel of area ``A`` and length ``L`` filled with fluid of density
``rho`` and viscosity ``eta`` has

    inertance   I = rho L / A                     (kg/m^4)
    resistance  R = law(eta, L, A)                (kg/(s m^4))

with a named resistance law:

* ``poiseuille`` (default, physical): laminar Hagen-Poiseuille flow in a
  circular tube, ``R = 8 pi eta L / A^2`` (= 128 eta L / (pi D^4)).  It gives
  xi2 = 0.251 for C1.
* ``paper``: ``R = pi^3 eta L / (2 A^2)`` (= 8 pi eta L / D^4).  This is a
  *reconstruction*, not a law the paper states: it is the resistance that,
  with both chamber stiffnesses in the damping ratio, reproduces the paper's
  printed damping ratios xi2 = 0.154 / 0.077 / 0.109 for C1 / C4 / C6.

The catalogue reads Table 1's "1/2 D_i" as *half the area* (the paper's text
says C3's total cross-section equals C1's, which only holds for half the
area); the other reading (half the diameter, a quarter of the area) is
available as ``half_means="diameter"``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ._checks import ParameterError, check_choice, check_real
from .parameters import CHANNEL_DEFAULTS, RESISTANCE_LAWS_NAMES

__all__ = ["Channel", "RESISTANCE_LAWS", "DESIGNS", "DESIGN_DESCRIPTIONS", "resistance",
           "design_channels", "channels_from_geometry", "DESIGN_GROUPS"]


def _poiseuille(eta, length, area):
    return 8.0 * math.pi * eta * length / area ** 2


def _paper(eta, length, area):
    return math.pi ** 3 * eta * length / (2.0 * area ** 2)


RESISTANCE_LAWS = {"poiseuille": _poiseuille, "paper": _paper}
assert tuple(RESISTANCE_LAWS) == RESISTANCE_LAWS_NAMES


def resistance(law: str, eta: float, length: float, area: float) -> float:
    """Channel resistance (kg/(s m^4)) by the named ``law``."""
    law = check_choice("resistance_law", law, RESISTANCE_LAWS)
    return RESISTANCE_LAWS[law](eta, length, area)


@dataclass(frozen=True)
class Channel:
    """One inertia channel: inertance, resistance and (if known) its geometry."""

    inertance: float
    resistance: float
    area: float | None = None
    length: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "inertance", check_real("channel.inertance", self.inertance,
                                                         minimum=0.0, unit="kg/m4"))
        object.__setattr__(self, "resistance", check_real("channel.resistance", self.resistance,
                                                          minimum=0.0, unit="kg/(s.m4)"))
        for attr in ("area", "length"):
            v = getattr(self, attr)
            if v is not None:
                object.__setattr__(self, attr, check_real(f"channel.{attr}", v, minimum=0.0,
                                                          unit=CHANNEL_DEFAULTS[attr].unit))

    @classmethod
    def from_geometry(cls, area: float, length: float, *, rho: float, eta: float,
                      law: str = "poiseuille") -> "Channel":
        area = check_real("channel.area", area, minimum=0.0, unit="m2")
        length = check_real("channel.length", length, minimum=0.0, unit="m")
        return cls(rho * length / area, resistance(law, eta, length, area), area, length)

    @property
    def time_constant(self) -> float:
        """I/R (s): equal for channels of equal area under either law."""
        return self.inertance / self.resistance


# (area factor, length factor) of each channel, relative to (A_i, L_i).
DESIGNS = {
    "C1": ((1.0, 1.0),),
    "C2": ((1.0, 1.0), (0.5, 1.0)),
    "C3": ((0.5, 1.0), (0.5, 1.0)),
    "C4": ((1.0, 0.5), (1.0, 0.5)),
    "C5": ((1.0, 1.0), (1.0, 0.5)),
    "C6": ((1.0, 1.0), (1.0, 1.0)),
    "C7": ((1.0, 1.0), (1.0, 0.5), (1.0, 0.5)),
    "C8": ((1.0, 1.0), (1.0, 1.0), (1.0, 0.5)),
    "C9": ((1.0, 1.0), (1.0, 1.0), (1.0, 1.0)),
}
DESIGN_DESCRIPTIONS = {
    "C1": "one channel (A_i, L_i)",
    "C2": "two channels, areas A_i and A_i/2, length L_i",
    "C3": "two channels of area A_i/2, length L_i",
    "C4": "two channels of area A_i, length L_i/2",
    "C5": "two channels of area A_i, lengths L_i and L_i/2",
    "C6": "two channels of area A_i, length L_i",
    "C7": "three channels of area A_i, lengths L_i, L_i/2, L_i/2",
    "C8": "three channels of area A_i, lengths L_i, L_i, L_i/2",
    "C9": "three channels of area A_i, length L_i",
}
# The paper's five comparison groups (Figs. 9, 13 and 16, panels a-e).
DESIGN_GROUPS = {
    "a": ("C1", "C4", "C6"),
    "b": ("C1", "C2", "C3"),
    "c": ("C1", "C6", "C9"),
    "d": ("C5", "C6", "C7", "C8"),
    "e": ("C7", "C8", "C9"),
}


def channels_from_geometry(geometry, *, rho: float, eta: float, law: str = "poiseuille"):
    """Channels from a sequence of (area m^2, length m) pairs."""
    geometry = list(geometry)
    if not geometry:
        raise ParameterError("channels", geometry, "at least one (area, length) channel")
    return tuple(Channel.from_geometry(a, l, rho=rho, eta=eta, law=law) for a, l in geometry)


def design_channels(name: str, *, rho: float, eta: float, law: str = "poiseuille",
                    base_area: float = CHANNEL_DEFAULTS["area"].default,
                    base_length: float = CHANNEL_DEFAULTS["length"].default,
                    half_means: str = "area"):
    """The channels of catalogue design ``name`` (C1-C9)."""
    name = check_choice("design", name, DESIGNS)
    half_means = check_choice("half_means", half_means, ("area", "diameter"))
    geometry = []
    for fa, fl in DESIGNS[name]:
        if half_means == "diameter":
            fa = fa ** 2  # half the diameter is a quarter of the area
        geometry.append((fa * base_area, fl * base_length))
    return channels_from_geometry(geometry, rho=rho, eta=eta, law=law)
