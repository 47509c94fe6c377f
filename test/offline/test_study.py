"""Studies: the study file, cases equal to ``compare``, serial = local cluster = a separately started cluster,
resume after Ctrl-C, failing cases, bad study files, and the figures."""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from harness import run_cli
from wc_vibration import recordings
from wc_vibration.offline import course_bag as recording
from wc_vibration.core import cushions, occupants, profiles
from wc_vibration.core.config import load_yaml
from wc_vibration.offline import comparison, results, study, study_file
from wc_vibration.offline.design_map import Plane, refine

CLI = [sys.executable, "-m", "wc_vibration.cli"]
VENV_BIN = Path(sys.executable).parent
THREE = ["jay_j2_deep_contour", "meridian_wave", "roho_high_profile"]
SHORT = {"course": {"seed": 5, "rate_hz": 500.0}, "segments": [
    {"name": "concrete", "surface": "B", "length_m": 6},
    {"name": "sill", "obstacle": "threshold", "length_m": 2},
    {"name": "asphalt", "surface": "C", "length_m": 4}]}


@pytest.fixture(scope="module")
def rides(tmp_path_factory) -> Path:
    """Two recorded rides (mcap bags of a short course, two seeds) in one folder."""
    folder = tmp_path_factory.mktemp("rides")
    for seed in (5, 6):
        course = profiles.parse_course({**SHORT, "course": {**SHORT["course"], "seed": seed}}, "short")
        recording.write_profile_bag(profiles.generate(course), folder / f"ride_{seed}", "mcap", "")
    return folder


def _write(path: Path, content: dict) -> Path:
    path.write_text(yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    return path


def _small_study(folder: Path, rides: Path) -> Path:
    return _write(folder / "small.yaml", {
        "name": "small", "cushions": {"names": THREE},
        "occupants": ["paper", {"name": "heavy", "body_mass_kg": 100}],
        "excitations": [{"name": "rides", "bags": [str(rides / "ride_*")], "topic": "/wrc/ground_accel",
                         "input_type": "accel"}],
        "metrics": list(study_file.METRICS), "hours": 4})


def _cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=timeout)


def _here(*args: str) -> subprocess.CompletedProcess:
    """The CLI in this process (serial studies, refusals): what it computes and says is the same; the paths a
    study promises identical numbers on (a fresh process, Dask clusters, another BLAS kernel) use :func:`_cli`."""
    return run_cli(args)


def _rows(path: Path) -> list[dict]:
    return results.read(path).to_pylist()


def _same(a: object, b: object) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _hand_scaled_overrides(body_mass_kg: float) -> dict[str, float]:
    """The occupant rule worked by hand from config/model.yaml (not through core/occupants.py)."""
    raw = load_yaml("model.yaml")
    s = body_mass_kg * raw["occupant"]["seated_fraction"] / sum(raw["masses"][m] for m in ("m5", "m6", "m7", "m8"))
    table = {**raw["masses"], **raw["damping"], **raw["stiffness"]}
    body = ["m5", "m6", "m7", "m8", "c5", "c6", "c7", "c8", "c75", "k5", "k6", "k7", "k8", "k75"]
    return {k: table[k] * s for k in body}


def _close(a: object, b: object) -> bool:
    """Equal, or floats equal to 1e-12 relative: for figures computed once by a study (one BLAS thread, as it
    fixes for itself) and once by ``compare`` in this process (BLAS on every core). The same sums taken in
    another order differ in their last bits on some CPUs' kernels (Haswell: 2e-16 of an MTVV); anything
    larger is a real difference."""
    if isinstance(a, float) and isinstance(b, float) and not (math.isnan(a) or math.isnan(b)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300)
    return _same(a, b)


def test_small_study_gives_one_row_per_case_equal_to_compare(tmp_path, rides):
    """Each case of a study is the figure ``compare`` gives for that ride, cushion and occupant (to 1e-12:
    :func:`_close`); a heavier occupant sits at a lower resonance; the study file travels in the Parquet."""
    spec = _small_study(tmp_path, rides)
    run = _cli("study", str(spec), "--out", str(tmp_path / "r.parquet"), "--workers", "0")
    assert run.returncode == 0, run.stderr
    rows = _rows(tmp_path / "r.parquet")
    assert len(rows) == 12 and len({r["case_id"] for r in rows}) == 12
    assert {r["status"] for r in rows} == {"ok"}
    assert {r["package_version"] for r in rows} == {"0.1.0"}
    for bag in sorted(rides.glob("ride_*")):
        exc = recordings.topic(bag, "/wrc/ground_accel", "accel")
        expected = {r["cushion"]: r for r in comparison.compare(exc, THREE, daily_hours=4)}
        for name in THREE:
            heavy = comparison.figures(exc, name, daily_hours=4, overrides=_hand_scaled_overrides(100))
            for occ, want in (("paper", expected[name]), ("heavy", heavy)):
                got = next(r for r in rows if r["path"] == str(bag) and r["occupant"] == occ and r["cushion"] == name)
                for metric in study_file.METRICS:
                    assert _close(got[metric], want[metric]), (bag.name, occ, name, metric)
                assert got["samples"] == exc.values.size
    heavy_rows = [r for r in rows if r["occupant"] == "heavy"]
    assert all(r["seated_mass_kg"] == pytest.approx(75.0) for r in heavy_rows)
    # a heavier occupant on the same cushion sits at a lower seat resonance
    for name in THREE:
        f = {r["occupant"]: r["f_res_hz"] for r in rows if r["cushion"] == name}
        assert f["heavy"] < f["paper"]
    meta = pq.read_schema(next((tmp_path / "r.parquet").glob("part-*.parquet"))).metadata
    assert meta[b"wc_vibration.study"].decode() == spec.read_text()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(cmd: list[str], log: Path) -> subprocess.Popen:
    with open(log, "w") as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    """SIGINT the process group, SIGKILL if needed; then nothing of the group may be left."""
    for sig, wait in ((signal.SIGINT, 20), (signal.SIGKILL, 10)):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
        except ProcessLookupError:
            break
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGKILL)
    raise AssertionError(f"processes of group {proc.pid} outlived the test")


def _listening(pids: list[int]) -> list[str]:
    import psutil

    out = []
    for pid in pids:
        try:
            proc = psutil.Process(pid)
            for p in [proc] + proc.children(recursive=True):
                out += [c.laddr.ip for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
        except psutil.NoSuchProcess:
            pass
    return out


def _other_kernel() -> str | None:
    """An OpenBLAS kernel other than the one this CPU gets (OPENBLAS_CORETYPE), that this CPU can run."""
    import numpy as np  # noqa: F401 - loads OpenBLAS, so that threadpoolctl sees it
    from threadpoolctl import threadpool_info

    native = {i["architecture"] for i in threadpool_info() if i.get("internal_api") == "openblas"}
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    for kernel, needs in (("Haswell", " avx2"), ("Sandybridge", " avx"), ("Nehalem", " sse4_2")):
        if kernel not in native and needs in flags:
            return kernel
    return None


@pytest.mark.parametrize("kernel", ["native", "other"])
def test_serial_local_cluster_and_separate_cluster_give_identical_tables(tmp_path, rides, kernel, monkeypatch):
    """A study of bags and a grid study (grid, presets and the refined optimum per occupant): every column of
    every row, and so every case id, is the same serially, on a local cluster and on a separately started one,
    with this CPU's BLAS kernel and with another (OPENBLAS_CORETYPE, inherited by the CLI, the scheduler and
    the workers): the study fixes what decides its numbers (one BLAS thread per case) on every path. Under
    the other kernel the grid study (whose refined optimum is what BLAS's summation order moves) runs serially
    and on a local cluster only, and on the separate cluster the bag study alone runs: its workers run the same
    task code as the local ones (a second remote study cost 15 s of the suite and showed nothing more)."""
    if kernel == "other":
        other = _other_kernel()
        if other is None:
            pytest.skip("no other OpenBLAS kernel this CPU can run (x86-64 with AVX2, AVX or SSE4.2)")
        monkeypatch.setenv("OPENBLAS_CORETYPE", other)
    spec = _small_study(tmp_path, rides)
    grid = _course_study(tmp_path, seeds=1, grid=4)
    studies = ((spec, ""), (grid, "grid_")) if kernel == "native" else ((grid, "grid_"),)
    paths = {"": ("serial", "local", "remote"), "grid_": ("serial", "local")}
    for study_path, prefix in studies:
        serial = _cli("study", str(study_path), "--out", str(tmp_path / f"{prefix}serial.parquet"), "--workers", "0")
        local = _cli("study", str(study_path), "--out", str(tmp_path / f"{prefix}local.parquet"), "--workers", "2")
        assert serial.returncode == 0 and local.returncode == 0, serial.stderr + local.stderr
        assert "local Dask cluster on 127.0.0.1" in local.stdout
    if kernel == "native":
        _run_on_a_separate_cluster(tmp_path, studies[:1])
    for prefix, cases in (("", 12), ("grid_", (16 + 7) * 2 + 2)):
        if prefix not in {p for _, p in studies}:
            continue
        tables = [_rows(tmp_path / f"{prefix}{name}.parquet") for name in paths[prefix]]
        assert len(tables[0]) == cases
        assert sum(r["cushion"].startswith("optimum_") for r in tables[0]) == (2 if prefix else 0)
        for other in tables[1:]:
            assert len(other) == len(tables[0])
            for a, b in zip(tables[0], other):
                assert a.keys() == b.keys()
                assert all(_same(a[k], b[k]) for k in a), (a["case_id"], [k for k in a if not _same(a[k], b[k])])


def _run_on_a_separate_cluster(tmp_path: Path, studies) -> None:
    """Each study on a scheduler and two workers started by `dask` (all on 127.0.0.1), into remote.parquet."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = _start([str(VENV_BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                        "--no-dashboard", "--dashboard-address", "127.0.0.1:0"], tmp_path / "scheduler.log")
    worker = None
    try:
        worker = _start([str(VENV_BIN / "dask"), "worker", address, "--nworkers", "2", "--nthreads", "1",
                         "--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"],
                        tmp_path / "worker.log")
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        listening = _listening([scheduler.pid, worker.pid])
        assert listening and set(listening) == {"127.0.0.1"}, listening
        for study_path, prefix in studies:
            remote = _cli("study", str(study_path), "--out", str(tmp_path / f"{prefix}remote.parquet"),
                          "--scheduler", address)
            assert remote.returncode == 0, remote.stderr
            assert f"2 worker(s) of the Dask cluster at {address}" in remote.stdout
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)


def test_the_local_cluster_listens_on_loopback_only():
    with study.dask_client(None, 2) as client:
        assert len(client.scheduler_info(n_workers=-1)["workers"]) == 2
        listening = _listening([os.getpid()])
    assert listening and set(listening) == {"127.0.0.1"}, listening


def _course_study(folder: Path, seeds: int = 3, grid: int = 6) -> Path:
    course = _write(folder / "short_course.yaml", SHORT)
    return _write(folder / "grid.yaml", {
        "name": "grid", "cushions_per_task": 1,
        "cushions": {"names": ["presets"], "grid": {"damping": [300, 2000, grid], "stiffness": [30000, 200000, grid]}},
        "occupants": ["paper", {"name": "light", "body_mass_kg": 60}],
        "excitations": [{"name": "course", "course": course.name, "seeds": list(range(1, seeds + 1))}],
        "metrics": ["seat_vdv", "seat_a_w", "t_peak", "f_res_hz"], "max_static_deflection_m": 0.015})


def test_resume_after_ctrl_c_completes_every_case_exactly_once(tmp_path):
    """Ctrl-C in the middle of a study on a local cluster (exit 130, the workers quiet), then --resume: every
    case exactly once, each row equal to a serial run's, the optimum within its occupant's deflection limit."""
    spec = _course_study(tmp_path, seeds=2, grid=4)  # 92 one-case tasks: ten parts come long before the end
    out = tmp_path / "r.parquet"
    proc = _start(CLI + ["study", str(spec), "--out", str(out), "--workers", "2"], tmp_path / "run.log")
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("part-*.parquet"))) < 10 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, (tmp_path / "run.log").read_text()
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C on a terminal reaches the whole group
        assert proc.wait(timeout=60) == 130, (tmp_path / "run.log").read_text()
    finally:
        _stop(proc)
    log = (tmp_path / "run.log").read_text()
    assert "--resume" in log
    assert "Traceback" not in log and "KeyboardInterrupt" not in log, log  # the workers stay quiet
    partial = _rows(out)
    cases = (16 + 7) * 2 * 2  # grid and presets x occupants x rides, then one optimum per occupant x 2 rides
    assert 10 <= len(partial) < cases + 4
    again = _cli("study", str(spec), "--out", str(out), "--workers", "2")
    assert again.returncode == 2 and "--resume" in again.stderr
    resumed = _cli("study", str(spec), "--out", str(out), "--workers", "2", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(partial)} already in" in resumed.stdout
    rows = _rows(out)
    ids = [r["case_id"] for r in rows]
    assert len(ids) == len(set(ids)) == cases + 4
    serial = _cli("study", str(spec), "--out", str(tmp_path / "serial.parquet"), "--workers", "0")
    assert serial.returncode == 0, serial.stderr
    for a, b in zip(rows, _rows(tmp_path / "serial.parquet")):
        assert all(_same(a[k], b[k]) for k in a), a["case_id"]
    optimum = [r for r in rows if r["cushion_kind"] == "optimum"]
    assert {r["occupant"] for r in optimum} == {"paper", "light"}
    for r in optimum:  # the optimum meets the static deflection limit of its occupant
        assert r["seated_mass_kg"] * 9.80665 / r["stiffness"] <= 0.015 * (1 + 1e-9)


def test_a_corrupt_bag_fails_its_own_cases_and_the_others_finish(tmp_path, rides):
    """A study with one corrupt bag: its cases are rows with status error naming the bag, the others finish, the exit
    is 1, and a rerun keeps what is done."""
    import shutil

    bad = tmp_path / "rides"
    shutil.copytree(rides, bad)
    mcap = next((bad / "ride_6").glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 3])
    spec = _small_study(tmp_path, bad)
    run = _here("study", str(spec), "--out", str(tmp_path / "r.parquet"), "--workers", "0")
    assert run.returncode == 1
    assert "6 failed" in run.stdout
    rows = _rows(tmp_path / "r.parquet")
    assert len(rows) == 12
    for r in rows:
        if "ride_6" in r["path"]:
            assert r["status"] == "error" and "ride_6" in r["error"] and math.isnan(r["seat_vdv"])
        else:
            assert r["status"] == "ok" and r["error"] == "" and r["seat_vdv"] > 0
    # --resume reruns only the failed cases (still failing: the bag is still corrupt), each once
    again = _here("study", str(spec), "--out", str(tmp_path / "r.parquet"), "--workers", "0", "--resume")
    assert again.returncode == 1 and "6 already in" in again.stdout
    assert len(_rows(tmp_path / "r.parquet")) == 12


BAD_STUDIES = [
    ({"cushion": {}}, "small.yaml: unknown key 'cushion'"),
    ({"cushions": {"names": ["gel"]}}, "small.yaml: cushions.names[0]: unknown cushion 'gel'"),
    ({"cushions": {"names": ["presets"], "set": "table9"}},
     "small.yaml: cushions.set: unknown cushion set 'table9'; valid: simulation, measured"),
    ({"cushions": {"grid": {"damping": [300, 2000, 0], "stiffness": [3e4, 2e5, 4]}}},
     "small.yaml: cushions.grid.damping: n = 0 must be an integer >= 1"),
    ({"cushions": {"grid": {"damping": [300, 2000, 3], "stiffness": [3e4, 2e5, 4], "spacing": "cubic"}}},
     "small.yaml: cushions.grid.spacing: 'cubic' is not log or linear"),
    ({"excitations": [{"bags": ["missing/*.mcap"], "topic": "/x", "input_type": "accel"}]},
     "small.yaml: excitations[0].bags[0]: no file matches 'missing/*.mcap'"),
    ({"excitations": [{"bags": ["nope"], "topic": "/x", "input_type": "accel"}]},
     "small.yaml: excitations[0].bags[0]: no such bag 'nope'"),
    ({"excitations": [{"course": "default", "speeds_m_s": [0]}]}, "small.yaml: excitations[0].speeds_m_s: 0"),
    ({"occupants": [{"body_mass_kg": 5}]}, "small.yaml: occupants[0]: body_mass_kg = 5.0 gives a seated mass"),
    ({"metrics": ["seat_vdv", "comfort_index"]}, "small.yaml: metrics[1]: unknown metric 'comfort_index'"),
    ({"hours": -1}, "small.yaml: hours: -1 must be a finite number > 0"),
]


@pytest.mark.parametrize("change, message", BAD_STUDIES, ids=[m.split(": ")[1] for _, m in BAD_STUDIES])
def test_a_bad_study_file_is_refused_in_one_line_before_anything_runs(tmp_path, rides, change, message):
    raw = yaml.safe_load(_small_study(tmp_path, rides).read_text())
    raw.update(change)
    spec = _write(tmp_path / "small.yaml", raw)
    run = _cli("study", str(spec), "--out", str(tmp_path / "r.parquet"))
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and message in run.stderr, run.stderr
    assert not (tmp_path / "r.parquet").exists()


def test_other_refusals_are_one_line_too(tmp_path, rides):
    """Study refusals (broken or missing study file, --workers with --scheduler, an unreachable scheduler, --resume
    of a different study, --force with --resume) are one line and exit 2; --force replaces the results."""
    spec = _small_study(tmp_path, rides)
    (tmp_path / "broken.yaml").write_text("cushions: [", encoding="utf-8")
    for args, message in (
            (["broken.yaml"], "broken.yaml: line 1: not valid YAML"),
            (["none.yaml"], "none.yaml: no such study file"),
            ([spec.name, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "give --scheduler or --workers"),
            ([spec.name, "--scheduler", "tcp://127.0.0.1:1"], "cannot reach the Dask scheduler at tcp://127.0.0.1:1")):
        run = run_cli(["study", *args, "--out", "r.parquet"], cwd=tmp_path)
        assert run.returncode == 2 and run.stderr.count("\n") == 1 and message in run.stderr, run.stderr
    other = _write(tmp_path / "other.yaml", {**yaml.safe_load(spec.read_text()), "hours": 8})
    assert _here("study", str(spec), "--out", str(tmp_path / "r.parquet"), "--workers", "0").returncode == 0
    run = _here("study", str(other), "--out", str(tmp_path / "r.parquet"), "--workers", "0", "--resume")
    assert run.returncode == 2 and "different study file" in run.stderr and "--force to replace" in run.stderr
    # the corrected study replaces the folder's results with --force; every row is then the new study's
    forced = _here("study", str(other), "--out", str(tmp_path / "r.parquet"), "--workers", "0", "--force")
    assert forced.returncode == 0, forced.stderr
    assert {r["study_sha256"] for r in _rows(tmp_path / "r.parquet")} == {study_file.load(other).sha256}
    both = _here("study", str(other), "--out", str(tmp_path / "r.parquet"), "--force", "--resume")
    assert both.returncode == 2 and "give one" in both.stderr


def test_a_topic_missing_from_a_bag_is_refused_before_anything_runs(tmp_path, rides):
    raw = yaml.safe_load(_small_study(tmp_path, rides).read_text())
    raw["excitations"][0]["topic"] = "/wrc/nope"
    spec = _write(tmp_path / "small.yaml", raw)
    run = _here("study", str(spec), "--out", str(tmp_path / "r.parquet"))
    assert run.returncode == 2 and run.stderr.count("\n") == 1, run.stderr
    assert "small.yaml: excitations[0].bags[0]: " in run.stderr and "has no topic '/wrc/nope' (it has: " in run.stderr
    assert "/wrc/ground_accel" in run.stderr and not (tmp_path / "r.parquet").exists()


class _FakeClient:
    def __init__(self, answers: dict) -> None:
        self.answers = answers

    def run(self, fn, paths):
        return self.answers


def test_workers_that_cannot_see_a_bag_are_named(tmp_path, rides):
    spec = study_file.load(_small_study(tmp_path, rides))
    missing = spec.input_paths()[0]
    client = _FakeClient({"tcp://10.0.0.7:4000": {"version": "0.1.0", "missing": [missing]}})
    with pytest.raises(study.StudyError, match=f"worker tcp://10.0.0.7:4000 cannot see {missing}"):
        study.check_workers(client, spec)
    with pytest.raises(study.StudyError, match="runs wc_vibration 0.0.9"):
        study.check_workers(_FakeClient({"tcp://w": {"version": "0.0.9", "missing": []}}), spec)


def test_occupant_scaling_keeps_every_body_mode_on_a_rigid_seat():
    """Closed form: with the seat held, the body is M_b, K_b scaled by s; its eigenfrequencies are unchanged."""
    from scipy.linalg import eigh

    from wc_vibration.core.model import assemble

    def body_frequencies(params):
        m, _, k = assemble(params)
        b = slice(4, 8)
        return np.sqrt(eigh(k[b, b], m[b, b], eigvals_only=True)) / (2 * np.pi)

    preset = cushions.get("roho_high_profile")
    paper = body_frequencies(preset.parameters())
    for mass in (45.0, 100.0, 140.0):
        occ = occupants.occupant(body_mass_kg=mass)
        assert occ.seated_mass_kg == pytest.approx(0.75 * mass)
        assert occ.overrides() == pytest.approx(_hand_scaled_overrides(mass))
        assert body_frequencies(preset.parameters(occ.overrides())) == pytest.approx(paper, rel=1e-12)
    assert occupants.paper().overrides() == {} and occupants.paper().seated_mass_kg == pytest.approx(60.67)
    assert occupants.occupant(seated_mass_kg=60.67).scale == pytest.approx(1.0)
    with pytest.raises(Exception, match="exactly one"):
        occupants.occupant(body_mass_kg=80, seated_mass_kg=60)


def test_refine_finds_the_minimum_between_grid_points_and_keeps_the_deflection_bound():
    c, k = np.geomspace(300, 2000, 7), np.geomspace(2e4, 2e5, 7)
    c0, k0 = 640.0, 61000.0
    values = (np.log(c[:, None] / c0)) ** 2 + 2 * (np.log(k[None, :] / k0)) ** 2 + 3.0
    best = refine(Plane(c, k, values, "seat_vdv", 1))
    assert best.damping == pytest.approx(c0, rel=0.02) and best.stiffness == pytest.approx(k0, rel=0.02)
    assert best.predicted == pytest.approx(3.0, abs=1e-3) and best.grid_value > best.predicted
    bounded = refine(Plane(c, k, values, "seat_vdv", 1), min_stiffness=1e5)
    assert bounded.stiffness == pytest.approx(1e5, rel=1e-9) and bounded.damping == pytest.approx(c0, rel=0.02)
    assert refine(Plane(c, k, values, "seat_vdv", 1), min_stiffness=3e5) is None


def test_study_plot_draws_the_design_map_rankings_and_occupants(tmp_path):
    """`study --plot` and `study-plot` draw the same five figures of a course study, saying where the optimum is held
    at the deflection limit; missing results are one line."""
    spec = _course_study(tmp_path, seeds=2, grid=4)
    run = _here("study", str(spec), "--out", str(tmp_path / "r.parquet"), "--workers", "0", "--plot",
               str(tmp_path / "plots"))
    assert run.returncode == 0, run.stderr
    names = sorted(p.name for p in (tmp_path / "plots").glob("*.png"))
    assert names == ["design_map_course_light.png", "design_map_course_paper.png", "occupants_course.png",
                     "rides_course_light.png", "rides_course_paper.png"]
    assert "held at the 15 mm static deflection limit" in run.stdout
    again = _here("study-plot", str(tmp_path / "r.parquet"), "--out", str(tmp_path / "again"))
    assert again.returncode == 0 and sorted(p.name for p in (tmp_path / "again").glob("*.png")) == names
    missing = _here("study-plot", str(tmp_path / "nothing.parquet"), "--out", str(tmp_path / "x"))
    assert missing.returncode == 2 and "no study results" in missing.stderr


def test_a_frame_study_inverts_through_each_occupant_in_the_cushion_set_chosen(tmp_path, rides):
    """A frame IMU study on the measured set: each case equals `compare --recorded-on --cushion-set measured
    --occupant-mass` of that occupant (the recording inverted through the recorded-on cushion as the set and the
    occupant have it), and the presets carry the measured set's values."""
    spec = _write(tmp_path / "frame.yaml", {
        "name": "frame", "cushions": {"names": ["roho_high_profile", "comfort_mate_foam"], "set": "measured"},
        "occupants": ["paper", {"name": "heavy", "body_mass_kg": 100}],
        "excitations": [{"name": "rides", "bags": [str(rides / "ride_5")], "topic": "/wrc/frame_imu",
                         "input_type": "imu", "recorded_on": "roho_high_profile"}],
        "metrics": ["seat_a_w", "seat_vdv"], "hours": 4})
    run = _cli("study", str(spec), "--out", str(tmp_path / "f.parquet"), "--workers", "0")
    assert run.returncode == 0, run.stderr
    rows = _rows(tmp_path / "f.parquet")
    measured = cushions.presets("measured")
    for occ, mass in (("paper", None), ("heavy", 100)):
        args = ["compare", str(rides / "ride_5"), "--topic", "/wrc/frame_imu", "--recorded-on", "roho_high_profile",
                "--cushions", "roho_high_profile", "comfort_mate_foam", "--cushion-set", "measured", "--hours", "4",
                "--json"] + ([] if mass is None else ["--occupant-mass", str(mass)])
        done = run_cli(args)
        assert done.returncode == 0, done.stderr
        import json

        want = {r["cushion"]: r for r in json.loads(done.stdout)}
        for name in want:
            got = next(r for r in rows if r["occupant"] == occ and r["cushion"] == name)
            assert got["damping"] == measured[name].damping
            for metric in ("seat_a_w", "seat_vdv"):
                assert got[metric] == pytest.approx(want[name][metric], rel=1e-9), (occ, name, metric)


def test_a_study_takes_a_recording_trimmed_as_the_cli_trims_it(tmp_path, rides):
    """start / end in a study's excitation are the CLI's --start / --end: a case equals compare of the trimmed ride."""
    spec = _write(tmp_path / "trim.yaml", {
        "name": "trim", "cushions": {"names": ["roho_high_profile"]},
        "excitations": [{"name": "rides", "bags": [str(rides / "ride_5")], "topic": "/wrc/ground_accel",
                         "input_type": "accel", "start": 2, "end": 9}],
        "metrics": ["seat_a_w", "seat_vdv"]})
    run = _cli("study", str(spec), "--out", str(tmp_path / "t.parquet"), "--workers", "0")
    assert run.returncode == 0, run.stderr
    row, = _rows(tmp_path / "t.parquet")
    import json

    done = run_cli(["compare", str(rides / "ride_5"), "--topic", "/wrc/ground_accel", "--cushions", "roho_high_profile",
                    "--start", "2", "--end", "9", "--json"])
    assert done.returncode == 0, done.stderr
    want, = json.loads(done.stdout)
    assert row["seat_a_w"] == pytest.approx(want["seat_a_w"], rel=1e-12)
    assert row["duration_s"] == pytest.approx(7.0, abs=0.01)
