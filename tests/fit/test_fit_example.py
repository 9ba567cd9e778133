"""The "done when" fit: the shipped example (a two-channel mount unlike the paper's, data from the
time-domain reference with 1 % / 0.5 deg noise) fitted through the command line from a start 2x off."""
import json
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fmu_mount.cli import main
from fmu_mount.fit import read_measured
from fmu_mount.fit.estimate import model_stiffness
from fmu_mount.physics.flat import mount_flat_defaults, mount_from_flat
from fmu_mount.physics.mount import loss_angle_deg

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FREE = ("K_r", "B_r", "C_u", "C_L", "eta", "channel_loss_coefficient")
# the start: every free value a factor 2 off the truth (alternately up and down); A_p, rho and the
# channel geometry known (on the drawing), as docs/fit.md describes
START = {"K_r": 6.4e5, "B_r": 90.0, "C_u": 9.0e-11, "C_L": 0.9e-9, "eta": 0.06, "channel_loss_coefficient": 0.6}
MOUNT_OPTIONS = ["--channel", "5e-5,0.16", "--channel", "2e-5,0.07", "--set", "rho=1065", "--set", "A_p=2.2e-3"]


def truth() -> dict:
    data = tomllib.loads((EXAMPLES / "rig_two_channel_truth.toml").read_text())
    data.pop("provenance")
    return data


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit")
    argv = ["fit", str(EXAMPLES / "rig_two_channel.csv"), "-o", str(out), *MOUNT_OPTIONS]
    for name, value in START.items():
        argv += ["--set", f"{name}={value}"]
    assert main(argv) == 0  # the default free set is FREE (four amplitudes)
    return out


def test_every_output_is_written(fitted):
    assert sorted(p.name for p in fitted.iterdir()) == ["fit.json", "fit.md", "fit.png", "parameters.toml"]
    assert (fitted / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (fitted / "fit.md").read_text()
    assert "| `C_L` |" in md and "![measured and fitted](fit.png)" in md


def test_fit_json_schema(fitted):
    d = json.loads((fitted / "fit.json").read_text())
    assert tuple(d["parameters"]) == FREE
    for p in d["parameters"].values():
        assert p["ci95"][0] < p["value"] < p["ci95"][1] and p["standard_error"] > 0
    assert d["correlation"]["names"] == list(FREE)
    C = np.array(d["correlation"]["matrix"])
    np.testing.assert_allclose(np.diag(C), 1.0, rtol=1e-12)
    np.testing.assert_allclose(C, C.T, atol=1e-12)
    assert d["points"] == 60 and d["unidentifiable"] == []
    assert d["command"].startswith("fmu-mount fit ") and "--set C_u=9e-11" in d["command"]
    assert set(d["versions"]) >= {"fmu_mount", "numpy", "scipy", "python"}
    assert d["model"]["amplitude_model"] == "harmonic_balance"
    # C_L's share A_p^2/C_L is below 1 % of the static stiffness: flagged, as the issue asks
    assert [f["parameter"] for f in d["flags"]] == ["C_L"]


def test_recovers_each_parameter_within_three_standard_errors(fitted):
    """Measured (this data file): every pull |fitted - true| / se below 1.1; 3 is the criterion."""
    d = json.loads((fitted / "fit.json").read_text())
    true = truth()
    for name, p in d["parameters"].items():
        assert abs(p["value"] - true[name]) < 3 * p["standard_error"], name
        assert p["start"] == pytest.approx(START[name])
    # residuals at the noise level: 1 % and 0.5 deg of noise, 6 of 120 residual dimensions fitted
    assert 0.8 < d["residual_rms"]["stiffness_percent"] < 1.2
    assert 0.35 < d["residual_rms"]["loss_angle_deg"] < 0.6


def test_parameters_toml_alone_predicts_held_out_points(fitted):
    """parameters.toml (complete: the physics' mount_from_flat takes it as it is) predicts the 23
    noise-free held-out points (other amplitudes and frequencies) within 1.5 % / 1 deg."""
    doc = tomllib.loads((fitted / "parameters.toml").read_text())
    prov = doc.pop("provenance")
    assert list(doc) == list(mount_flat_defaults())
    assert prov["source"] == "rig_two_channel.csv" and prov["free"] == ",".join(FREE) and prov["points"] == 60
    assert prov["sha256"] == read_measured(EXAMPLES / "rig_two_channel.csv").sha256
    mount_from_flat(doc)
    held = read_measured(EXAMPLES / "rig_two_channel_holdout.csv")
    K = model_stiffness(doc, held.frequency_hz, held.amplitude_m)
    assert np.max(np.abs(np.abs(K) / held.stiffness_n_per_m - 1)) < 0.015
    assert np.max(np.abs(loss_angle_deg(K) - held.loss_angle_deg)) < 1.0


def test_parameters_toml_round_trips_bit_for_bit(fitted):
    doc = tomllib.loads((fitted / "parameters.toml").read_text())
    doc.pop("provenance")
    d = json.loads((fitted / "fit.json").read_text())
    for name, p in d["parameters"].items():
        assert doc[name] == p["value"]  # repr precision: the same float
    assert doc["channel[2].area"] == 2e-5 and doc["n_channels"] == 2 and doc["resistance_law"] == "poiseuille"


@pytest.mark.slow
def test_native_fmu_built_from_the_fit_reproduces_a_held_out_point(fitted, tmp_path):
    """The done-when chain: the fit's parameters.toml baked by ``build_fmus.py --parameter-set`` into
    the native FMU (no parameter set by the host) reproduces held-out measurements in a sine dwell within
    1.5 % / 1 deg: one at an amplitude and frequency the fit never saw, one near the resonance."""
    import subprocess

    from fmu_mount.rig import dwell

    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "fmus"
    subprocess.run([sys.executable, "build_fmus.py", "--runtime", "native", "--out", str(out), "--no-reference",
                    "--parameter-set", str(fitted / "parameters.toml")], check=True, cwd=root, capture_output=True)
    held = read_measured(EXAMPLES / "rig_two_channel_holdout.csv")
    measured = set(zip(read_measured(EXAMPLES / "rig_two_channel.csv").amplitude_m))
    unseen = [i for i, X in enumerate(held.amplitude_m) if (X,) not in measured]
    peak = int(np.argmax(held.loss_angle_deg))
    assert unseen, "the hold-out file has an amplitude the fit never saw"
    for i in (unseen[len(unseen) // 2], peak):
        f, X = held.frequency_hz[i], held.amplitude_m[i]
        r = dwell(str(out / "HydraulicMount.fmu"), f, X, settle_cycles=40)
        assert r.dynamic_stiffness_n_per_m == pytest.approx(held.stiffness_n_per_m[i], rel=0.015), (f, X)
        assert abs(r.loss_angle_deg - held.loss_angle_deg[i]) < 1.0, (f, X)
