"""Each claim function and each analysis of the report on small data, without FMU runs.

Tolerances: the exact-model references (eq. 15, equal-area identity) agree to rounding, so 1e-12
relative; analyses on synthetic signals are exact by construction.
"""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, strategies as st

from fmu_mount.physics import DESIGNS
from fmu_mount.report import claims_frequency as cf, claims_road as cr, claims_step as cs, tables
from fmu_mount.report.claims import VERDICTS, Claim, ClaimError
from fmu_mount.report.evidence import (PAPER, dynamic_rms, eq15_K33, first_extremum, order_text, paper_mount,
                                       peak_width, rank_agreement, volume_share, window_rms)
from fmu_mount.report.markdown import CLAIM_COLUMNS, Section, claims_table, parse_table, table


# ------------------------------------------------------------------ records and Markdown
def test_claim_needs_a_reason_unless_reproduced():
    Claim("w", "s", "t", "r", "reproduced")
    with pytest.raises(ClaimError, match="needs a reason"):
        Claim("w", "s", "t", "r", "partly reproduced")
    with pytest.raises(ClaimError, match="verdict"):
        Claim("w", "s", "t", "r", "maybe")


def test_section_holds_only_claims():
    with pytest.raises(ValueError, match="not a Claim"):
        Section("x", "", ({"where": "w"},))


@given(st.lists(st.text(alphabet="ab|*\\ -K", min_size=1, max_size=12).filter(lambda s: s.strip() == s and s),
                min_size=6, max_size=6))
def test_table_round_trip_keeps_pipes(cells):
    """A cell's "|" (as in "|K*|") and "\\" survive rendering and parsing back."""
    text = table(CLAIM_COLUMNS, [cells])
    assert parse_table(text, CLAIM_COLUMNS) == [dict(zip(CLAIM_COLUMNS, cells))]


def test_claims_table_renders_abs_value_bars():
    c = Claim("Fig. 8", "|K*| rises", "exact", "|K*| 1 kN/m", "reproduced")
    text = claims_table([c])
    assert "\\|K*\\|" in text and "/K*/" not in text
    assert parse_table(text, CLAIM_COLUMNS)[0]["statement"] == "|K*| rises"


# ------------------------------------------------------------------ evidence
def test_first_extremum_and_dynamic_rms_on_a_damped_step():
    t = np.linspace(0, 1, 10001)
    F = 1.0 + np.exp(-3 * t) * np.cos(2 * np.pi * 5 * t)  # jump to 2, then a first trough
    tt, Fm = first_extremum(t, F)
    exact = (math.pi - math.atan(3 / (10 * math.pi))) / (10 * math.pi)  # dF/dt = 0: tan(10 pi t) = -3/(10 pi)
    assert tt == pytest.approx(exact, abs=1e-4)  # the grid's spacing
    assert Fm == pytest.approx(1 + math.exp(-3 * exact) * math.cos(10 * math.pi * exact), abs=1e-6)
    assert dynamic_rms(np.full(5, 3.0), 3.0) == 0.0
    assert all(math.isnan(x) for x in first_extremum(t, t))  # monotonic: no extremum


def test_window_rms_is_the_rms_of_each_prefix():
    F = np.arange(1.0, 11.0)
    got = window_rms(F, 0.1, [0.1, 0.5, 1.0])
    np.testing.assert_allclose(got, [1.0, math.sqrt(np.mean(F[:5] ** 2)), math.sqrt(np.mean(F ** 2))], rtol=1e-15)
    with pytest.raises(ValueError, match="outside"):
        window_rms(F, 0.1, [2.0])


def test_volume_share_and_peak_width():
    assert volume_share(1.0) == 0.5 and volume_share(0.0) == 0.0
    f = np.linspace(0, 10, 1001)
    y = np.exp(-((f - 5) ** 2) / 2)  # Gaussian: full width at half height 2 sqrt(2 ln 2)
    assert peak_width(f, y) == pytest.approx(2 * math.sqrt(2 * math.log(2)), abs=0.02)
    assert math.isnan(peak_width(f, f))  # peak at the grid's edge: not measured


def test_order_text_ties_and_rank_agreement():
    assert order_text({"a": 2.0, "b": 1.0, "c": 2.0}) in ("b < a = c", "b < c = a")
    rho, tau = rank_agreement({"a": 1, "b": 2, "c": 3}, {"a": 30, "b": 20, "c": 10})
    assert rho == pytest.approx(-1.0) and tau == pytest.approx(-1.0)


def test_eq15_corrected_is_the_exact_K_star_and_printed_is_not():
    f = np.geomspace(1, 50, 50)
    for d in ("C2", "C5", "C6"):
        m = paper_mount(d, B_r=0.0)
        K = m.dynamic_stiffness(f)
        np.testing.assert_allclose(eq15_K33(m, f, corrected=True), K, rtol=1e-12)
        assert np.max(np.abs(eq15_K33(m, f, corrected=False) / K - 1)) > 0.5
    with pytest.raises(ValueError, match="two channels"):
        eq15_K33(paper_mount("C1"), f, corrected=True)


def test_equal_area_designs_are_one_channel():
    """C4 = C8 and C5 = C9 (L = 1/sum(1/l_i)); the exact K* of the single channel is the bank's."""
    L = tables.equal_area_lengths()
    assert L["C4"] == pytest.approx(L["C8"], rel=1e-12) and L["C5"] == pytest.approx(L["C9"], rel=1e-12)
    f = np.geomspace(1, 50, 30)
    from fmu_mount.physics import HydraulicMount

    one = HydraulicMount.from_geometry([(3e-5, L["C7"])], law="paper")
    np.testing.assert_allclose(one.dynamic_stiffness(f), paper_mount("C7").dynamic_stiffness(f), rtol=1e-12)


def test_appendix_and_table1():
    rows = tables.appendix_rows()
    assert len(rows) == 10 and all(r[-1] for r in rows)  # every printed value is our default
    t1 = tables.table1_rows()
    assert [r["design"] for r in t1 if "diameter" in r["design"]] == ["C2 (1/2 D_i = half the diameter)",
                                                                      "C3 (1/2 D_i = half the diameter)"]
    c1 = t1[0]
    assert c1["f2_hz"] == pytest.approx(100 / (2 * math.pi)) and c1["xi2_paper"] == pytest.approx(0.155, abs=5e-4)


# ------------------------------------------------------------------ claim functions
def test_table_claims():
    assert tables.claim_xi2().verdict == "partly reproduced"
    c = tables.claim_equal_area()
    assert c.verdict == "contradicted" and "C4 = C8" in c.reason


def test_frequency_claims_on_given_peaks():
    pk = {d: (1.0, 10.0) for d in DESIGNS}
    pa = {d: (50.0, 8.0) for d in DESIGNS}
    pk["C6"] = (2.0, 20.0)
    pk["C2"] = (1.1, 12.0)
    assert cf.claim_fig9b_small(pk).verdict == "reproduced"
    pk["C2"] = (1.1, 40.0)
    assert cf.claim_fig9b_small(pk).verdict == "not reproduced"
    pk.update(C7=(3.0, 30.0), C8=(2.5, 25.0))
    pa.update(C7=(60.0, 8.0), C8=(55.0, 8.0))
    assert cf.claim_fig9d(pk, pa).verdict == "reproduced"
    pa["C8"] = (10.0, 8.0)
    assert cf.claim_fig9d(pk, pa).verdict == "not reproduced"
    rising = {"C9": (1, 10.0), "C8": (1, 11.0), "C7": (1, 12.0)}
    assert cf.claim_peak_rises("9e", "rises", ("C9", "C8", "C7"), rising).verdict == "reproduced"
    assert cf.claim_peak_rises("9e", "rises", ("C7", "C8", "C9"), rising).verdict == "not reproduced"


def test_eq15_and_broadening_claims():
    assert cf.claim_eq15().verdict == "partly reproduced"
    c = cf.claim_broaden("3.2, Fig. 9c", "broaden", ("C1", "C6", "C9"))
    assert c.verdict == "partly reproduced" and "narrows" in c.reason  # wider in Hz, narrower relative


def _step_tables(depths):
    return {d: {"rms": 770.0 + k, "final": 757.0, "dynamic_rms": 100.0 + 10 * k, "trough_depth": v}
            for k, (d, v) in enumerate(depths.items())}


def test_overshoot_and_step_metric_claims():
    t = _step_tables({"C1": 0.5, "C4": 0.6, "C6": 0.55})
    ok = cs.claim_overshoot("13a", "C1 least", ("C1", "C4", "C6"), lambda v: min(v, key=v.get) == "C1", t)
    assert ok.verdict == "reproduced" and "C1 50.0 %" in ok.result
    bad = cs.claim_overshoot("13a", "C4 least", ("C1", "C4", "C6"), lambda v: min(v, key=v.get) == "C4", t)
    assert bad.verdict == "not reproduced" and bad.reason
    nine = _step_tables({d: 0.5 for d in DESIGNS})  # RMS 770-778 N, dynamic RMS 100-180 N
    m = cs.claim_step_rms_metric(nine)
    assert m.verdict == "partly reproduced" and "1.8x" in m.result and "K(0) A is 97.3-98.3 %" in m.result


def test_amesim_claim_states_amplitude_independence():
    rows = [{"case": "fig10_sine_10hz", "peak_pct": 1.0, "trough_pct": math.nan},
            {"case": "fig11_step_0p3mm", "peak_pct": 0.0, "trough_pct": 2.5},
            {"case": "fig11_step_3mm", "peak_pct": 0.0, "trough_pct": 2.5}]
    c = cs.claim_amesim(rows)
    assert c.verdict == "cannot be evaluated" and "2.50 vs 2.50" in c.reason


class _FakeRuns:
    """The two things claim_rms_group reads: metrics(name) and scenarios[name].excitation."""

    def __init__(self, rms):
        self._m = {d: {"rms_F": v} for d, v in rms.items()}
        self.scenarios = {cs.STEPS: type("S", (), {"excitation": SimpleNamespace(amplitude_m=3e-3, duration_s=0.5)})()}

    def metrics(self, name):
        return self._m


def test_rms_group_claim_verdicts():
    g = {g: (st_, test) for g, st_, test in cs.GROUP_CLAIMS}
    runs = _FakeRuns(PAPER["step_rms_n"])
    assert cs.claim_rms_group(runs, "a", *g["a"]).verdict == "reproduced"
    d = cs.claim_rms_group(runs, "d", *g["d"])  # the paper's own numbers contradict its sentence
    assert d.verdict == "contradicted" and "ours are in their order" in d.reason


def _T(ta, tx):
    return {"T_a": ta, "T_a_body_over_engine": {d: 1 / v for d, v in ta.items()},
            "T_a_road_over_engine": {d: 30 / v for d, v in ta.items()}, "T_xe_yc": tx,
            "T_xe_yc_inverse": {d: 1 / v for d, v in tx.items()}}


def test_road_claims_on_the_papers_own_numbers():
    """Fed the paper's values as ours, the T_xe-yc claims hold and the ranking claim is reproduced; fed their
    inverses as T_a, the T_a claims cannot be evaluated (they hold for body over engine, the observation)."""
    T = _T({d: 1 / v for d, v in PAPER["T_a"].items()}, dict(PAPER["T_xe_yc"]))
    claims = cr.claims_fig16(T)
    assert all(c.verdict in VERDICTS for c in claims)
    by = {(c.where, c.statement): c for c in claims}
    assert by[("4.3, Fig. 16e", "C9 isolates best and C7 worst of C7, C8, C9 (by T_xe-yc)")].verdict == "reproduced"
    ta = [c for c in claims if "lower T_a" in c.statement or "lowers T_a" in c.statement]
    assert ta and all(c.verdict == "cannot be evaluated" and "holds for body over engine" in c.reason for c in ta)
    assert cr.claim_rank_xe(T).verdict == "reproduced"
    r = cr.claim_rank_ta(T)
    assert r.verdict == "cannot be evaluated" and "reversed" in r.reason
    c3 = [c for c in claims if "raise T_a" in c.statement][0]
    assert c3.verdict == "contradicted"  # the paper's own T_a: C3 < C1


def test_follows_order_with_ties():
    ref = {"a": 1, "b": 2, "c": 3}
    assert cr.follows_order({"a": 1, "b": 5, "c": 5}, ref)
    assert not cr.follows_order({"a": 1, "b": 5, "c": 4}, ref)
    assert cr.follows_order({"a": 3, "b": 2, "c": 1}, ref, reverse=True)


def test_a_registered_section_joins_the_report(tmp_path):
    """A further section is one SectionSpec: its Markdown becomes a section, its claims join the table and
    claims.json (no FMU runs needed for sections that read none)."""
    from fmu_mount.report.evidence import Runs
    from fmu_mount.report.reproduce import SECTIONS, SectionSpec, write_report

    extra = Claim("12, extra", "an added claim with |bars|", "a test", "a result", "not reproduced", "a reason")
    spec = SectionSpec("extra", (), lambda runs, figs: Section("Extra section", "Some text.", (extra,)))
    runs = Runs(tmp_path / "runs", {}, {}, quick=False)
    report = write_report(runs, tmp_path, 1.0, 1, sections=(SECTIONS[0], spec))
    text = report.read_text()
    assert "## Extra section\n\nSome text." in text and "## The paper's parameters and Table 1" in text
    claims = json.loads((tmp_path / "claims.json").read_text())
    assert claims[-1] == extra.as_dict() and parse_table(text, CLAIM_COLUMNS) == claims


# ------------------------------------------------------------------ re-judged verdicts and the paper's errors
def _has_number(text):
    import re

    return re.search(r"\d", text) is not None


def test_the_papers_equation_errors_are_rows_with_numbers():
    eq10 = cf.claim_eq10()
    # two channels of one area: the printed I_eq over the parallel one is I/R = rho A / (pi^3 eta / 2)
    c6 = [c for c in paper_mount("C6").channels][0]
    assert cf.eq10_printed_ratio("C6") == pytest.approx(c6.inertance / c6.resistance, rel=1e-12)
    eq17 = cs.claim_eq17_term()
    eq23 = cr.claim_eq23_sign()
    for c in (eq10, eq17, eq23):
        assert c.verdict == "contradicted" and _has_number(c.reason), c
    assert "kg s^(n-1)/m^4" in eq10.reason and "200 N s/m" in eq23.reason
    # the engine mode (about sqrt((K_r + ...)/M_e)): rubber damping alone gives zeta ~ B_r / (2 sqrt(K_r M_e));
    # the printed sign lowers it
    f_c, z_c = cr.eq23_engine_mode_damping(False)
    f_p, z_p = cr.eq23_engine_mode_damping(True)
    assert 10 < f_c < 14 and z_p < z_c and z_c == pytest.approx(100 / (2 * math.sqrt(2.5e5 * 50)), rel=0.2)
    # the claim states one engine-mode frequency for both signs: the damped frequencies differ by the
    # zeta^2 / 2 order (~1e-4 relative), below the 0.01 Hz it is stated to
    assert f_p == pytest.approx(f_c, rel=1e-3) and f"engine mode {f_p:.2f} Hz" in eq23.result
    assert float(eq17.result.split("at most ")[1].split()[0]) < 1e-14  # zero to rounding


def test_short_channel_conclusions_contradict_each_other():
    T = _T({d: 1 / v for d, v in PAPER["T_a"].items()}, dict(PAPER["T_xe_yc"]))
    c = cr.claim_short_channels(T)
    assert c.verdict == "contradicted" and "762.8364" in c.reason and "0.761" in c.reason
    assert c.where.startswith("4.2, Fig. 13e; 4.3, Fig. 16e")


def test_fig16_t_a_rows_and_values_cannot_be_evaluated():
    """Choosing the T_a definition whose ranking matches is circular: every T_a direction row, the ranking and
    the values are 'cannot be evaluated' with the numbers in the reason; the C3 row stays contradicted by the
    paper's own values."""
    T = _T({d: 1 / v for d, v in PAPER["T_a"].items()}, dict(PAPER["T_xe_yc"]))
    rows = [c for c in cr.claims_fig16(T) if "T_a" in c.statement]
    assert len(rows) == 4  # Figs. 16a, 16b (two), 16c
    for c in rows:
        expected = "contradicted" if "raise T_a" in c.statement else "cannot be evaluated"
        assert c.verdict == expected and _has_number(c.reason), c
    assert all("circular" in c.reason for c in rows if c.verdict == "cannot be evaluated")
    for c in (cr.claim_rank_ta(T), cr.claim_values(T)):
        assert c.verdict == "cannot be evaluated" and _has_number(c.reason), c


def test_fig9e_broadband_is_partly_with_the_relative_widths():
    c = cf.claim_broaden("3.2, Fig. 9e", "broadband tuning", ("C9", "C8", "C7"))
    b = cf.loss_bands(("C9", "C7"))
    assert c.verdict == "partly reproduced"
    assert f"{b['C9'][2]:.3f} -> {b['C7'][2]:.3f}" in c.reason and b["C7"][2] < b["C9"][2]
    assert round(b["C9"][2], 3) == 0.370 and round(b["C7"][2], 3) == 0.345  # on the 2000-point grid


def test_fig13b_smaller_channel_and_amesim_wording():
    runs = _FakeRuns(PAPER["step_rms_n"])
    c = cs.claim_fig13b_smaller_channel(runs)
    assert c.verdict == "contradicted" and "5.19 N" in c.reason
    rows = [{"case": "fig11_step_0p3mm", "peak_pct": 0.0, "trough_pct": 2.5},
            {"case": "fig11_step_3mm", "peak_pct": 0.0, "trough_pct": 2.5}]
    reason = cs.claim_amesim(rows).reason
    assert "could" in reason and "must" not in reason and "variable-step" in reason


def test_fig12b_decay_factor_claim():
    """kappa = R_eq / (2 I_eq): doubling R_eq doubles kappa, so e^(-kappa t) falls: the paper's sentence is
    contradicted by its own eq. (22)."""
    from fmu_mount.physics.equivalent import EquivalentModel

    e = {k: EquivalentModel.from_mount(paper_mount("C1", eta=eta)) for k, eta in (("base", 0.06), ("x2", 0.12))}
    assert e["x2"].kappa == pytest.approx(2 * e["base"].kappa, rel=1e-12)
    assert e["base"].kappa == pytest.approx(e["base"].R_eq / (2 * e["base"].I_eq), rel=1e-12)


def test_best_window_is_near_the_scenario_duration():
    """The exact model's step RMS matches the paper's nine values best for a window near 0.5-0.6 s (the
    scenario's 0.5 s), where Fig. 13b's order is C2 < C1 < C3, not the paper's."""
    T, err = cs.best_window()
    assert 0.45 <= T <= 0.65 and err[T] < 0.01 and err[0.05] > 0.05
    w = cs.order_windows(("C1", "C2", "C3"))[0.5]
    assert sorted(w, key=w.get) == ["C2", "C1", "C3"]
