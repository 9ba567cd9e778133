"""fmu-mount reproduce --quick: the report's structure, its figures and its claims table.

The quick mode runs every paper scenario on coarse grids and short runs, so the numbers are not the
reference ones; what is asserted is that every section, number row, claim and figure is produced from
the runs (the full run is the README's main job).
"""
import json
import re
from pathlib import Path

import pytest

from fmu_mount.cli import main
from fmu_mount.physics import DESIGNS
from fmu_mount.report.reproduce import PAPER, SCENARIOS

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def report_dir(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--quick", "-o", str(out), "--fmu-dir", str(fmu_dir)]) == 0
    return out


def test_report_sections_and_numbers(report_dir):
    text = (report_dir / "report.md").read_text()
    assert text.startswith("# Reproduction of Lin (2023)")
    assert "**Quick mode**" in text
    for heading in ("## The paper's numbers beside ours", "## The paper's AMESim errors beside ours", "## Claims",
                    "## Where the paper contradicts itself", "## Figures", "## Runs"):
        assert heading in text, heading
    # every printed paper number appears beside ours
    for d, v in PAPER["step_rms_n"].items():
        assert re.search(rf"\| {d} \| {v:.4f} \| [0-9.]+ \| [+-][0-9.]+ % \|", text), d
    for d in DESIGNS:
        assert re.search(rf"\| {d} \| {PAPER['T_a'][d]} \| [0-9.]+ \| {PAPER['T_xe_yc'][d]} \| [0-9.]+ \|", text), d
    for name, v in PAPER["amesim_error_pct"].items():
        assert f"| {name} | {v} % |" in text
    for d, v in PAPER["xi2"].items():
        assert f"| {d} | {v} |" in text


def test_claims_table(report_dir):
    claims = json.loads((report_dir / "claims.json").read_text())
    assert len(claims) >= 20
    verdicts = {c["verdict"] for c in claims}
    assert verdicts <= {"reproduced", "not reproduced", "partly reproduced"}
    # the self-contradictions are reported as such, with evidence
    contradictions = [c for c in claims if "C4 and C8" in c["claim"]]
    assert contradictions and contradictions[0]["verdict"] == "not reproduced"
    assert "identical" in contradictions[0]["reason"]
    text = (report_dir / "report.md").read_text()
    assert f"of {len(claims)} claims reproduced" in text


def test_figures_and_runs_exist(report_dir):
    text = (report_dir / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\((figures/[^)]+)\)", text)
    assert len(images) >= 25
    for img in images:
        assert (report_dir / img).stat().st_size > 2000, img
    for name in SCENARIOS:
        summary = json.loads((report_dir / "runs" / name / "summary.json").read_text())
        assert summary["scenario"] == name and summary["simulated_time_s"] > 0
    assert not list(Path(report_dir).glob(".reproduce-*"))
