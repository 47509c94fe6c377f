"""WAV files, through scipy.io.wavfile (imported when a file is read).

The file's rate; integer or float samples of 1 or 3 channels times ``--scale`` (the calibration factor from the raw
value to ``--accel-unit``, default m/s^2), which meters and DAQs leave to the user: a WAV without ``--scale`` is
refused, naming the factor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...core.units import ACCEL_SCALE
from .. import clocks
from ..channels import finish
from ..probe import head
from ..record import Record
from ..errors import RecordError

NAME = "wav"


def is_format(path: Path) -> bool:
    """A RIFF (or RF64) file of WAVE form."""
    lead = head(path, 12)
    return lead[:4] in (b"RIFF", b"RF64") and lead[8:12] == b"WAVE"


def read(spec) -> Record:
    """The record of a WAV file's channels times ``--scale``."""
    return finish(spec, *readings(spec))


def readings(spec) -> tuple:
    """What :func:`~.tdms.readings` gives, of a WAV file."""
    import scipy.io.wavfile

    path = Path(spec.path)
    try:
        rate, data = scipy.io.wavfile.read(path)
    except (ValueError, OSError, EOFError) as err:
        raise RecordError(f"{path}: not a readable WAV file ({err})") from None
    data = data.reshape(data.shape[0], -1)
    n, k = data.shape
    names = [f"channel {j + 1}" for j in range(k)]
    if spec.columns:
        picked = [_channel(path, ref, k) for ref in spec.columns]
    elif k in (1, 3):
        picked = list(range(k))
    else:
        raise RecordError(f"{path}: {k} channels: choose with --columns N (the vertical) or --columns X,Y,Z (1-based "
                          f"channel numbers, e.g. --columns 1,2,3)")
    if spec.scale is None:
        kind = f"{data.dtype.kind}{8 * data.dtype.itemsize}"
        raise RecordError(f"{path}: a WAV holds raw values ({kind}); give --scale FACTOR, the calibration factor from "
                          "one raw unit to --accel-unit (default m/s^2), e.g. --scale 0.001 for a channel in mm/s^2")
    unit = "m/s2" if spec.accel_unit == "auto" else spec.accel_unit
    scale = spec.scale_factor * ACCEL_SCALE[unit]
    readings = np.empty((n, len(picked)), order="F")
    for j, c in enumerate(picked):
        readings[:, j] = data[:, c]
    notes = [f"WAV: {k} channel(s) of {data.dtype}, {rate} Hz; channels {', '.join(str(c + 1) for c in picked)}"
             + (" as x, y, z (in channel order; --columns to choose)" if len(picked) == 3 and not spec.columns else ""),
             f"acceleration: raw x {spec.scale_factor:g} in {unit} (--scale)"]
    stamps = clocks.uniform_ns(n, rate)
    source = f"{path} [{','.join(names[c] for c in picked)}]"
    return source, stamps, readings, [names[c] for c in picked], notes, [], scale


def _channel(path: Path, ref: str, k: int) -> int:
    digits = ref.lower().replace("channel", "").replace("ch", "").strip()
    if digits.isdigit() and 1 <= int(digits) <= k:
        return int(digits) - 1
    raise RecordError(f"{path}: --columns: no channel {ref!r}; the file has channels 1 to {k}")
