"""The console scripts' entry points: Ctrl-C is one line and exit 130 from the first import on.

Each console script installs a SIGINT handler when it imports this module (and each entry point again), before
it imports its command (numpy, rclpy, ...): a Ctrl-C while Python is still importing leaves at once with one
line, since nothing has been opened or written yet. Before this module runs, the interpreter is still starting
(site, the package lookup): a SIGINT there is Python's own. The
command itself then runs under Python's own handler (KeyboardInterrupt), so that what it writes under a
temporary name is removed on the way out before its own one line (``wc_vibration.cli.main``, the nodes'
``main``).
"""

from __future__ import annotations

import os
import signal
import sys
from typing import NoReturn

from .exits import EXIT_INTERRUPTED, interrupted_line


def _starting(prog: str) -> None:
    def leave(signum, frame) -> None:  # noqa: ARG001 - a signal handler's signature
        os.write(2, interrupted_line(prog).encode())
        os._exit(EXIT_INTERRUPTED)

    signal.signal(signal.SIGINT, leave)


def _started() -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)


#: The console scripts (setup.py) and the entry point each runs.
SCRIPTS = ("wc-vibration", "vibration_node", "bag_replay")
if os.path.basename(sys.argv[0] if sys.argv else "") in SCRIPTS:
    # Run as a console script, which imports this module first: Ctrl-C is ours from this import on, before the
    # entry point is even called. (Imported from anywhere else, nothing is installed.)
    _starting(os.path.basename(sys.argv[0]))


def wc_vibration() -> NoReturn:
    """``wc-vibration``."""
    _starting("wc-vibration")
    from .cli import console_main

    _started()
    console_main()


def vibration_node() -> None:
    """``vibration_node`` (``ros2 run wc_vibration vibration_node``)."""
    _starting("vibration_node")
    from .nodes.vibration.node import main

    _started()
    sys.exit(main())


def bag_replay() -> None:
    """``bag_replay`` (``ros2 run wc_vibration bag_replay``)."""
    _starting("bag_replay")
    from .nodes.bag_replay import main

    _started()
    sys.exit(main())
