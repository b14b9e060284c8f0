"""The shape zoo: what the issue asks of it, and its files are what the generator writes."""

import json

import numpy as np
import pytest

from harness.errors import ObjectError
from harness.recognition import zoo


def test_the_versioned_zoo_is_what_the_generator_writes(tmp_path):
    """To the files' precision (6 decimals): NumPy's trigonometric functions may differ in the
    last bit between builds and CPUs, which turns a 0.000000 into -0.000000 but moves no point."""
    zoo.write_zoo(tmp_path)
    assert json.loads((tmp_path / "zoo.json").read_text()) == json.loads((zoo.ZOO_DIR / "zoo.json").read_text())
    written = sorted((tmp_path / "contours").glob("*.csv"))
    assert [p.name for p in written] == sorted(p.name for p in (zoo.ZOO_DIR / "contours").glob("*.csv"))
    for path in written:
        new, versioned = (np.loadtxt(p, delimiter=",", skiprows=1) for p in (path, zoo.ZOO_DIR / "contours" / path.name))
        assert new.shape == versioned.shape and np.abs(new - versioned).max() <= 1.5e-6, path.name


def test_the_zoo_has_what_the_issue_asks_for():
    shapes = {m.name: (m, enrolled) for m, enrolled in zoo.load_zoo()}
    assert len(shapes) >= 40 and sum(not e for _, e in shapes.values()) >= 8
    meshes = [m for m, _ in shapes.values() if m.kind == "mesh"]
    assert meshes and all(500 <= m.params["mesh"] <= 999 for m in meshes)
    for model, _ in shapes.values():
        span = model.contour.points.max(axis=0) - model.contour.points.min(axis=0)
        assert 25.0 <= span.max() <= 120.0, model.name
    fillets = [m.params["fillet"] for m, _ in shapes.values() if m.kind == "polygon"]
    radii = [m.params["r"] for m, _ in shapes.values() if m.kind == "rounded-rect"]
    assert min(fillets + radii) <= 2.0 and max(fillets + radii) >= 12.0
    assert any(not m.contour.is_convex() for m, _ in shapes.values())


def test_held_out_meshes_are_refused():
    with pytest.raises(ObjectError, match="500-999"):
        zoo.mesh_section(499, 60.0)


def test_the_check_set_is_meshes_the_zoo_does_not_have():
    numbers = [n for n, _ in zoo.CHECK_MESHES]
    assert all(500 <= n <= 999 for n in numbers)
    assert not set(numbers) & {n for n, _ in zoo.MESH_SECTIONS}
    models = zoo.check_models()
    assert len(models) == len(numbers) and sum(not e for _, e in models) == len(numbers) // 4
    zoo_names = {m.name for m, _ in zoo.load_zoo()}
    for model, enrolled in models:
        assert model.name not in zoo_names and model.name.startswith("check-" if enrolled else "u-check-")
        span = model.contour.points.max(axis=0) - model.contour.points.min(axis=0)
        assert 25.0 <= span.max() <= 120.0, model.name
