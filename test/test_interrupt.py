"""Ctrl-C at any moment of any ``wc-vibration`` command: one line on stderr, exit 130, nothing half-written.

Each command is started in its own process group and sent SIGINT (as a terminal's Ctrl-C reaches the whole
foreground group) 0.2 s after it starts, while it imports what it needs, and half-way through its own run,
timed by one uninterrupted run just before, while it computes or writes (``modes``, about 1 s, is interrupted
at 0.2 s only); so the interrupt lands inside it on a fast machine and on a slow one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wc_vibration.bags import recording
from wc_vibration.core import profiles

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
        "study": ["study", str(Path(__file__).resolve().parents[1] / "config" / "study.yaml"), "--out",
                  str(out / "study.parquet"), "--workers", "0"],
    }


LONG = ["transmissibility", "weighting", "profile", "analyze", "exposure", "compare", "calibrate", "report", "study"]


def _entry_reached_s() -> float:
    """How long a command takes now until its console script has imported wc_vibration.console, where its SIGINT
    handler is installed: the interpreter's start, site, the venv's .pth files and the package lookup."""
    start = time.monotonic()
    subprocess.run([sys.executable, "-c", "import wc_vibration.console"], check=True)
    return time.monotonic() - start


def _working_s(ride: Path, name: str, scratch: Path, ready_s: float) -> float:
    """When to interrupt ``name`` while it works: half-way through what it does after reaching the package,
    timed by one uninterrupted run just before (into ``scratch``), and at least 0.3 s in. A fixed delay broke
    on a fast machine: a command done at 0.8 s left its finished file, or took the signal while exiting."""
    scratch.mkdir()
    start = time.monotonic()
    subprocess.run([str(EXE), *_commands(ride, scratch)[name]], capture_output=True, check=True)
    return max(0.3, 0.5 * (time.monotonic() - start - ready_s))


@pytest.mark.parametrize("name, phase", [("modes", "importing")]
                         + [(name, p) for name in LONG for p in ("importing", "working")])
def test_ctrl_c_is_one_line_exit_130_and_leaves_nothing(tmp_path, ride, name, phase):
    """The delay counts from when the command reaches the package (wc_vibration.console, which installs the
    handler): a SIGINT while Python itself is still starting (site, the package lookup: ~40 ms idle, far longer
    on a loaded machine) ends it inside Python's own start-up, which no program can catch. 0.2 s later the
    command is still importing what it needs; "working" is half-way through the command's own run."""
    out = tmp_path / "out"
    out.mkdir()
    ready_s = _entry_reached_s()
    delay_s = 0.2 if phase == "importing" else _working_s(ride, name, tmp_path / "timed", ready_s)
    proc = subprocess.Popen([str(EXE), *_commands(ride, out)[name]], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        time.sleep(ready_s + delay_s)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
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
    assert left == [], "left behind"


def test_ctrl_c_inside_an_extensions_initialisation_is_still_one_line(monkeypatch, capsys):
    """A SIGINT while a C extension initialises (scipy's, imported by a command) reaches Python as an ImportError
    caused by the KeyboardInterrupt (seen once in a fresh-clone run, at 0.8 s into calibrate): exit 130, one line."""
    from wc_vibration import cli
    from wc_vibration.cli import model

    def interrupted_import(_args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise ImportError("initialization failed") from err

    monkeypatch.setattr(model, "cmd_cushions", interrupted_import)
    assert cli.main(["cushions"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wc-vibration: interrupted")

    def broken_import(_args):
        raise ImportError("no module named 'nothing'")

    monkeypatch.setattr(model, "cmd_cushions", broken_import)
    with pytest.raises(ImportError, match="nothing"):  # a real missing module is no interrupt
        cli.main(["cushions"])
