"""Read the leading time stamp of a CDR message without decoding it.

A ``std_msgs/Header`` (and a ``builtin_interfaces/Time``, e.g. ``rosgraph_msgs/Clock``) as the
first field puts ``int32 sec`` and ``uint32 nanosec`` right after the 4-byte CDR
encapsulation header, whose second byte gives the byte order (0 big, 1 little endian).
This keeps the recorder's per-message work to one ``struct.unpack_from``.
"""
import struct

_LITTLE = struct.Struct('<iI')
_BIG = struct.Struct('>iI')
NS_PER_S = 1_000_000_000


class StampError(ValueError):
    """Bytes too short or with an unknown encapsulation to hold a leading stamp."""


def leading_stamp_ns(data):
    """Stamp [ns] of a CDR message whose first field is a Header or a Time.

    Parameters
    ----------
    data : bytes
        Serialized message (``rclpy.serialization.serialize_message`` output).

    Returns
    -------
    int
        ``sec * 1e9 + nanosec``.
    """
    if len(data) < 12:
        raise StampError(f'CDR message of {len(data)} bytes is too short for a stamp')
    kind = data[1]
    if kind in (0x01, 0x03):  # CDR_LE, PL_CDR_LE
        sec, nanosec = _LITTLE.unpack_from(data, 4)
    elif kind in (0x00, 0x02):  # CDR_BE, PL_CDR_BE
        sec, nanosec = _BIG.unpack_from(data, 4)
    else:
        raise StampError(f'unknown CDR encapsulation 0x{data[0]:02x}{data[1]:02x}')
    return sec * NS_PER_S + nanosec
