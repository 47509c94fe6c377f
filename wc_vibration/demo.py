"""The streaming demo behind ``make run``: vibration_node in its own process, fed a synthetic
excitation in real time, with a cushion switch halfway through and a printed summary.

The excitation is broadband ground acceleration (band-limited white noise, 0.5-40 Hz, 1 m/s^2 r.m.s.)
plus a 20 mm door-threshold bump every 4 s, at 1 kHz. A later issue replaces it with bag replay.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
import scipy.signal
from builtin_interfaces.msg import Time
from geometry_msgs.msg import AccelStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .core import cushions
from .core.frequency import find_peak

SEGMENTS = ("frame", "seat", "head_neck")


def excitation(duration_s: float, fs: float, seed: int = 1) -> np.ndarray:
    """Ground acceleration (m/s^2), shape (N,): noise plus haversine threshold bumps (20 mm, 0.1 s)."""
    rng = np.random.default_rng(seed)
    n = int(duration_s * fs)
    noise = scipy.signal.sosfilt(scipy.signal.butter(4, [0.5, 40.0], "bandpass", fs=fs, output="sos"),
                                 rng.standard_normal(n))
    accel = noise / noise.std()
    width = int(0.1 * fs)
    tau = np.arange(width) / width
    bump_acc = 0.010 * (2 * np.pi / 0.1) ** 2 * np.cos(2 * np.pi * tau)  # d2/dt2 of 10 mm (1 - cos)
    for start in range(int(2 * fs), n - width, int(4 * fs)):
        accel[start:start + width] += bump_acc
    return accel


def run(duration_s: float, first: str, second: str, fs: float) -> int:
    node_cmd = [str(Path(sys.executable).with_name("vibration_node")), "--ros-args",
                "-p", "input.type:=accel", "-p", f"cushion.preset:={first}", "-p", "input.qos_reliability:=reliable"]
    proc = subprocess.Popen(node_cmd, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node("wc_vibration_demo")
    try:
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(AccelStamped, "excitation", qos)
        received = {s: [] for s in SEGMENTS}
        for segment in SEGMENTS:
            node.create_subscription(AccelStamped, f"wc_vibration/accel/{segment}",
                                     lambda m, s=segment: received[s].append(m.accel.linear.z), qos)
        client = AsyncParameterClient(node, "wc_vibration")
        if not client.wait_for_services(timeout_sec=30.0):
            print("wc_vibration demo: error: vibration_node did not start", file=sys.stderr)
            return 1
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        u = excitation(duration_s, fs)
        half = u.size // 2
        print(f"streaming {duration_s:.0f} s of ground acceleration at {fs:.0f} Hz in real time; "
              f"cushion {first}, then {second} at {duration_s / 2:.0f} s")
        start = time.monotonic()
        t0 = node.get_clock().now().nanoseconds
        msg = AccelStamped()
        switch_future = None
        marks = {}
        for k, value in enumerate(u):
            while time.monotonic() - start < k / fs:
                rclpy.spin_once(node, timeout_sec=0.0005)
            t_ns = t0 + int(k * 1e9 / fs)
            msg.header.stamp = Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
            msg.accel.linear.z = float(value)
            pub.publish(msg)
            if k == half:
                marks["switch"] = len(received["seat"])
                switch_future = client.set_parameters([Parameter("cushion.preset", value=second)])
        deadline = time.monotonic() + 5
        while len(received["seat"]) < u.size and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
        ok = switch_future is not None and switch_future.done() and switch_future.result().results[0].successful
        print(f"cushion switch {'accepted' if ok else 'FAILED'}; received {len(received['seat'])} of {u.size} "
              f"samples per segment")
        cut = marks.get("switch", half)
        settle = int(2 * fs)
        print(f"{'cushion':<36} {'f_res [Hz]':>10} {'T_peak':>7} {'frame rms':>10} {'seat rms':>9} "
              f"{'head rms':>9}  [m/s^2, unweighted]")
        for name, part in ((first, slice(settle, cut)), (second, slice(cut + settle, None))):
            peak = find_peak(cushions.get(name).parameters())
            rms = {s: float(np.sqrt(np.mean(np.square(np.asarray(received[s][part]))))) for s in SEGMENTS}
            print(f"{cushions.get(name).label:<36} {peak.f_res_hz:10.2f} {peak.t_peak:7.3f} {rms['frame']:10.3f} "
                  f"{rms['seat']:9.3f} {rms['head_neck']:9.3f}")
        return 0 if ok and len(received["seat"]) == u.size else 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wc_vibration.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="seconds of excitation (default 20)")
    parser.add_argument("--rate", type=float, default=1000.0, help="sample rate [Hz] (default 1000)")
    parser.add_argument("--first", default="jay_j2_deep_contour", help="cushion for the first half")
    parser.add_argument("--second", default="comfort_mate_foam", help="cushion for the second half")
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return run(args.duration, args.first, args.second, args.rate)


if __name__ == "__main__":
    sys.exit(main())
