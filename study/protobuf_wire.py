"""The two pieces of the protobuf wire format the recorder writes by hand.

Protobuf wire format (protobuf.dev/programming-guides/encoding): a field is a varint tag
(number << 3 | wire type) then its value; wire type 1 is a little-endian double, 2 a varint
length and that many bytes (sub-messages, strings, packed repeated fields). The recorder
fills bytes templates instead of building library messages at 500 Hz; tests compare its
bytes with what the protobuf library decodes.
"""

from __future__ import annotations


def varint(value: int) -> bytes:
    """``value`` (>= 0) as a base-128 varint, least significant group first."""
    # Unrolled up to five bytes (every nanosecond field of a Timestamp): the loop below
    # costs about 1 us for those, and the recorder writes one per message.
    if value < 0x80:
        return bytes((value,))
    if value < 0x4000:
        return bytes((value & 0x7F | 0x80, value >> 7))
    if value < 0x200000:
        return bytes((value & 0x7F | 0x80, value >> 7 & 0x7F | 0x80, value >> 14))
    if value < 0x10000000:
        return bytes((value & 0x7F | 0x80, value >> 7 & 0x7F | 0x80, value >> 14 & 0x7F | 0x80, value >> 21))
    if value < 0x800000000:
        return bytes((value & 0x7F | 0x80, value >> 7 & 0x7F | 0x80, value >> 14 & 0x7F | 0x80, value >> 21 & 0x7F | 0x80, value >> 28))
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def length_delimited(number: int, payload: bytes) -> bytes:
    """Field ``number`` holding ``payload`` (wire type 2)."""
    return varint(number << 3 | 2) + varint(len(payload)) + payload


__all__ = ["length_delimited", "varint"]
