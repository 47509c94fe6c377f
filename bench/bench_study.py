"""Studies (``make bench``): cases per second serially and on a local Dask cluster, the study machinery's
overhead against a bare loop, and one long ride x 7 cushions split into reading and integrating.

- Rate: the same cases (the default course at two seeds, a grid of cushions and the presets, two occupants)
  through ``study.run`` serially and on a local cluster of 2 worker processes; the rate counts from the first
  task submitted (the cluster's start-up is printed beside it). Target >= 1.7x serial on this 2-core machine.
- Overhead: ``study.run`` serially (planning, one read per task, Parquet part files) against a bare in-process
  loop computing the same figures (one excitation read per source). Target <= 10 %.
- Long ride: a course bag of ``--ride-minutes`` at 1 kHz (generated once with ``wc-vibration profile``)
  through ``wc-vibration study --workers 0`` with the 7 presets, end to end, and the split between reading the
  topic and integrating + weighting the 7 cushions. Both grow linearly with the ride (bench_long.py shows it),
  so an hour is 60 / minutes times that.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))

from bench_node import print_table  # noqa: E402

EXE = Path(sys.executable).with_name("wc-vibration")


def _study_file(folder: Path, grid_n: int) -> Path:
    path = folder / "bench_study.yaml"
    path.write_text(yaml.safe_dump({
        "name": "bench", "cushions": {"names": ["presets"], "grid": {"damping": [300, 2000, grid_n],
                                                                     "stiffness": [25000, 200000, grid_n]}},
        "occupants": ["paper", {"name": "heavy", "body_mass_kg": 100}],
        "excitations": [{"name": "course", "course": "default", "seeds": [2012, 2013]}]}), encoding="utf-8")
    return path


def _timed_run(spec, out: Path, execute) -> tuple[float, int]:
    from wc_vibration.offline import results, study

    store = results.ResultStore(out, spec, resume=False)
    start = time.perf_counter()
    summary = study.run(spec, store, execute)
    return time.perf_counter() - start, summary.written


def rate_and_overhead(folder: Path, grid_n: int) -> list[tuple[str, str, str]]:
    from wc_vibration.offline import comparison, study, study_file

    spec = study_file.load(_study_file(folder, grid_n))
    spec = study_file.Study(**{**spec.__dict__, "grid": None})  # phase 1 only: the same cases in every run
    cases = study.all_cases(spec)

    def bare_loop() -> float:  # read once per source, then every case of it; one BLAS thread, as every task
        from threadpoolctl import threadpool_limits

        start = time.perf_counter()
        with threadpool_limits(limits=1, user_api="blas"):
            for source in spec.sources:
                exc = comparison.course_excitation(source.course)
                for src, occ, cushion in cases:
                    if src is source:
                        comparison.figures(exc, cushion, "ground", "accel", spec.hours, overrides=occ.overrides())
        return time.perf_counter() - start

    bares, serials = [], []
    for rep in range(2):  # interleaved, best of two each: the machine's noise hits both alike
        bares.append(bare_loop())
        serial, n = _timed_run(spec, folder / f"serial{rep}.parquet", study.run_serial)
        serials.append(serial)
    bare, serial = min(bares), min(serials)
    start = time.perf_counter()
    with study.dask_client(None, 2) as client:
        client.wait_for_workers(2)
        startup = time.perf_counter() - start
        # the workers' first tasks import and warm what the serial runs had warm already: one untimed run first
        warm, _ = _timed_run(spec, folder / "warm.parquet", lambda tasks: study.run_on(client, tasks))
        local, n_local = _timed_run(spec, folder / "local.parquet", lambda tasks: study.run_on(client, tasks))
    tasks = study.plan(spec, cases)
    return [
        ("cases (course 60 s x 2 seeds x 2 occupants x cushions)", f"{n} in {len(tasks)} tasks "
         f"({n / len(tasks):.0f} cases, {serial / len(tasks):.2f} s each)", ""),
        ("bare in-process loop (best of 2)", f"{bare:.1f} s = {len(cases) / bare:.1f} cases/s", ""),
        ("study serially (--workers 0; best of 2, interleaved)", f"{serial:.1f} s = {n / serial:.1f} cases/s; overhead "
         f"{100 * (serial / bare - 1):+.1f} %", "<= 10 %"),
        ("study on a local cluster, 2 warm workers", f"{local:.1f} s = {n_local / local:.1f} cases/s = "
         f"{serial / local:.2f}x serial (start-up {startup:.1f} s, first run {warm:.1f} s)", ">= 1.7x"),
    ]


def long_ride(folder: Path, minutes: float) -> list[tuple[str, str, str]]:
    from wc_vibration.core import cushions
    from wc_vibration import recordings
    from wc_vibration.offline import comparison

    bag = folder / f"ride_{minutes:g}min"
    start = time.perf_counter()
    subprocess.run([str(EXE), "profile", "--out", str(bag), "--speed", f"{1.0 / minutes:.6g}"], check=True,
                   capture_output=True)
    made = time.perf_counter() - start
    spec = folder / "ride.yaml"
    spec.write_text(yaml.safe_dump({"name": "ride", "cushions": {"names": ["presets"]}, "excitations": [
        {"name": "ride", "bags": [bag.name], "topic": "/wrc/ground_accel", "input_type": "accel"}]}),
        encoding="utf-8")
    start = time.perf_counter()
    subprocess.run([str(EXE), "study", str(spec), "--out", str(folder / "ride.parquet"), "--workers", "0"],
                   check=True, capture_output=True)
    end_to_end = time.perf_counter() - start
    start = time.perf_counter()
    exc = recordings.topic(bag, "/wrc/ground_accel", "accel")
    read = time.perf_counter() - start
    start = time.perf_counter()
    for name in cushions.preset_names():
        comparison.figures(exc, name)
    integrate = time.perf_counter() - start
    scale = 60.0 / minutes
    return [
        (f"ride of {minutes:g} min at 1 kHz ({exc.values.size:,} samples; bag made in {made:.0f} s)",
         f"study x 7 presets end to end {end_to_end:.1f} s", ""),
        ("  of which reading the topic / integrating + weighting 7 cushions",
         f"{read:.2f} s / {integrate:.2f} s ({100 * read / (read + integrate):.0f} % reading)", ""),
        ("  so a 1-hour ride x 7 cushions", f"~{end_to_end * scale:.0f} s end to end "
         f"(reading {read * scale:.0f} s, integrating {integrate * scale:.0f} s)", ""),
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=8, help="grid points per axis (default 8)")
    parser.add_argument("--ride-minutes", type=float, default=10.0, help="long ride length (default 10)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = rate_and_overhead(Path(tmp), args.grid) + long_ride(Path(tmp), args.ride_minutes)
    print("studies (bench/bench_study.py)")
    print_table(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
