"""rosbag2 bags through ``rosbags``: reading any bag (directory, bare .mcap / .db3) and writing new ones.

Every failure becomes a :class:`BagError` naming the path and what is wrong with it, so a CLI can print one
line. Written bags go to a hidden sibling path first and are moved into place only when complete.

Known trap (field notes): rosbags' directory reader matches each metadata.yaml topic to the storage file's
topic table including the recorded QoS text; where they disagree (bags of older rosbag2 releases) it
yields no messages, silently. :func:`read_topics` therefore compares what it read with the counts in the
metadata and, when short, reads the storage files themselves.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.files import atomic_path
from .errors import BagError

JAZZY = "ROS2_JAZZY"


def typestore():
    """The rosbags type store of ROS 2 Jazzy (``Stores.LATEST`` is a later distribution)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@dataclass
class TopicData:
    """Messages of one topic: type, raw CDR per message, bag times [ns], and the recorded QoS (rosbags Qos)."""

    topic: str
    msgtype: str
    raw: list[bytes]
    times_ns: list[int]
    qos: list


def storage_files(path: Path) -> list[Path]:
    """A bag's storage files (its .mcap / .db3 files, in name order), or the one file a path names."""
    return sorted([p for p in path.iterdir() if p.suffix in (".mcap", ".db3")]) if path.is_dir() else [path]


def open_reader(path: Path):
    """An opened rosbags Reader for ``path`` (a bag directory with or without metadata.yaml, or one storage file);
    the caller closes it. BagError naming why it cannot be."""
    from rosbags.rosbag2 import Reader

    if not path.exists():
        raise BagError(f"{path}: no such file or directory")
    if path.is_dir() and not (path / "metadata.yaml").exists():
        files = storage_files(path)
        if len(files) != 1:
            raise BagError(f"{path}: not a rosbag2 bag (no metadata.yaml and {len(files)} .mcap/.db3 files)")
        path = files[0]
    if path.is_file() and path.suffix not in (".mcap", ".db3"):
        raise BagError(f"{path}: not a bag (expected a bag directory, a .mcap or a .db3 file)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as err:  # rosbags, sqlite3, mcap and struct errors alike: one line for the user
        raise BagError(f"{path}: cannot be read as a bag ({reason(err)})") from None
    return reader


def storage_span(path: str | Path) -> tuple[int, int] | None:
    """(first message time, end time) [ns] over the storage files of a bag directory, each read through its
    own summary or table (not metadata.yaml); None for a bare file or a bag whose files hold no message."""
    path = Path(path)
    if not path.is_dir():
        return None
    spans = []
    for file in storage_files(path):
        with opened(file) as reader:
            if reader.message_count:
                spans.append((int(reader.start_time), int(reader.end_time)))
    if not spans:
        return None
    return min(s for s, _ in spans), max(e for _, e in spans)


def reason(err: Exception) -> str:
    """An exception as ``Type: its first line`` (for a one-line error naming what the library said)."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


@contextmanager
def opened(path: str | Path) -> Iterator:
    """An open rosbags Reader for ``path``; BagError if it is not a readable bag."""
    reader = open_reader(Path(path))
    try:
        yield reader
    finally:
        reader.close()


def topics(path: str | Path) -> dict[str, tuple[str, int]]:
    """``{topic: (msgtype, message count)}`` of a bag."""
    with opened(path) as reader:
        return {name: (info.msgtype, info.msgcount) for name, info in reader.topics.items()}


def check_topics(path: str | Path, available: dict[str, tuple[str, int]], wanted: Sequence[str],
                 supported: dict[str, Sequence[str]] | None = None) -> None:
    """BagError unless every topic of ``wanted`` is in ``available`` ({topic: (msgtype, count)}, as
    :func:`topics` gives) with a type ``supported`` allows; the message lists what the bag has."""
    for topic in wanted:
        if topic not in available:
            have = ", ".join(f"{t} ({i[0]})" for t, i in sorted(available.items())) or "none"
            raise BagError(f"{path}: no topic {topic!r}; the bag has: {have}")
        allowed = (supported or {}).get(topic)
        if allowed and available[topic][0] not in allowed:
            raise BagError(f"{path}: topic {topic!r} is {available[topic][0]}; supported: {', '.join(allowed)}")


def read_topics(path: str | Path, wanted: Sequence[str], *, supported: dict[str, Sequence[str]] | None = None,
                ) -> dict[str, TopicData]:
    """Raw messages of the topics ``wanted``, in bag order.

    Parameters
    ----------
    supported : dict, optional
        ``{topic: allowed msgtypes}``; a topic of another type is a BagError listing the allowed ones.

    Raises
    ------
    BagError
        Missing topic (the message lists those the bag has), unsupported type, empty topic, unreadable or
        truncated data.
    """
    path = Path(path)
    with opened(path) as reader:
        available = {name: info for name, info in reader.topics.items()}
        check_topics(path, {t: (i.msgtype, i.msgcount) for t, i in available.items()}, wanted, supported)
        out = _read(reader, path, wanted)
        expected = {t: available[t].msgcount for t in wanted}
    short = [t for t in wanted if len(out[t].raw) < expected[t]]
    if short and path.is_dir():
        # the metadata/storage QoS mismatch trap: read the storage files' own tables
        merged = {t: TopicData(t, out[t].msgtype, [], [], out[t].qos) for t in wanted}
        for file in storage_files(path):
            with opened(file) as reader:
                part = _read(reader, file, [t for t in wanted if t in reader.topics])
            for t, data in part.items():
                merged[t].raw += data.raw
                merged[t].times_ns += data.times_ns
        out = merged
    for t in wanted:
        if len(out[t].raw) < expected[t]:
            raise BagError(f"{path}: topic {t!r} yielded {len(out[t].raw)} of the {expected[t]} messages the "
                           "bag says it holds (truncated or inconsistent bag)")
        if not out[t].raw:
            raise BagError(f"{path}: topic {t!r} holds no messages")
    return out


def _read(reader, path: Path, wanted: Sequence[str]) -> dict[str, TopicData]:
    conns = [c for c in reader.connections if c.topic in wanted]
    out = {t: TopicData(t, "", [], [], []) for t in wanted}
    for c in conns:
        out[c.topic].msgtype = c.msgtype
        out[c.topic].qos = list(getattr(c.ext, "offered_qos_profiles", []) or [])
    try:
        for conn, stamp, data in reader.messages(connections=conns):
            entry = out[conn.topic]
            entry.raw.append(bytes(data))
            entry.times_ns.append(stamp)
    except Exception as err:
        raise BagError(f"{path}: cannot read messages ({reason(err)}); the file may be truncated or corrupt") \
            from None
    return out


def storage_plugin(name: str):
    """rosbags StoragePlugin for ``mcap`` / ``sqlite3``."""
    from rosbags.rosbag2 import StoragePlugin

    plugins = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
    if name not in plugins:
        raise BagError(f"storage {name!r} unknown; valid: {', '.join(plugins)}")
    return plugins[name]


def qos_profile(reliable: bool = True, transient_local: bool = False, depth: int = 1000):
    """A rosbags Qos to record as a connection's offered QoS."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """Writes raw CDR messages into a new bag at a temporary path, moved into place by :meth:`close`.

    Parameters
    ----------
    target : path
    storage : str
        ``mcap`` or ``sqlite3``.
    """

    def __init__(self, target: str | Path, storage: str = "mcap") -> None:
        from .blocks import writer_class

        Writer = writer_class()
        self.writer = None
        self._atomic = atomic_path(target)
        self.partial = self._atomic.__enter__()
        try:
            self.store = typestore()
            self.writer = Writer(self.partial, version=Writer.VERSION_LATEST, storage_plugin=storage_plugin(storage))
            self.writer.open()
        except BagError:
            self.abort()
            raise
        except Exception as err:
            self.abort()
            raise BagError(f"{target}: cannot write a bag ({reason(err)})") from None
        except BaseException:  # Ctrl-C while the bag is opened: the caller holds no writer to abort
            self.abort()
            raise
        self.connections: dict[str, object] = {}

    def add(self, topic: str, msgtype: str, qos=None) -> None:
        self.connections[topic] = self.writer.add_connection(
            topic, msgtype, typestore=self.store, offered_qos_profiles=[qos or qos_profile()])

    def write(self, topic: str, times_ns: Sequence[int], raw: Sequence[bytes]) -> None:
        conn = self.connections[topic]
        for t, data in zip(times_ns, raw):
            self.writer.write(conn, int(t), data)

    def write_block(self, topic: str, times_ns: np.ndarray, payload: np.ndarray) -> None:
        """Messages of ``topic`` of one serialised size at once: ``payload`` (N, size) uint8 at ``times_ns``
        (N,) int64, increasing (MCAP: one numpy pass, :mod:`wc_vibration.bags.blocks`; sqlite3: per message)."""
        self.writer.write_block(self.connections[topic], times_ns, payload)

    def set_custom_data(self, key: str, value: str) -> None:
        self.writer.set_custom_data(key, value)

    def serialize(self, message, msgtype: str) -> bytes:
        return bytes(self.store.serialize_cdr(message, msgtype))

    def close(self) -> None:
        """Finish the bag and move it into place."""
        self.writer.close()
        self._atomic.__exit__(None, None, None)

    def abort(self) -> None:
        """Drop the partial bag."""
        try:
            if getattr(self, "writer", None) is not None:
                self.writer.close()
        except Exception:
            pass
        try:
            self._atomic.__exit__(BagError, BagError("aborted"), None)
        except BagError:
            pass
