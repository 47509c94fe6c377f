"""Recordings (``make bench``): reading instrument text files into a record, against pyarrow's parse alone.

- An hour of a 1 kHz tri-axial logger (3.6 M rows, ms epoch clock, g, a tilted mount; ~130 MB): the time
  ``recordings.read`` takes to reach the record (parse, units, clock, gravity alignment, checks) against
  ``pyarrow.csv.read_csv`` of the same file alone, best of three each, interleaved (target <= 1.5x).
- An hour of a phone (200 Hz, intervals +-20 %, ns epoch clock, m/s^2): the resampling of the parsed readings
  onto a uniform grid against the parse of its file (target: resampling within the parse time).
- The resampling's error on the ISO figures: a broadband record (sines 0.5-80 Hz) on a +-20 % clock,
  resampled, against the same record sampled uniformly.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))

from bench_node import print_table  # noqa: E402

G = 9.80665
EPOCH_MS = 1_765_800_000_000


def logger_file(path: Path, seconds: float) -> None:
    from wc_vibration.offline.course_files import rotation
    from wc_vibration.recordings.text import write_table

    n = int(seconds * 1000)
    rng = np.random.default_rng(1)
    chair = np.column_stack([rng.normal(0, 0.1, n), rng.normal(0, 0.1, n), G + rng.normal(0, 0.8, n)])
    sensor = chair @ rotation((-4.0, 12.0, 0.0)) / G
    with open(path, "w", encoding="utf-8") as stream:
        write_table(stream, ["Timestamp (ms)", "X (g)", "Y (g)", "Z (g)"],
                    [EPOCH_MS + np.arange(n), *sensor.T], ["%d", "%.6f", "%.6f", "%.6f"])


def phone_file(path: Path, seconds: float) -> None:
    from wc_vibration.recordings.text import write_table

    rng = np.random.default_rng(2)
    n = int(seconds * 200 * 1.01)
    t = np.cumsum((1 + rng.uniform(-0.2, 0.2, n)) / 200.0)
    readings = np.column_stack([rng.normal(0, 0.2, n), rng.normal(0, 0.2, n), G + rng.normal(0, 0.8, n)])
    with open(path, "w", encoding="utf-8") as stream:
        write_table(stream, ["time", "seconds_elapsed", "z", "y", "x"],
                    [EPOCH_MS * 1_000_000 + np.round(t * 1e9).astype(np.int64), t, *readings[:, ::-1].T],
                    ["%d", "%.9f", "%.6f", "%.6f", "%.6f"])


def resampling_error(seconds: float = 300.0) -> tuple[float, float, float]:
    """(a_w error, VDV error, weighted residual / a_w) of a broadband record sampled at 200 Hz on a +-20 %
    jittered clock and resampled, against the same record sampled uniformly (Wk, exact weighting)."""
    from wc_vibration.core import exposure as ex
    from wc_vibration.core import weighting as wt
    from wc_vibration.recordings import clocks

    rng = np.random.default_rng(5)
    f = np.geomspace(0.5, 80.0, 80)
    amp, phase = 0.4 / np.sqrt(1 + (f / 8.0) ** 2), rng.uniform(0, 2 * np.pi, f.size)

    def signal(t: np.ndarray) -> np.ndarray:
        return np.sin(2 * np.pi * f[None, :] * t[:, None] + phase[None, :]) @ amp

    uniform = ex.exposure(signal(np.arange(int(seconds * 200)) / 200.0), 200.0)
    t = np.cumsum((1 + rng.uniform(-0.2, 0.2, int(seconds * 220))) / 200.0)
    t = t[t < seconds]
    stamps = np.round(t * 1e9).astype(np.int64)
    grid, values = clocks.resample(stamps, signal(t)[:, None], clocks.clock(stamps).rate_hz)
    fs = 1e9 / float(grid[1] - grid[0])
    got = ex.exposure(values[:, 0], fs)
    residual = wt.apply_exact("wk", values[:, 0] - signal(grid * 1e-9), fs)
    return got.a_w / uniform.a_w - 1, got.vdv / uniform.vdv - 1, float(np.sqrt(np.mean(residual ** 2))) / uniform.a_w


def lab_formats(tmp: Path) -> list[tuple[str, str, str]]:
    """An hour of 1 kHz tri-axial TDMS (float64, wf_increment, m/s^2) and WAV (int16, 3 channels): the record
    against the library's read of the three channels alone."""
    import scipy.io.wavfile
    from nptdms import ChannelObject, TdmsFile, TdmsWriter

    from wc_vibration import recordings
    from wc_vibration.offline.course_files import rotation

    n = 3_600_000
    rng = np.random.default_rng(3)
    chair = np.column_stack([rng.normal(0, 0.1, n), rng.normal(0, 0.1, n), G + rng.normal(0, 0.8, n)])
    sensor = chair @ rotation((-4.0, 12.0, 0.0))
    tdms = tmp / "hour.tdms"
    start = np.datetime64(EPOCH_MS, "ms").astype("datetime64[us]")
    with TdmsWriter(tdms) as writer:
        writer.write_segment([ChannelObject("Accelerometer", f"Acc {a}", np.ascontiguousarray(sensor[:, j]), properties={
            "wf_increment": 0.001, "wf_start_time": start, "unit_string": "m/s^2"}) for j, a in enumerate("XYZ")])
    looped = tmp / "hour_looped.tdms"  # as a logging loop writes it: a segment per second's buffer
    with TdmsWriter(looped) as writer:
        for k in range(0, n, 1000):
            writer.write_segment([ChannelObject("Accelerometer", f"Acc {a}", np.ascontiguousarray(sensor[k:k + 1000, j]),
                                                properties={"wf_increment": 0.001, "wf_start_time": start,
                                                            "unit_string": "m/s^2"} if k == 0 else {})
                                  for j, a in enumerate("XYZ")])
    wav = tmp / "hour.wav"
    scipy.io.wavfile.write(wav, 1000, np.round(sensor / G * 1000).astype(np.int16))

    def tdms_alone(path=tdms):
        f = TdmsFile.read(path)
        return [f["Accelerometer"][f"Acc {a}"][:] for a in "XYZ"]

    spec_t = recordings.Spec(str(tdms))
    spec_w = recordings.Spec(str(wav), scale="0.001", accel_unit="g")
    from wc_vibration.recordings.formats import tdms as tdms_format, wav as wav_format

    spec_l = recordings.Spec(str(looped))
    alone_l, read_l = best_of_three(lambda: tdms_alone(looped), lambda: recordings.read(spec_l))

    alone_t, readings_t, read_t, alone_w, readings_w, read_w = best_of_three(
        tdms_alone, lambda: tdms_format.readings(spec_t), lambda: recordings.read(spec_t),
        lambda: scipy.io.wavfile.read(wav), lambda: wav_format.readings(spec_w), lambda: recordings.read(spec_w))
    return [(f"an hour of 1 kHz tri-axial TDMS ({n:,} samples x 3): npTDMS alone / the reader's readings",
             f"{alone_t:.2f} / {readings_t:.2f} s = {readings_t / alone_t:.2f}x", "<= 1.3x"),
            ("  ... / the record (+ clock, checks, gravity alignment)",
             f"{alone_t:.2f} / {read_t:.2f} s = {read_t / alone_t:.2f}x", ""),
            ("  the same hour written a second at a time (3,600 segments): npTDMS alone / the record",
             f"{alone_l:.2f} / {read_l:.2f} s = {read_l / alone_l:.2f}x", "<= 1.3x"),
            ("an hour of 1 kHz 3-channel int16 WAV: scipy.io.wavfile.read alone / the reader's readings",
             f"{alone_w:.2f} / {readings_w:.2f} s = {readings_w / alone_w:.2f}x", "<= 1.3x"),
            ("  ... / the record (+ clock, checks, gravity alignment)",
             f"{alone_w:.2f} / {read_w:.2f} s = {read_w / alone_w:.2f}x", "")]


def best_of_three(*tasks):
    """The best time of each task over three interleaved rounds (the page cache and the other core move all)."""
    best = [float("inf")] * len(tasks)
    for _ in range(3):
        for i, task in enumerate(tasks):
            start = time.perf_counter()
            task()
            best[i] = min(best[i], time.perf_counter() - start)
    return best


def main() -> None:
    import pyarrow.csv as pc

    from wc_vibration import recordings
    from wc_vibration.recordings import clocks, text

    rows = []
    with tempfile.TemporaryDirectory(prefix="wc_bench_rec_") as tmp:
        logger = Path(tmp) / "logger_hour.csv"
        logger_file(logger, 3600.0)
        size = logger.stat().st_size
        record = recordings.read(recordings.Spec(str(logger)))
        parse, read = best_of_three(lambda: pc.read_csv(logger), lambda: recordings.read(recordings.Spec(str(logger))))
        rows.append((f"an hour at 1 kHz, tri-axial ({record.values.size:,} rows, {size / 1e6:.0f} MB): pyarrow parse / "
                     "record", f"{parse:.2f} / {read:.2f} s = {read / parse:.2f}x", "<= 1.5x"))
        rows.append(("  the record: rate, tilt", f"{record.rate_hz:g} Hz, {record.tilt_deg:.1f} deg", "1000 Hz, 12.6 deg"))

        phone = Path(tmp) / "phone_hour.csv"
        phone_file(phone, 3600.0)
        lay = text.layout(phone)
        times, values, _ = text.read_columns(lay, 0, [4, 3, 2])
        stamps = clocks.to_ns(times, "ns")
        rate = clocks.clock(stamps).rate_hz
        parse, resample = best_of_three(lambda: pc.read_csv(phone), lambda: clocks.resample(stamps, values, rate))
        rows.append((f"an hour of a phone, 200 Hz +-20 % ({stamps.size:,} rows): parse / resample",
                     f"{parse:.2f} / {resample:.2f} s = {resample / parse:.2f}x", "<= 1x"))
        whole = best_of_three(lambda: recordings.read(recordings.Spec(str(phone))))[0]
        rows.append(("  the whole phone record (parse, resample, gravity)", f"{whole:.2f} s", ""))
        rows.extend(lab_formats(Path(tmp)))
    a_w, vdv, residual = resampling_error()
    rows.append(("resampling error, 0.5-80 Hz broadband at 200 Hz +-20 %: a_w, VDV, Wk residual / a_w",
                 f"{100 * a_w:+.3f} %, {100 * vdv:+.3f} %, {100 * residual:.2f} %", "within 1 %"))
    print_table(rows)


if __name__ == "__main__":
    main()
