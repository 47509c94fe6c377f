"""Benchmarks of calibration (``make bench``); prints a table of figures measured in this run.

- ``wc-vibration calibrate`` on a 60 s 1 kHz course bag (frame and seat IMU), end to end as a user runs it
  (target <= 2 s), beside the same command's start-up alone (``wc-vibration cushions``);
- vibration_node with a measured seat at 1 kHz (frame IMU as excitation, seat IMU on ``measured_seat``: the
  default course's broadband ride on ROHO High as its two IMUs read it, so every fit has a record to fit):
  drops and input-to-seat-output latency p50/p99 for the stream without any fit, and for the same stream with
  ``~/calibrate`` called every 5 s (target: every fit succeeds, p99 unchanged within noise, zero drops);
- the coverage of the 95 % intervals: seeded 60 s rides on every preset (frame and seat IMUs as a course bag
  records them, noise and bias included), each fitted from the records as ``calibrate`` fits them, and how
  often each interval holds the true c4 and k4 (target 90-98 %), beside the Welch curve fit's rate.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
sys.path.insert(0, str(REPO / "bench"))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from bench_node import SEGMENTS, Sink, _qos, print_table, wait_matched, wait_until  # noqa: E402
from harness import claim_domain, node_process  # noqa: E402

EXE = Path(sys.executable).with_name("wc-vibration")
G = 9.80665
MEASURED = ("-p", "input.point:=frame", "-p", "measurement.type:=imu", "-p", "calibration.window_s:=20.0")


def wall(*args: str) -> float:
    start = time.perf_counter()
    subprocess.run([str(EXE), *args], check=True, capture_output=True)
    return time.perf_counter() - start


def calibrate_bag() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "ride"
        subprocess.run([str(EXE), "profile", "--out", str(bag), "--damping", "1300", "--stiffness", "70000"],
                       check=True, capture_output=True)
        runs = [wall("calibrate", str(bag), "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                     "--json") for _ in range(3)]
        startup = [wall("cushions") for _ in range(3)]
    return {"calibrate_s": min(runs), "startup_s": min(startup)}


def coverage(seeds: int) -> dict:
    """How often the 95 % intervals of a fit hold the true cushion: ``seeds`` x 7 rides (every preset ``seeds``
    times, each ride with its own seed), fitted from the records (core/transfer_fit.py) and, for comparison,
    to their Welch curve (4 s segments)."""
    import numpy as np

    from wc_vibration.offline.course_bag import imu_readings
    from wc_vibration.core import calibration as cal
    from wc_vibration.core import cushions, profiles
    from wc_vibration.core.transfer_fit import fit_records

    course = profiles.load_course(profiles.default_course_path())
    start = cushions.get(cushions.default_preset())
    others = [c.parameters() for c in cushions.presets().values() if c.name != start.name]
    held = {"records": {"damping": 0, "stiffness": 0}, "welch": {"damping": 0, "stiffness": 0}}
    fits, spent = 0, 0.0
    for seed in range(seeds):
        for j, truth in enumerate(cushions.presets().values()):
            # a ride of its own for every fit: its road and its sensors' noise (imu_readings draws the noise
            # from the course seed), so the fits are independent draws
            profile = profiles.generate(course.with_options(None, None, 1000 + 7 * seed + j))
            t = np.round(profile.t * 1e9).astype(np.int64)
            frame, seat = imu_readings(profile, truth)
            began = time.perf_counter()
            results = {"records": fit_records(t, frame, t, seat, start.parameters(), other_starts=others)}
            spent += time.perf_counter() - began
            curve = cal.measured_transmissibility(t, frame, t, seat)
            results["welch"] = cal.fit_curve(curve, start.parameters(), other_starts=others)
            fits += 1
            for how, result in results.items():
                for name, value in (("damping", truth.damping), ("stiffness", truth.stiffness)):
                    low, high = result.ci95[name]
                    held[how][name] += low <= value <= high
    return {"fits": fits, "s_per_fit": spent / fits,
            **{f"{how}_{name}": 100.0 * n / fits for how, d in held.items() for name, n in d.items()}}


def ride_imus(seconds: float):
    """The frame and seat-pad IMU z readings [m/s^2] (gravity included) of the default 1 kHz course on ROHO High,
    repeated to ``seconds``."""
    import numpy as np

    from wc_vibration.offline.course_bag import imu_readings
    from wc_vibration.core import cushions, profiles

    profile = profiles.generate(profiles.load_course(profiles.default_course_path()))
    frame, seat = imu_readings(profile, cushions.get("roho_high_profile"))
    reps = int(math.ceil(seconds * 1000 / frame.size))
    return np.tile(frame, reps).tolist(), np.tile(seat, reps).tolist()


def stream(node, seconds: float, calibrate_every_s: float | None) -> dict:
    """1 kHz frame + seat IMU streams of a broadband ride into the node; optionally ~/calibrate every
    ``calibrate_every_s``."""
    import rclpy
    from sensor_msgs.msg import Imu
    from std_srvs.srv import Trigger

    topics = [f"wc_vibration/accel/{s}" for s in SEGMENTS[3:]]
    frame_pub = node.create_publisher(Imu, "excitation", _qos(False, 100))
    seat_pub = node.create_publisher(Imu, "measured_seat", _qos(False, 100))
    client = node.create_client(Trigger, "/wc_vibration/calibrate")
    calls, answered, durations = [], [], []
    frame_z, seat_z = ride_imus(seconds)
    with node_process(*MEASURED) as proc:
        sink = Sink(topics, msgtype="geometry_msgs/msg/AccelStamped", latency_topic="wc_vibration/accel/seat")
        try:
            wait_matched(node, frame_pub, 1)
            wait_matched(node, seat_pub, 1)
            assert client.wait_for_service(timeout_sec=20.0)
            sink.wait_matched()
            frame, seat = Imu(), Imu()
            n = int(1000 * seconds)
            t0 = time.monotonic_ns()
            wall0 = time.time_ns()  # the IMUs' own clock: sample k stamped at wall0 + k ms, as a driver stamps them
            next_call = 10.0  # the window holds 10 s when the first fit starts
            for k in range(n):
                wait_until(t0 + k * 1_000_000)
                stamp = divmod(wall0 + k * 1_000_000, 1_000_000_000)
                frame.header.stamp.sec, frame.header.stamp.nanosec = stamp
                seat.header.stamp.sec, seat.header.stamp.nanosec = stamp
                frame.linear_acceleration.z = frame_z[k]
                seat.linear_acceleration.z = seat_z[k]
                seat_pub.publish(seat)
                frame_pub.publish(frame)
                if calibrate_every_s and k / 1000 >= next_call:
                    calls.append(client.call_async(Trigger.Request()))
                    sent_at = time.monotonic()
                    calls[-1].add_done_callback(lambda _f, s=sent_at: durations.append(time.monotonic() - s))
                    next_call += calibrate_every_s
                if k % 50 == 0:
                    rclpy.spin_once(node, timeout_sec=0)
            deadline = time.monotonic() + 30
            while not all(c.done() for c in calls) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            answered = [c.result().success for c in calls if c.done()]
            time.sleep(1.0)
            res = sink.result()
        finally:
            sink.kill()
        alive = proc.poll() is None
    node.destroy_publisher(frame_pub)
    node.destroy_publisher(seat_pub)
    lat = sorted(res["latency_ns"])
    pct = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] / 1e6  # noqa: E731
    return {"sent": n, "received_min": min(res["counts"].values()), "p50_ms": pct(0.5), "p99_ms": pct(0.99),
            "alive": alive, "fits": len(calls), "fits_ok": sum(answered),
            "fit_s": max(durations) if durations else float("nan")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stream-s", type=float, default=30.0, help="length of each 1 kHz stream [s]")
    parser.add_argument("--coverage-seeds", type=int, default=10, help="rides per preset for the coverage")
    parser.add_argument("--only-live", action="store_true", help="the live node's streams only")
    args = parser.parse_args()
    rows = []
    if not args.only_live:
        offline_rows(rows, args.coverage_seeds)
    live_rows(rows, args.stream_s)
    print_table(rows)
    return 0


def offline_rows(rows: list, seeds: int) -> None:
    cover = coverage(seeds)
    rows.append((f"95 % intervals holding the truth, {cover['fits']} fits (records): c4 / k4",
                 f"{cover['records_damping']:.1f} / {cover['records_stiffness']:.1f} %", "90-98 %"))
    rows.append(("  the same rides fitted to their Welch curve (4 s segments): c4 / k4",
                 f"{cover['welch_damping']:.1f} / {cover['welch_stiffness']:.1f} %", "(the bias it removes)"))
    rows.append(("  time per fit from the records", f"{cover['s_per_fit']:.2f} s", ""))
    bag = calibrate_bag()
    rows.append(("calibrate, 60 s 1 kHz bag, end to end (best of 3)", f"{bag['calibrate_s']:.2f} s", "<= 2 s"))
    rows.append(("  of which command start-up (wc-vibration cushions)", f"{bag['startup_s']:.2f} s", ""))


def live_rows(rows: list, stream_s: float) -> None:
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_calibration")
    try:
        for label, every in (("no fit", None), ("~/calibrate every 5 s", 5.0)):
            r = stream(node, stream_s, every)
            fits = (f", fits {r['fits_ok']}/{r['fits']} ok, slowest answer {r['fit_s']:.2f} s" if every else "")
            rows.append((f"measured seat 1 kHz {stream_s:.0f} s, {label}: sent / received on 5",
                         f"{r['sent']} / {r['received_min']}{fits}", "0 drops"))
            rows.append(("  latency p50 / p99", f"{r['p50_ms']:.3f} / {r['p99_ms']:.3f} ms",
                         "p99 as without fits"))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
