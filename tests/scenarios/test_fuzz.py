"""Hypothesis fuzzing of the scenario loader, and a property test of the mount FMU's sine dwell.

Loader: whatever parsed-TOML data or file content it is given, parse_scenario / load_scenario
either return a Scenario or raise ScenarioError; no other exception escapes.  Data are random
nested tables and arrays of TOML scalars (strings, 64-bit integers, floats with nan and inf,
booleans, dates and times), valid scenarios of every kind mutated at random places, random bytes
and random TOML text.

Mount: for random valid parameters the dynamic stiffness fitted from a sine dwell of the FMU
matches the exact K* of fmu_mount.physics within a bound derived below.
"""
import datetime as dt
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from fmu_mount.scenarios import ScenarioError, load_scenario, parse_scenario

# ------------------------------------------------------------------ TOML-like data
KEYS = st.one_of(st.sampled_from(["kind", "name", "designs", "excitation", "solver", "outputs", "mount", "car",
                                  "road", "variants", "custom_designs", "amplitude_m", "frequencies_hz",
                                  "duration_s", "channels", "label", "metrics", "variables", "interval_s",
                                  "communication_step_s", "internal_step_s", "file", "points", "K_r", "C1"]),
                 st.text(max_size=8))
SCALARS = st.one_of(
    st.text(max_size=12), st.sampled_from(["C1", "C4", "step", "sine_dwell", "coupled", "csv", "sine", "zip",
                                           "log", "rms_F", "x", "F"]),
    st.integers(min_value=-2 ** 63, max_value=2 ** 63 - 1), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.dates(), st.times(), st.datetimes(timezones=st.none() | st.just(dt.timezone.utc)))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
                      max_leaves=20)

VALID = [
    {"kind": "step", "excitation": {"amplitude_m": 1e-3, "duration_s": 0.1}},
    {"kind": "sine", "designs": ["C1", "C4"], "excitation": {"amplitude_m": 3e-4, "frequency_hz": 10.0,
                                                             "duration_s": 0.5}},
    {"kind": "sine_dwell", "designs": ["C1", "wide"], "excitation": {"amplitude_m": [1e-4, 1e-3],
                                                                     "frequencies_hz": [5.0, 15.0]},
     "custom_designs": {"wide": {"channels": [[6e-5, 0.1], [3e-5, 0.05]]}},
     "variants": [{"label": "thin", "mount": {"channel[1].area": 1.5e-5}}, {"label": "base"}],
     "outputs": {"metrics": ["dynamic_stiffness", "loss_angle"], "interval_s": 2e-3}},
    {"kind": "sine_dwell", "excitation": {"amplitude_m": 1e-3, "f_min_hz": 1.0, "f_max_hz": 50.0, "points": 4}},
    {"kind": "coupled", "mount": {"K_r": 2e5}, "car": {"M_e": 60.0}, "road": {"road_class": "D"},
     "excitation": {"duration_s": 1.0, "engine_force_amplitude_n": 10.0, "engine_force_frequency_hz": 5.0},
     "solver": {"communication_step_s": 1e-3, "internal_step_s": 1e-4, "master": "jacobi"}},
    {"kind": "csv", "excitation": {"file": "nope.csv"}},
]


def _paths(data, prefix=()):
    """Every (path, container) in nested dicts/lists."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


def _copy(data):
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy(v) for v in data]
    return data


@st.composite
def mutated(draw):
    """A valid scenario with 1-4 random mutations: a value replaced, a key deleted or added."""
    data = _copy(draw(st.sampled_from(VALID)))
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths))
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        op = draw(st.sampled_from(["replace", "delete", "add"]))
        if not path:  # the top table itself
            if op == "add":
                data[draw(KEYS)] = draw(VALUES)
            continue
        last = path[-1]
        if op == "replace":
            parent[last] = draw(VALUES)
        elif op == "delete":
            del parent[last]
        elif isinstance(parent[last], dict):
            parent[last][draw(KEYS)] = draw(VALUES)
        elif isinstance(parent[last], list):
            parent[last].append(draw(VALUES))
        else:
            parent[last] = draw(VALUES)
    return data


def _parse(data):
    try:
        return parse_scenario(data, "fuzz.toml")
    except ScenarioError:
        return None


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(KEYS, VALUES, max_size=6))
def test_random_tables_raise_only_scenario_error(data):
    _parse(data)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scenarios_raise_only_scenario_error(data):
    s = _parse(data)
    if s is not None:  # what loads is usable
        assert s.kind in ("step", "sine", "sine_dwell", "coupled", "csv") and s.designs
        if s.kind == "sine_dwell":
            assert all(f > 0 and math.isfinite(f) for f, _ in s.dwell_points())


def test_valid_bases_load():
    for data in VALID[:-1]:
        assert parse_scenario(_copy(data), "ok.toml")
    with pytest.raises(ScenarioError, match="excitation.file"):
        parse_scenario(_copy(VALID[-1]), "csv.toml")


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, (int, str)):
        return repr(v) if isinstance(v, int) else '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return '"x"'


TOML_LINES = st.lists(st.one_of(
    st.builds(lambda k, v: f"{k} = {_toml_value(v)}", st.sampled_from(["kind", "designs", "amplitude_m",
                                                                         "duration_s", "name", "file"]),
              st.one_of(st.floats(), st.integers(-10, 10), st.text(max_size=6), st.booleans(),
                        st.lists(st.floats(), max_size=3))),
    st.sampled_from(["[excitation]", "[solver]", "[outputs]", "[[variants]]", "[mount]", 'kind = "step"',
                     "duration_s = 0.1", "amplitude_m = 1e-3", "= 1", "[", "x = ", '"a" = "b"']),
    st.text(max_size=20)), max_size=12)


@settings(max_examples=200, deadline=None)
@given(st.one_of(st.binary(max_size=200), TOML_LINES.map(lambda lines: "\n".join(lines).encode("utf-8",
                                                                                                  "surrogatepass"))))
def test_load_scenario_on_random_files_raises_only_scenario_error(content):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "fuzz.toml"
        path.write_bytes(content)
        try:
            load_scenario(path)
        except ScenarioError as e:
            assert str(e).startswith(str(path))


# ------------------------------------------------------------------ mount FMU property
DWELL_DT = 2e-4


@st.composite
def mount_case(draw):
    n = draw(st.integers(1, 4))
    p = {"K_r": draw(st.floats(1e5, 5e5)), "B_r": draw(st.floats(0.0, 300.0)),
         "C_u": 10 ** draw(st.floats(-11.0, -10.0)), "C_L": 10 ** draw(st.floats(-9.0, -8.0)),
         "n_channels": n, "resistance_law": draw(st.sampled_from(["poiseuille", "paper"]))}
    for k in range(1, n + 1):
        p[f"channel[{k}].area"] = 10 ** draw(st.floats(-5.0, -4.0))
        p[f"channel[{k}].length"] = draw(st.floats(0.05, 0.25))
    # f = 1/(N dt) with N integer: the measured cycle holds a whole number of samples, so the
    # harmonic fit has no leakage; N in 100..2500 puts f in 2..50 Hz
    f = 1.0 / (draw(st.integers(100, 2500)) * DWELL_DT)
    return p, f


@pytest.mark.fmu
@settings(max_examples=8, deadline=None, derandomize=True, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(case=mount_case())
def test_sine_dwell_matches_exact_dynamic_stiffness(fmu_dir, case):
    """|K_fit - K*| <= 3 (w dt)^2/6 (K_r + B_r w + A_p^2/C_u) + 2e-5 |K*|, 1 mm dwell, dt = 2e-4 s.

    Error budget: (1) the first-order hold x_k + v_k tau departs from the sine by
    -A w^2 tau^2/2 (plus higher orders); its mean over a step, (w dt)^2/6 of the amplitude, is the
    relative error of the input the mount integrates.  It reaches F through the stiffest path, the
    mount with its channels blocked (K_r + B_r w + A_p^2/C_u), not through |K*|, which near the
    notch below the fluid resonance is 20 times smaller; the lightly damped resonance amplifies it
    further: the factor 3 covers the measured worst case (2.2, at a resonance of quality 26); the
    error halves twice per halving of dt (second order), as a hold error does.  (2) The transient
    from rest decays for 14/sigma (sigma = slowest decay rate, from the state matrix): e^-14 < 1e-6
    of its amplitude, which can exceed the steady response near a resonance, hence 2e-5 |K*|.
    (3) RK4 with substeps of 1e-4 s on modes below 500 rad/s: (h w)^4/120 < 3e-8.  (4) The fit over
    one whole period of a whole number of samples has no leakage.  Examples are derandomized and
    not shrunk, to keep the run time fixed (each is a full FMU simulation)."""
    from fmu_mount import rig
    from fmu_mount.physics import mount_from_flat

    parameters, f = case
    mount = mount_from_flat(parameters)
    sigma = float(min(-np.linalg.eigvals(mount.state_space().A).real))
    assume(14.0 / sigma <= 3.0)  # settling within 3 s keeps each example below ~2 s
    d = rig.dwell(fmu_dir / "HydraulicMount.fmu", f, 1e-3, parameters=parameters, dt=DWELL_DT,
                  settle_cycles=1, measure_cycles=1, min_settle_s=14.0 / sigma,
                  n_channels=parameters["n_channels"])
    K = complex(mount.dynamic_stiffness(f))
    w = 2 * math.pi * f
    p = mount.params
    stiffest = p.K_r + p.B_r * w + p.A_p ** 2 / p.C_u
    bound = 3 * (w * DWELL_DT) ** 2 / 6 * stiffest + 2e-5 * abs(K)
    assert abs(d.K - K) <= bound, (f, abs(d.K - K) / abs(K), bound / abs(K), parameters)
