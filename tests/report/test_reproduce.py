"""fmu-mount reproduce --quick: the report's structure, its claims (claims.json is the report's table), its
figures, the per-scenario FMU folder, and the step metrics it reads.

The quick mode runs every paper scenario on coarse grids and short runs, so the numbers are not the
reference ones; what is asserted is that every section, number row, claim and figure is produced from
the runs (the full run is the README's main job).  The FMU folders are the main job's (``make results``):
the rig sweeps it lists in NATIVE_SCENARIOS run with the native FMUs, so the section "The two FMU
runtimes" reruns them with both runtimes here too, and one further scenario runs from a copy of the
pythonfmu folder.
"""
import json
import re
import shutil
from pathlib import Path

import pytest

from fmu_mount.cli import main
from fmu_mount.physics import DESIGNS, mount_from_flat
from fmu_mount.report.claims import VERDICTS
from fmu_mount.report.evidence import PAPER
from fmu_mount.report.markdown import CLAIM_COLUMNS, parse_table
from fmu_mount.report.reproduce import SCENARIOS, SECTIONS, find_scenario_dir
from fmu_mount.scenarios import load_scenario
from fmu_mount.scenarios.runner import mount_parameters

pytestmark = [pytest.mark.fmu, pytest.mark.slow]  # every test but the last reads the quick reproduction
OTHER = "fig13_step_half_diameter"  # run from a second FMU folder
ROOT = Path(__file__).resolve().parents[2]
# the scenarios `make results` runs with the native FMUs (the Makefile's NATIVE_SCENARIOS)
NATIVE = tuple(re.search(r"^NATIVE_SCENARIOS \?= (.+)$", (ROOT / "Makefile").read_text(), re.M).group(1).split())


@pytest.fixture(scope="module")
def other_fmu_dir(fmu_dir, tmp_path_factory):
    d = tmp_path_factory.mktemp("other-fmus")
    for f in ("HydraulicMount.fmu", "QuarterCar.fmu", "RoadProfile.fmu"):
        shutil.copy(fmu_dir / f, d / f)
    return d


@pytest.fixture(scope="module")
def report_dir(fmu_dir, native_fmu_dir, other_fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    native = [a for n in NATIVE for a in ("--fmu-dir-for", f"{n}={native_fmu_dir}")]
    assert main(["reproduce", "--quick", "-o", str(out), "--fmu-dir", str(fmu_dir),
                 "--fmu-dir-for", f"{OTHER}={other_fmu_dir}", *native]) == 0
    return out


def test_report_sections_and_numbers(report_dir):
    text = (report_dir / "report.md").read_text()
    assert text.startswith("# Reproduction of Lin (2023)")
    assert "**Quick mode**" in text
    for heading in ["## Claims", "## Runs"] + [f"## {t}" for t in (
            "The paper's parameters and Table 1", "Time responses (Figs. 10-13) and the AMESim check",
            "Where the paper's model leaves its physical validity")]:
        assert heading in text, heading
    for sub in ("### Appendix: the paper's parameters and ours", "### Table 1: the nine designs",
                "### Eq. (15), corrected", "### The paper's AMESim errors beside ours", "**The model's identity.**"):
        assert sub in text, sub
    for d, v in PAPER["step_rms_n"].items():  # every printed number beside ours
        assert re.search(rf"\| {d} \| {v:.4f} \| [0-9.]+ \| [+-][0-9.]+ % \|", text), d
    for d in DESIGNS:
        ta, tx = PAPER["T_a"][d], PAPER["T_xe_yc"][d]
        assert re.search(rf"\| {d} \| {ta} \| [0-9.]+ \| .* \| {tx} \| [0-9.]+ \|", text), d
    for name, v in PAPER["amesim_error_pct"].items():
        assert f"| {name} | {v} % |" in text
    for row in ("C2 (1/2 D_i = half the diameter)", "C3 (half diameter)"):  # both readings side by side
        assert f"| {row} |" in text, row
    assert not re.search(r"issue \d", text, re.I)  # no tracker numbers in the report's text


def test_claims_json_is_the_reports_table(report_dir):
    claims = json.loads((report_dir / "claims.json").read_text())
    text = (report_dir / "report.md").read_text()
    assert parse_table(text, CLAIM_COLUMNS) == claims
    assert len(claims) >= 45
    assert {c["verdict"] for c in claims} <= set(VERDICTS)
    for c in claims:  # every verdict other than "reproduced" carries its reason
        assert c["verdict"] == "reproduced" or c["reason"].strip(), c
    counts = ", ".join(f"{sum(c['verdict'] == v for c in claims)} {v}" for v in VERDICTS)
    assert f"{len(claims)} claims: {counts}." in text
    wheres = {c["where"] for c in claims}
    for w in ("3.1, eq. (15)", "3.2, Fig. 9c", "3.2, Fig. 9d", "4.3, Fig. 16c", "4.3, Fig. 16d", "4.3, Fig. 15",
              "4.3, conclusion 1", "4.3, conclusion 2", "4.3, conclusion 3", "5, conclusion 1",
              "5, conclusions (last sentence)"):
        assert w in wheres, w
    # the paper's section labels only (it has 2.1-2.3, 3.1-3.2, 4.1-4.3 and 5)
    labels = {m for c in claims for m in re.findall(r"\b(\d\.\d)\b", c["where"])}
    assert labels <= {"2.1", "2.2", "2.3", "3.1", "3.2", "4.1", "4.2", "4.3"}, labels
    contradicted = [c for c in claims if c["verdict"] == "contradicted"]
    listed = text.split("### Where the paper contradicts itself", 1)[1].split("\n## ", 1)[0].split("\n### ", 1)[0]
    assert contradicted and all(f"- **{c['where']}**: \"{c['statement']}\"" in listed for c in contradicted)
    beyond = [c for c in claims if c["verdict"] == "beyond the paper"]
    found = text.split("### Beyond the paper", 1)[1].split("\n## ", 1)[0]
    assert beyond and all(f"- **{c['where']}**: \"{c['statement']}\"" in found for c in beyond)
    # the linear model's amplitude independence is not a claim of the paper: listed beyond it, not as a contradiction
    assert "- **2-4 (the linear model)**" in found and "2-4 (the linear model)" not in listed
    same = [c for c in claims if "C4 and C8" in c["statement"]][0]
    assert same["verdict"] == "contradicted" and "identical" in same["reason"]


def _one(claims, where, statement_part=""):
    found = [c for c in claims if c["where"] == where and statement_part in c["statement"]]
    assert len(found) == 1, (where, statement_part, [c["statement"] for c in claims if c["where"] == where])
    return found[0]


def _number_in(text):
    return re.search(r"\d", text) is not None


def test_rejudged_and_new_rows(report_dir):
    """Each re-judged verdict and each row added for the paper's remaining errors is in claims.json with its
    verdict and a number in its reason (the quick run's numbers; the verdicts do not depend on them)."""
    claims = json.loads((report_dir / "claims.json").read_text())
    expected = [
        ("4.2, Fig. 13b", "C1 has the lowest and C3 the highest", "not reproduced"),
        ("4.2, Fig. 13b", "smaller channel", "contradicted"),
        ("2.1, Fig. 2", "the paper's decoupler", "contradicted"),
        ("2.1, Fig. 2 (travel-limited decoupler, assumed)", "", "partly reproduced"),
        ("2-4 (the linear model)", "", "beyond the paper"),
        ("4.2, Fig. 13 (with losses)", "", "partly reproduced"),
        ("4.3, Fig. 16 (with losses)", "", "partly reproduced"),
        ("3.2, Fig. 9e", "broadband", "partly reproduced"),
        ("4.3, Fig. 16a", "lower T_a", "cannot be evaluated"),
        ("4.3, Fig. 16", "T_a ranking", "cannot be evaluated"),
        ("4.3, Fig. 16", "values of T_a", "cannot be evaluated"),
        ("4.1-4.2, Figs. 10-11", "", "cannot be evaluated"),
        ("4.2, Fig. 12b", "e^(-kappa t)", "contradicted"),
        ("4.1-4.2, eqs. (17), (18), (22)", "", "contradicted"),
        ("3.1, eq. (10)", "", "contradicted"),
        ("4.3, eq. (23)", "", "contradicted"),
        ("4.2, Fig. 13e; 4.3, Fig. 16e and conclusion 3", "", "contradicted"),
        ("2.1, Fig. 2 (validity)", "laminar", "beyond the paper"),
        ("2.1, Fig. 2 (validity)", "vapour", "beyond the paper"),
        ("4.1-4.2, Figs. 11, 13 (validity)", "", "beyond the paper"),
        ("4.2, Fig. 13a (the 'paper' law)", "", "beyond the paper"),
        ("2.2, 3.2, Figs. 3, 9 (validity)", "", "beyond the paper"),
    ]
    for where, part, verdict in expected:
        c = _one(claims, where, part)
        assert c["verdict"] == verdict and _number_in(c["reason"]), c
    assert "could" in _one(claims, "4.1-4.2, Figs. 10-11")["reason"]
    assert "must" not in _one(claims, "4.1-4.2, Figs. 10-11")["reason"]
    # the validity numbers at Fig. 2's 15 Hz / 1.5 mm (analytic: the same in the quick run)
    from fmu_mount.report.evidence import paper_mount
    from fmu_mount.report.validity import dwell_conditions

    ref = dwell_conditions(paper_mount("C1"), 15.0, 1.5e-3)
    assert f"Re {ref['Re'][0]:.0f}, Wo {ref['Wo']:.2f}" in _one(claims, "2.1, Fig. 2 (validity)", "laminar")["result"]
    assert f"{ref['p1_min'] / 1e3:.0f} kPa" in _one(claims, "2.1, Fig. 2 (validity)", "vapour")["reason"]


def test_figures_runs_and_fmu_folders(report_dir, fmu_dir, native_fmu_dir, other_fmu_dir):
    text = (report_dir / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\((figures/[^)]+)\)", text)
    # Figs. 2 (two), 3, 4, 8, 9a-e; 10 (two), 11 (two), 12, 13a-e; 15, 16a-e; the amplitude section's
    # stiffness at amplitudes and its AMESim hypothesis
    assert len(images) == 28 and len(set(images)) == len(images)
    assert {"figures/amplitude_nvh.png", "figures/amplitude_amesim_hypothesis.png"} <= set(images)
    for img in images:
        assert (report_dir / img).stat().st_size > 2000, img
    for name in SCENARIOS:
        summary = json.loads((report_dir / "runs" / name / "summary.json").read_text())
        assert summary["scenario"] == name and summary["simulated_time_s"] > 0
        folder = other_fmu_dir if name == OTHER else native_fmu_dir if name in NATIVE else fmu_dir
        assert re.search(rf"\| {name} \| \d+ \| {re.escape(str(folder))} \|", text), name
    assert not list(Path(report_dir).glob(".reproduce-*"))
    assert set(SCENARIOS) == {n for s in SECTIONS for n in s.scenarios}
    # the scenarios run natively are rerun with both runtimes, and agree
    claims = json.loads((report_dir / "claims.json").read_text())
    agreement = {c["where"].removeprefix("fmu-mount runtimes: "): c["verdict"] for c in claims
                 if c["where"].startswith("fmu-mount runtimes: ")}
    assert "## The two FMU runtimes" in text and set(NATIVE) <= set(agreement)
    assert set(agreement.values()) == {"reproduced"}, agreement


def test_final_F_is_the_static_force(report_dir):
    """final_F = K(0) A exactly (the static stiffness times the step), not the last sample."""
    s = load_scenario(find_scenario_dir() / "fig13_step_designs.toml")
    m = json.loads((report_dir / "runs" / s.name / "summary.json").read_text())["metrics"]
    for d in ("C1", "C3"):
        K0 = mount_from_flat(mount_parameters(s, d)).params.static_stiffness
        assert m[d]["final_F"] == pytest.approx(K0 * s.excitation.amplitude_m, rel=1e-12)


def test_fmu_folder_for_an_unknown_scenario_is_one_line(capsys, fmu_dir, tmp_path):
    code = main(["reproduce", "--quick", "-o", str(tmp_path / "r"), "--fmu-dir", str(fmu_dir),
                 "--fmu-dir-for", f"fig99={fmu_dir}"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("fmu-mount: error:") and "fig99" in err and err.count("\n") == 1
    code = main(["reproduce", "--quick", "-o", str(tmp_path / "r"), "--fmu-dir", str(fmu_dir),
                 "--fmu-dir-for", "fig13_step_designs"])
    err = capsys.readouterr().err
    assert code == 2 and "SCENARIO=FOLDER" in err
    assert not (tmp_path / "r" / "report.md").exists()
