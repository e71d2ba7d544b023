"""Integrity check of an MCAP file: which parts are intact, which chunk is damaged and where.

Executive summary
-----------------
`check(path)` reads the whole file once and returns a `CheckResult`:

- Fast path (an intact file): the footer and summary parse, the summary CRC (footer
  ``summary_crc``) and the data-section CRC (``DataEnd.data_section_crc``, over every byte
  before the DataEnd record) match. Nothing else is needed: every byte of the file is covered.
- Otherwise the records are walked linearly (opcode, length): each Chunk is decompressed and
  its ``uncompressed_crc`` checked, its Message Index records are compared with the messages
  the chunk really holds, and every other record must fit the file. A record that does not
  parse (zero-filled range, flipped length) is skipped by searching for the next chunk
  header whose CRC matches. Each problem becomes a `Damage` naming the byte offset, the
  chunk number and the log-time span it covers; the messages of the intact chunks are kept
  (``messages``) so that a reader can offer them (``--skip-damaged``) or rewrite the file
  (``bag_info --repair``).

A file that ends without a footer (recorder killed, disk full) is damaged too: its end is
missing, and a record cut in the middle is named.

Cost: the fast path is one CRC pass (0.2 s for the 38 MiB bag of a 500 s flight); the walk
parses every record in Python (about 20 s for that bag on a loaded 2-core machine), and is
needed only for files without a data-section CRC or with damage. Resynchronisation after
an unreadable record looks for zstd or lz4 chunk headers (the recorder's compressions);
in an uncompressed file the walk stops at the first unreadable record.
"""
from io import BytesIO
import mmap
import struct
import zlib

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Schema
from mcap.stream_reader import breakup_chunk

MAGIC = b'\x89MCAP0\r\n'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
OP_CHUNK, OP_MESSAGE_INDEX, OP_DATA_END = 0x06, 0x07, 0x0F
KNOWN_OPCODES = frozenset(range(0x01, 0x10))
RECORD_PREFIX = 9  # opcode (1) + length (8)
FOOTER_RECORD = RECORD_PREFIX + 8 + 8 + 4
DATA_END_RECORD = RECORD_PREFIX + 4
# Chunk body before the compression name: 3 x u64 times/size, u32 crc, u32 name length.
_CHUNK_NAME_OFFSET = RECORD_PREFIX + 8 + 8 + 8 + 4
_COMPRESSION_MARKERS = (b'\x04\x00\x00\x00zstd', b'\x03\x00\x00\x00lz4', b'\x00\x00\x00\x00')


class Damage:
    """One damaged part: byte offset, chunk number (1-based, or None) and the cause."""

    __slots__ = ('offset', 'chunk', 'cause', 'span_ns', 'lost_messages')

    def __init__(self, offset, cause, chunk=None, span_ns=None, lost_messages=None):
        self.offset, self.cause, self.chunk = offset, cause, chunk
        self.span_ns, self.lost_messages = span_ns, lost_messages

    def describe(self, chunk_total=None):
        """``chunk 12 of 60 at byte 1234 (log time 11.00-12.00 s): cause``."""
        where = f'byte {self.offset}'
        if self.chunk is not None:
            of = f' of {chunk_total}' if chunk_total else ''
            where = f'chunk {self.chunk}{of} at byte {self.offset}'
        if self.span_ns is not None:
            where += f' (log time {self.span_ns[0] / 1e9:.2f}-{self.span_ns[1] / 1e9:.2f} s)'
        return f'{where}: {self.cause}'

    def as_dict(self):
        return {'offset': self.offset, 'chunk': self.chunk, 'cause': self.cause,
                'span_ns': list(self.span_ns) if self.span_ns else None,
                'lost_messages': self.lost_messages}


class CheckResult:
    """What `check` found: ``intact``, ``damage`` list, and for the walk the intact contents.

    Attributes
    ----------
    intact : bool
        Every CRC matches and the footer is present (the fast path succeeded).
    damage : list of Damage
    chunk_total : int
        Chunks found (intact and damaged).
    schemas, channels : dict
        Schema and Channel records by id (walk only).
    messages : list of mcap.records.Message
        Messages of the intact chunks in file order (walk only).
    readable_bytes : int
        Bytes up to the end of the last intact record.
    truncated_at : int or None
        File size when the file ends without its footer.
    """

    def __init__(self):
        self.intact = False
        self.damage = []
        self.chunk_total = 0
        self.schemas, self.channels = {}, {}
        self.messages = []
        self.keep_messages = True
        self.readable_bytes = 0
        self.truncated_at = None

    def summary_line(self, path):
        """One line naming the file and the (first) damaged part."""
        first = self.damage[0].describe(self.chunk_total)
        more = f' (+{len(self.damage) - 1} more damaged part(s))' if len(self.damage) > 1 else ''
        cut = '' if self.truncated_at is None else \
            f'; the file is truncated (ends at byte {self.truncated_at} without a footer)'
        return f'{path} is damaged: {first}{more}{cut}'


def check(path):
    """Check the MCAP file at ``path`` (see module docstring); returns a `CheckResult`."""
    with open(path, 'rb') as handle:
        size = handle.seek(0, 2)
        if size == 0:
            result = CheckResult()
            result.damage.append(Damage(0, 'the file is empty'))
            return result
        with mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as data:
            tail = _check_tail(data, size)
            if tail == (True, True):
                result = CheckResult()
                result.intact = True
                result.readable_bytes = size
                return result
            # Without a data-section CRC (older bags) the walk checks every chunk; it keeps
            # the messages only when there is damage, to spare memory on intact files. A file
            # without an intact footer, or failing its data CRC, is damaged: one walk.
            summary_damage = [] if tail is None or tail[0] else [Damage(
                size - len(MAGIC) - FOOTER_RECORD,
                'the summary CRC does not match (summary or footer damaged)')]
            if tail is not None and tail[1] is None:
                # No data-section CRC to tell: a first walk checks without keeping messages.
                result = _walk(data, size, keep_messages=False)
                if not result.damage and not summary_damage:
                    result.intact = True
                    return result
            result = _walk(data, size, keep_messages=True)
            result.damage.extend(summary_damage)
            return result


def _check_tail(data, size):
    """(summary CRC ok, data CRC ok or None when not recorded) from an intact footer, or None."""
    if size < 2 * len(MAGIC) + FOOTER_RECORD + DATA_END_RECORD:
        return None
    if data[size - len(MAGIC):] != MAGIC:
        return None
    footer = size - len(MAGIC) - FOOTER_RECORD
    if data[footer] != OP_FOOTER:
        return None
    summary_start, _, summary_crc = struct.unpack_from('<QQI', data, footer + RECORD_PREFIX)
    summary_ok = True
    if summary_start:
        covered = data[summary_start:footer + RECORD_PREFIX + 16] \
            if summary_start < footer else b''
        summary_ok = bool(summary_crc) and zlib.crc32(covered) == summary_crc
    data_end = summary_start - DATA_END_RECORD if summary_start else footer - DATA_END_RECORD
    if not 0 < data_end < footer or data[data_end] != OP_DATA_END:
        return (False, None)
    (data_crc,) = struct.unpack_from('<I', data, data_end + RECORD_PREFIX)
    data_ok = None if not data_crc else zlib.crc32(data[:data_end]) == data_crc
    return (summary_ok, data_ok)


def _walk(data, size, keep_messages):
    """Linear record walk locating every damaged part (module docstring)."""
    result = CheckResult()
    result.keep_messages = keep_messages
    chunk = None  # (number, offset, span, messages of the chunk) awaiting its indexes
    indexes = {}
    pos = len(MAGIC) if data[:len(MAGIC)] == MAGIC else 0
    footer_seen = False
    data_end_pos = None
    while pos < size:
        if pos + RECORD_PREFIX > size:
            result.damage.append(Damage(pos, f'the file ends inside a record header '
                                             f'({size - pos} of {RECORD_PREFIX} bytes)'))
            result.truncated_at = size
            break
        opcode = data[pos]
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        end = pos + RECORD_PREFIX + length
        if opcode != OP_MESSAGE_INDEX and chunk is not None:
            _close_chunk(result, chunk, indexes)
            chunk, indexes = None, {}
        if opcode not in KNOWN_OPCODES or end > size:
            resumed = _resync(data, pos + 1, size)
            if resumed is None and end > size and opcode in KNOWN_OPCODES:
                if opcode == OP_CHUNK:
                    result.chunk_total += 1
                result.damage.append(Damage(
                    pos, f'the file ends inside this record (opcode 0x{opcode:02x}, at byte '
                    f'{size} of {end}): truncated',
                    chunk=result.chunk_total if opcode == OP_CHUNK else None,
                    span_ns=_chunk_span(data, pos) if opcode == OP_CHUNK else None))
                result.truncated_at = size
                break
            skipped = (resumed if resumed is not None else size) - pos
            result.damage.append(Damage(pos, f'unreadable record (opcode 0x{opcode:02x}, '
                                             f'length {length}); {skipped} bytes skipped'))
            if resumed is None:
                break
            pos = resumed
            continue
        body = bytes(data[pos + RECORD_PREFIX:end])
        if opcode == OP_CHUNK:
            result.chunk_total += 1
            chunk = _read_chunk(result, pos, body)
            if chunk[3] is None:  # its length may be wrong too: go on at the next good chunk
                chunk = None
                resumed = _resync(data, pos + 1, size)
                if resumed is None:
                    break
                pos = resumed
                continue
        elif opcode == OP_MESSAGE_INDEX:
            if chunk is None:
                result.damage.append(Damage(pos, 'message index without a chunk'))
            else:
                _add_index(result, pos, body, indexes)
        elif opcode in (OP_SCHEMA, OP_CHANNEL) and data_end_pos is None:
            _read_definition(result, opcode, body, pos)
        elif opcode == OP_DATA_END:
            data_end_pos = pos
            (data_crc,) = struct.unpack_from('<I', body)
            if data_crc and zlib.crc32(data[:pos]) != data_crc and not result.damage:
                result.damage.append(Damage(pos, 'data section CRC mismatch outside the '
                                                 'chunks (a header or metadata record)'))
        elif opcode == OP_FOOTER:
            footer_seen = True
            result.readable_bytes = end
            break
        result.readable_bytes = end
        pos = end
    if chunk is not None:
        _close_chunk(result, chunk, indexes)
    if not footer_seen and result.truncated_at is None:
        result.truncated_at = size
        result.damage.append(Damage(result.readable_bytes,
                                    'the file ends without summary and footer (recording '
                                    'interrupted?)'))
    result.damage.sort(key=lambda d: d.offset)
    return result


def _plausible_chunk(data, pos):
    marker = bytes(data[pos + _CHUNK_NAME_OFFSET:pos + _CHUNK_NAME_OFFSET + 8])
    return any(marker.startswith(m) for m in _COMPRESSION_MARKERS[:2]) or \
        marker[:4] == _COMPRESSION_MARKERS[2]


def _chunk_span(data, pos):
    if pos + RECORD_PREFIX + 16 > len(data):
        return None
    return struct.unpack_from('<QQ', data, pos + RECORD_PREFIX)


def _resync(data, start, size):
    """Offset of the next chunk whose record parses and whose CRC matches, or None."""
    candidates = []
    for marker in _COMPRESSION_MARKERS[:2]:
        found = data.find(marker, start + _CHUNK_NAME_OFFSET)
        while found != -1:
            offset = found - _CHUNK_NAME_OFFSET
            if offset >= start and data[offset] == OP_CHUNK and _chunk_ok(data, offset, size):
                candidates.append(offset)
                break
            found = data.find(marker, found + 1)
    return min(candidates) if candidates else None


def _chunk_ok(data, offset, size):
    (length,) = struct.unpack_from('<Q', data, offset + 1)
    end = offset + RECORD_PREFIX + length
    if end > size:
        return False
    try:
        record = Chunk.read(ReadDataStream(BytesIO(bytes(data[offset + RECORD_PREFIX:end]))))
        breakup_chunk(record, validate_crc=True)
    except Exception:  # noqa: BLE001 - any failure means: not a chunk start
        return False
    return True


def _read_chunk(result, pos, body):
    """(number, offset, span, [(channel, log_time, offset in chunk)]) or None if damaged."""
    number = result.chunk_total
    span = struct.unpack_from('<QQ', body) if len(body) >= 16 else None
    try:
        record = Chunk.read(ReadDataStream(BytesIO(body)))
        records = breakup_chunk(record, validate_crc=True)
    except Exception as exc:  # noqa: BLE001 - CRC, decompression, struct errors alike
        cause = str(exc) or type(exc).__name__
        if 'crc validation failed' in cause:
            cause = 'CRC mismatch (' + cause.split(', ', 1)[-1] + ')'
        result.damage.append(Damage(pos, cause, chunk=number, span_ns=span))
        return (number, pos, span, None)
    if record.uncompressed_crc == 0:
        result.damage.append(Damage(pos, 'chunk without CRC', chunk=number, span_ns=span))
    messages = []
    for item in records:
        if isinstance(item, Schema):
            result.schemas.setdefault(item.id, item)
        elif isinstance(item, Channel):
            result.channels.setdefault(item.id, item)
        else:
            messages.append(item)
    return (number, pos, span, messages)


def _add_index(result, pos, body, indexes):
    try:
        channel_id, records_length = struct.unpack_from('<HI', body)
        entries = list(struct.iter_unpack('<QQ', body[6:6 + records_length]))
        if records_length % 16 or 6 + records_length != len(body):
            raise ValueError('length mismatch')
    except (struct.error, ValueError) as exc:
        result.damage.append(Damage(pos, f'unreadable message index ({exc})'))
        return
    indexes[channel_id] = [t for t, _ in entries]


def _close_chunk(result, chunk, indexes):
    """Keep the chunk's messages if its indexes agree with them; else record the damage."""
    number, pos, span, messages = chunk
    if messages is None:
        return
    times = {}
    for message in messages:
        times.setdefault(message.channel_id, []).append(message.log_time)
    if {c: sorted(t) for c, t in times.items()} != {c: sorted(t) for c, t in indexes.items()}:
        result.damage.append(Damage(pos, 'the message index after the chunk disagrees with '
                                         'its messages (data intact)', chunk=number,
                                    span_ns=span))
    if result.keep_messages:
        result.messages.extend(messages)


def _read_definition(result, opcode, body, pos):
    try:
        stream = ReadDataStream(BytesIO(body))
        if opcode == OP_SCHEMA:
            item = Schema.read(stream)
            result.schemas.setdefault(item.id, item)
        else:
            item = Channel.read(stream)
            result.channels.setdefault(item.id, item)
    except (McapError, struct.error, UnicodeDecodeError, EOFError) as exc:
        result.damage.append(Damage(pos, f'unreadable schema/channel record ({exc})'))


__all__ = ['CheckResult', 'Damage', 'check']
