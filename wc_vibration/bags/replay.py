"""Bag replay without ROS: options, the message source and the playback clock behind ``bag_replay``.

The rclpy node (:mod:`wc_vibration.nodes.bag_replay`) only creates publishers and services and calls into
this module, so the reading, selection, QoS and timing rules are testable without DDS.

Reading: a bag directory is read storage file by storage file through each file's own topic table (the
metadata/QoS mismatch trap of bags recorded by older rosbag2 releases, see :mod:`wc_vibration.bags`, cannot
hide messages), a bare ``.mcap`` / ``.db3`` directly. Messages come out as raw CDR in bag-time order.

One module of ~420 lines: the source, its read-ahead thread and the play clock are one pipeline whose
hand-offs (a stop, a jump, a pause) are read together; each is a class of its own.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from .io import open_reader, reason, storage_span
from .errors import BagError
from ..core import fields
from ..core.config import read_mapping
from .errors import ReplayError

#: QoS keys accepted in a ``--qos-overrides`` file (the format of ``ros2 bag play --qos-profile-overrides-path``).
QOS_KEYS = {"history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
            "liveliness_lease_duration", "avoid_ros_namespace_conventions"}
QOS_CHOICES = {"history": ("keep_last", "keep_all", "system_default"),
               "reliability": ("reliable", "best_effort", "system_default"),
               "durability": ("volatile", "transient_local", "system_default"),
               "liveliness": ("automatic", "manual_by_topic", "system_default")}
#: History depth offered on replayed topics when the recording says 0 (``ros2 bag record`` writes 0) or less.
DEFAULT_DEPTH = 1000
CLOCK_TOPIC = "/clock"


@dataclass(frozen=True)
class Qos:
    """A QoS profile as plain values: ``reliability``/``durability``/``history`` as the lower-case names above,
    durations in ns (0 = unset)."""

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_last"
    depth: int = DEFAULT_DEPTH
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: str = "system_default"
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False


@dataclass
class Options:
    """Everything ``bag_replay`` / ``wc-vibration replay`` accept (times in s, ``rate`` a factor)."""

    bag: str
    rate: float = 1.0
    loop: bool = False
    start_offset: float = 0.0
    duration: float | None = None
    topics: list[str] = field(default_factory=list)
    exclude_topics: list[str] = field(default_factory=list)
    remap: dict[str, str] = field(default_factory=dict)
    clock_hz: float | None = None
    delay: float = 0.0
    start_paused: bool = False
    qos_overrides: dict[str, dict] = field(default_factory=dict)
    wait_for_subscribers: float = 0.0
    progress: bool = False
    quiet: bool = False


def absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def _duration_ns(value, where: str) -> int:
    fields.mapping(value, where, ("sec", "nsec"), ReplayError, expected="{sec: S, nsec: N}")
    sec, nsec = (fields.integer(value.get(k, 0), where, label=k, error=ReplayError) for k in ("sec", "nsec"))
    return sec * 1_000_000_000 + nsec


def load_qos_overrides(path: str | Path) -> dict[str, dict]:
    """Parse a QoS override file: ``{topic: {history, depth, reliability, durability, deadline, ...}}``.

    Returns ``{absolute topic: {Qos field: value}}`` holding only the keys the file gives (durations as
    ``<key>_ns``); :func:`offered_qos` lays them over the recorded QoS. ReplayError names a bad key or value.
    """
    path = Path(path)
    data = read_mapping(path, ReplayError, f"--qos-overrides {path}", "a mapping of topic names to QoS settings")
    out = {}
    for topic, settings in data.items():
        where = f"--qos-overrides {path}: {topic}"
        fields.mapping(settings, where, sorted(QOS_KEYS), ReplayError, expected="a mapping of QoS settings")
        values = {}
        for key, value in settings.items():
            if key in QOS_CHOICES:
                values[key] = fields.choice(value, QOS_CHOICES[key], where, label=key, error=ReplayError)
            elif key == "depth":
                values[key] = fields.integer(value, where, minimum=1, label="depth", error=ReplayError)
            elif key == "avoid_ros_namespace_conventions":
                values[key] = bool(value)
            else:
                values[f"{key}_ns"] = _duration_ns(value, f"{where}: {key}")
        out[absolute(str(topic))] = values
    return out


_REL = {1: "reliable", 2: "best_effort"}
_DUR = {1: "transient_local", 2: "volatile"}


def offered_qos(recorded: Sequence, override: dict | None = None) -> tuple[Qos, str | None]:
    """The QoS to offer on a replayed topic, and a warning if the recording is inconsistent.

    Parameters
    ----------
    recorded : sequence of rosbags ``Qos``
        The offered QoS profiles of the topic's recorded publishers.
    override : dict, optional
        Keys given for the topic in a QoS override file; they win.

    Notes
    -----
    The recorded reliability and durability are offered when every recorded publisher agrees on them
    (``ros2 bag play`` does the same); otherwise reliable / volatile with a warning. The history depth is the
    recorded one for a transient-local topic (what a late joiner receives), otherwise at least
    :data:`DEFAULT_DEPTH`, so a reliable subscriber that keeps up loses nothing.
    """
    warning = None
    base: dict = {}
    if recorded:
        rels = {int(getattr(q.reliability, "value", q.reliability)) for q in recorded}
        durs = {int(getattr(q.durability, "value", q.durability)) for q in recorded}
        if len(rels) == 1 and len(durs) == 1 and rels <= set(_REL) and durs <= set(_DUR):
            base["reliability"], base["durability"] = _REL[rels.pop()], _DUR[durs.pop()]
        else:
            warning = "recorded publishers disagree on reliability/durability; offering reliable, volatile"
        depth = max(int(q.depth) for q in recorded)
        # a latched topic keeps its recorded depth (what a late joiner gets); others at least DEFAULT_DEPTH
        latched = base.get("durability") == "transient_local" and depth >= 1
        base["depth"] = depth if latched else max(DEFAULT_DEPTH, depth)
    base.update(override or {})
    return Qos(**base), warning


@dataclass
class TopicPlan:
    """One replayed topic: recorded name and type, the name it is published as, QoS, message count."""

    topic: str
    msgtype: str
    out_topic: str
    qos: Qos
    count: int
    warning: str | None = None


class BagSource:
    """The selected messages of a bag as ``(topic, bag time ns, raw CDR bytes)``, in time order.

    Parameters
    ----------
    options : Options

    Raises
    ------
    BagError
        Missing path, not a bag, unreadable; ReplayError for a ``--topics`` name the bag lacks (the message
        lists those it has), nothing left to replay, or a start offset past the end.
    """

    def __init__(self, options: Options) -> None:
        self.path = Path(options.bag)
        reader = open_reader(self.path)
        self._reader = reader
        try:
            self.start_ns, self.end_ns = int(reader.start_time), int(reader.end_time)
            self.notes: list[str] = []
            stored = storage_span(self.path)
            if stored is not None and stored != (self.start_ns, self.end_ns):
                # e.g. a split bag whose metadata covers only its last file: the storage is the truth
                self.notes.append(
                    f"metadata.yaml says the bag spans {self.start_ns} - {self.end_ns} ns, its storage files hold "
                    f"{stored[0]} - {stored[1]} ns: replaying every stored message (ros2 bag play would start at "
                    "the metadata's starting_time and skip the messages before it)")
                self.start_ns, self.end_ns = stored
            storages = getattr(reader.storage, "storages", None) or [reader.storage]
            self._compressed = getattr(getattr(reader.storage, "metadata", None), "compression_mode", None) == "message"
            self._storages = storages
            found: dict[str, dict] = {}
            for storage in storages:
                for conn in storage.connections:
                    entry = found.setdefault(conn.topic, {"msgtype": conn.msgtype, "qos": [], "count": 0})
                    entry["qos"] += list(getattr(conn.ext, "offered_qos_profiles", []) or [])
                    entry["count"] += int(conn.msgcount or 0)
            have = ", ".join(f"{t} ({found[t]['msgtype']})" for t in sorted(found)) or "none"

            def stored(topic: str) -> str:
                """The bag's own spelling of ``topic``: as given, or with / without the leading slash (rosbag2
                stores names as recorded; a bag written by another tool may lack the slash)."""
                for name in (topic, "/" + topic.lstrip("/"), topic.lstrip("/")):
                    if name in found:
                        return name
                raise ReplayError(f"{self.path}: no topic {topic!r}; the bag has: {have}")

            options = replace(options, topics=[stored(t) for t in options.topics],
                              exclude_topics=[stored(t) for t in options.exclude_topics],
                              remap={stored(k): v for k, v in options.remap.items()})
            self.options = options
            selected = [t for t in sorted(found) if (not options.topics or t in options.topics)
                        and t not in options.exclude_topics]
            if not selected:
                raise ReplayError(f"{self.path}: no topic left to replay (the bag has: {have})")
            self.plans: dict[str, TopicPlan] = {}
            for t in selected:
                qos, warning = offered_qos(found[t]["qos"], options.qos_overrides.get(options.remap.get(t, t))
                                           or options.qos_overrides.get(t))
                self.plans[t] = TopicPlan(t, found[t]["msgtype"], options.remap.get(t, t), qos, found[t]["count"],
                                          warning)
            if sum(p.count for p in self.plans.values()) == 0:
                raise ReplayError(f"{self.path}: the selected topics hold no messages (empty bag)")
            self.begin_ns = self.start_ns + int(round(options.start_offset * 1e9))
            if self.begin_ns >= self.end_ns:
                raise ReplayError(f"{self.path}: --start-offset {options.start_offset:g} s is past the end of the "
                                  f"bag ({(self.end_ns - self.start_ns) / 1e9:.3f} s long)")
            self.stop_ns = self.end_ns if options.duration is None else min(
                self.end_ns, self.begin_ns + int(round(options.duration * 1e9)))
        except BaseException:
            self.close()
            raise

    @property
    def total(self) -> int:
        """Messages the selected topics hold in the whole bag (metadata / file counts)."""
        return sum(p.count for p in self.plans.values())

    def messages(self, start: int | None = None, stop: int | None = None,
                 topics: set[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Raw messages with ``start <= time < stop`` (ns), of ``topics`` (default: all selected)."""
        wanted = set(self.plans) if topics is None else topics
        try:
            for storage in self._storages:
                conns = [c for c in storage.connections if c.topic in wanted]
                if not conns:
                    continue
                for conn, stamp, data in storage.messages(conns, start, stop):
                    if self._compressed:
                        from rosbags.rosbag2.reader import zstd

                        data = zstd.decompress(data)
                    yield conn.topic, stamp, bytes(data)
        except BagError:
            raise
        except Exception as err:
            raise BagError(f"{self.path}: cannot read messages ({reason(err)}); the file may be truncated or "
                           "corrupt") from None

    def latched_before(self, begin_ns: int) -> list[tuple[str, int, bytes]]:
        """The last ``depth`` messages before ``begin_ns`` of each transient-local topic (what a late-joining
        subscriber of the recorded publisher would have received), in time order."""
        latched = {t for t, p in self.plans.items() if p.qos.durability == "transient_local"}
        if not latched or begin_ns <= self.start_ns:
            return []
        keep: dict[str, list] = {t: [] for t in latched}
        for topic, stamp, data in self.messages(None, begin_ns, latched):
            keep[topic].append((topic, stamp, data))
            if len(keep[topic]) > self.plans[topic].qos.depth:
                keep[topic].pop(0)
        return sorted((m for msgs in keep.values() for m in msgs), key=lambda m: m[1])

    def close(self) -> None:
        if self._reader is not None:
            try:
                self._reader.close()
            except Exception:
                pass
            self._reader = None


class ReadAhead:
    """Messages of ``source.messages(start, stop, topics)`` read by a background thread, up to ``depth`` ahead.

    Reading a storage chunk costs milliseconds at once; read ahead, it never delays a message that is due
    (the read-ahead queue of ``ros2 bag play``). A read error is raised by :meth:`__next__` in the consumer.
    """

    _END = object()
    BATCH = 100

    def __init__(self, source: BagSource, start: int | None, stop: int | None, topics: set[str] | None,
                 depth: int = 20_000) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=max(depth // self.BATCH, 1))
        self._halt = threading.Event()
        self._batch: list = []
        self._pos = 0
        self._thread = threading.Thread(target=self._fill, args=(source, start, stop, topics), daemon=True,
                                        name="bag_read_ahead")
        self._thread.start()

    def _put(self, item) -> bool:
        while not self._halt.is_set():
            try:
                self._queue.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def _fill(self, source: BagSource, start, stop, topics) -> None:
        batch = []
        try:
            for message in source.messages(start, stop, topics):
                batch.append(message)
                if len(batch) == self.BATCH:
                    if not self._put(batch):
                        return
                    batch = []
            if batch and not self._put(batch):
                return
            self._put(self._END)
        except Exception as err:  # handed to the consumer, raised there
            self._put(err)

    def __iter__(self) -> ReadAhead:
        return self

    def __next__(self) -> tuple[str, int, bytes]:
        if self._pos >= len(self._batch):
            while True:
                try:
                    item = self._queue.get(timeout=0.1)
                    break
                except queue.Empty:
                    if self._halt.is_set():  # closed: nothing more will come
                        raise StopIteration from None
            if item is self._END:
                self._queue.put(self._END)  # stay exhausted
                raise StopIteration
            if isinstance(item, Exception):
                raise item
            self._batch, self._pos = item, 0
        self._pos += 1
        return self._batch[self._pos - 1]

    def close(self) -> None:
        """Stop the reader thread (it may be blocked on a full queue) and wait for it."""
        self._halt.set()
        while self._thread.is_alive():
            try:
                self._queue.get(timeout=0.05)
            except queue.Empty:
                pass
        self._thread.join()


class PlayClock:
    """Bag time against wall time, with rate changes and pauses (thread-safe).

    ``wall`` is ``time.monotonic``; bag time ``b`` is due at ``wall_anchor + (b - bag_anchor) / rate``.
    A rate change or a resume re-anchors at the current bag time, so playback never jumps.
    """

    def __init__(self, bag_start_ns: int, rate: float, paused: bool = False, wall=time.monotonic) -> None:
        self._wall = wall
        self._lock = threading.Lock()
        self.rate = float(rate)
        self.paused = paused
        self._bag_anchor = int(bag_start_ns)
        self._wall_anchor = wall()
        self.changed = threading.Event()

    def now_ns(self) -> int:
        """The current bag time [ns]."""
        with self._lock:
            return self._now_locked()

    def _now_locked(self) -> int:
        if self.paused:
            return self._bag_anchor
        return self._bag_anchor + int((self._wall() - self._wall_anchor) * self.rate * 1e9)

    def wait_s(self, bag_ns: int) -> float | None:
        """Seconds of wall time until ``bag_ns`` is due (<= 0: due now); None while paused."""
        with self._lock:
            if self.paused:
                return None
            return self._wall_anchor + (bag_ns - self._bag_anchor) / (self.rate * 1e9) - self._wall()

    def set_rate(self, rate: float) -> None:
        with self._lock:
            now = self._now_locked()
            self.rate, self._bag_anchor, self._wall_anchor = float(rate), now, self._wall()
        self.changed.set()

    def set_paused(self, paused: bool) -> bool:
        """Pause or resume; returns whether the state changed."""
        with self._lock:
            if paused == self.paused:
                return False
            self._bag_anchor, self._wall_anchor = self._now_locked(), self._wall()
            self.paused = paused
        self.changed.set()
        return True

    def jump(self, bag_ns: int) -> None:
        """Set the current bag time (start, loop, play_next)."""
        with self._lock:
            self._bag_anchor, self._wall_anchor = int(bag_ns), self._wall()
        self.changed.set()
