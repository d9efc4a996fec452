"""protocol.cdr against rclpy's own serialization: both directions, random values, bad bytes."""

from __future__ import annotations

import math
import operator
import struct

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from edt_interfaces.msg import ActuatorState, ResistanceCommand, TetherState
from edt_tether.protocol.cdr import ENCAPSULATION, Codec, MalformedMessage
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

LOOP_TYPES = (TetherState, ResistanceCommand, ActuatorState)
#: rosidl's Python strings are NUL-free text (the C side ends them at the first NUL).
TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=40)
_INTEGER_RANGES = {"uint8": (0, 255), "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1)}


def _strategy(type_name: str) -> st.SearchStrategy:
    if type_name == "double":
        return st.floats(allow_nan=True, allow_infinity=True)
    if type_name == "boolean":
        return st.booleans()
    if type_name == "string":
        return TEXT
    low, high = _INTEGER_RANGES[type_name]
    return st.integers(low, high)


def _leaves(msg_type: type, prefix: str = "") -> list[tuple[str, str]]:
    """The (dotted path, rosidl type) of every primitive and string field, written out here
    from rosidl's introspection, not taken from the codec under test."""
    out = []
    instance = msg_type()
    for name, type_name in msg_type.get_fields_and_field_types().items():
        if "/" in type_name:
            out.extend(_leaves(type(getattr(instance, name)), f"{prefix}{name}."))
        else:
            out.append((f"{prefix}{name}", type_name))
    return out


def _messages(msg_type: type) -> st.SearchStrategy:
    leaves = _leaves(msg_type)

    def build(values: tuple) -> object:
        msg = msg_type()
        for (path, _type_name), value in zip(leaves, values, strict=True):
            *parents, name = path.split(".")
            target = msg
            for parent in parents:
                target = getattr(target, parent)
            setattr(target, name, value)
        return msg

    return st.tuples(*(_strategy(type_name) for _path, type_name in leaves)).map(build)


def _fields(msg: object, msg_type: type) -> tuple:
    """Every field's value, a float as its 8 bytes (so that NaN equals itself, bit for bit)."""
    values = operator.attrgetter(*(path for path, _ in _leaves(msg_type)))(msg)
    return tuple(struct.pack("<d", value) if isinstance(value, float) else value for value in values)


@pytest.mark.parametrize("msg_type", LOOP_TYPES, ids=lambda t: t.__name__)
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_decode_reads_what_rclpy_serializes_and_rclpy_reads_what_encode_writes(msg_type: type, data) -> None:
    msg = data.draw(_messages(msg_type))
    codec = Codec(msg_type)
    decoded = codec.decode(serialize_message(msg))
    assert _fields(decoded, msg_type) == _fields(msg, msg_type)
    encoded = codec.encode(msg)
    assert _fields(deserialize_message(encoded, msg_type), msg_type) == _fields(msg, msg_type)
    assert codec.encode(decoded) == encoded  # a record and a rosidl message encode alike
    assert len(encoded) == len(serialize_message(msg))  # the same layout; padding bytes are zeros here


def test_padding_is_written_as_zeros_and_the_layout_is_cdr() -> None:
    """A worked example: header (sec, nanosec, frame_id "ab"), then a double aligned to 8."""
    command = ResistanceCommand(res_u_ohm=1.5, mode=2, x_ref_m=-3.0, x_ref_dot_m_s=0.25, step=7)
    command.header.stamp.sec, command.header.stamp.nanosec, command.header.frame_id = 4, 9, "ab"
    expected = (ENCAPSULATION + struct.pack("<iII", 4, 9, 3) + b"ab\x00" + b"\x00" * 1
                + struct.pack("<dB", 1.5, 2) + b"\x00" * 7 + struct.pack("<ddI", -3.0, 0.25, 7))
    assert Codec(ResistanceCommand).encode(command) == expected


def test_every_cut_of_a_message_is_refused_as_malformed() -> None:
    codec = Codec(TetherState)
    msg = TetherState(status_message="near yield", step=3)
    msg.header.frame_id = "orbital"
    data = codec.encode(msg)
    for length in range(len(data)):
        with pytest.raises(MalformedMessage, match="TetherState"):
            codec.decode(data[:length])
    assert codec.decode(data).status_message == "near yield"


def test_other_encapsulations_and_bad_strings_are_refused_with_the_reason() -> None:
    codec = Codec(ResistanceCommand)
    data = bytearray(codec.encode(ResistanceCommand()))
    with pytest.raises(MalformedMessage, match="encapsulation 0000 is not plain CDR little endian"):
        codec.decode(b"\x00\x00" + bytes(data[2:]))
    # the frame_id "" is the length 1 at offset 8 and its NUL at 12 (after the encapsulation)
    unterminated = bytearray(data)
    unterminated[16] = 0x41
    with pytest.raises(MalformedMessage, match="not NUL-terminated"):
        codec.decode(bytes(unterminated))
    not_utf8 = bytearray(Codec(ResistanceCommand).encode(_with_frame("é")))
    not_utf8[16] = 0xFF  # the first byte of "é"
    with pytest.raises(MalformedMessage, match="not UTF-8"):
        codec.decode(bytes(not_utf8))


def _with_frame(frame_id: str) -> ResistanceCommand:
    msg = ResistanceCommand()
    msg.header.frame_id = frame_id
    return msg


def test_a_type_with_a_sequence_is_refused_naming_the_field() -> None:
    with pytest.raises(ValueError, match=r"DiagnosticArray\.status: type sequence<.*> is not supported"):
        Codec(DiagnosticArray)


def test_records_compare_by_value_and_blank_is_the_message_default() -> None:
    codec = Codec(ActuatorState)
    blank = codec.blank()
    assert blank == codec.decode(serialize_message(ActuatorState()))
    blank.step = 4
    assert blank != codec.blank()
    assert "step=4" in repr(blank) and repr(blank).startswith("ActuatorState(header=Header(stamp=Time(sec=0")
    assert math.isnan(Codec(TetherState).decode(Codec(TetherState).encode(TetherState(x_m=math.nan))).x_m)


def test_nested_messages_of_one_type_are_records_of_one_class() -> None:
    state = Codec(TetherState).decode(serialize_message(TetherState()))
    command = Codec(ResistanceCommand).blank()
    assert type(state.header) is type(command.header) and state.header == command.header
    command.header = state.header  # what the controller does: the state's stamp on its command
    assert Codec(ResistanceCommand).decode(Codec(ResistanceCommand).encode(command)).header == state.header
