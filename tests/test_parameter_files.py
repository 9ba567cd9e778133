"""A parameter file wherever a named set is accepted: the CLI's mount options, scenarios (relative to
the scenario), run / ssp / sweep overrides; bad files give one line naming the file and key, exit 2."""
import csv
import io
import json

import numpy as np
import pytest

from fmu_mount.cli import main
from fmu_mount.physics import geometry_flat_values, mount_flat_defaults, mount_from_flat
from fmu_mount.physics.parameter_sets import parameter_file_text
from fmu_mount.scenarios import ScenarioError, load_scenario
from fmu_mount.scenarios.runner import mount_parameters
from fmu_mount.scenarios.ssp import component_parameters
from fmu_mount.sweep.spec import load_sweep

FITTED = {**geometry_flat_values([(5e-5, 0.08), (2e-5, 0.12)]),
          "K_r": 3.1e5, "B_r": 140.0, "C_u": 4e-11, "C_L": 1.9e-9, "rho": 1060.0, "eta": 0.035,
          "resistance_law": "paper"}


@pytest.fixture
def pfile(tmp_path):
    p = tmp_path / "fitted.toml"
    p.write_text(parameter_file_text({**mount_flat_defaults(), **FITTED}, {"source": "rig.csv"}))
    return p


def _csv(out):
    return np.array(list(csv.reader(io.StringIO(out)))[2:], dtype=float)  # comment line, header


def test_stiffness_from_a_file_is_the_files_mount(capsys, pfile):
    assert main(["stiffness", "--parameter-set", str(pfile), "--points", "7"]) == 0
    data = _csv(capsys.readouterr().out)
    K = mount_from_flat(FITTED).dynamic_stiffness(data[:, 0])
    np.testing.assert_allclose(data[:, 1], np.abs(K), rtol=1e-9)
    # options on top of the file: --design replaces its geometry, --resistance-law its law, --set a value
    assert main(["stiffness", "--parameter-set", str(pfile), "--design", "C4", "--resistance-law", "poiseuille",
                 "--set", "K_r=2e5", "--points", "7"]) == 0
    data = _csv(capsys.readouterr().out)
    ref = mount_from_flat({**FITTED, **geometry_flat_values([(3e-5, 0.05)] * 2), "resistance_law": "poiseuille",
                           "K_r": 2e5}).dynamic_stiffness(data[:, 0])
    np.testing.assert_allclose(data[:, 1], np.abs(ref), rtol=1e-9)


def test_design_reports_the_files_law(capsys, pfile):
    assert main(["design", "--parameter-set", str(pfile), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["resistance_law"] == "paper" and len(info["channels"]) == 2
    assert info["channels"][0]["area_m2"] == 5e-5


def test_bad_file_is_one_line_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("K_r = -1.0\n")
    assert main(["stiffness", "--parameter-set", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: K_r = -1.0" in err
    assert main(["stiffness", "--parameter-set", str(tmp_path / "none.toml")]) == 2
    assert "none.toml: no such file" in capsys.readouterr().err


def _scenario(tmp_path, extra=""):
    p = tmp_path / "sc" / "s.toml"
    p.parent.mkdir(exist_ok=True)
    p.write_text('kind = "step"\n' + extra + '[excitation]\namplitude_m = 1e-3\nduration_s = 0.1\n')
    return p


def test_scenario_file_relative_to_the_scenario_is_its_one_design(tmp_path, pfile):
    (tmp_path / "sc").mkdir()
    (tmp_path / "sc" / "fitted.toml").write_bytes(pfile.read_bytes())
    s = load_scenario(_scenario(tmp_path, 'parameter_set = "fitted.toml"\n'))
    assert s.designs == ("fitted",) and s.custom_designs["fitted"] == ((5e-5, 0.08), (2e-5, 0.12))
    values = mount_parameters(s, "fitted")
    assert {k: values[k] for k in FITTED} == FITTED
    # listed designs replace the file's geometry, and keep the rest of it
    s = load_scenario(_scenario(tmp_path, 'parameter_set = "fitted.toml"\ndesigns = ["C4"]\n'))
    values = mount_parameters(s, "C4")
    assert values["n_channels"] == 2 and values["channel[1].length"] == 0.05 and values["K_r"] == 3.1e5
    assert component_parameters(s)["mount"]["resistance_law"] == "paper"  # what the SSD binds


def test_scenario_errors_name_the_key_and_the_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"parameter_set = 'missing.toml': .*missing.toml: no such file"):
        load_scenario(_scenario(tmp_path, 'parameter_set = "missing.toml"\n'))
    (tmp_path / "sc" / "bad.toml").write_text("eta = 0.0\n")
    with pytest.raises(ScenarioError, match=r"parameter_set = .bad.toml.: .*bad.toml: eta = 0.0: allowed is"):
        load_scenario(_scenario(tmp_path, 'parameter_set = "bad.toml"\n'))
    with pytest.raises(ScenarioError, match="or a parameter file"):
        load_scenario(_scenario(tmp_path, 'parameter_set = "fitted"\n'))


def test_command_line_override_is_relative_to_the_current_folder(tmp_path, pfile, monkeypatch):
    monkeypatch.chdir(pfile.parent)
    s = load_scenario(_scenario(tmp_path), parameter_set="fitted.toml")
    assert s.designs == ("fitted",) and mount_parameters(s, "fitted")["K_r"] == 3.1e5
    assert load_scenario(_scenario(tmp_path), parameter_set="nvh").mount["cavitation"] == "on"


def test_sweep_override_and_fingerprint_follow_the_files_content(tmp_path, pfile):
    base = _scenario(tmp_path)
    sweep = tmp_path / "sc" / "sw.toml"
    sweep.write_text('base = "s.toml"\n[sweep]\n"mount.B_r" = [100.0, 200.0]\n')
    a = load_sweep(sweep, parameter_set=str(pfile))
    assert all(c.data["parameter_set"] == str(pfile.resolve()) for c in a.cases)
    pfile.write_text(pfile.read_text().replace("310000.0", "320000.0"))
    b = load_sweep(sweep, parameter_set=str(pfile))
    assert [c.case_id for c in a.cases] == [c.case_id for c in b.cases]
    assert all(x.fingerprint != y.fingerprint for x, y in zip(a.cases, b.cases))  # no stale reuse
    assert base.is_file()


def test_a_scenario_parse_reads_its_parameter_file_once(tmp_path, pfile, monkeypatch):
    """The schema reads and validates the file; the loader takes its values and the sweep its sha256 from that
    one read (Scenario.parameter_file): one read per scenario parse (a sweep parses its base and each case)."""
    import hashlib
    import pathlib

    reads = []
    read_bytes = pathlib.Path.read_bytes

    def counted(self):
        if self.resolve() == pfile.resolve():
            reads.append(self)
        return read_bytes(self)

    monkeypatch.setattr(pathlib.Path, "read_bytes", counted)
    s = load_scenario(_scenario(tmp_path), parameter_set=str(pfile))
    assert len(reads) == 1
    assert s.parameter_file.sha256 == hashlib.sha256(pfile.read_bytes()).hexdigest()
    assert s.parameter_set == s.parameter_file.path == str(pfile.resolve())
    assert s.mount["K_r"] == 3.1e5 and load_scenario(_scenario(tmp_path)).parameter_file is None
    reads.clear()
    sweep = tmp_path / "sc" / "sw.toml"
    sweep.write_text('base = "s.toml"\n[sweep]\n"mount.B_r" = [100.0, 200.0, 300.0]\n')
    sw = load_sweep(sweep, parameter_set=str(pfile))
    assert len(sw.cases) == 3 and len(reads) == 1 + 3
