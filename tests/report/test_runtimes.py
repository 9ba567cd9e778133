"""The runtime-agreement section (fmu_mount/report/runtimes.py) on a short step run and a rig sweep."""
from pathlib import Path

import pytest

from fmu_mount.report.runtimes import TOLERANCE, agreement, compare_runs

pytestmark = pytest.mark.fmu

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


@pytest.mark.slow
def test_runtimes_agree_on_the_report_scenarios(fmu_dir, native_fmu_dir, tmp_path):
    """A step and a rig sweep with the limited decoupler, each run with both runtimes: the claims are
    'reproduced' (every deviation within 1e-9), the table lists each scenario, no figure."""
    claims, markdown, figures = agreement(SCENARIOS, {"python": fmu_dir, "native": native_fmu_dir},
                                          scenarios=("fig11_step_3mm", "fig02_amplitude_dependence"),
                                          work_dir=tmp_path)
    assert [c.verdict for c in claims] == ["reproduced", "reproduced"], [c.result for c in claims]
    assert "frequency points" in claims[1].result
    assert "| fig11_step_3mm |" in markdown and "| fig02_amplitude_dependence |" in markdown
    assert figures == []


def test_compare_runs_measures_each_deviation(tmp_path):
    """compare_runs, the measure behind the verdicts: a series off by 4e-9 in a column of range 2 is
    2e-9 of the range (more than TOLERANCE, so a claim would fail), |K*| off by 3e-9 relative, a loss
    angle off by 0.5 deg; every value counted.  Fails if a deviation is scaled or counted wrongly."""
    for run, last, k, angle in (("a", 2.0, 100.0, 10.0), ("b", 2.0 + 4e-9, 100.0 * (1 + 3e-9), 10.5)):
        folder = tmp_path / run
        folder.mkdir()
        (folder / "timeseries_c1.csv").write_text(f"time,F\n0,0\n1,1\n2,{last!r}\n")
        (folder / "frequency_response.csv").write_text(
            f"dynamic_stiffness_n_per_m,loss_angle_deg\n{k!r},{angle!r}\n")
    d = compare_runs(tmp_path / "a", tmp_path / "b", ["c1"])
    assert d["series"] == pytest.approx(2e-9, rel=1e-6) and d["series"] > TOLERANCE
    assert d["stiffness"] == pytest.approx(3e-9, rel=1e-6)
    assert d["loss_angle_deg"] == pytest.approx(0.5, rel=1e-12)
    assert (d["series_values"], d["rows"]) == (3, 1)


def test_folders_must_hold_their_runtime(fmu_dir, native_fmu_dir, tmp_path):
    with pytest.raises(ValueError, match="holds python FMUs"):
        agreement(SCENARIOS, {"python": fmu_dir, "native": fmu_dir}, scenarios=("fig11_step_3mm",),
                  work_dir=tmp_path)
