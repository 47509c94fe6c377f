"""The study file of ``wc-vibration study``: cushions x occupants x excitations, checked before anything runs.

A study file is YAML (``config/study.yaml`` is a commented example). Every problem is one
:class:`~wc_vibration.core.errors.ConfigError` naming the file and the place in it, e.g.
``study.yaml: excitations[1].bags: no file matches 'rides/*.mcap'``.

One module of ~470 lines: every key of the file is checked here, in the order the file reads, so that each
error names its place.
"""

from __future__ import annotations

import glob
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..core import cushions, fields, occupants, profiles
from ..core.errors import ConfigError, UnknownCushionError
from ..core.occupants import Occupant
from ..core.inputs import POINTS
from ..core.inputs import TOPIC_INPUTS as INPUTS

#: Figures a study can report per case (``metrics``); the model's peak needs no excitation.
METRICS: tuple[str, ...] = ("seat_a_w", "seat_vdv", "seat_mtvv", "seat_crest_factor", "head_a_w", "head_vdv",
                            "base_a_w", "seat_percent", "health_zone", "daily_vdv", "comfort", "f_res_hz", "t_peak")
DEFAULT_METRICS: tuple[str, ...] = ("seat_a_w", "seat_vdv", "seat_mtvv", "seat_crest_factor", "head_a_w",
                                    "seat_percent", "health_zone", "f_res_hz", "t_peak")
TEXT_METRICS = ("health_zone", "comfort")
TOP_KEYS = ("name", "cushions", "occupants", "excitations", "metrics", "hours", "cushions_per_task", "max_static_deflection_m")
GRID_PREFIX = "grid"


@dataclass(frozen=True)
class Grid:
    """A (damping x stiffness) plane of cushions: ranges [N*s/m], [N/m], point counts, spacing, mass [kg]."""

    damping: tuple[float, float, int]
    stiffness: tuple[float, float, int]
    spacing: str
    mass: float

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Damping (n_c,) and stiffness (n_k,) values of the grid."""
        space = np.geomspace if self.spacing == "log" else np.linspace
        return tuple(space(lo, hi, n) if n > 1 else np.array([lo]) for lo, hi, n in (self.damping, self.stiffness))

    def cushions(self) -> list[cushions.Cushion]:
        """Every grid point as a cushion, damping-major."""
        c_axis, k_axis = self.axes()
        return [grid_cushion(float(c), float(k), self.mass) for c in c_axis for k in k_axis]


def grid_cushion(damping: float, stiffness: float, mass: float, prefix: str = GRID_PREFIX) -> cushions.Cushion:
    """A cushion at one point of the plane, named by its values (``grid_c571_k39970``)."""
    name = f"{prefix}_c{damping:.6g}_k{stiffness:.6g}"
    return cushions.Cushion(name=name, label=f"c4 {damping:.4g} N*s/m, k4 {stiffness:.4g} N/m", damping=damping,
                            stiffness=stiffness, mass=mass, source=prefix)


@dataclass(frozen=True)
class Source:
    """One excitation: a bag topic or a generated course at one speed and seed."""

    set: str
    id: str
    kind: str  # "bag", "file" (a text recording) or "course"
    input_type: str = "accel"
    point: str = "auto"
    #: the preset a frame recording was made on: drive every cushion at the ground with what it implies
    recorded_on: str = ""
    path: str = ""
    topic: str = ""
    course: profiles.Course | None = field(default=None, compare=False)
    course_file: str = ""
    speed_m_s: float = math.nan
    seed: int = -1
    samples: int = 0  # expected number of samples (cost estimate)
    #: how the recording is read (:class:`wc_vibration.recordings.Spec` fields: columns, time, units, ...)
    options: tuple[tuple[str, str], ...] = ()

    def spec(self):
        """The :class:`~wc_vibration.recordings.Spec` of a bag or file source."""
        from ..recordings import Spec, parse_columns

        options = dict(self.options)
        columns = parse_columns(options.pop("columns", None))
        if self.kind == "bag":
            return Spec(path=self.path, topic=self.topic, input_type=self.input_type, **spec_options(options))
        return Spec(path=self.path, columns=columns, **spec_options(options))


@dataclass(frozen=True)
class Study:
    """A checked study: what to simulate and what to report."""

    name: str
    path: Path
    sha256: str
    text: str
    cushions: tuple[cushions.Cushion, ...]
    grid: Grid | None
    occupants: tuple[Occupant, ...]
    sources: tuple[Source, ...]
    metrics: tuple[str, ...]
    hours: float
    cushions_per_task: int | None
    max_static_deflection_m: float | None = None
    cushion_set: str = "simulation"

    @property
    def sets(self) -> list[str]:
        """Excitation set names, in file order."""
        return list(dict.fromkeys(s.set for s in self.sources))

    def input_paths(self) -> list[str]:
        """Every bag and recording file the study reads (absolute)."""
        return sorted({s.path for s in self.sources if s.kind in ("bag", "file")})


class _Where:
    """Builds 'file: place' messages."""

    def __init__(self, path: Path) -> None:
        self.file = path.name

    def at(self, place: str) -> str:
        """How a message names ``place`` (a dotted path in the file; "" for the file itself)."""
        return f"{self.file}: {place}" if place else self.file

    def error(self, place: str, message: str) -> ConfigError:
        return ConfigError(f"{self.at(place)}: {message}")


def _range(raw: Any, place: str, where: _Where) -> tuple[float, float, int]:
    if not isinstance(raw, list) or len(raw) != 3:
        raise where.error(place, f"expected [low, high, n], got {raw!r}")
    low, high = (fields.number(v, where.at(place), low=0.0) for v in raw[:2])
    n = fields.integer(raw[2], where.at(place), minimum=1, label="n =")
    if high < low or (n > 1 and high == low):
        raise where.error(place, f"high {high:g} must be above low {low:g}")
    return low, high, n


def _grid(raw: Any, where: _Where) -> Grid:
    place = "cushions.grid"
    raw = fields.mapping(raw, where.at(place), ("damping", "stiffness", "spacing", "mass"))
    for key in ("damping", "stiffness"):
        if key not in raw:
            raise where.error(place, f"'{key}: [low, high, n]' is required")
    spacing = str(raw.get("spacing", "log"))
    if spacing not in ("log", "linear"):
        raise where.error(f"{place}.spacing", f"{spacing!r} is not log or linear")
    mass = raw.get("mass", cushions.get(cushions.default_preset()).mass)
    if mass == "m4":
        mass = cushions.get(cushions.default_preset()).mass
    grid = Grid(_range(raw["damping"], f"{place}.damping", where), _range(raw["stiffness"], f"{place}.stiffness",
                where), spacing, fields.number(mass, where.at(f"{place}.mass"), low=0.0))
    try:
        for c in (grid.damping[0], grid.damping[1]):
            for k in (grid.stiffness[0], grid.stiffness[1]):
                grid_cushion(c, k, grid.mass).parameters()
    except ValueError as err:
        raise where.error(place, str(err)) from None
    return grid


def _cushions(raw: Any, base: Path, where: _Where) -> tuple[list[cushions.Cushion], Grid | None, str]:
    raw = fields.mapping(raw if raw is not None else {"names": ["presets"]}, where.at("cushions"),
                         ("names", "set", "library", "grid"))
    cushion_set = str(raw.get("set") or cushions.DEFAULT_SET)
    try:
        cushions.check_set(cushion_set)
    except ConfigError as err:
        raise where.error("cushions.set", str(err)) from None
    libraries = []
    for i, entry in enumerate(fields.listing(raw.get("library"), where.at("cushions.library"))):
        path = _path(entry, base)
        if not Path(path).is_file():
            raise where.error(f"cushions.library[{i}]", f"no such file {entry!r}")
        libraries.append(path)
    try:
        table = cushions.catalog(libraries, cushion_set)
    except ConfigError as err:
        raise where.error("cushions.library", str(err)) from None
    chosen: dict[str, cushions.Cushion] = {}
    for i, name in enumerate(fields.listing(raw.get("names"), where.at("cushions.names"))):
        name = str(name)
        if name == "presets":
            chosen.update(cushions.presets(cushion_set))
        elif name == "all":
            chosen.update(table)
        else:
            try:
                chosen[name] = cushions.get(name, table)
            except UnknownCushionError as err:
                raise where.error(f"cushions.names[{i}]", str(err.args[0])) from None
    grid = _grid(raw["grid"], where) if raw.get("grid") is not None else None
    if grid is not None:
        chosen.update({c.name: c for c in grid.cushions()})
    if not chosen:
        raise where.error("cushions", "names no cushion (give names and/or a grid)")
    return list(chosen.values()), grid, cushion_set


def _path(entry: Any, base: Path) -> str:
    path = Path(str(entry)).expanduser()
    return str(path if path.is_absolute() else (base / path).resolve())


#: Keys of a recorded excitation that say how to read it (the CLI's source options), by kind.
READ_KEYS = {"bag": ("resample", "forward", "start", "end"),
             "file": ("columns", "time", "time_unit", "accel_unit", "resample", "forward", "vertical", "rate", "scale",
                      "sheet", "start", "end")}
#: Read keys whose Spec field is named otherwise (seconds after the first sample).
SPEC_NAMES = {"start": "start_s", "end": "end_s"}


def spec_options(options: Mapping[str, str]) -> dict:
    """A source's read options as :class:`~wc_vibration.recordings.Spec` fields (``start``/``end`` in seconds)."""
    return {SPEC_NAMES.get(k, k): (float(v) if k in SPEC_NAMES else v) for k, v in options.items()}


def _read_options(raw: Mapping, kind: str, place: str, where: _Where) -> tuple[tuple[str, str], ...]:
    from ..recordings import Spec
    from ..recordings.errors import RecordError
    from ..recordings.spec import check_spec, parse_columns

    options = {}
    for key in READ_KEYS[kind]:
        if key in raw:
            value = raw[key]
            if key == "columns" and isinstance(value, (list, tuple)):
                value = ",".join(str(v) for v in value)
            if key in SPEC_NAMES:
                try:
                    seconds = float(value)
                except (TypeError, ValueError):
                    seconds = -1.0
                if not 0 <= seconds < math.inf or isinstance(value, bool):
                    raise where.error(f"{place}.{key}", f"{value!r} must be a number of seconds >= 0")
            options[key] = str(value)
    try:
        columns = parse_columns(options.get("columns"))
        check_spec(Spec(path="", columns=columns, **spec_options({k: v for k, v in options.items() if k != "columns"})))
    except RecordError as err:
        raise where.error(place, str(err)) from None
    return tuple(sorted(options.items()))


def _matches(raw: Mapping, key: str, place: str, base: Path, where: _Where, what: str) -> list[tuple[int, str, str]]:
    """(index, entry, path) of every path or glob match of ``raw[key]``."""
    out = []
    for j, entry in enumerate(fields.listing(raw[key], where.at(f"{place}.{key}"))):
        pattern = _path(entry, base)
        matches = sorted(glob.glob(pattern)) if glob.has_magic(pattern) else [pattern]
        if not matches:
            raise where.error(f"{place}.{key}[{j}]", f"no file matches {str(entry)!r}")
        for path in matches:
            if not Path(path).exists():
                raise where.error(f"{place}.{key}[{j}]", f"no such {what} {str(entry)!r}")
            out.append((j, str(entry), path))
    return out




def _point(raw: Mapping, place: str, where: _Where) -> str:
    point = str(raw.get("point", "auto"))
    if point not in POINTS:
        raise where.error(f"{place}.point", f"{point!r} is not {', '.join(POINTS[:-1])} or {POINTS[-1]}")
    return point


def _recorded_on(raw: Mapping, place: str, where: _Where) -> str:
    name = raw.get("recorded_on")
    if name is None:
        return ""
    try:
        return cushions.get(str(name)).name
    except UnknownCushionError as err:
        raise where.error(f"{place}.recorded_on", str(err.args[0])) from None


def _bag_sources(raw: Mapping, i: int, name: str, base: Path, where: _Where) -> list[Source]:
    from .. import bags

    place = f"excitations[{i}]"
    for key in ("topic", "input_type"):
        if key not in raw:
            raise where.error(place, f"a bag excitation needs '{key}'")
    input_type, point = str(raw["input_type"]), _point(raw, place, where)
    if input_type not in INPUTS:
        raise where.error(f"{place}.input_type", f"{input_type!r} unknown; valid: {', '.join(INPUTS)}")
    options = _read_options(raw, "bag", place, where)
    out = []
    for j, entry, path in _matches(raw, "bags", place, base, where, "bag"):
        samples = 0
        try:
            available = bags.topics(path)  # metadata or summary only: nothing is read
        except bags.BagError:
            available = None  # a corrupt bag fails as its own cases, the others go on
        if available is not None:
            if raw["topic"] not in available:
                listed = ", ".join(sorted(available)) or "no topics"
                raise where.error(f"{place}.bags[{j}]", f"{Path(path).name} has no topic {raw['topic']!r} "
                                  f"(it has: {listed})")
            samples = int(available[raw["topic"]][1])
        out.append(Source(set=name, id=f"{path}:{raw['topic']}", kind="bag", input_type=input_type, point=point,
                          recorded_on=_recorded_on(raw, place, where), path=path, topic=str(raw["topic"]),
                          samples=samples, options=options))
    return out


def _file_sources(raw: Mapping, i: int, name: str, base: Path, where: _Where) -> list[Source]:
    place = f"excitations[{i}]"
    point = _point(raw, place, where)
    options = _read_options(raw, "file", place, where)
    columns = dict(options).get("columns", "")
    out = []
    for _, _, path in _matches(raw, "files", place, base, where, "file"):
        size = Path(path).stat().st_size
        out.append(Source(set=name, id=f"{path}:[{columns}]", kind="file", input_type="accel", point=point,
                          recorded_on=_recorded_on(raw, place, where), path=path,
                          topic=f"[{columns}]" if columns else "", samples=size // 40, options=options))
    return out


def _course_sources(raw: Mapping, i: int, name: str, base: Path, where: _Where) -> list[Source]:
    place = f"excitations[{i}]"
    entry = raw["course"]
    path = profiles.default_course_path() if entry in (None, "default") else Path(_path(entry, base))
    try:
        course = profiles.load_course(path)
    except ConfigError as err:
        raise where.error(f"{place}.course", str(err)) from None
    at = where.at(f"{place}.speeds_m_s")
    speeds = [fields.number(v, at, low=0.0) for v in fields.listing(raw.get("speeds_m_s"), at)] or [course.speed_m_s]
    seeds = fields.listing(raw.get("seeds"), where.at(f"{place}.seeds")) or [course.seed]
    out = []
    for seed in seeds:
        fields.integer(seed, where.at(f"{place}.seeds"))
        for speed in speeds:
            try:
                variant = course.with_options(speed_m_s=speed, seed=seed)
            except ConfigError as err:
                raise where.error(f"{place}.speeds_m_s", str(err)) from None
            label = "default" if entry in (None, "default") else str(entry)
            out.append(Source(set=name, id=f"course:{label}@{speed:g}m/s#seed{seed}", kind="course", course=variant,
                              course_file=str(path), speed_m_s=speed, seed=seed,
                              samples=int(variant.duration_s * variant.rate_hz) + 1))
    return out


def _excitations(raw: Any, base: Path, where: _Where) -> list[Source]:
    raw = fields.listing(raw, where.at("excitations"))
    if not raw:
        raise where.error("excitations", "at least one excitation (bags or course) is required")
    sources: list[Source] = []
    names: set[str] = set()
    for i, entry in enumerate(raw):
        place = f"excitations[{i}]"
        entry = fields.mapping(entry, where.at(place), ("name", "bags", "files", "topic", "input_type", "point",
                                                        "recorded_on", "course", "speeds_m_s", "seeds",
                                                        *READ_KEYS["file"]))
        if sum(k in entry for k in ("bags", "files", "course")) != 1:
            raise where.error(place, "give one of 'bags' (with topic and input_type), 'files' (text recordings, "
                              "with their columns) or 'course'")
        name = str(entry.get("name") or f"excitations[{i}]")
        if name in names:
            raise where.error(f"{place}.name", f"{name!r} is used twice")
        names.add(name)
        if "bags" in entry:
            extra = sorted(set(READ_KEYS["file"]) - set(READ_KEYS["bag"]) & set(entry))
            if extra:
                raise where.error(place, f"{extra[0]!r} belongs to a text-file excitation ('files'), not a bag")
            sources += _bag_sources(entry, i, name, base, where)
        elif "files" in entry:
            extra = sorted({"topic", "input_type"} & set(entry))
            if extra:
                raise where.error(place, f"{extra[0]!r} belongs to a bag excitation; a text file takes 'columns'")
            sources += _file_sources(entry, i, name, base, where)
        else:
            extra = sorted({"topic", "input_type", "point", "recorded_on", *READ_KEYS["file"]} & set(entry))
            if extra:
                raise where.error(place, f"{extra[0]!r} belongs to a bag excitation, not a course")
            sources += _course_sources(entry, i, name, base, where)
    ids = [s.id for s in sources]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise where.error("excitations", f"{twice[0]!r} is listed twice")
    return sources


def load(path: str | Path) -> Study:
    """Read and check a study file; ConfigError naming the place of the first problem.

    Relative paths in the file (bags, course, library) are taken from the study file's folder.
    """
    path = Path(path)
    where = _Where(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise where.error("", "no such study file") from None
    except OSError as err:
        raise where.error("", err.strerror or str(err)) from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f"line {mark.line + 1}" if mark is not None else ""
        raise where.error(line, f"not valid YAML ({getattr(err, 'problem', None) or err})") from None
    raw = fields.mapping(raw, where.at(""), TOP_KEYS)
    base = path.resolve().parent
    chosen, grid, cushion_set = _cushions(raw.get("cushions"), base, where)
    people = [occupants.from_mapping(e, f"{where.file}: occupants[{i}]")
              for i, e in enumerate(fields.listing(raw.get("occupants"), where.at("occupants")) or [occupants.PAPER])]
    if len({p.name for p in people}) < len(people):
        raise where.error("occupants", "two occupants have the same name")
    metrics = [str(m) for m in fields.listing(raw.get("metrics"), where.at("metrics"))] or list(DEFAULT_METRICS)
    for i, m in enumerate(metrics):
        if m not in METRICS:
            raise where.error(f"metrics[{i}]", f"unknown metric {m!r} (valid: {', '.join(METRICS)})")
    hours = fields.number(raw.get("hours", 8.0), where.at("hours"), low=0.0)
    per_task = raw.get("cushions_per_task")
    if per_task is not None:
        fields.integer(per_task, where.at("cushions_per_task"), minimum=1)
    return Study(name=str(raw.get("name") or path.stem), path=path.resolve(),
                 sha256=hashlib.sha256(text.encode()).hexdigest(), text=text, cushions=tuple(chosen), grid=grid,
                 occupants=tuple(people), sources=tuple(_excitations(raw.get("excitations"), base, where)),
                 metrics=tuple(metrics), hours=hours, cushions_per_task=per_task,
                 max_static_deflection_m=(None if raw.get("max_static_deflection_m") is None else
                                          fields.number(raw["max_static_deflection_m"],
                                                        where.at("max_static_deflection_m"), low=0.0)),
                 cushion_set=cushion_set)


def describe(study: Study) -> str:
    """A one-paragraph summary of what the study simulates (for logs and figure captions)."""
    sets = ", ".join(f"{s} ({sum(x.set == s for x in study.sources)})" for s in study.sets)
    grid = (f"; grid {study.grid.damping[2]}x{study.grid.stiffness[2]} ({study.grid.spacing})"
            if study.grid else "")
    return (f"{len(study.cushions)} cushions ({study.cushion_set} set){grid} x {len(study.occupants)} occupants x {len(study.sources)} "
            f"excitations [{sets}]")

