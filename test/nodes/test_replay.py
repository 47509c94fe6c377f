"""bag_replay: option and QoS rules, bags of other tools, and replays that cross DDS into this process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger

from harness import run_cli
from harness import (VENV_BIN, accel_outputs, analyzer_paths, answer, assert_live_equals_offline, bag_replay,
                     node_process, spin_until, stop)
from harness import call as harness_call
from wc_vibration import bags
from wc_vibration.bags import cdr, replay
from wc_vibration.offline import course_bag as recording
from wc_vibration.core import profiles

RATE_HZ = 500.0
RELIABLE = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REPLAY = [str(VENV_BIN / "bag_replay")]
CLI_REPLAY = [sys.executable, "-m", "wc_vibration.cli", "replay"]


@pytest.fixture(scope="module")
def course():
    return profiles.generate(profiles.parse_course({"course": {"seed": 3, "rate_hz": RATE_HZ}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 3},
        {"name": "sill", "obstacle": "threshold", "length_m": 2},
        {"name": "asphalt", "surface": "C", "length_m": 3}]}, "replay_test"))


@pytest.fixture(scope="module")
def bag(tmp_path_factory, course):
    path = tmp_path_factory.mktemp("replay") / "course"
    recording.write_profile_bag(course, path, "mcap", "course: {seed: 3}")
    return path


@pytest.fixture(scope="module")
def reliable_overrides(tmp_path_factory):
    path = tmp_path_factory.mktemp("qos") / "reliable.yaml"
    path.write_text(yaml.safe_dump({t: {"reliability": "reliable", "depth": 5000}
                                    for t in ("/wrc/ground_accel", "/replayed/accel")}))
    return path


def _accel(bag_path) -> tuple[np.ndarray, np.ndarray]:
    data = bags.read_topics(bag_path, ["/wrc/ground_accel"])["/wrc/ground_accel"]
    stamps, values = cdr.field_column(data.raw, "geometry_msgs/msg/AccelStamped", ["accel.linear.z"])
    assert stamps.tolist() == data.times_ns
    return stamps, values[:, 0]


# -- rules without DDS ---------------------------------------------------------------------------------
def test_offered_qos_follows_consistent_recordings_and_overrides():
    rel = bags.qos_profile(reliable=True, depth=10)
    best = bags.qos_profile(reliable=False, depth=100)
    latched = bags.qos_profile(reliable=True, transient_local=True, depth=1)
    assert replay.offered_qos([best, best])[0] == replay.Qos(reliability="best_effort", depth=replay.DEFAULT_DEPTH)
    qos, warning = replay.offered_qos([rel, best])
    assert (qos.reliability, qos.durability, warning is not None) == ("reliable", "volatile", True)
    assert replay.offered_qos([latched])[0] == replay.Qos(durability="transient_local", depth=1)
    assert replay.offered_qos([best], {"reliability": "reliable", "depth": 7})[0].depth == 7
    assert replay.offered_qos([])[0] == replay.Qos()


def test_qos_override_files_are_validated(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("/a:\n  reliability: best_effort\n  history: keep_all\n  deadline: {sec: 1, nsec: 5}\n")
    assert replay.load_qos_overrides(good) == {"/a": {"reliability": "best_effort", "history": "keep_all",
                                                      "deadline_ns": 1_000_000_005}}
    for text, expected in (("/a: {reliability: sometimes}", "reliability 'sometimes' unknown"),
                           ("/a: {depht: 3}", "unknown key 'depht'"),
                           ("/a: {depth: 0}", "depth 0 must be an integer >= 1"),
                           ("- /a", "expected a mapping"), ("/a: [1", "not valid YAML")):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(replay.ReplayError, match=None) as err:
            replay.load_qos_overrides(bad)
        assert expected in str(err.value), (text, str(err.value))


def test_play_clock_rate_changes_and_pauses_never_jump():
    wall = [100.0]
    clock = replay.PlayClock(5_000_000_000, 2.0, wall=lambda: wall[0])
    wall[0] += 1.0
    assert clock.now_ns() == 7_000_000_000  # 1 s of wall at x2
    assert clock.wait_s(8_000_000_000) == pytest.approx(0.5)
    clock.set_rate(0.5)
    assert clock.now_ns() == 7_000_000_000
    wall[0] += 2.0
    assert clock.now_ns() == 8_000_000_000
    assert clock.set_paused(True) and not clock.set_paused(True)
    wall[0] += 10.0
    assert clock.now_ns() == 8_000_000_000 and clock.wait_s(9_000_000_000) is None
    assert clock.set_paused(False)
    wall[0] += 1.0
    assert clock.now_ns() == 8_500_000_000


def test_selection_offsets_and_latched_messages(bag, course):
    opts = replay.Options(bag=str(bag), start_offset=4.0, duration=1.0, exclude_topics=["/wrc/frame_imu", "/wrc/seat_imu"],
                          remap={"/wrc/ground_accel": "/x"})
    source = replay.BagSource(opts)
    try:
        assert sorted(source.plans) == ["/wrc/ground_accel", "/wrc/ground_displacement", "/wrc/segment"]
        assert source.plans["/wrc/ground_accel"].out_topic == "/x"
        msgs = list(source.messages(source.begin_ns, source.stop_ns))
        stamps = [t for topic, t, _ in msgs if topic == "/wrc/ground_accel"]
        assert len(stamps) == int(RATE_HZ) and stamps == sorted(stamps)
        assert stamps[0] - source.start_ns == 4_000_000_000
        latched = source.latched_before(source.begin_ns)  # segment markers at 0 and 3 s; depth 1 keeps the last
        assert [(topic, t - source.start_ns) for topic, t, _ in latched] == [("/wrc/segment", 3_000_000_000)]
    finally:
        source.close()
    for kwargs, expected in (({"topics": ["/imu"]}, "no topic '/imu'; the bag has: /wrc/frame_imu"),
                             ({"start_offset": 9.0}, "past the end of the bag"),
                             ({"topics": ["/wrc/segment"], "exclude_topics": ["/wrc/segment"]}, "no topic left")):
        with pytest.raises(replay.ReplayError) as err:
            replay.BagSource(replay.Options(bag=str(bag), **kwargs))
        assert expected in str(err.value)


def test_bags_of_other_tools_are_read_whole(bag, tmp_path):
    """A bare .mcap from the official mcap writer, and the metadata/storage QoS mismatch of recorded bags."""
    from mcap.writer import CompressionType, Writer

    stamps, values = _accel(bag)
    data = bags.read_topics(bag, ["/wrc/ground_accel"])["/wrc/ground_accel"]
    store = bags.typestore()
    msgdef = store.generate_msgdef("geometry_msgs/msg/AccelStamped")[0]
    bare = tmp_path / "other_tool.mcap"
    with open(bare, "wb") as stream:
        writer = Writer(stream, compression=CompressionType.LZ4)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema("geometry_msgs/msg/AccelStamped", "ros2msg", msgdef.encode())
        channel = writer.register_channel("/imu_like", "cdr", schema)
        for t, raw in zip(data.times_ns, data.raw):
            writer.add_message(channel, log_time=t, data=raw, publish_time=t)
        writer.finish()
    source = replay.BagSource(replay.Options(bag=str(bare)))
    try:
        got = [(t, raw) for _, t, raw in source.messages()]
    finally:
        source.close()
    assert [t for t, _ in got] == stamps.tolist()
    assert np.array_equal(cdr.field_column([r for _, r in got], "geometry_msgs/msg/AccelStamped",
                                           ["accel.linear.z"])[1][:, 0], values)

    # ros2 bag record of older releases: metadata.yaml's QoS text differs from the storage file's table
    mismatched = tmp_path / "recorded"
    writer = bags.BagWriter(mismatched, "sqlite3")
    writer.add("/wrc/ground_accel", "geometry_msgs/msg/AccelStamped")
    writer.write("/wrc/ground_accel", data.times_ns, data.raw)
    writer.close()
    meta_path = mismatched / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] = ""
    meta_path.write_text(yaml.safe_dump(meta))
    with bags.opened(mismatched) as reader:  # the trap is real: rosbags' directory reader yields nothing
        assert sum(1 for _ in reader.messages()) == 0
    source = replay.BagSource(replay.Options(bag=str(mismatched)))
    try:
        assert sum(1 for _ in source.messages()) == stamps.size
    finally:
        source.close()


# -- over DDS ------------------------------------------------------------------------------------------
def _run(args, timeout=60.0):
    """Start a replay in its own process group; the caller stops it."""
    return bag_replay(args)


def test_replay_delivers_every_message_with_scaled_timing_clock_and_diagnostics(rclpy_context, bag,
                                                                                reliable_overrides):
    """A replay at x4 delivers every message with its stamp and value, paced, with a monotonic /clock running at x4
    of the replay's own time and diagnostics that name the rate and the bag."""
    stamps, values = _accel(bag)
    node = rclpy.create_node("replay_probe_a")
    got, clock, diags = [], [], []
    node.create_subscription(AccelStamped, "/replayed/accel", lambda m, info: got.append(
        (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, m.accel.linear.z,
         info["source_timestamp"])), RELIABLE)
    node.create_subscription(Clock, "/clock", lambda m, info: clock.append(
        (m.clock.sec * 1_000_000_000 + m.clock.nanosec, info["source_timestamp"])), 10)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diags.extend(
        s for s in m.status if s.name.startswith("bag_replay")), 10)
    proc = _run([bag, "--topics", "/wrc/ground_accel", "--remap", "/wrc/ground_accel:=/replayed/accel",
                 "--rate", "4", "--clock", "50", "--qos-overrides", reliable_overrides,
                 "--wait-for-subscribers", "30"])
    try:
        # not failing fast when the replay exits: its last messages may still be on their way to this node
        # (a busy machine once delivered them after the replay's exit 0); the exit code is checked below
        assert spin_until(node, lambda: len(got) >= stamps.size and diags, 60), f"{len(got)} of {stamps.size}"
        proc.wait(timeout=20)
        out = proc.stdout.read()
    finally:
        stop(proc)
        node.destroy_node()
    assert proc.returncode == 0, out
    assert "published 4001 messages on 1 topics" in out
    got_stamps = np.array([g[0] for g in got], dtype=np.int64)
    sent = np.array([g[2] for g in got], dtype=np.int64)
    assert np.array_equal(got_stamps, stamps) and np.array_equal([g[1] for g in got], values)
    # pacing, read off when the replay wrote each message (DDS's source timestamp): the bag's 4 s at x4 came out
    # over at least half of 1 s (an unpaced replay writes its 4001 messages in under a tenth of it; a busy
    # machine only makes messages later, and a late first one shortens the span, so lateness has no bound
    # here: make bench measures the p99, idle)
    span, schedule = (sent[-1] - sent[0]) / 1e9, (got_stamps[-1] - got_stamps[0]) / 4e9
    assert span >= 0.5 * schedule, (span, schedule)
    clock_ns = np.array([c for c, _ in clock], dtype=np.int64)
    clock_sent = np.array([w for _, w in clock], dtype=np.int64)
    assert clock_ns.size >= 25 and np.all(np.diff(clock_ns) >= 0)
    assert stamps[0] <= clock_ns[0] and clock_ns[-1] <= stamps[-1] + 1
    # at x4, /clock runs four times as fast as the replay's own clock: its value against when it was written
    # (the median of tick-to-tick ratios: a tick delayed between its reading and its writing moves two of them)
    ratios = np.diff(clock_ns) / np.maximum(np.diff(clock_sent), 1)
    assert np.median(ratios[1:-1]) == pytest.approx(4.0, rel=0.05), ratios
    values_by_key = {kv.key: kv.value for kv in diags[-1].values}
    assert values_by_key["rate"] == "4" and int(values_by_key["messages_in_bag"]) == stamps.size
    # diagnostic_updater's default name, '<node name>: <task>', which the shipped aggregator file takes
    assert {s.name for s in diags} == {f"bag_replay: {Path(bag).name}"} and diags[-1].hardware_id == str(bag)
    assert analyzer_paths(diags[-1].name) == ["Bag replay"]


def test_pause_play_next_rate_and_latched_topics(rclpy_context, bag, reliable_overrides):
    """bag_replay's services and parameters over DDS: start paused, step one message, change the rate, refuse a bad
    one, resume; latched segment markers reach a late subscriber."""
    stamps, _ = _accel(bag)
    node = rclpy.create_node("replay_probe_b")
    got, segments, sent = [], [], []
    node.create_subscription(AccelStamped, "/wrc/ground_accel", lambda m, info: (got.append(
        m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec), sent.append(info["source_timestamp"])),
        RELIABLE)
    node.create_subscription(String, "/wrc/segment", lambda m: segments.append(m.data), LATCHED)
    clients = {name: node.create_client(Trigger, f"/bag_replay/{name}")
               for name in ("pause", "resume", "toggle_paused", "play_next")}
    params = AsyncParameterClient(node, "bag_replay")

    def call(name):  # a replay's output is a pipe, not a log: harness.call waits, and never sends twice
        return harness_call(node, clients[name], Trigger.Request(), proc)

    proc = _run([bag, "--topics", "/wrc/ground_accel", "/wrc/segment", "--start-offset", "4", "--start-paused",
                 "--qos-overrides", reliable_overrides, "--wait-for-subscribers", "30"])
    try:
        assert all(c.wait_for_service(timeout_sec=30) for c in clients.values())
        # the marker of the segment before the offset is delivered although playback starts after it
        assert spin_until(node, lambda: segments == ["sill"], 20, proc), segments
        assert not spin_until(node, lambda: got, 0.5, proc)  # paused: nothing
        assert call("pause").success is False  # already paused: refused, state unchanged
        first = call("play_next")
        assert first.success and spin_until(node, lambda: len(got) == 1, 10, proc)
        assert got[0] == stamps[0] + 4_000_000_000
        assert not spin_until(node, lambda: len(got) > 1, 0.3, proc)
        assert answer(node, lambda: params.set_parameters([Parameter("rate", value=5.0)]), proc).results[0].successful
        assert not answer(node, lambda: params.set_parameters([Parameter("rate", value=-1.0)]),
                          proc).results[0].successful
        assert call("toggle_paused").message == "resumed"
        # without proc: the replay may have exited 0 before a busy machine delivered its last messages here
        assert spin_until(node, lambda: len(got) == stamps.size - 2000, 30), len(got)
        proc.wait(timeout=20)
    finally:
        stop(proc)
        node.destroy_node()
    assert got == stamps[2000:].tolist()
    # paced at x5 by the replay's clock, read off the messages' source timestamps (when the replay wrote each):
    # the 4 s of bag after the stepped one came out over no less than 4 s / 5 (a busy machine can only make
    # it later; the rate arithmetic itself is test_play_clock's, on a wall clock of the test's own)
    span = (sent[-1] - sent[1]) / 1e9
    bag_span = (got[-1] - got[1]) / 1e9
    assert span >= 0.95 * bag_span / 5.0, (span, bag_span)
    assert segments == ["sill", "asphalt"]
    assert proc.returncode == 0


def test_bad_input_is_one_line_and_exit_2(bag, tmp_path):
    """bag_replay's bad inputs (missing or corrupt bag, unknown topic, bad rate or range) are one line and exit 2."""
    broken = tmp_path / "broken"
    broken.mkdir()
    (storage,) = [p for p in bag.iterdir() if p.suffix == ".mcap"]
    (broken / "metadata.yaml").write_bytes((bag / "metadata.yaml").read_bytes())
    (broken / storage.name).write_bytes(storage.read_bytes()[: storage.stat().st_size // 3])
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "q.yaml").write_text("/wrc/ground_accel: {reliability: sure}")
    cases = [([tmp_path / "nope"], "no such file or directory"),
             ([tmp_path / "notes.txt"], "not a bag"),
             ([bag, "--topics", "/imu"], "no topic '/imu'; the bag has: /wrc/frame_imu (sensor_msgs/msg/Imu)"),
             ([bag, "--remap", "/a=/b"], "expected OLD:=NEW"),
             ([bag, "--rate", "0"], "--rate '0' must be a finite number > 0"),
             ([bag, "--qos-overrides", tmp_path / "q.yaml"], "reliability 'sure' unknown"),
             ([bag, "--start-offset", "60"], "past the end"),
             ([broken, "--rate", "50", "--quiet"], str(broken))]
    for exe, prefix in ((REPLAY, "bag_replay: error: "), (CLI_REPLAY, None)):
        for args, expected in cases:
            run = subprocess.run(exe + [str(a) for a in args], capture_output=True, text=True, timeout=60,
                                 start_new_session=True)
            lines = [ln for ln in run.stderr.strip().splitlines() if ln]
            assert run.returncode == 2 and len(lines) == 1, (args, run.returncode, run.stderr)
            assert expected in lines[0] and (prefix is None or lines[0].startswith(prefix)), (args, lines)


# -- end to end: generate -> replay -> vibration_node in another process == analyze ---------------------
@pytest.mark.parametrize("storage", ["mcap"])
def test_replay_into_the_node_equals_offline_analysis(rclpy_context, course, reliable_overrides, tmp_path,
                                                      storage):
    """A course bag replayed into the node: every segment's live output equals `analyze`'s offline output for the
    same bag to 1e-9 of its scale. One storage: both are read by the same rosbags reader, which test_bags holds
    to the same messages for mcap and sqlite3."""
    cushion = "jay_j2_deep_contour"
    bag_path = tmp_path / f"course_{storage}"
    made = run_cli(["profile", "--out", bag_path, "--course", _course_file(tmp_path), "--storage", storage])
    assert made.returncode == 0, made.stderr
    out = tmp_path / "analysis"
    analyzed = run_cli(["analyze", bag_path, "--topic", "/wrc/ground_accel", "--input-type", "accel", "--cushion",
                        cushion, "--out", out, "--storage", storage])
    assert analyzed.returncode == 0, analyzed.stderr
    segments = ("seat", "head_neck", "front_tire")
    offline = accel_outputs(out / f"{cushion}_outputs", segments)
    n = offline["seat"][0].size
    probe = rclpy.create_node("replay_probe_e2e")
    live = {s: {} for s in segments}
    subs = [probe.create_subscription(AccelStamped, f"/wc_vibration/accel/{s}", lambda m, s=s: live[s].__setitem__(
        m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, m.accel.linear.z), RELIABLE) for s in segments]
    node_args = ["-p", "input.type:=accel", "-p", "input.point:=ground", "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=5000",
                 "-p", "output.qos_depth:=5000", "-p", f"cushion.preset:={cushion}", "-r", "excitation:=/wrc/ground_accel"]
    try:
        with node_process(*node_args) as node_proc:
            assert spin_until(probe, lambda: all(s.get_publisher_count() for s in subs), 30, node_proc)
            player = _run([bag_path, "--topics", "/wrc/ground_accel", "--rate", "2", "--qos-overrides",
                           reliable_overrides, "--wait-for-subscribers", "30"])
            try:
                assert spin_until(probe, lambda: min(len(v) for v in live.values()) >= n, 60, node_proc), \
                    {s: len(v) for s, v in live.items()}
                player.wait(timeout=20)
            finally:
                stop(player)
    finally:
        probe.destroy_node()
    assert player.returncode == 0
    assert_live_equals_offline(live, offline)


def test_a_looped_replay_in_ros2_bag_plays_spellings_is_a_record_per_pass(rclpy_context, bag, reliable_overrides):
    """`bag_replay BAG -r 2 -l` (ros2 bag play's spellings, and --qos-profile-overrides-path) into the node: each
    new pass is a time jump back, so the ended pass's figures come out on the latched ~/exposure/previous/seat
    with record_ended 'time jumped back'; the replay's `rate` parameter takes an integer (as `ros2 param set
    /bag_replay rate 4` sends one)."""
    stamps, _ = _accel(bag)
    probe = rclpy.create_node("replay_probe_loop")
    previous, replay_status = [], []
    probe.create_subscription(DiagnosticArray, "/wc_vibration/exposure/previous/seat",
                              lambda m: previous.append({kv.key: kv.value for kv in m.status[0].values}), LATCHED)
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: replay_status.extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if s.name.startswith("bag_replay")), 10)
    # a queue that holds a whole pass (4001 messages): on a busy machine the node, subscribed, may still be
    # starting up when the replay begins, and the first pass must arrive whole for its count below
    node_args = ["-p", "input.type:=accel", "-p", "input.point:=ground", "-p", "input.qos_reliability:=reliable",
                 "-p", "input.qos_depth:=5000", "-r", "excitation:=/wrc/ground_accel"]
    try:
        with node_process(*node_args) as node_proc:
            player = _run([bag, "--topics", "/wrc/ground_accel", "-r", "2", "-l", "--qos-profile-overrides-path",
                           reliable_overrides, "--wait-for-subscribers", "30"])
            try:
                client = AsyncParameterClient(probe, "bag_replay")
                assert client.wait_for_services(timeout_sec=30.0)
                assert answer(probe, lambda: client.set_parameters([Parameter("rate", Parameter.Type.INTEGER, 4)]),
                              player).results[0].successful
                assert spin_until(probe, lambda: any(v.get("record_ended", "").startswith("time jumped back")
                                                     for v in previous), 90, node_proc), previous
                assert player.poll() is None  # looping on
                assert spin_until(probe, lambda: replay_status and replay_status[-1]["rate"] == "4"
                                  and int(replay_status[-1]["loops"]) >= 1, 10, node_proc), replay_status[-1:]
            finally:
                stop(player)
    finally:
        probe.destroy_node()
    ended = next(v for v in previous if v.get("record_ended", "").startswith("time jumped back"))
    # the first pass whole (its stamps span the bag), ended by the second pass's first stamp
    assert int(ended["samples"]) == stamps.size


def _course_file(tmp_path: Path) -> Path:
    path = tmp_path / "course.yaml"
    path.write_text(yaml.safe_dump({"course": {"name": "e2e", "seed": 11, "rate_hz": RATE_HZ}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 2},
        {"name": "curb", "obstacle": "curb_drop", "height_m": 0.05, "length_m": 2},
        {"name": "asphalt", "surface": "C", "length_m": 2}]}))
    return path


def test_a_split_bag_whose_metadata_covers_only_its_last_file_replays_every_stored_message(bag, tmp_path):
    """As rosbag2 has been seen to write it: starting_time and duration of the last file, message_count of
    all. The storage files are the truth; the disagreement is said."""
    stamps, values = _accel(bag)
    data = bags.read_topics(bag, ["/wrc/ground_accel"])["/wrc/ground_accel"]
    half = len(data.raw) // 2
    split = tmp_path / "split"
    split.mkdir()
    metas = []
    for k, (lo, hi) in enumerate(((0, half), (half, len(data.raw)))):
        part = tmp_path / f"part{k}"
        writer = bags.BagWriter(part, "mcap")
        writer.add("/wrc/ground_accel", "geometry_msgs/msg/AccelStamped")
        writer.write("/wrc/ground_accel", data.times_ns[lo:hi], data.raw[lo:hi])
        writer.close()
        (file,) = part.glob("*.mcap")
        file.rename(split / f"split_{k}.mcap")
        metas.append(yaml.safe_load((part / "metadata.yaml").read_text())["rosbag2_bagfile_information"])
    info = metas[1]  # the last file's span ...
    info["relative_file_paths"] = ["split_0.mcap", "split_1.mcap"]
    info["files"] = [{**m["files"][0], "path": f"split_{k}.mcap"} for k, m in enumerate(metas)]
    info["message_count"] = len(data.raw)  # ... with every file's count
    info["topics_with_message_count"][0]["message_count"] = len(data.raw)
    (split / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    source = replay.BagSource(replay.Options(bag=str(split)))
    try:
        assert source.start_ns == data.times_ns[0]
        assert source.notes and "replaying every stored message" in source.notes[0]
        got = [t for _, t, _ in source.messages(source.begin_ns, source.stop_ns)]
    finally:
        source.close()
    assert got == stamps.tolist()
    proc = _run([split, "--rate", "20"])
    try:
        out, _ = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 0, out
    assert "storage files hold" in out and "fewer messages" not in out


@pytest.fixture(scope="module")
def talker_like(tmp_path_factory):
    """A short bag as a recorder leaves it: /chatter with 10 strings, /parameter_events with none, and a topic
    stored without a leading slash (another tool's spelling)."""
    path = tmp_path_factory.mktemp("talker") / "talker"
    writer = bags.BagWriter(path, "mcap")
    writer.add("/chatter", "std_msgs/msg/String")
    writer.add("/parameter_events", "rcl_interfaces/msg/ParameterEvent")
    writer.add("AAA", "std_msgs/msg/String")
    t0 = 1_700_000_000_000_000_000
    for topic in ("/chatter", "AAA"):
        times = [t0 + k * 50_000_000 for k in range(10)]
        writer.write(topic, times, [writer.serialize(String(data=f"hello {k}"), "std_msgs/msg/String")
                                    for k in range(10)])
    writer.close()
    return path


def test_topic_names_match_with_or_without_the_leading_slash(talker_like):
    for given, stored in (("AAA", "AAA"), ("/AAA", "AAA"), ("chatter", "/chatter"), ("/chatter", "/chatter")):
        source = replay.BagSource(replay.Options(bag=str(talker_like), topics=[given]))
        try:
            assert list(source.plans) == [stored]
        finally:
            source.close()
    with pytest.raises(replay.ReplayError, match="no topic 'BBB'; the bag has: /chatter"):
        replay.BagSource(replay.Options(bag=str(talker_like), topics=["BBB"]))


def test_a_short_replay_ends_cleanly_every_time_and_waits_only_for_topics_with_messages(rclpy_context, talker_like):
    """Three replays of a short bag with a subscriber listening: exit 0 and no traceback each time (the
    diagnostics timer once published after its publisher was destroyed; the replay now ends by letting the
    executor finish its callback, so no run can race); --wait-for-subscribers does not wait for
    /parameter_events, which has no messages."""
    node = rclpy.create_node("replay_probe_talker")
    got = []
    node.create_subscription(String, "/chatter", lambda m: got.append(m.data), RELIABLE)
    node.create_subscription(String, "AAA", lambda m: None, RELIABLE)
    try:
        for run in range(3):
            proc = _run([talker_like, "--wait-for-subscribers", "10"])
            try:
                assert spin_until(node, lambda: proc.poll() is not None, 60), "replay did not end"
                out = proc.stdout.read()
            finally:
                stop(proc)
            assert proc.returncode == 0 and "Traceback" not in out and "InvalidHandle" not in out, (run, out)
            assert "no subscriber" not in out, out  # it waited for /chatter alone, not for /parameter_events
            assert "before the topic had any subscriber" not in out, out
    finally:
        node.destroy_node()
    assert len(got) >= 3


def test_messages_sent_before_any_subscriber_are_counted_and_said(rclpy_context, talker_like):
    """A replay with nobody listening on /chatter (as the README's tour can be, started before the node has
    matched): exit 0, and a warning that all 10 went out before the topic had a subscriber, naming
    --wait-for-subscribers."""
    proc = _run([talker_like, "--topics", "/chatter"])
    try:
        proc.wait(timeout=120)
        out = proc.stdout.read()
    finally:
        stop(proc)
    assert proc.returncode == 0, out
    assert ("bag_replay: warning: 10 on /chatter went out before the topic had any subscriber, so a subscriber "
            "that matched later missed them (--wait-for-subscribers S waits for one)") in out, out
