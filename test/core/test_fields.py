"""The shared checks of the YAML readers (core/fields.py), and that each reader's refusal comes out through them
with the file and the place named."""

from __future__ import annotations

import math

import pytest

from wc_vibration.core import fields, occupants, profiles
from wc_vibration.core.errors import ConfigError


class Odd(ValueError):
    pass


def refused(call, *args, **kwargs) -> str:
    with pytest.raises(Exception) as err:
        call(*args, **kwargs)
    return f"{type(err.value).__name__}: {err.value}"


def test_mapping_and_keys():
    assert fields.mapping({"a": 1}, "f.yaml: x", ("a", "b")) == {"a": 1}
    assert refused(fields.mapping, [1], "f.yaml: x") == "ConfigError: f.yaml: x: expected a mapping, got list"
    assert refused(fields.mapping, {"a": 1, "c": 2, "d": 3}, "f.yaml", ("a", "b"), Odd) == \
        "Odd: f.yaml: unknown key 'c' (valid: a, b)"


def test_listing():
    assert fields.listing(None, "w") == [] and fields.listing("x", "w") == ["x"] and fields.listing(2.5, "w") == [2.5]
    assert fields.listing([1, 2], "w") == [1, 2]
    assert refused(fields.listing, {"a": 1}, "f.yaml: names") == "ConfigError: f.yaml: names: expected a list, got dict"


@pytest.mark.parametrize("raw, kwargs, message", [
    ("x", {}, "w: 'x' is not a number"),
    (True, {}, "w: True is not a number"),
    (None, {}, "w: None is not a number"),
    (0, {"low": 0.0}, "w: 0 must be a finite number > 0"),
    (-1, {"low": 0.0, "low_open": False}, "w: -1 must be a finite number >= 0"),
    (11, {"low": 0.0, "high": 10.0}, "w: 11 must be a finite number in (0, 10]"),
    (-0.5, {"low": 0.0, "high": 1.0, "low_open": False}, "w: -0.5 must be a finite number in [0, 1]"),
    (math.inf, {}, "w: inf must be a finite number"),
    (float("nan"), {"high": 3.0}, "w: nan must be a finite number <= 3"),
])
def test_number_refuses(raw, kwargs, message):
    assert refused(fields.number, raw, "w", **kwargs) == f"ConfigError: {message}"


def test_number_accepts_its_bounds():
    assert fields.number("2.5", "w") == 2.5
    assert fields.number(10, "w", low=0.0, high=10.0) == 10.0
    assert fields.number(0, "w", low=0.0, low_open=False) == 0.0


def test_integer_and_choice():
    assert fields.integer(3, "w", minimum=1) == 3
    assert refused(fields.integer, 0, "w", minimum=1, label="n =") == "ConfigError: w: n = 0 must be an integer >= 1"
    assert refused(fields.integer, True, "w") == "ConfigError: w: True must be an integer >= 0"
    assert refused(fields.integer, 1.0, "w") == "ConfigError: w: 1.0 must be an integer >= 0"
    assert fields.choice("Best_Effort", ("reliable", "best_effort"), "w") == "best_effort"
    assert refused(fields.choice, "x", ("A", "B"), "w", label="surface", error=Odd) == \
        "Odd: w: surface 'x' unknown; valid: A, B"


def test_readers_speak_through_the_shared_checks(tmp_path):
    """A course, an occupant and a day file refuse a bad value with the place named, in the shared wording."""
    course = {"course": {"speed_m_s": 20}, "segments": [{"length_m": 5}]}
    assert refused(profiles.parse_course, course, "c.yaml") == \
        "ConfigError: c.yaml: 'speed_m_s': 20 must be a finite number in (0, 10]"
    course = {"segments": [{"length_m": 5, "obstacle": "wall"}]}
    message = refused(profiles.parse_course, course, "c.yaml")
    assert message.startswith("ConfigError: c.yaml: segment 1 (segment_1): obstacle 'wall' unknown; valid: threshold")
    assert refused(occupants.from_mapping, {"body_mass_kg": "heavy"}, "study.yaml: occupants[0]") == \
        "ConfigError: study.yaml: occupants[0]: body_mass_kg: 'heavy' is not a number"
    assert refused(occupants.from_mapping, {"mass": 70}, "study.yaml: occupants[0]") == \
        "ConfigError: study.yaml: occupants[0]: unknown key 'mass' (valid: name, body_mass_kg, seated_mass_kg)"
    assert isinstance(ConfigError("x"), ValueError)
