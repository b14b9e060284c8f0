"""Property-based: random and truncated bytes into every parser of the real backend.

The only exceptions allowed out of a parser are the typed protocol errors (``ProtocolError``,
and ``ControllerError`` for an ``E<n>`` line); anything else (an IndexError, a struct.error, a
numpy error) would be a bug that takes a trial down with a traceback instead of a clean stop.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.errors import ControllerError, ProtocolError
from harness.real import dsa_packets as pk
from harness.real import dsa_payloads as pl
from harness.real.ascii import LineAssembler, format_values, parse_command, parse_reply
from harness.real.pad_order import TEXELS

TYPED = (ProtocolError, ControllerError)
reply_alphabet = st.text(alphabet="POSETAV_=(),.-+0123456789e \t@", max_size=80)
chunked = st.lists(st.binary(max_size=40), max_size=12)


@given(st.one_of(st.text(max_size=80), reply_alphabet))
def test_the_reply_parser_raises_only_typed_errors(line):
    try:
        reply = parse_reply(line, "pos")
        reply.floats(7)
    except TYPED:
        pass
    try:
        parse_reply(line, "state").ints()
    except TYPED:
        pass
    try:
        parse_command(line)
    except ProtocolError:
        pass


@given(st.lists(st.floats(-1000, 1000, allow_nan=False), min_size=7, max_size=7))
def test_formatted_values_parse_back_to_themselves(values):
    back = parse_reply(f"P={format_values(values)}", "p").floats(7)
    assert np.allclose(back, values, atol=0.0006)


@given(chunked)
def test_the_line_assembler_raises_only_protocol_errors(chunks):
    lines = LineAssembler(max_line=64)
    for chunk in chunks:
        lines.feed(chunk)
        for _ in range(len(chunk) + 2):
            try:
                line = lines.next_line()
            except ProtocolError:
                continue
            if line is None:
                break
            assert line and not line.startswith("@") and all(" " <= c <= "~" or c == "\t" for c in line)


@given(chunked)
def test_the_packet_reader_raises_only_protocol_errors_and_returns_only_valid_packets(chunks):
    reader = pk.PacketReader(max_payload=64)
    for chunk in chunks:
        reader.feed(chunk)
        for _ in range(len(chunk) + 2):
            try:
                packet = reader.next()
            except ProtocolError:
                continue
            if packet is None:
                break
            assert pk.decode_packet(pk.encode_packet(packet.cmd, packet.payload)) == packet


@given(st.integers(0, 255), st.binary(max_size=80), st.binary(max_size=30).map(lambda b: b.replace(b"\xaa", b"")),
       st.data())
def test_a_packet_is_found_in_garbage_however_the_stream_is_cut(cmd, payload, garbage, data):
    stream = garbage + pk.encode_packet(cmd, payload)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=5)))
    reader = pk.PacketReader()
    found = []
    for a, b in zip([0] + cuts, cuts + [len(stream)]):
        reader.feed(stream[a:b])
        while (packet := reader.next()) is not None:
            found.append(packet)
    assert found == [pk.Packet(cmd, payload)]


@given(st.integers(0, 255), st.binary(min_size=1, max_size=40), st.data())
def test_a_truncated_packet_is_never_a_packet(cmd, payload, data):
    packet = pk.encode_packet(cmd, payload)
    cut = data.draw(st.integers(0, len(packet) - 1))
    reader = pk.PacketReader()
    reader.feed(packet[:cut])
    assert reader.next() is None


@given(st.binary(max_size=60), st.binary(max_size=1100))
def test_payload_parsers_raise_only_protocol_errors(small, big):
    for parse in (pl.parse_controller_info, pl.parse_sensor_info, pl.parse_matrix_info, pl.parse_configure,
                  pl.parse_error_code):
        try:
            parse(small)
        except ProtocolError:
            pass
    for payload in (small, big):
        try:
            frame = pl.decode_frame(payload, TEXELS)
            assert frame.values.shape == (TEXELS,) and int(frame.values.max(initial=0)) <= 4095
        except ProtocolError:
            pass


@given(st.binary(max_size=400), st.integers(0, 600))
def test_rle_decoding_raises_only_protocol_errors(data, texels):
    try:
        values = pl.rle_decode(data, texels)
        assert len(values) == texels and int(values.max(initial=0)) <= 4095
    except ProtocolError:
        pass


@settings(max_examples=50)
@given(st.lists(st.integers(0, 4095), min_size=TEXELS, max_size=TEXELS), st.booleans(), st.integers(0, 2**32 - 1))
def test_any_frame_round_trips(values, rle, timestamp):
    values = np.array(values, np.uint16)
    frame = pl.decode_frame(pl.encode_frame(timestamp, values, rle), TEXELS)
    assert frame.timestamp_ms == timestamp and np.array_equal(frame.values, values)


@given(st.lists(st.integers(0, 4095), min_size=TEXELS, max_size=TEXELS), st.data())
def test_a_truncated_frame_is_a_protocol_error(values, data):
    payload = pl.encode_frame(0, np.array(values, np.uint16), data.draw(st.booleans()))
    cut = data.draw(st.integers(0, len(payload) - 1))
    try:
        frame = pl.decode_frame(payload[:cut], TEXELS)
    except ProtocolError:
        return
    # an RLE frame cut between units can only decode if its counts still add up, which they cannot
    raise AssertionError(f"a frame cut to {cut} of {len(payload)} bytes decoded to {frame}")


@given(st.lists(st.floats(-1000, 1000, allow_nan=False), min_size=7, max_size=7), st.data())
def test_a_truncated_reply_never_becomes_a_line(values, data):
    line = f"POS={format_values(values)}\r\n".encode()
    cut = data.draw(st.integers(0, len(line) - 2))  # the newline is lost
    lines = LineAssembler()
    lines.feed(line[:cut])
    assert lines.next_line() is None
