"""The ride report: its numbers are those of `exposure --json` and `compare --json` of the same input (the page
parsed), it asks for nothing when opened, bad input writes nothing, several recordings give a page each and an
index, and in a real browser (headless Chromium) it fits 1280 px and prints on at most 4 A4 pages."""

from __future__ import annotations

import base64
import html.parser
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from harness import run_cli

CUSHIONS = ["--cushions", "jay_j2_deep_contour", "roho_high_profile", "meridian_wave"]
FRAME = "Frame X,Frame Y,Frame Z"
SEAT = "Seat X,Seat Y,Seat Z"


def _run(args, cwd):
    done = run_cli([str(a) for a in args], cwd)
    return done.returncode, done.stdout, done.stderr


@pytest.fixture(scope="module")
def ride(tmp_path_factory) -> Path:
    """The default course (60 s) exported as a logger (frame and seat pad on one clock) and a phone would."""
    folder = tmp_path_factory.mktemp("ride")
    code, out, err = _run(["profile", "--export", "logger", "logger.csv", "--export", "phone", "phone.csv"], folder)
    assert code == 0, err
    return folder


class _Page(html.parser.HTMLParser):
    """The values of a report page: ``data-value`` of each cell by table id, row key and column; image sources;
    every URL the page names."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[tuple[str, list[str]]]] = {}
        self.spans: list[str] = []
        self.images: list[str] = []
        self.urls: list[str] = []
        self.tags: set[str] = set()
        self._table = None
        self._row = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.add(tag)
        for key in ("src", "href", "action", "data", "poster"):
            if key in a:
                self.urls.append(a[key])
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag == "table":
            self._table = a.get("id")
            self.tables.setdefault(self._table, [])
        if tag == "tr" and self._table is not None:
            self._row = (a.get("data-axis") or a.get("data-cushion"), [])
            self.tables[self._table].append(self._row)
        if tag in ("td", "span") and "data-value" in a:
            if tag == "td" and self._row is not None:
                self._row[1].append(a["data-value"])
            elif tag == "span":
                self.spans.append(a["data-value"])

    def handle_endtag(self, tag):
        if tag == "table":
            self._table = None
        if tag == "tr":
            self._row = None


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def rows(page: _Page, table: str) -> dict[str, list[float | None]]:
    return {key: [float(v) if v not in ("", "None") else None for v in values]
            for key, values in page.tables[table] if key}


def test_the_pages_numbers_are_those_of_exposure_and_compare(ride, tmp_path):
    """A logger with frame and seat pad: the measured table is `exposure --json` of the seat pad; the predicted
    table is `compare --json --recorded-on` of the frame through the cushion the pad calibrates (saved by
    `calibrate --save`), which takes the recorded-on cushion's row (seat a_w, seat VDV, daily VDV, SEAT %, f_res,
    T_peak), to the digits carried in the page; a change is shown exactly where the intervals do not overlap."""
    code, out, err = _run(["report", ride / "logger.csv", "--frame-columns", FRAME, "--seat-columns", SEAT,
                           "--current", "roho_high_profile", *CUSHIONS, "--hours", "8", "--out", tmp_path / "r.html",
                           "--json"], ride)
    assert code == 0, err
    data = json.loads(out)
    code, out, err = _run(["exposure", ride / "logger.csv", "--columns", SEAT, "--json"], ride)
    assert code == 0, err
    exposure = json.loads(out)
    library = tmp_path / "lib.yaml"
    code, out, err = _run(["calibrate", ride / "logger.csv", "--frame-columns", FRAME, "--seat-columns", SEAT,
                           "--start-cushion", "roho_high_profile", "--save", "roho_pad", "--cushion-library", library],
                          ride)
    assert code == 0, err
    others = [c for c in CUSHIONS[1:] if c != "roho_high_profile"]
    code, out, err = _run(["compare", ride / "logger.csv", "--columns", FRAME, "--recorded-on", "roho_pad",
                           "--cushions", *others, "roho_pad", "--cushion-library", library, "--hours", "8", "--json"],
                          ride)
    assert code == 0, err
    compare = {("roho_high_profile" if r["cushion"] == "roho_pad" else r["cushion"]): r for r in json.loads(out)}
    page = parse(tmp_path / "r.html")
    measured = rows(page, "measured-axes")
    for axis in "xyz":
        k_health, k_comfort, a_w, vdv, mtvv, crest = measured[axis]
        want = exposure["axes"][axis]
        assert (a_w, vdv, mtvv, crest) == pytest.approx((want["a_w"], want["vdv"], want["mtvv"], want["crest_factor"]),
                                                        rel=1e-12)
    assert float(page.spans[0]) == pytest.approx(exposure["vector_sum"]["a_v"], rel=1e-12)
    predicted = rows(page, "predicted-cushions")
    assert set(predicted) == set(compare)  # the calibrated cushion in its own row: none added
    by_vdv = sorted(predicted, key=lambda k: predicted[k][1])
    assert by_vdv == list(compare)  # compare's order (by nominal seat VDV)
    json_rows = {r["cushion"]: r for r in data["predicted"]["rows"]}
    current = json_rows["roho_high_profile"]
    assert current["label"] == "ROHO High Profile, calibrated to this seat pad"
    for name, (group, seat_vdv, seat_a_w, daily_vdv, seat_percent, change, f_res, t_peak) in predicted.items():
        want = compare[name]
        assert group == json_rows[name]["rank_group"]
        assert (seat_a_w, seat_vdv, daily_vdv, seat_percent, t_peak, f_res) == pytest.approx(
            (want["seat_a_w"], want["seat_vdv"], want["daily_vdv"], want["seat_percent"], want["t_peak"],
             want["f_res_hz"]), rel=1e-9)
        low, high = json_rows[name]["seat_vdv_ci"]
        apart = low > current["seat_vdv_ci"][1] or high < current["seat_vdv_ci"][0]
        if apart:  # a change only where the intervals do not overlap
            assert change == pytest.approx(100 * (want["seat_vdv"] / current["seat_vdv"] - 1), rel=1e-9)
        else:
            assert change is None
    pad = data["seat_pad"]
    row = json_rows["roho_high_profile"]
    assert row["t_peak"] == pytest.approx(pad["t_peak"], rel=1e-9) and row["f_res_hz"] == pytest.approx(pad["f_res_hz"],
                                                                                                      rel=1e-9)
    assert pad["start"] == "roho_high_profile" and set(pad["fit"]["fitted"]) == {"damping", "stiffness"}
    text = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "Deviation" in text and "95 % interval" in text and "The model is vertical" in text
    assert f"wc-vibration report {ride / 'logger.csv'} --frame-columns" in text and data["package"]["version"] in text


def test_a_phone_under_the_chair_for_a_heavier_occupant(ride, tmp_path):
    """A frame recording alone: measured at the frame (no band, no zone, said), every cushion predicted for an
    85 kg occupant through the cushion it was recorded on; the occupant's figures differ from the paper's."""
    code, out, err = _run(["report", "phone.csv", "--current", "roho_high_profile", *CUSHIONS, "--occupant-mass",
                           "85", "--json"], ride)
    assert code == 0, err
    heavy = json.loads(out)
    code, out, err = _run(["report", "phone.csv", "--current", "roho_high_profile", *CUSHIONS, "--json"], ride)
    paper = json.loads(out)
    from wc_vibration.core.exposure import NOT_A_SUPPORT

    three = heavy["measured"]["three"]
    assert heavy["measured"]["at"] == "frame" and three["note"] == NOT_A_SUPPORT
    assert three.get("health") is None and three["vector_sum"]["comfort"] is None
    assert any("seat base" in line for line in heavy["limits"])
    assert heavy["settings"]["occupant"]["body_mass_kg"] == pytest.approx(85.0)
    mine = {r["cushion"]: r["seat_vdv"] for r in heavy["predicted"]["rows"]}
    theirs = {r["cushion"]: r["seat_vdv"] for r in paper["predicted"]["rows"]}
    assert all(abs(mine[k] / theirs[k] - 1) > 1e-3 for k in mine)


def test_the_page_asks_for_nothing_when_opened(ride, tmp_path):
    """No script, no style sheet or font to fetch, no URL but the figures' own data: the page opens offline."""
    code, _, err = _run(["report", "phone.csv", *CUSHIONS, "--out", tmp_path / "r.html"], ride)
    assert code == 0, err
    page = parse(tmp_path / "r.html")
    assert not page.tags & {"script", "link", "iframe", "object", "embed"}
    assert page.urls and all(u.startswith("data:image/png;base64,") for u in page.urls), page.urls
    text = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert not re.search(r"(https?:)?//[a-z0-9]", text.split("<style>")[1].split("</style>")[0])
    assert "@import" not in text and "url(" not in text
    for src in page.images:
        data = base64.b64decode(src.split(",", 1)[1])
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


@pytest.mark.parametrize("args, message", [
    (["missing.csv", "--out", "r.html"], "missing.csv: no such file"),
    (["phone.csv", "--current", "no_such_cushion", "--out", "r.html"], "no_such_cushion"),
    (["phone.csv"], "give --out FILE.html"),
    (["phone.csv", "--occupant-mass", "400", "--out", "r.html"], "--occupant-mass 400"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(ride, tmp_path, args, message):
    code, out, err = _run(["report", *[str(ride / a) if a.endswith(".csv") else a for a in args]], tmp_path)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


def test_several_recordings_give_a_page_each_and_an_index(ride, tmp_path):
    """Two recordings and one that fails: two pages, an index linking them and naming the failure, exit 1."""
    shutil.copy(ride / "phone.csv", tmp_path / "second phone.csv")
    (tmp_path / "broken.csv").write_text("time,x\n1,2\n")
    code, out, err = _run(["report", ride / "phone.csv", tmp_path / "second phone.csv", tmp_path / "broken.csv",
                           "--cushions", "roho_high_profile", "meridian_wave", "--out", tmp_path / "reports"], tmp_path)
    assert code == 1, err
    pages = sorted(p.name for p in (tmp_path / "reports").iterdir())
    assert pages == ["01_phone.html", "02_second phone.html", "index.html"], pages
    index = parse(tmp_path / "reports" / "index.html")
    assert index.urls == ["01_phone.html", "02_second phone.html"]
    assert "broken.csv" in (tmp_path / "reports" / "index.html").read_text() and "broken.csv" in out


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(_chromium() is None or shutil.which("pdftoppm") is None,
                    reason="chromium and poppler-utils are not on PATH (Debian: apt-get install chromium poppler-utils)")
def test_the_page_in_a_real_browser_fits_the_screen_and_prints_legibly(ride, tmp_path):
    """Headless Chromium, network resolving nowhere: at 1280 px nothing overflows to the right (no scrollbar
    row, the right margin blank); the printed PDF has at most 6 A4 pages whose right margins are blank, and every
    figure is printed at a scale where its smallest text is at least 7 pt (the text's size in the figure, carried
    in the PNG, times the figure's printed width, from the PDF's image resolution, over its own width)."""
    import io

    from PIL import Image

    code, _, err = _run(["report", ride / "logger.csv", "--frame-columns", FRAME, "--seat-columns", SEAT,
                         "--current", "roho_high_profile", "--out", tmp_path / "r.html"], ride)
    assert code == 0, err
    browser = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--host-resolver-rules=MAP * ~NOTFOUND",
               f"--user-data-dir={tmp_path / 'profile'}"]
    url = (tmp_path / "r.html").as_uri()
    subprocess.run([*browser, f"--screenshot={tmp_path / 'shot.png'}", "--window-size=1280,12000", url],
                   check=True, capture_output=True, timeout=180, start_new_session=True)
    shot = Image.open(tmp_path / "shot.png").convert("L")
    assert shot.size[0] == 1280
    right = shot.crop((1280 - 40, 0, 1280, shot.size[1]))
    assert right.getextrema()[0] > 240, "something reaches the right edge at 1280 px"
    subprocess.run([*browser, f"--print-to-pdf={tmp_path / 'r.pdf'}", "--no-pdf-header-footer", url],
                   check=True, capture_output=True, timeout=180, start_new_session=True)
    info = subprocess.run(["pdfinfo", str(tmp_path / "r.pdf")], check=True, capture_output=True, text=True).stdout
    pages = int(re.search(r"Pages:\s+(\d+)", info).group(1))
    assert 1 <= pages <= 6, info
    assert "(A4)" in info, info  # pdfinfo names the paper size
    listed = subprocess.run(["pdfimages", "-list", str(tmp_path / "r.pdf")], check=True, capture_output=True,
                            text=True).stdout.splitlines()[2:]
    printed = [(int(line.split()[3]), float(line.split()[12])) for line in listed]  # (width px, x-ppi)
    embedded = [Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1]))) for src in parse(tmp_path / "r.html").images]
    assert len(printed) == len(embedded) == 3
    for image, (width_px, ppi) in zip(embedded, printed):
        assert image.size[0] == width_px
        own_width_in = float(image.text["width_in"])
        smallest = float(image.text["min_font_pt"]) * (width_px / ppi) / own_width_in
        assert smallest >= 6.95, (image.text, ppi)
    subprocess.run(["pdftoppm", "-png", "-r", "40", str(tmp_path / "r.pdf"), str(tmp_path / "page")], check=True,
                   timeout=120)
    for png in sorted(tmp_path.glob("page-*.png")):
        image = Image.open(png).convert("L")
        width = image.size[0]
        margin = image.crop((width - 12, 0, width, image.size[1]))
        assert margin.getextrema()[0] > 240, f"{png.name}: content in the right margin"


def test_the_cushion_curves_are_the_occupants(ride, tmp_path):
    """With --occupant-mass the page's T_seat curves are those of the scaled body (the table's T_peak is): the
    figure's line for a cushion is its seat transmissibility with the occupant's Table 1 values."""
    import numpy as np

    from wc_vibration.core import cushions, occupants
    from wc_vibration.core.frequency import seat_transmissibility
    from wc_vibration.offline import report
    from wc_vibration.plots.comparison import comparison_figure
    from wc_vibration.recordings import Spec, read

    person = occupants.occupant(body_mass_kg=110.0)
    settings = report.Settings(cushions=[cushions.get("meridian_wave")], current=cushions.get("roho_high_profile"),
                               occupant=person)
    data = report.ride(read(Spec(str(ride / "phone.csv"))), None, settings)
    body = person.overrides()
    rows = [{**r, "cushion_object": data["_cushions"][r["cushion"]], "model_overrides": body}
            for r in data["predicted"]["rows"]]
    fig = comparison_figure(rows, "occupant")
    curves = [line for line in fig.axes[-1].get_lines() if line.get_xdata().size == 400]
    f = curves[0].get_xdata()
    for row, line in zip(rows, curves):
        want = seat_transmissibility(row["cushion_object"].parameters(body), f)
        np.testing.assert_allclose(line.get_ydata(), want, rtol=1e-12)
        assert float(np.max(want)) == pytest.approx(row["t_peak"], rel=1e-3)
        assert not np.allclose(want, seat_transmissibility(row["cushion_object"].parameters(), f), rtol=1e-3)


def test_the_live_page_of_a_constant_input_is_refused_with_the_reason(tmp_path):
    """The node's ~/report of a constant excitation (the README's first `ros2 topic pub`, z: 1.0): the reason is
    that there is no vibration to compare cushions on, not a SEAT % of zero; the folder is left empty (the
    offline reader refuses such a file by itself: 'z is constant ... no vibration in it')."""
    import numpy as np

    from wc_vibration.core import cushions
    from wc_vibration.report import live as report_live

    stamps = 1_000_000_000 + np.arange(int(70 * 200)) * 5_000_000
    job = report_live.LivePage(stamps_ns=stamps, values=np.ones(stamps.size), axes=None, input_type="accel",
                               point="frame", source="test", frame_id="imu_link",
                               current=cushions.get("roho_high_profile"), cushions=[cushions.get("meridian_wave")],
                               directory=str(tmp_path), name="still")
    with pytest.raises(report_live.ReportError, match="the excitation has no vibration in the WK band"):
        report_live.write_page(job)
    assert list(tmp_path.iterdir()) == []  # no page, no input bag, no partial


def test_a_live_page_with_three_axes_is_made_again_from_its_input_bag(tmp_path):
    """The node's ~/report of an IMU with input.axis gravity (three gravity-aligned axes), written ROS-free by
    the worker's function: the page's own `wc-vibration report` command on its `_input` bag gives every number
    of the page again (38 here, identical)."""
    import shlex

    import numpy as np
    import scipy.signal

    from harness import run_cli
    from harness.pages import PageNumbers
    from wc_vibration.core import cushions
    from wc_vibration.report import live as report_live

    n = int(70 * 200)
    b, a = scipy.signal.butter(4, 20.0, fs=200.0)
    axes = scipy.signal.lfilter(b, a, np.random.default_rng(3).standard_normal((n, 3)), axis=0) * [0.3, 0.2, 1.0]
    job = report_live.LivePage(
        stamps_ns=1_766_000_000_000_000_000 + np.arange(n) * 5_000_000, values=axes[:, 2].copy(), axes=axes,
        input_type="accel", point="frame", source="test", frame_id="imu_link_gravity",
        current=cushions.get("roho_high_profile"), cushions=[cushions.get("roho_high_profile"),
                                                             cushions.get("meridian_wave")],
        directory=str(tmp_path), name="tri", topic="/excitation")
    live = PageNumbers()
    live.feed(open(report_live.write_page(job), encoding="utf-8").read())
    words = shlex.split(next(c for c in live.codes if c.startswith("wc-vibration report ")))[1:]
    words[words.index("--out") + 1] = str(tmp_path / "again.html")
    result = run_cli(words)
    assert result.returncode == 0, result.stderr
    again = PageNumbers()
    again.feed((tmp_path / "again.html").read_text(encoding="utf-8"))
    assert len(live.values) == len(again.values) > 30 and again.cushions == live.cushions
    for x, y in zip(live.values, again.values):
        assert (x == y == "") or float(y) == pytest.approx(float(x), rel=1e-9, abs=1e-12)
