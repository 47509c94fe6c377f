"""Wheelchair-Road-Course-like base excitation: random roughness (ISO 8608) plus obstacles.

A course (YAML, see ``config/course.yaml``) is an ordered list of segments travelled at a constant speed.
Every segment lies on a surface whose roughness is an ISO 8608 class (or a displacement PSD level
``gd_n0``); a segment may also carry an obstacle. The profile is

    z(x) = a(x) r(x) + sum_j h_j S((x - x_j) / L_j)

- ``r(x)`` is one random-phase realisation of ``Gd(n) = Gd(n0) (n/n0)^-2`` (n0 = 0.1 cycle/m) for a
  reference level, synthesised by inverse FFT over the whole course and extended past ISO 8608's 2.83
  cycle/m to the band of the course; it is low-passed by the wheel's enveloping, ``|sinc(n L_c)|`` (the
  contact averages the texture over ``contact_length_m``: a wheel does not follow millimetre texture).
  ``a(x)`` scales it to each segment's level, with smooth (cycloidal) transitions between levels.
- Obstacles are sums of cycloidal steps ``S(t) = t - sin(2 pi t) / (2 pi)`` for 0 <= t <= 1 (0 before,
  1 after): zero slope and curvature at both ends, so displacement, velocity and acceleration are all
  continuous. A step of height h is taken over the wheel's contact span with an edge, ``sqrt(h (2R - h))``
  (field notes: a 5-in caster on a 50 mm curb spans ~62 mm, ~62 ms at 1 m/s).

With x = v t: velocity ``v dz/dx`` and acceleration ``v^2 d2z/dx2``, all three evaluated analytically (the
roughness by spectral differentiation of the same FFT), so they are consistent to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import fields
from .config import config_dir, read_yaml
from .errors import ConfigError
from .units import G

N0 = 0.1  # cycle/m, ISO 8608 reference spatial frequency
# ISO 8608 geometric-mean displacement PSD Gd(n0) per class [m^3] (A 16e-6 ... H 16384e-6); field notes.
ISO8608_GD_N0 = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}
OBSTACLES = ("threshold", "slats", "bars", "pavers", "curb_drop", "curb_up", "ramp")


@dataclass(frozen=True)
class Segment:
    """One course segment: ``length_m`` of a surface, optionally with an obstacle (its keys in ``spec``)."""

    name: str
    length_m: float
    gd_n0: float
    obstacle: str | None = None
    spec: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Course:
    """A course: segments, speed [m/s], sampling rate [Hz], seed, wheel radius and contact length [m]."""

    name: str
    segments: tuple[Segment, ...]
    speed_m_s: float = 1.0
    rate_hz: float = 1000.0
    seed: int = 0
    wheel_radius_m: float = 0.0635
    contact_length_m: float = 0.05
    band_cycles_per_m: tuple[float, float] = (0.05, 60.0)
    source: str = ""

    @property
    def length_m(self) -> float:
        return float(sum(s.length_m for s in self.segments))

    @property
    def duration_s(self) -> float:
        return self.length_m / self.speed_m_s

    def with_options(self, speed_m_s: float | None = None, rate_hz: float | None = None,
                     seed: int | None = None) -> "Course":
        """A copy with other speed / rate / seed (validated)."""
        values = dict(self.__dict__)
        for key, value in (("speed_m_s", speed_m_s), ("rate_hz", rate_hz), ("seed", seed)):
            if value is not None:
                values[key] = value
        return _validated(Course(**values))


@dataclass(frozen=True)
class Profile:
    """Sampled base excitation: time [s], displacement [m], velocity [m/s], acceleration [m/s^2], all (N,);
    ``segment_starts`` maps each segment name (in order) to its start time [s]."""

    t: np.ndarray
    z: np.ndarray
    v: np.ndarray
    a: np.ndarray
    segment_starts: list[tuple[str, float]]
    course: Course


def _number(raw: dict, key: str, where: str, default: Any = None, low: float = 0.0, high: float = np.inf,
            strict_low: bool = True) -> float:
    """``raw[key]`` (or ``default``) checked by :func:`fields.number`; a missing key without a default is
    refused."""
    value = raw.get(key, default)
    if value is None:
        raise ConfigError(f"{where}: '{key}' is required")
    return fields.number(value, f"{where}: '{key}'", low=low, high=high, low_open=strict_low)


def _level(raw: dict, where: str, default: float) -> float:
    if "gd_n0" in raw:
        return _number(raw, "gd_n0", where, high=1.0)
    if "surface" in raw:
        cls = str(raw["surface"]).upper()
        if cls not in ISO8608_GD_N0:
            raise ConfigError(f"{where}: surface {raw['surface']!r} is not an ISO 8608 class; valid: "
                              f"{', '.join(ISO8608_GD_N0)} (or give gd_n0 in m^3)")
        return ISO8608_GD_N0[cls]
    return default


def parse_course(raw: dict, source: str = "") -> Course:
    """A :class:`Course` from the mapping of a course file; ConfigError naming the offending entry."""
    if not isinstance(raw, dict) or "segments" not in raw:
        raise ConfigError(f"{source or 'course'}: expected a mapping with 'segments'")
    head = raw.get("course", {}) or {}
    where = f"{source or 'course'}"
    base = _level(head, where, ISO8608_GD_N0["A"]) if ("surface" in head or "gd_n0" in head) \
        else ISO8608_GD_N0["A"]
    segments = []
    for i, item in enumerate(raw["segments"] or []):
        w = f"{where}: segment {i + 1}"
        fields.mapping(item, w)
        name = str(item.get("name", f"segment_{i + 1}"))
        w = f"{where}: segment {i + 1} ({name})"
        obstacle = item.get("obstacle")
        if obstacle is not None:
            obstacle = fields.choice(obstacle, OBSTACLES, w, label="obstacle")
        spec = {k: v for k, v in item.items() if k not in ("name", "length_m", "surface", "gd_n0", "obstacle")}
        segments.append(Segment(name, _number(item, "length_m", w, high=1e5), _level(item, w, base), obstacle,
                                spec))
    if not segments:
        raise ConfigError(f"{where}: the course has no segments")
    band = head.get("band_cycles_per_m", (0.05, 60.0))
    course = Course(
        name=str(head.get("name", Path(source).stem if source else "course")),
        segments=tuple(segments),
        speed_m_s=_number(head, "speed_m_s", where, 1.0, high=10.0),
        rate_hz=_number(head, "rate_hz", where, 1000.0, high=100000.0),
        seed=int(head.get("seed", 0)),
        wheel_radius_m=_number(head, "wheel_radius_m", where, 0.0635, high=1.0),
        contact_length_m=_number(head, "contact_length_m", where, 0.05, low=0.0, high=1.0, strict_low=False),
        band_cycles_per_m=(float(band[0]), float(band[1])),
        source=source,
    )
    return _validated(course)


def _validated(course: Course) -> Course:
    where = course.source or course.name
    for key, high in (("speed_m_s", 10.0), ("rate_hz", 1e5)):
        fields.number(getattr(course, key), f"{where}: '{key}'", low=0.0, high=high)
    lo, hi = course.band_cycles_per_m
    if not 0 < lo < hi:
        raise ConfigError(f"{where}: band_cycles_per_m {course.band_cycles_per_m} must be 0 < low < high")
    if course.duration_s * course.rate_hz > 5e7:
        raise ConfigError(f"{where}: {course.duration_s * course.rate_hz:.3g} samples is more than 5e7")
    return course


def default_course_path() -> Path:
    return config_dir() / "course.yaml"


def load_course(path: str | Path | None = None) -> Course:
    """Load a course file (the shipped default when ``path`` is None)."""
    path = Path(path) if path is not None else default_course_path()
    return parse_course(read_yaml(path), str(path))


# -- shapes ----------------------------------------------------------------------------------------------
def _step(x: np.ndarray, x0: float, length: float, height: float, out: tuple[np.ndarray, ...]) -> None:
    """Add a cycloidal step (height, slope, curvature) to ``out = (z, dz, d2z)`` in place."""
    z, dz, d2z = out
    if length <= 0:
        z[x >= x0] += height
        return
    lo, hi = np.searchsorted(x, [x0, x0 + length])
    t = (x[lo:hi] - x0) / length
    z[lo:hi] += height * (t - np.sin(2 * np.pi * t) / (2 * np.pi))
    dz[lo:hi] += height / length * (1 - np.cos(2 * np.pi * t))
    d2z[lo:hi] += height / length ** 2 * 2 * np.pi * np.sin(2 * np.pi * t)
    z[hi:] += height


def _drop(x: np.ndarray, x0: float, depth: float, speed: float, landing: float, out: tuple[np.ndarray, ...],
          g: float = G) -> None:
    """Add a drop of ``depth`` at ``x0`` as the wheel rides it: ballistic, then landing (in place).

    A wheel cannot follow the ground down faster than gravity: past the edge it falls at -g (a 5-in caster
    at 1 m/s leaves the edge at once, since v^2/R > g), then lands, its downward velocity taken out over
    ``landing`` metres (the tyre's contact length) by a raised-cosine deceleration. The fall height h_f
    is chosen so that fall plus landing descend exactly ``depth``: ``h_f + s landing / 2 = depth`` with
    the landing slope ``s = sqrt(2 g h_f) / v``.
    """
    z, dz, d2z = out
    b = landing * np.sqrt(2 * g) / (2 * speed)
    fall_h = ((-b + np.sqrt(b * b + 4 * depth)) / 2) ** 2
    curv = g / speed ** 2  # d2z/dx2 during the fall
    fall_len = np.sqrt(2 * fall_h / curv)
    slope = curv * fall_len  # = sqrt(2 g h_f) / v
    x1 = x0 + fall_len
    lo, mid, hi = np.searchsorted(x, [x0, x1, x1 + landing])
    xi = x[lo:mid] - x0
    z[lo:mid] -= curv * xi ** 2 / 2
    dz[lo:mid] -= curv * xi
    d2z[lo:mid] -= curv
    tau = (x[mid:hi] - x1) / landing
    # slope -s rising to 0: ds = s (tau - sin(2 pi tau)/(2 pi)); its integral from x1
    z[mid:hi] -= fall_h + slope * (x[mid:hi] - x1) - slope * landing * (tau ** 2 / 2 + (np.cos(2 * np.pi * tau) - 1)
                                                                        / (4 * np.pi ** 2))
    dz[mid:hi] -= slope * (1 - (tau - np.sin(2 * np.pi * tau) / (2 * np.pi)))
    d2z[mid:hi] += slope / landing * (1 - np.cos(2 * np.pi * tau))
    z[hi:] -= depth


def _is_drop(length: float, height: float, speed: float, g: float = G) -> bool:
    """Whether a cycloidal step down would need more than g of downward acceleration (peak 2 pi h v^2 / L^2)."""
    return height < 0 and (length <= 0 or 2 * np.pi * -height * speed ** 2 / length ** 2 > g)


MIN_SPAN_M = 0.01  # even a tiny edge is spread over >= 10 mm by the tyre's own deflection


def _wheel_span(height: float, radius: float) -> float:
    """Horizontal span over which a wheel of ``radius`` climbs or drops an edge of ``height``
    (at least :data:`MIN_SPAN_M`)."""
    h = min(abs(height), radius)
    return max(float(np.sqrt(h * (2 * radius - h))), MIN_SPAN_M)


def _obstacle_steps(seg: Segment, x0: float, course: Course, rng: np.random.Generator,
                    where: str) -> list[tuple[float, float, float]]:
    """(position, length, height) of the cycloidal steps of one obstacle segment."""
    spec, r = seg.spec, course.wheel_radius_m
    shortest = 4 * course.speed_m_s / course.rate_hz

    def _span(height: float, radius: float) -> float:
        return max(_wheel_span(height, radius), shortest)

    start = x0 + _number(spec, "offset_m", where, 1.0, low=0.0, strict_low=False, high=seg.length_m)
    steps: list[tuple[float, float, float]] = []

    def bump(at: float, height: float, top: float) -> float:
        span = _span(height, r)
        steps.append((at, span, height))
        steps.append((at + span + top, span, -height))
        return at + 2 * span + top

    kind = seg.obstacle
    if kind == "threshold":  # door threshold: ~20 mm up and down (field notes)
        bump(start, _number(spec, "height_m", where, 0.02, high=0.2), _number(spec, "top_m", where, 0.05,
                                                                                  low=0.0, strict_low=False))
    elif kind in ("slats", "bars"):  # ISO 7176-8 drum slats 12.7 mm; rumble-strip bars
        height = _number(spec, "height_m", where, 0.0127 if kind == "slats" else 0.01, high=0.2)
        pitch = _number(spec, "pitch_m", where, 0.6 if kind == "slats" else 0.3, high=100.0)
        top = _number(spec, "top_m", where, 0.0 if kind == "slats" else 0.05, low=0.0, strict_low=False)
        count = int(_number(spec, "count", where, 6 if kind == "slats" else 10, high=10000))
        for k in range(count):
            bump(start + k * pitch, height, top)
    elif kind == "pavers":  # paver lips: adjacent pavers offset by up to lip_m (joints 3-5 mm, field notes)
        lip = _number(spec, "lip_m", where, 0.003, high=0.05)
        pitch = _number(spec, "pitch_m", where, 0.2, high=10.0)
        level, at = 0.0, start
        while at + pitch < x0 + seg.length_m - 0.5:
            new = float(rng.uniform(-lip / 2, lip / 2))
            if new != level:
                steps.append((at, _span(new - level, r), new - level))
            level, at = new, at + pitch
        if level:
            steps.append((at, _span(level, r), -level))
    elif kind in ("curb_drop", "curb_up"):  # curb 50 / 100 mm (field notes)
        height = _number(spec, "height_m", where, 0.05, high=0.3)
        steps.append((start, _span(height, r), -height if kind == "curb_drop" else height))
    elif kind == "ramp":  # ramp of rise over run (1:12 is the accessible maximum)
        rise = _number(spec, "rise_m", where, 0.1, low=-10.0, strict_low=False, high=10.0)
        run = _number(spec, "run_m", where, 1.2, high=1000.0)
        steps.append((start, run, rise))
    end = max((p + length for p, length, _ in steps), default=start)
    if end > x0 + seg.length_m:
        raise ConfigError(f"{where}: the obstacle ends at {end - x0:.3f} m, beyond the segment's "
                          f"length_m {seg.length_m:g}")
    return steps


def _roughness(x: np.ndarray, course: Course, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Unit-level (Gd(n0) = 1 m^3) enveloped roughness and its two x-derivatives on the grid ``x``."""
    n = x.size
    dx = x[1] - x[0]
    big = 1 << int(np.ceil(np.log2(max(n, 2))))
    nf = np.fft.rfftfreq(big, dx)  # cycle/m
    lo, hi = course.band_cycles_per_m
    keep = (nf >= lo) & (nf <= hi)
    dn = 1.0 / (big * dx)
    amp = np.zeros_like(nf)
    amp[keep] = np.sqrt(2.0 * (nf[keep] / N0) ** -2 * dn)  # Gd(n0) = 1: scaled per segment later
    amp *= np.abs(np.sinc(nf * course.contact_length_m))  # wheel enveloping
    phase = rng.uniform(0, 2 * np.pi, nf.size)
    spectrum = amp * np.exp(1j * phase) * big / 2  # irfft of this gives sum of amp cos(2 pi n x + phase)
    w = 2j * np.pi * nf
    r = np.fft.irfft(spectrum, big)[:n]
    dr = np.fft.irfft(spectrum * w, big)[:n]
    d2r = np.fft.irfft(spectrum * w * w, big)[:n]
    return r, dr, d2r


def generate(course: Course) -> Profile:
    """Sample ``course`` at its rate and speed; deterministic for its seed.

    At low rates an edge is spread over at least 4 samples (what an anti-aliased sensor would record),
    so that displacement, velocity and acceleration stay consistent at the samples.
    """
    rng = np.random.default_rng(course.seed)
    n = int(round(course.duration_s * course.rate_hz)) + 1
    t = np.arange(n) / course.rate_hz
    x = t * course.speed_m_s
    r, dr, d2r = _roughness(x, course, rng)
    # Level envelope a(x) = sqrt(Gd(n0)) per segment, blended over 0.5 m (cycloidal) at each change.
    a = np.zeros((3, n))
    starts, pos = [], 0.0
    steps: list[tuple[float, float, float]] = []
    previous = None
    for i, seg in enumerate(course.segments):
        starts.append((seg.name, pos / course.speed_m_s))
        level = float(np.sqrt(seg.gd_n0))
        if previous is None:
            a[0] += level
        elif level != previous:
            blend = min(0.5, seg.length_m / 2)
            _step(x, pos - blend / 2, blend, level - previous, (a[0], a[1], a[2]))
        previous = level
        if seg.obstacle:
            steps += _obstacle_steps(seg, pos, course, rng, f"{course.source or course.name}: segment {i + 1} "
                                                            f"({seg.name})")
        pos += seg.length_m
    z, dz, d2z = a[0] * r, a[1] * r + a[0] * dr, a[2] * r + 2 * a[1] * dr + a[0] * d2r
    v = course.speed_m_s
    landing = max(course.contact_length_m, MIN_SPAN_M, 4 * v / course.rate_hz)
    for p, length, height in steps:
        if _is_drop(length, height, v):
            _drop(x, p, -height, v, landing, (z, dz, d2z))
        else:
            _step(x, p, length, height, (z, dz, d2z))
    return Profile(t, z, v * dz, v * v * d2z, starts, course)
