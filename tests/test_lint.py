"""pyflakes on fmu_mount, the tests and the benchmarks: no unused name, undefined name or unparsable
annotation.

An unused local or import is either dead code or a value a result should have used (claims_road's
engine-mode frequency, claims_frequency's figure helper were both dead).  pyflakes is in the ``test``
extra (not a run-time dependency), so the test runs wherever ``make test`` does.
The packages' ``__init__.py`` re-export their modules' names without an ``__all__``: their
"imported but unused" reports are the re-exports, and are left out.
"""
from __future__ import annotations

import ast
from pathlib import Path

from pyflakes import checker, messages

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("fmu_mount", "tests", "benchmarks")


def test_pyflakes_reports_nothing():
    found = []
    for path in sorted(p for folder in CHECKED for p in (ROOT / folder).rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for m in checker.Checker(tree, filename=str(path)).messages:
            if path.name == "__init__.py" and isinstance(m, messages.UnusedImport):
                continue
            found.append(str(m))
    assert not found, "\n".join(found)
