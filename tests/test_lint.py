"""pyflakes on fmu_mount: no unused name, undefined name or unparsable annotation.

An unused local or import is either dead code or a value a result should have used (claims_road's
engine-mode frequency, claims_frequency's figure helper were both dead).  pyflakes is a developer tool,
not a project dependency: the test runs where it is installed (``.venv/bin/pip install pyflakes``).
The packages' ``__init__.py`` re-export their modules' names without an ``__all__``: their
"imported but unused" reports are the re-exports, and are left out.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "fmu_mount"


def test_pyflakes_reports_nothing():
    checker = pytest.importorskip("pyflakes.checker")
    from pyflakes import messages

    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for m in checker.Checker(tree, filename=str(path)).messages:
            if path.name == "__init__.py" and isinstance(m, messages.UnusedImport):
                continue
            found.append(str(m))
    assert not found, "\n".join(found)
