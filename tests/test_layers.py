"""The package's layers, checked on the source: no import runs back up a layer.

``harness.recognition`` is pure geometry and matching: it reads no database and knows no
backend, so it can be tested alone on stored arrays. ``harness.storage`` (schema, trial records,
catalogue) sits above it and below the runs and commands that store through it. PyBullet is
imported only under ``harness/sim/``, python-can and pyserial only under ``harness/real/``.
Imports inside functions count too: a lazy import is still an arrow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "harness"


def imports_of(path: Path) -> set[str]:
    """Every module ``path`` imports, anywhere in it (absolute names)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def offending(folder: str, forbidden: tuple[str, ...]) -> list[str]:
    """``file: module`` for every import under ``folder`` of a module in (or under) ``forbidden``."""
    out = []
    for path in sorted((PACKAGE / folder).rglob("*.py")):
        for module in sorted(imports_of(path)):
            if any(module == f or module.startswith(f + ".") for f in forbidden):
                out.append(f"{path.relative_to(PACKAGE.parent)}: {module}")
    return out


ABOVE_RECOGNITION = ("harness.storage", "harness.sim", "harness.real", "harness.commands", "harness.runner",
                     "harness.recognize", "harness.episode", "harness.cli", "harness.report", "harness.nightly",
                     "pybullet", "sqlite3", "sqlite_utils", "can", "serial")
ABOVE_STORAGE = ("harness.sim", "harness.real", "harness.commands", "harness.runner", "harness.recognize",
                 "harness.episode", "harness.cli", "harness.report", "harness.nightly", "pybullet", "can", "serial")


@pytest.mark.parametrize("folder, forbidden", [("recognition", ABOVE_RECOGNITION), ("storage", ABOVE_STORAGE)])
def test_a_layer_imports_nothing_above_it(folder, forbidden):
    assert offending(folder, forbidden) == []


def test_backend_libraries_stay_in_their_backend():
    outside = [p for p in PACKAGE.rglob("*.py") if p.parent.name not in ("sim", "real")]
    found = [f"{p.relative_to(PACKAGE.parent)}: {m}" for p in outside for m in imports_of(p)
             if m.split(".")[0] in ("pybullet", "can", "serial")]
    assert found == []


def test_the_check_sees_lazy_imports(tmp_path):
    """The check must be able to fail: an import inside a function is found."""
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from harness.storage.db import open_db\n    import pybullet as pb\n")
    assert {"harness.storage.db", "harness.storage.db.open_db", "pybullet"} <= imports_of(module)
