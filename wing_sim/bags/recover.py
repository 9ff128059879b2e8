"""Recovery of a bag whose recorder was killed: a SIGKILLed recorder leaves an MCAP file without
summary and footer and no metadata.yaml. Every complete chunk in it is readable record by record;
`recover_bag` streams through them with the `mcap` package's StreamReader, stops at the first
truncated record, and writes the messages into a new, complete bag (the damaged one is left untouched).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

from wing_sim.bags.reading import typestore

__all__ = ["RecoveryReport", "recover_bag"]


@dataclass(frozen=True)
class RecoveryReport:
    """What recover_bag found: messages per topic recovered, bytes of the damaged file that were
    read as complete records, its size, and why reading stopped (None: the file was complete)."""

    source: str
    output: str
    messages: dict
    bytes_recovered: int
    file_size: int
    stopped_by: str | None

    @property
    def total(self) -> int:
        return sum(self.messages.values())

    def to_dict(self) -> dict:
        return {"source": self.source, "output": self.output, "messages": self.messages, "total": self.total,
                "bytes_recovered": self.bytes_recovered, "file_size": self.file_size, "stopped_by": self.stopped_by}


_MCAP_MAGIC = b"\x89MCAP0\r\n"


class _CountingFile:
    """Read-only file wrapper that knows how far the last completely parsed record reached."""

    def __init__(self, fh):
        self._fh = fh
        self.pos = 0

    def read(self, n=-1):
        data = self._fh.read(n)
        self.pos += len(data)
        return data


def recover_bag(path, output=None) -> RecoveryReport:
    """Rebuild a complete bag (MCAP, metadata.yaml) from the readable records of an MCAP file
    whose writer died (no summary, no footer, maybe a truncated last chunk).

    path: the bag directory or the .mcap file; output: the new bag directory (must not exist;
    default `<bag>_recovered` next to it). Message order, times, topics, types and QoS are kept.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.metadata import parse_qos

    src = Path(path)
    if src.is_dir():
        files = sorted(src.glob("*.mcap"))
        if not files:
            raise ValueError(f"bag: no .mcap file in {src}")
        src_file, bag_dir = files[0], src
    else:
        src_file, bag_dir = src, src.parent
    out = Path(output) if output is not None else bag_dir.with_name(bag_dir.name + "_recovered")
    if out.exists():
        raise ValueError(f"output: {out} exists already")
    with src_file.open("rb") as fh:
        if fh.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            raise ValueError(f"bag: {src_file} is not an MCAP file (it does not start with the MCAP magic); "
                             "nothing to recover")
    store = typestore()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    conns: dict[int, object] = {}
    counts: dict[str, int] = {}
    stopped_by = None
    good = 0
    with src_file.open("rb") as fh, Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        counted = _CountingFile(fh)
        reader = StreamReader(counted, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    conn = conns.get(record.channel_id)
                    if conn is None:
                        ch = channels[record.channel_id]
                        msgtype = schemas[ch.schema_id].name
                        qos = parse_qos(ch.metadata.get("offered_qos_profiles", "")) if ch.metadata else []
                        conn = conns[record.channel_id] = writer.add_connection(
                            ch.topic, msgtype, typestore=store, serialization_format=ch.message_encoding,
                            offered_qos_profiles=qos)
                        counts[ch.topic] = 0
                    writer.write(conn, record.log_time, record.data)
                    counts[channels[record.channel_id].topic] += 1
                good = counted.pos
        except (McapError, EOFError, ValueError, KeyError, OSError, struct.error) as exc:  # struct: a record cut short
            stopped_by = f"{type(exc).__name__}: {exc}"
        writer.set_custom_data("wing_sim.recovered_from", str(src_file))
    if not counts:
        import shutil

        shutil.rmtree(out, ignore_errors=True)
        raise ValueError(f"bag: no complete message in {src_file}; nothing recovered"
                         + (f" (reading stopped at: {stopped_by})" if stopped_by else ""))
    return RecoveryReport(str(src_file), str(out), counts, good, src_file.stat().st_size, stopped_by)
