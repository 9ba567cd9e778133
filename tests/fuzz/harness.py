"""Build and run the hostile-input harness (fuzz_fmu.c) over the native FMUs' own sources.

``python -m tests.fuzz.harness fuzz [--seconds S] [--models ...] [--versions 2 3]`` (``make fuzz``):
libFuzzer with AddressSanitizer and UndefinedBehaviorSanitizer (clang), one target per model and FMI
version, each for S seconds (FUZZ_SECONDS, default 60) from the seed corpus ``tests/fuzz/corpus/``
(copied to a temporary folder: the repository is not written).  A finding stops with the crash file's
path and a non-zero exit status.  The same harness built with gcc (or clang) ``-fsanitize=address,
undefined`` runs in the test suite (tests/fuzz/test_sanitized.py).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
HARNESS = HERE / "fuzz_fmu.c"
CORPUS = HERE / "corpus"
MODELS = ("HydraulicMount", "QuarterCar", "RoadProfile", "Powertrain")
VERSIONS = (2, 3)
# every check that finds what issue 21 found: out-of-bounds access (ASan), undefined behaviour
# including float-to-int overflow (not in -fsanitize=undefined by default), stop at the first one
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer", "-g", "-O1")
INSTALL = "apt-get install -y clang (libFuzzer) / gcc (sanitizers: Debian's gcc has them)"


def write_sources(model: str, version: int, folder: Path) -> list:
    """The FMU's sources (as in its ``sources/``, generated headers included) in ``folder``; the C files
    the harness is compiled with (the core's own file, instance.c, is #included by the harness)."""
    from fmu_mount.build.native import fmi2_sources
    from fmu_mount.build.fmi3 import fmi3_sources

    if version == 2:
        sources, c_files, _, _ = fmi2_sources(model)
    else:
        sources, c_files, _ = fmi3_sources(model)
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in sources.items():
        (folder / name).write_bytes(data)
    return [folder / name for name in c_files if name != "instance.c"]


def build(model: str, version: int, out: Path, cc: str, *, libfuzzer: bool = False) -> Path:
    """Compile the harness for ``model`` and FMI ``version`` with ``cc`` and the sanitizers into ``out``."""
    src = out.parent / f"{out.name}.sources"
    files = write_sources(model, version, src)
    flags = list(SANITIZE) + ["-std=c99", "-ffp-contract=off", f"-DFMI_VERSION={version}", f"-I{src}"]
    if libfuzzer:
        flags[0] = "-fsanitize=fuzzer,address,undefined,float-cast-overflow"
        flags.append("-DFUZZ_LIBFUZZER")
    cmd = [cc, *flags, "-o", str(out), str(HARNESS), *map(str, files), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr}")
    return out


def sanitizer_support(cc: str) -> str | None:
    """None if ``cc`` links a program with ``-fsanitize=address,undefined``; else why not."""
    with tempfile.TemporaryDirectory(prefix="fmu_mount_san_") as tmp:
        probe = Path(tmp) / "probe.c"
        probe.write_text("int main(void) { return 0; }\n")
        done = subprocess.run([cc, *SANITIZE, "-o", str(Path(tmp) / "probe"), str(probe)], capture_output=True,
                              text=True)
        if done.returncode != 0:
            return done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "link failed"
        run = subprocess.run([str(Path(tmp) / "probe")], capture_output=True, text=True)
        return None if run.returncode == 0 else (run.stderr.strip() or "the probe did not run")


def fuzz(seconds: int, models=MODELS, versions=VERSIONS) -> int:
    """libFuzzer over each target for ``seconds``; the exit status (0: no finding)."""
    cc = shutil.which("clang")
    if cc is None:
        print(f"make fuzz needs clang with libFuzzer: {INSTALL}", file=sys.stderr)
        return 2
    status = 0
    with tempfile.TemporaryDirectory(prefix="fmu_mount_fuzz_") as tmp:
        for model in models:
            for version in versions:
                name = f"{model}_fmi{version}"
                exe = build(model, version, Path(tmp) / name, cc, libfuzzer=True)
                corpus = Path(tmp) / f"{name}.corpus"
                shutil.copytree(CORPUS, corpus)
                crash = Path.cwd() / "build" / "fuzz" / name
                crash.mkdir(parents=True, exist_ok=True)
                cmd = [str(exe), f"-max_total_time={seconds}", "-max_len=2048", "-timeout=10", "-rss_limit_mb=2048",
                       "-print_final_stats=1", f"-artifact_prefix={crash}/", str(corpus)]
                print(f"== {name}: {' '.join(cmd)}", flush=True)
                done = subprocess.run(cmd, capture_output=True, text=True)
                stats = [line for line in done.stderr.splitlines() if line.startswith("stat::") or "Done" in line]
                print("\n".join(stats), flush=True)
                if done.returncode != 0:
                    print(done.stderr[-4000:], file=sys.stderr)
                    print(f"{name}: finding, see {crash}", file=sys.stderr)
                    status = 1
    return status


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.fuzz.harness", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fuzz", help="libFuzzer over every model and FMI version")
    f.add_argument("--seconds", type=int, default=int(os.environ.get("FUZZ_SECONDS", "60")))
    f.add_argument("--models", nargs="+", default=list(MODELS), choices=MODELS)
    f.add_argument("--versions", nargs="+", type=int, default=list(VERSIONS), choices=VERSIONS)
    args = p.parse_args(argv)
    return fuzz(args.seconds, args.models, args.versions)


if __name__ == "__main__":
    sys.exit(main())
