"""The real backend across processes: ``harness emulate --object cylinder`` in one process and
``harness trial --backend real`` pointed at its ports in another, as a lab would run them. The
emulated experimenter holds the object until both fingers grip it with F^d, then lets go, so the
trial ends ok and recognises the cylinder. Loopback addresses only; the socketcan variant needs
a ``vcan0`` interface and skips with the reason where the kernel has none."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

#: The emulator finishes moves faster than the real hand: do not wait the real durations.
FAST = "[hand]\nwait_full_duration = false\npoll_s = 0.001\n"


def _harness(*argv) -> list[str]:
    return [sys.executable, "-m", "harness.cli_entry", *argv]


def _emulator(*argv):
    """Start ``harness emulate`` and return (process, the connection flags it printed)."""
    proc = subprocess.Popen(_harness("emulate", "--object", "cylinder", "--serve-seconds", "300", *argv),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line:
        proc.wait(timeout=30)
        pytest.fail(f"the emulator did not start: {proc.stderr.read()}")
    return proc, line.split()


def _stop(proc) -> str:
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and "Traceback" not in err, err
    return err


def _trial_through(flags: list[str], tmp_path: Path) -> dict:
    config = tmp_path / "fast.toml"
    config.write_text(FAST)
    env = {**os.environ, "HARNESS_DB": str(tmp_path / "h.sqlite"), "HARNESS_REPORTS": str(tmp_path / "reports")}
    done = subprocess.run(_harness("trial", "--object", "cylinder", "--backend", "real", *flags,
                                   "--hand-config", str(config), "--json"),
                          capture_output=True, text=True, env=env, timeout=600, stdin=subprocess.DEVNULL)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    return json.loads(done.stdout)


def test_a_trial_against_an_emulator_in_another_process_over_tcp_ends_ok_and_recognises(tmp_path):
    proc, flags = _emulator()
    try:
        assert all("127.0.0.1" in f for f in flags if f.startswith("socket://"))
        record = _trial_through(flags, tmp_path)
    finally:
        err = _stop(proc)
    assert record["status"] == "ok" and record["backend"] == "real"
    assert record["cycles_completed"] == 3 and record["recognized"] == "cylinder"
    assert "lets go of the cylinder" not in err  # info-level: said only with -v


def _has_vcan() -> bool:
    return Path("/sys/class/net/vcan0").exists()


@pytest.mark.skipif(not _has_vcan(), reason="no vcan0 interface on this machine (modprobe vcan; "
                                            "ip link add dev vcan0 type vcan; ip link set up vcan0)")
def test_a_trial_against_an_emulator_in_another_process_over_vcan_ends_ok(tmp_path):
    proc, flags = _emulator("--transport", "can", "--can-interface", "socketcan", "--can-channel", "vcan0")
    try:
        record = _trial_through(flags, tmp_path)
    finally:
        _stop(proc)
    assert record["status"] == "ok" and record["recognized"] == "cylinder"
