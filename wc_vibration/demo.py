"""The demo behind ``make run``: the default road course replayed from a bag into vibration_node, with a
cushion switch halfway, then the live figures beside the offline comparison of the same two cushions.

1. ``out/wrc_default`` (the default course, config/course.yaml) is generated with ``wc-vibration profile``
   unless it exists;
2. ``vibration_node`` and ``bag_replay`` run as two processes (each in its own process group, stopped by
   pid), the bag's ground acceleration remapped onto the node's input, over DDS on loopback;
3. halfway through, the cushion is switched with a SetParameters request, as a user would;
4. printed: the node's live ISO 2631-1 seat figures per cushion, and the offline ``compare`` of both
   cushions over the whole course (the fair comparison: both on the same excitation); written: a plot of
   the live seat and head acceleration and the comparison plot.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

SEGMENTS = ("seat", "head_neck")
INPUT_TOPIC = "/wrc/ground_accel"


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def ensure_bag(path: Path) -> None:
    """Write the default course bag at ``path`` unless it exists."""
    if path.exists():
        print(f"using {path} (delete it to generate the course again)")
        return
    from .core import profiles
    from .offline.course_bag import write_profile_bag

    course_file = profiles.default_course_path()
    course = profiles.load_course(course_file)
    write_profile_bag(profiles.generate(course), path, "mcap", course_file.read_text(encoding="utf-8"))
    print(f"wrote {path}: course {course.name}, {course.length_m:g} m at {course.speed_m_s:g} m/s, "
          f"{course.rate_hz:g} Hz (wc-vibration profile)")


def run(bag: Path, first: str, second: str, out: Path) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from . import bags
    from .bags import cdr
    from . import recordings
    from .offline import analysis
    from .core import cushions
    from .plots.comparison import plot_comparison
    from .plots.model import plot_replay

    for name in (first, second):
        cushions.get(name)
    total = bags.topics(bag)[INPUT_TOPIC][1]
    bin_dir = Path(sys.executable).parent
    node_cmd = [str(bin_dir / "vibration_node"), "--ros-args", "-p", "input.type:=accel",
                "-p", "input.point:=ground",  # the course's ground acceleration, not a sensor on the chair
                "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=2000",
                "-p", "output.qos_depth:=3000", "-p", f"cushion.preset:={first}", "-r", f"excitation:={INPUT_TOPIC}"]
    node_proc = subprocess.Popen(node_cmd, start_new_session=True)
    replay_proc = None
    rclpy.init()
    node = rclpy.create_node("wc_vibration_demo")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    try:
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        received = {s: [] for s in SEGMENTS}
        subs = [node.create_subscription(AccelStamped, f"/wc_vibration/accel/{s}",
                                         lambda raw, s=s: received[s].append(
                                             cdr.read_float(raw, "geometry_msgs/msg/AccelStamped", "accel.linear.z")),
                                         qos, raw=True) for s in SEGMENTS]
        exposure = {}
        node.create_subscription(DiagnosticArray, "/wc_vibration/exposure/seat",
                                 lambda m: exposure.update({kv.key: kv.value for kv in m.status[0].values}), 10)
        client = AsyncParameterClient(node, "wc_vibration")
        spinner.start()
        deadline = time.monotonic() + 30
        while not (client.services_are_ready() and all(s.get_publisher_count() for s in subs)):
            if time.monotonic() > deadline or node_proc.poll() is not None:
                print("wc_vibration demo: error: vibration_node did not come up", file=sys.stderr)
                return 1
            time.sleep(0.05)
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as qos_file:
            qos_file.write(f"{INPUT_TOPIC}: {{reliability: reliable, depth: 5000}}\n")
        replay_cmd = [str(bin_dir / "bag_replay"), str(bag), "--topics", INPUT_TOPIC, "--qos-overrides", qos_file.name,
                      "--wait-for-subscribers", "30"]
        print(f"replaying {total} samples of {INPUT_TOPIC} in real time into vibration_node; cushion {first}, "
              f"then {second} from halfway")
        replay_proc = subprocess.Popen(replay_cmd, start_new_session=True)
        switch = None
        deadline = None
        while len(received["seat"]) < total:
            if switch is None and len(received["seat"]) >= total // 2:
                switch = {"stamp": received["seat"][-1][0], "future": client.set_parameters(
                    [Parameter("cushion.preset", value=second)])}
            if replay_proc.poll() is not None:
                deadline = deadline or time.monotonic() + 5
                if time.monotonic() > deadline:
                    break
            if node_proc.poll() is not None:
                break
            time.sleep(0.05)
        time.sleep(1.5)  # one more exposure report (1 Hz)
        os.unlink(qos_file.name)
        ok = switch is not None and switch["future"].done() and switch["future"].result().results[0].successful
        n = min(len(received[s]) for s in SEGMENTS)
        print(f"cushion switch {'accepted' if ok else 'FAILED'}; received {n} of {total} samples per segment")
        if not ok or n < total:
            return 1
        stamps = np.array([t for t, _ in received["seat"]], dtype=np.int64)
        seat = np.array([v for _, v in received["seat"]])
        head = np.array([v for _, v in received["head_neck"]])
        cut = int(np.searchsorted(stamps, switch["stamp"], side="right"))

        print("\nlive, from the node's ~/exposure/seat (ISO 2631-1 Wk, per cushion, each on its half of the course):")
        print(f"  {'cushion':<36} {'seat a_w [m/s^2]':>17} {'seat VDV [m/s^1.75]':>20} {'duration [s]':>13}")
        for name in (first, second):
            print(f"  {name:<36} {exposure.get(f'a_w [m*s^-2] {name}', 'n/a'):>17} "
                  f"{exposure.get(f'vdv [m*s^-1.75] {name}', 'n/a'):>20} {float(exposure.get(f'duration_s {name}', 0)):13.1f}")
        print(f"  whole run: a_w {exposure.get('a_w [m*s^-2]')} m/s^2, VDV {exposure.get('vdv [m*s^-1.75]')}, "
              f"{exposure.get('comfort')}")

        exc = recordings.topic(bag, INPUT_TOPIC, "accel")
        from .core import cushions
        from .offline import predictions

        result = predictions.predict(exc, [cushions.get(first), cushions.get(second)], None, "accel", None)
        rows = result["rows"]
        print("\noffline (wc-vibration compare): both cushions over the whole course, the fair comparison:")
        print(f"  {'group':<6}{'cushion':<36} {'seat a_w':>9} {'seat VDV':>9} {'interval':>12} {'SEAT %':>7} "
              f"{'T_peak':>7} {'f_res':>6}  comfort")
        for r in rows:
            interval = f"{r['seat_vdv_ci'][0]:.2f}-{r['seat_vdv_ci'][1]:.2f}"
            print(f"  {r['rank_group'] or '-'!s:<6}{r['cushion']:<36} {r['seat_a_w']:9.3f} {r['seat_vdv']:9.2f} "
                  f"{interval:>12} {r['seat_percent']:7.1f} {r['t_peak']:7.3f} {r['f_res_hz']:6.2f}  {r['comfort']}")
        print("\n".join(f"  {line}" for line in predictions.describe(result)))
        # the live first half is the offline first cushion, sample for sample
        segments, accel, _ = analysis.integrate(exc, first, "ground", "accel")
        offline_seat = accel[:, segments.index("seat")]
        same = np.max(np.abs(seat[:cut] - offline_seat[:cut])) / np.max(np.abs(offline_seat))
        print(f"\nlive seat acceleration before the switch vs offline {first}: max difference "
              f"{same:.1e} of the peak")
        out.mkdir(parents=True, exist_ok=True)
        plot_replay(out / "replay_live.png", (stamps - stamps[0]) / 1e9, seat, head, (stamps[cut - 1] - stamps[0]) / 1e9,
                    [((t - stamps[0]) / 1e9, label) for t, label in exc.segments], first, second)
        plot_comparison(rows, out / "compare.png", f"{bag.name}: {first} vs {second}, ISO 2631-1 Wk; no daily time "
                        "given")
        print(f"wrote {out / 'replay_live.png'} and {out / 'compare.png'}")
        return 0 if same < 1e-6 else 1
    finally:
        if replay_proc is not None:
            _stop(replay_proc)
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(node_proc)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wc_vibration.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--bag", default="out/wrc_default", help="course bag (generated if absent)")
    parser.add_argument("--first", default="jay_j2_deep_contour", help="cushion for the first half")
    parser.add_argument("--second", default="comfort_mate_foam", help="cushion for the second half")
    parser.add_argument("--out", default="out", help="folder for the plots")
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    bag = Path(args.bag)
    bag.parent.mkdir(parents=True, exist_ok=True)
    from .core.errors import WcVibrationError

    try:
        ensure_bag(bag)
        return run(bag, args.first, args.second, Path(args.out))
    except WcVibrationError as err:
        from .exits import EXIT_USAGE, error_line

        sys.stderr.write(error_line("wc_vibration demo", err))
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
