"""The command line run inside the test process: ``wc_vibration.cli.main`` with its output captured.

A subprocess per command costs ~2 s of interpreter start and imports (numpy, scipy.signal, rosbags) before the
command does anything; most tests check what a command computes and prints, which is the same in-process. The
console scripts themselves (start-up, Ctrl-C, a closed pipe, the config search from another directory, Dask
clusters, other BLAS kernels) are tested as subprocesses (test_cli, test_interrupt, test_config_cwd,
test_study).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
from collections.abc import Iterable
from pathlib import Path

from wc_vibration import cli


def run_cli(args: Iterable[object], cwd: str | Path | None = None) -> subprocess.CompletedProcess:
    """``wc-vibration ARGS`` in this process: exit code, stdout and stderr as a finished subprocess has them."""
    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            if cwd is not None:
                os.chdir(cwd)
            code = cli.main(argv)
        except SystemExit as done:  # argparse: --help, a usage error
            code = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
        finally:
            os.chdir(here)
    return subprocess.CompletedProcess(["wc-vibration", *argv], code, out.getvalue(), err.getvalue())
