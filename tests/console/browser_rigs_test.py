#!/usr/bin/python3
"""The console on a PostgreSQL database that two rigs share, in a real browser (headless
Chromium driven by Selenium): two `palpate scan --db postgresql://...` processes, each with its
own `[scan] rig`, store their scans in one schema of the test cluster (tests/support/
pg_cluster.sh, started by ctest's pg_cluster fixture); the console lists both, its rig filter
shows each rig's scans only, and the scan that the other process is still running shows its
progress and its map growing in the page without a reload, then interrupted once that process
is killed.

Usage: browser_rigs_test.py PALPATE FIXTURE SCREENSHOT (PALP_TEST_PG_STATE: the cluster's state folder)
"""
import os
import signal
import subprocess
import sys

from browser_support import DEADLINE_S, Console, browser, click_fresh, run_in_scratch_folders, wait_for
from selenium.common.exceptions import NoSuchElementException, StaleElementReferenceException
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

PALPATE, FIXTURE, SCREENSHOT = sys.argv[1:4]
LONG_POINTS = 300  # the long scan's grid: 10 x 30


def cluster_uri():
    state = os.environ.get("PALP_TEST_PG_STATE")
    if not state:
        raise AssertionError("PALP_TEST_PG_STATE is unset: run this test under ctest (the pg_cluster fixture)")
    with open(os.path.join(state, "uri")) as f:
        return f.read().strip()


class Schema:
    """A schema of the test database of its own, dropped with its tables afterwards."""

    def __init__(self, base_uri, name):
        self.base_uri, self.name = base_uri, name
        self.psql(f"DROP SCHEMA IF EXISTS {name} CASCADE; CREATE SCHEMA {name}")
        self.uri = f"{base_uri}?options=-csearch_path%3D{name}"

    def psql(self, sql):
        subprocess.run(["/usr/bin/psql", "-q", "-v", "ON_ERROR_STOP=1", self.base_uri, "-c", sql], check=True,
                       capture_output=True, timeout=DEADLINE_S)

    def drop(self):
        self.psql(f"DROP SCHEMA IF EXISTS {self.name} CASCADE")


def rig_config(folder, rig, rows_mm):
    """The fixture's scan run by `rig`, its region `rows_mm` high (1 mm a row)."""
    with open(FIXTURE) as f:
        text = f.read()
    assert "[scan]\n" in text and "size_mm = [9, 5]" in text
    text = text.replace("[scan]\n", f'[scan]\nrig = "{rig}"\n', 1).replace("size_mm = [9, 5]",
                                                                          f"size_mm = [9, {rows_mm}]", 1)
    path = os.path.join(folder, rig + ".toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def scan_args(uri, config):
    return [PALPATE, "scan", "--db", uri, "--config", config, "--no-map", "--quiet"]


def rows(driver):
    """(id, rig, status, points cell) of each history row; empty while the page re-renders it."""
    try:
        return [(int(tr.get_attribute("data-id")), tr.get_attribute("data-rig"),
                 tr.find_elements(By.TAG_NAME, "td")[2].text, tr.find_elements(By.TAG_NAME, "td")[7].text)
                for tr in driver.find_elements(By.CSS_SELECTOR, "#history-table tbody tr")]
    except (StaleElementReferenceException, NoSuchElementException, IndexError):
        return []


def elsewhere_done(driver):
    """The points the page shows stored of the scan running elsewhere (None: no such scan shown)."""
    try:
        cells = driver.find_elements(By.CSS_SELECTOR, "#history-table .elsewhere")
        return int(cells[0].get_attribute("data-done")) if cells else None
    except (StaleElementReferenceException, NoSuchElementException):
        return None


def detail_map_samples(driver):
    """The sample count the detail view's map was drawn from (0: none drawn yet)."""
    src = driver.find_element(By.ID, "detail-map").get_attribute("src") or ""
    return int(src.split("?n=")[1]) if "?n=" in src else 0


def choose_rig(driver, rig):
    Select(driver.find_element(By.ID, "history-rig")).select_by_value(rig)


def two_rigs_one_database(folder):
    schema = Schema(cluster_uri(), f"palp_browser_rigs_{os.getpid()}")
    long_scan = None
    console = None
    driver = None
    try:
        # Rig A's scan, whole, before rig B's starts.
        done = subprocess.run(scan_args(schema.uri, rig_config(folder, "rig-a", 5)), capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        with open(os.path.join(folder, "b.err"), "w") as err:
            long_scan = subprocess.Popen(scan_args(schema.uri, rig_config(folder, "rig-b", 29)),
                                         stdout=subprocess.DEVNULL, stderr=err)
        console = Console(PALPATE, folder, db=schema.uri)
        driver = browser(window_size="1400,1300")
        driver.get(console.url)

        wait_for(driver, lambda d: len(rows(d)) == 2, "both rigs' scans in the history")
        wait_for(driver, lambda d: [o.get_attribute("value") for o in Select(
            d.find_element(By.ID, "history-rig")).options] == ["", "rig-a", "rig-b"], "the rig filter's rigs")

        choose_rig(driver, "rig-a")
        wait_for(driver, lambda d: [(r[1], r[2]) for r in rows(d)] == [("rig-a", "complete")], "rig A's scan only")
        assert elsewhere_done(driver) is None, "a complete scan shown as running"

        choose_rig(driver, "rig-b")
        wait_for(driver, lambda d: [r[1] for r in rows(d)] == ["rig-b"] and elsewhere_done(d) is not None,
                 "rig B's scan only, running elsewhere")
        # (The page draws its rows anew each second: each look is a wait for a whole one.)
        b_id, _, _, points = wait_for(driver, lambda d: next(iter(rows(d)), None), "rig B's row")
        assert f"/ {LONG_POINTS} points" in points, points
        first = wait_for(driver, lambda d: (elsewhere_done(d),) if elsewhere_done(d) is not None else None,
                         "rig B's progress")[0]
        assert first < LONG_POINTS, first
        # The page goes on counting the other process's samples as they are stored: no reload.
        wait_for(driver, lambda d: (elsewhere_done(d) or 0) > first, "rig B's progress advancing in the page")
        assert long_scan.poll() is None, "rig B's scan ended before the test watched it"

        # Its map, as far as it goes, and drawn again as it grows.
        click_fresh(driver, (By.CSS_SELECTOR, f"#history-table tbody tr[data-id='{b_id}']"))
        wait_for(driver, lambda d: detail_map_samples(d) > 0 and d.execute_script(
            "const i = document.getElementById('detail-map'); return i.complete && i.naturalWidth > 0;"),
            "the map of the scan running elsewhere")
        drawn = detail_map_samples(driver)
        wait_for(driver, lambda d: detail_map_samples(d) > drawn, "its map drawn again with more samples")
        driver.save_screenshot(SCREENSHOT)

        choose_rig(driver, "")
        wait_for(driver, lambda d: sorted(r[1] for r in rows(d)) == ["rig-a", "rig-b"], "every rig's scans again")

        # Killed, the other process holds no run lock: its scan shows as interrupted.
        long_scan.send_signal(signal.SIGKILL)
        long_scan.wait(timeout=DEADLINE_S)
        wait_for(driver, lambda d: (b_id, "interrupted") in [(r[0], r[2]) for r in rows(d)],
                 "rig B's scan interrupted once its process was killed")
        assert elsewhere_done(driver) is None, "an interrupted scan shown as running"
    finally:
        if driver:
            driver.quit()
        if long_scan and long_scan.poll() is None:
            long_scan.kill()
            long_scan.wait(timeout=DEADLINE_S)
        if console:
            console.stop()
        schema.drop()


def main():
    return run_in_scratch_folders("palp_browser_rigs_", (two_rigs_one_database,), lambda test, folder: test(folder))


if __name__ == "__main__":
    sys.exit(main())
