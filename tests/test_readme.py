"""Every shell block of the README runs as pasted (in a scratch folder that looks like the project:
its scenarios, build_fmus.py and .venv linked in, the session's FMUs as the user cache).

``make`` lines are checked with ``make -n`` (the targets exist and say what they run: running them
here would build a second venv); ``fmu-mount reproduce`` (minutes) is parsed by the command line's
parser as written, and the reproduction itself is tested in quick mode by tests/report/test_reproduce.py.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SLOW = ("fmu-mount reproduce",)


def readme_blocks() -> list[list[str]]:
    """The commands of each ```sh block of README.md (comment-only and blank lines dropped)."""
    text = (ROOT / "README.md").read_text()
    return [[ln for ln in block.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
            for block in re.findall(r"```sh\n(.*?)```", text, re.S)]


@pytest.fixture
def project(tmp_path, fmu_dir, native_fmu_dir, monkeypatch):
    """A scratch folder standing in for a checkout: README commands run in it, FMUs come from the session."""
    from fmu_mount.cache import source_key

    for name in ("scenarios", "examples", "build_fmus.py", "Makefile", "pyproject.toml"):
        (tmp_path / name).symlink_to(ROOT / name)
    (tmp_path / ".venv").symlink_to(Path(sys.prefix))
    cache = tmp_path / "cache" / "fmus" / source_key()
    cache.mkdir(parents=True)
    (cache / "fmus").symlink_to(fmu_dir)
    (cache / "fmus-native").symlink_to(native_fmu_dir)
    env = {**os.environ, "FMU_MOUNT_CACHE": str(tmp_path / "cache"),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    env.pop("PYTHONPATH", None)
    return tmp_path, env


def _run(lines, cwd, env):
    script = "set -euo pipefail\n" + "\n".join(
        re.sub(r"^make ", "make -n ", ln) for ln in lines) + "\n"
    return subprocess.run(["bash", "-c", script], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_readme_has_its_blocks():
    blocks = readme_blocks()
    commands = [ln for b in blocks for ln in b]
    assert any(ln.startswith("make results") for ln in commands) and any(ln.startswith("make test") for ln in commands)
    assert any(ln.startswith(". .venv/bin/activate") for ln in commands)
    assert len((ROOT / "README.md").read_text().splitlines()) < 120


@pytest.mark.slow
@pytest.mark.fmu
def test_readme_blocks_run_as_pasted(project):
    cwd, env = project
    for lines in readme_blocks():
        fast = [ln for ln in lines if not ln.startswith(SLOW)]
        out = _run(fast, cwd, env)
        assert out.returncode == 0, f"{fast}\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}"
    # what the blocks promise exists
    assert (cwd / "my-fmus" / "HydraulicMount_C4.fmu").is_file() and (cwd / "my-step" / "summary.json").is_file()
    assert (cwd / "c4.csv").read_text().count("\n") == 52 and (cwd / "qc.ssp").is_file()
    assert (cwd / "results" / "stiffness" / "designs.json").is_file()
    assert (cwd / "my-mount" / "HydraulicMount.fmu").is_file()  # the fitted mount, baked
    assert not (cwd / "build").exists()  # the commands built nothing into the working directory


def test_readme_slow_lines_parse():
    """The slow lines (a full reproduction: minutes) are valid command lines of the parser as written;
    the reproduction itself runs in tests/report/test_reproduce.py (--quick)."""
    import shlex

    from fmu_mount.cli import build_parser

    slow = [ln for b in readme_blocks() for ln in b if ln.startswith(SLOW)]
    assert slow
    for ln in slow:
        words = shlex.split(ln, comments=True)
        assert words[0] == "fmu-mount"
        args = build_parser().parse_args(words[1:])
        assert args.command == "reproduce" and args.output == "results"
