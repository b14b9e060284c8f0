"""The SDH joint-controller client: CAN framing on python-can's virtual bus, retries, limits, e-stop."""

import itertools

import numpy as np
import pytest
from fake_link import ReplyLink

from harness import sdh2
from harness.errors import ControllerError, HandError, HandLimitError, HandTimeoutError, ProtocolError
from harness.hand import HandLimits
from harness.real.links import can_frames, open_can
from harness.real.sdh import SDHClient, SdhTiming, tightened

FAST = SdhTiming(reply_timeout_s=0.05, retries=2, flush_s=0.0, poll_s=0.0, move_margin_s=0.5,
                 wait_full_duration=False, estop_timeout_s=0.05)
_channels = itertools.count()


class ScriptedLink(ReplyLink):
    """A controller in a function: ``respond(line) -> reply bytes or None``; records every line sent."""

    description = "scripted"

    def __init__(self, respond):
        super().__init__()
        self.respond = respond
        self.sent: list[str] = []
        self._partial = b""
        self.broken = False

    def send(self, data):
        if self.broken:
            raise HandError("link is broken")
        self._partial += data
        while b"\n" in self._partial:
            line, self._partial = self._partial.split(b"\n", 1)
            line = line.rstrip(b"\r").decode()
            self.sent.append(line)
            self.reply(self.respond(line))

    def commands(self):
        return [line for line in self.sent if line.strip()]


def controller(overrides=None):
    """A well-behaved controller at rest, with optional per-command replies."""
    values = {"pos": "POS=1.0,2.0,3.0,4.0,5.0,6.0,7.0", "ver": "VER=0.0.3.3", "numaxis": "NUMAXIS=7",
              "p_min": "P_MIN=0,-90,-90,-90,-90,-90,-90", "p_max": "P_MAX=90,90,90,90,90,90,90",
              "vlim": "VLIM=80,100,100,100,100,100,100", "alim": "ALIM=5000,400,1500,400,1500,400,1500",
              "state": "STATE=0,0,0,0,0,0,0", "m": "M=0.5"}
    values.update(overrides or {})

    def respond(line):
        if not line.strip():
            return None
        name = line.split("=")[0]
        if "=" in line and name not in values:
            return (name.upper() + "=" + line.split("=", 1)[1] + "\r\n").encode()  # echo a set
        reply = values.get(name, "E13")
        reply = reply() if callable(reply) else reply
        return None if reply is None else (reply + "\r\n").encode()

    return respond


# -- CAN ------------------------------------------------------------------------------------------
@pytest.fixture
def can_pair():
    channel = f"test-sdh-{next(_channels)}"
    client = open_can("virtual", channel)
    hand_side = open_can("virtual", channel).bus
    yield client, hand_side
    client.close()
    hand_side.shutdown()


def test_a_command_line_is_cut_into_8_byte_frames_on_id_42_without_header(can_pair):
    import can

    client, hand_side = can_pair
    line = b"p=90.000,-45.000,67.500,-90.000,0.000,-45.000,67.500\r\n"
    client.send(line)
    frames = []
    while (msg := hand_side.recv(0.2)) is not None:
        frames.append(msg)
        if bytes(msg.data).endswith(b"\n"):
            break
    assert all(m.arbitration_id == 42 and not m.is_extended_id and len(m.data) <= 8 for m in frames)
    assert b"".join(bytes(m.data) for m in frames) == line
    assert [len(m.data) for m in frames] == [len(c) for c in can_frames(line)] and len(frames) == 7

    reply = b"P=90.000,-45.000,67.500,-90.000,0.000,-45.000,67.500\r\n"
    for chunk in can_frames(reply):
        hand_side.send(can.Message(arbitration_id=43, data=chunk, is_extended_id=False))
    got = b""
    while not got.endswith(b"\n"):
        got += client.recv(0.5)
    assert got == reply


@pytest.mark.parametrize("frame", [dict(arbitration_id=44), dict(arbitration_id=43, is_extended_id=True),
                                   dict(arbitration_id=43, is_remote_frame=True)])
def test_frames_that_are_not_standard_data_frames_on_43_are_refused(can_pair, frame):
    import can

    client, hand_side = can_pair
    hand_side.send(can.Message(data=b"" if frame.get("is_remote_frame") else b"POS=0", **{"is_extended_id": False, **frame}))
    with pytest.raises(ProtocolError, match="unexpected CAN"):
        client.recv(0.5)


def test_the_client_talks_over_can_frames_end_to_end(can_pair):
    """A one-line controller answering ``ver`` on the other end of the virtual bus."""
    import can
    import threading

    client, hand_side = can_pair
    done = threading.Event()

    def hand():
        buffer = b""
        while not done.is_set():
            msg = hand_side.recv(0.05)
            if msg is None:
                continue
            buffer += bytes(msg.data)
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                if line.strip() == b"ver":
                    for chunk in can_frames(b"@booting\r\nVER=0.0.3.3\r\n"):
                        hand_side.send(can.Message(arbitration_id=43, data=chunk, is_extended_id=False))

    thread = threading.Thread(target=hand, daemon=True)
    thread.start()
    try:
        assert SDHClient(client, FAST).command("ver").text == "0.0.3.3"
    finally:
        done.set()
        thread.join()


# -- exchanges, retries, errors ---------------------------------------------------------------------
def test_debug_lines_and_stale_replies_are_skipped():
    link = ScriptedLink(controller({"pos": "@temp ok\r\nSTATE=0,0,0,0,0,0,0\r\nPOS=1,2,3,4,5,6,7"}))
    assert SDHClient(link, FAST).positions().tolist() == [1, 2, 3, 4, 5, 6, 7]


def test_an_error_code_is_a_controller_error_and_is_not_retried():
    link = ScriptedLink(controller({"pos": "E17"}))
    with pytest.raises(ControllerError) as caught:
        SDHClient(link, FAST).positions()
    assert caught.value.code == 17 and caught.value.command == "pos"
    assert link.commands() == ["pos"]


def test_a_garbled_reply_is_retried_after_a_resync():
    replies = iter(["POS=1,2,\xfe", "POS=1,2,3,4,5,6,7"])
    link = ScriptedLink(controller({"pos": lambda: next(replies)}))
    assert SDHClient(link, FAST).positions()[6] == 7
    assert link.sent.count("pos") == 2 and " " in link.sent  # the lone space line between the tries


def test_a_reply_that_never_comes_ends_as_a_timeout_after_the_retries():
    link = ScriptedLink(controller({"pos": None}))
    with pytest.raises(HandTimeoutError, match="no reply to 'pos'"):
        SDHClient(link, FAST).positions()
    assert link.sent.count("pos") == 1 + FAST.retries


def test_a_wrong_echo_is_a_protocol_error():
    link = ScriptedLink(controller({"p": "P=0,0,0,0,0,0,0"}))
    with pytest.raises(ProtocolError, match="echoed"):
        SDHClient(link, FAST).set_targets(np.ones(7))


# -- connect and limits -----------------------------------------------------------------------------
def test_connect_tightens_the_limits_and_never_loosens_them():
    link = ScriptedLink(controller({"p_max": "P_MAX=85,120,90,90,90,90,60", "vlim": "VLIM=200,50,100,100,100,100,100"}))
    client = SDHClient(link, FAST)
    limits = client.connect()
    assert client.firmware == "0.0.3.3"
    assert limits.max_deg == (85.0, 90.0, 90.0, 90.0, 90.0, 90.0, 60.0)
    assert limits.vlim_deg_s == (80.0, 50.0, 100.0, 100.0, 100.0, 100.0, 100.0)
    assert link.commands()[:2] == ["ver", "numaxis"] and link.sent[0] == " "


@pytest.mark.parametrize("reply", ["P_MIN=0,0,0,0,0,0,95", "P_MIN=0,0,0,0,0,0,1e999"])
def test_impossible_limits_are_refused(reply):
    with pytest.raises(ProtocolError):
        SDHClient(ScriptedLink(controller({"p_min": reply})), FAST).connect()


def test_a_hand_with_another_number_of_axes_is_refused():
    with pytest.raises(HandError, match="reports 5 axes"):
        SDHClient(ScriptedLink(controller({"numaxis": "NUMAXIS=5"})), FAST).connect()


def test_the_client_refuses_out_of_limit_values_before_sending():
    link = ScriptedLink(controller())
    client = SDHClient(link, FAST, tightened(HandLimits(), sdh2.MIN_DEG, [90, 60, 90, 90, 90, 90, 90], sdh2.VLIM_DEG_S))
    for call in (lambda: client.set_targets([0, 61, 0, 0, 0, 0, 0]), lambda: client.set_velocities(101.0),
                 lambda: client.set_currents("ilim", 1.2), lambda: client.set_targets([np.nan] * 7)):
        with pytest.raises(HandLimitError):
            call()
    assert link.commands() == []
    client.set_targets([0, 60, 0, 0, 0, 0, 0])
    assert link.commands() == ["p=0.000,60.000,0.000,0.000,0.000,0.000,0.000"]


# -- moves and the emergency stop -----------------------------------------------------------------
def test_waiting_for_a_move_polls_state_until_no_axis_moves():
    states = iter(["STATE=1,1,0,0,0,0,0", "STATE=0,1,0,0,0,0,0", "STATE=4,0,0,0,0,0,0"])
    link = ScriptedLink(controller({"state": lambda: next(states)}))
    client = SDHClient(link, FAST)
    assert client.start_move() == 0.5
    assert client.wait_until_still(0.5).tolist() == [4, 0, 0, 0, 0, 0, 0]
    assert link.commands().count("state") == 3


def test_a_disabled_axis_ends_the_wait_with_an_error():
    link = ScriptedLink(controller({"state": "STATE=1,6,0,0,0,0,0"}))
    with pytest.raises(HandError, match="axis 1 is disabled"):
        SDHClient(link, FAST).wait_until_still(0.1)


def test_a_move_that_never_ends_times_out():
    link = ScriptedLink(controller({"state": "STATE=1,0,0,0,0,0,0"}))
    with pytest.raises(HandTimeoutError, match="did not finish"):
        SDHClient(link, FAST).wait_until_still(0.0)


def test_the_emergency_stop_powers_off_then_holds_the_angles_within_the_limits():
    link = ScriptedLink(controller({"pos": "POS=-0.2,10,20,30,40,50,90.3"}))
    off, angles, errors = SDHClient(link, FAST).emergency_stop()
    assert off and errors == [] and angles[0] == -0.2
    assert link.commands() == ["power=0,0,0,0,0,0,0", "pos", "p=0.000,10.000,20.000,30.000,40.000,50.000,90.000"]


def test_the_emergency_stop_on_a_broken_link_does_not_raise():
    link = ScriptedLink(controller())
    link.broken = True
    off, angles, errors = SDHClient(link, FAST).emergency_stop()
    assert not off and angles is None and len(errors) == 2


def test_the_emergency_stop_keeps_going_when_power_off_is_not_confirmed():
    link = ScriptedLink(controller({"power": None}))
    off, angles, errors = SDHClient(link, FAST).emergency_stop()
    assert not off and angles is not None and "power=0" in errors[0]
    assert link.commands()[-1].startswith("p=")


def test_stop_and_get_duration_are_plain_exchanges():
    link = ScriptedLink(controller({"stop": "STOP", "get_duration": "GET_DURATION=1.25"}))
    client = SDHClient(link, FAST)
    client.stop()
    assert client.get_duration() == 1.25 and link.commands() == ["stop", "get_duration"]


def test_a_reply_with_a_lost_frame_is_retried_not_taken():
    """Eight bytes missing from the middle still parse as a line: the value count catches it."""
    replies = iter(["POS=1.000,2.000,5.000,6.000,7.000", "POS=1,2,3,4,5,6,7"])
    link = ScriptedLink(controller({"pos": lambda: next(replies)}))
    assert SDHClient(link, FAST).positions().tolist() == [1, 2, 3, 4, 5, 6, 7]
