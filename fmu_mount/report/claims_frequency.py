"""Claims of the paper's frequency-domain part (sections 2-3: Figs. 2-4, 8, 9, eq. 15) and of its
conclusions (section 5), each computed by its own function, and the section's figures.

Peaks and widths are taken from the exact model on a 2000-point grid over 0.5-50 Hz (0.025 Hz
spacing: peak frequencies to about 0.03 Hz); the FMU rig runs validate that model, and each claim
says how closely.
"""
from __future__ import annotations

import numpy as np

from ..physics import DESIGN_GROUPS, DESIGNS
from ..physics.equivalent import EquivalentModel
from .claims import Claim
from .evidence import (eq15_K33, fine_response, monotonic, paper_mount, peak_of, peak_width, rig_deviation,
                       volume_share)
from .figures import frequency_figure, plt, save
from .markdown import Section, table

__all__ = ["section", "design_peaks", "loss_bands"]


def design_peaks() -> dict:
    """{design: ((peak |K*| N/m, f Hz), (peak loss angle deg, f Hz))}, paper law, exact model."""
    out = {}
    for d in DESIGNS:
        f, K, ang = fine_response(paper_mount(d))
        out[d] = (peak_of(f, K), peak_of(f, ang))
    return out


def loss_bands(designs) -> dict:
    """{design: (peak frequency Hz, half-height width Hz, width / peak frequency)} of the loss angle."""
    out = {}
    for d in designs:
        f, _, ang = fine_response(paper_mount(d))
        _, fp = peak_of(f, ang)
        w = peak_width(f, ang)
        out[d] = (fp, w, w / fp)
    return out


# ------------------------------------------------------------------ section 2
def claims_fig2_flow(runs) -> tuple[Claim, Claim]:
    """Fig. 2 with the paper's own linear decoupler (I_d, R_d of the appendix), and with the assumed
    travel-limited one (a separate row: the paper gives no travel)."""
    m = runs.metrics("fig02_decoupler_flow")
    pts = [f"{f:g} Hz / {A * 1e3:g} mm" for f, A in runs.scenarios["fig02_decoupler_flow"].dwell_points()]
    lim = [volume_share(r) for r in m["limited"]["decoupler_flow_share"]]
    lin = [volume_share(r) for r in m["linear"]["decoupler_flow_share"]]
    test = ("FMU sine dwells of C1; the decoupler's share of the moved volume mean|q_d| / (mean|q_d| + mean "
            "sum|q_i|)")
    statement = "the decoupler flow is negligible at 5 Hz / 3 mm and 15 Hz / 1.5 mm"
    own = Claim("2.1, Fig. 2", statement + " (the paper's decoupler: I_d, R_d of its appendix, eqs. 1-3)",
                test + ", with the paper's linear decoupler", "share " + ", ".join(
                    f"{p} {x:.1%}" for p, x in zip(pts, lin)),
                "contradicted" if min(lin) > 0.5 else "partly reproduced" if max(lin) >= 0.1 else "reproduced",
                f"with its own I_d and R_d the decoupler carries {min(lin):.0%}-{max(lin):.0%} of the moved volume, "
                "the inertia channel the rest" if max(lin) >= 0.1 else "")
    ok = max(lim) < 0.1
    free = runs.mount("fig02_decoupler_flow", "limited").decoupler.free_volume
    limited = Claim("2.1, Fig. 2 (travel-limited decoupler, assumed)", statement, test + ", with a decoupler whose "
                    f"travel is limited (an assumed free volume of {free:.3g} m^3)",
                    "share " + ", ".join(f"{p} {x:.1%}" for p, x in zip(pts, lim)),
                    "partly reproduced" if ok else "not reproduced",
                    (f"holds ({max(lim):.1%} at most) only with a decoupler whose travel is limited, which the paper "
                     "does not give") if ok else f"the limited decoupler still passes {max(lim):.0%}")
    return own, limited


def eq10_printed_ratio(design) -> float:
    """eq. (10)'s I_eq as printed (prod I_i over the sum of the (n-1)-fold products of the R_i) over the
    parallel inertance 1 / sum(1/I_i); the printed value is in kg s^(n-1)/m^4."""
    from itertools import combinations

    chans = paper_mount(design).channels
    n = len(chans)
    I, R = [c.inertance for c in chans], [c.resistance for c in chans]
    printed = np.prod(I) / sum(np.prod(c) for c in combinations(R, n - 1))
    return float(printed * sum(1.0 / i for i in I))


def claim_eq10() -> Claim:
    multi = [d for d in DESIGNS if len(DESIGNS[d]) > 1]
    r = {d: eq10_printed_ratio(d) for d in multi}
    return Claim("3.1, eq. (10)", "I_eq = prod I_i / sum of the (n-1)-fold products of the R_i (as printed; R_eq "
                 "likewise with R)", "eq. (10)'s I_eq as printed against the parallel inertance 1/sum(1/I_i) "
                 "(what eqs. 11-14 need), every multi-channel design", "printed / parallel: " + ", ".join(
                     f"{d} {v:.3g}" for d, v in r.items()), "contradicted",
                 f"the printed I_eq has R in its denominator, so it is in kg s^(n-1)/m^4, not kg/m^4, and its value "
                 f"is {min(r.values()):.3g}-{max(r.values()):.3g} times the parallel inertance; with I in the "
                 "denominator it is 1/sum(1/I_i), the form used here")


def claim_fig2_amplitude(runs) -> Claim:
    rows = runs.response("fig02_amplitude_dependence")
    amps = sorted({r["amplitude_m"] for r in rows})
    by_a = {a: np.array([r["dynamic_stiffness_n_per_m"] for r in rows if r["amplitude_m"] == a]) for a in amps}
    dev = float(np.max(np.abs(by_a[amps[0]] / by_a[amps[-1]] - 1)))
    ok = dev > 0.05
    return Claim("2.1", "small amplitudes: the decoupler acts; large amplitudes: the inertia channel "
                 "(amplitude-dependent stiffness)",
                 "FMU rig sweeps of C1 with the travel-limited decoupler at two amplitudes",
                 f"|K*| differs by up to {dev:.0%} between {amps[0] * 1e3:g} mm and {amps[-1] * 1e3:g} mm",
                 "partly reproduced" if ok else "not reproduced",
                 "only with the assumed travel limit of the decoupler (the paper's linear model has no "
                 "amplitude dependence at all)")


def claim_fig3_4(runs, name, what, increasing) -> Claim:
    cases = runs.cases(name)
    peaks = [((peak_of(f, K)), peak_of(f, a)) for f, K, a in (fine_response(runs.mount(name, c)) for c in cases)]
    kp, kf = [p[0][0] for p in peaks], [p[0][1] for p in peaks]
    ap, af = [p[1][0] for p in peaks], [p[1][1] for p in peaks]
    ok_f = monotonic(kf, increasing) and monotonic(af, increasing)
    ok_p = monotonic(kp, increasing) and monotonic(ap, increasing)
    dk, da = rig_deviation(runs, name)
    verdict = "reproduced" if ok_f and ok_p else ("partly reproduced" if ok_f else "not reproduced")
    return Claim(f"2.2, Fig. {3 if what == 'area' else 4}",
                 f"peaks and peak frequencies of |K*| and loss angle {'increase' if increasing else 'decrease'} "
                 f"with the channel {what}",
                 f"exact K* of C1 with the channel {what} varied ({', '.join(cases)}), validated by the FMU rig",
                 f"|K*| peak at {', '.join(f'{x:.1f}' for x in kf)} Hz, {', '.join(f'{x / 1e3:.0f}' for x in kp)} "
                 f"kN/m; loss-angle peak {', '.join(f'{x:.0f}' for x in ap)} deg (rig within {dk:.2%} / "
                 f"{da:.2f} deg of exact)", verdict,
                 "" if verdict == "reproduced" else ("the frequencies follow the claim, the peak values do not"
                                                     if ok_f else "not monotonic"))


# ------------------------------------------------------------------ section 3.1
def claim_fig8(runs) -> Claim:
    d8 = {}
    for c in ("C6", "C2"):
        m = runs.mount("fig08_k22_k33", c)
        f = np.linspace(1, 50, 500)
        d8[c] = float(np.max(np.abs(EquivalentModel.from_mount(m).dynamic_stiffness(f) / m.dynamic_stiffness(f) - 1)))
    return Claim("3.1, Fig. 8", "the K22 (equivalent model) and K33 (block diagram) curves are the same",
                 "max |K22 - K*| / |K*| over 1-50 Hz, K* the exact model of eqs. (4)-(6)",
                 f"C6 {d8['C6']:.1%}, C2 {d8['C2']:.1%}", "partly reproduced" if d8["C6"] < 0.1 else "not reproduced",
                 "close, not the same: K22 neglects C_L and B_r (B_r w = 31 kN/m at 50 Hz)")


def eq15_deviation(design, corrected) -> float:
    """max |K33 - K*| / |K*| over 1-50 Hz with B_r = 0 (eq. 15's own assumption)."""
    m = paper_mount(design, B_r=0.0)
    f = np.geomspace(1.0, 50.0, 200)
    return float(np.max(np.abs(eq15_K33(m, f, corrected=corrected) / m.dynamic_stiffness(f) - 1)))


def claim_eq15() -> Claim:
    two = [d for d in DESIGNS if len(DESIGNS[d]) == 2]
    printed = {d: eq15_deviation(d, False) for d in two}
    fixed = {d: eq15_deviation(d, True) for d in two}
    ok = max(fixed.values()) < 1e-12
    return Claim("3.1, eq. (15)", "K33 of Singh et al.'s block diagram for two channels is eq. (15)",
                 "eq. (15) as printed and with C_L (I1 + I2) moved from A0 to A1, against the exact K* with "
                 "B_r = 0, max relative deviation over 1-50 Hz, for every two-channel design",
                 "as printed: " + ", ".join(f"{d} {v:.0%}" for d, v in printed.items()) + "; corrected: "
                 + ", ".join(f"{d} {v:.1e}" for d, v in fixed.items()),
                 "partly reproduced" if ok else "not reproduced",
                 "one misplaced group: C_L (I1 + I2) is printed in A0 instead of A1 (it makes A0 add s^2 to "
                 "s units); with it moved, eq. (15) equals the exact K* to rounding")


# ------------------------------------------------------------------ section 3.2
def claim_fig9a(runs, pk, pa) -> Claim:
    dk, da = rig_deviation(runs, "fig09_designs")
    ok = pk["C6"][1] > pk["C1"][1] and pk["C6"][0] > pk["C1"][0] and pa["C6"][0] > pa["C1"][0]
    return Claim.judged("3.2, Fig. 9a", "peaks and peak frequencies rise with the number of channels of equal area "
                        "(C1 -> C6)", "exact K* of C1 and C6 (fine grid), validated by the FMU rig",
                        f"C1 {pk['C1'][0] / 1e3:.0f} kN/m at {pk['C1'][1]:.1f} Hz, C6 {pk['C6'][0] / 1e3:.0f} kN/m at "
                        f"{pk['C6'][1]:.1f} Hz; loss-angle peaks {pa['C1'][0]:.0f} / {pa['C6'][0]:.0f} deg (rig within "
                        f"{dk:.2%} / {da:.2f} deg of exact)", ok,
                        "the peaks do not rise")


def claim_fig9b_low() -> Claim:
    low = np.linspace(1, 5, 20)
    K1, K3 = (paper_mount(d).dynamic_stiffness(low) for d in ("C1", "C3"))
    ok = bool(np.all(np.abs(K3) > np.abs(K1)) and np.all(np.angle(K3) > np.angle(K1)))
    return Claim.judged("3.2, Fig. 9b", "C3 (the same total area as C1) has the larger stiffness and loss angle at "
                        "low frequency", "exact K* of C1 and C3 at 1-5 Hz",
                        f"|K*| C3/C1 = {np.min(np.abs(K3) / np.abs(K1)):.3f}-{np.max(np.abs(K3) / np.abs(K1)):.3f}, "
                        f"loss angle C3 - C1 = {np.degrees(np.min(np.angle(K3) - np.angle(K1))):.1f}-"
                        f"{np.degrees(np.max(np.angle(K3) - np.angle(K1))):.1f} deg", ok,
                        "C3 is not stiffer at 1-5 Hz")


def claim_fig9b_small(pk) -> Claim:
    shift2, shift6 = abs(pk["C2"][1] - pk["C1"][1]), abs(pk["C6"][1] - pk["C1"][1])
    ok = shift2 < shift6
    return Claim.judged("3.2, Fig. 9b", "adding an A_i/2 channel (C2) changes the dynamics less than adding an A_i "
                        "channel (C6)", "shift of the |K*| peak frequency from C1's, exact K*",
                        f"C2 {shift2:.1f} Hz, C6 {shift6:.1f} Hz", ok,
                        "C2 shifts the peak more")


def claim_peak_rises(where, statement, designs, pk) -> Claim:
    """The |K*| peak frequency rises along ``designs`` (``pk``: {design: (peak, frequency)})."""
    fs = [pk[d][1] for d in designs]
    return Claim.judged(where, statement, "|K*| peak frequency, exact K*",
                        ", ".join(f"{d} {f:.1f} Hz" for d, f in zip(designs, fs)), monotonic(fs), "not monotonic")


def claim_broaden(where, statement, designs) -> Claim:
    b = loss_bands(designs)
    wider = monotonic([b[d][1] for d in designs])
    rel_wider = monotonic([b[d][2] for d in designs])
    verdict = "reproduced" if wider and rel_wider else ("partly reproduced" if wider else "not reproduced")
    first, last = designs[0], designs[-1]
    reason = {"reproduced": "",
              "partly reproduced": f"the band widens in Hz ({b[first][1]:.2f} -> {b[last][1]:.2f} Hz) only because "
                                   f"it moves up ({b[first][0]:.1f} -> {b[last][0]:.1f} Hz); relative to its centre "
                                   f"frequency it narrows ({b[first][2]:.3f} -> {b[last][2]:.3f})",
              "not reproduced": f"the band does not widen ({b[first][1]:.2f} -> {b[last][1]:.2f} Hz)"}[verdict]
    return Claim(where, statement, "half-height width of the loss-angle peak (Hz, and relative to the peak "
                 f"frequency), exact K* of {', '.join(designs)}",
                 "; ".join(f"{d} {b[d][1]:.2f} Hz wide at {b[d][0]:.1f} Hz ({b[d][2]:.2f})" for d in designs),
                 verdict, reason)


def claim_fig9d(pk, pa) -> Claim:
    ok = all(pk[d][0] > pk["C5"][0] and pa[d][0] > pa["C5"][0] for d in ("C7", "C8"))
    return Claim.judged("3.2, Fig. 9d", "adding a channel to the long-and-short pair C5 (C7: one more short, C8: one "
                        "more long) raises the peak |K*| and loss angle", "peaks of the exact K* of C5, C7, C8",
                        "peak |K*| " + ", ".join(f"{d} {pk[d][0] / 1e3:.0f} kN/m" for d in ("C5", "C6", "C7", "C8"))
                        + "; peak loss angle " + ", ".join(f"{d} {pa[d][0]:.0f} deg" for d in ("C5", "C6", "C7", "C8")),
                        ok,
                        "a peak does not rise")


# ------------------------------------------------------------------ section 5
def channel_dissipation_share(design="C1", f_band=(1.0, 20.0)) -> tuple[float, float]:
    """(min, max) over ``f_band`` of the channels' share of the dissipated energy per cycle,
    (Im K* - B_r w) / Im K* (the rest is the rubber's B_r w), decoupler off."""
    m = paper_mount(design)
    f = np.linspace(*f_band, 200)
    K = m.dynamic_stiffness(f)
    share = (K.imag - m.params.B_r * 2 * np.pi * f) / K.imag
    return float(share.min()), float(share.max())


def claim_conclusion_channels(runs) -> Claim:
    lo, hi = channel_dissipation_share()
    lin = max(volume_share(r) for r in runs.metrics("fig02_decoupler_flow")["linear"]["decoupler_flow_share"])
    return Claim("5, conclusion 1", "low-frequency isolation relies mainly on the inertia channel",
                 "channels' share of the energy dissipated per cycle, (Im K* - B_r w)/Im K*, C1 at 1-20 Hz; and "
                 "the decoupler's share of the moved volume with the paper's linear decoupler (Fig. 2 dwells)",
                 f"channels {lo:.0%}-{hi:.0%} of the dissipation without a decoupler; the linear decoupler passes "
                 f"up to {lin:.0%} of the volume", "partly reproduced",
                 "true of the mount without a decoupler or with a travel-limited one (an assumption); the "
                 "paper's linear decoupler would short-circuit the channel")


def claim_conclusion_structure(pk) -> Claim:
    fs = [v[1] for v in pk.values()]
    return Claim("5, conclusion 2", "the channels' structural parameters directly affect the mount's dynamics",
                 "|K*| peak frequencies of the nine designs (exact K*) and Figs. 3-4",
                 f"peak frequencies {min(fs):.1f}-{max(fs):.1f} Hz over the nine designs", "reproduced")


# ------------------------------------------------------------------ the section
def _flow_table(runs) -> str:
    s = runs.scenarios["fig02_decoupler_flow"]
    m = runs.metrics("fig02_decoupler_flow")
    rows = []
    for case in runs.cases("fig02_decoupler_flow"):
        for (f, A), r in zip(s.dwell_points(), m[case]["decoupler_flow_share"]):
            rows.append((case, f"{f:g}", f"{A * 1e3:g}", f"{r:.3g}", f"{volume_share(r):.1%}"))
    return table(("decoupler", "f (Hz)", "A (mm)", "flow ratio mean|q_d| / mean sum|q_i|",
                  "decoupler share of the moved volume"), rows)


def _fig2_flows(runs, figs) -> str:
    """Flows of the Fig. 2 dwells: the assumed travel-limited decoupler (top) and the paper's linear one
    (bottom), one legend per row beside the panels."""
    pyplot = plt()
    name = "fig02_decoupler_flow"
    s = runs.scenarios[name]
    rows = (("limited", "travel-limited decoupler (assumed)"), ("linear", "the paper's linear decoupler (I_d, R_d)"))
    fig, axes = pyplot.subplots(len(rows), 2, figsize=(12, 6.4), squeeze=False)
    for r, (case, what) in enumerate(rows):
        ts = runs.series(name, case)
        for ax, (f, A) in zip(axes[r], s.dwell_points()):
            sel = ts["frequency_hz"] == f
            ax.plot(ts["time"][sel], ts["q_channel[1]"][sel] * 1e6, label="inertia channel q_1 (cm^3/s)")
            ax.plot(ts["time"][sel], ts["q_d"][sel] * 1e6, label="decoupler q_d (cm^3/s)")
            ax.set(xlabel="time (s)", ylabel="flow (cm^3/s)", title=f"Fig. 2: C1, {f:g} Hz, A = {A * 1e3:g} mm, {what}")
            ax.title.set_fontsize(8)
            ax.grid(True, alpha=0.3)
        axes[r, -1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return save(fig, figs / "fig02_flows.png")


EQ15 = ("K33(s) = K_r + A_p^2 (B3 s^3 + B2 s^2 + B1 s + B0) / (A3 s^3 + A2 s^2 + A1 s + A0), with\n"
        "A3 = I1 I2 C_u C_L, A2 = C_u C_L (I1 R2 + I2 R1),\n"
        "A1 = C_u C_L R1 R2 + (C_u + C_L)(I1 + I2)   [printed: C_u C_L R1 R2 + C_u I1 + C_u I2],\n"
        "A0 = (C_u + C_L)(R1 + R2)                   [printed: C_u R1 + C_u R2 + C_L I1 + C_L I2 + C_L R1 + C_L R2],\n"
        "B3 = C_L I1 I2, B2 = C_L (I1 R2 + I2 R1), B1 = C_L R1 R2 + I1 + I2, B0 = R1 + R2  (as printed)")


def section(runs, figs) -> Section:
    pk_pa = design_peaks()
    pk = {d: v[0] for d, v in pk_pa.items()}
    pa = {d: v[1] for d, v in pk_pa.items()}
    claims = (*claims_fig2_flow(runs), claim_fig2_amplitude(runs),
              claim_fig3_4(runs, "fig03_channel_area", "area", True),
              claim_fig3_4(runs, "fig04_channel_length", "length", False),
              claim_fig8(runs), claim_eq10(), claim_eq15(), claim_fig9a(runs, pk, pa), claim_fig9b_low(), claim_fig9b_small(pk),
              claim_peak_rises("3.2, Fig. 9c", "more long channels (C1 -> C6 -> C9) shift the characteristic",
                               ("C1", "C6", "C9"), pk),
              claim_broaden("3.2, Fig. 9c", "more long channels (C1 -> C6 -> C9) broaden the characteristic "
                            "(broadband isolation)", ("C1", "C6", "C9")),
              claim_fig9d(pk, pa),
              claim_broaden("3.2, Fig. 9e", "more short channels (C9 -> C8 -> C7) achieve broadband tuning",
                            ("C9", "C8", "C7")),
              claim_conclusion_channels(runs), claim_conclusion_structure(pk),
              claim_broaden("5, conclusions (last sentence)", "more inertia channels broaden the low-frequency "
                            "characteristics",
                            ("C1", "C5", "C7")))
    names = [_fig2_flows(runs, figs)]
    a = runs.scenarios["fig02_amplitude_dependence"].excitation.amplitude_m
    names.append(frequency_figure(runs, "fig02_amplitude_dependence", runs.cases("fig02_amplitude_dependence"),
                                  "Fig. 2 (amplitude): C1 with the travel-limited decoupler, amplitudes "
                                  + " and ".join(f"{x * 1e3:g} mm" for x in a), figs / "fig02_amplitude.png"))
    for name, what in (("fig03_channel_area", "channel area A (m^2)"),
                       ("fig04_channel_length", "channel length L (m)")):
        cases = runs.cases(name)
        A = runs.scenarios[name].excitation.amplitude_m
        names.append(frequency_figure(runs, name, cases, f"Fig. {name[4]}: C1 with the {what} varied, "
                                      f"amplitude {A * 1e3:g} mm", figs / f"{name[:5]}.png",
                                      labels={c: c.replace("=", " = ") + (" m^2" if "A=" in c else " m")
                                              for c in cases}))
    A8 = runs.scenarios["fig08_k22_k33"].excitation.amplitude_m
    names.append(frequency_figure(runs, "fig08_k22_k33", ["C6", "C2"], f"Fig. 8: C6 and C2, K22 (dashed) vs exact "
                                  f"K33 (line) vs FMU rig (dots), amplitude {A8 * 1e3:g} mm", figs / "fig08.png",
                                  equivalent=True))
    A9 = runs.scenarios["fig09_designs"].excitation.amplitude_m
    for g, ds in DESIGN_GROUPS.items():
        names.append(frequency_figure(runs, "fig09_designs", list(ds), f"Fig. 9({g}): {', '.join(ds)}, "
                                      f"amplitude {A9 * 1e3:g} mm", figs / f"fig09{g}.png"))
    bands = loss_bands(DESIGNS)
    md = "\n".join([
        "### Fig. 2: the decoupler's flow", "",
        "The rig's flow ratio is mean|q_d| / mean(sum|q_i|) over the measured cycles; the share of the moved "
        "volume that passes the decoupler is ratio / (1 + ratio).", "", _flow_table(runs), "",
        "### Eq. (15), corrected", "",
        "Multiplying the exact K* (B_r = 0) by (I1 s + R1)(I2 s + R2) gives eq. (15) with one group moved "
        "(C_L (I1 + I2) from A0 to A1):", "", "```", EQ15, "```", "",
        table(("design", "eq. (15) as printed: max rel. deviation", "corrected: max rel. deviation"),
              [(d, f"{100 * eq15_deviation(d, False):.0f} %", f"{eq15_deviation(d, True):.1e}")
               for d in DESIGNS if len(DESIGNS[d]) == 2]), "",
        "### Loss-angle peaks of the nine designs (exact K*, 'paper' law)", "",
        table(("design", "peak |K*| (kN/m)", "at (Hz)", "peak loss angle (deg)", "at (Hz)", "half-height width (Hz)",
               "width / peak frequency"),
              [(d, f"{pk[d][0] / 1e3:.0f}", f"{pk[d][1]:.2f}", f"{pa[d][0]:.1f}", f"{pa[d][1]:.2f}",
                f"{bands[d][1]:.2f}", f"{bands[d][2]:.3f}") for d in DESIGNS]), "",
        *[f"![{n}](figures/{n})" for n in names],
    ])
    return Section("Frequency responses (Figs. 2-4, 8, 9; eq. 15) and the conclusions of section 5", md, claims,
                   tuple(names))
