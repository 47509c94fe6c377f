"""One input-cleaning rule: a bag whose stamps glitch gives the same figures offline (``analyze``) as replayed into
the live node, because the offline reader passes the stamps through the node's stamp gate (core/timeline.py).

The bag is made as a driver makes one: a 500 Hz AccelStamped stream whose header stamps hold a lone stamp 1 s
ahead (a driver glitch), a stamp repeated, one 0.3 s behind (a stale sample flushed late) and a pause of 0.4 s
ahead (the driver stalled: a real gap, taken). Before the shared rule the offline reader kept a running maximum: it
kept the glitch 1 s ahead and dropped the second of samples after it, which the node takes.
"""

from __future__ import annotations

import struct

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy

from harness import run_cli
from harness import accel_outputs, assert_live_equals_offline, bag_replay, node_process, spin_until, stop
from wc_vibration import bags, recordings
from wc_vibration.bags import cdr
import yaml

TOPIC = "/wrc/ground_accel"
RELIABLE = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
CUSHION = "roho_high_profile"
NS = 1_000_000_000


def _glitched_bag(tmp_path):
    """The course bag's ground acceleration with its header stamps glitched as a driver's are; the receive times
    (the replay's pacing) stay as recorded."""
    course = tmp_path / "course"
    made = run_cli(["profile", "--out", course, "--course", _course(tmp_path)])
    assert made.returncode == 0, made.stderr
    data = bags.read_topics(course, [TOPIC])[TOPIC]
    raw = [bytearray(m) for m in data.raw]
    stamps = cdr.field_column(data.raw, "geometry_msgs/msg/AccelStamped", ["accel.linear.z"])[0].copy()
    period = int(np.median(np.diff(stamps)))
    glitches = {700: stamps[700] + NS, 1200: stamps[1199], 1700: stamps[1700] - 3 * NS // 10}
    stamps[2200:] += 4 * NS // 10  # the driver stalled 0.4 s: every later stamp is late by as much
    stamps[list(glitches)] = list(glitches.values())
    for i, t in enumerate(stamps.tolist()):
        raw[i][4:12] = struct.pack("<iI", *divmod(int(t), NS))  # header.stamp after the 4-byte CDR header
    glitched = tmp_path / "glitched"
    writer = bags.BagWriter(glitched, "mcap")
    writer.add(TOPIC, "geometry_msgs/msg/AccelStamped")
    writer.write(TOPIC, data.times_ns, [bytes(m) for m in raw])
    writer.close()
    return glitched, stamps, period


def _course(tmp_path):
    path = tmp_path / "course.yaml"
    path.write_text(yaml.safe_dump({"course": {"name": "glitch", "seed": 5, "rate_hz": 500.0}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 3},
        {"name": "asphalt", "surface": "C", "length_m": 3}]}))
    return path


def test_the_offline_reader_refuses_the_glitches_the_node_refuses(tmp_path):
    """Offline alone: the lone glitch, the repeated and the stale stamp are refused and counted; the pause is kept."""
    glitched, stamps, _ = _glitched_bag(tmp_path)
    record = recordings.topic(glitched, TOPIC, "accel", resample="off")
    assert dict(record.rejected) == {"stamp_out_of_line": 2, "stamp_not_increasing": 1}, record.rejected
    assert record.stamps_ns.size == stamps.size - 3
    assert np.all(np.diff(record.stamps_ns) > 0)


def test_a_glitched_bag_gives_the_same_figures_offline_and_live(rclpy_context, tmp_path):
    """`analyze` of the glitched bag and the bag replayed into vibration_node: the same samples refused (by the
    node's /diagnostics counts), and every segment's output equal at every stamp to 1e-9 of its scale. Offline
    with ``--resample off``, the node's way of taking a stream (its recovered clock does not fill the slots of the
    refused samples; analyze's default resampling would)."""
    glitched, stamps, _ = _glitched_bag(tmp_path)
    out = tmp_path / "analysis"
    analyzed = run_cli(["analyze", glitched, "--topic", TOPIC, "--input-type", "accel", "--point", "ground",
                        "--cushion", CUSHION, "--resample", "off", "--out", out])
    assert analyzed.returncode == 0, analyzed.stderr
    segments = ("seat", "head_neck")
    offline = accel_outputs(out / f"{CUSHION}_outputs", segments)
    n = offline["seat"][0].size
    assert n == stamps.size - 3
    overrides = tmp_path / "reliable.yaml"
    overrides.write_text(yaml.safe_dump({TOPIC: {"reliability": "reliable", "depth": 5000}}))
    probe = rclpy.create_node("glitch_probe")
    live = {s: {} for s in segments}
    statuses = []
    subs = [probe.create_subscription(AccelStamped, f"/wc_vibration/accel/{s}", lambda m, s=s: live[s].__setitem__(
        m.header.stamp.sec * NS + m.header.stamp.nanosec, m.accel.linear.z), RELIABLE) for s in segments]
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: statuses.extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if s.name == "wc_vibration: model"), 10)
    node_args = ["-p", "input.type:=accel", "-p", "input.point:=ground", "-p", "input.qos_reliability:=reliable",
                 "-p", "input.qos_depth:=5000", "-p", "output.qos_depth:=5000", "-p", f"cushion.preset:={CUSHION}",
                 "-r", f"excitation:={TOPIC}"]
    try:
        with node_process(*node_args) as node_proc:
            assert spin_until(probe, lambda: all(s.get_publisher_count() for s in subs), 30, node_proc)
            player = bag_replay([glitched, "--topics", TOPIC, "--rate", "2", "--qos-overrides", overrides,
                                 "--wait-for-subscribers", "30"])
            try:
                assert spin_until(probe, lambda: min(len(v) for v in live.values()) >= n, 90, node_proc), \
                    {s: len(v) for s, v in live.items()}
                assert spin_until(probe, lambda: statuses and int(statuses[-1]["samples_processed"]) >= n
                                  and int(statuses[-1]["samples_rejected"]) >= 3, 30, node_proc), statuses[-1:]
                player.wait(timeout=60)
            finally:
                stop(player)
    finally:
        probe.destroy_node()
    assert player.returncode == 0
    last = statuses[-1]
    assert (last["rejected_stamp_out_of_line"], last["rejected_stamp_not_increasing"]) == ("2", "1"), last
    for segment in segments:
        assert sorted(live[segment]) == offline[segment][0].tolist(), segment
    assert_live_equals_offline(live, offline)
