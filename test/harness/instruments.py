"""Test recordings written the way each app or instrument writes them: its documented header, units, clock,
column order, first rows, line ends and missing final newline (FIELD_NOTES "Exports as people have them");
binary files through their libraries' writers with the properties an instrument sets.

Every writer takes one :class:`Motion` (a chair's frame moving in known axes) and a mount, writes the file
and returns :class:`Written`: the stamps and the sensor's readings in m/s^2 exactly as written (after the
file's rounding), from which a plain CSV of the same samples is made (:func:`plain_csv`) to compare against.
"""

from __future__ import annotations

import datetime as dt
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.signal
from scipy.spatial.transform import Rotation

from wc_vibration.offline.course_files import rotation

G = 9.80665
EPOCH_NS = 1_765_000_000_000_000_000  # December 2025, ns since the epoch


@dataclass
class Motion:
    """A chair's motion in its own axes (x fore-aft, y lateral, z up), gravity not included: ``accel`` (N, 3)
    [m/s^2] on a fine uniform grid ``t`` [s], to be sampled at any instrument's clock by interpolation."""

    t: np.ndarray
    accel: np.ndarray

    def at(self, times_s: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(times_s, self.t, self.accel[:, j]) for j in range(3)])


def motion(duration_s: float = 30.0, seed: int = 11, vertical_rms: float = 0.6,
           band_hz: tuple[float, float] = (0.5, 25.0)) -> Motion:
    """Band-limited random motion sampled at 4 kHz (default 0.5-25 Hz: the band of a wheelchair's vibration, within
    reach of a 100 Hz phone; a car's engine and road reach far higher): vertical ``vertical_rms``, fore-aft and
    lateral at 40 % and 30 % of it."""
    fs = 4000.0
    n = int(duration_s * fs) + 1
    rng = np.random.default_rng(seed)
    sos = scipy.signal.butter(4, list(band_hz), btype="bandpass", fs=fs, output="sos")
    pad = int(4 * fs)  # the filter's start and end transients are cut off: a ride has no edges
    raw = scipy.signal.sosfiltfilt(sos, rng.normal(size=(n + 2 * pad, 3)), axis=0)[pad:pad + n]
    raw /= raw.std(axis=0)
    return Motion(np.arange(n) / fs, raw * vertical_rms * np.array([0.4, 0.3, 1.0]))


@dataclass
class Written:
    """What a writer wrote: ``stamps_ns`` (N,) and the sensor's readings (N, 3) [m/s^2] in its own axes as the
    file holds them (gravity included where ``gravity``), and the mount that turns chair into sensor axes."""

    stamps_ns: np.ndarray
    readings: np.ndarray
    gravity: bool
    tilt: tuple[float, float, float]


def sensor(m: Motion, times_s: np.ndarray, tilt: tuple[float, float, float], gravity: bool = True) -> np.ndarray:
    """The readings (N, 3) [m/s^2] of a sensor mounted at ``tilt`` (roll, pitch, yaw [deg]) at ``times_s``."""
    chair = m.at(times_s) + (np.array([0.0, 0.0, G]) if gravity else 0.0)
    return chair @ rotation(tilt)


def gravity_in_sensor(tilt) -> np.ndarray:
    return np.array([0.0, 0.0, G]) @ rotation(tilt)


def jittered(rate_hz: float, duration_s: float, jitter: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(duration_s * rate_hz * 1.2) + 2
    t = np.cumsum((1.0 + rng.uniform(-jitter, jitter, n)) / rate_hz)
    t = t - t[0]
    return t[t <= duration_s - 0.5]


def _save(path: Path, content: str, final_newline: bool = True, crlf: bool = False) -> None:
    if not final_newline:
        content = content.rstrip("\n")
    if crlf:
        content = content.replace("\n", "\r\n")
    path.write_bytes(content.encode("utf-8"))


def plain_csv(path: Path, w: Written) -> Path:
    """The same samples as a plain CSV: ``time_ns,x,y,z`` in m/s^2, 17 significant digits."""
    rows = "\n".join(f"{t},{a:.17g},{b:.17g},{c:.17g}" for t, (a, b, c) in zip(w.stamps_ns.tolist(), w.readings.tolist()))
    _save(path, "time (ns),x (m/s^2),y (m/s^2),z (m/s^2)\n" + rows + "\n")
    return path


# -- Sensor Logger ---------------------------------------------------------------------------------------
SENSOR_LOGGER_TILT = (5.0, -8.0, 30.0)


def sensor_logger(folder: Path, m: Motion, files=("TotalAcceleration", "Accelerometer", "Gravity", "Orientation"),
                  as_zip: bool = False, tilt=SENSOR_LOGGER_TILT) -> dict[str, Written]:
    """A Sensor Logger export: one CSV per sensor (``time`` ns since the epoch, ``seconds_elapsed``, ``z,y,x``),
    the accelerometers at ~100 Hz (iOS), gravity and orientation at ~60 Hz on their own clocks, a first row of
    zeros, ``Metadata.csv``, an empty ``Annotation.csv``, no final newline."""
    out: dict[str, str] = {}
    written: dict[str, Written] = {}
    t_acc = jittered(100.0, float(m.t[-1]), 0.03, 1)
    t_slow = jittered(59.0, float(m.t[-1]), 0.05, 2)
    start = EPOCH_NS + 123_456_789

    def table(times, columns, header, fmt):
        lines = [header, ",".join(["%d" % start, "0"] + ["0"] * len(columns))]
        stamps = start + np.round(times * 1e9).astype(np.int64) + 10_000_000
        for k in range(times.size):
            lines.append(",".join([str(int(stamps[k])), f"{(stamps[k] - start) * 1e-9:.9f}"]
                                  + [fmt % c[k] for c in columns]))
        return "\n".join(lines), stamps

    g_sensor = gravity_in_sensor(tilt)
    for name in files:
        if name in ("TotalAcceleration", "Accelerometer"):
            r = sensor(m, t_acc, tilt, gravity=name == "TotalAcceleration")
            r = np.round(r, 6)
            body, stamps = table(t_acc, [r[:, 2], r[:, 1], r[:, 0]], "time,seconds_elapsed,z,y,x", "%.6f")
            written[name] = Written(stamps, r, name == "TotalAcceleration", tilt)
        elif name == "Gravity":
            r = np.round(np.tile(g_sensor, (t_slow.size, 1)), 6)
            body, stamps = table(t_slow, [r[:, 2], r[:, 1], r[:, 0]], "time,seconds_elapsed,z,y,x", "%.6f")
        elif name == "Orientation":
            q = Rotation.from_matrix(rotation(tilt)).as_quat()  # (x, y, z, w): sensor axes into the chair's (z up)
            rpy = Rotation.from_matrix(rotation(tilt)).as_euler("xyz")
            cols = [np.full(t_slow.size, v) for v in (q[2], q[1], q[0], q[3], rpy[0], rpy[1], rpy[2])]
            body, stamps = table(t_slow, cols, "time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw", "%.9f")
        out[f"{name}.csv"] = body
    out["Metadata.csv"] = ("version,device name,recording epoch time,recording time,recording timezone,platform,"
                           "appVersion,device id,sensors,sampleRateMs\n"
                           f"3,iPhone,{start // 1_000_000},2025-12-06_05-46-40,Europe/Berlin,ios,1.40.1,"
                           "5A4B,Accelerometer|TotalAcceleration|Gravity|Orientation,10|10|17|17")
    out["Annotation.csv"] = ""
    _write_export(folder, out, as_zip, final_newline=False)
    return written


def _write_export(target: Path, files: dict[str, str], as_zip: bool, final_newline: bool = True) -> None:
    if as_zip:
        with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for name, body in files.items():
                z.writestr(name, body if final_newline or not body else body.rstrip("\n"))
        return
    target.mkdir(parents=True, exist_ok=True)
    for name, body in files.items():
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        _save(target / name, body, final_newline)


# -- phyphox ---------------------------------------------------------------------------------------------
PHYPHOX_TILT = (2.0, 3.0, 0.0)
DIALECTS = {"comma": (",", "."), "tab": ("\t", "."), "semicolon": (";", ",")}


def _phyphox_number(v: float, decimal: str) -> str:
    text = f"{v:.9E}"  # phyphox writes 1.234567890E-1
    return text.replace(".", decimal)


def phyphox_table(times: np.ndarray, r: np.ndarray, dialect: str, header: str) -> str:
    sep, decimal = DIALECTS[dialect]
    names = {"old": ["Acceleration x (m/s^2)", "Acceleration y (m/s^2)", "Acceleration z (m/s^2)"],
             "linear": ["Linear Acceleration x (m/s^2)", "Linear Acceleration y (m/s^2)", "Linear Acceleration z (m/s^2)"],
             "new": ["X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"]}[header]
    cells = ["Time (s)", *names, "Absolute acceleration (m/s^2)"]
    lines = [sep.join(f'"{c}"' for c in cells)]
    absolute = np.linalg.norm(r, axis=1)
    for k in range(times.size):
        lines.append(sep.join(_phyphox_number(v, decimal) for v in (times[k], *r[k], absolute[k])))
    return "\n".join(lines) + "\n"


def phyphox(target: Path, m: Motion, dialect: str = "comma", linear: bool = False, header: str = "old",
            per_sensor: bool = False, tilt=PHYPHOX_TILT) -> Written:
    """A phyphox "Export data" zip: ``Raw Data.csv`` (or ``Accelerometer.csv`` beside ``Gyroscope.csv`` when
    ``per_sensor``) in ``dialect``, ``meta/device.csv`` and ``meta/time.csv``; Android's ~200 Hz clock."""
    t = jittered(200.0, float(m.t[-1]), 0.1, 5)
    r = sensor(m, t, tilt, gravity=not linear)
    r = np.array([[float(_phyphox_number(v, ".")) for v in row] for row in r])
    t = np.array([float(_phyphox_number(v, ".")) for v in t])
    sep, decimal = DIALECTS[dialect]
    files = {}
    table = phyphox_table(t, r, dialect, "linear" if linear and header == "old" else header)
    if per_sensor:
        files["Linear Acceleration.csv" if linear else "Accelerometer.csv"] = table
        files["Gyroscope.csv"] = sep.join(f'"{c}"' for c in ["Time (s)", "Gyroscope x (rad/s)", "Gyroscope y (rad/s)",
                                                              "Gyroscope z (rad/s)"]) + "\n" + "\n".join(
            sep.join(_phyphox_number(v, decimal) for v in (tk, 0.001, -0.002, 0.0005)) for tk in t[:200]) + "\n"
    else:
        files["Raw Data.csv"] = table
    start_s = EPOCH_NS * 1e-9 + 42.0
    files["meta/device.csv"] = sep.join(['"property"', '"value"']) + "\n" + "\n".join(
        sep.join(f'"{a}"' for a in row) for row in [("version", "1.1.16"), ("build", "1011602"), ("deviceModel", "Pixel 7"),
                                                    ("deviceBrand", "google"), ("deviceRelease", "14")]) + "\n"
    files["meta/time.csv"] = sep.join(['"event"', '"experiment time"', '"system time"', '"system time text"']) + "\n" + \
        "\n".join([sep.join(['"START"', _phyphox_number(0.0, decimal), _phyphox_number(start_s, decimal),
                             '"2025-12-06 05:47:22.000 UTC+01:00"']),
                   sep.join(['"PAUSE"', _phyphox_number(float(t[-1]), decimal),
                             _phyphox_number(start_s + float(t[-1]), decimal), '"2025-12-06 05:47:52.000 UTC+01:00"'])]) + "\n"
    _write_export(target, files, as_zip=True)
    return Written(np.round(t * 1e9).astype(np.int64), r, not linear, tilt)


# -- Physics Toolbox Sensor Suite ------------------------------------------------------------------------
def physics_toolbox(path: Path, m: Motion, tilt=(0.0, 0.0, 0.0)) -> Written:
    """A Physics Toolbox multi-record CSV: an empty first line, ``time,gFx,gFy,gFz,ax,ay,az,wx,wy,wz,`` with a
    trailing comma, a row per sensor event (accelerometer ~200 Hz, gyroscope ~200 Hz, linear ~100 Hz on their
    own clocks), every other sensor's last value held; g-force in g to 4 decimals, time in s to 3 decimals."""
    duration = float(m.t[-1])
    events = []
    t_acc = np.round(jittered(200.0, duration, 0.15, 7), 3)
    t_acc = np.unique(t_acc)
    for tk in t_acc:
        events.append((tk, 0))
    for tk in np.round(jittered(200.0, duration, 0.15, 8) + 0.0013, 3):
        events.append((tk, 1))
    for tk in np.round(jittered(100.0, duration, 0.15, 9) + 0.0027, 3):
        events.append((tk, 2))
    events.sort(key=lambda e: (e[0], e[1]))
    gf = np.round(sensor(m, t_acc, tilt) / G, 4)
    keep = np.ones(gf.shape[0], dtype=bool)
    keep[1:] = np.any(gf[1:] != gf[:-1], axis=1)  # a reading identical to the last would be invisible in the file
    lines = ["", "time,gFx,gFy,gFz,ax,ay,az,wx,wy,wz,"]
    last = {0: (0.0, 0.0, 1.0), 1: (0.0, 0.0, 0.0), 2: (0.0, 0.0, 0.0)}
    k = 0
    accel_times = []
    accel_rows = []
    rng = np.random.default_rng(3)
    for tk, what in events:
        if what == 0:
            if not keep[k]:
                k += 1
                continue
            last[0] = tuple(gf[k])
            accel_times.append(tk)
            accel_rows.append(gf[k])
            k += 1
        elif what == 1:
            last[1] = tuple(np.round(rng.normal(0, 0.01, 3), 4))
        else:
            last[2] = tuple(np.round(rng.normal(0, 0.05, 3), 4))
        lines.append(f"{tk:.3f}," + ",".join(f"{v:.4f}" for v in (*last[0], *last[2], *last[1])) + ",")
    _save(path, "\n".join(lines) + "\n")
    times = np.asarray(accel_times)
    return Written(np.round(times * 1e9).astype(np.int64), np.asarray(accel_rows) * G, True, tilt)


# -- MetaWear --------------------------------------------------------------------------------------------
def metawear(path: Path, m: Motion, tilt=(-3.0, 6.0, 0.0)) -> Written:
    """A MetaBase CSV: ``epoc (ms),timestamp (-0500),elapsed (s),x-axis (g),y-axis (g),z-axis (g)``, 100 Hz with
    intervals jittering by several ms, the wall clock as ``2022-08-05T15.26.13.153``, g to 3 decimals."""
    t = jittered(100.0, float(m.t[-1]), 0.3, 13)
    epoch_ms = 1_659_731_173_153 + np.round(t * 1000).astype(np.int64)
    t = (epoch_ms - epoch_ms[0]) * 1e-3
    _, keep = np.unique(epoch_ms, return_index=True)
    epoch_ms, t = epoch_ms[keep], t[keep]
    g = np.round(sensor(m, t, tilt) / G, 3)
    zone = dt.timezone(dt.timedelta(hours=-5))
    lines = ["epoc (ms),timestamp (-0500),elapsed (s),x-axis (g),y-axis (g),z-axis (g)"]
    for k in range(t.size):
        wall = dt.datetime.fromtimestamp(epoch_ms[k] / 1000, zone).strftime("%Y-%m-%dT%H.%M.%S.%f")[:-3]
        lines.append(f"{epoch_ms[k]},{wall},{t[k]:.3f},{g[k, 0]:.3f},{g[k, 1]:.3f},{g[k, 2]:.3f}")
    _save(path, "\n".join(lines) + "\n", crlf=True)
    return Written(epoch_ms * 1_000_000, g * G, True, tilt)


# -- Shimmer Consensys -----------------------------------------------------------------------------------
def shimmer(path: Path, m: Motion, tilt=(4.0, 10.0, 0.0)) -> Written:
    """A Consensys CSV: ``"sep=\\t"``, names ``Shimmer_8A3B_Timestamp_Unix_CAL``, low-noise and wide-range
    accelerometers, a ``CAL`` row, a unit row (``ms``, ``m/(s^2)``), a trailing tab; 102.4 Hz."""
    t = np.arange(int(float(m.t[-1]) * 102.4) - 10) / 102.4
    ms = 1_765_000_000_000.0 + np.round(t * 1000, 3)
    ln = np.round(sensor(m, t, tilt), 6)
    wr = np.round(sensor(m, t, tilt), 4)
    dev = "Shimmer_8A3B"
    names = [f"{dev}_Timestamp_Unix_CAL"] + [f"{dev}_Accel_LN_{a}_CAL" for a in "XYZ"] + \
        [f"{dev}_Accel_WR_{a}_CAL" for a in "XYZ"]
    lines = ['"sep=\t"', "\t".join(names) + "\t", "\t".join(["CAL"] * 7) + "\t",
             "\t".join(["ms"] + ["m/(s^2)"] * 6) + "\t"]
    for k in range(t.size):
        lines.append("\t".join([f"{ms[k]:.3f}", *(f"{v:.6f}" for v in ln[k]), *(f"{v:.4f}" for v in wr[k])]) + "\t")
    _save(path, "\n".join(lines) + "\n")
    return Written(np.round(ms * 1e6).astype(np.int64), ln, True, tilt)


# -- Xsens MT Manager ------------------------------------------------------------------------------------
def xsens(path: Path, m: Motion, tilt=(1.0, -2.0, 45.0), wrap_at_s: float = 10.0) -> Written:
    """An MT Manager text export: ``//`` header lines with the update rate, then tab-separated
    ``PacketCounter, SampleTimeFine, Acc_X, Acc_Y, Acc_Z, Gyr_X, Gyr_Y, Gyr_Z``; SampleTimeFine in 1e-4 s ticks
    starting so that it wraps at 2^32 after ``wrap_at_s``; 100 Hz."""
    n = int(float(m.t[-1]) * 100) - 50
    t = np.arange(n) / 100.0
    ticks = (2 ** 32 - int(wrap_at_s * 10_000) + np.arange(n) * 100) % 2 ** 32
    a = np.round(sensor(m, t, tilt), 6)
    lines = ["// General information:", "//  MT Manager version: 2022.2.0", "//  XDA version: 2022.2.0 build 8002",
             "// Device information:", "//  DeviceId: 0080005A", "//  ProductCode: MTi-630", "//  Firmware version: 1.12.0",
             "// Device settings:", "//  Filter Profile: Responsive/NorthReference (13.3)", "//  Option Flags: AHS Disabled, ICC Disabled",
             "//  Update Rate: 100.0Hz", "// Sample rate: 100Hz", "",
             "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z"]
    for k in range(n):
        lines.append(f"{k % 65536}\t{ticks[k]}\t" + "\t".join(f"{v:.6f}" for v in a[k]) + "\t0.001000\t-0.000500\t0.000200")
    _save(path, "\n".join(lines) + "\n")
    return Written(np.arange(n, dtype=np.int64) * 10_000_000, a, True, tilt)


# -- a logger that states its rate -----------------------------------------------------------------------
def rate_logger(path: Path, m: Motion, rate_hz: float = 2000.0, tilt=(0.0, 0.0, 0.0), clip_g: float | None = None) -> Written:
    """A small vibration sensor's CSV: ``# Config: data_rate = 2000.0 Hz, filter = 488 Hz, acc_range = 4 g``, then
    ``count,a_x,a_y,a_z,g_x,g_y,g_z`` in g and dps, no time column; ``clip_g``: the range the readings clip at."""
    n = int(float(m.t[-1]) * rate_hz) - 100
    t = np.arange(n) / rate_hz
    g = sensor(m, t, tilt) / G
    if clip_g is not None:
        g = np.clip(g, -clip_g, clip_g)
    g = np.round(g, 5)
    lines = [f"# Config: data_rate = {rate_hz:.1f} Hz, filter = 488 Hz, acc_range = {clip_g or 4:g} g, gyro_range = 250 dps",
             "# Device: VIB-3 s/n 01234", "count,a_x,a_y,a_z,g_x,g_y,g_z"]
    for k in range(n):
        lines.append(f"{k},{g[k, 0]:.5f},{g[k, 1]:.5f},{g[k, 2]:.5f},0.12,-0.30,0.05")
    _save(path, "\n".join(lines) + "\n", final_newline=False)
    return Written(np.round(t * 1e9).astype(np.int64), g * G, True, tilt)


def lvm(path: Path, m: Motion, rate_hz: float = 1000.0, tilt=(0.0, 0.0, 0.0)) -> Written:
    """A LabVIEW LVM text file: its header block, a segment header with ``Delta_X`` per channel, and the
    channels' columns (no X column), tab-separated, in g."""
    n = int(float(m.t[-1]) * rate_hz) - 100
    t = np.arange(n) / rate_hz
    g = np.round(sensor(m, t, tilt) / G, 6)
    head = ["LabVIEW Measurement\t", "Writer_Version\t2", "Reader_Version\t2", "Separator\tTab", "Decimal_Separator\t.",
            "Multi_Headings\tNo", "X_Columns\tNo", "Time_Pref\tRelative", "Operator\tlab", "Date\t2025/12/06",
            "Time\t10:15:02.1234", "***End_of_Header***\t", "",
            "Channels\t3\t\t\t", "Samples\t%d\t%d\t%d\t" % (n, n, n), "Date\t2025/12/06\t2025/12/06\t2025/12/06\t",
            "Time\t10:15:02.1234\t10:15:02.1234\t10:15:02.1234\t", "Y_Unit_Label\tg\tg\tg\t",
            "X_Dimension\tTime\tTime\tTime\t", "X0\t0.0000000000000000E+0\t0.0000000000000000E+0\t0.0000000000000000E+0\t",
            f"Delta_X\t{1 / rate_hz:.6f}\t{1 / rate_hz:.6f}\t{1 / rate_hz:.6f}\t", "***End_of_Header***\t",
            "Acc X\tAcc Y\tAcc Z\tComment"]
    rows = [f"{a:.6f}\t{b:.6f}\t{c:.6f}\t" for a, b, c in g.tolist()]
    _save(path, "\r\n".join(head + rows) + "\r\n")
    return Written(np.round(t * 1e9).astype(np.int64), g * G, True, tilt)


# -- binary lab formats ----------------------------------------------------------------------------------
def tdms(path: Path, m: Motion, rate_hz: float = 1000.0, tilt=(0.0, 0.0, 0.0), unit: str = "m/s^2") -> Written:
    """An NI TDMS file as DAQmx logging writes one: group ``Accelerometer``, channels ``Acc X``/``Acc Y``/``Acc Z``
    with ``wf_increment``, ``wf_start_time``, ``wf_samples``, ``unit_string`` and ``NI_ChannelName``."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    n = int(float(m.t[-1]) * rate_hz) - 100
    t = np.arange(n) / rate_hz
    r = sensor(m, t, tilt)
    data = r / G if unit == "g" else r
    start = np.datetime64(EPOCH_NS, "ns").astype("datetime64[us]")
    with TdmsWriter(path) as writer:
        objects = [RootObject(properties={"name": "ride"}), GroupObject("Accelerometer")]
        for j, a in enumerate("XYZ"):
            objects.append(ChannelObject("Accelerometer", f"Acc {a}", data[:, j], properties={
                "wf_increment": 1.0 / rate_hz, "wf_start_time": start, "wf_start_offset": 0.0, "wf_samples": n,
                "unit_string": unit, "NI_ChannelName": f"Acc {a}"}))
        writer.write_segment(objects)
    stamps = int(start.astype("datetime64[ns]").astype(np.int64)) + np.round(t * 1e9).astype(np.int64)
    return Written(stamps, data * (G if unit == "g" else 1.0), True, tilt)


def wav(path: Path, m: Motion, rate_hz: int = 1000, tilt=(0.0, 0.0, 0.0), counts_per_g: float = 1000.0) -> Written:
    """A meter's WAV: three int16 channels at ``rate_hz``, ``counts_per_g`` raw counts per g."""
    import scipy.io.wavfile

    n = int(float(m.t[-1]) * rate_hz) - 100
    t = np.arange(n) / rate_hz
    raw = np.round(sensor(m, t, tilt) / G * counts_per_g).astype(np.int16)
    scipy.io.wavfile.write(path, rate_hz, raw)
    return Written(np.round(t * 1e9).astype(np.int64), raw / counts_per_g * G, True, tilt)


def phyphox_xlsx(path: Path, m: Motion, tilt=PHYPHOX_TILT) -> Written:
    """phyphox's Excel export of an "Acceleration with g" experiment: sheets ``Raw Data`` (the CSV's header and
    numbers as cells), ``Metadata Device`` and ``Metadata Time``."""
    import openpyxl

    t = jittered(200.0, float(m.t[-1]), 0.1, 21)
    r = sensor(m, t, tilt)
    wb = openpyxl.Workbook(write_only=True)
    ws = wb.create_sheet("Raw Data")
    ws.append(["Time (s)", "Acceleration x (m/s^2)", "Acceleration y (m/s^2)", "Acceleration z (m/s^2)",
               "Absolute acceleration (m/s^2)"])
    for k in range(t.size):
        ws.append([float(t[k]), *map(float, r[k]), float(np.linalg.norm(r[k]))])
    meta = wb.create_sheet("Metadata Device")
    for row in (("property", "value"), ("version", "1.1.16"), ("deviceModel", "Pixel 7")):
        meta.append(list(row))
    times = wb.create_sheet("Metadata Time")
    times.append(["event", "experiment time", "system time", "system time text"])
    times.append(["START", 0.0, EPOCH_NS * 1e-9, "2025-12-06 05:47:22.000 UTC+01:00"])
    wb.save(path)
    return Written(np.round(t * 1e9).astype(np.int64), r, True, tilt)


def researcher_xlsx(path: Path, m: Motion, rate_hz: float = 500.0) -> tuple[Written, np.ndarray]:
    """A researcher's own sheet: a title row, a blank row, ``Time [s]`` and ``Seat Z [m/s²]`` with gravity."""
    import openpyxl

    n = int(float(m.t[-1]) * rate_hz) - 50
    t = np.arange(n) / rate_hz
    z = m.at(t)[:, 2] + G
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "ride 3"
    ws.append(["Wheelchair ride 3, seat pad, 500 Hz"])
    ws.append([])
    ws.append(["Time [s]", "Seat Z [m/s²]"])
    for k in range(n):
        ws.append([float(t[k]), float(z[k])])
    wb.save(path)
    return Written(np.round(t * 1e9).astype(np.int64), z[:, None], True, (0.0, 0.0, 0.0)), t


# -- a driver's stamps: what a host sees of a sensor that samples on its own steady clock ----------------------
def usb_bursts(sampled_ns: np.ndarray, per_burst: int = 3, seed: int = 3) -> np.ndarray:
    """Receipt stamps [ns] of samples made at ``sampled_ns`` and handed over by a USB serial adapter's latency
    timer in bursts of ``per_burst`` (FIELD_NOTES "Real drivers' clocks"): each burst arrives 0.05-0.3 ms
    after its last sample was made, its samples stamped microseconds apart as the driver reads them."""
    rng = np.random.default_rng(seed)
    n = sampled_ns.size
    k = np.arange(n)
    last = np.minimum((k // per_burst) * per_burst + per_burst - 1, n - 1)
    latency = rng.integers(50_000, 300_000, n // per_burst + 1)[k // per_burst]
    return sampled_ns[last] + latency + (k % per_burst) * 2_000


def receipt_jitter(sampled_ns: np.ndarray, jitter_ns: int = 500_000, seed: int = 4) -> np.ndarray:
    """Receipt stamps [ns]: each sample's time off by up to +-``jitter_ns`` (a polling driver), in order."""
    rng = np.random.default_rng(seed)
    stamps = sampled_ns + rng.integers(-jitter_ns, jitter_ns + 1, sampled_ns.size)
    return np.maximum.accumulate(stamps) + np.arange(sampled_ns.size)  # a host clock never repeats a stamp


def receipt_stalls(sampled_ns: np.ndarray, stalls_per_s: float = 2.0, longest_ns: int = 80_000_000,
                   seed: int = 5) -> np.ndarray:
    """Receipt stamps [ns] on a loaded machine: 0.05-0.2 ms of latency, and ``stalls_per_s`` callbacks delayed by
    up to ``longest_ns``, the samples queued behind each then taken at once, microseconds apart."""
    rng = np.random.default_rng(seed)
    n = sampled_ns.size
    stamps = sampled_ns + rng.integers(50_000, 200_000, n)
    period = int(np.median(np.diff(sampled_ns)))
    duration_s = (sampled_ns[-1] - sampled_ns[0]) / 1e9
    for start in rng.choice(n - 1, int(stalls_per_s * duration_s), replace=False):
        held = int(rng.integers(2, longest_ns // period + 1))
        end = min(start + held, n - 1)
        released = sampled_ns[end] + 100_000
        stamps[start:end] = np.maximum(stamps[start:end], released + np.arange(end - start) * 3_000)
    return np.maximum.accumulate(stamps) + np.arange(n)


def late_spell(stamps_ns: np.ndarray, start_s: float, length_s: float, extra_ns: int) -> np.ndarray:
    """Receipt stamps [ns] of a host that is ``extra_ns`` later for ``length_s`` from ``start_s`` after the first
    stamp (a loaded machine whose driver thread gets the CPU late on every read for a while), then on time again."""
    t = (stamps_ns - stamps_ns[0]) / 1e9
    late = (t >= start_s) & (t < start_s + length_s)
    return np.maximum.accumulate(stamps_ns + late * np.int64(extra_ns)) + np.arange(stamps_ns.size)


def broadband(t: np.ndarray, seed: int = 7, n: int = 60) -> np.ndarray:
    """A band-limited broadband vertical acceleration [m/s^2] at any times t [s]: sines 0.5-60 Hz with random
    phases, Wk-relevant content dominating (amplitudes falling with frequency)."""
    rng = np.random.default_rng(seed)
    f = np.geomspace(0.5, 60.0, n)
    amp = 0.4 / np.sqrt(1 + (f / 8.0) ** 2)
    phase = rng.uniform(0, 2 * np.pi, n)
    return np.sin(2 * np.pi * f[None, :] * t[:, None] + phase[None, :]) @ amp
