"""Parameters and channels: defaults from the paper, every invalid value named in the error."""
import math

import pytest

from fmu_mount.physics import (CHANNEL_DEFAULTS, DESIGNS, UNITS, Channel, DecouplerParameters,
                               HydraulicMount, MountParameters, ParameterError, QuarterCarParameters,
                               design_channels, resistance)

PARAM_CLASSES = (MountParameters, DecouplerParameters, QuarterCarParameters)


def test_appendix_defaults():
    p = MountParameters()
    assert (p.K_r, p.B_r, p.A_p, p.C_u, p.C_L, p.eta) == (2.5e5, 100.0, 2.5e-3, 3.0e-11, 2.6e-9, 0.06)
    d = DecouplerParameters()
    assert (d.I_d, d.R_d, d.mode) == (7.5e4, 1.17e7, "off")
    assert CHANNEL_DEFAULTS["area"].default == 3e-5 and CHANNEL_DEFAULTS["length"].default == 0.1


@pytest.mark.parametrize("cls", PARAM_CLASSES, ids=lambda c: c.__name__)
def test_every_spec_has_unit_description_source(cls):
    """Each parameter states an SI unit known to UNITS, a description and a source note."""
    for spec in cls.SPECS.values():
        assert spec.unit in UNITS, spec.name
        assert spec.description and spec.source, spec.name
        assert spec.check(spec.default) == spec.default


def _bad_values(spec):
    if spec.kind == "choice":
        return ["bogus", 3]
    bad = [math.nan, "x", None]
    if not spec.allow_inf:
        bad.append(math.inf)
    if spec.minimum is not None:
        bad.append(spec.minimum - 1.0)
        if not spec.min_inclusive:
            bad.append(spec.minimum)
    if spec.maximum is not None:
        bad.append(spec.maximum * 2 + 1)
    return bad


@pytest.mark.parametrize("cls,name", [(c, n) for c in PARAM_CLASSES for n in c.SPECS],
                         ids=lambda v: getattr(v, "__name__", v))
def test_every_invalid_parameter_raises_naming_it(cls, name):
    """Non-finite, out-of-range, wrong-type and unknown-choice values raise ParameterError whose
    message names the parameter and shows the value."""
    for value in _bad_values(cls.SPECS[name]):
        with pytest.raises(ParameterError) as info:
            cls(**{name: value})
        assert f"'{name}'" in str(info.value) and info.value.name == name
        assert "allowed" in str(info.value)


def test_replace_rejects_unknown_names():
    with pytest.raises(ParameterError, match="K_x"):
        MountParameters().replace(K_x=1.0)


def test_channel_laws():
    """I = rho L / A; Poiseuille R = 8 pi eta L / A^2; 'paper' R = pi^3 eta L / (2 A^2) (exact formulas)."""
    c = Channel.from_geometry(3e-5, 0.1, rho=1000.0, eta=0.06)
    assert c.inertance == pytest.approx(1000 * 0.1 / 3e-5, rel=1e-15)
    assert c.resistance == pytest.approx(8 * math.pi * 0.06 * 0.1 / 9e-10, rel=1e-15)
    assert resistance("paper", 0.06, 0.1, 3e-5) == pytest.approx(math.pi ** 3 * 0.06 * 0.1 / 1.8e-9, rel=1e-15)
    with pytest.raises(ParameterError, match="resistance_law"):
        resistance("turbulent", 0.06, 0.1, 3e-5)
    for bad in (dict(area=0.0, length=0.1), dict(area=3e-5, length=-1.0), dict(area=math.nan, length=0.1)):
        with pytest.raises(ParameterError, match="channel"):
            Channel.from_geometry(rho=1000.0, eta=0.06, **bad)


def test_catalogue_half_area_reading():
    """'1/2 D_i' is half the area: C3's total cross-section equals C1's (the paper's text)."""
    total = lambda d: sum(c.area for c in design_channels(d, rho=1000.0, eta=0.06))  # noqa: E731
    assert total("C3") == pytest.approx(total("C1"))
    quarter = design_channels("C3", rho=1000.0, eta=0.06, half_means="diameter")
    assert quarter[0].area == pytest.approx(3e-5 / 4)
    assert [len(DESIGNS[d]) for d in sorted(DESIGNS)] == [1, 2, 2, 2, 2, 2, 3, 3, 3]
    with pytest.raises(ParameterError, match="design"):
        HydraulicMount.from_design("C10")


def test_same_area_channels_share_time_constant():
    """I/R does not depend on L: channels of equal area (under either law) share I/R exactly."""
    for law in ("poiseuille", "paper"):
        chans = design_channels("C7", rho=1000.0, eta=0.06, law=law)
        assert len({round(c.time_constant, 15) for c in chans}) == 1
