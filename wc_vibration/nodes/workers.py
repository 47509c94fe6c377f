"""The node's worker processes: spawned, at the lowest CPU priority, deaf to Ctrl-C.

Spawned, not forked: the node runs DDS threads, which a fork would copy half-way. A terminal's Ctrl-C (and
``ros2 run``/``ros2 launch``'s) reaches the whole process group, workers included: a worker that took it would
print its own traceback, so workers ignore SIGINT and the node ends them when it shuts down.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor


def worker_init() -> None:
    """In the worker process: run at the lowest CPU priority, so that on a busy machine a fit or a page takes
    longer rather than the node dropping samples; leave Ctrl-C to the node, which shuts the pool down. (BLAS is
    single-threaded there already: the variables set by :mod:`wc_vibration.nodes` are inherited.)"""
    import os
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.nice(19)


def spawn_pool() -> ProcessPoolExecutor:
    """One worker process, spawned, started by :func:`worker_init`."""
    return ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                               initializer=worker_init)
