"""The nodes' worker processes and the futures they hand back: spawned, at the lowest CPU priority, deaf to Ctrl-C.

Spawned, not forked: the node runs DDS threads, which a fork would copy half-way. A terminal's Ctrl-C (and
``ros2 run``/``ros2 launch``'s) reaches the whole process group, workers included: a worker that took it would
print its own traceback, so workers ignore SIGINT and the node ends them when it shuts down
(:meth:`Workers.shutdown`). A service's coroutine waits for a worker's result with :func:`result_of`, which
resumes it on the executor's thread.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import Future as JobFuture
from concurrent.futures import ProcessPoolExecutor
from typing import Any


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


class Workers:
    """A node's worker processes by purpose (``calibration``, ``report``), each one process spawned on first use."""

    def __init__(self) -> None:
        self._pools: dict[str, ProcessPoolExecutor] = {}

    def pool(self, purpose: str) -> ProcessPoolExecutor:
        """The worker of ``purpose``, spawned now if it is not running yet."""
        if purpose not in self._pools:
            self._pools[purpose] = spawn_pool()
        return self._pools[purpose]

    def shutdown(self) -> None:
        """End every worker, waiting for the job it runs (cancelling queued ones). Waited for: after
        ``shutdown(wait=False)`` CPython 3.11's exit hook can write to a pool's closed wake-up pipe and print a
        traceback (seen here); the workers ignore Ctrl-C, so this waits one job at most."""
        for pool in self._pools.values():
            pool.shutdown(wait=True, cancel_futures=True)
        self._pools.clear()


async def result_of(job: JobFuture, executor: Any) -> Any:
    """Await a worker's ``job`` from a service coroutine running on ``executor``: the coroutine resumes on the
    executor's thread once the job is done (a done callback on the rclpy future wakes the executor)."""
    from rclpy.task import Future

    done = Future(executor=executor)
    done.add_done_callback(lambda _f: None)
    job.add_done_callback(lambda j: done.set_result(j))
    await done
    return job.result()
