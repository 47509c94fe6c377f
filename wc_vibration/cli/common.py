"""What every command family of the CLI shares: one-line errors, argument types, cushion choice, tables."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import CliError

if TYPE_CHECKING:  # the cushion tables and the model (PyYAML, the config files) load when a command runs
    from ..core import cushions
    from ..core.model import ModelParameters

PROG = "wc-vibration"


def parsed(text: str, kind: type = float):
    """``text`` as a float (or int); ArgumentTypeError saying what it is not."""
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number'}") from None


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = parsed(text)
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = parsed(text)
    if not np.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def check_band(fmin: float, fmax: float, df: float) -> None:
    """Raise CliError unless ``0 <= fmin < fmax`` and ``0 < df <= fmax - fmin`` (Hz)."""
    if fmin >= fmax:
        raise CliError(f"--fmin {fmin:g} must be below --fmax {fmax:g}")
    if df > fmax - fmin:
        raise CliError(f"--df {df:g} is wider than the band {fmin:g}-{fmax:g} Hz")


def catalog(args: argparse.Namespace) -> dict[str, cushions.Cushion]:
    """The presets and the cushions of every ``--cushion-library`` file (the one ``calibrate --save`` is to
    create may not exist yet)."""
    from ..core import cushions

    from pathlib import Path

    libraries = list(getattr(args, "cushion_library", None) or [])
    if getattr(args, "save", None) and libraries and not Path(libraries[-1]).exists():
        libraries.pop()
    return cushions.catalog(libraries, getattr(args, "cushion_set", None) or cushions.DEFAULT_SET)


def chosen(args: argparse.Namespace, names: Sequence[str]) -> list[cushions.Cushion]:
    """The cushions named (``all``: every preset and library cushion), looked up in :func:`catalog`."""
    from ..core import cushions

    table = catalog(args)
    out: dict[str, cushions.Cushion] = {}
    for name in names:  # 'all' may stand beside names: every cushion once, in the order named
        for cushion in (table.values() if name == "all" else [cushions.get(name, table)]):
            out.setdefault(cushion.name, cushion)
    return list(out.values())


def selected_models(args: argparse.Namespace) -> list[tuple[str, str, ModelParameters]]:
    """(name, label, parameters) for ``--cushion`` with any ``--damping/--stiffness/--mass`` override."""
    from ..core import cushions

    overrides = {k: v for k, v in (("c4", args.damping), ("k4", args.stiffness), ("m4", args.mass)) if v is not None}
    table = catalog(args)
    if args.cushion == "all":
        if overrides:
            raise CliError("--damping/--stiffness/--mass apply to one cushion, not to --cushion all")
        return [(c.name, c.label, c.parameters()) for c in table.values()]
    if args.cushion is None and overrides:
        if not {"c4", "k4"} <= set(overrides):
            raise CliError("a custom cushion needs both --damping and --stiffness (and optionally --mass)")
        base = cushions.get(cushions.default_preset())
        return [("custom", "custom", base.parameters(overrides))]
    preset = cushions.get(args.cushion or cushions.default_preset(), table)
    if overrides:
        return [("custom", f"custom ({preset.label} base)", preset.parameters(overrides))]
    return [(preset.name, preset.label, preset.parameters())]


def print_table(rows: list[dict[str, Any]], columns: Sequence[tuple[str, str, str]]) -> None:
    """Rows as a table: text columns (format ``s``) left-aligned, numbers right-aligned, each as wide as needed."""
    cells = [[format(row[key], fmt) for _, key, fmt in columns] for row in rows]
    widths = [max([len(title)] + [len(r[i]) for r in cells]) for i, (title, _, _) in enumerate(columns)]
    left = [fmt == "s" for _, _, fmt in columns]

    def line(values: Sequence[str]) -> str:
        return "  ".join(v.ljust(w) if l else v.rjust(w) for v, w, l in zip(values, widths, left)).rstrip()

    print(line([title for title, _, _ in columns]))
    for r in cells:
        print(line(r))


def library_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cushion-library", action="append", metavar="FILE.yaml",
                        help="a user cushion library (the form of config/cushions.yaml; repeatable): its cushions "
                        "are used by name beside the presets")


def day_label(hours: float | None) -> str:
    """The daily time a health verdict is for, as printed: ``8 h/day``, or that none was given."""
    return "no daily time given (--hours H)" if hours is None else f"{hours:g} h/day"


def occupant_of(args: argparse.Namespace):
    """The occupant of ``--occupant-mass`` (body mass [kg]: the paper's body scaled to it), or None for the
    paper's; CliError naming the value where it is outside the model's range."""
    from ..core import occupants
    from ..core.errors import ConfigError

    mass = getattr(args, "occupant_mass", None)
    if mass is None:
        return None
    try:
        return occupants.occupant(body_mass_kg=mass)
    except ConfigError as err:
        raise CliError(f"--occupant-mass {mass:g}: {err}") from None


def cushion_set_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cushion-set", choices=["simulation", "measured"], default="simulation",
                        help="the presets' parameter set: simulation, Table 2 as published (default), or measured, "
                        "the c4/k4 that reproduce Table 4's measured f_res and T_peak (docs/calibration.md)")


def unit_interval(text: str) -> float:
    value = nonnegative_float(text)
    if value > 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in [0, 1]")
    return value


def count_type(text: str) -> int:
    """argparse type: an integer >= 0."""
    value = parsed(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def fraction(text: str) -> float:
    value = nonnegative_float(text)
    if value >= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in [0, 1)")
    return value

