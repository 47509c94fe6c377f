"""Long rides (``make bench``): reading, compare and analyze on course bags of growing length; prints a table.

- Reading one topic (/wrc/ground_accel, AccelStamped; /wrc/frame_imu, Imu) of a 5-topic 1 kHz course bag:
  the MCAP fast path (:mod:`wc_vibration.bags.columns`) against rosbags' per-message reading plus the bulk
  CDR decode, same bag, same run (target >= 20x), and whether they agree to the bit.
- ``compare`` over the 7 presets and ``analyze --cushion all`` with and without ``--out``, as a user runs
  them, on rides of ``--minutes`` (default 3 and 9): the growth per minute is what a one-hour ride costs
  (target for compare: <= 15 s for an hour), or ``--hour`` measures an hour directly (3.3 GB bag).
- ``exposure`` weighting on N = 3,600,001 against 3,600,000 samples (target within 1.2x).
- Writing the 4 course topics of the longest ride: blocks (``BagWriter.write_block``) against rosbags' Writer
  fed the same encoded messages one by one (its floor).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))

from bench_node import print_table  # noqa: E402

EXE = Path(sys.executable).with_name("wc-vibration")


def wall(*args: str) -> float:
    start = time.perf_counter()
    subprocess.run([str(EXE), *map(str, args)], check=True, capture_output=True)
    return time.perf_counter() - start


def reading(bag: Path) -> list[tuple[str, str, str]]:
    from wc_vibration import bags
    from wc_vibration.bags import cdr
    from wc_vibration.bags.columns import read_columns

    rows = []
    available = bags.topics(bag)
    for topic, fields in (("/wrc/ground_accel", ["accel.linear.z"]),
                          ("/wrc/frame_imu", ["linear_acceleration.z", "linear_acceleration_covariance[0]"])):
        msgtype, count = available[topic]
        t_fast = t_slow = float("inf")
        for _ in range(3):  # best of three each, interleaved: the page cache and the other core move both
            start = time.perf_counter()
            fast = read_columns(bag, topic, msgtype, fields, count)
            t_fast = min(t_fast, time.perf_counter() - start)
            start = time.perf_counter()
            data = bags.read_topics(bag, [topic])[topic]
            slow = cdr.field_column(data.raw, data.msgtype, fields)
            t_slow = min(t_slow, time.perf_counter() - start)
        same = np.array_equal(fast[0], slow[0]) and np.array_equal(fast[1], slow[1])
        rows.append((f"read {topic} ({count:,} msgs): rosbags + decode / fast path, best of 3",
                     f"{t_slow:.2f} / {t_fast:.3f} s = {t_slow / t_fast:.0f}x, identical: {same}", ">= 20x"))
    return rows


def writing(folder: Path, minutes: float) -> list[tuple[str, str, str]]:
    """The 4 course topics of a ride written as blocks (``BagWriter.write_block``) and message by message
    through rosbags' Writer with the messages already encoded (its floor), same messages, same run."""
    from rosbags.rosbag2 import Writer

    from wc_vibration import bags
    from wc_vibration.bags import cdr
    from wc_vibration.offline import course_bag as recording
    from wc_vibration.core import profiles

    course = profiles.load_course()
    profile = profiles.generate(course.with_options(speed_m_s=course.length_m / (60 * minutes)))
    stamps = recording.stamps_ns(profile)
    frame, seat = recording.imu_readings(profile)
    enc = {t: cdr.StampedEncoder(m, t.rsplit("/", 1)[-1]) for t, m in recording.TOPICS.items()
           if t != "/wrc/segment"}
    fields = {"/wrc/ground_accel": ("accel.linear.z", profile.a), "/wrc/ground_displacement": ("point.z", profile.z),
              "/wrc/frame_imu": ("linear_acceleration.z", frame), "/wrc/seat_imu": ("linear_acceleration.z", seat)}
    blocks = {t: enc[t].encode_block(stamps, {f: v}) for t, (f, v) in fields.items()}
    n = int(stamps.size) * len(blocks)
    start = time.perf_counter()
    writer = bags.BagWriter(folder / "blocks", "mcap")
    for t in blocks:
        writer.add(t, recording.TOPICS[t])
    for lo in range(0, stamps.size, 200_000):
        for t, b in blocks.items():
            writer.write_block(t, stamps[lo:lo + 200_000], b[lo:lo + 200_000])
    writer.close()
    fast = time.perf_counter() - start
    raw = {t: [row.tobytes() for row in b] for t, b in blocks.items()}
    start = time.perf_counter()
    with Writer(folder / "rosbags", version=Writer.VERSION_LATEST, storage_plugin=bags.storage_plugin("mcap")) as w:
        conns = [(w.add_connection(t, recording.TOPICS[t], typestore=bags.typestore()), raw[t]) for t in blocks]
        for k, t in enumerate(stamps.tolist()):
            for conn, messages in conns:
                w.write(conn, t, messages[k])
    slow = time.perf_counter() - start
    return [(f"write 4 course topics of {minutes:g} min ({n:,} msgs): rosbags per message / blocks",
             f"{slow:.1f} / {fast:.2f} s = {slow / fast:.0f}x ({1e6 * slow / n:.1f} / {1e6 * fast / n:.2f} us/msg)",
             "several x")]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, nargs="+", default=[3.0, 9.0])
    parser.add_argument("--hour", action="store_true", help="also measure a one-hour ride directly")
    args = parser.parse_args()
    minutes = sorted(set(args.minutes + ([60.0] if args.hour else [])))
    rows = []
    course_m = 60.0  # the default course is 60 m long: speed sets the duration
    timings = {}
    with tempfile.TemporaryDirectory(prefix="wc_long_") as tmp:
        for m in minutes:
            bag = Path(tmp) / f"ride_{m:g}"
            subprocess.run([str(EXE), "profile", "--out", bag, "--speed", f"{course_m / (60 * m):.6g}"], check=True,
                           capture_output=True)
            if m == minutes[-1]:
                rows += reading(bag)
                rows += writing(Path(tmp), m)
            compare = wall("compare", bag, "--topic", "/wrc/ground_accel", "--input-type", "accel", "--json")
            analyze = wall("analyze", bag, "--topic", "/wrc/ground_accel", "--input-type", "accel", "--json")
            written = wall("analyze", bag, "--topic", "/wrc/ground_accel", "--input-type", "accel",
                           "--out", Path(tmp) / f"out_{m:g}")
            timings[m] = (compare, analyze, written)
            rows.append((f"{m:g}-minute ride: compare 7 / analyze all / analyze all --out",
                         f"{compare:.1f} / {analyze:.1f} / {written:.1f} s", ""))
            subprocess.run(["rm", "-rf", str(bag), str(Path(tmp) / f"out_{m:g}")], check=True)
    if len(minutes) > 1:
        lo, hi = minutes[0], minutes[-1]
        for k, name in enumerate(("compare", "analyze all", "analyze all --out")):
            per_minute = (timings[hi][k] - timings[lo][k]) / (hi - lo)
            hour = timings[lo][k] + per_minute * (60 - lo)
            rows.append((f"  {name}: growth per ride-minute, so one hour", f"{per_minute:.2f} s/min -> {hour:.1f} s",
                         "<= 15 s" if k == 0 else ""))
    from wc_vibration.core import weighting as wt

    x = np.random.default_rng(1).standard_normal(3_600_001)
    wt.apply_exact("wk", x[:1000], 1000.0)
    costs = {}
    for n in (3_600_000, 3_600_001):
        wt._response_on_grid.cache_clear()  # a first record of each length, as a user's command has
        start = time.perf_counter()
        wt.apply_exact("wk", x[:n], 1000.0)
        costs[n] = time.perf_counter() - start
    rows.append(("exposure weighting, N = 3,600,001 / 3,600,000",
                 f"{costs[3_600_001]:.2f} / {costs[3_600_000]:.2f} s = {costs[3_600_001] / costs[3_600_000]:.2f}x",
                 "within 1.2x"))
    print_table(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
