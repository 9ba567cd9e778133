"""The example design search (fmu_mount.design_search): candidates, exact constraint filter, the
sweep of the feasible ones, the report.  Few candidates, short coupled runs."""
import json

import numpy as np
import pytest

from fmu_mount.design_search import (Constraints, SearchSpace, design_search, evaluate_constraints,
                                     generate_candidates, main)
from fmu_mount.physics import HydraulicMount
from fmu_mount.scenarios import ScenarioError, load_scenario

pytestmark = pytest.mark.fmu

BASE = """
kind = "coupled"
designs = ["C1"]
[road]
road_class = "C"
seed = 1
[excitation]
duration_s = 0.2
discard_s = 0.02
[outputs]
metrics = ["rms_F", "T_a"]
"""


def test_candidates_are_distinct_canonical_and_within_bounds():
    space = SearchSpace(max_channels=3, area_m2=(1e-5, 6e-5), length_m=(0.03, 0.2))
    c = generate_candidates(space, 50, seed=3)
    assert len(c) == 50 and len(set(c)) == 50 and c == generate_candidates(space, 50, seed=3)
    assert {len(x) for x in c} == {1, 2, 3}
    for chans in c:
        assert list(chans) == sorted(chans, reverse=True)
        for a, l in chans:
            assert 0.99e-5 <= a <= 6.01e-5 and 0.0299 <= l <= 0.2001
    g = generate_candidates(SearchSpace(max_channels=2), 0, method="grid", levels=2)
    assert len(g) == 4 + 10  # 4 single channels, 4 + 3 + 2 + 1 unordered pairs
    with pytest.raises(ValueError):
        SearchSpace(max_channels=4)


def test_constraint_is_the_exact_loss_angle_peak(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    s = load_scenario(tmp_path / "base.toml")
    e = evaluate_constraints(((3e-5, 0.1),), Constraints(peak_band_hz=(10, 15)), s, "C1")  # C1's channel
    f = np.geomspace(5, 30, 20001)
    la = HydraulicMount.from_design("C1").loss_angle_deg(f)
    assert e["peak_frequency_hz"] == pytest.approx(f[np.argmax(la)], rel=2e-3)
    assert e["peak_loss_deg"] == pytest.approx(la.max(), rel=1e-3) and e["feasible"]
    e = evaluate_constraints(((3e-5, 0.1),), Constraints(peak_band_hz=(20, 30)), s, "C1")
    assert not e["feasible"] and "outside [20, 30] Hz" in e["reasons"][0]


def test_search_runs_only_feasible_candidates_and_reports_the_best(tmp_path, fmu_dir, capsys):
    (tmp_path / "base.toml").write_text(BASE)
    cons = Constraints(peak_band_hz=(10.0, 16.0), min_peak_loss_deg=30.0)
    kw = dict(base=tmp_path / "base.toml", space=SearchSpace(max_channels=2), constraints=cons,
              n_candidates=12, budget=3, seed=1, workers=2, progress=False)
    report = design_search(tmp_path / "out", fmu_dir, **kw)
    assert report["candidates"] == 12 and 3 <= report["feasible"] < 12 and report["simulated"] == 3
    ranking = report["ranking"]
    assert len(ranking) == 3 and all(r["status"] == "ok" and r["feasible"] for r in ranking)
    assert [r["T_a"] for r in ranking] == sorted(r["T_a"] for r in ranking)
    best = report["best"]
    assert best == ranking[0] and 10.0 <= best["peak_frequency_hz"] <= 16.0
    # the table holds exactly the simulated candidates; their T_a are the sweep's
    from fmu_mount.sweep import read_table

    rows = read_table(tmp_path / "out" / "sweep" / "results.csv")
    assert len(rows) == 3 and min(r["T_a"] for r in rows) == pytest.approx(best["T_a"], rel=1e-12)
    assert json.loads((tmp_path / "out" / "design_search.json").read_text())["best"] == best
    # the search is resumable: the same search again simulates nothing new
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "sweep" / "cases").iterdir()}
    assert design_search(tmp_path / "out", fmu_dir, **kw)["best"] == best
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "sweep" / "cases").iterdir()} == stamps
    # command line: the same search prints the best candidate
    argv = ["-o", str(tmp_path / "out"), "--base", str(tmp_path / "base.toml"), "--fmu-dir", str(fmu_dir),
            "--candidates", "12", "--budget", "3", "--seed", "1", "--max-channels", "2",
            "--peak-band", "10,16", "--workers", "2", "--quiet"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["best"]["T_a"] == best["T_a"] and len(out["top"]) == 3


def test_no_feasible_candidate_and_bad_base(tmp_path, fmu_dir):
    (tmp_path / "base.toml").write_text(BASE)
    r = design_search(tmp_path / "o", fmu_dir, base=tmp_path / "base.toml", n_candidates=5,
                      constraints=Constraints(peak_band_hz=(90.0, 95.0)), progress=False)
    assert r["best"] is None and r["simulated"] == 0 and r["feasible"] == 0
    (tmp_path / "b2.toml").write_text(BASE.replace('"rms_F", "T_a"', '"rms_F"'))
    with pytest.raises(ScenarioError, match="objective 'T_a'"):
        design_search(tmp_path / "o2", fmu_dir, base=tmp_path / "b2.toml", progress=False)
