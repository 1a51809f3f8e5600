#!/usr/bin/python3
"""`spinroll report` in a real browser: headless Chromium driven by Selenium.

Usage: test_report.py SPINROLL

Simulates a short bench log (the bench scenario cut to a few seconds), runs
`spinroll report` on it and on the same log without truth and encoder (a field log),
and opens each report.html in headless Chromium. Checks that every
image has loaded (complete, naturalWidth > 0), that there are the expected figures,
that the metrics table has one row of numbers per source, the page title, that the
page loads nothing from elsewhere and still works when copied alone, and that the
browser's console has no errors.

Chromium, chromedriver and python3-selenium are Debian packages that scripts/setup
installs: when they are missing this test fails, it does not skip.
"""

import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCH = os.path.join(SOURCE_DIR, "scenarios", "bench-7000-10000dps.toml")

# The sources the metrics table compares, by their data-source attribute.
SOURCES = ["magnetometer", "gyro", "filter"]
# Fig. 7 (complex), Fig. 3 (estimate), the self-consistency, Fig. 6 (calibration), Fig. 2 (signals).
FIGURES = ["log-complex.png", "log-estimate.png", "log-consistency.png", "log-calibration.png",
           "log-signals.png"]
# A field log (no truth, no encoder): no Fig. 7, no metrics.
FIELD_FIGURES = ["field-estimate.png", "field-consistency.png", "field-calibration.png", "field-signals.png"]
TRUTH_COLUMNS = ("roll_true", "rate_true", "gyro_bias_true", "gyro_scale_error_true", "encoder")


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def run(args):
    result = subprocess.run(args, capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        raise Failure(
            "%s exited with %d\n--- stdout ---\n%s\n--- stderr ---\n%s"
            % (" ".join(args), result.returncode, result.stdout, result.stderr)
        )
    return result


def short_bench_scenario(path):
    """The bench scenario (10 kHz, every sensor, encoder edges) cut to 5 s."""
    with open(BENCH, encoding="utf-8") as f:
        text = f.read()
    text, n = re.subn(r"(?m)^duration_s\s*=.*$", "duration_s = 5.0", text)
    check(n == 1, "no duration_s line in " + BENCH)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def start_browser():
    for path, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        check(os.path.exists(path), "%s not found: install %s (scripts/setup does)" % (path, package))
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as e:
        raise Failure("selenium not importable (%s): install python3-selenium (scripts/setup does)" % e)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu",
                     "--disable-dev-shm-usage", "--window-size=1400,1000"):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)


def console_errors(driver):
    try:
        entries = driver.get_log("browser")
    except Exception as e:  # a driver without the log endpoint
        print("note: no browser log (%s)" % e)
        return []
    return [e for e in entries if e.get("level") == "SEVERE"]


def check_images(driver, expected):
    from selenium.webdriver.common.by import By

    images = driver.find_elements(By.TAG_NAME, "img")
    check(len(images) >= expected, "%d images, expected at least %d" % (len(images), expected))
    for i, img in enumerate(images):
        state = driver.execute_script(
            "const i = arguments[0];"
            "return {complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,"
            "        src: i.currentSrc.slice(0, 22), alt: i.alt};",
            img,
        )
        check(state["complete"], "image %d has not finished loading" % i)
        check(state["width"] > 0 and state["height"] > 0,
              "image %d did not decode: %r" % (i, state))
        check(state["src"] == "data:image/png;base64,",
              "image %d is not an embedded PNG: %r" % (i, state["src"]))
        check(state["alt"], "image %d has no alt text" % i)
    return len(images)


def check_page(driver, url, title):
    from selenium.webdriver.common.by import By

    driver.get(url)
    check(driver.title == title, "title %r, expected %r" % (driver.title, title))
    images = check_images(driver, len(FIGURES))

    # The metrics table: one row per source, every cell a number.
    rows = driver.find_elements(By.CSS_SELECTOR, "table.metrics tbody tr")
    sources = [r.get_attribute("data-source") for r in rows]
    check(sources == SOURCES, "metrics rows %r, expected %r" % (sources, SOURCES))
    for row in rows:
        cells = [c.text.strip() for c in row.find_elements(By.TAG_NAME, "td")]
        # truth: rms, max, offset, rows; encoder: rms, max, offset, edges; bias, scale.
        check(len(cells) == 10, "row %s has %d cells: %r" % (row.get_attribute("data-source"), len(cells), cells))
        for c in cells:
            try:
                value = float(c)
            except ValueError:
                raise Failure("row %s: %r is not a number" % (row.get_attribute("data-source"), c))
            check(math.isfinite(value), "row %s: %r is not finite" % (row.get_attribute("data-source"), c))
    headers = [h.text for h in driver.find_elements(By.CSS_SELECTOR, "table.metrics thead th")]
    check(any("truth" in h for h in headers) and any("encoder" in h for h in headers),
          "metrics table headers %r lack truth or encoder" % headers)

    # The configuration, with what the estimator measured itself.
    origins = [r.get_attribute("data-origin") for r in
               driver.find_elements(By.CSS_SELECTOR, "table.settings tbody tr")]
    check("measured" in origins, "no measured setting in the configuration table: %r" % origins)
    verdicts = [v.text for v in driver.find_elements(By.CSS_SELECTOR, "span.verdict")]
    check(verdicts and all(v in ("adequate", "degraded", "not usable") for v in verdicts),
          "calibration verdicts %r" % verdicts)

    # Nothing is loaded from elsewhere: the page works alone.
    resources = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
        ".filter(n => !n.startsWith('data:'));")
    check(resources == [], "the page loads other resources: %r" % resources)
    errors = console_errors(driver)
    check(not errors, "console errors: %r" % errors)
    return images


def field_log(log, path):
    """The log without its truth and encoder columns (and without the rows of encoder
    edges that are left empty): what a field test records."""
    with open(log, encoding="utf-8") as f:
        lines = [l.rstrip("\n") for l in f if not l.startswith("#")]
    names = lines[0].split(",")
    keep = [i for i, n in enumerate(names) if n not in TRUTH_COLUMNS]
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(names[i] for i in keep) + "\n")
        for l in lines[1:]:
            cells = l.split(",")
            row = [cells[i] for i in keep]
            if any(c for c in row[1:]):
                f.write(",".join(row) + "\n")


def check_field_page(driver, url, title):
    """A report on a log without truth or encoder: its figures decode, no metrics table,
    the note that says why, nothing loaded from elsewhere, no console errors."""
    from selenium.webdriver.common.by import By

    driver.get(url)
    check(driver.title == title, "title %r, expected %r" % (driver.title, title))
    images = check_images(driver, len(FIELD_FIGURES))
    check(not driver.find_elements(By.CSS_SELECTOR, "table.metrics"), "a metrics table on a log without reference")
    note = driver.find_elements(By.ID, "no-reference-1")
    check(note and "no error metrics" in note[0].text, "no note on the missing reference")
    alts = [i.get_attribute("alt") for i in driver.find_elements(By.TAG_NAME, "img")]
    check(any("NIS" in a for a in alts), "no self-consistency figure: %r" % alts)
    resources = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
        ".filter(n => !n.startsWith('data:'));")
    check(resources == [], "the page loads other resources: %r" % resources)
    errors = console_errors(driver)
    check(not errors, "console errors: %r" % errors)
    return images


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    spinroll = os.path.abspath(sys.argv[1])
    work = tempfile.mkdtemp(prefix="spinroll-browser-")
    driver = None
    try:
        scenario = os.path.join(work, "short-bench.toml")
        short_bench_scenario(scenario)
        log = os.path.join(work, "log.csv")
        run([spinroll, "simulate", scenario, "-o", log])
        out = os.path.join(work, "report")
        result = run([spinroll, "report", log, "-o", out, "--settle", "2"])
        page = os.path.join(out, "report.html")
        check(result.stdout.strip() == page, "report printed %r, expected %r" % (result.stdout, page))
        for f in FIGURES:
            check(os.path.getsize(os.path.join(out, f)) > 0, f + " missing or empty")
        leftovers = [n for n in os.listdir(work) if n.startswith(".")]
        check(not leftovers, "temporary files left behind: %r" % leftovers)

        driver = start_browser()
        title = "spinroll report: log.csv"
        images = check_page(driver, "file://" + page, title)

        # Copied alone, the page still shows everything.
        alone = os.path.join(work, "alone")
        os.mkdir(alone)
        shutil.copy(page, alone)
        check_page(driver, "file://" + os.path.join(alone, "report.html"), title)

        # The same log as a field test records it: no truth, no encoder.
        field = os.path.join(work, "field.csv")
        field_log(log, field)
        field_out = os.path.join(work, "field-report")
        run([spinroll, "report", field, "-o", field_out, "--settle", "2"])
        for f in FIELD_FIGURES:
            check(os.path.getsize(os.path.join(field_out, f)) > 0, f + " missing or empty")
        field_images = check_field_page(driver, "file://" + os.path.join(field_out, "report.html"),
                                        "spinroll report: field.csv")
        print("report_browser: %d figures, %d sources, no console errors; field log: %d figures"
              % (images, len(SOURCES), field_images))
        return 0
    except Failure as e:
        print("report_browser: FAILED: %s" % e, file=sys.stderr)
        return 1
    finally:
        if driver is not None:
            driver.quit()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
