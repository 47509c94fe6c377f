"""Physical constants and unit factors the package shares: one home, imported wherever a number is needed."""

from __future__ import annotations

#: Standard gravity [m/s^2] (ISO 80000-3; the "g" of accelerometers and of the apps' exports).
G = 9.80665
#: Nanoseconds per second: stamps are integer nanoseconds throughout (builtin_interfaces/Time).
NS_PER_S = 1_000_000_000
#: Acceleration units a recording may be in, and the factor of each to m/s^2.
ACCEL_SCALE = {"m/s2": 1.0, "g": G, "mg": 1e-3 * G}
