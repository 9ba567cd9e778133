"""Claims of the paper's road-excitation part (section 4.3: Figs. 15, 16 and its three conclusions), each
computed by its own function, and the section's tables and figures.

The paper defines neither T_a nor T_xe-yc.  Ours: ``T_a = RMS(a_e)/RMS(a_c)`` (engine over body
acceleration), ``T_xe-yc = RMS(x_e - y_c)/RMS(y_c)``.  Alternatives tried, each from the same FMU runs
after ``discard_s``: body over engine ``RMS(a_c)/RMS(a_e)``; road over engine ``RMS(h'')/RMS(a_e)``
(h'' by central differences of the sampled road, 2nd order; its RMS is set by the generator's upper
band edge, since the acceleration PSD of an n^-2 road grows as n^2); ``RMS(y_c)/RMS(x_e - y_c)``.
Rankings are compared with Spearman's rho and Kendall's tau (ties averaged: C4 = C8 and C5 = C9
exactly in a linear model).  Lower T_xe-yc is read as better isolation, as the paper does in Fig. 16e.

Fig. 15: the road's PSD ``G_d(n) = V S(f)`` at ``n = f/V`` from a Welch estimate of the FMU's h(t),
against the ISO 8608 class band (the class centre G_d(n0) (n/n0)^-2, bounds a factor 2 either side).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from ..physics import DESIGN_GROUPS, DESIGNS, psd
from .claims import Claim
from .evidence import PAPER, order_text, rank_agreement
from .figures import plt, save
from .markdown import Section, table

__all__ = ["section", "transmissibilities", "DEFINITIONS", "follows_order", "road_psd"]

ROAD = "fig16_road_designs"
DEFINITIONS = {  # key: (label, function of the windowed series)
    "T_a": ("T_a = RMS(a_e)/RMS(a_c) (ours)", lambda s: _rms(s["a_e"]) / _rms(s["a_c"])),
    "T_a_body_over_engine": ("RMS(a_c)/RMS(a_e) (body over engine)", lambda s: _rms(s["a_c"]) / _rms(s["a_e"])),
    "T_a_road_over_engine": ("RMS(h'')/RMS(a_e) (road over engine)", lambda s: _rms(s["hdd"]) / _rms(s["a_e"])),
    "T_xe_yc": ("T_xe-yc = RMS(x_e - y_c)/RMS(y_c) (ours)", lambda s: _rms(s["x_e"] - s["y_c"]) / _rms(s["y_c"])),
    "T_xe_yc_inverse": ("RMS(y_c)/RMS(x_e - y_c)", lambda s: _rms(s["y_c"]) / _rms(s["x_e"] - s["y_c"])),
}


def _rms(y) -> float:
    return float(np.sqrt(np.mean(np.asarray(y) ** 2)))


def transmissibilities(runs) -> dict:
    """{definition key: {design: value}} for :data:`DEFINITIONS`, from the FMU runs after discard_s."""
    s = runs.scenarios[ROAD]
    out = {k: {} for k in DEFINITIONS}
    for d in runs.cases(ROAD):
        ts = runs.series(ROAD, d)
        t = ts["time"]
        dt = float(t[1] - t[0])
        keep = t >= s.excitation.discard_s - 1e-12
        w = {k: ts[k][keep] for k in ("a_e", "a_c", "x_e", "y_c")}
        w["hdd"] = np.gradient(np.gradient(ts["h"], dt), dt)[keep]
        for k, (_, fn) in DEFINITIONS.items():
            out[k][d] = fn(w)
    return out


def follows_order(values: dict, reference: dict, rel_tie: float = 1e-6, reverse: bool = False) -> bool:
    """True if ``values`` never decrease (increase, with ``reverse``) along the designs sorted by
    ``reference``; values equal to ``rel_tie`` count as ties (identical designs)."""
    keys = sorted(reference, key=reference.get)
    v = [values[k] for k in keys]
    for a, b in zip(v, v[1:]):
        tie = abs(b - a) <= rel_tie * max(abs(a), abs(b))
        if not tie and ((b < a) != reverse):
            return False
    return True


# ------------------------------------------------------------------ claims
def _ta_claim(where, statement, test, T, names) -> Claim:
    """A T_a claim: the paper does not define T_a, so it cannot be evaluated; what our definition (engine over
    body) and its inverse (body over engine) give is reported as an observation."""
    ours, body = T["T_a"], T["T_a_body_over_engine"]
    res = ("T_a " + ", ".join(f"{d} {ours[d]:.3f}" for d in names) + "; RMS(a_c)/RMS(a_e) "
           + ", ".join(f"{d} {body[d]:.3f}" for d in names))
    held = [label for label, v in (("engine over body", ours), ("body over engine", body)) if test(v)]
    ratio = f"{names[1]}/{names[0]} = {ours[names[1]] / ours[names[0]]:.3f} (engine over body), " \
            f"{body[names[1]] / body[names[0]]:.3f} (body over engine)"
    return Claim(where, statement, "our T_a (engine over body acceleration) and its inverse RMS(a_c)/RMS(a_e), FMU "
                 "co-simulation (class C, 20 m/s)", res, "cannot be evaluated",
                 f"the paper does not define T_a: {ratio}; the statement holds for "
                 + (" and ".join(held) if held else "neither") + ", and choosing after the fact the definition "
                 "whose ranking matches would be circular, so this is an observation, not a test")


def _tx_claim(where, statement, test, T, designs) -> Claim:
    tx = T["T_xe_yc"]
    ok = test(tx)
    return Claim.judged(where, statement, "our T_xe-yc from the FMU co-simulation (class C, 20 m/s)",
                        "T_xe-yc " + ", ".join(f"{d} {tx[d]:.4f}" for d in designs), ok,
                        "our T_xe-yc is not ordered so")


def claims_fig16(T) -> list[Claim]:
    P = PAPER["T_a"]
    out = [
        _ta_claim("4.3, Fig. 16a", "more channels of constant area (C1 -> C4, C6) lower T_a",
                  lambda v: v["C4"] < v["C1"] and v["C6"] < v["C1"], T, ("C1", "C4", "C6")),
        _tx_claim("4.3, Fig. 16a", "more channels of constant area raise T_xe-yc, short channels (C4) most",
                  lambda v: v["C4"] > v["C6"] > v["C1"], T, ("C1", "C4", "C6")),
        _ta_claim("4.3, Fig. 16b", "adding a small channel (C1 -> C2) lowers T_a", lambda v: v["C2"] < v["C1"], T,
                  ("C1", "C2")),
        _tx_claim("4.3, Fig. 16b", "adding a small channel (C1 -> C2) raises T_xe-yc", lambda v: v["C2"] > v["C1"], T,
                  ("C1", "C2")),
        _tx_claim("4.3, Fig. 16b", "more channels of the same total area (C1 -> C3) lower T_xe-yc",
                  lambda v: v["C3"] < v["C1"], T, ("C1", "C3")),
    ]
    c3 = _ta_claim("4.3, Fig. 16b", "more channels of the same total area (C1 -> C3) raise T_a",
                   lambda v: v["C3"] > v["C1"], T, ("C1", "C3"))
    if not P["C3"] > P["C1"]:
        c3 = Claim(c3.where, c3.statement, c3.test, c3.result, "contradicted",
                   f"the paper's own values contradict it: T_a C3 {P['C3']} < C1 {P['C1']}")
    out.append(c3)
    out += [
        _ta_claim("4.3, Fig. 16c", "more long channels (C1 -> C6 -> C9) lower T_a",
                  lambda v: v["C1"] > v["C6"] > v["C9"], T, ("C1", "C6", "C9")),
        _tx_claim("4.3, Fig. 16c", "more long channels (C1 -> C6 -> C9) raise T_xe-yc",
                  lambda v: v["C1"] < v["C6"] < v["C9"], T, ("C1", "C6", "C9")),
        _tx_claim("4.3, Fig. 16d", "of C5-C8, the designs with short channels (C5, C7, C8) isolate worse (higher "
                  "T_xe-yc) than C6", lambda v: min(v["C5"], v["C7"], v["C8"]) > v["C6"], T, ("C5", "C6", "C7", "C8")),
        _tx_claim("4.3, Fig. 16e", "C9 isolates best and C7 worst of C7, C8, C9 (by T_xe-yc)",
                  lambda v: v["C9"] < v["C8"] < v["C7"], T, ("C7", "C8", "C9")),
        _tx_claim("4.3, conclusion 1", "more channels of constant area worsen the low-frequency isolation",
                  lambda v: v["C1"] < v["C6"] < v["C9"], T, ("C1", "C6", "C9")),
        _tx_claim("4.3, conclusion 2", "more channels of the same total area improve the low-frequency isolation",
                  lambda v: v["C3"] < v["C1"], T, ("C1", "C3")),
        _tx_claim("4.3, conclusion 3", "more short channels among the same number worsen the low-frequency "
                  "isolation", lambda v: v["C9"] < v["C8"] < v["C7"], T, ("C7", "C8", "C9")),
    ]
    return out


def claim_rank_xe(T) -> Claim:
    ours, paper = T["T_xe_yc"], PAPER["T_xe_yc"]
    rho, tau = rank_agreement(ours, paper)
    ok = follows_order(ours, paper)
    return Claim.judged("4.3, Fig. 16", "the T_xe-yc ranking of the nine designs",
                        "order of our T_xe-yc along the paper's (ties: designs identical in a linear model); "
                        "Spearman rho, Kendall tau",
                        f"ours {order_text(ours)}; paper {order_text(paper)}; rho {rho:.3f}, tau {tau:.3f}", ok,
                        "the orders differ beyond the identical pairs")


def claim_rank_ta(T) -> Claim:
    ours, paper = T["T_a"], PAPER["T_a"]
    rho, tau = rank_agreement(ours, paper)
    rb, tb = rank_agreement(T["T_a_body_over_engine"], paper)
    rr, _ = rank_agreement(T["T_a_road_over_engine"], paper)
    reversed_ = follows_order(ours, paper, reverse=True)
    return Claim("4.3, Fig. 16", "the T_a ranking of the nine designs", "order of our T_a along the paper's; "
                 "Spearman rho and Kendall tau for ours and the alternative definitions",
                 f"ours {order_text(ours)}; paper {order_text(paper)}; ours rho {rho:.3f}, tau {tau:.3f}; body over "
                 f"engine rho {rb:.3f}, tau {tb:.3f}; road over engine rho {rr:.3f}", "cannot be evaluated",
                 ("ours is the paper's order reversed" if reversed_ else "ours is nearly the paper's order reversed")
                 + f" (rho {rho:.3f}) and body over engine ranks like the paper's (rho {rb:.3f}), but the paper does "
                   "not define T_a, and a definition chosen because its ranking matches cannot test the ranking: "
                   "an observation")


def claim_values(T) -> Claim:
    def rng(v):
        return f"{min(v.values()):.3g}-{max(v.values()):.3g}"

    ro = T["T_a_road_over_engine"]
    return Claim("4.3, Fig. 16", "values of T_a (25.5-39.2) and T_xe-yc (0.257-0.761)",
                 "our definitions and the alternatives, FMU co-simulation (class C, 20 m/s; quarter-car values "
                 "assumed: the paper gives none)",
                 f"T_a {rng(T['T_a'])}; body over engine {rng(T['T_a_body_over_engine'])}; road over engine "
                 f"{rng(ro)} (C1 {ro['C1']:.1f} vs the paper's {PAPER['T_a']['C1']}); T_xe-yc {rng(T['T_xe_yc'])}; "
                 f"its inverse {rng(T['T_xe_yc_inverse'])}",
                 "cannot be evaluated",
                 f"the paper publishes neither its quarter car's values nor its metrics' definitions: with assumed "
                 f"values and our definitions T_a is {rng(T['T_a'])} against the paper's "
                 f"{rng(PAPER['T_a'])} and T_xe-yc {rng(T['T_xe_yc'])} against {rng(PAPER['T_xe_yc'])}; no "
                 "definition tried gives both sizes")


def eq23_engine_mode_damping(printed: bool) -> tuple[float, float]:
    """(frequency Hz, damping ratio) of the engine mode of eq. (23) with the rubber alone (F = A_p p1 left out),
    the default quarter car and the appendix K_r, B_r; ``printed``: the body row's + B_r (x_e' - y_c') as
    printed, else - B_r (equal and opposite to the engine row's)."""
    from ..physics import MountParameters, QuarterCarParameters

    q, m = QuarterCarParameters(), MountParameters()
    M = np.diag([q.M_e, q.M_b, q.M_w])
    K = np.array([[m.K_r, -m.K_r, 0], [-m.K_r, m.K_r + q.K_u, -q.K_u], [0, -q.K_u, q.K_u + q.K_t]])
    sign = 1.0 if printed else -1.0
    C = np.array([[m.B_r, -m.B_r, 0], [sign * m.B_r, -sign * m.B_r + q.B_u, -q.B_u], [0, -q.B_u, q.B_u]])
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    ev, vec = np.linalg.eig(A)
    k = max((i for i in range(6) if ev[i].imag > 0), key=lambda i: abs(vec[0, i]) / np.linalg.norm(vec[:3, i]))
    return float(ev[k].imag / (2 * np.pi)), float(-ev[k].real / abs(ev[k]))


def claim_eq23_sign() -> Claim:
    """eq. (23) as printed: the body row's B_r term has the engine row's sign (Newton's third law: opposite)."""
    from ..physics import MountParameters

    B_r = MountParameters().B_r
    # the sign moves the damping, not the frequency (12.09 Hz either way, 1e-4 relative apart): one frequency is stated
    (f_p, z_p), (_, z_c) = eq23_engine_mode_damping(True), eq23_engine_mode_damping(False)
    return Claim("4.3, eq. (23)", "the quarter car with the mount: the body row carries + B_r (x_e' - y_c')",
                 "the rubber forces of the engine and body rows as printed (equal and opposite forces sum to 0); "
                 "the engine mode of eq. (23) with the rubber alone (fluid force left out), default quarter car, "
                 "printed and corrected sign",
                 f"B_r terms sum to {2 * B_r:g} N s/m x (x_e' - y_c'); engine mode {f_p:.2f} Hz, damping ratio "
                 f"{z_p:.4f} as printed, {z_c:.4f} corrected", "contradicted",
                 f"the B_r terms do not cancel: the printed rows make a net force {2 * B_r:g} N s/m x (x_e' - y_c') "
                 f"from an internal element (momentum is not conserved) and cut the engine mode's damping ratio from "
                 f"{z_c:.4f} to {z_p:.4f}; the body row must read - B_r (x_e' - y_c'), as our QuarterCar does")


def claim_short_channels(T) -> Claim:
    """The step (Fig. 13e) and the road (Fig. 16e, conclusion 3) conclusions on short channels, on the paper's
    own numbers beside ours."""
    P, X = PAPER["step_rms_n"], PAPER["T_xe_yc"]
    ds = ("C7", "C8", "C9")  # 2, 1, 0 short channels among three
    step_better = P["C7"] < P["C8"] < P["C9"]
    road_worse = X["C7"] > X["C8"] > X["C9"]
    ours = T["T_xe_yc"]
    return Claim("4.2, Fig. 13e; 4.3, Fig. 16e and conclusion 3", "more short channels among the same number "
                 "improve the isolation (step, Fig. 13e) and reduce it (road, Fig. 16e and conclusion 3)",
                 "the paper's own step RMS and T_xe-yc of C7, C8, C9 (two, one, no short channels); our T_xe-yc "
                 "beside them", "step RMS " + " < ".join(f"{d} {P[d]}" for d in ds) + " N; T_xe-yc "
                 + " > ".join(f"{d} {X[d]}" for d in ds) + "; ours T_xe-yc " + ", ".join(f"{d} {ours[d]:.4f}"
                                                                                       for d in ds),
                 "contradicted" if step_better and road_worse else "partly reproduced",
                 "the paper concludes both ways about the same low-frequency large-amplitude isolation: by its step "
                 f"RMS short channels help (C7 {P['C7']} < C9 {P['C9']} N), by its road T_xe-yc they hurt (C7 "
                 f"{X['C7']} > C9 {X['C9']}); each is a property of one excitation and metric, neither of short "
                 "channels")


def road_with_losses(runs, designs=("C4", "C8"), duration_s=5.0, dt=1e-3) -> dict:
    """{(label, design): {"T_a", "T_xe_yc"}} of the Fig. 16 quarter car on the same road over its first
    ``duration_s`` (after its discard time), for the linear mount (exact, :func:`simulate_coupled`) and with
    the nvh set's channel terms (quadratic loss K and the cavitation limit; fixed-step RK4 of ``dt`` on
    :func:`coupled_rhs`, the road sampled at the half steps)."""
    from ..physics import (RK4, HarmonicRoad, QuarterCar, QuarterCarParameters, RoadSpec, coupled_rhs, integrate,
                           parameter_set, simulate_coupled)
    from ..physics.metrics import T_a, T_xe_yc

    s = runs.scenarios[ROAD]
    car = QuarterCar(QuarterCarParameters(**s.car))
    road = HarmonicRoad(RoadSpec(**s.road))
    n = int(round(duration_s / dt))
    half = np.arange(2 * n + 1) * (dt / 2)
    h, hdot = road.height(half), road.rate(half)
    t = half[::2]
    keep = t >= min(s.excitation.discard_s, duration_s / 4) - 1e-12
    nvh = parameter_set("nvh")
    K = nvh["channel_loss_coefficient"]
    losses = (f"K = {K:g} + cavitation", {"channel_loss_coefficient": K, "cavitation": nvh["cavitation"]})
    out = {}
    for d in designs:
        r = simulate_coupled(car, runs.mount(ROAD, d), t, h[::2], hdot[::2])
        out["linear", d] = {"T_a": T_a(r["a_e"][keep], r["a_c"][keep]),
                            "T_xe_yc": T_xe_yc(r["x_e"][keep], r["y_c"][keep])}
        m = runs.mount(ROAD, d, **losses[1])
        f = coupled_rhs(car, m)

        def g(tk, Y, f=f):
            k = int(round(2 * tk / dt))
            return f(tk, Y, h[k], hdot[k])

        _, Y = integrate(g, np.zeros(car.n_states + m.n_states), 0.0, dt, n, RK4)
        acc = np.array([g(tk, Y[k])[3:5] for k, tk in enumerate(t)])
        out[losses[0], d] = {"T_a": T_a(acc[keep, 0], acc[keep, 1]), "T_xe_yc": T_xe_yc(Y[keep, 0], Y[keep, 1])}
    return out


def claim_pairs_road(runs) -> Claim:
    """C4 against C8 on the road, linear and with the channel losses (the paper: different values)."""
    r = road_with_losses(runs)
    labels = list(dict.fromkeys(k[0] for k in r))
    P = {k: PAPER[k]["C4"] - PAPER[k]["C8"] for k in ("T_a", "T_xe_yc")}
    diff = {lab: {k: r[lab, "C4"][k] - r[lab, "C8"][k] for k in ("T_a", "T_xe_yc")} for lab in labels}
    rel = {lab: diff[lab]["T_xe_yc"] / r[lab, "C8"]["T_xe_yc"] for lab in labels}
    lossy = labels[-1]
    same_sign = diff[lossy]["T_xe_yc"] * P["T_xe_yc"] > 0
    prel = P["T_xe_yc"] / PAPER["T_xe_yc"]["C8"]
    window = runs.scenarios[ROAD]
    return Claim("4.3, Fig. 16 (with losses)", "C4 and C8 differ on the road (paper: T_a 26.3253 vs 25.9575, "
                 "T_xe-yc 0.7309 vs 0.7343), which the linear model cannot give (identical banks)",
                 f"the Fig. 16 quarter car on the same class {window.road['road_class']} road, first 5 s (1 s "
                 "discarded), C4 and C8 linear (exact) and with the quadratic loss and the cavitation limit (RK4, "
                 "1 ms); our T_xe-yc (T_a reported, undefined by the paper)",
                 "; ".join(f"{lab}: T_xe-yc C4 - C8 = {diff[lab]['T_xe_yc']:+.3g} ({100 * rel[lab]:+.1f} %), T_a "
                           f"C4 - C8 = {diff[lab]['T_a']:+.3g}" for lab in labels)
                 + f" (paper: T_xe-yc {P['T_xe_yc']:+.4f} ({100 * prel:+.1f} %), T_a {P['T_a']:+.4f})",
                 "partly reproduced" if same_sign else "not reproduced",
                 (f"with the losses on, C4 and C8 differ on the road too, with the paper's sign in T_xe-yc "
                  f"({100 * rel[lossy]:+.1f} % against its {100 * prel:+.1f} %), but the size depends on the assumed "
                  "loss coefficient and quarter car") if same_sign else
                 (f"with the losses on, C4 - C8 in T_xe-yc is {100 * rel[lossy]:+.1f} %, the other sign than the "
                  f"paper's {100 * prel:+.1f} %"))


def road_psd(runs):
    """(n cycles/m, G_d m^3 measured, G_d ISO class centre, fraction of bins 0.05-2 cycles/m inside the
    class band) of the FMU road of the Fig. 16 run."""
    s = runs.scenarios[ROAD]
    ts = runs.series(ROAD, runs.cases(ROAD)[0])
    t, h = ts["time"], ts["h"]
    dt, V = float(t[1] - t[0]), s.road["speed"]
    f, S = signal.welch(h, fs=1.0 / dt, nperseg=min(4096, h.size))  # Hann, 50 % overlap, one-sided density
    n, G = f[1:] / V, V * S[1:]
    centre = psd(n, s.road["road_class"])
    band = (n >= 0.05) & (n <= 2.0)
    inside = float(np.mean((G[band] >= centre[band] / 2) & (G[band] <= 2 * centre[band])))
    return n, G, centre, inside


def claim_fig15(runs) -> Claim:
    n, G, centre, inside = road_psd(runs)
    s = runs.scenarios[ROAD]
    h = runs.series(ROAD, runs.cases(ROAD)[0])["h"]
    ok = inside >= 0.9
    return Claim.judged("4.3, Fig. 15", f"a class {s.road['road_class']} road input after ISO 8608",
                        "Welch PSD G_d(n) = V S(f) of the RoadProfile FMU's h(t) against the class band (centre "
                        "x/÷ 2) over 0.05-2 cycles/m",
                        f"{inside:.0%} of the bins inside the class band (RMS h {1e3 * _rms(h):.2f} mm)", ok,
                        ("the quick run's record is too short for a PSD estimate" if runs.quick else
                                "the profile's PSD leaves the class band"))


# ------------------------------------------------------------------ figures and section
def _fig15(runs, figs) -> str:
    s = runs.scenarios[ROAD]
    ts = runs.series(ROAD, runs.cases(ROAD)[0])
    n, G, centre, _ = road_psd(runs)
    pyplot = plt()
    fig, (a1, a2) = pyplot.subplots(1, 2, figsize=(11, 3.6))
    a1.plot(ts["time"] * s.road["speed"], ts["h"] * 1e3, lw=0.7, label="h (mm), RoadProfile FMU")
    a1.set(xlabel="distance (m)", ylabel="road height h (mm)",
           title=f"Fig. 15(a): class {s.road['road_class']} road at {s.road['speed']:g} m/s")
    a2.loglog(n, G, lw=0.8, label="measured G_d(n) (m^3), Welch")
    a2.loglog(n, centre, "k-", lw=1, label=f"ISO 8608 class {s.road['road_class']} centre (m^3)")
    a2.fill_between(n, centre / 2, centre * 2, color="0.8", alpha=0.6, label="class band (x/÷ 2)")
    shown = (n >= 0.02) & (n <= 2.0)
    a2.set(xlim=(0.02, 2.0), ylim=(centre[shown].min() / 10, centre[shown].max() * 10),
           xlabel="spatial frequency n (cycles/m)", ylabel="G_d(n) (m^3)",
           title=f"Fig. 15(b): PSD vs the ISO 8608 class {s.road['road_class']} band")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    return save(fig, figs / "fig15.png")


def _fig16(T, figs) -> list[str]:
    pyplot = plt()
    names = []
    series_a = {"paper T_a": PAPER["T_a"], "ours T_a = RMS(a_e)/RMS(a_c)": T["T_a"],
                "ours RMS(a_c)/RMS(a_e)": T["T_a_body_over_engine"]}
    series_x = {"paper T_xe-yc": PAPER["T_xe_yc"], "ours T_xe-yc": T["T_xe_yc"]}
    for g, ds in DESIGN_GROUPS.items():
        fig, axes = pyplot.subplots(1, 2, figsize=(11, 3.4))
        for ax, series, what in ((axes[0], series_a, "T_a"), (axes[1], series_x, "T_xe-yc")):
            x = np.arange(len(ds))
            width = 0.8 / len(series)
            for k, (label, v) in enumerate(series.items()):
                bars = ax.bar(x + (k - (len(series) - 1) / 2) * width, [v[d] / v["C1"] for d in ds], width,
                              label=label)
                ax.bar_label(bars, [f"{v[d]:.3g}" for d in ds], fontsize=6, rotation=90, padding=2)
            ax.set_xticks(x, ds)
            ax.margins(y=0.25)
            ours = series[next(k for k in series if k.startswith("ours"))]
            paper = series[next(k for k in series if k.startswith("paper"))]
            ax.set(ylabel=f"{what} / {what} of C1 (1)",
                   title=f"Fig. 16({g}): {what} normalised to C1; absolute values on the bars\n(the sizes differ: "
                         f"C1 paper {paper['C1']:.3g}, ours {ours['C1']:.3g})")
            ax.title.set_fontsize(8)
            ax.grid(True, axis="y", alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(f"Fig. 16({g}): {', '.join(ds)} in the quarter car, ISO 8608 class C road, 20 m/s", fontsize=10)
        names.append(save(fig, figs / f"fig16{g}.png"))
    return names


def section(runs, figs) -> Section:
    T = transmissibilities(runs)
    claims = [claim_fig15(runs), *claims_fig16(T), claim_rank_xe(T), claim_rank_ta(T), claim_values(T),
              claim_eq23_sign(), claim_short_channels(T), claim_pairs_road(runs)]
    rows = [(d, PAPER["T_a"][d], f"{T['T_a'][d]:.4f}", f"{T['T_a_body_over_engine'][d]:.4f}",
             f"{T['T_a_road_over_engine'][d]:.2f}", PAPER["T_xe_yc"][d], f"{T['T_xe_yc'][d]:.4f}",
             f"{T['T_xe_yc_inverse'][d]:.2f}") for d in DESIGNS if d in T["T_a"]]
    rank_rows = []
    for k, (label, _) in DEFINITIONS.items():
        for pk in ("T_a", "T_xe_yc"):
            rho, tau = rank_agreement(T[k], PAPER[pk])
            rank_rows.append((label, "paper " + ("T_a" if pk == "T_a" else "T_xe-yc"), f"{rho:+.3f}", f"{tau:+.3f}"))
    names = [_fig15(runs, figs)] + _fig16(T, figs)
    md = "\n".join([
        "### Class C road (Fig. 16): transmissibilities", "",
        "The paper defines neither metric; ours and the alternatives tried are defined in "
        "`fmu_mount/report/claims_road.py`.", "",
        table(("design", "T_a paper", "T_a ours", "RMS(a_c)/RMS(a_e)", "RMS(h'')/RMS(a_e)", "T_xe-yc paper",
               "T_xe-yc ours", "RMS(y_c)/RMS(x_e - y_c)"), rows), "",
        "Rank agreement with the paper's values over the nine designs:", "",
        table(("definition", "against", "Spearman rho", "Kendall tau"), rank_rows), "",
        *[f"![{n}](figures/{n})" for n in names],
    ])
    return Section("Road excitation (Figs. 15, 16) and the conclusions of section 4.3", md, tuple(claims), tuple(names))
