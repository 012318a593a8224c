"""Report pages: self-contained, checked in a real headless browser (Chromium), and a page
even for broken run folders."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.report import REPORT, run_report

from .runs import short_turn


@pytest.fixture(scope="module")
def run_folder(fmu_dir, tmp_path_factory):
    import os

    os.environ["ROVER_COSIM_FMUS"] = str(fmu_dir)
    work = tmp_path_factory.mktemp("report")
    scenario = work / "turn.toml"
    scenario.write_text(short_turn(3.0))
    assert main(["run", str(scenario), "--out", str(work / "run"), "--quiet"]) == 0
    return work / "run"


def _browser():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is a test extra: pip install -e '.[test]'")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    if chromium is None or driver is None:
        pytest.skip("needs Chromium and its driver (Debian: apt-get install chromium chromium-driver; .ci/run installs them)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1300,2000"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=options)


def _open(browser, page: Path) -> list[dict]:
    browser.get(page.resolve().as_uri())
    browser.execute_script("return document.readyState")
    return [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]


def test_the_run_report_is_self_contained(run_folder):
    page = run_folder / REPORT
    text = page.read_text()
    assert page.stat().st_size < 10 * 2**20
    markup = re.sub(r"<script>.*?</script>", "", text, flags=re.S)  # plotly.js mentions URLs in its own strings
    assert not re.search(r'(src|href)=["\']https?:', markup)  # nothing fetched from the network
    summary = json.loads((run_folder / "summary.json").read_text())
    for key, value in summary["key_figures"].items():
        assert f"data-key='{key}' data-value='{value}'" in text, key


def test_the_run_report_in_a_browser(run_folder, tmp_path):
    browser = _browser()
    try:
        errors = _open(browser, run_folder / REPORT)
        assert errors == [], errors
        images = browser.execute_script("return Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
        assert len(images) >= 4 and all(images)  # the key figures (--figures key, the default), and the page says how to get all
        assert browser.execute_script("return document.getElementById('more-figures') !== null")
        assert browser.execute_script("return document.querySelectorAll('.js-plotly-plot .main-svg').length") >= 5  # plotly drew its charts
        shown = browser.execute_script(
            "return Object.fromEntries(Array.from(document.querySelectorAll('#key-figures td')).map(td => [td.dataset.key, td.dataset.value]))")
        summary = json.loads((run_folder / "summary.json").read_text())
        assert {k: float(v) for k, v in shown.items()} == summary["key_figures"]
        assert browser.find_element("id", "status").text == "ok"
        fetched = browser.execute_script("return performance.getEntriesByType('resource').map(r => r.name)")
        assert all(not name.startswith("http") for name in fetched), fetched
        browser.save_screenshot(str(tmp_path / "report.png"))
        print(f"screenshot: {tmp_path / 'report.png'}")
    finally:
        browser.quit()


def test_broken_run_folders_still_get_a_page(run_folder, tmp_path):
    browser = _browser()
    try:
        cases = {
            "empty": (lambda f: None, ["no summary.json", "no results file"]),
            "partial": (lambda f: (f / "results.csv").write_text((run_folder / "results.csv").read_text()[:5000].rsplit("\n", 1)[0][:-7]),
                        ["no summary.json", "results.csv could not be read"]),
            "corrupt summary": (lambda f: (f / "summary.json").write_text("{not json"), ["summary.json is not readable JSON"]),
        }
        for name, (make, expected) in cases.items():
            folder = tmp_path / name.replace(" ", "_")
            folder.mkdir()
            make(folder)
            assert main(["report", str(folder)]) == 0
            text = (folder / REPORT).read_text()
            for e in expected:
                assert e in text, (name, e)
            assert "Traceback" not in text
            assert _open(browser, folder / REPORT) == [], name
    finally:
        browser.quit()


def test_a_failed_run_reports_why(fmu_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "s.toml"
    f.write_text(short_turn(3.0) + "\n[units.wheel2.parameters]\nsuspension_stiffness = -5e5\nstop_stiffness = 0.0\n")
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    text = (tmp_path / "out" / REPORT).read_text()
    assert "class='status failed'" in text and "The run stopped: " in text and "beyond the physical bound" in text


def test_no_report_and_the_report_command(fmu_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "s.toml"
    f.write_text(short_turn(1.0))
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet", "--no-report"]) == 0
    assert not (tmp_path / "out" / REPORT).exists()
    assert main(["report", str(tmp_path / "out"), "--out", str(tmp_path / "page.html")]) == 0
    assert (tmp_path / "page.html").is_file()
    assert run_report(tmp_path / "out").name == REPORT


@pytest.mark.slow
def test_the_study_report_sorts_filters_and_links(fmu_dir, tmp_path, monkeypatch):
    from .test_study import _small

    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    out = tmp_path / "study"
    assert main(["sweep", str(_small(tmp_path)), "--out", str(out), "--workers", "2", "--quiet"]) == 1  # two cases fail on purpose
    page = out / REPORT
    browser = _browser()
    try:
        assert _open(browser, page) == []
        rows = browser.execute_script("return Array.from(document.querySelectorAll('#cases tbody tr')).map(r => r.cells[0].textContent)")
        assert len(rows) == 4 and rows == [line.split(",")[0] for line in (out / "study.csv").read_text().splitlines()[1:]]
        header = browser.find_element("css selector", "#cases th:nth-child(2)")  # vehicle.wheels
        header.click()
        header.click()  # descending
        wheels = browser.execute_script("return Array.from(document.querySelectorAll('#cases tbody tr')).map(r => r.cells[1].textContent)")
        assert wheels == sorted(wheels, key=float, reverse=True)
        box = browser.find_element("css selector", "input[data-table='cases']")
        box.send_keys("failed")
        shown = browser.execute_script("return Array.from(document.querySelectorAll('#cases tbody tr')).filter(r => r.style.display !== 'none').length")
        assert shown == 2
        links = browser.execute_script("return Array.from(document.querySelectorAll('#cases a')).map(a => a.href)")
        assert len(links) == 4  # every case kept its run folder and report
        assert _open(browser, Path(links[0].removeprefix("file://"))) == []
    finally:
        browser.quit()


def test_the_comparison_page_and_the_demo_index(run_folder, tmp_path):
    from orchestrator.apps.compare import compare_runs
    from orchestrator.apps.report import demo_index

    compare_runs([run_folder, run_folder], tmp_path / "cmp")
    text = (tmp_path / "cmp" / REPORT).read_text()
    assert text.count("<th>short_turn (6 wheels)</th>") == 2 and "distance_travelled" in text
    demo = tmp_path / "demo"
    shutil.copytree(run_folder, demo / "turn")
    shutil.copytree(tmp_path / "cmp", demo / "cmp")
    index = demo_index(demo, [("turn", "a 3 s turn"), ("cmp", "turn against itself"), ("missing", "a run that is not there")])
    browser = _browser()
    try:
        assert _open(browser, index) == []
        targets = browser.execute_script("return Array.from(document.querySelectorAll('.card a')).map(a => a.getAttribute('href'))")
        assert targets == ["turn/report.html", "cmp/report.html", "missing/"]
        assert browser.execute_script("return Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)")
    finally:
        browser.quit()


def test_every_key_figure_has_a_group_a_label_and_a_unit():
    from orchestrator.rover.key_figures import FIGURE_NAMES, GROUPS, PER_SEAT_FIGURES, PER_WHEEL_FIGURES, presentation

    names = [*FIGURE_NAMES, *(f"{f}3" for f in PER_WHEEL_FIGURES), *(f"seat2_{f}" for f in PER_SEAT_FIGURES)]
    for name in names:
        group, label, unit, factor = presentation(name)
        assert group in GROUPS and label and unit and factor > 0, name
    assert presentation("peak_sinkage")[2:] == ("mm", 1e3) and presentation("seat2_awz")[1].startswith("seat 2: ")
    assert presentation("something_new")[0] == "Other"  # a figure added later still shows, in SI


def test_the_run_page_reads_for_people(run_folder):
    """Headline figures before the key figures, which come grouped with units and four significant digits,
    and the settings after them."""
    text = (run_folder / REPORT).read_text()
    order = [text.index(marker) for marker in ("id='headline'", "<h3>Motion</h3>", "<h3>Loads and soil</h3>", "id='run'")]
    assert order == sorted(order), order
    assert "distance travelled [m]</th>" in text and "peak sinkage [mm]</th>" in text
    summary = json.loads((run_folder / "summary.json").read_text())
    sinkage = summary["key_figures"]["peak_sinkage"]
    assert f">{sinkage * 1e3:.4g}</td>" in text
