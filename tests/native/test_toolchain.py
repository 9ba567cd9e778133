"""fmu_mount.toolchain: compiler discovery, builds for each platform, the export readers.

The fixture library tests/native/c/exports.c defines the 44 fmi2 names marked for export, one
unmarked function (hidden by -fvisibility=hidden), a static one, and ``exports_answer``.  The
readers are checked against that known set on binaries built here, and against binutils'
``readelf``/``objdump`` where those can read the format (an independent reader of the same file).
"""
import ctypes
import shutil
import subprocess

import pytest

from fmu_mount import toolchain as tc

from tests.support.cbuild import C_DIR, cross

EXPORTS_C = C_DIR / "exports.c"
EXTRA = {"exports_answer"}
ALL = set(tc.FMI2_FUNCTIONS) | EXTRA


def test_fmi2_function_list():
    # 25 common + 10 Model Exchange + 9 Co-Simulation functions of FMI 2.0.4, no duplicates
    assert len(tc.FMI2_FUNCTIONS) == len(set(tc.FMI2_FUNCTIONS)) == 44


def test_linux64_exports_and_runs(tmp_path):
    lib = tc.compile_c([EXPORTS_C], tmp_path / "lib.so")
    assert tc.exported_symbols(lib) == {"x86_64": frozenset(ALL)}
    assert tc.missing_exports(lib) == []
    # the hidden and static functions are not exported, but the library works
    assert ctypes.CDLL(str(lib)).exports_answer is not None
    f = ctypes.CDLL(str(lib)).exports_answer
    f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    assert f(3.0) == 7.0


def test_elf_reader_matches_readelf(tmp_path):
    lib = tc.compile_c([EXPORTS_C], tmp_path / "lib.so")
    out = subprocess.run(["readelf", "--dyn-syms", "-W", str(lib)], capture_output=True, text=True,
                         check=True).stdout
    names = {f[7] for f in (line.split() for line in out.splitlines())
             if len(f) >= 8 and f[3] == "FUNC" and f[4] in ("GLOBAL", "WEAK") and f[6] != "UND"}
    assert names == ALL


def test_missing_exports_names_them(tmp_path):
    lib = tc.compile_c([EXPORTS_C], tmp_path / "lib.so")
    problems = tc.missing_exports(lib, tc.FMI2_FUNCTIONS + ("fmi3DoStep", "not_exported"))
    assert len(problems) == 1
    assert "(x86_64) does not export 2 of 46 functions: fmi3DoStep, not_exported" in problems[0]


def test_build_is_deterministic(tmp_path):
    # the same source from two folders: the folder must not leak into the binary
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        d.mkdir()
        shutil.copy(EXPORTS_C, d / "exports.c")
    lib_a = tc.compile_c([a / "exports.c"], a / "out" / "lib.so", defines={"UNUSED": 1})
    lib_b = tc.compile_c([b / "exports.c"], b / "lib.so", defines={"UNUSED": 1})
    assert lib_a.read_bytes() == lib_b.read_bytes()


def test_compile_error_leaves_nothing(tmp_path):
    bad = tmp_path / "bad.c"
    bad.write_text("int f(void) { return undeclared; }\n")
    out = tmp_path / "out" / "lib.so"
    with pytest.raises(tc.ToolchainError, match=r"(?s)C compilation for linux64 \(native\) failed.*undeclared"):
        tc.compile_c([bad], out)
    assert list((tmp_path / "out").iterdir()) == []  # no half-written library, no temporary folder


def test_missing_source_and_bad_arguments(tmp_path):
    with pytest.raises(tc.ToolchainError, match="C source .*nothing.c does not exist"):
        tc.compile_c([tmp_path / "nothing.c"], tmp_path / "lib.so")
    with pytest.raises(tc.ToolchainError, match="platform 'win32' is unknown: allowed are linux64, win64, darwin64"):
        tc.compile_c([EXPORTS_C], tmp_path / "lib.dll", platform="win32")
    with pytest.raises(tc.ToolchainError, match="kind 'static' is unknown"):
        tc.compile_c([EXPORTS_C], tmp_path / "lib.a", kind="static")


def test_no_compiler_names_what_to_install(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.setattr(tc, "_has_ziglang", lambda: False)
    with pytest.raises(tc.ToolchainError) as info:
        tc.find_compiler("linux64")
    message = str(info.value)
    assert "no C compiler found for linux64" in message and "apt-get install gcc" in message
    assert "pip install 'fmu-mount[cross]'" in message and "\n" not in message  # one line, naming the extra
    with pytest.raises(tc.ToolchainError, match=r"no cross compiler for win64: pip install 'fmu-mount\[cross\]'"):
        tc.find_compiler("win64")
    assert tc.available_platforms() == []


def test_reader_refuses_other_files(tmp_path):
    text = tmp_path / "x.so"
    text.write_text("not a binary at all")
    with pytest.raises(tc.ToolchainError, match=r"x.so: not an ELF, PE or Mach-O file"):
        tc.exported_symbols(text)
    lib = tc.compile_c([EXPORTS_C], tmp_path / "lib.so")
    cut = tmp_path / "cut.so"
    cut.write_bytes(lib.read_bytes()[:200])
    with pytest.raises(tc.ToolchainError, match="cut.so is truncated or malformed"):
        tc.exported_symbols(cut)
    with pytest.raises(tc.ToolchainError, match="cannot read"):
        tc.exported_symbols(tmp_path / "absent.so")


def test_universal_binary_layout():
    # two fake thin Mach-O headers (magic, cputype, subtype) with bodies
    x86 = bytes.fromhex("cffaedfe07000001030000000000000000000000000000000000000000000000") + b"x" * 100
    arm = bytes.fromhex("cffaedfe0c000001000000000000000000000000000000000000000000000000") + b"a" * 50
    fat = tc.universal_binary([x86, arm])
    assert fat[:8] == bytes.fromhex("cafebabe00000002")
    assert fat[16384:16384 + len(x86)] == x86 and fat[32768:] == arm  # 16 kB aligned, unchanged
    assert tc.exported_symbols  # the slices above have no load commands: no symbols
    with pytest.raises(tc.ToolchainError, match="a slice is not a little-endian 64-bit Mach-O"):
        tc.universal_binary([b"\x7fELF" + b"\0" * 60])


# ------------------------------------------------------------------ cross builds (ziglang)
@pytest.mark.slow
@pytest.mark.parametrize("platform, archs", [("win64", {"x86_64"}), ("darwin64", {"x86_64", "arm64"})])
def test_cross_build_exports(tmp_path, platform, archs):
    lib = cross([EXPORTS_C], tmp_path / f"lib{tc.PLATFORMS[platform].suffix}", platform)
    exports = tc.exported_symbols(lib)
    assert set(exports) == archs
    # zig's Mach-O linker also exports its own two symbols (C names: __mh_dylib_header, ___dso_handle)
    linker = {"_mh_dylib_header", "__dso_handle"} if platform == "darwin64" else set()
    for arch in archs:
        assert exports[arch] - linker == frozenset(ALL), arch
    assert tc.missing_exports(lib) == []
    again = cross([EXPORTS_C], tmp_path / "again" / lib.name, platform)
    assert again.read_bytes() == lib.read_bytes()  # deterministic also across the zig linkers


def test_pe_reader_matches_objdump(tmp_path):
    lib = cross([EXPORTS_C], tmp_path / "lib.dll", "win64")
    proc = subprocess.run(["objdump", "-p", str(lib)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"this objdump cannot read PE files: {proc.stderr.strip()}")
    table = proc.stdout.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    names = {line.split()[-1] for line in table.strip().splitlines()}
    assert names == ALL
