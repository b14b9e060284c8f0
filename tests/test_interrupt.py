"""Ctrl-C wherever it lands (imports, set-up, the trial) exits 130 without a traceback, and never
leaves a trial stored ``ok``: also when the process started with SIGINT ignored, as a job that a
non-interactive shell starts with ``&`` does (the trial used to run to the end, exit 0)."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("ignored", [False, True], ids=["default", "started-ignored"])
@pytest.mark.parametrize("delay_s", [0.3, 0.6, 1.0])
def test_ctrl_c_exits_130_without_a_traceback(tmp_path, delay_s, ignored):
    db = tmp_path / "h.sqlite"
    env = {**os.environ, "HARNESS_DB": str(db), "HARNESS_REPORTS": str(tmp_path / "reports")}
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli_entry", "trial", "--object", "cylinder", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=_ignore_sigint if ignored else None)
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err and "interrupted" in err
    if db.exists():
        conn = sqlite3.connect(db)
        statuses = [r[0] for r in conn.execute("select status from trials")]
        conn.close()
        assert set(statuses) <= {"aborted"}


def test_an_error_after_a_swallowed_ctrl_c_is_still_an_interruption(monkeypatch):
    """trimesh's optional imports catch BaseException: a press landing there comes back as a
    TypeError a moment later (``ExceptionWrapper | None``). After a press that is exit 130; without
    one the error is not hidden."""
    from harness import cli, exit_codes, interrupt

    def fails(**_):
        raise TypeError("unsupported operand type(s) for |: 'ExceptionWrapper' and 'NoneType'")

    monkeypatch.setattr(cli.cli, "main", fails)
    monkeypatch.setattr(interrupt, "_pressed", True)
    assert cli.main(["trials"]) == exit_codes.INTERRUPTED
    monkeypatch.setattr(interrupt, "_pressed", False)
    with pytest.raises(TypeError):
        cli.main(["trials"])


def test_a_ctrl_c_that_could_not_be_raised_is_not_reported_but_other_errors_are(monkeypatch, capsys):
    """A press landing in a weakref callback of the import system is printed by Python as
    "Exception ignored" with a traceback; it is remembered, so its report is left out."""
    from types import SimpleNamespace

    from harness import interrupt

    seen = []
    monkeypatch.setattr(sys, "__unraisablehook__", seen.append)
    monkeypatch.setattr(interrupt, "_pressed", True)
    interrupt._unraisable(SimpleNamespace(exc_value=KeyboardInterrupt()))
    assert seen == []
    other = SimpleNamespace(exc_value=ValueError("boom"))
    interrupt._unraisable(other)
    assert seen == [other]
    monkeypatch.setattr(interrupt, "_pressed", False)
    unremembered = SimpleNamespace(exc_value=KeyboardInterrupt())
    interrupt._unraisable(unremembered)
    assert seen == [other, unremembered]
