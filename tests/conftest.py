"""Shared fixtures: a simulated hand per test (each owns its PyBullet clients) and small helpers."""

from __future__ import annotations

import numpy as np
import pytest

from harness.recognition.models import find_builtin
from harness.spec import TrialSpec

TABLE_II = ("cylinder", "ellipse", "object-1")


@pytest.fixture(autouse=True)
def private_database(tmp_path, monkeypatch):
    """Every test gets its own database and reports folder unless it names them: the
    checkout's are never touched."""
    monkeypatch.setenv("HARNESS_DB", str(tmp_path / "harness.sqlite"))
    monkeypatch.setenv("HARNESS_REPORTS", str(tmp_path / "reports"))


@pytest.fixture
def spec() -> TrialSpec:
    return TrialSpec()


@pytest.fixture
def sim_hand(spec):
    from harness.sim.hand import SimHand

    hand = SimHand(spec, seed=1)
    yield hand
    hand.close()


@pytest.fixture(scope="session")
def models():
    return {name: find_builtin(name) for name in TABLE_II}


def run_cli(capsys, *argv):
    """Run the CLI in-process; returns (exit status, stdout, stderr)."""
    from harness.cli import main

    status = main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


def run_cli_captured(*argv):
    """The CLI in-process where ``capsys`` cannot reach (a module-scoped fixture): returns
    (exit status, stdout, stderr)."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from harness.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        status = main(list(argv))
    return status, out.getvalue(), err.getvalue()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
