"""Every native FMU's own sources/ cross-compile for win64 and darwin64 (ziglang), and each binary
(each slice of the universal darwin64 one) exports every fmi2 function (read by
fmu_mount.toolchain's PE and Mach-O readers).  The FMUs are the session's native build (``native_fmu_dir``)."""
import xml.etree.ElementTree as ET
import zipfile

import pytest

from fmu_mount.native import MODEL_FILES
from fmu_mount import toolchain as tc

pytestmark = pytest.mark.fmu


@pytest.mark.slow
@pytest.mark.parametrize("model", sorted(MODEL_FILES))
@pytest.mark.parametrize("platform, archs", [("win64", {"x86_64"}), ("darwin64", {"x86_64", "arm64"})])
def test_fmu_sources_cross_compile(native_fmu_dir, tmp_path, model, platform, archs):
    fmu = native_fmu_dir / f"{model}.fmu"
    root = tmp_path / "unpacked"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(root)
    md = ET.parse(root / "modelDescription.xml").getroot()
    sources = [root / "sources" / f.get("name") for f in md.find("CoSimulation/SourceFiles")]
    lib = tc.compile_c(sources, tmp_path / platform / f"{model}{tc.PLATFORMS[platform].suffix}", platform,
                       include_dirs=[root / "sources"])
    assert set(tc.exported_symbols(lib)) == archs
    assert tc.missing_exports(lib) == []
