"""Size and opening time of a run report in headless Chromium.

Runs the 30 s front steering (6 wheels), writes its report.html and opens it
in Chromium (selenium) several times, printing the file size and the time from
navigation start to the end of the load event.

    python benchmarks/bench_report.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
from pathlib import Path

from orchestrator.apps.cli import main as cli

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "front_steer.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    with tempfile.TemporaryDirectory(prefix="rover_report_") as tmp:
        out = Path(tmp) / "run"
        if cli(["run", str(SCENARIO), "--out", str(out), "--quiet"]) != 0:
            raise SystemExit("the run failed")
        page = out / "report.html"
        options = webdriver.ChromeOptions()
        options.binary_location = shutil.which("chromium") or ""
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
            options.add_argument(arg)
        browser = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
        times = []
        try:
            for _ in range(args.repeats):
                browser.get("about:blank")
                browser.get(page.as_uri())
                times.append(browser.execute_script("const t = performance.timing; return (t.loadEventEnd - t.navigationStart) / 1000"))
        finally:
            browser.quit()
        print(f"report.html of a 30 s run: {page.stat().st_size / 2**20:.2f} MiB; opened in Chromium in "
              f"{statistics.median(times):.2f} s (median of {args.repeats}; {min(times):.2f}-{max(times):.2f} s)")


if __name__ == "__main__":
    main()
