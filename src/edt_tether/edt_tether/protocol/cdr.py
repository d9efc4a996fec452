"""The loop messages' serialized form (CDR) read and written directly, without rosidl's conversion.

A lockstep step sends three messages around a ring of three processes. rclpy takes each one
out of Fast DDS as bytes and converts it into a Python message (``deserialize_message`` of a
TetherState: ~23 us here), and converts each outgoing message back (~10 us with no reader);
a raw subscription (``raw=True``) hands the callback the bytes and ``Publisher.publish`` sends
bytes as they are. :class:`Codec` reads and writes those bytes with :mod:`struct`: a decode
is a few ``unpack_from`` calls into a :class:`Record` (the message's fields as plain
attributes), an encode one ``attrgetter`` and a few ``pack`` calls. Measured with
``benchmarks/bench_dds_lockstep.py``'s relay, raw bytes against rosidl messages on each hop:
1.36-1.56x the round trips a second (five pairs in one invocation, 2026-12-20).

The format is the one rmw_fastrtps writes for these types (plain CDR, XCDR1, little endian):
a 4-byte encapsulation header ``00 01 00 00``, then the fields in declaration order, nested
messages inline, each primitive aligned to its size (at most 8) from the end of the header,
a string as a ``uint32`` length that counts its terminating NUL, the UTF-8 bytes and the NUL.
Padding bytes are written as zeros (rclpy leaves whatever was in memory). Supported are
messages of primitive fields, strings and nested messages of those, which is what the three
loop messages are; a type with an array, a sequence or a bounded string is refused when its
codec is built. ``tests/unit/test_cdr.py`` checks both directions against rclpy's own
serialization for random values of the three types (NaN, infinities, any unicode text).

ROS-free: a codec is built from a rosidl message class (its ``get_fields_and_field_types()``
and an instance's nested fields), but it imports nothing of rclpy. A decode of bytes that are
not such a message (another encapsulation, too short, a string that is not NUL-terminated
UTF-8) raises :class:`MalformedMessage` with the reason; the nodes count and drop it.
"""

from __future__ import annotations

import functools
import operator
import struct
from collections.abc import Callable
from typing import Any

#: CDR little endian, no options: what rmw_fastrtps writes and the only encapsulation read.
ENCAPSULATION = b"\x00\x01\x00\x00"
_HEADER_SIZE = len(ENCAPSULATION)
#: rosidl type name -> (struct code, size in bytes = CDR alignment), zero value.
_PRIMITIVES: dict[str, tuple[str, int, Any]] = {
    "boolean": ("?", 1, False), "uint8": ("B", 1, 0), "int8": ("b", 1, 0), "uint16": ("H", 2, 0),
    "int16": ("h", 2, 0), "uint32": ("I", 4, 0), "int32": ("i", 4, 0), "uint64": ("Q", 8, 0),
    "int64": ("q", 8, 0), "float": ("f", 4, 0.0), "double": ("d", 8, 0.0),
}
_STRING = "string"
_LENGTH = struct.Struct("<I")


class MalformedMessage(ValueError):
    """Bytes that do not decode as the codec's message type (the message names why)."""


class Record:
    """A message's fields as plain attributes (a subclass per type, see :func:`record_class`):
    what a decode returns and what an encode reads, nested messages as records of their own."""

    __slots__ = ()

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and all(
            getattr(self, name) == getattr(other, name) for name in self.__slots__)

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__slots__)
        return f"{type(self).__name__}({fields})"


def record_class(name: str, fields: tuple[str, ...]) -> type[Record]:
    """A :class:`Record` subclass with ``fields`` as slots and a positional ``__init__``."""
    for field in fields:
        if not field.isidentifier():
            raise ValueError(f"{name}: field name {field!r} is not an identifier")
    namespace: dict[str, Any] = {}
    body = "".join(f"\n    self.{field} = {field}" for field in fields) or "\n    pass"
    exec(f"def __init__(self, {', '.join(fields)}):{body}", namespace)  # noqa: S102 - names checked above
    return type(name, (Record,), {"__slots__": fields, "__init__": namespace["__init__"]})


class _Tree:
    """One message type's layout: its record class and, per field, a primitive, a string or a
    nested tree."""

    def __init__(self, msg_type: type) -> None:
        self.name = msg_type.__name__
        fields = msg_type.get_fields_and_field_types()
        instance = msg_type()
        self.fields: list[tuple[str, str | _Tree]] = []
        for field, type_name in fields.items():
            if type_name in _PRIMITIVES or type_name == _STRING:
                self.fields.append((field, type_name))
            elif "/" in type_name and "[" not in type_name and "<" not in type_name:
                self.fields.append((field, _tree(type(getattr(instance, field)))))
            else:
                raise ValueError(f"{self.name}.{field}: type {type_name} is not supported by the CDR codec "
                                 "(primitives, unbounded strings and nested messages only)")
        self.record = record_class(self.name, tuple(field for field, _ in self.fields))

    def leaves(self, prefix: str = "") -> list[tuple[str, str]]:
        """The primitive and string fields in wire order, as dotted paths."""
        out: list[tuple[str, str]] = []
        for field, kind in self.fields:
            if isinstance(kind, _Tree):
                out.extend(kind.leaves(f"{prefix}{field}."))
            else:
                out.append((f"{prefix}{field}", kind))
        return out

    def blank(self) -> Record:
        return self.record(*(kind.blank() if isinstance(kind, _Tree)
                             else "" if kind == _STRING else _PRIMITIVES[kind][2]
                             for _field, kind in self.fields))

    def builder_source(self, names: dict[str, type[Record]], counter: list[int]) -> str:
        """Python source that builds this record from the flat value tuple ``v``."""
        names[f"R{id(self.record)}"] = self.record
        parts = []
        for _field, kind in self.fields:
            if isinstance(kind, _Tree):
                parts.append(kind.builder_source(names, counter))
            else:
                parts.append(f"v[{counter[0]}]")
                counter[0] += 1
        return f"R{id(self.record)}({', '.join(parts)})"


@functools.cache
def _tree(msg_type: type) -> _Tree:
    """One layout (and record class) per message type, so that nested messages of one type are
    records of one class in every codec (a TetherState's header and a ResistanceCommand's)."""
    return _Tree(msg_type)


class Codec:
    """Decode and encode one message type's CDR bytes (see the module docstring)."""

    def __init__(self, msg_type: type) -> None:
        tree = _tree(msg_type)
        self.msg_type = msg_type
        self._tree = tree
        self.record = tree.record
        leaves = tree.leaves()
        self.paths = tuple(path for path, _kind in leaves)
        self._values: Callable[[Any], tuple[Any, ...]] = operator.attrgetter(*self.paths)  # type: ignore[assignment]
        if len(self.paths) == 1:
            getter = self._values
            self._values = lambda record: (getter(record),)
        # runs of primitives between strings: (None, [codes, sizes]) or (index of a string, None)
        self._segments: list[tuple[int, int, tuple[tuple[str, int], ...] | None]] = []
        run: list[tuple[str, int]] = []
        for index, (_path, kind) in enumerate(leaves):
            if kind == _STRING:
                if run:
                    self._segments.append((index - len(run), index, tuple(run)))
                    run = []
                self._segments.append((index, index + 1, None))
            else:
                code, size, _zero = _PRIMITIVES[kind]
                run.append((code, size))
        if run:
            self._segments.append((len(leaves) - len(run), len(leaves), tuple(run)))
        #: (segment index, offset % 8) -> the segment's Struct, padding included.
        self._structs: dict[tuple[int, int], struct.Struct] = {}
        names: dict[str, type[Record]] = {}
        source = tree.builder_source(names, [0])
        self._build: Callable[[list[Any]], Record] = eval(f"lambda v: {source}", names)  # noqa: S307 - generated above

    def blank(self) -> Record:
        """A record of zero values and empty strings (a message's defaults for these types)."""
        return self._tree.blank()

    def _struct(self, segment: int, offset: int) -> struct.Struct:
        """The Struct of a primitive run that starts at ``offset`` (alignment depends on it mod 8)."""
        key = (segment, offset % 8)
        packer = self._structs.get(key)
        if packer is None:
            run = self._segments[segment][2]
            assert run is not None
            fmt, position = ["<"], offset
            for code, size in run:
                pad = -position % size
                fmt.append("x" * pad + code)
                position += pad + size
            packer = self._structs[key] = struct.Struct("".join(fmt))
        return packer

    def encode(self, msg: Any) -> bytes:
        """The CDR bytes of ``msg`` (a :class:`Record` or anything with the fields, a rosidl
        message included). Raises ``struct.error`` for a value its field cannot hold."""
        values = self._values(msg)
        parts = [ENCAPSULATION]
        offset = 0
        for segment, (start, stop, run) in enumerate(self._segments):
            if run is None:
                data = values[start].encode()
                pad = -offset % 4
                parts.append(b"\x00" * pad + _LENGTH.pack(len(data) + 1) + data + b"\x00")
                offset += pad + 4 + len(data) + 1
            else:
                packer = self._struct(segment, offset)
                parts.append(packer.pack(*values[start:stop]))
                offset += packer.size
        return b"".join(parts)

    def decode(self, data: bytes) -> Record:
        """The record of CDR bytes; :class:`MalformedMessage` if they are not this type's."""
        if data[:2] != ENCAPSULATION[:2]:
            raise MalformedMessage(f"{self.record.__name__}: encapsulation {bytes(data[:2]).hex() or 'none'} "
                                   f"is not plain CDR little endian ({ENCAPSULATION[:2].hex()})")
        name = self.record.__name__
        values: list[Any] = []
        offset = 0
        try:
            for segment, (_start, _stop, run) in enumerate(self._segments):
                if run is None:
                    offset += -offset % 4
                    (length,) = _LENGTH.unpack_from(data, _HEADER_SIZE + offset)
                    begin = _HEADER_SIZE + offset + 4
                    text = data[begin:begin + length]
                    if length == 0 or len(text) != length or text[-1] != 0:
                        raise MalformedMessage(f"{name}: string of {length} bytes at {offset} "
                                               "is cut short or not NUL-terminated")
                    values.append(text[:-1].decode())
                    offset += 4 + length
                else:
                    packer = self._struct(segment, offset)
                    values.extend(packer.unpack_from(data, _HEADER_SIZE + offset))
                    offset += packer.size
        except struct.error as error:
            raise MalformedMessage(f"{name}: {len(data)} bytes are too few ({error})") from None
        except UnicodeDecodeError as error:
            raise MalformedMessage(f"{name}: a string is not UTF-8 ({error.reason})") from None
        return self._build(values)


def decoding(codec: Codec, callback: Callable[[Record], None],
             refused: Callable[[MalformedMessage], None]) -> Callable[[bytes], None]:
    """A raw subscription's callback: ``callback`` gets the record of each sample's bytes,
    ``refused`` the error of bytes that do not decode (the sample is then dropped)."""

    def take(data: bytes) -> None:
        try:
            record = codec.decode(data)
        except MalformedMessage as error:
            refused(error)
            return
        callback(record)

    take.__name__ = getattr(callback, "__name__", take.__name__)
    return take
