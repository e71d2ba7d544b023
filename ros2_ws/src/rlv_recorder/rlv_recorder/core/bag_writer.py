"""Write a rosbag2 bag directory: one chunked MCAP file (profile ``ros2``) + ``metadata.yaml``.

Executive summary
-----------------
`BagWriter` turns ``(topic, log_time, cdr_bytes)`` into what ``ros2 bag info/play DIR``
expects (docs/recording.md):

- ``DIR/DIR_0.mcap``: header profile ``ros2``; one schema per type, encoding ``ros2msg``,
  holding the full definition (`msg_definitions.full_definition`); one channel per topic,
  message encoding ``cdr``, channel metadata ``offered_qos_profiles`` (rosbag2 YAML, see
  `qos_yaml`) and ``topic_type_hash``; zstd chunks with message indexes; a summary with
  statistics, chunk indexes and a ``rosbag2`` metadata record; a footer. CRCs: every chunk,
  the summary and the whole data section (``DataEnd.data_section_crc``), so that a reader
  can check a file in one pass (`mcap_check`).
- ``DIR/metadata.yaml``: ``rosbag2_bagfile_information`` version 8, written on `close`.

Crash safety: a chunk is closed and flushed to the OS as soon as it holds ``chunk_bytes`` of
data, or spans ``chunk_span_ns`` of log time, or ``chunk_wall_s`` of wall time has passed
since its first message (`poll` checks the latter while idle). A SIGKILL then loses at most
the chunk in progress; `rlv_recorder.core.bag_reader` recovers the rest.

Up-front checks (`check_output`): the directory must not exist (or be empty), its parent
must be writable and hold at least ``min_free_bytes``, so that a bad path fails at start
with `BagWriterError`, never mid-run. ``ENOSPC`` during the run is caught by the caller.
"""
import os
import shutil
import time

from mcap.writer import CompressionType, IndexType, Writer
import yaml

from . import msg_definitions, qos_yaml

METADATA_VERSION = 8
ROS_DISTRO = 'jazzy'
LIBRARY = 'rlv_recorder (python mcap writer)'
DEFAULT_CHUNK_BYTES = 512 * 1024
DEFAULT_CHUNK_SPAN_NS = 1_000_000_000
DEFAULT_CHUNK_WALL_S = 1.0
DEFAULT_MIN_FREE_BYTES = 200 * 1024 * 1024
# A message record costs its data plus opcode, length, channel id, sequence and two times.
MESSAGE_RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8


class BagWriterError(RuntimeError):
    """The bag cannot be written (path exists, unwritable, too little free space, ...)."""


def check_output(path, min_free_bytes=DEFAULT_MIN_FREE_BYTES):
    """Fail early, with a message naming the cause, when ``path`` cannot become a bag.

    Parameters
    ----------
    path : str
        Bag directory to create.
    min_free_bytes : int
        Free space the file system of ``path`` must have [bytes].
    """
    path = os.path.abspath(path)
    if os.path.exists(path) and (not os.path.isdir(path) or os.listdir(path)):
        raise BagWriterError(f'bag path {path} exists already and is not an empty directory')
    parent = os.path.dirname(path)
    probe_dir = parent
    while not os.path.isdir(probe_dir):
        if os.path.exists(probe_dir):
            raise BagWriterError(f'cannot create bag {path}: {probe_dir} is not a directory')
        probe_dir = os.path.dirname(probe_dir)
    if not os.access(probe_dir, os.W_OK | os.X_OK):
        raise BagWriterError(f'cannot create bag {path}: {probe_dir} is not writable')
    free = shutil.disk_usage(probe_dir).free
    if free < min_free_bytes:
        raise BagWriterError(
            f'cannot record to {path}: only {free / 2**20:.1f} MiB free on its file system, '
            f'{min_free_bytes / 2**20:.1f} MiB required (--min-free-mb)')


class _Topic:
    __slots__ = ('name', 'type', 'channel_id', 'qos_yaml', 'type_hash', 'count')

    def __init__(self, name, type_name, channel_id, qos_text, type_hash):
        self.name, self.type, self.channel_id = name, type_name, channel_id
        self.qos_yaml, self.type_hash, self.count = qos_text, type_hash, 0


class BagWriter:
    """Sequential writer of one rosbag2 MCAP bag (not thread-safe: one writer thread).

    Parameters
    ----------
    path : str
        Bag directory (created; must not exist or be empty).
    compression : {'zstd', 'lz4', 'none'}
        Chunk compression.
    chunk_bytes, chunk_span_ns, chunk_wall_s : int, int, float
        Chunk closing thresholds: uncompressed size [bytes], log-time span [ns], wall time
        since the chunk's first message [s].
    min_free_bytes : int
        Free space required at start [bytes].
    custom_data : dict of str, optional
        ``custom_data`` of metadata.yaml (strings only).
    """

    def __init__(self, path, compression='zstd', chunk_bytes=DEFAULT_CHUNK_BYTES,
                 chunk_span_ns=DEFAULT_CHUNK_SPAN_NS, chunk_wall_s=DEFAULT_CHUNK_WALL_S,
                 min_free_bytes=DEFAULT_MIN_FREE_BYTES, custom_data=None):
        kinds = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                 'none': CompressionType.NONE}
        if compression not in kinds:
            raise ValueError(f'compression {compression!r} is not one of {sorted(kinds)}')
        if chunk_bytes <= 0 or chunk_span_ns <= 0 or chunk_wall_s <= 0:
            raise ValueError('chunk_bytes, chunk_span_ns and chunk_wall_s must be positive')
        check_output(path, min_free_bytes)
        self.path = os.path.abspath(path)
        self.compression = compression
        self.file_name = os.path.basename(self.path) + '_0.mcap'
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._chunk_bytes, self._chunk_span_ns = int(chunk_bytes), int(chunk_span_ns)
        self._chunk_wall_s = float(chunk_wall_s)
        try:
            os.makedirs(self.path, exist_ok=True)
            self._stream = open(os.path.join(self.path, self.file_name), 'wb')
        except OSError as exc:
            raise BagWriterError(f'cannot create bag {self.path}: {exc.strerror}') from None
        # The writer's own size trigger is set out of reach: chunks close on our thresholds,
        # each followed by a flush of the stream.
        self._writer = Writer(self._stream, chunk_size=4 * self._chunk_bytes + 2**20,
                              compression=kinds[compression], index_types=IndexType.ALL,
                              use_chunking=True, use_statistics=True, use_summary_offsets=True,
                              enable_data_crcs=True)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._stream.flush()
        self._topics = {}
        self._schemas = {}
        self._chunk_used = 0
        self._chunk_first_log = None
        self._chunk_first_wall = None
        self.first_log_time = None
        self.last_log_time = None
        self.message_count = 0
        self.closed = False

    # -- topics -------------------------------------------------------------------------
    def add_topic(self, name, type_name, qos_profiles=(), definition=None, type_hash=None):
        """Register a topic (idempotent for the same type); returns its channel id.

        ``qos_profiles`` is a list of `qos_yaml` dicts (the publishers' offers);
        ``definition`` and ``type_hash`` default to the installed interface files.
        """
        if name in self._topics:
            topic = self._topics[name]
            if topic.type != type_name:
                raise BagWriterError(
                    f'topic {name} has type {topic.type}, cannot also record {type_name}')
            return topic.channel_id
        if type_name not in self._schemas:
            text = definition if definition is not None else \
                msg_definitions.full_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=text.encode('utf-8'))
        if type_hash is None:
            type_hash = msg_definitions.type_description_hash(type_name)
        qos_text = qos_yaml.dump_profiles(qos_profiles)
        channel_id = self._writer.register_channel(
            topic=name, message_encoding='cdr', schema_id=self._schemas[type_name],
            metadata={'offered_qos_profiles': qos_text, 'topic_type_hash': type_hash})
        self._topics[name] = _Topic(name, type_name, channel_id, qos_text, type_hash)
        return channel_id

    def has_topic(self, name):
        """True once ``name`` has been registered."""
        return name in self._topics

    def fill_offered_qos(self, name, qos_profiles):
        """Set a topic's ``offered_qos_profiles`` if it is still empty (known only later).

        Goes into ``metadata.yaml`` and the MCAP's rosbag2 metadata record written at close;
        the channel record keeps what was known when the topic was registered.
        """
        topic = self._topics.get(name)
        if topic is not None and qos_profiles and not qos_yaml.parse_profiles(topic.qos_yaml):
            topic.qos_yaml = qos_yaml.dump_profiles(qos_profiles)

    @property
    def counts(self):
        """Messages written per topic, ``{topic: count}``."""
        return {t.name: t.count for t in self._topics.values()}

    # -- messages -----------------------------------------------------------------------
    def write(self, topic, log_time_ns, data, publish_time_ns=None, sequence=0):
        """Append one serialized message; closes the chunk when a threshold is reached."""
        record = self._topics[topic]
        log_time_ns = int(log_time_ns)
        # A message that would stretch the open chunk beyond its span starts a new one.
        if self._chunk_first_log is not None and \
                abs(log_time_ns - self._chunk_first_log) >= self._chunk_span_ns:
            self.flush()
        self._writer.add_message(
            channel_id=record.channel_id, log_time=log_time_ns, data=data,
            publish_time=log_time_ns if publish_time_ns is None else int(publish_time_ns),
            sequence=int(sequence) & 0xFFFFFFFF)
        record.count += 1
        self.message_count += 1
        if self.first_log_time is None or log_time_ns < self.first_log_time:
            self.first_log_time = log_time_ns
        if self.last_log_time is None or log_time_ns > self.last_log_time:
            self.last_log_time = log_time_ns
        if self._chunk_first_log is None:
            self._chunk_first_log, self._chunk_first_wall = log_time_ns, time.monotonic()
        self._chunk_used += len(data) + MESSAGE_RECORD_OVERHEAD
        if self._chunk_used >= self._chunk_bytes:
            self.flush()
        else:
            self.poll()

    def poll(self):
        """Close the open chunk if it is older than ``chunk_wall_s`` (call while idle too)."""
        if (self._chunk_first_wall is not None
                and time.monotonic() - self._chunk_first_wall >= self._chunk_wall_s):
            self.flush()

    def flush(self):
        """Close the open chunk (with its message indexes) and hand it to the OS."""
        self._writer.flush()
        self._chunk_used = 0
        self._chunk_first_log = self._chunk_first_wall = None

    # -- closing ------------------------------------------------------------------------
    def metadata(self):
        """The ``rosbag2_bagfile_information`` dict of what has been written so far."""
        start = self.first_log_time or 0
        duration = (self.last_log_time - self.first_log_time) if self.message_count else 0
        topics = [{
            'topic_metadata': {
                'name': t.name, 'type': t.type, 'serialization_format': 'cdr',
                'offered_qos_profiles': t.qos_yaml, 'type_description_hash': t.type_hash,
            },
            'message_count': t.count,
        } for t in self._topics.values()]
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.message_count,
            'topics_with_message_count': topics,
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{
                'path': self.file_name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': duration},
                'message_count': self.message_count,
            }],
            'custom_data': dict(self.custom_data),
            'ros_distro': ROS_DISTRO,
        }

    def close(self):
        """Write the summary and footer, then ``metadata.yaml``; returns the metadata dict."""
        if self.closed:
            return self.metadata()
        info = self.metadata()
        text = dump_metadata(info)
        # Inside the MCAP too, as rosbag2's MCAP plugin writes it (name "rosbag2").
        self._writer.add_metadata('rosbag2', {'serialized_metadata': text,
                                              'ROS_DISTRO': ROS_DISTRO})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        self.closed = True
        write_metadata_file(self.path, info)
        return info

    def abort(self):
        """Close the file without a summary (after a write error); keeps what is on disk."""
        if not self.closed:
            self.closed = True
            try:
                self._stream.close()
            except OSError:
                pass


def dump_metadata(info):
    """YAML text of ``{'rosbag2_bagfile_information': info}``."""
    return yaml.safe_dump({'rosbag2_bagfile_information': info}, default_flow_style=False,
                          sort_keys=False)


def write_metadata_file(bag_dir, info):
    """Write ``bag_dir/metadata.yaml`` atomically (temporary file + rename)."""
    final = os.path.join(bag_dir, 'metadata.yaml')
    temporary = final + '.tmp'
    with open(temporary, 'w', encoding='utf-8') as handle:
        handle.write(dump_metadata(info))
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, final)
    return final
