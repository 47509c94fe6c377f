"""vibration_node in its own process, driven over real DDS on loopback by this test process."""

from __future__ import annotations

import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, PointStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray

from harness import (answer, call, make_msg, node_process, output, spin_until, stamp, wait_for_node_to_match,
                     wait_for_publisher, wait_for_subscriber)
from wc_vibration.core import cushions
from wc_vibration.core.frequency import seat_transmissibility
from wc_vibration.core.statespace import model_statespace
from wc_vibration.core.stepper import StreamingIntegrator

FS = 500.0
DT_NS = int(1e9 / FS)
G = 9.80665
RELIABLE = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
NODE_ARGS = ("-p", "input.point:=ground", "-p", "input.qos_reliability:=reliable", "-p", "input.qos_depth:=2000", "-p", "output.qos_depth:=3000")
TYPES = {"imu": Imu, "accel": AccelStamped, "displacement": PointStamped, "accel_array": Float64MultiArray}






class Probe:
    """A test-side node: publishes excitation, collects the node's outputs."""

    def __init__(self, kind: str, segments=("frame", "seat")) -> None:
        self.node = rclpy.create_node(f"probe_{kind}_{time.monotonic_ns()}")
        self.kind = kind
        self.pub = self.node.create_publisher(TYPES[kind], "excitation", RELIABLE)
        self.samples: dict[str, list[tuple[int, float]]] = {s: [] for s in segments}
        self.blocks: list[np.ndarray] = []
        self.subs = []
        if kind == "accel_array":
            self.subs.append(self.node.create_subscription(Float64MultiArray, "wc_vibration/accel_array",
                                                           self._on_block, RELIABLE))
        else:
            for segment in segments:
                self.subs.append(self.node.create_subscription(
                    AccelStamped, f"wc_vibration/accel/{segment}",
                    lambda m, s=segment: self.samples[s].append(
                        (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, m.accel.linear.z)), RELIABLE))

    def _on_block(self, msg: Float64MultiArray) -> None:
        rows, cols = msg.layout.dim[0].size, msg.layout.dim[1].size
        self.blocks.append(np.asarray(msg.data).reshape(rows, cols))
        self.block_labels = msg.layout.dim[0].label

    def received(self) -> int:
        if self.kind == "accel_array":
            return sum(b.shape[1] for b in self.blocks)
        return min(len(v) for v in self.samples.values())

    def connect(self, proc) -> None:
        wait_for_subscriber(self.node, self.pub, proc)
        for sub in self.subs:
            wait_for_publisher(self.node, sub, proc)
        wait_for_node_to_match(self.node, proc)  # and the node's writers these subscriptions

    def stream(self, proc, u: np.ndarray, t0_ns: int = 1_000_000_000, block: int = 250,
               on_sample=None, dt_ns: int = DT_NS, make=None, complete: bool = True) -> None:
        """Publish u at FS, paced so the node (reliable QoS) never falls more than a few hundred behind.

        ``complete`` False: a test of a ratio takes what arrived (at least 90 %), as a machine whose cores
        another job shares may lose the odd sample or block; the others need every sample."""
        base = self.received()
        if self.kind == "accel_array":
            for i in range(0, u.size, block):
                self.pub.publish(Float64MultiArray(data=u[i:i + block].tolist()))
                assert spin_until(self.node, lambda: self.received() - base >= i, 30, proc)
        else:
            for k, value in enumerate(u):
                self.pub.publish((make or make_msg)(self.kind, t0_ns + k * dt_ns, float(value)))
                if on_sample is not None:
                    on_sample(k)
                if k % 100 == 99:
                    assert spin_until(self.node, lambda: self.received() - base >= k - 200, 30, proc)
        if spin_until(self.node, lambda: self.received() - base >= u.size, 30, proc):
            return
        assert not complete and self.received() - base >= 0.9 * u.size, f"received {self.received() - base} of {u.size}"

    def times(self, segment: str, dt_ns: int) -> np.ndarray:
        """Stamps [s from the first input sample] of what arrived on ``segment`` (blocks: their sample index)."""
        if self.kind == "accel_array":
            return np.arange(self.series(segment).size) * dt_ns * 1e-9
        return (np.array([t for t, _ in sorted(self.samples[segment])]) - 1_000_000_000) * 1e-9

    def series(self, segment: str) -> np.ndarray:
        if self.kind == "accel_array":
            names = self.block_labels.split(":", 1)[1].split(",")
            return np.concatenate([b[names.index(segment)] for b in self.blocks])
        return np.array([v for _, v in sorted(self.samples[segment])])

    def destroy(self) -> None:
        self.node.destroy_node()


def amplitudes(signal: np.ndarray, t: np.ndarray, freqs) -> np.ndarray:
    columns = [np.ones_like(t)]
    for f in freqs:
        columns += [np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(columns), signal, rcond=None)
    return np.hypot(coef[1::2], coef[2::2])


FREQS = (2.0, 3.7, 8.0)


@pytest.mark.parametrize("point", ["ground", "frame"])
@pytest.mark.parametrize("kind", ["imu", "accel", "displacement", "accel_array"])
def test_sine_ratio_matches_t_seat(rclpy_context, kind, point):
    """For every input type and input point, three sines through the node over DDS: the seat-over-frame amplitude
    ratio equals the model's T_seat at those frequencies within 1 %."""
    cushion = "jay_j2_deep_contour"
    args = (*NODE_ARGS, "-p", f"input.type:={kind}", "-p", f"input.point:={point}",
            "-p", f"cushion.preset:={cushion}", "-p", f"input.sample_rate_hz:={FS}")
    # Displacement input: the accelerations of damper-coupled segments need du/dt, estimated to O(h^2)
    # (see core/stepper.py); for frame input the light seat amplifies that error, so sample faster.
    fs = {"displacement": 4000.0 if point == "frame" else 2000.0}.get(kind, FS)
    t = np.arange(int(3.5 * fs)) / fs
    amp = 0.002 if kind == "displacement" else 1.0
    u = sum(amp * np.sin(2 * np.pi * f * t) for f in FREQS)
    with node_process(*args) as proc:
        probe = Probe(kind, ("frame", "seat") if not (point == "frame" and kind == "displacement") else ("seat",))
        try:
            probe.connect(proc)
            probe.stream(proc, u, dt_ns=int(1e9 / fs), complete=False)  # a ratio: over what arrived
            seat, t_seat = probe.series("seat"), probe.times("seat", int(1e9 / fs))
            published = point == "ground" or kind in ("imu", "accel")  # frame input: the node echoes it
            frame = probe.series("frame") if published else None
            t_frame = probe.times("frame", int(1e9 / fs)) if published else None
        finally:
            probe.destroy()
    assert seat.size >= 0.9 * u.size
    settled = t_seat >= 2.0  # the slowest mode decays as exp(-t / 0.30 s) (Jay, ground): 2 s leave 0.13 %
    seat_amp = amplitudes(seat[settled], t_seat[settled], FREQS)
    if frame is not None:
        settled = t_frame >= 2.0
        frame_amp = amplitudes(frame[settled], t_frame[settled], FREQS)
    else:  # the frame is the input point: its acceleration amplitude is known
        w2 = (2 * np.pi * np.array(FREQS)) ** 2
        frame_amp = amp * (w2 if kind == "displacement" else 1.0)
    expected = seat_transmissibility(cushions.get(cushion).parameters(), np.array(FREQS))
    np.testing.assert_allclose(seat_amp / frame_amp, expected, rtol=0.01)


@pytest.mark.parametrize("kind, point, why", [
    ("imu", "frame", "an acceleration: a sensor on the chair measures its frame"),
    ("accel", "frame", "an acceleration: a sensor on the chair measures its frame"),
    ("displacement", "ground", "a displacement is the road under the tires")])
def test_input_point_auto_follows_the_input_and_says_why(rclpy_context, kind, point, why):
    """input.point auto (the default): a sensor's acceleration drives the frame (no tire topics, the frame
    topic echoes the input), a displacement the ground; the start-up line says which and why."""
    with node_process("-p", f"input.type:={kind}") as proc:
        node = rclpy.create_node(f"probe_point_{kind}")
        try:
            tire = node.create_subscription(AccelStamped, "/wc_vibration/accel/front_tire", lambda m: None, 10)
            seat = node.create_subscription(AccelStamped, "/wc_vibration/accel/seat", lambda m: None, 10)
            assert spin_until(node, lambda: "input at the" in output(proc), 30, proc), output(proc)
            wait_for_publisher(node, seat, proc)
            assert (tire.get_publisher_count() > 0) == (point == "ground")
            log = output(proc)
        finally:
            node.destroy_node()
    assert f"{kind} input at the {point} (input.point auto: {why}" in log, log


@pytest.mark.parametrize("oriented", [True, False])
def test_a_tilted_imu_with_input_axis_gravity_gives_the_vertical(rclpy_context, oriented):
    """An IMU rolled 20 deg (gravity rotated into its y and z, the same 1 m/s^2 vertical motion at 3.7 Hz):
    input.axis gravity takes the reading along the orientation (or the tracked gravity) and the seat sees
    neither an offset nor a loss; the sensor's z axis would give a -0.59 m/s^2 offset and a 6 % loss."""
    from wc_vibration.offline.course_files import rotation

    cushion, f = "jay_j2_deep_contour", 3.7
    r = rotation((20.0, 0.0, 0.0))
    quat = (np.sin(np.radians(10.0)), 0.0, 0.0, np.cos(np.radians(10.0)))  # 20 deg about x: sensor -> chair

    def tilted(kind: str, t_ns: int, value: float) -> Imu:
        msg = Imu()
        msg.header.stamp = stamp(t_ns)
        ax, ay, az = np.array([0.0, 0.0, G + value]) @ r
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = float(ax), float(ay), float(az)
        if oriented:
            msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = quat
        else:
            msg.orientation_covariance[0] = -1.0
        return msg

    t = np.arange(int(8 * FS)) / FS
    u = np.sin(2 * np.pi * f * t)
    with node_process(*NODE_ARGS, "-p", "input.type:=imu", "-p", "input.axis:=gravity", "-p", "input.point:=frame", "-p",
                      f"cushion.preset:={cushion}") as proc:
        probe = Probe("imu")
        try:
            probe.connect(proc)
            probe.stream(proc, u, make=tilted, complete=False)  # amplitudes: over what arrived
            frame, seat = probe.series("frame"), probe.series("seat")
            t_frame, t_seat = probe.times("frame", DT_NS), probe.times("seat", DT_NS)
        finally:
            probe.destroy()
    frame_amp = amplitudes(frame[t_frame >= 4.0], t_frame[t_frame >= 4.0], [f])
    seat_amp = amplitudes(seat[t_seat >= 4.0], t_seat[t_seat >= 4.0], [f])
    expected = seat_transmissibility(cushions.get(cushion).parameters(), np.array([f]))
    assert frame_amp[0] == pytest.approx(1.0, rel=0.01)  # the vertical motion, whole
    np.testing.assert_allclose(seat_amp / frame_amp, expected, rtol=0.01)
    assert abs(np.mean(seat[t_seat >= 4.0])) < 0.02  # no offset (the z axis alone: -0.59 m/s^2)


def test_runtime_cushion_switch_keeps_state(rclpy_context):
    """A cushion switch over the parameter service mid-stream is applied between two samples: the seat output equals the core integrator switching models at that sample with positions and velocities
    carried over (not restarted from rest), and a second later the sine ratio is the new cushion's T_seat."""
    old, new = "jay_j2_deep_contour", "comfort_mate_foam"
    t = np.arange(int(8 * FS)) / FS
    u = np.sin(2 * np.pi * 3.7 * t)
    with node_process(*NODE_ARGS, "-p", "input.type:=accel", "-p", f"cushion.preset:={old}") as proc:
        probe = Probe("accel")
        client = AsyncParameterClient(probe.node, "wc_vibration")
        try:
            assert client.wait_for_services(timeout_sec=20.0)
            probe.connect(proc)
            timing = {}

            def switch(k: int) -> None:
                if k == int(4 * FS):
                    timing["future"] = client.set_parameters([Parameter("cushion.preset", value=new)])

            probe.stream(proc, u, on_sample=switch)
            result = answer(probe.node, lambda: client.set_parameters([Parameter("cushion.preset", value=new)]), proc,
                            sent=timing["future"]).results[0]
            assert result.successful, result.reason
            values = answer(probe.node, lambda: client.get_parameters(["cushion.preset", "cushion.damping",
                                                                        "cushion.stiffness", "cushion.mass"]), proc)
            got = [p.string_value or p.double_value for p in values.values]
            preset = cushions.get(new)
            assert got == [new, preset.damping, preset.stiffness, preset.mass]
            seat, frame = probe.series("seat"), probe.series("frame")
        finally:
            probe.destroy()
    # Offline: the same inputs through the core, switching models at the first sample that differs.
    ss_old = model_statespace(cushions.get(old).parameters(), "ground", "acceleration")
    ss_new = model_statespace(cushions.get(new).parameters(), "ground", "acceleration")
    row = ss_old.output_index("acceleration", "seat")
    stamps = 1_000_000_000 + DT_NS * np.arange(u.size)
    y_old = StreamingIntegrator(ss_old).step_block(int(stamps[0]), DT_NS, u)[:, row]
    scale = np.abs(y_old).max()
    differs = np.flatnonzero(np.abs(seat - y_old) > 1e-9 * scale)
    assert differs.size, "the switch never took effect"
    i = int(differs[0])
    # The request went out after sample 2000 was published; the node, some samples behind the publisher,
    # applies it between the two samples it is processing then (never before the request; how many samples
    # later depends on the machine's load, so only that it left the second needed for the ratio below).
    assert int(4 * FS) - 400 <= i <= u.size - int(2 * FS)
    integrator = StreamingIntegrator(ss_old)
    head = integrator.step_block(int(stamps[0]), DT_NS, u[:i])[:, row]
    integrator.set_model(ss_new)
    tail = integrator.step_block(int(stamps[i]), DT_NS, u[i:])[:, row]
    np.testing.assert_allclose(seat, np.concatenate([head, tail]), rtol=0, atol=1e-9 * scale)
    # A restart from rest would have been visibly different: the test can tell.
    restarted = StreamingIntegrator(ss_new).step_block(int(stamps[i]), DT_NS, u[i:])[:, row]
    assert np.abs(restarted[:100] - tail[:100]).max() > 0.05 * scale
    # And within a second of the switch the ratio is the new cushion's.
    window = slice(i + int(FS), None)
    ratio = amplitudes(seat[window], t[window], [3.7])[0] / amplitudes(frame[window], t[window], [3.7])[0]
    assert ratio == pytest.approx(seat_transmissibility(cushions.get(new).parameters(), [3.7])[0], rel=0.01)


def test_refused_values_leave_the_model_unchanged(rclpy_context):
    with node_process(*NODE_ARGS, "-p", "input.type:=accel", "-p", "cushion.preset:=meridian_wave") as proc:
        node = rclpy.create_node("probe_refusals")
        client = AsyncParameterClient(node, "wc_vibration")
        models = []
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model", models.append, latched)
        try:
            assert client.wait_for_services(timeout_sec=20.0)
            assert spin_until(node, lambda: len(models) == 1, 20, proc)
            cases = [
                ([Parameter("cushion.preset", value="gel")], "unknown cushion 'gel'; valid: jay_j2_deep_contour"),
                ([Parameter("cushion.damping", value=-5.0)], "range"),
                ([Parameter("cushion.stiffness", value=5e8)], "range"),
                ([Parameter("model.k75", value=0.0)], "range"),
                ([Parameter("cushion.library", value="/nonexistent/lib.yaml")],
                 "cushion library /nonexistent/lib.yaml: not found"),
            ]
            for parameters, reason in cases:
                result = answer(node, lambda: client.set_parameters_atomically(parameters), proc).result
                assert not result.successful
                assert reason in result.reason, result.reason
            values = answer(node, lambda: client.get_parameters(["cushion.preset", "cushion.damping",
                                                                  "cushion.stiffness", "model.k75"]), proc)
            got = [p.string_value or p.double_value for p in values.values]
            preset = cushions.get("meridian_wave")
            assert got == ["meridian_wave", preset.damping, preset.stiffness, 192000.0]
            # A numeric change is accepted and turns the preset into 'custom'; the model is republished.
            assert answer(node, lambda: client.set_parameters([Parameter("cushion.damping", value=600.0)]),
                          proc).results[0].successful
            assert spin_until(node, lambda: len(models) == 2, 10, proc)
            assert answer(node, lambda: client.get_parameters(["cushion.preset"]),
                          proc).values[0].string_value == "custom"
            f = np.asarray(models[1].data[: models[1].layout.dim[1].size])
            magnitude = np.asarray(models[1].data[models[1].layout.dim[1].size:])
            expected = seat_transmissibility(preset.parameters({"c4": 600.0}), f)
            np.testing.assert_allclose(magnitude, expected, rtol=1e-12)
            assert models[1].layout.dim[0].label == "frequency_hz,magnitude"
        finally:
            node.destroy_node()


def test_bad_samples_are_counted_and_the_node_survives(rclpy_context):
    """Over DDS: NaN and infinite values, stamps back or repeated, and Imu messages without linear acceleration are
    refused and counted by reason in /diagnostics, the node runs on and every good sample after them is
    integrated."""
    with node_process(*NODE_ARGS, "-p", "input.type:=imu") as proc:
        probe = Probe("imu")
        diagnostics = []
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
        try:
            probe.connect(proc)
            good = np.sin(np.arange(200) / 10.0)
            probe.stream(proc, good)
            t_last = 1_000_000_000 + 199 * DT_NS
            bad = [make_msg("imu", t_last + DT_NS, float("nan")), make_msg("imu", t_last + DT_NS, float("inf")),
                   make_msg("imu", t_last - DT_NS, 0.1), make_msg("imu", t_last, 0.1)]
            no_data = make_msg("imu", t_last + DT_NS, 0.1)
            no_data.linear_acceleration_covariance[0] = -1.0
            for msg in bad * 50 + [no_data] * 10:
                probe.pub.publish(msg)
            probe.stream(proc, good, t0_ns=t_last + DT_NS)

            def counted() -> bool:
                if not diagnostics:
                    return False
                values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
                return values.get("samples_processed") == "400"

            assert spin_until(probe.node, counted, 10, proc)
            values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
        finally:
            probe.destroy()
        assert proc.poll() is None
    assert values["rejected_non_finite"] == "100"
    assert values["rejected_stamp_not_increasing"] == "100"
    assert values["rejected_no_linear_acceleration"] == "10"
    assert values["samples_rejected"] == "210"
    assert values["cushion"] == cushions.default_preset()


def test_transmissibility_estimate_converges(rclpy_context):
    """accel_array input of band-limited noise: the node's ~/transmissibility/estimate matches the model's T_seat
    within 5 % on the coherent bins."""
    cushion = "roho_low_profile"
    rng = np.random.default_rng(4)
    import scipy.signal

    u = scipy.signal.lfilter(*scipy.signal.butter(4, 40.0, fs=FS), rng.standard_normal(int(40 * FS)))
    args = (*NODE_ARGS, "-p", "input.type:=accel_array", "-p", f"input.sample_rate_hz:={FS}",
            "-p", f"cushion.preset:={cushion}", "-p", "transmissibility.period_s:=0.5")
    with node_process(*args) as proc:
        probe = Probe("accel_array")
        estimates = []
        probe.node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/estimate",
                                       estimates.append, 10)
        try:
            probe.connect(proc)
            probe.stream(proc, u, block=500)
            count = len(estimates)
            assert spin_until(probe.node, lambda: len(estimates) > count + 1, 10, proc)
            msg = estimates[-1]
        finally:
            probe.destroy()
    assert msg.layout.dim[0].label == "frequency_hz,magnitude,coherence"
    f, magnitude, coherence = np.asarray(msg.data).reshape(3, -1)
    good = (coherence > 0.9) & (f > 0.5)
    assert good.sum() >= 40
    np.testing.assert_allclose(magnitude[good], seat_transmissibility(cushions.get(cushion).parameters(), f[good]),
                               rtol=0.05)


def test_live_exposure_matches_the_offline_figures(rclpy_context):
    """~/exposure/seat against ISO 2631-1 figures computed here from the seat outputs the node published;
    per-cushion figures across a switch, no band or zone for a 6 s record (the 60 s rule), ~/reset_exposure."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from std_srvs.srv import Trigger

    from wc_vibration.core import exposure, weighting

    old, new = "roho_high_profile", "comfort_mate_foam"
    t = np.arange(int(6 * FS)) / FS
    u = np.sin(2 * np.pi * 4.0 * t) + 0.5 * np.random.default_rng(2).standard_normal(t.size)
    with node_process(*NODE_ARGS, "-p", "input.type:=accel", "-p", f"cushion.preset:={old}") as proc:
        probe = Probe("accel", segments=("seat",))
        client = AsyncParameterClient(probe.node, "wc_vibration")
        reset = probe.node.create_client(Trigger, "/wc_vibration/reset_exposure")
        latest = {}
        probe.node.create_subscription(DiagnosticArray, "/wc_vibration/exposure/seat",
                                       lambda m: latest.update(m=m.status[0], v={kv.key: kv.value for kv in m.status[0].values}), 10)
        try:
            assert client.wait_for_services(timeout_sec=20.0) and reset.wait_for_service(timeout_sec=20.0)
            probe.connect(proc)
            switched = {}

            def switch(k: int) -> None:
                if k == int(3 * FS):
                    switched["future"] = client.set_parameters([Parameter("cushion.preset", value=new)])

            probe.stream(proc, u, on_sample=switch)
            # at 500 Hz the node weights exactly (an FIR of the analog response): figures lag 2 s
            lag = int(2 * FS)
            assert spin_until(probe.node, lambda: latest.get("v", {}).get("samples") == str(u.size - lag), 5, proc)
            v = latest["v"]
            assert v["weighting_method"].startswith("exact")
            seat = probe.series("seat")
            offline = exposure.metrics(weighting.apply_exact("wk", seat, FS)[:u.size - lag], FS, "wk", 8.0)
            for key, expected in (("a_w [m*s^-2]", offline.a_w), ("vdv [m*s^-1.75]", offline.vdv),
                                  ("mtvv [m*s^-2]", offline.mtvv), ("crest_factor", offline.crest_factor)):
                assert float(v[key]) == pytest.approx(expected, rel=2e-3), key
            assert offline.comfort is None and offline.health_zone is None  # 4 s of figures: under a minute
            assert v["comfort"] == v["health_zone"] == "none" and v["a8 [m*s^-2]"] == "nan"
            assert "shorter than the 60 s" in v["assessment_note"] and latest["m"].level == DiagnosticStatus.OK
            # per cushion: the two parts make up the whole (a_w^2 weighted by duration)
            a_old, a_new = float(v[f"a_w [m*s^-2] {old}"]), float(v[f"a_w [m*s^-2] {new}"])
            d_old, d_new = float(v[f"duration_s {old}"]), float(v[f"duration_s {new}"])
            assert d_old + d_new == pytest.approx((u.size - lag) / FS, abs=1e-6)
            assert 2.0 < d_old < 3.5  # the request left at 3 s, between samples; topics and services are not ordered
            assert (a_old ** 2 * d_old + a_new ** 2 * d_new) / (d_old + d_new) == pytest.approx(offline.a_w ** 2,
                                                                                                  rel=5e-3)
            assert call(probe.node, reset, Trigger.Request(), proc).success
            latest.clear()
            assert spin_until(probe.node, lambda: "m" in latest, 5, proc)
            assert latest["m"].message == "no samples yet"
        finally:
            probe.destroy()


def test_the_live_exposure_assesses_from_a_minute_on_and_only_at_the_seat(rclpy_context):
    """The 60 s rule live, as every command applies it (the span to within a sample): 59.9 s of a 100 Hz seat
    get figures but no band or zone; 60.0 s get them, equal to the offline rule's, and daily_hours moves a8 as
    a_w sqrt(T/8). The pelvis and the head, no supports of the body, never get a band, a zone or a WARN. The
    occupant's zone is no fault of the device: /diagnostics stays OK through the ride, with the hint that a
    100 Hz stream stops at 40 Hz of the weighting's 0.5-80 Hz."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from wc_vibration.core import exposure

    fs = 100.0
    t = np.arange(6000) / fs
    u = 3.0 * np.sin(2 * np.pi * 4.0 * t)
    latest: dict = {}
    with node_process(*NODE_ARGS, "-p", "input.type:=accel", "-p", "cushion.preset:=roho_high_profile",
                      "-p", "exposure.daily_hours:=8.0") as proc:
        probe = Probe("accel", segments=("seat",))
        client = AsyncParameterClient(probe.node, "wc_vibration")
        health: list = []
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", lambda a: health.extend(a.status), 10)
        for segment in ("seat", "lower_torso", "head_neck"):
            probe.node.create_subscription(DiagnosticArray, f"/wc_vibration/exposure/{segment}", lambda m, s=segment:
                                           latest.update({s: (m.status[0], {kv.key: kv.value for kv in m.status[0].values})}), 10)

        def samples(segment: str) -> str:
            return latest.get(segment, (None, {}))[1].get("samples", "")

        try:
            assert client.wait_for_services(timeout_sec=20.0)
            probe.connect(proc)
            probe.stream(proc, u[:5990], dt_ns=10_000_000)
            # idle for the exact weighting's 2 s: the record ends and every sample is counted
            assert spin_until(probe.node, lambda: all(samples(s) == "5990" for s in latest) and len(latest) == 3,
                              20, proc), latest
            m, v = latest["seat"]
            assert v["health_zone"] == "none" and "a record of 59.9 s is shorter" in v["assessment_note"]
            assert not exposure.assessable(5990 / fs, fs) and exposure.assessable(5999 / fs, fs)
            probe.stream(proc, u[5990:], t0_ns=1_000_000_000 + 5990 * 10_000_000, dt_ns=10_000_000)
            assert spin_until(probe.node, lambda: all(samples(s) == "6000" for s in latest), 20, proc), latest
            m, v = latest["seat"]
            a_w, vdv = float(v["a_w [m*s^-2]"]), float(v["vdv [m*s^-1.75]"])
            zone = exposure.health_zone(a_w, vdv, 60.0, 8.0)
            assert v["health_zone"] == zone["zone"] == "above caution zone" and m.level == DiagnosticStatus.WARN
            assert v["comfort"] == exposure.comfort_band(a_w) and v["assessment_note"] == "none"
            for segment in ("lower_torso", "head_neck"):
                m, v = latest[segment]
                assert m.level == DiagnosticStatus.OK and v["health_zone"] == v["comfort"] == "none", segment
                assert "supports" in v["assessment_note"] and float(v["a_w [m*s^-2]"]) > 0
            assert answer(probe.node, lambda: client.set_parameters([Parameter("exposure.daily_hours", value=2.0)]),
                          proc).results[0].successful
            latest.clear()
            assert spin_until(probe.node, lambda: "seat" in latest, 5, proc)
            assert float(latest["seat"][1]["a8 [m*s^-2]"]) == pytest.approx(a_w * 0.5, rel=1e-3)
            assert len(health) > 5 and {s.name for s in health} == {"wc_vibration: model"}
            # OK while the stream ran (no rejection, no jump); the idle pauses between the two parts read stale
            running = [s for s in health if "input stale" not in s.message]
            assert running and all(s.level == DiagnosticStatus.OK for s in running), running[-1]
            hint = {kv.key: kv.value for kv in health[-1].values}["hint"]
            assert hint.startswith("input: 100 Hz keeps content to ~40 Hz of the weighting's 0.5-80 Hz band"), hint
        finally:
            probe.destroy()


def test_a_receipt_stamped_imu_with_jitter_builds_one_record(rclpy_context):
    """A 200 Hz IMU stamped on receipt, each stamp off by up to +-0.5 ms (most USB and serial drivers): 30 s of
    it make one exposure record of 30 s with no rate change (it used to restart every few seconds)."""
    rng = np.random.default_rng(11)
    n = 6000
    jitter = rng.integers(-500_000, 500_001, n)
    u = np.sin(2 * np.pi * 4.0 * np.arange(n) / 200.0)

    def receipt_stamped(kind: str, t_ns: int, value: float):
        k = int(round((t_ns - 1_000_000_000) / 5_000_000))
        return make_msg(kind, t_ns + int(jitter[k]), value)

    latest: dict = {}
    with node_process(*NODE_ARGS, "-p", "input.type:=imu") as proc:
        probe = Probe("imu", segments=("seat",))
        probe.node.create_subscription(DiagnosticArray, "/wc_vibration/exposure/seat",
                                       lambda m: latest.update(v={kv.key: kv.value for kv in m.status[0].values}), 10)
        try:
            probe.connect(proc)
            probe.stream(proc, u, dt_ns=5_000_000, make=receipt_stamped)
            assert spin_until(probe.node, lambda: latest.get("v", {}).get("samples") == str(n), 20, proc), latest
            v = latest["v"]
        finally:
            probe.destroy()
    assert v["rate_changes"] == "0" and v["last_rate_change"] == "none"
    assert float(v["duration_s"]) == pytest.approx(30.0, abs=0.1)
    assert float(v["sample_rate_hz"]) == pytest.approx(200.0, rel=2e-3)


def test_exposure_restarts_on_a_switch_only_when_asked(rclpy_context):
    """With exposure.reset_on_switch, a cushion switch restarts the live exposure: only the new cushion's figures
    remain, about the samples after the switch (the record's last 2 s counted once the input stops)."""
    old, new = "roho_high_profile", "jay_j2_deep_contour"
    t = np.arange(int(6 * FS)) / FS
    u = np.sin(2 * np.pi * 4.0 * t)
    args = (*NODE_ARGS, "-p", "input.type:=accel", "-p", f"cushion.preset:={old}",
            "-p", "exposure.reset_on_switch:=true")
    with node_process(*args) as proc:
        probe = Probe("accel", segments=("seat",))
        client = AsyncParameterClient(probe.node, "wc_vibration")
        latest = {}
        probe.node.create_subscription(DiagnosticArray, "/wc_vibration/exposure/seat",
                                       lambda m: latest.update(v={kv.key: kv.value for kv in m.status[0].values}), 10)
        try:
            assert client.wait_for_services(timeout_sec=20.0)
            probe.connect(proc)
            futures = []
            probe.stream(proc, u, on_sample=lambda k: futures.append(client.set_parameters(
                [Parameter("cushion.preset", value=new)])) if k == int(3 * FS) else None)
            assert spin_until(probe.node, lambda: futures[0].done(), 10, proc)
            assert futures[0].result().results[0].successful
            # the input has stopped: within the weighting's 2 s lag plus a 1 Hz report the record is ended
            assert spin_until(probe.node, lambda: int(latest.get("v", {}).get("samples", 0)) > int(2 * FS), 30.0,
                              proc), latest  # a bound for a hung node, not a timing goal: a busy machine waits
            v = latest["v"]
        finally:
            probe.destroy()
    assert [k for k in v if k.startswith("a_w [m*s^-2] ")] == [f"a_w [m*s^-2] {new}"]
    # only what came after the switch (~3 s of the 6 s): the input then stopped for longer than the exact
    # weighting lags (2 s), so the record was ended and its last 2 s counted too
    assert int(2 * FS) < int(v["samples"]) <= int(3.5 * FS)


def test_a_tri_axial_imu_stream_gets_per_axis_figures_equal_to_offline(rclpy_context):
    """A tilted IMU with its orientation, input.axis gravity: ~/exposure/measured_input reports x, y, z (Wd, Wd,
    Wk), a_v and total VDV as the offline three-axis figures of the same samples; the seat base gets no zone."""
    from scipy.spatial.transform import Rotation

    from wc_vibration.core import gravity, triaxial
    from wc_vibration.offline.course_files import rotation

    r = rotation((15.0, -10.0, 30.0))
    qx, qy, qz, qw = Rotation.from_matrix(r).as_quat()  # sensor -> chair
    t = np.arange(int(24 * FS)) / FS
    rng = np.random.default_rng(4)
    chair = np.column_stack([0.9 * np.sin(2 * np.pi * 1.5 * t), 0.3 * np.sin(2 * np.pi * 2.5 * t),
                             G + np.sin(2 * np.pi * 5.0 * t)]) + 0.05 * rng.standard_normal((t.size, 3))
    sensor = chair @ r

    def tilted(kind: str, t_ns: int, k: float) -> Imu:
        msg = Imu()
        msg.header.stamp = stamp(t_ns)
        msg.header.frame_id = "imu_link"
        row = sensor[int(k)]
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = map(float, row)
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = map(float, (qx, qy, qz, qw))
        return msg

    latest = {}
    with node_process(*NODE_ARGS, "-p", "input.type:=imu", "-p", "input.axis:=gravity") as proc:
        probe = Probe("imu")
        probe.node.create_subscription(DiagnosticArray, "/wc_vibration/exposure/measured_input",
                                       lambda m: latest.update(m=m.status[0], v={kv.key: kv.value for kv in m.status[0].values}), 10)
        frames: set[str] = set()
        probe.node.create_subscription(AccelStamped, "/wc_vibration/accel/seat",
                                       lambda m: frames.add(m.header.frame_id), RELIABLE)
        try:
            probe.connect(proc)
            probe.stream(proc, np.arange(t.size, dtype=float), make=tilted)
            # the input stops: once idle for the weighting's 2 s lag, the record ends and every sample counts
            assert spin_until(probe.node, lambda: latest.get("v", {}).get("duration_s") == f"{t.size / FS:.1f}", 15,
                              proc), latest.get("v")
            v, message = latest["v"], latest["m"].message
        finally:
            probe.destroy()
    axes, _ = gravity.align(sensor, FS, up=gravity.up_from_quaternions(np.tile([qx, qy, qz, qw], (t.size, 1))))
    offline = triaxial.exposure(axes, FS, "seat", 8.0, at_support=False)
    for axis in "xyz":
        assert v[f"weighting_{axis}"] == offline["axes"][axis]["weighting"]
        for key, unit in (("a_w", "m*s^-2"), ("vdv", "m*s^-1.75"), ("mtvv", "m*s^-2")):  # no '/' in a key
            assert float(v[f"{key}_{axis} [{unit}]"]) == pytest.approx(offline["axes"][axis][key], rel=0.01), (key, axis)
    assert float(v["a_v [m*s^-2]"]) == pytest.approx(offline["vector_sum"]["a_v"], rel=0.01)
    assert float(v["vdv_total [m*s^-1.75]"]) == pytest.approx(offline["vector_sum"]["vdv"], rel=0.01)
    # the frame IMU measures the seat base: weighted as the seat for SEAT %, no support of the body
    assert "health" not in offline and "health_zone" not in v and "health guidance on axis" not in message
    assert v["position"] == "seat base" and "supports" in v["assessment_note"] and "seat base" in message
    assert frames == {"imu_link_gravity"}  # z along gravity: the gravity-aligned frame, not the tilted sensor's


def test_two_chairs_on_one_graph_publish_statuses_that_do_not_collide(rclpy_context):
    """`-r __ns:=/chair1` and `/chair2`: every status (the model's on /diagnostics, the exposure's on
    ``~/exposure/*``) is named by the node's fully qualified name and has a hardware_id of its own, so an
    aggregator keeps the chairs apart; /diagnostics carries the node's health alone."""
    seen: dict[str, set] = {}

    def collect(array: DiagnosticArray) -> None:
        for status in array.status:
            seen.setdefault(status.name, set()).add(status.hardware_id)

    args = ("-p", "input.type:=accel", "-p", "diagnostics.use_fqn:=true")  # as the launch file sets it with a namespace
    with node_process(*args, "-r", "__ns:=/chair1") as one, node_process(*args, "-r", "__ns:=/chair2") as two:
        node = rclpy.create_node("probe_two_chairs")
        node.create_subscription(DiagnosticArray, "/diagnostics", collect, 50)
        for chair in ("chair1", "chair2"):
            for segment in ("seat", "lower_torso", "head_neck"):
                node.create_subscription(DiagnosticArray, f"/{chair}/wc_vibration/exposure/{segment}", collect, 10)
        on_diagnostics: set = set()
        node.create_subscription(DiagnosticArray, "/diagnostics",
                                 lambda a: on_diagnostics.update(s.name for s in a.status), 50)
        try:
            wanted = {f"/{chair}/wc_vibration: {what}" for chair in ("chair1", "chair2")
                      for what in ("model", "exposure seat", "exposure lower_torso", "exposure head_neck")}
            assert spin_until(node, lambda: wanted <= set(seen), 30, one), sorted(seen)
            assert two.poll() is None
            models = {"/chair1/wc_vibration: model", "/chair2/wc_vibration: model"}
            assert spin_until(node, lambda: models <= on_diagnostics, 10, one) and on_diagnostics == models
        finally:
            node.destroy_node()
    hardware = [hw for name in wanted for hw in seen[name]]
    assert len(hardware) == len(set(hardware)) == len(wanted)  # one id each, none shared between the chairs
    assert "/chair1/wc_vibration/seat" in hardware and "/chair2/wc_vibration/seat" in hardware
