"""Benchmarks of the bag tools (``make bench``); prints a table. Every figure is measured in this run.

- block integrator vs ``scipy.signal.lsim`` on 1,000,000 samples, the 8 absolute accelerations: time ratio
  (target >= 100) and the largest difference relative to the largest output (target <= 1e-6);
- ``analyze`` per cushion (read the input topic, decode, simulate, encode and write 8 output topics) against
  rosbags alone reading the same messages and writing the same number of output messages (target <= 1.5x);
- ``bag_replay`` of the default course (1 kHz): timing error of each message's DDS arrival against the bag's
  schedule at ``--rate 1`` and ``--rate 10`` (p99 target <= 2 ms), and the number of messages lost with
  reliable QoS and a subscriber that keeps up (target 0).

The replay runs use the raw-CDR counting sink of bench_node.py in its own process, on loopback in a claimed
domain; each replay and sink is started in its own process group and stopped by pid.
"""

from __future__ import annotations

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
# lsim is a single-threaded Python loop; the integrator is measured single-threaded too (on this 2-core
# machine a second OpenBLAS thread made it slower and noisier, measured).
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import numpy as np  # noqa: E402

from bench_node import print_table  # noqa: E402
from harness import VENV_BIN, claim_domain, stop  # noqa: E402


def best_of(fn, repeats: int = 3) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def integrator_vs_lsim(n: int = 1_000_000) -> dict:
    import scipy.signal

    from wc_vibration.core import cushions
    from wc_vibration.core.statespace import model_statespace
    from wc_vibration.core.stepper import StreamingIntegrator

    ss = model_statespace(cushions.get(cushions.default_preset()).parameters())
    rows = np.array([ss.output_index("acceleration", s) for s in ss.segments])
    u = np.random.default_rng(7).standard_normal(n)
    t = np.arange(n) * 1e-3
    system = scipy.signal.StateSpace(ss.A, ss.B[:, None], ss.C[rows], ss.D[rows][:, None])
    t0 = time.perf_counter()
    _, expected, _ = scipy.signal.lsim(system, u, t)
    t_lsim = time.perf_counter() - t0
    t_block, y = best_of(lambda: StreamingIntegrator(ss).step_block(0, 1_000_000, u, rows), 5)
    error = float(np.max(np.abs(y - expected)) / np.max(np.abs(expected)))
    return {"lsim_s": t_lsim, "block_s": t_block, "ratio": t_lsim / t_block, "rel_error": error}


def analyze_vs_rosbags(bag: Path, work: Path) -> dict:
    from rosbags.rosbag2 import Writer

    from wc_vibration import bags
    from wc_vibration.bags import cdr
    from wc_vibration import recordings
    from wc_vibration.offline import analysis

    topic, cushion = "/wrc/ground_accel", "roho_high_profile"
    counter = iter(range(10**6))

    def ours() -> int:
        exc = recordings.topic(bag, topic, "accel")
        segments, accel, _ = analysis.integrate(exc, cushion, "ground", "accel")
        analysis.write_outputs_bag(work / f"ours_{next(counter)}", segments, exc.stamps_ns, accel)
        return exc.stamps_ns.size

    n = ours()
    # the same output bytes, made beforehand: the baseline only reads and writes
    payload = cdr.AccelStampedEncoder("seat").encode_many(np.arange(n, dtype=np.int64), np.zeros(n))

    def rosbags_alone() -> int:
        with bags.opened(bag) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            raw = [(t, bytes(d)) for _, t, d in reader.messages(connections=conns)]
        writer = Writer(work / f"base_{next(counter)}", version=Writer.VERSION_LATEST)
        writer.open()
        store = bags.typestore()
        outs = [writer.add_connection(f"/wc_vibration/accel/s{j}", "geometry_msgs/msg/AccelStamped", typestore=store)
                for j in range(8)]
        for k, (t, _) in enumerate(raw):
            for conn in outs:
                writer.write(conn, t, payload[k])
        writer.close()
        return len(raw)

    t_base, _ = best_of(rosbags_alone)
    t_ours, _ = best_of(ours)
    return {"samples": n, "rosbags_s": t_base, "analyze_s": t_ours, "ratio": t_ours / t_base}


def replay_run(bag: Path, qos_file: Path, rate: float, duration: float | None, topic: str = "wrc/ground_accel") -> dict:
    from bench_node import Sink

    sink = Sink([topic], latency_topic=topic)
    args = [str(VENV_BIN / "bag_replay"), str(bag), "--topics", "/" + topic, "--rate", str(rate),
            "--qos-overrides", str(qos_file), "--wait-for-subscribers", "30", "--quiet"]
    if duration:
        args += ["--duration", str(duration)]
    player = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              start_new_session=True)
    try:
        sink.wait_matched()
        player.wait(timeout=600)
        time.sleep(1.0)
        result = sink.result()
    finally:
        stop(player)
        sink.kill()
    arrivals = np.array(result["arrivals_ns"], dtype=np.int64)
    stamps = arrivals - np.array(result["latency_ns"], dtype=np.int64)
    schedule = (stamps - stamps[0]) / rate
    offset = arrivals - arrivals[0] - schedule
    err = np.abs(offset - np.median(offset)) / 1e6
    return {"received": int(result["counts"][topic]), "p50_ms": float(np.percentile(err, 50)),
            "p99_ms": float(np.percentile(err, 99)), "max_ms": float(err.max()), "exit": player.returncode}


def main() -> int:
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    from wc_vibration import bags
    from wc_vibration.offline import course_bag as recording
    from wc_vibration.core import profiles

    parts = set(sys.argv[1:]) or {"offline", "replay"}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        course = profiles.load_course()
        bag = work / "course"
        recording.write_profile_bag(profiles.generate(course), bag, "mcap",
                                    profiles.default_course_path().read_text(encoding="utf-8"))
        if "offline" in parts:
            integ = integrator_vs_lsim()
            rows.append(("lsim / block integrator, 1M samples x 8 outputs",
                         f"{integ['lsim_s']:.2f} / {integ['block_s']:.3f} s = {integ['ratio']:.0f}x", ">= 100x"))
            rows.append(("  max |block - lsim| / max |lsim|", f"{integ['rel_error']:.1e}", "<= 1e-6"))
            offline = analyze_vs_rosbags(bag, work)
            rows.append((f"analyze 1 cushion / rosbags read+write alone ({offline['samples']} samples, 8 topics)",
                         f"{offline['analyze_s']:.2f} / {offline['rosbags_s']:.2f} s = {offline['ratio']:.2f}x",
                         "<= 1.5x"))
        if "replay" not in parts:
            rows.append(("(replay not run)", "", ""))
        qos = work / "reliable.yaml"
        qos.write_text("/wrc/ground_accel: {reliability: reliable, depth: 5000}\n")
        n_total = bags.topics(bag)["/wrc/ground_accel"][1]
        for rate, duration in ((1.0, 30.0), (10.0, None)) if "replay" in parts else ():
            run = replay_run(bag, qos, rate, duration)
            expected = int(round((duration or course.duration_s) * course.rate_hz)) + (0 if duration else 1)
            expected = min(expected, n_total)
            rows.append((f"replay 1 kHz at --rate {rate:g}: received / in bag span",
                         f"{run['received']} / {expected}", "0 lost"))
            rows.append(("  arrival vs bag schedule p50 / p99 / max",
                         f"{run['p50_ms']:.3f} / {run['p99_ms']:.3f} / {run['max_ms']:.2f} ms", "p99 <= 2 ms"))
    print_table(rows)
    return 0


if __name__ == "__main__":
    import signal

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    sys.exit(main())
