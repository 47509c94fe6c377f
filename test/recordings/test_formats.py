"""The formats' registry (wc_vibration/recordings/formats): each built-in kind found by its content, and a new
format added by registering one module, with nothing else edited: `read()` and the commands then read it."""

from __future__ import annotations

import json
import types
import zipfile
from pathlib import Path

import numpy as np
import pytest

from harness import run_cli
from wc_vibration import recordings
from wc_vibration.recordings import formats
from wc_vibration.recordings.errors import RecordError

FS = 200.0
MAGIC = b"VIBR"


def _logger_file(path: Path, values: np.ndarray) -> None:
    """A made-up logger's binary file: magic, rate [Hz] as float32, then int16 counts of 1 mg."""
    counts = np.round(values / 9.80665 * 1000).astype("<i2")
    path.write_bytes(MAGIC + np.float32(FS).tobytes() + counts.tobytes())


def _format_module() -> types.ModuleType:
    """The whole plugin: NAME, is_format(path), read(spec), written as a user would, on the package's public
    pieces (the channel steps every lab file goes through)."""
    module = types.ModuleType("vibr_format")
    source = '''
from pathlib import Path

import numpy as np

from wc_vibration.core.units import G
from wc_vibration.recordings import clocks
from wc_vibration.recordings.channels import finish
from wc_vibration.recordings.probe import head

NAME = "vibr"


def is_format(path):
    return head(path, 4) == b"VIBR"


def read(spec):
    data = Path(spec.path).read_bytes()
    rate = float(np.frombuffer(data[4:8], "<f4")[0])
    counts = np.frombuffer(data[8:], "<i2").astype(float)[:, None]
    stamps = clocks.uniform_ns(counts.shape[0], rate)
    return finish(spec, f"{spec.path} [vertical]", stamps, counts, ["vertical"], ["vibr: 1 mg counts"], [],
                  1e-3 * G)
'''
    exec(compile(source, "vibr_format.py", "exec"), module.__dict__)
    return module


@pytest.fixture
def registered():
    module = _format_module()
    formats.register(module)
    try:
        yield module
    finally:
        formats.unregister(module.NAME)


def test_a_registered_format_is_read_by_read_and_by_the_commands(registered, tmp_path):
    t = np.arange(int(120 * FS)) / FS
    values = 0.8 * np.sin(2 * np.pi * 4.0 * t)
    path = tmp_path / "ride.dat"
    _logger_file(path, values)
    assert formats.kind(path) == "vibr"
    record = recordings.read(recordings.Spec(str(path)))
    assert record.reader == "vibr" and record.read_as == "channels vertical"
    quantum = 1e-3 * 9.80665
    assert np.max(np.abs(record.values - values)) <= quantum / 2 + 1e-12  # rounded to the nearest count
    assert record.rate_hz == pytest.approx(FS)
    done = run_cli(["exposure", path, "--json"])
    assert done.returncode == 0, done.stderr
    from wc_vibration.core import weighting

    expected = 0.8 / np.sqrt(2) * float(weighting.factor("wk", np.array([4.0]))[0])  # a tone under ISO 2631-1's Wk
    assert json.loads(done.stdout)["a_w"] == pytest.approx(expected, rel=0.01)


def test_without_the_module_the_same_file_is_no_format_s_and_the_text_reader_refuses_it(tmp_path):
    path = tmp_path / "ride.dat"
    _logger_file(path, np.zeros(400))
    assert formats.kind(path) == "text"
    with pytest.raises(RecordError):
        recordings.read(recordings.Spec(str(path)))


def test_a_module_without_read_is_refused_by_name():
    broken = types.ModuleType("half_format")
    broken.NAME, broken.is_format = "half", lambda path: False
    with pytest.raises(ValueError, match="half_format.*has no read"):
        formats.register(broken)


def test_each_built_in_format_is_found_by_content_not_by_name(tmp_path):
    """A bag folder, an MCAP file, a zip export, a workbook zip, a TDMS, a WAV and a CSV, each under a misleading
    name: the registry names each by what it holds."""
    cases = {}
    (tmp_path / "bagdir").mkdir()
    (tmp_path / "bagdir" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    cases["bagdir"] = "bag"
    (tmp_path / "a.csv").write_bytes(b"\x89MCAP0\r\n")
    cases["a.csv"] = "bag"
    with zipfile.ZipFile(tmp_path / "b.xlsx", "w") as z:
        z.writestr("Accelerometer.csv", "time,x,y,z\n")
    cases["b.xlsx"] = "export"
    with zipfile.ZipFile(tmp_path / "c.zip", "w") as z:
        z.writestr("xl/workbook.xml", "<workbook/>")
    cases["c.zip"] = "excel"
    (tmp_path / "d.wav").write_bytes(b"TDSm" + bytes(28))
    cases["d.wav"] = "tdms"
    (tmp_path / "e.tdms").write_bytes(b"RIFF\0\0\0\0WAVEfmt ")
    cases["e.tdms"] = "wav"
    (tmp_path / "f.mcap").write_text("t,a\n0,1\n")
    cases["f.mcap"] = "text"
    (tmp_path / "folder").mkdir()
    cases["folder"] = "export"
    assert {name: formats.kind(tmp_path / name) for name in cases} == cases
    assert [m.NAME for m in formats.registry()] == list(formats.BUILTIN)
