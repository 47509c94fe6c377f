"""Soak of vibration_node (``make soak``: one hour; ``make bench``: a short run); prints a table per minute.

The node takes ``imu`` input at 1 kHz for ``--minutes``, with a cushion switch every ``--switch-every-s``
and, every ``--bad-every-s``, a burst of bad samples (NaN, a stamp that goes backwards, a zero stamp).
Per minute: the node's resident memory, samples sent and received on the seat output (drops), rejected
samples, and the input-to-seat-output latency p99. At the end: the live seat a_w of ``~/exposure/seat``
against the a_w computed here from every seat output the sink received (ISO 2631-1 Wk, exact weighting).
Targets: memory flat after warm-up (growth < 1 MB/h), zero drops, live = offline (the node weights with
second-order sections at 1 kHz: within their 1.4 % to 80 Hz).

Three processes on loopback in a domain claimed for the run: this driver, the node, and a sink that reads
the seat output as raw CDR (stamp and value at their fixed offsets) and writes them to a file.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

sys.path.insert(0, str(REPO / "bench"))

from bench_node import wait_until  # noqa: E402
from harness import claim_domain, node_process, stop  # noqa: E402

G = 9.80665
CUSHIONS = ("roho_high_profile", "comfort_mate_foam", "jay_j2_deep_contour", "roho_low_profile")


def run_sink(out: str) -> None:
    """Seat outputs (raw CDR): stamp, value and DDS receive time of each, to ``out`` (.npy) on SIGINT."""
    import numpy as np
    import rclpy
    from geometry_msgs.msg import AccelStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    from wc_vibration.bags import cdr

    rows: list[tuple[int, float, int]] = []
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("soak_sink")

    def take(data: bytes, info) -> None:
        t, z = cdr.read_float(data, "geometry_msgs/msg/AccelStamped", "accel.linear.z")
        rows.append((t, z, info["received_timestamp"]))

    sub = node.create_subscription(AccelStamped, "wc_vibration/accel/seat", take,
                                   QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    stopping = []
    signal.signal(signal.SIGINT, lambda *_: stopping.append(1))
    print("ready", flush=True)
    while not stopping:
        rclpy.spin_once(node, timeout_sec=0.1)
        if sub.get_publisher_count() and not getattr(run_sink, "said", False):
            run_sink.said = True
            print("matched", flush=True)
    array = np.array(rows, dtype=[("t", "i8"), ("z", "f8"), ("rx", "i8")])
    np.save(out, array)
    node.destroy_node()
    rclpy.try_shutdown()


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", choices=["driver", "sink"], default="driver")
    parser.add_argument("--out")
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--switch-every-s", type=float, default=60.0)
    parser.add_argument("--bad-every-s", type=float, default=180.0)
    args = parser.parse_args()
    if args.role == "sink":
        run_sink(args.out)
        return 0

    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    import numpy as np
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Imu

    from wc_vibration.core import exposure

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("soak_driver")
    pub = node.create_publisher(Imu, "excitation", QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    live, diag = {}, {}
    node.create_subscription(DiagnosticArray, "wc_vibration/exposure/seat",
                             lambda m: live.update({kv.key: kv.value for kv in m.status[0].values}), 10)
    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: diag.update({kv.key: kv.value for kv in m.status[0].values})
                             if m.status and m.status[0].name.endswith(": model") else None, 10)
    params = AsyncParameterClient(node, "wc_vibration")
    tmp = Path(tempfile.mkdtemp(prefix="wc_soak_"))
    minutes: list[dict] = []
    switches = 0
    with node_process("-p", "input.point:=ground") as proc:  # the whole 8-DOF model, every segment published
        sink = subprocess.Popen([sys.executable, __file__, "--role", "sink", "--out", str(tmp / "seat.npy")],
                                stdout=subprocess.PIPE, text=True, start_new_session=True)
        try:
            assert sink.stdout.readline().strip() == "ready"
            assert params.wait_for_services(timeout_sec=30.0)
            deadline = time.monotonic() + 30
            while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            assert sink.stdout.readline().strip() == "matched"
            time.sleep(1.0)
            msg, bad = Imu(), Imu()
            n = int(args.minutes * 60_000)
            t0 = time.monotonic_ns()
            sent_in_minute, minute_start_rejected = 0, 0
            first_stamp = None
            for k in range(n):
                wait_until(t0 + k * 1_000_000)
                now = time.time_ns()
                first_stamp = first_stamp or now
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
                x = math.sin(2 * math.pi * 3.3 * k / 1000) + 0.4 * math.sin(2 * math.pi * 11.0 * k / 1000)
                msg.linear_acceleration.z = x + G
                pub.publish(msg)
                sent_in_minute += 1
                s = k / 1000
                if k and k % int(args.switch_every_s * 1000) == 0:
                    switches += 1
                    params.set_parameters([Parameter("cushion.preset", value=CUSHIONS[switches % len(CUSHIONS)])])
                if k and k % int(args.bad_every_s * 1000) == 500:
                    for value, stamp in ((float("nan"), now + 1), (0.1, now - 10_000_000), (0.1, 0)):
                        bad.header.stamp.sec, bad.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                        bad.linear_acceleration.z = value
                        for _ in range(20):
                            pub.publish(bad)
                if k % 100 == 0:
                    rclpy.spin_once(node, timeout_sec=0)
                if k % 60_000 == 59_999 or k == n - 1:
                    rejected = int(diag.get("samples_rejected", "0"))
                    minutes.append({"minute": len(minutes) + 1, "rss_mb": rss_mb(proc.pid), "sent": sent_in_minute,
                                    "rejected": rejected - minute_start_rejected, "at_s": s})
                    sent_in_minute, minute_start_rejected = 0, rejected
                    print(f"minute {len(minutes)}: rss {minutes[-1]['rss_mb']:.1f} MB", file=sys.stderr, flush=True)
            end = time.monotonic() + 4.0  # the exact weighting's 2 s are flushed after 2 s of silence
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            os.killpg(sink.pid, signal.SIGINT)
            sink.wait(timeout=120)
        finally:
            stop(sink)
        alive = proc.poll() is None
    node.destroy_node()
    rclpy.try_shutdown()
    seat = np.load(tmp / "seat.npy")
    seat.sort(order="t")
    minute_of = (seat["t"] - first_stamp) // 60_000_000_000
    lat_ms = (seat["rx"] - seat["t"]) / 1e6
    for row in minutes:
        mine = minute_of == row["minute"] - 1
        row["received"] = int(np.count_nonzero(mine))
        row["p99_ms"] = float(np.percentile(lat_ms[mine], 99)) if np.any(mine) else float("nan")
    offline = exposure.exposure(seat["z"], 1000.0, "wk")
    rss = np.array([r["rss_mb"] for r in minutes])
    warm = slice(2, None) if rss.size > 4 else slice(None)
    hours = np.arange(rss.size)[warm] / 60.0
    growth = float(np.polyfit(hours, rss[warm], 1)[0]) if hours.size > 1 else float("nan")
    print(f"\n{'minute':>6} {'rss MB':>8} {'sent':>7} {'received':>8} {'rejected':>8} {'p99 ms':>7}")
    for r in minutes:
        print(f"{r['minute']:6d} {r['rss_mb']:8.1f} {r['sent']:7d} {r['received']:8d} {r['rejected']:8d} "
              f"{r['p99_ms']:7.2f}")
    total_sent = n
    a_live = float(live.get("a_w [m*s^-2]", "nan"))
    print(f"\nnode alive at the end: {alive}; cushion switches: {switches}")
    print(f"samples sent {total_sent}, seat outputs received {seat.size}: drops {total_sent - seat.size} (target 0)")
    print(f"resident memory: {rss[0]:.1f} MB after minute 1, {rss[-1]:.1f} MB at the end; growth after warm-up "
          f"{growth:+.2f} MB/h (target < 1 MB/h)")
    print(f"seat a_w: live {a_live:.5f} m/s^2 (samples {live.get('samples')}), offline from the received outputs "
          f"{offline.a_w:.5f} m/s^2: ratio {a_live / offline.a_w:.5f}")
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    sys.exit(main())
