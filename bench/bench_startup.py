"""Command-line start-up (``make bench``): ``wc-vibration --help`` and the quick commands against a bare
``python -c "import numpy"``, best of several runs each, interleaved so a busy moment hits both alike.

A command line is started many times a day; its start should cost little more than Python and numpy (target:
within 2x of the bare numpy import). Every command imports what it needs (scipy, pyarrow, matplotlib, rclpy,
dask, the readers) when it runs, not at start-up: ``python -X importtime -c "import wc_vibration.cli"`` shows
what is left.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))

from bench_node import print_table  # noqa: E402

BIN = Path(sys.executable).parent
RUNS = 7


def _seconds(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - start


def main() -> None:
    commands = {
        "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
        "wc-vibration --help": [str(BIN / "wc-vibration"), "--help"],
        "wc-vibration cushions": [str(BIN / "wc-vibration"), "cushions"],
        "wc-vibration compare --help": [str(BIN / "wc-vibration"), "compare", "--help"],
    }
    best = {name: float("inf") for name in commands}
    for _ in range(RUNS):
        for name, cmd in commands.items():
            best[name] = min(best[name], _seconds(cmd))
    base = best["python -c 'import numpy'"]
    rows = [("python -c 'import numpy' [s]", f"{base:.3f}", "(the reference)")]
    for name in list(commands)[1:]:
        rows.append((f"{name} [s]", f"{best[name]:.3f}", ""))
        rows.append((f"{name} / numpy import", f"{best[name] / base:.2f}x", "<= 2x"))
    print(f"Command-line start-up, best of {RUNS} runs each, interleaved")
    print_table(rows)


if __name__ == "__main__":
    main()
