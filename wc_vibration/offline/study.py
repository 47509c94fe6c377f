"""``wc-vibration study``: every (excitation, occupant, cushion) case of a study file, on Dask or serially.

Work is cut into tasks of one excitation and many (occupant, cushion) cases: the excitation is read (or
generated) once per task and integrated for each case there. Tasks run on a ``dask.distributed`` cluster
(a local one on 127.0.0.1 by default, or an existing one by its scheduler address) or in-process, serially;
the numbers are the same either way, because every case is computed by the same function on the same inputs.
Each finished task's rows are written at once as their own Parquet part file of the results folder, so an
interrupted study keeps what it did and ``--resume`` goes on from there. A case that fails (a corrupt bag, a
missing topic) is a row with its error; the others go on.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from .. import __version__
from ..core import cushions
from ..core.errors import WcVibrationError
from ..core.occupants import Occupant
from .study_file import TEXT_METRICS, Source, Study, grid_cushion
from .errors import StudyError

#: Measured on this 2-core machine (bench/bench_study.py, docs/benchmarks.md): one case costs about 0.18 us per
#: sample on a 60 s course with BLAS on one thread (0.4 us before, on two); generating a course 0.2 us and
#: reading a bag topic about 0.5 us per sample. A task should carry about TARGET_TASK_S of work (the
#: scheduler's cost, 1.6 ms a task, is then 0.3 %; tasks of a second balanced 2 workers worse, 1.64x against
#: 1.99x) and its reading at most READ_SHARE of it.
CASE_S_PER_SAMPLE = 0.18e-6
READ_S_PER_SAMPLE = {"course": 0.2e-6, "bag": 0.5e-6, "file": 0.5e-6}
TARGET_TASK_S = 0.5
READ_SHARE = 0.1
OK, FAILED = "ok", "error"
OPTIMUM_PREFIX = "optimum"


@dataclass(frozen=True)
class Task:
    """One excitation and the (occupant, cushion) cases to integrate on it."""

    source: Source
    cases: tuple[tuple[Occupant, cushions.Cushion], ...]
    metrics: tuple[str, ...]
    hours: float
    study_sha256: str
    max_static_deflection_m: float | None = None
    cushion_set: str = "simulation"


def case_id(source: Source, occupant: Occupant, cushion: cushions.Cushion) -> str:
    """The stable identity of a case: excitation | occupant | cushion."""
    return f"{source.id}|{occupant.name}|{cushion.name}"


def cushion_kind(cushion: cushions.Cushion) -> str:
    """``preset``, ``grid``, ``optimum`` or the cushion library file it came from."""
    if cushion.source in ("grid", OPTIMUM_PREFIX):
        return cushion.source
    return "preset" if cushion.source in {f"config/{f}" for f in cushions.SETS.values()} else cushion.source


def chunk_size(source: Source, n_cases: int, fixed: int | None = None) -> int:
    """Cases per task for ``source``: about TARGET_TASK_S of work, reading at most READ_SHARE of it."""
    if fixed:
        return max(1, min(fixed, n_cases))
    samples = max(source.samples, 1000)
    case_s = CASE_S_PER_SAMPLE * samples
    read_s = READ_S_PER_SAMPLE[source.kind] * samples
    size = max(math.ceil(TARGET_TASK_S / case_s), math.ceil(read_s / (READ_SHARE * case_s)))
    return max(1, min(size, n_cases))


def plan(study: Study, cases: Sequence[tuple[Source, Occupant, cushions.Cushion]]) -> list[Task]:
    """Tasks for ``cases``: grouped by excitation, in chunks of :func:`chunk_size`."""
    by_source: dict[str, list] = {}
    sources: dict[str, Source] = {}
    for source, occ, cushion in cases:
        by_source.setdefault(source.id, []).append((occ, cushion))
        sources[source.id] = source
    tasks = []
    for sid, pairs in by_source.items():
        size = chunk_size(sources[sid], len(pairs), study.cushions_per_task)
        for lo in range(0, len(pairs), size):
            tasks.append(Task(sources[sid], tuple(pairs[lo:lo + size]), study.metrics, study.hours, study.sha256,
                              study.max_static_deflection_m, study.cushion_set))
    return tasks


def all_cases(study: Study) -> list[tuple[Source, Occupant, cushions.Cushion]]:
    """Every (excitation, occupant, cushion) of the study, in file order."""
    return [(s, o, c) for s in study.sources for o in study.occupants for c in study.cushions]


def _load(source: Source):
    from ..recordings import read
    from .comparison import course_excitation

    if source.kind == "course":
        return course_excitation(source.course)
    return read(source.spec())


def _message(err: BaseException) -> str:
    if isinstance(err, WcVibrationError):
        return str(err)
    return f"{type(err).__name__}: {err}"


def _base_row(task: Task, occ: Occupant, cushion: cushions.Cushion) -> dict[str, Any]:
    s = task.source
    return {"case_id": case_id(s, occ, cushion), "status": OK, "error": "", "set": s.set, "excitation": s.id,
            "kind": s.kind, "path": s.path, "topic": s.topic, "input_type": s.input_type, "point": s.point,
            "recorded_on": s.recorded_on,
            "course": s.course_file, "speed_m_s": float(s.speed_m_s), "seed": int(s.seed), "samples": 0,
            "duration_s": math.nan, "occupant": occ.name, "seated_mass_kg": occ.seated_mass_kg,
            "body_mass_kg": occ.body_mass_kg, "occupant_scale": occ.scale, "cushion": cushion.name,
            "cushion_label": cushion.label, "cushion_kind": cushion_kind(cushion), "damping": cushion.damping,
            "stiffness": cushion.stiffness, "mass": cushion.mass, "hours": task.hours, "gap_restarts": 0,
            "max_static_deflection_m": (math.nan if task.max_static_deflection_m is None
                                        else task.max_static_deflection_m),
            **{m: (None if m in TEXT_METRICS else math.nan) for m in task.metrics},
            "package_version": __version__, "study_sha256": task.study_sha256}



def run_task(task: Task) -> list[dict[str, Any]]:
    """Every case of ``task`` as a row; never raises (a failure is recorded in the rows it concerns).

    BLAS runs on one thread here wherever the task runs: Dask's workers start with one (its nanny sets
    OPENBLAS_NUM_THREADS=1), and a BLAS on more threads sums in another order, so the same case would differ in
    its last bits between a serial run and a cluster, and the optimum refined from the grid in its 7th digit.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _run_task(task)


def _run_task(task: Task) -> list[dict[str, Any]]:
    from .comparison import drive, figures

    try:
        exc = _load(task.source)
    except Exception as err:  # noqa: BLE001 - any failure of this excitation is its cases' error
        return [{**_base_row(task, o, c), "status": FAILED, "error": _message(err)} for o, c in task.cases]
    source = task.source
    through = cushions.presets(task.cushion_set)[source.recorded_on] if source.recorded_on else None
    drives: dict[str, Any] = {}  # per occupant: a frame recording is inverted through the occupant's own model
    rows = []
    for occ, cushion in task.cases:
        row = _base_row(task, occ, cushion)
        if occ.name not in drives:
            try:
                drives[occ.name] = drive(exc, source.point, source.input_type, through, occ.overrides() or None)
            except Exception as err:  # noqa: BLE001 - an excitation that cannot drive the model fails its cases
                drives[occ.name] = err
        how = drives[occ.name]
        if isinstance(how, Exception):
            rows.append({**row, "status": FAILED, "error": _message(how)})
            continue
        row["point"] = how.point
        try:
            fig = figures(how.excitation, cushion, how.point, how.input_type, task.hours, overrides=occ.overrides())
        except Exception as err:  # noqa: BLE001
            row.update(status=FAILED, error=_message(err))
        else:
            row.update(samples=int(exc.values.size), duration_s=fig["duration_s"], gap_restarts=fig["gap_restarts"],
                       **{m: fig[m] for m in task.metrics})
        rows.append(row)
    return rows


# --- where tasks run -------------------------------------------------------------------------------------------

def run_serial(tasks: Iterable[Task]) -> Iterator[list[dict]]:
    """Tasks one after another in this process (``--workers 0``)."""
    for task in tasks:
        yield run_task(task)


def run_on(client, tasks: Sequence[Task]) -> Iterator[list[dict]]:
    """Tasks on a ``distributed.Client``, yielded as they finish; a task lost on a worker is its cases' error."""
    from distributed import as_completed

    futures = {client.submit(run_task, task, pure=False): task for task in tasks}
    try:
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as err:  # noqa: BLE001 - e.g. a worker that died under the task
                task = futures[future]
                yield [{**_base_row(task, o, c), "status": FAILED, "error": f"task lost: {_message(err)}"}
                       for o, c in task.cases]
    finally:
        client.cancel(list(futures))


def _worker_check(paths: list[str]) -> dict[str, Any]:
    from .. import __version__ as version

    return {"version": version, "missing": [p for p in paths if not os.path.exists(p)]}


def quiet_dask() -> None:
    """Silence every dask.distributed logger of this process (the local cluster's scheduler and nannies): closing
    a cluster with tasks in flight, after a Ctrl-C, logs lost-data tracebacks that say nothing to a user."""
    import logging

    for name in list(logging.root.manager.loggerDict):
        if name.split(".")[0] in ("distributed", "dask"):
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator:
    """A client of the cluster at ``scheduler``, or of a local cluster of ``workers`` processes on 127.0.0.1.

    The local cluster (scheduler, nannies, workers) listens on 127.0.0.1 only and starts no dashboard.
    """
    import logging

    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as err:
            raise StudyError(f"cannot reach the Dask scheduler at {scheduler} ({err})") from None
        try:
            yield client
        finally:
            client.close()
        return
    import signal

    # The worker processes start with SIGINT ignored (a disposition a new process inherits): Ctrl-C in the
    # terminal reaches the whole process group, and only this process is to act on it (stop the run, keep what
    # is written, close the cluster) instead of every worker printing its traceback.
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Dask starts its workers with MALLOC_TRIM_THRESHOLD_ set, which turns off glibc's adaptive mmap threshold:
    # every large numpy array of a case is then a fresh mmap whose pages fault on first touch, and a worker ran
    # these cases at half the speed of this process (bench_study). One BLAS thread, as Dask sets it, stays.
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            # CRITICAL, not ERROR: a worker whose heartbeat is in flight when a Ctrl-C closes the scheduler
            # logs an ERROR with a traceback (seen here, 2 runs in 13 beside a busy test); a task's own failure
            # comes back to the client as its exception either way
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None, silence_logs=logging.CRITICAL)
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def check_workers(client, study: Study) -> int:
    """Every worker must run this package version and see every bag of the study; returns the worker count."""
    answers = client.run(_worker_check, study.input_paths())
    if not answers:
        raise StudyError("the Dask cluster has no workers")
    for address, answer in sorted(answers.items()):
        if answer["version"] != __version__:
            raise StudyError(f"worker {address} runs wc_vibration {answer['version']}, this is {__version__}")
        if answer["missing"]:
            raise StudyError(f"worker {address} cannot see {answer['missing'][0]} (bags and recordings must be on "
                             "storage every worker reads, at the same path)")
    return len(answers)


# --- the study ------------------------------------------------------------------------------------------------

@dataclass
class Summary:
    """What a run did: cases of the study, written now, skipped (already there), failed, seconds."""

    total: int = 0
    written: int = 0
    skipped: int = 0
    failed: int = 0
    seconds: float = 0.0
    interrupted: bool = False
    errors: list[str] = field(default_factory=list)


def optimum_cases(study: Study, table) -> list[tuple[Source, Occupant, cushions.Cushion]]:
    """The refined optimum of each (excitation set, occupant) of a grid study, as cases on the set's rides.

    Refined on one BLAS thread, as every case is computed (:func:`run_task`): the optimum's digits then depend
    only on the table, never on the process that refines it.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _optimum_cases(study, table)


def _optimum_cases(study: Study, table) -> list[tuple[Source, Occupant, cushions.Cushion]]:
    from .design_map import refine, surface

    if study.grid is None:
        return []
    out = []
    for set_name in study.sets:
        for occ in study.occupants:
            plane = surface(table, set_name, occ.name, "seat_vdv")
            if plane is None:
                continue
            limit = study.max_static_deflection_m
            best = refine(plane, study.grid.spacing, None if limit is None else occ.min_stiffness(limit))
            if best is None:
                continue
            cushion = grid_cushion(best.damping, best.stiffness, study.grid.mass, OPTIMUM_PREFIX)
            out += [(s, occ, cushion) for s in study.sources if s.set == set_name]
    return out


def run(study: Study, store, execute: Callable[[Sequence[Task]], Iterator[list[dict]]],
        progress: Callable[[int, int, int], None] | None = None, stop=None) -> Summary:
    """Run every case of ``study`` not yet in ``store`` (a :class:`~.results.ResultStore`) through ``execute``.

    Rows are written as tasks finish. A grid study runs in two phases: the grid (and named cushions), then the
    refined optimum of each (excitation set, occupant) on that set's excitations. Ctrl-C ends the run with
    ``interrupted`` set; what was written stays. ``stop`` (a ``threading.Event``) is the same request made
    another way, checked after every finished task: a Ctrl-C that some library swallowed still stops the run.
    """
    summary = Summary()
    start = time.perf_counter()
    done = store.done()
    try:
        for phase in (0, 1):
            wanted = all_cases(study) if phase == 0 else optimum_cases(study, store.read())
            summary.total += len(wanted)
            pending = [c for c in wanted if case_id(*c) not in done]
            summary.skipped += len(wanted) - len(pending)
            if not pending:
                continue
            finished = 0
            for rows in execute(plan(study, pending)):
                if stop is not None and stop.is_set():
                    raise KeyboardInterrupt
                store.write(rows)
                finished += len(rows)
                summary.written += len(rows)
                for row in rows:
                    if row["status"] != OK:
                        summary.failed += 1
                        summary.errors.append(f"{row['case_id']}: {row['error']}")
                if progress:
                    progress(finished, len(pending), summary.failed)
            done = store.done()
            if stop is not None and stop.is_set():
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        summary.interrupted = True
    summary.seconds = time.perf_counter() - start
    return summary

