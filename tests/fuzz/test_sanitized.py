"""The native FMUs' own sources under AddressSanitizer and UndefinedBehaviorSanitizer (issue 21).

Each model, FMI 2.0 and 3.0, is compiled with its plumbing into the hostile-input harness
(tests/fuzz/fuzz_fmu.c, gcc or $CC with ``-fsanitize=address,undefined,float-cast-overflow
-fno-sanitize-recover=all``) and runs

* ``mutate``: hostile edits of real states of every configuration (decoupler modes, cavitation,
  losses, 1-4 channels; the car's start modes; road classes and bands; the powertrain's 1-4 mount
  slots with and without hydraulic z axes), CS and ME: NaN, inf, 1e308,
  huge and negative integers at random offsets, strings without their NUL, truncated and extended
  blobs, most with the checksum recomputed so that the field validation is reached;
* ``script``: random call scripts (sets, steps, states, serialize-edit-deserialize, Model Exchange calls);
* the seed corpus of ``make fuzz``.

Any sanitizer report aborts, and so does a broken promise (an output read with OK that is not finite,
a refused step, set or state that changed the serialized state): the test fails on a non-zero exit.
The harness counts the edited states accepted and refused; both must occur (an edit that is valid,
e.g. another valid value, is accepted and must then step safely).

Without sanitizer support the tests skip with the install command, and fail under CI=true (as the
wine and valgrind tests).
"""
import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.fuzz.harness import CORPUS, INSTALL, MODELS, VERSIONS, build, sanitizer_support

TARGETS = [(model, version) for model in MODELS for version in VERSIONS]
MUTATIONS = 2000  # per target: 0.1-0.6 s of CPU each under the sanitizers
SCRIPTS = 200


@pytest.fixture(scope="module")
def harnesses(tmp_path_factory):
    """{(model, version): path} of the sanitizer builds, compiled two at a time."""
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("gcc") or shutil.which("clang")
    problem = "no C compiler (gcc or clang)" if cc is None else sanitizer_support(cc)
    if problem:
        message = f"{cc or 'cc'} cannot build with -fsanitize=address,undefined ({problem}): {INSTALL}"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    out = tmp_path_factory.mktemp("sanitized")
    with ThreadPoolExecutor(2) as pool:
        paths = pool.map(lambda t: build(t[0], t[1], out / f"{t[0]}_fmi{t[1]}", cc), TARGETS)
        return dict(zip(TARGETS, paths))


def _run(exe, *args):
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0", "UBSAN_OPTIONS": "print_stacktrace=1"}
    done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, f"{exe.name} {' '.join(map(str, args))}:\n{done.stderr[-6000:]}"
    return done.stdout


@pytest.mark.slow
@pytest.mark.parametrize("model,version", TARGETS)
def test_hostile_states_never_break_memory_or_promises(harnesses, model, version):
    out = _run(harnesses[model, version], "mutate", 21, MUTATIONS)
    found = re.search(r"\((\d+) edited states accepted, (\d+) refused\)", out)
    assert found, out
    accepted, refused = map(int, found.groups())
    assert refused > 0 and accepted > 0, out


@pytest.mark.parametrize("model,version", TARGETS)
def test_random_call_scripts_and_the_seed_corpus(harnesses, model, version):
    _run(harnesses[model, version], "script", 22, SCRIPTS)
    _run(harnesses[model, version], "run", *sorted(CORPUS.iterdir()))
