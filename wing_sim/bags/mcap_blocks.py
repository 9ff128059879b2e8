"""A rosbag2 bag (format version 9, MCAP storage) written a block of ticks at a time: the bag rosbags'
`Writer` writes (the recorder's writer, wing_sim.ros.recorder), with the records of fixed-size
messages laid out by numpy instead of one Python call per message. No ROS import.

What is written is what rosbags 0.11 writes for the same messages, record for record except where
chunks end: the MCAP header (profile "ros2"), schemas (the typestore's message definitions,
"ros2msg"), channels ("cdr", metadata `offered_qos_profiles` as rosbags dumps it), uncompressed chunks
holding the schema, channel and message records (sequence 0, publish time = log time) with one
message index per channel after each chunk, the "rosbag2" metadata record (`serialized_metadata`,
the bag information of metadata.yaml), data end, the summary (schemas, channels, chunk indexes,
metadata index, statistics, summary offsets) and the footer; CRCs 0 (not computed), as rosbags.
metadata.yaml is rosbags' dictionary (dumped by PyYAML: the same YAML, long values not wrapped).

The single records are the `mcap` package's record classes (mcap.records, framed by its
RecordBuilder). The bulk of a bag, message records and message indexes, are numpy arrays in the MCAP
layout (https://mcap.dev/spec: opcode u8, record length u64, then the fields, little endian): a
`TickGroup` is the records of one tick of several channels whose payloads have a fixed size (every
per-tick state topic of a run), so N ticks are one (N, group size) uint8 array, filled column-wise,
and each channel's index entries are arithmetic (offset = block start + record column + tick x
group size).
"""
from __future__ import annotations

import functools
import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["BagFile", "TickGroup", "MESSAGE_HEADER_BYTES", "CHUNK_BYTES"]

MAGIC = b"\x89MCAP\x30\r\n"
MESSAGE_HEADER_BYTES = 1 + 8 + 2 + 4 + 8 + 8
"""opcode, record length, channel id, sequence, log time, publish time: the bytes before a message's data."""
CHUNK_BYTES = 2**20
"""A chunk is closed once its records pass this size (rosbags: after the message that passes it)."""
_MESSAGE, _MESSAGE_INDEX = 0x05, 0x07
_NONE = (2**63 - 1, 0)          # (start, end) message times before the first message, as rosbags


def _load_mcap() -> None:
    """Import the mcap package's records and RecordBuilder into this module at first use: the model
    library imports without mcap (test_import_layers), only writing a bag needs it."""
    global mcap_records, RecordBuilder
    from mcap import records as mcap_records
    from mcap.data_stream import RecordBuilder


def _dump(data) -> str:
    """Block-style YAML (libyaml's emitter when there, keys in order): what rosbags writes up to where
    long scalars break a line."""
    import yaml

    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), default_flow_style=False,
                     sort_keys=False)


@functools.cache
def _qos_text(qos: tuple) -> str:
    """The channel metadata `offered_qos_profiles` of these rosbags Qos profiles, as rosbags writes it."""
    from rosbags.rosbag2.metadata import dump_qos_v9

    return _dump(dump_qos_v9(list(qos))).strip()


class TickGroup:
    """The MCAP message records of one tick of several channels with fixed payload sizes, in channel
    order: a (N, size) uint8 array holds N ticks (`records`), whose payload columns (`payload`) the
    CDR templates fill in place (wing_sim_msgs_py.cdr.Template.fill(out=...))."""

    def __init__(self, channels: Sequence[tuple[int, int]]):
        """channels: [(channel id, payload bytes)]."""
        self.channels = [(int(c), int(n)) for c, n in channels]
        self.columns: list[int] = []
        reference, col = bytearray(), 0
        for channel_id, size in self.channels:
            self.columns.append(col)
            reference += struct.pack("<BQHIqq", _MESSAGE, size + MESSAGE_HEADER_BYTES - 9, channel_id, 0, 0, 0)
            reference += bytes(size)
            col += MESSAGE_HEADER_BYTES + size
        self.size = col
        self._reference = np.frombuffer(bytes(reference), dtype=np.uint8)

    def records(self, stamps_ns: np.ndarray) -> np.ndarray:
        """(N, size) uint8: N ticks of records, log and publish times stamps_ns (N,) int64 ns, payloads zero."""
        ts = np.asarray(stamps_ns, dtype="<i8")
        out = np.empty((ts.size, self.size), dtype=np.uint8)
        out[:] = self._reference
        for col in self.columns:
            out[:, col + 15:col + 31].view("<i8")[:] = ts[:, None]
        return out

    def payload(self, records: np.ndarray, k: int) -> np.ndarray:
        """The (N, payload bytes) view of channel k's payloads in `records`."""
        col = self.columns[k] + MESSAGE_HEADER_BYTES
        return records[:, col:col + self.channels[k][1]]


class BagFile:
    """A rosbag2 (MCAP, version 9) bag: connections added at first use, single messages
    (`write_bytes`) and blocks of ticks (`write_ticks`) appended in bag order, `close` writes the
    summary and metadata.yaml."""

    def __init__(self, path, custom_data: dict | None = None, store=None, *, library: str | None = None):
        """path: the bag directory (must not exist). store: a rosbags typestore (message definitions
        and type hashes). library: the MCAP header's writer name (default wing_sim's, naming the
        rosbags layout it follows)."""
        from importlib.metadata import version

        _load_mcap()
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"--bag: {self.path} exists already (a bag is never overwritten)")
        if store is None:
            from rosbags.typesys import Stores, get_typestore

            store = get_typestore(Stores.ROS2_JAZZY)
        self.store = store
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.counts: dict[str, int] = {}
        self.path.mkdir(mode=0o755, parents=True)
        self._file = (self.path / f"{self.path.name}.mcap").open("xb")
        self._file.write(MAGIC)
        self._write(mcap_records.Header("ros2", library or f"wing_sim.bags.mcap_blocks (rosbags-{version('rosbags')} layout)"))
        self._schemas: dict[str, mcap_records.Schema] = {}
        self._hashes: dict[str, str] = {}
        self._channels: dict[str, mcap_records.Channel] = {}
        self._types: dict[str, str] = {}
        self._qos: dict[str, tuple] = {}
        self._topics: dict[int, str] = {}
        self._message_counts: dict[int, int] = {}
        self._chunk_indexes: list[mcap_records.ChunkIndex] = []
        self._times = list(_NONE)
        self._new_chunk()

    # -- records -------------------------------------------------------------------------------------
    def _write(self, record) -> int:
        """Write one mcap.records record to the file; its length in bytes."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._file.write(data)
        return len(data)

    def _new_chunk(self) -> None:
        self._pieces: list = []
        self._chunk_size = 0
        self._index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
        self._chunk_times = list(_NONE)

    def _append(self, data) -> int:
        """Append records (bytes-like) to the open chunk; their offset in the chunk."""
        offset = self._chunk_size
        self._pieces.append(data)
        self._chunk_size += memoryview(data).nbytes
        return offset

    def _append_record(self, record) -> None:
        builder = RecordBuilder()
        record.write(builder)
        self._append(builder.end())

    def _indexed(self, channel_id: int, ts: np.ndarray, offsets: np.ndarray) -> None:
        """Index entries of messages appended to the open chunk; counts and time ranges."""
        self._index.setdefault(channel_id, []).append((ts, offsets))
        self._message_counts[channel_id] += ts.size
        first, last = int(ts.min()), int(ts.max())
        for times in (self._times, self._chunk_times):
            times[0], times[1] = min(first, times[0]), max(last, times[1])

    def connection(self, topic: str, msgtype: str, offered_qos: Sequence = ()) -> int:
        """The channel id of a topic; schema and channel records are written at its first use."""
        channel = self._channels.get(topic)
        if channel is None:
            if msgtype not in self._schemas:
                msgdef, _ = self.store.generate_msgdef(msgtype, ros_version=2)
                encoding = "ros2idl" if msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
                schema = self._schemas[msgtype] = mcap_records.Schema(len(self._schemas) + 1, msgdef.encode(), encoding, msgtype)
                self._hashes[msgtype] = self.store.hash_rihs01(msgtype)
                self._append_record(schema)
            channel = self._channels[topic] = mcap_records.Channel(len(self._channels) + 1, topic, "cdr", {
                "offered_qos_profiles": _qos_text(tuple(offered_qos))}, self._schemas[msgtype].id)
            self._types[topic], self._qos[topic], self._topics[channel.id] = msgtype, tuple(offered_qos), topic
            self._message_counts[channel.id] = 0
            self.counts[topic] = 0
            self._append_record(channel)
        elif self._types[topic] != msgtype:
            raise ValueError(f"topic {topic}: type {msgtype} given, the bag has {self._types[topic]}")
        return channel.id

    def write_bytes(self, topic: str, msgtype: str, t_ns: int, data: bytes, offered_qos: Sequence = ()) -> None:
        """Append one serialized (CDR) message at bag time t_ns (ns)."""
        channel_id = self.connection(topic, msgtype, offered_qos)
        t_ns = int(t_ns)
        offset = self._append(struct.pack("<BQHIqq", _MESSAGE, len(data) + MESSAGE_HEADER_BYTES - 9, channel_id, 0,
                                          t_ns, t_ns) + bytes(data))
        self._indexed(channel_id, np.array([t_ns], dtype=np.int64), np.array([offset], dtype=np.int64))
        self.counts[topic] += 1
        self._maybe_close_chunk()

    def write_ticks(self, group: TickGroup, records: np.ndarray, stamps_ns: np.ndarray) -> None:
        """Append N ticks of `group` records ((N, group.size) uint8, rows contiguous; from
        group.records) whose log times are stamps_ns (N,) int64 ns."""
        n = len(stamps_ns)
        if n == 0:
            return
        if records.shape != (n, group.size) or not records.flags.c_contiguous:
            raise ValueError(f"records must be C-contiguous ({n}, {group.size}), got {records.shape}")
        ts = np.asarray(stamps_ns, dtype=np.int64)
        base = self._append(records)
        rows = base + group.size * np.arange(n, dtype=np.int64)
        for (channel_id, _), col in zip(group.channels, group.columns):
            self._indexed(channel_id, ts, rows + col)
            self.counts[self._topics[channel_id]] += n
        self._maybe_close_chunk()

    def _maybe_close_chunk(self) -> None:
        if self._chunk_size > CHUNK_BYTES:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """The open chunk (uncompressed), then its message indexes; the chunk index kept for the summary."""
        data = b"".join(self._pieces)
        start_time, end_time = self._chunk_times
        chunk_start = self._file.tell()
        chunk_length = self._write(mcap_records.Chunk(compression="", data=data, message_end_time=end_time,
                                         message_start_time=start_time, uncompressed_crc=0,
                                         uncompressed_size=len(data)))
        offsets: dict[int, int] = {}
        index_start = self._file.tell()
        for channel_id, parts in self._index.items():
            offsets[channel_id] = self._file.tell()
            entries = np.empty((sum(ts.size for ts, _ in parts), 2), dtype="<u8")
            entries[:, 0] = np.concatenate([ts for ts, _ in parts])
            entries[:, 1] = np.concatenate([o for _, o in parts])
            self._file.write(struct.pack("<BQHI", _MESSAGE_INDEX, 6 + entries.nbytes, channel_id, entries.nbytes))
            self._file.write(entries.tobytes())
        self._chunk_indexes.append(mcap_records.ChunkIndex(
            chunk_length=chunk_length, chunk_start_offset=chunk_start, compression="", compressed_size=len(data),
            message_end_time=end_time, message_index_length=self._file.tell() - index_start,
            message_index_offsets=offsets, message_start_time=start_time, uncompressed_size=len(data)))
        self._new_chunk()

    # -- closing -------------------------------------------------------------------------------------
    def _information(self) -> dict:
        """metadata.yaml's rosbag2_bagfile_information, as rosbags' Writer builds it."""
        from rosbags.rosbag2.metadata import dump_qos_v9

        start, end = self._times
        duration, count = max(0, end - start), sum(self._message_counts.values())
        name = f"{self.path.name}.mcap"
        return {
            "version": 9, "storage_identifier": "mcap", "relative_file_paths": [name],
            "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": topic, "type": self._types[topic], "serialization_format": "cdr",
                                    "offered_qos_profiles": dump_qos_v9(list(self._qos[topic])),
                                    "type_description_hash": self._hashes[self._types[topic]]},
                 "message_count": self._message_counts[channel.id]}
                for topic, channel in self._channels.items()],
            "compression_format": "", "compression_mode": "",
            "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": self.custom_data or None, "ros_distro": "rosbags"}

    def close(self, custom_data: dict | None = None) -> dict[str, int]:
        """Close the bag (summary, footer, metadata.yaml) with these custom_data entries added; the
        message counts per topic."""
        self.custom_data.update({str(k): str(v) for k, v in (custom_data or {}).items()})
        if self._chunk_size:
            self._close_chunk()
        info = self._information()
        metadata_start = self._file.tell()
        metadata_length = self._write(mcap_records.Metadata("rosbag2", {"serialized_metadata": _dump(info).strip()}))
        self._write(mcap_records.DataEnd(0))
        groups, summary_start = [], self._file.tell()
        for opcode, records in ((0x03, self._schemas.values()), (0x04, self._channels.values()),
                                (0x08, self._chunk_indexes), (0x0D, [mcap_records.MetadataIndex(metadata_start, metadata_length,
                                                                                    "rosbag2")])):
            start = self._file.tell()
            for record in records:
                self._write(record)
            if self._file.tell() > start:
                groups.append((opcode, start, self._file.tell() - start))
        start = self._file.tell()
        start_time, end_time = self._times
        self._write(mcap_records.Statistics(
            attachment_count=0, channel_count=len(self._channels), channel_message_counts=dict(
                sorted(self._message_counts.items())), chunk_count=len(self._chunk_indexes),
            message_count=sum(self._message_counts.values()), message_end_time=end_time, message_start_time=start_time,
            metadata_count=1, schema_count=len(self._schemas)))
        groups.append((0x0B, start, self._file.tell() - start))
        offsets_start = self._file.tell()
        for opcode, start, length in groups:
            self._write(mcap_records.SummaryOffset(group_opcode=opcode, group_start=start, group_length=length))
        self._write(mcap_records.Footer(summary_start=summary_start, summary_offset_start=offsets_start, summary_crc=0))
        self._file.write(MAGIC)
        self._file.close()
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(_dump({"rosbag2_bagfile_information": info}), "utf8")
        tmp.replace(self.path / "metadata.yaml")
        return dict(self.counts)
