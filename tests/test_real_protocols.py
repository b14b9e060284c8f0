"""Wire formats of the real SDH2: CRC vectors, DSACON32m packets and payloads, ASCII lines."""

import struct

import numpy as np
import pytest

from harness.errors import ControllerError, ProtocolError
from harness.pads import PADS
from harness.real import dsa_packets as pk
from harness.real import dsa_payloads as pl
from harness.real.ascii import LineAssembler, command_name, format_command, parse_command, parse_reply
from harness.real.pad_order import TEXELS, from_wire, to_wire


# -- CRC and packets (facts sheet vectors) --------------------------------------------------------
def test_crc16_check_value():
    assert pk.crc16(b"123456789") == 0x6EB4


def test_the_stop_streaming_packet_matches_the_facts_sheet():
    packet = pk.encode_packet(pk.CONFIGURE, pl.encode_configure(acquire=False, framerate=0, rle=True))
    assert packet == bytes.fromhex("aa aa aa 03 03 00 01 00 00 2f 6a")
    assert pk.decode_packet(packet) == pk.Packet(pk.CONFIGURE, b"\x01\x00\x00")


def test_an_empty_payload_has_no_crc():
    assert pk.encode_packet(pk.SENSOR_INFO) == bytes.fromhex("aa aa aa 02 00 00")
    assert pk.decode_packet(bytes.fromhex("aa aa aa 02 00 00")) == pk.Packet(pk.SENSOR_INFO, b"")


def test_the_reader_finds_packets_across_split_reads_and_skips_the_greeting():
    stream = pk.STARTUP_GREETING * 3 + pk.encode_packet(1, b"\x00\x00abc") + b"\x00junk" + pk.encode_packet(2)
    reader = pk.PacketReader()
    found = []
    for byte in stream:  # one byte per read: the worst split
        reader.feed(bytes([byte]))
        while (packet := reader.next()) is not None:
            found.append(packet)
    assert found == [pk.Packet(1, b"\x00\x00abc"), pk.Packet(2, b"")]
    assert reader.greetings == 3 and reader.skipped == 3 * 4 + 5


def test_a_bad_crc_is_a_protocol_error_and_the_next_packet_is_still_found():
    bad = bytearray(pk.encode_packet(3, b"\x00\x00"))
    bad[-1] ^= 0x01
    reader = pk.PacketReader()
    reader.feed(bytes(bad) + pk.encode_packet(3, b"\x01\x00"))
    with pytest.raises(ProtocolError, match="CRC"):
        reader.next()
    assert reader.next() == pk.Packet(3, b"\x01\x00")


def test_an_implausible_length_is_refused_at_once():
    reader = pk.PacketReader()
    reader.feed(b"\xaa\xaa\xaa\x00\xff\xff")
    with pytest.raises(ProtocolError, match="payload bytes"):
        reader.next()


def test_a_truncated_packet_waits_for_more_bytes():
    packet = pk.encode_packet(0, bytes(range(20)))
    reader = pk.PacketReader()
    reader.feed(packet[:-1])
    assert reader.next() is None
    reader.feed(packet[-1:])
    assert reader.next() == pk.Packet(0, bytes(range(20)))


# -- payloads -----------------------------------------------------------------------------------
def test_controller_info_comes_as_18_bytes_and_can_id_is_then_unknown():
    info = pl.ControllerInfo(0, 123456, 2, 0x0301, 1, 2, 1, 0, 1_000_000, 0x42)
    eighteen = pl.encode_controller_info(info, 18)
    assert len(eighteen) == 18
    assert pl.parse_controller_info(eighteen) == pl.ControllerInfo(0, 123456, 2, 0x0301, 1, 2, 1, 0, 1_000_000, None)
    assert pl.parse_controller_info(pl.encode_controller_info(info, 19)).can_id == 0x42
    with pytest.raises(ProtocolError, match="controller info"):
        pl.parse_controller_info(eighteen[:17])


def test_sensor_and_matrix_info_round_trip_with_their_sizes():
    sensor = pl.SensorInfo(0, 6, 1, 2, 99, 0)
    assert len(pl.encode_sensor_info(sensor)) == 12 and pl.parse_sensor_info(pl.encode_sensor_info(sensor)) == sensor
    matrix = pl.MatrixInfo(0, 3.4, 3.4, 6, 13, b"abcdef", 1, (1.0, 2.0, 3.0), (0.0, 0.5, 0.0), 250.0, 0)
    data = pl.encode_matrix_info(matrix)
    assert len(data) == 52
    back = pl.parse_matrix_info(data)
    assert (back.cells_x, back.cells_y, back.uid, back.texels) == (6, 13, b"abcdef", 78)
    assert back.texel_width == pytest.approx(3.4) and back.center == pytest.approx((1.0, 2.0, 3.0))


@pytest.mark.parametrize("rle", [False, True])
def test_frames_round_trip_with_and_without_rle(rle):
    values = np.zeros(TEXELS, np.uint16)
    values[100:140] = 7
    values[300] = 4095
    payload = pl.encode_frame(123456, values, rle)
    if not rle:
        assert len(payload) == 5 + 2 * TEXELS
    else:
        assert len(payload) < 5 + 2 * TEXELS
    frame = pl.decode_frame(payload, TEXELS)
    assert frame.timestamp_ms == 123456 and bool(frame.flags & pl.FLAG_RLE) == rle
    assert np.array_equal(frame.values, values)


def test_rle_units_hold_a_12_bit_value_and_a_4_bit_count():
    assert pl.rle_decode(struct.pack("<HH", (3 << 12) | 5, (1 << 12) | 4095), 4).tolist() == [5, 5, 5, 4095]
    with pytest.raises(ProtocolError, match="decodes to 4 texels, expected 5"):
        pl.rle_decode(struct.pack("<HH", (3 << 12) | 5, (1 << 12) | 4095), 5)


def test_a_frame_of_the_wrong_size_or_range_is_refused():
    with pytest.raises(ProtocolError, match="texel bytes"):
        pl.decode_frame(pl.encode_frame(0, np.zeros(TEXELS - 1, np.uint16), False), TEXELS)
    too_big = struct.pack("<IB", 0, 0) + struct.pack(f"<{TEXELS}H", *([5000] * TEXELS))
    with pytest.raises(ProtocolError, match="12-bit"):
        pl.decode_frame(too_big, TEXELS)


# -- the pads on the wire -----------------------------------------------------------------------
def test_wire_order_round_trips_and_masks_the_dead_distal_corners():
    flat = np.full(TEXELS, 100, np.uint16)
    pads = from_wire(flat)
    assert [p.shape for p in pads] == [(pad.rows, pad.cols) for pad in PADS]
    for pad, values in zip(PADS, pads):
        assert np.array_equal(values > 0, pad.live_mask)
    assert sum(int(np.count_nonzero(v)) for v in pads) == 462
    assert np.array_equal(to_wire(pads)[:84], flat[:84])


def test_the_row_order_constant_flips_rows_in_both_directions():
    rng = np.random.default_rng(0)
    pads = [np.where(p.live_mask, rng.integers(0, 4096, (p.rows, p.cols)), 0).astype(np.uint16) for p in PADS]
    for row0_at_joint in (True, False):
        assert all(np.array_equal(a, b) for a, b in zip(from_wire(to_wire(pads, row0_at_joint),
                                                                  row0_at_joint=row0_at_joint), pads))
    flipped = from_wire(to_wire(pads, True), row0_at_joint=False)
    assert np.array_equal(flipped[0], pads[0][::-1])


# -- ASCII ----------------------------------------------------------------------------------------
def test_commands_are_written_with_all_axes_and_fixed_decimals():
    assert format_command("p", [10, -0.0001, 0, 0, 0, 0, 90]) == "p=10.000,0.000,0.000,0.000,0.000,0.000,90.000"
    assert format_command("power", [1] * 7, decimals=0) == "power=1,1,1,1,1,1,1"
    assert format_command("p", [5.5], axis=3) == "p(3)=5.500"
    assert command_name("get_duration") == "GET_DURATION" and command_name("p=1,2") == "P"
    assert parse_command("p(3)=5.5") == ("p", 3, "5.5")


def test_replies_parse_into_names_and_values():
    reply = parse_reply("POS=0.000,10.500,-3.25,0,0,0,1e1\r", "pos")
    assert reply.name == "POS" and reply.floats(7).tolist() == [0, 10.5, -3.25, 0, 0, 0, 10]
    assert parse_reply("VER=0.0.3.3").text == "0.0.3.3"
    assert parse_reply("P(2)=4.0").axis == 2 and parse_reply("STOP").text is None
    assert parse_reply("STATE=0,1,0,0,0,0,6").ints(7).tolist() == [0, 1, 0, 0, 0, 0, 6]


@pytest.mark.parametrize("line", ["POS=1,2,3", "POS=1,2,3,4,5,6,nan", "POS=1_0,0,0,0,0,0,0", "pos=1", "P=", "=3"])
def test_malformed_replies_are_protocol_errors(line):
    with pytest.raises(ProtocolError):
        parse_reply(line, "pos").floats(7)


def test_an_error_reply_is_a_controller_error_with_its_code():
    with pytest.raises(ControllerError) as caught:
        parse_reply("E13", "bogus")
    assert caught.value.code == 13 and caught.value.command == "bogus" and "E13" in str(caught.value)


def test_the_line_assembler_skips_debug_lines_and_refuses_binary_garbage():
    lines = LineAssembler()
    lines.feed(b"@debug: hello\r\nPOS=1,2")
    assert lines.next_line() is None
    lines.feed(b",3\r\n\r\nP=\xfe1\r\nM=0.5\r\n")
    assert lines.next_line() == "POS=1,2,3"
    with pytest.raises(ProtocolError, match="garbled"):
        lines.next_line()
    assert lines.next_line() == "M=0.5" and lines.next_line() is None


def test_a_stream_without_line_ends_is_refused():
    lines = LineAssembler(max_line=64)
    lines.feed(b"A" * 65)
    with pytest.raises(ProtocolError, match="without a line end"):
        lines.next_line()
    assert lines.pending == b""
