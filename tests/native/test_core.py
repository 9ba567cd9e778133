"""The native FMUs' version-neutral core and its two thin adapters (issue 22, item 2; docs/native.md).

* The core (``native/core``), the model files and the shared C name no FMI version: no ``fmi2``/``fmi3``
  identifier, type or header (a model written against ``fmi2Status`` or a core including
  ``fmi2Functions.h`` fails here).
* Each binary carries only its own standard's words: the FMI 3.0 binary holds no ``fmi2`` text at all
  (no FMI 2.0 function or status name compiled in, so no message can name one and none is rewritten),
  and the FMI 2.0 binary no ``fmi3``.
* The same refusal reaches each host in its own words, from the one message of the core: the text is
  equal once the version's words are swapped, so the two adapters cannot drift apart.
"""
from __future__ import annotations

import re
import zipfile

import pytest

from fmu_mount.native import ADAPTERS, COMMON_DIR, CORE_DIR, MODELS_DIR
from tests.support.fmi2_instance import Instance
from tests.support.fmi3_instance import Slave3

FMI_NAME = re.compile(r"\bfmi[23]\w*|FMI2_|FMI3_")
COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)


def _code(path) -> str:
    """A C file without its comments (which may say what the values correspond to in FMI)."""
    return COMMENT.sub(" ", path.read_text())


@pytest.mark.parametrize("folder", [CORE_DIR, MODELS_DIR, COMMON_DIR], ids=lambda p: p.name)
def test_core_and_models_name_no_fmi_version(folder):
    found = {f.name: sorted(set(FMI_NAME.findall(_code(f)))) for f in sorted(folder.glob("*.[ch]"))}
    assert found and not {name: names for name, names in found.items() if names}


def test_each_adapter_is_its_own_standards_only():
    for version, (folder, adapter, _) in ADAPTERS.items():
        other = b"fmi3" if version == 2 else b"fmi2"
        text = _code(folder / adapter)
        assert '#include "instance.h"' in text and other.decode() not in text, adapter


def _binary(fmu_path, suffix=".so") -> bytes:
    with zipfile.ZipFile(fmu_path) as z:
        (name,) = [n for n in z.namelist() if n.startswith("binaries/") and n.endswith(suffix) and "linux" in n]
        return z.read(name)


@pytest.mark.parametrize("model", ["HydraulicMount", "QuarterCar", "RoadProfile", "Powertrain"])
def test_a_binary_holds_only_its_standards_words(model, native_fmu_dir, native_fmi3_fmu_dir):
    fmi2 = _binary(native_fmu_dir / f"{model}.fmu")
    fmi3 = _binary(native_fmi3_fmu_dir / f"{model}.fmu")
    assert b"fmi2DoStep" in fmi2 and b"fmi3" not in fmi2
    assert b"fmi3DoStep" in fmi3 and b"fmi2" not in fmi3


WORDS = [("fmi2SetReal", "fmi3SetFloat64"), ("fmi2DoStep", "fmi3DoStep"), ("fmi2Discard", "fmi3Discard"),
         ("Step Complete", "Step Mode"), ("FMI 2.0", "FMI 3.0"), ("fmi2ExitInitializationMode",
                                                                   "fmi3ExitInitializationMode")]


def _as_fmi3(message: str) -> str:
    for two, three in WORDS:
        message = message.replace(two, three)
    return message


def test_the_same_refusals_in_each_standards_words(native_fmu_dir, native_fmi3_fmu_dir, tmp_path):
    """A fixed parameter set after initialisation, a step that does not follow the last communication point
    and an invalid step size: fmi2Error/fmi2Discard and fmi3Error/fmi3Discard with the same message but for
    the version's words."""
    m2 = Instance(native_fmu_dir / "HydraulicMount.fmu", "m3")
    m3 = Slave3(native_fmi3_fmu_dir / "HydraulicMount.fmu", tmp_path)
    try:
        assert m2.init() == 0
        assert m3.call("fmi3EnterInitializationMode", False, 0.0, 0.0, False, 0.0) == 0
        assert m3.call("fmi3ExitInitializationMode") == 0
        assert m2.set(K_r=1e5) == 3 and m3.set("K_r", 1e5) == 3
        for t, h in ((0.5, 1e-3), (0.0, -1.0)):
            assert m2.step(t, h) == 2
            assert m3.step(t, h)[0] == 2
        two = [msg for _, msg in m2.messages]
        three = [msg for _, msg in m3.log]
        assert len(two) == 3 and "fixed" in two[0] and "does not follow" in two[1] and "step size" in two[2], two
        assert [_as_fmi3(msg) for msg in two] == three
        assert "fmi3" not in "".join(two) and "fmi2" not in "".join(three)
    finally:
        m2.close()
        m3.close()
