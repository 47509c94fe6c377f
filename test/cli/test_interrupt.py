"""Ctrl-C at any moment of any ``wc-vibration`` command: one line on stderr, exit 130, nothing half-written (an
output finished before the interrupt is whole, equal to an uninterrupted run's; while importing, nothing).

Each command is started in its own process group and sent SIGINT (as a terminal's Ctrl-C reaches the whole
foreground group) as soon as it has loaded numpy, while it imports what it needs, and half-way through what it
does after that, timed by one uninterrupted run just before, while it computes or writes (``modes``, about
1 s, is interrupted while importing only): moments of the process itself, so the interrupt lands inside it on
a fast machine and on a slow one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wc_vibration.offline import course_bag as recording
from wc_vibration.core import profiles
from harness import REPO

EXE = Path(sys.executable).with_name("wc-vibration")
SHORT = {"course": {"seed": 3, "rate_hz": 500.0}, "segments": [
    {"name": "concrete", "surface": "B", "length_m": 6},
    {"name": "sill", "obstacle": "threshold", "length_m": 2},
    {"name": "asphalt", "surface": "C", "length_m": 4}]}


@pytest.fixture(scope="module")
def ride(tmp_path_factory) -> Path:
    """A 12 s course bag (ground, frame and seat-pad topics) to run the commands on."""
    bag = tmp_path_factory.mktemp("ride") / "ride"
    recording.write_profile_bag(profiles.generate(profiles.parse_course(SHORT, "short")), bag, "mcap", "")
    return bag


def _commands(ride: Path, out: Path) -> dict[str, list[str]]:
    """Every command that writes something, writing into ``out`` (which starts empty)."""
    return {
        "transmissibility": ["transmissibility", "--cushion", "all", "--df", "0.001", "--csv", str(out / "t.csv"),
                             "--plot", str(out / "t.png")],
        "modes": ["modes", "--cushion", "roho_high_profile", "--json"],
        "weighting": ["weighting", "--rate", "4000"],
        "profile": ["profile", "--out", str(out / "bag"), "--export", "logger", str(out / "logger.csv")],
        "analyze": ["analyze", str(ride), "--topic", "/wrc/frame_imu", "--out", str(out / "analysis")],
        "exposure": ["exposure", str(ride), "--topic", "/wrc/seat_imu", "--plot", str(out / "exposure.png")],
        "compare": ["compare", "--plot", str(out / "compare.png")],
        "calibrate": ["calibrate", str(ride), "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                      "--save", "mine", "--cushion-library", str(out / "lib.yaml"), "--plot", str(out / "cal.png")],
        "report": ["report", str(ride), "--topic", "/wrc/frame_imu", "--cushions", "roho_high_profile", "meridian_wave",
                   "--out", str(out / "report.html")],
        "study": ["study", str(REPO / "config" / "study.yaml"), "--out",
                  str(out / "study.parquet"), "--workers", "0"],
    }


LONG = ["transmissibility", "weighting", "profile", "analyze", "exposure", "compare", "calibrate", "report", "study"]


def _numpy_loaded(proc: subprocess.Popen) -> float | None:
    """Wait until ``proc`` has loaded numpy's core library (its /proc maps show it) and return that moment
    (monotonic), or None if it ended first. The console script imports wc_vibration.console, which installs the
    SIGINT handler, before anything imports numpy (the package's __init__ imports nothing), so from then on a
    Ctrl-C is the command's to handle: a moment seen in the process itself, not guessed from another one's
    start-up time (which a busy machine stretches)."""
    maps = Path(f"/proc/{proc.pid}/maps")
    while proc.poll() is None:
        try:
            if "_multiarray_umath" in maps.read_text():
                return time.monotonic()
        except OSError:
            return None
        time.sleep(0.002)
    return None


def _work_s(ride: Path, name: str, scratch: Path) -> float:
    """How long ``name`` runs after it has loaded numpy, timed by one uninterrupted run (into ``scratch``)."""
    scratch.mkdir()
    proc = subprocess.Popen([str(EXE), *_commands(ride, scratch)[name]], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        loaded = _numpy_loaded(proc)
        assert proc.wait(timeout=120) == 0 and loaded is not None
        return time.monotonic() - loaded
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.mark.parametrize("name, phase", [("modes", "importing")]
                         + [(name, p) for name in LONG for p in ("importing", "working")])
def test_ctrl_c_is_one_line_exit_130_and_leaves_nothing(tmp_path, ride, name, phase):
    """"importing": SIGINT as soon as the command has loaded numpy, with the rest of what it imports to come;
    "working": half-way through what its own uninterrupted run did after that, while it computes or writes."""
    delay_s = 0.0 if phase == "importing" else 0.5 * _work_s(ride, name, tmp_path / "timed")
    for attempt in range(6):  # a run that ended before its Ctrl-C came is tried again, interrupted earlier
        out = tmp_path / f"out{attempt}"
        out.mkdir()
        proc = subprocess.Popen([str(EXE), *_commands(ride, out)[name]], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            loaded = _numpy_loaded(proc)
            assert loaded is not None, proc.communicate()
            time.sleep(max(loaded + delay_s - time.monotonic(), 0.0))
            ended_first = proc.poll() is not None
            if not ended_first:
                os.killpg(proc.pid, signal.SIGINT)
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if not ended_first:
            break
        delay_s /= 2
    assert not ended_first, f"{name} ended before every Ctrl-C"
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 130, err
    left = sorted(p.name for p in out.iterdir())
    if name == "study" and left:  # a study keeps the parts it finished, each whole, for --resume
        import pyarrow.parquet as pq

        assert left == ["study.parquet"], left
        parts = list((out / "study.parquet").iterdir())
        assert all(p.name.startswith("part-") and p.suffix == ".parquet" for p in parts), parts
        assert all(pq.read_table(part).num_rows > 0 for part in parts)
        assert len(lines) == 1 and "interrupted" in lines[0], err
        return
    assert len(lines) == 1 and lines[0].startswith("wc-vibration: interrupted"), err
    if phase == "importing":  # nothing is opened while importing
        assert left == [], "left behind"
    for item in left:  # an output finished before the interrupt is whole: as the uninterrupted run wrote it
        assert _same(out / item, tmp_path / "timed" / item), f"{item} is not what an uninterrupted run writes"


def _same(a: Path, b: Path) -> bool:
    """A file byte for byte, a folder by its files' relative names and sizes."""
    if a.is_file():
        return b.is_file() and a.read_bytes() == b.read_bytes()
    files = lambda d: sorted((str(p.relative_to(d)), p.stat().st_size) for p in d.rglob("*") if p.is_file())  # noqa: E731
    return b.is_dir() and files(a) == files(b)


def _caused_by_ctrl_c(kind: type[Exception], message: str):
    """A command that fails with ``kind(message)`` raised from a KeyboardInterrupt, as Python reports a SIGINT
    that lands inside a C extension's initialisation (ImportError) or a class's __set_name__ (RuntimeError)."""
    def command(_args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise kind(message) from err
    return command


def test_ctrl_c_inside_an_extensions_initialisation_is_still_one_line(monkeypatch, capsys):
    """A SIGINT while a C extension initialises (scipy's, imported by a command) reaches Python as an ImportError
    caused by the KeyboardInterrupt (seen once in a fresh-clone run, at 0.8 s into calibrate): exit 130, one line."""
    from wc_vibration import cli
    from wc_vibration.cli import model

    monkeypatch.setattr(model, "cmd_cushions", _caused_by_ctrl_c(ImportError, "initialization failed"))
    assert cli.main(["cushions"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wc-vibration: interrupted")

    def broken_import(_args):
        raise ImportError("no module named 'nothing'")

    monkeypatch.setattr(model, "cmd_cushions", broken_import)
    with pytest.raises(ImportError, match="nothing"):  # a real missing module is no interrupt
        cli.main(["cushions"])


def test_ctrl_c_wrapped_by_set_name_or_swallowed_by_a_callback_is_still_one_line(monkeypatch, capsys):
    """Two more places a SIGINT can land while a command imports or cleans up (both seen in a fresh-clone run of
    the interrupt test above): inside a class's __set_name__, which Python 3.11 wraps in a RuntimeError caused by
    the KeyboardInterrupt; and inside a weakref callback, where Python prints 'Exception ignored' and would run
    on. Both end the command with exit 130 and one line."""
    import weakref

    from wc_vibration import cli
    from wc_vibration.cli import model

    monkeypatch.setattr(model, "cmd_cushions", _caused_by_ctrl_c(RuntimeError, "Error calling __set_name__"))
    assert cli.main(["cushions"]) == 130
    assert capsys.readouterr().err.startswith("wc-vibration: interrupted")

    class Thing:
        pass

    def swallowed(_args):
        def callback(_ref):
            raise KeyboardInterrupt
        thing = Thing()
        keep = weakref.ref(thing, callback)
        del thing  # the callback runs and raises where Python can only report it
        for _ in range(10_000):  # the command's own work goes on: the interrupt must reach it
            sum(range(10))
        return 0 if keep is not None else 1

    monkeypatch.setattr(model, "cmd_cushions", swallowed)
    assert cli.main(["cushions"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wc-vibration: interrupted") and "ignored" not in err
