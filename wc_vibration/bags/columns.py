"""One topic's stamps and float64 fields out of MCAP bags at the storage's speed.

rosbags yields one message at a time and walks every record of every chunk (a course bag interleaves five
topics, two of them 300-byte Imus): ~21 us per wanted message. Here the ``mcap`` library reads the file's
summary (chunk indexes, channels); each chunk that holds the wanted channel is read and decompressed once
(zstd / lz4, the libraries ``mcap`` itself uses), the channel's message index gives the offset of every
message in it, and numpy gathers the header stamp and the wanted fields of all of them at once at their
CDR offsets (:data:`wc_vibration.bags.cdr.FIELDS`), frame_id lengths varying per message.

:func:`read_columns` returns None where it cannot be sure to return exactly what the per-message path
returns — a storage other than MCAP, a file without a summary or message indexes, a message that is not
plain CDR of the layout, counts that disagree — and the caller then takes the per-message path.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .cdr import ENCAPSULATION, FIELDS, SIZES
from .io import storage_files

_OP_CHUNK, _OP_MESSAGE_INDEX, _OP_MESSAGE = 0x06, 0x07, 0x05
_MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time
_INDEX_ENTRY = np.dtype([("log_time", "<u8"), ("offset", "<u8")])


class _Unsure(Exception):
    """This file or message cannot be taken by the fast path; the caller falls back."""


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    raise _Unsure(f"chunk compression {compression!r}")


def _gather(buffer: np.ndarray, at: np.ndarray, width: int) -> np.ndarray:
    """``width`` bytes at each offset ``at`` (M,) of ``buffer``, shape (M, width) (callers check the bounds).

    Offsets of one step (messages of one size in a row: every chunk the package writes, most of any
    recorder's) are a strided view of the buffer, copied once; others are gathered index by index.
    """
    if at.size > 1:
        step = at[1] - at[0]
        if step >= width and np.all(np.diff(at) == step):
            view = np.lib.stride_tricks.as_strided(buffer[at[0]:], shape=(at.size, width), strides=(step, 1),
                                                   writeable=False)
            return view.copy()
    return buffer[at[:, None] + np.arange(width)]


def decode_at(buffer: np.ndarray, starts: np.ndarray, lengths: np.ndarray, msgtype: str,
              fields: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Header stamps [ns] (M,) and float64 ``fields`` (M, F) of the CDR messages at ``starts`` (M,) with
    ``lengths`` (M,) bytes in ``buffer`` (uint8); _Unsure for anything but little-endian plain CDR of the
    layout (the per-message path then gives the exact error)."""
    if np.any(lengths < ENCAPSULATION + 12) or np.any(starts + lengths > buffer.size):
        raise _Unsure("a message shorter than a stamped header")
    head = _gather(buffer, starts, ENCAPSULATION + 12)
    if np.any(head[:, 0] != 0) or np.any(head[:, 1] != 1):
        raise _Unsure("not little-endian plain CDR")
    sec = head[:, 4:8].copy().view("<i4").ravel().astype(np.int64)
    nsec = head[:, 8:12].copy().view("<u4").ravel().astype(np.int64)
    frame_id = head[:, 12:16].copy().view("<u4").ravel().astype(np.int64)
    body_end = 12 + frame_id  # relative to the CDR body, which starts after the encapsulation
    payload = ENCAPSULATION + (body_end + 7) // 8 * 8
    if np.any(lengths < payload + SIZES[msgtype]):
        raise _Unsure(f"a message too short for {msgtype}")
    values = np.empty((starts.size, len(fields)))
    for j, name in enumerate(fields):
        values[:, j] = _gather(buffer, starts + payload + FIELDS[msgtype][name], 8).copy().view("<f8").ravel()
    return sec * 1_000_000_000 + nsec, values


def _chunks(path: Path, topic: str):
    """(decompressed records as uint8, message offsets (M,), record lengths (M,), log times (M,)) of every
    chunk of one MCAP file that holds ``topic``, through the summary and the message indexes."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception as err:  # noqa: BLE001 - truncated, no summary: the per-message path says what
            raise _Unsure(f"no summary ({err})") from None
        if summary is None or not summary.chunk_indexes:
            raise _Unsure("no chunk index")
        ids = [c.id for c in summary.channels.values() if c.topic == topic]
        if len(ids) != 1 or summary.channels[ids[0]].message_encoding != "cdr":
            raise _Unsure("not one CDR channel")
        channel = ids[0]
        for index in summary.chunk_indexes:
            if channel not in index.message_index_offsets:
                continue
            stream.seek(index.message_index_offsets[channel])
            op, length = struct.unpack("<BQ", stream.read(9))
            record = stream.read(length)
            if op != _OP_MESSAGE_INDEX or struct.unpack_from("<H", record)[0] != channel:
                raise _Unsure("bad message index")
            (size,) = struct.unpack_from("<I", record, 2)
            entries = np.frombuffer(record, _INDEX_ENTRY, size // 16, 6)
            if entries.size == 0:
                continue
            stream.seek(index.chunk_start_offset)
            op, length = struct.unpack("<BQ", stream.read(9))
            chunk = stream.read(length)
            if op != _OP_CHUNK or len(chunk) != length:
                raise _Unsure("bad chunk")
            uncompressed, = struct.unpack_from("<Q", chunk, 16)
            (name_len,) = struct.unpack_from("<I", chunk, 28)
            compression = chunk[32:32 + name_len].decode()
            (records_len,) = struct.unpack_from("<Q", chunk, 32 + name_len)
            start = 40 + name_len
            records = memoryview(chunk)[start:start + records_len]  # no copy of an uncompressed chunk
            buffer = np.frombuffer(_decompress(records, compression, uncompressed), np.uint8)
            at = entries["offset"].astype(np.int64)
            if np.any(at + _MESSAGE_HEAD > buffer.size) or np.any(buffer[at] != _OP_MESSAGE):
                raise _Unsure("message index does not point at messages")
            record_len = _gather(buffer, at + 1, 8).copy().view("<u8").ravel().astype(np.int64)
            yield buffer, at + _MESSAGE_HEAD, record_len - (_MESSAGE_HEAD - 9), entries["log_time"].astype(np.int64)


def _file_columns(path: Path, topic: str, msgtype: str, fields: Sequence[str]):
    times, stamps, values = [], [], []
    for buffer, starts, lengths, log_times in _chunks(path, topic):
        s, v = decode_at(buffer, starts, lengths, msgtype, fields)
        times.append(log_times)
        stamps.append(s)
        values.append(v)
    if not times:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty((0, len(fields)))
    return np.concatenate(times), np.concatenate(stamps), np.concatenate(values)


def _mcap_files(path: Path) -> list[Path] | None:
    files = storage_files(path)
    return files if files and all(f.suffix == ".mcap" for f in files) else None


def read_raw(path: str | Path, topic: str, expected: int) -> tuple[list[int], list[bytes]] | None:
    """Log times [ns] and raw CDR of every message of ``topic``, in bag time order, through the message
    indexes (a few messages of a long bag, e.g. course markers, without walking every chunk); None where
    :func:`read_columns` would step aside."""
    files = _mcap_files(Path(path))
    if files is None:
        return None
    found: list[tuple[int, int, bytes]] = []
    try:
        for number, file in enumerate(files):
            for buffer, starts, lengths, log_times in _chunks(file, topic):
                for t, a, n in zip(log_times.tolist(), starts.tolist(), lengths.tolist()):
                    found.append((t, number, buffer[a:a + n].tobytes()))
    except (_Unsure, OSError, struct.error, ValueError):
        return None
    if len(found) != expected:
        return None
    found.sort(key=lambda m: (m[0], m[1]))
    return [t for t, _, _ in found], [raw for _, _, raw in found]


def read_columns(path: str | Path, topic: str, msgtype: str, fields: Sequence[str],
                 expected: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Stamps [ns] (N,) and ``fields`` (N, F) of every message of ``topic`` in bag time order, or None when
    the fast path is not sure (see the module docstring); ``expected`` is the count the bag states."""
    files = _mcap_files(Path(path))
    if msgtype not in FIELDS or files is None:
        return None
    parts = []
    try:
        for file in files:
            parts.append(_file_columns(file, topic, msgtype, fields))
    except (_Unsure, OSError, struct.error, ValueError):
        return None
    times = np.concatenate([p[0] for p in parts])
    if times.size != expected:
        return None
    order = np.argsort(times, kind="stable")  # rosbags yields messages by log time, files in order on ties
    stamps = np.concatenate([p[1] for p in parts])[order]
    values = np.concatenate([p[2] for p in parts])[order]
    return stamps, values
