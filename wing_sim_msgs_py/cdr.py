"""Fast CDR (little-endian, XCDR1: what rosbag2 stores and rmw publishes) serialisation of the per-tick
messages, for whole blocks of ticks at once (no ROS import; numpy only).

A message whose strings and sequence lengths are fixed for a run (joint names, frame ids, the number
of modes and flaps) has a fixed byte layout: only its header stamp and its float64 values change from
tick to tick. `Template` holds the bytes of one reference message (serialised once by a real
serialiser: rosbags' in wing_sim.bags.writer, the node's in wing_sim.ros) and the byte offsets of
its stamp and of every float64 in serialisation order (`layout_offsets`, walked from the typestore's
field definitions with the CDR alignment rules); `Template.fill` writes N stamps and an (N, k) array
of values into N copies at once. The value arrays come from the block builders of
wing_sim_msgs_py.layouts (`*_values`), the vectorised twins of the scalar layouts; the tests check
that both give the same bytes as rosbags' serialiser for every templated type.
"""
from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

__all__ = ["ENCAPSULATION", "Template", "layout_offsets", "stamp_ns", "stamps_ns", "split_stamps"]

ENCAPSULATION = 4  # the CDR encapsulation header (00 01 00 00: CDR little endian) before the payload

_SIZES = {"bool": 1, "byte": 1, "char": 1, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2, "int32": 4,
          "uint32": 4, "float32": 4, "int64": 8, "uint64": 8, "float64": 8}
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4   # rosbags.typesys.store.Nodetype values
_TIME = "builtin_interfaces/msg/Time"


def _align(pos: int, size: int) -> int:
    return (pos + size - 1) // size * size


class _Walk:
    """Offsets (from the start of the payload) of the first Time and of every float64 of a message."""

    def __init__(self, fielddefs):
        self.fielddefs = fielddefs
        self.stamp: int | None = None
        self.floats: list[int] = []
        self.padding: list[tuple[int, int]] = []

    def align(self, pos: int, size: int) -> int:
        aligned = _align(pos, size)
        if aligned > pos:
            self.padding.append((pos, aligned))
        return aligned

    def message(self, msg, type_name: str, pos: int) -> int:
        if type_name == _TIME and self.stamp is None:
            self.stamp = _align(pos, 4)       # Time starts with an int32: no padding of its own
        for name, (kind, detail) in self.fielddefs[type_name][1]:
            pos = self.field(getattr(msg, name), kind, detail, pos)
        return pos

    def base(self, value, prim: str, pos: int) -> int:
        if prim == "string":
            return self.align(pos, 4) + 4 + len(value.encode()) + 1
        size = _SIZES[prim]
        pos = self.align(pos, size)
        if prim == "float64":
            self.floats.append(pos)
        return pos + size

    def field(self, value, kind, detail, pos: int) -> int:
        if kind == _BASE:
            return self.base(value, detail[0], pos)
        if kind == _NAME:
            return self.message(value, detail, pos)
        (sub_kind, sub), _ = detail
        if kind == _SEQUENCE:
            pos = self.align(pos, 4) + 4
        for item in value:
            pos = self.base(item, sub[0], pos) if sub_kind == _BASE else self.message(item, sub, pos)
        return pos


def layout_offsets(fielddefs, msg, type_name: str) -> tuple[int | None, list[int], list[tuple[int, int]]]:
    """(offset of the first builtin_interfaces/Time, offsets of every float64 in serialisation order,
    [start, end) ranges of the alignment padding), in bytes from the start of the serialised message
    (encapsulation header included), for the message `msg` (its strings and sequence lengths fix the
    layout). fielddefs: a rosbags typestore's `fielddefs` (type name -> (constants, [(field, (node
    type, detail))])), or conversions.rclpy_fielddefs of an rclpy message class."""
    walk = _Walk(fielddefs)
    walk.message(msg, type_name, 0)
    stamp = None if walk.stamp is None else walk.stamp + ENCAPSULATION
    return (stamp, [p + ENCAPSULATION for p in walk.floats],
            [(a + ENCAPSULATION, b + ENCAPSULATION) for a, b in walk.padding])


def stamp_ns(time_s: float) -> int:
    """A time in s as int ns, rounded like layouts.time."""
    return int(round(float(time_s) * 1e9))


def stamps_ns(time_s) -> np.ndarray:
    """Times in s as int64 ns, rounded like layouts.time (round half to even)."""
    t = np.asarray(time_s, dtype=float)
    if not (np.all(np.isfinite(t)) and np.all(t >= 0.0)):
        raise ValueError("time_s must be finite and >= 0")
    return np.rint(t * 1e9).astype(np.int64)


def split_stamps(ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """int64 ns -> (sec, nanosec) of builtin_interfaces/Time."""
    sec, nanosec = np.divmod(np.asarray(ns, dtype=np.int64), 1_000_000_000)
    return sec, nanosec


class Template:
    """The serialised bytes of one message layout, filled for N ticks at once. The alignment padding
    (`padding` ranges) is zeroed: rclpy's serialiser leaves whatever was in memory there, rosbags
    writes zeros; deserialisers never read it."""

    def __init__(self, reference: bytes, stamp_offset: int | None, float_offsets: Sequence[int],
                 padding: Sequence[tuple[int, int]] = ()):
        reference = bytearray(reference)
        for start, end in padding:
            reference[start:end] = bytes(end - start)
        self.reference = np.frombuffer(bytes(reference), dtype=np.uint8)
        self.padding = list(padding)
        self.size = self.reference.size
        self.stamp_offset = stamp_offset
        offsets = list(float_offsets)
        if any(o % 4 or o + 8 > self.size for o in offsets) or (stamp_offset is not None and stamp_offset + 8 > self.size):
            raise ValueError("template offsets outside the reference message")
        self.n_values = len(offsets)
        self._runs = self._contiguous(offsets)
        self._bytes = bytes(reference)
        self._packs = [(first, first + count, offset, struct.Struct(f"<{count}d").pack_into)
                       for first, offset, count in self._runs]
        self._stamp = struct.Struct("<iI").pack_into

    @staticmethod
    def _contiguous(offsets: list[int]) -> list[tuple[int, int, int]]:
        """[(first value index, byte offset, count)] of runs of adjacent float64s."""
        runs: list[tuple[int, int, int]] = []
        for i, o in enumerate(offsets):
            if runs and runs[-1][1] + 8 * runs[-1][2] == o:
                runs[-1] = (runs[-1][0], runs[-1][1], runs[-1][2] + 1)
            else:
                runs.append((i, o, 1))
        return runs

    def fill(self, values, stamp_ns=None, out: np.ndarray | None = None) -> np.ndarray:
        """(N, size) uint8: N messages with the float64 values (N, n_values) and stamps (N,) int64 ns,
        written into `out` if given (an (N, size) uint8 array whose rows are contiguous, e.g. the payload
        column of wing_sim.bags.mcap_blocks.TickGroup records)."""
        values = np.asarray(values, dtype="<f8")
        if values.ndim != 2 or values.shape[1] != self.n_values:
            raise ValueError(f"values must be (N, {self.n_values}), got {values.shape}")
        n = values.shape[0]
        if out is None:
            out = np.empty((n, self.size), dtype=np.uint8)
        elif out.shape != (n, self.size) or out.dtype != np.uint8 or out.strides[1] != 1:
            raise ValueError(f"out must be ({n}, {self.size}) uint8 with contiguous rows, got {out.shape} {out.dtype}")
        out[:] = self.reference
        for first, offset, count in self._runs:
            out[:, offset:offset + 8 * count].view("<f8")[:] = values[:, first:first + count]
        if self.stamp_offset is not None:
            if stamp_ns is None:
                raise ValueError("this layout has a stamp: give stamp_ns")
            sec, nanosec = split_stamps(stamp_ns)
            o = self.stamp_offset
            out[:, o:o + 4].view("<i4")[:, 0] = sec
            out[:, o + 4:o + 8].view("<u4")[:, 0] = nanosec
        return out

    def one(self, values: Sequence[float], stamp_ns: int | None = None) -> bytes:
        """One message (the same bytes as a row of `fill`): values, a sequence of n_values floats."""
        if len(values) != self.n_values:
            raise ValueError(f"values must have {self.n_values} entries, got {len(values)}")
        buf = bytearray(self._bytes)
        for first, stop, offset, pack in self._packs:
            pack(buf, offset, *values[first:stop])
        if self.stamp_offset is not None:
            self._stamp(buf, self.stamp_offset, *divmod(int(stamp_ns), 1_000_000_000))
        return bytes(buf)

    def messages(self, values, stamp_ns=None) -> list[bytes]:
        """The N messages of `fill` as bytes objects."""
        block = self.fill(values, stamp_ns)
        data, size = block.tobytes(), self.size
        return [data[i:i + size] for i in range(0, len(data), size)]
