"""The DSACON32m client on a scripted link: start-up quirks, skipping, draining, checks."""


import numpy as np
import pytest
from fake_link import ReplyLink

from harness.errors import ControllerError, HandError, HandTimeoutError
from harness.real import dsa_packets as pk
from harness.real import dsa_payloads as pl
from harness.real.dsa import DSAClient
from harness.real.emu_dsa import CONTROLLER, SENSOR, matrix_info
from harness.real.pad_order import TEXELS


def frame_packet(timestamp_ms, value=0):
    return pk.encode_packet(pk.FRAME, pl.encode_frame(timestamp_ms, np.full(TEXELS, value, np.uint16), True))


class FakeDsa(ReplyLink):
    """A controller in a function: ``respond(packet) -> bytes`` (replies), plus bytes already waiting."""

    description = "fake DSACON32m"

    def __init__(self, respond, waiting=b""):
        super().__init__(waiting)
        self.respond = respond
        self.reader = pk.PacketReader()
        self.requests = []

    def send(self, data):
        self.reader.feed(data)
        while (packet := self.reader.next()) is not None:
            self.requests.append(packet)
            self.reply(self.respond(packet))


def controller(overrides=None, frames=()):
    """A DSACON32m that answers every request; ``frames`` are sent after each configure ack."""
    overrides = overrides or {}

    def respond(packet):
        if packet.cmd in overrides:
            reply = overrides[packet.cmd]
            return reply(packet) if callable(reply) else reply
        if packet.cmd == pk.CONTROLLER_INFO:
            return pk.encode_packet(1, pl.encode_controller_info(CONTROLLER, 18))
        if packet.cmd == pk.SENSOR_INFO:
            return pk.encode_packet(2, pl.encode_sensor_info(SENSOR))
        if packet.cmd == pk.MATRIX_INFO:
            return pk.encode_packet(0x0B, pl.encode_matrix_info(matrix_info(packet.payload[0])))
        if packet.cmd == pk.CONFIGURE:
            acquire, rate, _ = pl.parse_configure(packet.payload)
            single = frame_packet(42, 9) if acquire and rate == 0 else b""
            return pk.encode_packet(3, pl.encode_error_code(0)) + single + b"".join(frames)
        return None

    return respond


def test_connect_reads_the_infos_and_checks_the_six_pads():
    link = FakeDsa(controller(), waiting=pk.STARTUP_GREETING * 3 + frame_packet(1) + frame_packet(2))
    client = DSAClient(link, timeout_s=0.05)
    client.connect()
    assert client.controller.serial_no == CONTROLLER.serial_no and client.controller.can_id is None
    assert [(m.cells_x, m.cells_y) for m in client.matrices] == [(6, 14), (6, 13)] * 3
    assert [p.cmd for p in link.requests] == [3, 1, 2] + [0x0B] * 6
    assert link.requests[0].payload == b"\x01\x00\x00"  # stop streaming, as in the facts sheet


def test_stopping_the_stream_is_retried_until_acknowledged():
    answers = iter([None, None, pk.encode_packet(3, pl.encode_error_code(0))])
    link = FakeDsa(controller({pk.CONFIGURE: lambda p: next(answers)}))
    DSAClient(link, timeout_s=0.02).connect(stop_retries=3)
    assert [p.cmd for p in link.requests[:3]] == [3, 3, 3]


def test_frames_arriving_while_waiting_for_another_reply_are_skipped():
    link = FakeDsa(controller({pk.SENSOR_INFO: frame_packet(5) + pk.encode_packet(2, pl.encode_sensor_info(SENSOR))}))
    assert DSAClient(link, timeout_s=0.05).sensor_info() == SENSOR


def test_a_single_frame_comes_after_the_acknowledgement_and_is_shaped_like_the_pads():
    client = DSAClient(FakeDsa(controller()), timeout_s=0.05)
    frame = client.read_frame()
    assert frame.timestamp_ms == 42
    pads = client.pads(frame)
    assert [p.shape for p in pads] == [(14, 6), (13, 6)] * 3 and int(pads[1][12, 0]) == 0 and int(pads[1][12, 1]) == 9


def test_draining_keeps_the_newest_timestamp_and_skips_a_corrupt_frame():
    corrupt = bytearray(frame_packet(99))
    corrupt[-1] ^= 0xFF
    link = FakeDsa(controller(), waiting=frame_packet(5) + frame_packet(9) + bytes(corrupt) + frame_packet(7))
    client = DSAClient(link, timeout_s=0.05)
    assert client.drain().timestamp_ms == 9
    assert client.bad_packets == 1 and client.drain() is None


def test_an_error_code_in_the_acknowledgement_is_a_controller_error():
    link = FakeDsa(controller({pk.CONFIGURE: pk.encode_packet(3, pl.encode_error_code(5))}))
    with pytest.raises(ControllerError) as caught:
        DSAClient(link, timeout_s=0.05).read_frame()
    assert caught.value.code == 5 and "configure" in caught.value.command


def test_a_controller_that_never_answers_times_out_with_a_clear_message():
    with pytest.raises(HandTimeoutError, match="no controller info reply from the DSACON32m"):
        DSAClient(FakeDsa(lambda p: None), timeout_s=0.02, retries=1).controller_info()


@pytest.mark.parametrize("overrides, message", [
    ({pk.SENSOR_INFO: pk.encode_packet(2, pl.encode_sensor_info(pl.SensorInfo(0, 4, 0, 0, 0, 0)))}, "4 tactile"),
    ({pk.MATRIX_INFO: lambda p: pk.encode_packet(0x0B, pl.encode_matrix_info(matrix_info((p.payload[0] + 1) % 6)))},
     "tactile matrix 0 is 6 x 13"),
])
def test_a_sensor_that_is_not_the_sdh2s_is_refused(overrides, message):
    with pytest.raises(HandError, match=message):
        DSAClient(FakeDsa(controller(overrides)), timeout_s=0.05).connect()
