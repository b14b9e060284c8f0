"""Bring-up commands, connection flags and config files, driven in-process against the emulator."""

import json
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

from harness.errors import ConfigError, HandLimitError
from harness.real.commands import connection_options, emulate, hand, parse_assignments
from harness.real.config import Connection, resolve
from harness.real.faults import Fault, parse_fault

CLI = click.Group("harness", commands={"hand": hand, "emulate": emulate})


def run(*argv):
    result = CliRunner().invoke(CLI, list(argv))
    return result


def _paths(group=CLI, prefix=()):
    for name, command in group.commands.items():
        yield prefix + (name,)
        if isinstance(command, click.Group):
            yield from _paths(command, prefix + (name,))


@pytest.mark.parametrize("path", list(_paths()), ids=" ".join)
def test_every_command_explains_itself_with_an_example(path):
    result = run(*path, "--help")
    assert result.exit_code == 0
    assert "Example" in result.output and "harness " in result.output.split("Example", 1)[1]


def test_importing_the_commands_loads_neither_python_can_nor_pyserial_nor_pybullet():
    code = ("import sys, harness.real.commands, harness.real.config; "
            "print(sorted(m for m in ('can', 'serial', 'pybullet') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_hand_info_reports_firmware_limits_and_temperatures():
    result = run("hand", "info", "--emulate", "--json")
    assert result.exit_code == 0, result.output
    info = json.loads(result.output)
    assert info["firmware"] == "0.0.3.3" and len(info["temperatures_c"]) == 9
    assert info["limits"]["max_deg"] == [90.0] * 7 and info["limits"]["vlim_deg_s"][0] == 80.0
    assert info["tactile"]["cells"] == [[6, 14], [6, 13]] * 3


def test_hand_read_gives_angles_and_a_frame_summary():
    result = run("hand", "read", "--emulate", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert len(data["angles_deg"]) == 7 and len(data["tactile"]["pads"]) == 6
    assert {"name", "contact_cells", "max_value", "force_n"} <= set(data["tactile"]["pads"][0])


def test_hand_move_moves_the_named_axes_and_keeps_the_others():
    result = run("hand", "move", "finger0_proximal=10", "0=30", "--velocity", "50", "--emulate", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["target_deg"] == [30.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert data["reached_deg"][1] == pytest.approx(10.0, abs=0.1)


def test_hand_move_refuses_a_target_outside_the_limits():
    result = run("hand", "move", "1=95", "--emulate")
    assert isinstance(result.exception, HandLimitError) and "axis 1" in str(result.exception)


@pytest.mark.parametrize("argv", [("bogus=3",), ("1=abc",), ("7=0",), ()])
def test_hand_move_usage_errors(argv):
    assert run("hand", "move", *argv, "--emulate").exit_code == 2


def test_hand_off_confirms_power_off():
    result = run("hand", "off", "--emulate", "--json")
    assert result.exit_code == 0 and json.loads(result.output)["powered_off"] is True


def test_without_a_joint_controller_the_error_says_which_flags_to_give():
    result = run("hand", "read")
    assert isinstance(result.exception, ConfigError) and "--can-interface" in str(result.exception)


def test_emulate_prints_the_flags_that_reach_it():
    result = run("emulate", "--serve-seconds", "0", "--json")
    assert result.exit_code == 0, result.output
    where = json.loads(result.output.strip().splitlines()[0])
    assert where["sdh_port"].startswith("socket://127.0.0.1:") and where["tactile_port"].startswith("socket://")


def test_emulate_refuses_a_malformed_fault():
    result = run("emulate", "--fault", "explode@1", "--serve-seconds", "0")
    assert isinstance(result.exception, ConfigError) and "unknown fault kind" in str(result.exception)


def test_emulate_serves_a_client_in_another_thread_over_tcp():
    """The separate-process set-up, in one process: a TCP emulator and the client through pyserial URLs."""
    from harness.real.backend import RealHand
    from harness.real.emulator import Emulator

    with Emulator(seed=1, transport="tcp") as emu:
        where = emu.describe()
        with RealHand.open(None, 1, sdh_port=where["sdh_port"], tactile_port=where["tactile_port"],
                           wait_full_duration=False, poll_s=0.001) as h:
            assert h.emulator is None and h.experimenter is None
            assert h.move([10, 0, 0, 0, 0, 0, 0])[0] == pytest.approx(10, abs=0.1)
            assert len(h.read_tactile().pads) == 6
        assert not emu.powered


def test_an_emulator_in_another_process_serves_a_whole_grasp(tmp_path):
    """``harness emulate --object cylinder`` in a child process; this process is only a client."""
    from harness.grasp import run_grasp
    from harness.real.backend import RealHand
    from harness.recognition.models import find_builtin
    from harness.spec import TrialSpec

    code = ("from harness.real.commands import emulate; "
            "emulate(['--object', 'cylinder', '--seed', '2', '--serve-seconds', '60', '--json'])")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        where = json.loads(child.stdout.readline())
        spec = TrialSpec()
        with RealHand.open(spec, 2, **where, wait_full_duration=False, poll_s=0.001) as h:
            result = run_grasp(h, find_builtin("cylinder"), spec)
        assert result.contacts.force_n >= spec.grasp.force_desired_n
        assert result.frame.distal(0).in_contact and result.frame.distal(2).in_contact
    finally:
        child.terminate()
        child.wait(timeout=10)


# -- connection flags and files ---------------------------------------------------------------------
def test_connection_options_pass_only_the_flags_given():
    seen = {}

    @click.command()
    @connection_options
    def probe(connection):
        seen.update(connection)

    CliRunner().invoke(probe, ["--can-interface", "pcan", "--can-channel", "PCAN_USBBUS1"], catch_exceptions=False)
    assert seen == {"can_interface": "pcan", "can_channel": "PCAN_USBBUS1"}
    seen.clear()
    CliRunner().invoke(probe, ["--emulate"], catch_exceptions=False)
    assert seen == {"emulate": True}


@pytest.mark.parametrize("name, text", [
    ("hand.toml", '[hand]\ncan_interface = "socketcan"\ncan_channel = "can0"\nretries = 4\ntactile_port = "/dev/ttyUSB0"\n'),
    ("hand.ini", "[hand]\ncan_interface = socketcan\ncan_channel = can0\nretries = 4\ntactile_port = /dev/ttyUSB0\n"),
])
def test_a_hand_config_file_sets_the_same_keys_as_the_flags(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    conn = resolve({"can_channel": "can1"}, path)
    assert conn == Connection(can_interface="socketcan", can_channel="can1", retries=4, tactile_port="/dev/ttyUSB0")


def test_a_hand_config_file_can_ask_for_the_emulator(tmp_path):
    path = tmp_path / "emulated.toml"
    path.write_text('emulate = true\nemulate_faults = ["garble:pos@1"]\n')
    result = run("hand", "read", "--hand-config", str(path), "--json")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("text, message", [
    ("[hand]\ncan_interfase = 'x'\n", "unknown hand option 'can_interfase'"),
    ("[hand]\nretries = 'many'\ncan_interface = 'x'\n", "retries must be int"),
    ("[hand]\ntactile_mode = 'burst'\ncan_interface = 'x'\n", "tactile_mode must be one of"),
    ("[hand]\ncan_interface = 'x'\nsdh_port = 'y'\n", "not both"),
])
def test_bad_hand_config_values_are_named(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        resolve({}, path)


def test_a_missing_hand_config_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        resolve({}, tmp_path / "nope.toml")


# -- small parsers --------------------------------------------------------------------------------
def test_axis_assignments_take_numbers_and_names():
    assert parse_assignments(("1=10", "finger2_distal=-5.5")) == {1: 10.0, 6: -5.5}


@pytest.mark.parametrize("text, fault", [
    ("no-reply:m@3", Fault("no-reply", 3, "m")),
    ("no-reply:pos@2+", Fault("no-reply", 2, "pos", onwards=True)),
    ("error:p@2=24", Fault("error", 2, "p", code=24)),
    ("stop-streaming@5+", Fault("stop-streaming", 5, None, onwards=True)),
])
def test_faults_parse_and_print_back(text, fault):
    assert parse_fault(text) == fault and str(fault) == text


@pytest.mark.parametrize("text", ["no-reply@3", "drop-frame:pos@1", "garble:pos@0", "garble:pos@1=3", "boom"])
def test_malformed_faults_are_config_errors(text):
    with pytest.raises(ConfigError):
        parse_fault(text)
