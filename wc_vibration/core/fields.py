"""The checks that every reader of a YAML file shares: a mapping with known keys, a list, a number in range,
an integer, one of a set of words.

Each check takes ``where`` (how the message names the place: ``"study.yaml: cushions.grid"``) and the
``error`` class the caller raises (ConfigError by default; the replay raises its ReplayError), and raises
one ``error`` of the form ``"<where>: <what is wrong>"`` naming the offending value. The readers keep only
what is their own: which keys a file holds and what each means.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import ConfigError


def mapping(raw: Any, where: str, allowed: Iterable[str] | None = None, error: type[Exception] = ConfigError,
            expected: str = "a mapping") -> Mapping:
    """``raw`` if it is a mapping whose keys are all in ``allowed`` (any keys when None)."""
    if not isinstance(raw, Mapping):
        raise error(f"{where}: expected {expected}, got {type(raw).__name__}")
    if allowed is not None:
        known_keys(raw, allowed, where, error)
    return raw


def known_keys(raw: Mapping, allowed: Iterable[str], where: str, error: type[Exception] = ConfigError) -> None:
    """Refuse the first key of ``raw`` (in file order) that is not in ``allowed``."""
    allowed = tuple(allowed)
    for key in raw:
        if key not in allowed:
            raise error(f"{where}: unknown key {key!r} (valid: {', '.join(allowed)})")


def listing(raw: Any, where: str, error: type[Exception] = ConfigError) -> list:
    """``raw`` as a list: a list as it is, a single scalar as a list of one, nothing as an empty list."""
    if raw is None:
        return []
    if isinstance(raw, (str, int, float)):
        return [raw]
    if not isinstance(raw, list):
        raise error(f"{where}: expected a list, got {type(raw).__name__}")
    return raw


def number(raw: Any, where: str, low: float = -math.inf, high: float = math.inf, low_open: bool = True,
           error: type[Exception] = ConfigError) -> float:
    """``raw`` as a finite float in ``(low, high]`` (``[low, high]`` when ``low_open`` is false).

    A bool is not a number here (YAML's ``yes`` would otherwise read as 1).
    """
    try:
        if isinstance(raw, bool):
            raise TypeError
        value = float(raw)
    except (TypeError, ValueError):
        raise error(f"{where}: {raw!r} is not a number") from None
    above = value > low if low_open else value >= low
    if not math.isfinite(value) or not above or value > high:
        span = _span(low, high, low_open)
        raise error(f"{where}: {raw!r} must be a finite number{' ' + span if span else ''}")
    return value


def integer(raw: Any, where: str, minimum: int = 0, label: str = "", error: type[Exception] = ConfigError) -> int:
    """``raw`` if it is an int (not a bool) of at least ``minimum``; ``label`` names it in the message
    (``"n ="``, ``"depth"``)."""
    if isinstance(raw, bool) or not isinstance(raw, int) or raw < minimum:
        named = f"{label} " if label else ""
        raise error(f"{where}: {named}{raw!r} must be an integer >= {minimum}")
    return raw


def choice(raw: Any, choices: Iterable[str], where: str, label: str = "",
           error: type[Exception] = ConfigError) -> str:
    """``raw`` as one of the words ``choices`` (case-insensitive when every choice is lower case)."""
    choices = tuple(choices)
    word = str(raw)
    if all(c == c.lower() for c in choices):
        word = word.lower()
    if word not in choices:
        named = f"{label} " if label else ""
        raise error(f"{where}: {named}{raw!r} unknown; valid: {', '.join(choices)}")
    return word


def _span(low: float, high: float, low_open: bool) -> str:
    bound = ">" if low_open else ">="
    if high == math.inf:
        return f"{bound} {low:g}" if low > -math.inf else ""
    if low == -math.inf:
        return f"<= {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}]"
