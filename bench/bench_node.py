"""Benchmarks of vibration_node over real DDS on loopback (``make bench``); prints a table.

Every figure is measured in this run, side by side with its baseline where it has one:

- throughput: the largest input rate [samples/s] at which every input sample comes out on all 8 output
  topics, for vibration_node (``accel`` input) and for a bare rclpy relay (subscribe one, publish one), and
  their ratio (target >= 0.5);
- a 60 s stream of ``imu`` input at 1 kHz: drops (target 0) and input-to-output latency p50/p99/max, the
  latency being DDS's received timestamp of the seat output minus the input's header stamp (set to the wall
  clock when it was published), the part of it before the node published the output (the output's DDS source
  timestamp minus the input's stamp: the rest is the transport to the sink), and the latency after the first
  2 s (target p99 < 2 ms). The driver's first stamps are not always on one period (here in 3 runs of 20), and
  the recovered clock then holds the first ``input.clock_settle_s`` (1 s) of samples while it fits the clock
  (docs/node.md, The sample clock): the stream's p99 is then ~0.8 s, and the samples held are counted;
- ``accel_array`` throughput [samples/s] (target >= 100,000);
- parameter-switch latency: from the SetParameters request to the republished model transmissibility and to
  the first seat output after it (target < 50 ms);
- CPU per sample of a 200 Hz IMU stream (the process's user + system time over the stream, from /proc; the
  smaller of two interleaved rounds): delivered in USB bursts of 3 every 15 ms or one every 5 ms, stamped on
  receipt or with the sensor's grid. The stamps' cost is receipt against sensor stamps for the same delivery
  (target: equal within 10 %); the node against a bare rclpy relay that publishes the same 8 outputs per
  sample (target <= 1.5x). Bursts cost less per sample than a sample every 5 ms whoever stamps them: one
  executor wake-up takes three.

Three processes: this driver (publishes), the node under test, and a sink that counts outputs (raw CDR, no
deserialisation, so the sink is not the bottleneck). All stay on loopback in a domain claimed for this run.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from harness import claim_domain, node_process, stop  # noqa: E402

SEGMENTS = ("front_tire", "rear_tire", "frame", "seat", "lower_torso", "viscera", "upper_torso", "head_neck")
G = 9.80665


def _qos(reliable: bool, depth: int = 1000):
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)


# -- child roles ---------------------------------------------------------------------------------------
def _spin(node) -> None:
    """Spin a child role's node until Ctrl-C or shutdown, then clean up."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def run_relay8() -> None:
    """A bare rclpy relay with the node's outputs: Imu in on ``excitation``, one AccelStamped per segment out
    on ``relay/<segment>`` (header copied, the vertical reading less g), typed messages."""
    import rclpy
    from geometry_msgs.msg import AccelStamped
    from sensor_msgs.msg import Imu

    rclpy.init()
    node = rclpy.create_node("bench_relay8")
    pubs = [node.create_publisher(AccelStamped, f"relay/{s}", 1000) for s in SEGMENTS]
    out = AccelStamped()

    def relay(msg: Imu) -> None:
        out.header = msg.header
        out.accel.linear.z = msg.linear_acceleration.z - G
        for pub in pubs:
            pub.publish(out)

    node.create_subscription(Imu, "excitation", relay, _qos(False, 100))
    _spin(node)


def cpu_s(pid: int) -> float:
    """User + system CPU time [s] of process ``pid`` so far (/proc/<pid>/stat, clock ticks)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_per_sample_200hz(node, target: str, bursts: bool, receipt: bool, seconds: float) -> dict:
    """A 200 Hz IMU for ``seconds`` into ``target`` (node or relay8): CPU [us] per sample of its process, and
    outputs received on every topic. ``bursts``: samples handed over 3 at a time every 15 ms (a USB serial
    adapter), else one every 5 ms; ``receipt``: each stamped with this host's clock as it goes out (a driver
    stamping on receipt), else with the sensor's own 5 ms grid."""
    from sensor_msgs.msg import Imu

    topics = ([f"relay/{s}" for s in SEGMENTS] if target == "relay8"
              else [f"wc_vibration/accel/{s}" for s in SEGMENTS])
    pub = node.create_publisher(Imu, "excitation", _qos(False, 100))
    command = [sys.executable, __file__, "--role", "relay8"] if target == "relay8" else None
    with node_process("-p", "input.point:=ground", command=command) as proc:
        sink = Sink(topics)
        try:
            wait_matched(node, pub, 1)
            sink.wait_matched()
            n = int(200 * seconds)
            msg = Imu()
            t_sensor = time.time_ns()
            start_cpu = cpu_s(proc.pid)
            t0 = time.monotonic_ns()
            for k in range(n):
                due = t0 + ((k // 3) * 3 + 2) * 5_000_000 if bursts else t0 + k * 5_000_000
                wait_until(due)
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(
                    time.time_ns() if receipt else t_sensor + k * 5_000_000, 1_000_000_000)
                msg.linear_acceleration.z = G + 0.5 * ((k * 7919) % 1000 / 500.0 - 1.0)
                pub.publish(msg)
            time.sleep(2.0)  # the clock's last held samples go out when the input is quiet
            used = cpu_s(proc.pid) - start_cpu
            got = min(sink.result()["counts"].values())
        finally:
            sink.kill()
        alive = proc.poll() is None
    node.destroy_publisher(pub)
    return {"us_per_sample": used / n * 1e6, "sent": n, "received_min": got, "alive": alive}

def run_relay() -> None:
    """A bare rclpy relay: AccelStamped in on ``excitation``, the same message out on ``relay/out``."""
    import rclpy
    from geometry_msgs.msg import AccelStamped

    rclpy.init()
    node = rclpy.create_node("bench_relay")
    pub = node.create_publisher(AccelStamped, "relay/out", 1000)
    node.create_subscription(AccelStamped, "excitation", pub.publish, _qos(False, 100))
    _spin(node)


def run_sink(topics: list[str], msgtype: str, latency_topic: str | None) -> None:
    """Count raw messages per topic; on SIGINT print counts and latencies (ns) as one JSON line."""
    import importlib

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    module, name = msgtype.rsplit("/", 1)
    cls = getattr(importlib.import_module(module.replace("/", ".")), name)
    counts = {t: 0 for t in topics}
    arrivals: list[int] = []  # DDS received time of each latency-topic message
    latency: list[int] = []
    in_node: list[int] = []  # the seat output's source timestamp (the node's publish) minus the input's stamp
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_sink")
    subs = [node.create_subscription(cls, t, lambda _m: None, _qos(True, 5000), raw=True) for t in topics]
    stopping = []
    signal.signal(signal.SIGINT, lambda *_: stopping.append(True))
    print("ready", flush=True)
    while not stopping and not all(sub.get_publisher_count() > 0 for sub in subs):
        time.sleep(0.05)
    print("matched", flush=True)
    # A polling loop over take_message instead of an executor: the executor's per-message overhead would make
    # this sink, not the node, the bottleneck at 8 topics x a few kHz.
    try:
        while not stopping:
            idle = True
            for sub in subs:
                while True:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    idle = False
                    raw, info = taken
                    topic = sub.topic_name.lstrip("/")
                    counts[topic] += 1
                    if topic == latency_topic:
                        # CDR: 4-byte encapsulation header, then header.stamp (int32 sec, uint32 nanosec)
                        sec, nsec = struct.unpack_from("<iI", raw, 4)
                        latency.append(info["received_timestamp"] - (sec * 1_000_000_000 + nsec))
                        in_node.append(info["source_timestamp"] - (sec * 1_000_000_000 + nsec))
                        arrivals.append(info["received_timestamp"])
            if idle:
                time.sleep(0.005)  # DDS keeps receiving (and stamping) meanwhile; this only frees the CPU
    finally:
        print(json.dumps({"counts": counts, "latency_ns": latency, "in_node_ns": in_node, "arrivals_ns": arrivals}),
              flush=True)
        for sub in subs:
            node.destroy_subscription(sub)
        node.destroy_node()
        rclpy.try_shutdown()


# -- driver --------------------------------------------------------------------------------------------
class Sink:
    """The sink process: start, wait until it is matched, stop and collect its counts."""

    def __init__(self, topics: list[str], msgtype: str = "geometry_msgs/msg/AccelStamped",
                 latency_topic: str | None = None) -> None:
        cmd = [sys.executable, __file__, "--role", "sink", "--msgtype", msgtype, *topics]
        if latency_topic:
            cmd += ["--latency-topic", latency_topic]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, start_new_session=True)
        assert self.proc.stdout.readline().strip() == "ready"

    def wait_matched(self, timeout: float = 20.0) -> None:
        """Block until every sink subscription has matched a publisher, and the publishers it."""
        import select

        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready or self.proc.stdout.readline().strip() != "matched":
            raise RuntimeError(f"the sink matched no publisher within {timeout} s")
        time.sleep(1.0)  # discovery is not symmetric: give the writers time to match the sink's readers

    def result(self) -> dict:
        os.killpg(self.proc.pid, signal.SIGINT)
        out, _ = self.proc.communicate(timeout=30)
        return json.loads(out.strip().splitlines()[-1])

    def kill(self) -> None:
        stop(self.proc)


def wait_matched(node, publisher, subscriptions: int, timeout: float = 20.0) -> None:
    import rclpy

    deadline = time.monotonic() + timeout
    while publisher.get_subscription_count() < subscriptions:
        if time.monotonic() > deadline:
            raise RuntimeError(f"no subscriber on {publisher.topic_name} after {timeout} s")
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)  # let the outputs' discovery settle too


def wait_until(due_ns: int) -> None:
    """Sleep until 100 us before ``due_ns`` (monotonic) and spin the rest, so a driver takes a fraction of a
    core (as a sensor driver would) instead of starving the node on a 2-core machine."""
    ahead = due_ns - time.monotonic_ns()
    if ahead > 150_000:
        time.sleep((ahead - 100_000) / 1e9)
    while time.monotonic_ns() < due_ns:
        pass


def publish_paced(publisher, make, rate_hz: float, seconds: float) -> int:
    """Publish ``make(k, t_ns)`` at ``rate_hz`` for ``seconds``, stamped with the wall clock."""
    n = int(rate_hz * seconds)
    period = 1e9 / rate_hz
    t0 = time.monotonic_ns()
    for k in range(n):
        wait_until(t0 + int(k * period))
        publisher.publish(make(k, time.time_ns()))
    return n


def print_table(rows: list[tuple[str, str, str]]) -> None:
    """Rows of (measure, value, target) as an aligned table."""
    width = max(len(r[0]) for r in rows)
    value_width = max(len(r[1]) for r in rows)
    print(f"\n{'measure'.ljust(width)}  {'value':>{value_width}}  target")
    for name, value, target in rows:
        print(f"{name.ljust(width)}  {value:>{value_width}}  {target}")


def accel_msg(kind: str):
    from geometry_msgs.msg import AccelStamped
    from sensor_msgs.msg import Imu
    import math

    msg = Imu() if kind == "imu" else AccelStamped()

    def make(k: int, t_ns: int):
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        value = math.sin(2 * math.pi * 3.7 * k / 1000.0)
        if kind == "imu":
            msg.linear_acceleration.z = value + G
        else:
            msg.accel.linear.z = value
        return msg
    return make


def delivered_rate(node, target: str, rates: list[float], seconds: float) -> tuple[float, list]:
    """Largest rate of ``rates`` (ascending) at which every sample reached every output topic."""
    from geometry_msgs.msg import AccelStamped

    topics = ["relay/out"] if target == "relay" else [f"wc_vibration/accel/{s}" for s in SEGMENTS]
    pub = node.create_publisher(AccelStamped, "excitation", _qos(False, 100))
    best, trials = 0.0, []
    for rate in rates:
        held = False
        for _attempt in range(2):  # a single scheduling hiccup on a shared 2-core machine is not the limit
            relay = [sys.executable, __file__, "--role", "relay"]
            with (node_process(command=relay) if target == "relay"
                  else node_process("-p", "input.type:=accel", "-p", "input.point:=ground")) as proc:
                sink = Sink(topics)
                try:
                    wait_matched(node, pub, 1)
                    sink.wait_matched()
                    sent = publish_paced(pub, accel_msg("accel"), rate, seconds)
                    time.sleep(1.0)
                    got = min(sink.result()["counts"].values())
                finally:
                    sink.kill()
                if proc.poll() is not None:
                    raise RuntimeError(f"{target} exited with {proc.returncode}")
            trials.append((rate, sent, got))
            if got == sent:
                held = True
                break
        if not held:
            break
        best = rate
    node.destroy_publisher(pub)
    return best, trials


def stream_1khz(node, seconds: float) -> dict:
    from sensor_msgs.msg import Imu

    topics = [f"wc_vibration/accel/{s}" for s in SEGMENTS]
    pub = node.create_publisher(Imu, "excitation", _qos(False, 100))
    with node_process("-p", "input.point:=ground") as proc:  # the whole model: every segment published
        sink = Sink(topics, latency_topic="wc_vibration/accel/seat")
        try:
            wait_matched(node, pub, 1)
            sink.wait_matched()
            sent = publish_paced(pub, accel_msg("imu"), 1000.0, seconds)
            time.sleep(1.0)
            res = sink.result()
        finally:
            sink.kill()
        alive = proc.poll() is None
    node.destroy_publisher(pub)
    # after the start: the recovered clock holds a stream whose first stamps are not on one period for
    # input.clock_settle_s (1 s) and then releases it at once (docs/node.md, The sample clock)
    stamps = [a - d for a, d in zip(res["arrivals_ns"], res["latency_ns"])]
    later = sorted(d for t, d in zip(stamps, res["latency_ns"]) if stamps and t >= stamps[0] + 2_000_000_000)
    held = sum(d > 500_000_000 for d in res["in_node_ns"])
    lat, own = sorted(res["latency_ns"]), sorted(res["in_node_ns"])
    pct = (lambda q, v=lat: v[min(len(v) - 1, int(q * len(v)))] / 1e6) if lat else (lambda q, v=lat: float("nan"))
    if os.environ.get("WC_BENCH_DUMP"):
        Path(os.environ["WC_BENCH_DUMP"]).write_text(json.dumps(res))
    return {"sent": sent, "received_min": min(res["counts"].values()), "p50_ms": pct(0.50), "p99_ms": pct(0.99),
            "max_ms": lat[-1] / 1e6 if lat else float("nan"), "node_p99_ms": pct(0.99, own),
            "node_max_ms": own[-1] / 1e6 if own else float("nan"), "held": held,
            "later_p99_ms": pct(0.99, later) if later else float("nan"),
            "later_max_ms": later[-1] / 1e6 if later else float("nan"), "alive": alive}


def array_capacity(node, seconds: float, block: int = 1000) -> dict:
    """Offer blocks as fast as the node answers them (one in flight plus a lead of 4) and time the outputs."""
    import numpy as np
    import rclpy
    from std_msgs.msg import Float64MultiArray

    pub = node.create_publisher(Float64MultiArray, "excitation", _qos(True, 50))
    received = []
    sub = node.create_subscription(Float64MultiArray, "wc_vibration/accel_array",
                                   lambda m: received.append(time.monotonic()), _qos(True, 50))
    with node_process("-p", "input.type:=accel_array", "-p", "input.point:=ground", "-p", "input.qos_reliability:=reliable",
                      "-p", "input.qos_depth:=50", "-p", "input.sample_rate_hz:=5000.0") as proc:
        wait_matched(node, pub, 1)
        deadline = time.monotonic() + 20
        while sub.get_publisher_count() < 1 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        msg = Float64MultiArray(data=np.sin(np.arange(block) * 0.01).tolist())
        sent = 0
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            while sent - len(received) < 4:
                pub.publish(msg)
                sent += 1
            rclpy.spin_once(node, timeout_sec=0.01)
        deadline = time.monotonic() + 10
        while len(received) < sent and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
        alive = proc.poll() is None
    node.destroy_subscription(sub)
    node.destroy_publisher(pub)
    span = received[-1] - received[0] if len(received) > 1 else float("nan")
    return {"sent_blocks": sent, "received_blocks": len(received), "block": block,
            "samples_per_s": (len(received) - 1) * block / span, "alive": alive}


def switch_latency(node, repeats: int = 10) -> dict:
    import rclpy
    from geometry_msgs.msg import AccelStamped
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    pub = node.create_publisher(AccelStamped, "excitation", _qos(False, 100))
    model_arrivals: list[float] = []
    seat_arrivals: list[float] = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subs = [node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model",
                                     lambda m: model_arrivals.append(time.monotonic()), latched),
            node.create_subscription(AccelStamped, "wc_vibration/accel/seat",
                                     lambda m: seat_arrivals.append(time.monotonic()), _qos(True, 1000))]
    to_model, to_output = [], []
    make = accel_msg("accel")
    with node_process("-p", "input.type:=accel", "-p", "input.point:=ground") as proc:
        client = AsyncParameterClient(node, "wc_vibration")
        if not client.wait_for_services(20.0):
            raise RuntimeError("vibration_node parameter services did not appear")
        wait_matched(node, pub, 1)
        presets = ["jay_j2_deep_contour", "comfort_mate_foam"]
        k = 0
        next_pub = time.monotonic()

        def pump(until: float) -> None:
            nonlocal k, next_pub
            while time.monotonic() < until:
                if time.monotonic() >= next_pub:
                    pub.publish(make(k, time.time_ns()))
                    k += 1
                    next_pub += 0.001
                rclpy.spin_once(node, timeout_sec=0.0)

        pump(time.monotonic() + 1.0)
        for i in range(repeats):
            n_model = len(model_arrivals)
            t_req = time.monotonic()
            future = client.set_parameters([Parameter("cushion.preset", value=presets[i % 2])])
            deadline = t_req + 5.0
            while len(model_arrivals) == n_model and time.monotonic() < deadline:
                pump(time.monotonic() + 0.0002)
            if len(model_arrivals) == n_model:
                raise RuntimeError("the model transmissibility was not republished within 5 s of a switch")
            t_model = model_arrivals[-1]
            n_seat = len(seat_arrivals)
            while not future.done() or not any(t > t_model for t in seat_arrivals[n_seat - 1:]):
                pump(time.monotonic() + 0.0002)
                if time.monotonic() > deadline:
                    raise RuntimeError("no output after a switch within 5 s")
            if not future.result().results[0].successful:
                raise RuntimeError(f"switch refused: {future.result().results[0].reason}")
            t_out = next(t for t in seat_arrivals[n_seat - 1:] if t > t_model)
            to_model.append((t_model - t_req) * 1e3)
            to_output.append((t_out - t_req) * 1e3)
            pump(time.monotonic() + 0.3)
        alive = proc.poll() is None
    for s in subs:
        node.destroy_subscription(s)
    node.destroy_publisher(pub)
    return {"to_model_ms": sorted(to_model), "to_output_ms": sorted(to_output), "alive": alive}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", choices=["driver", "relay", "relay8", "sink"], default="driver")
    parser.add_argument("--msgtype", default="geometry_msgs/msg/AccelStamped")
    parser.add_argument("--latency-topic")
    parser.add_argument("--stream-s", type=float, default=60.0, help="length of the 1 kHz imu stream [s]")
    parser.add_argument("--trial-s", type=float, default=3.0, help="length of each throughput trial [s]")
    parser.add_argument("--cpu-s", type=float, default=20.0, help="length of each 200 Hz CPU stream [s]")
    parser.add_argument("--only-cpu", action="store_true", help="only the 200 Hz CPU comparison")
    parser.add_argument("topics", nargs="*")
    args = parser.parse_args()
    if args.role == "relay":
        run_relay()
        return 0
    if args.role == "relay8":
        run_relay8()
        return 0
    if args.role == "sink":
        run_sink(args.topics, args.msgtype, args.latency_topic)
        return 0

    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_driver")
    rates = [500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0, 5000.0]
    rows = []
    relay_trials = node_trials = None
    try:
        runs = (("bursts, receipt stamps", "node", True, True), ("bursts, sensor stamps", "node", True, False),
                ("5 ms, sensor stamps", "node", False, False), ("5 ms, receipt stamps", "node", False, True),
                ("relay, 5 ms", "relay8", False, False), ("relay, bursts", "relay8", True, True))
        cpu: dict = {}
        for _round in range(2):  # interleaved rounds; each run's least disturbed reading (a shared machine)
            for name, target, bursts, receipt in runs:
                run = cpu_per_sample_200hz(node, target, bursts, receipt, args.cpu_s)
                if name not in cpu or run["us_per_sample"] < cpu[name]["us_per_sample"]:
                    cpu[name] = run
        us = {name: c["us_per_sample"] for name, c in cpu.items()}
        for name in us:
            rows.append((f"imu 200 Hz CPU per sample: {'vibration_node' if 'relay' not in name else 'bare rclpy relay (8 outputs)'}, {name.replace('relay, ', '')}",
                         f"{us[name]:.0f} us", ""))
        ratio = us["bursts, receipt stamps"] / us["bursts, sensor stamps"]
        rows.append(("  the stamps' cost: receipt / sensor stamps, same bursts", f"{ratio:.2f}", "0.90 - 1.10"))
        ratio = us["5 ms, receipt stamps"] / us["5 ms, sensor stamps"]
        rows.append(("  the stamps' cost: receipt / sensor stamps, every 5 ms", f"{ratio:.2f}", "0.90 - 1.10"))
        ratio = us["bursts, receipt stamps"] / us["5 ms, sensor stamps"]
        rows.append(("  receipt-stamped bursts / a sensor clock every 5 ms", f"{ratio:.2f}", "(fewer wake-ups)"))
        rows.append(("  node / relay, every 5 ms", f"{us['5 ms, sensor stamps'] / us['relay, 5 ms']:.2f}", "<= 1.5"))
        rows.append(("  node / relay, bursts", f"{us['bursts, receipt stamps'] / us['relay, bursts']:.2f}", "<= 1.5"))
        rows.append(("  sent / received on all 8, each run",
                     " ".join(f"{c['sent']}/{c['received_min']}" for c in cpu.values()), "0 drops"))
        if args.only_cpu:
            return 0
        relay_best, relay_trials = delivered_rate(node, "relay", rates, args.trial_s)
        node_best, node_trials = delivered_rate(node, "node", rates, args.trial_s)
        ratio = node_best / relay_best if relay_best else float("nan")
        rows.append(("bare rclpy relay, zero-drop input rate", f"{relay_best:.0f} /s", "baseline"))
        rows.append(("vibration_node (8 outputs/sample), zero-drop input rate", f"{node_best:.0f} /s", ""))
        rows.append(("  ratio node / relay", f"{ratio:.2f}", ">= 0.5"))
        stream = stream_1khz(node, args.stream_s)
        rows.append((f"imu 1 kHz for {args.stream_s:.0f} s: sent / received on all 8",
                     f"{stream['sent']} / {stream['received_min']}", "0 drops"))
        rows.append(("  latency input -> seat output p50 / p99 / max",
                     f"{stream['p50_ms']:.3f} / {stream['p99_ms']:.3f} / {stream['max_ms']:.2f} ms", ""))
        rows.append(("    of which in the node (input stamp -> the output's source timestamp) p99 / max",
                     f"{stream['node_p99_ms']:.3f} / {stream['node_max_ms']:.2f} ms", ""))
        rows.append(("    held > 0.5 s at the start while the clock settled (first stamps not on one period)",
                     f"{stream['held']} samples", "(input.clock_settle_s)"))
        rows.append(("  latency after the first 2 s p99 / max",
                     f"{stream['later_p99_ms']:.3f} / {stream['later_max_ms']:.2f} ms", "p99 < 2 ms"))
        array = array_capacity(node, 10.0)
        rows.append((f"accel_array throughput ({array['block']}-sample blocks)",
                     f"{array['samples_per_s']:,.0f} samples/s", ">= 100,000"))
        switch = switch_latency(node)
        med = lambda v: v[len(v) // 2]  # noqa: E731
        rows.append(("switch: request -> model republished, median / max",
                     f"{med(switch['to_model_ms']):.1f} / {switch['to_model_ms'][-1]:.1f} ms", ""))
        rows.append(("switch: request -> first output on new model, median / max",
                     f"{med(switch['to_output_ms']):.1f} / {switch['to_output_ms'][-1]:.1f} ms", "< 50 ms"))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        print_table(rows)
    if relay_trials is None:
        return 0
    print("\nthroughput trials (rate, sent, received on every topic; a rate holds if one of two tries loses nothing):")
    print("  relay:", relay_trials)
    print("  node: ", node_trials)
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # run the finally blocks that stop children
    sys.exit(main())
