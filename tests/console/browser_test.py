#!/usr/bin/python3
"""The operator console in a real browser (headless Chromium driven by Selenium): start a scan
of a small simulated fixture picked from the console's configuration folder, watch progress and
map appear, pause, resume, stop, find the scan in the history, open its map and download its
CSV; compare two scans' maps at one colour scale; watch an adaptive scan's probe order and
posterior std; watch a continuous scan's progress in lines and readings and open its map; click
a point of a curve scan's map for its force-indentation curve and switch to its modulus map; and
with a token, the page and the API answer 401 until it is given. Takes the README's screenshot
on the way.

Usage: browser_test.py PALPATE FIXTURE SCREENSHOT
"""
import json
import os
import re
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request

from browser_support import DEADLINE_S, Console, browser, click_fresh, run_in_scratch_folders, wait_for
from selenium.common.exceptions import NoSuchElementException, StaleElementReferenceException
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.by import By
from selenium.webdriver.support import expected_conditions as EC
from selenium.webdriver.support.ui import Select

PALPATE, FIXTURE, SCREENSHOT = sys.argv[1:4]


def status_of(url, headers=None):
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as e:
        return e.code


def fresh_text(driver, locator):
    """The text of the element `locator` finds; empty while the page re-renders it (or it is not there)."""
    try:
        return driver.find_element(*locator).text
    except (StaleElementReferenceException, NoSuchElementException):
        return ""


def text_of(driver, element_id):
    return driver.find_element(By.ID, element_id).text


def stored_samples(console, scan_id=1):
    """The samples the API says scan `scan_id` has stored."""
    with urllib.request.urlopen(f"{console.url}api/scans/{scan_id}", timeout=DEADLINE_S) as r:
        return json.load(r)["samples"]


def done_points(driver):
    m = re.match(r"(\d+) / (\d+) points", text_of(driver, "progress-text"))
    return (int(m.group(1)), int(m.group(2))) if m else (0, 0)


def run_scan_from_the_page(folder, downloads):
    # The configuration comes from the console's folder, picked by name on the page.
    configs = os.path.join(folder, "configs")
    os.makedirs(configs)
    shutil.copy(FIXTURE, os.path.join(configs, "small_scan.toml"))
    console = Console(PALPATE, folder, "--configs", configs)
    driver = browser(downloads, window_size="1400,1300")
    try:
        driver.get(console.url)
        wait_for(driver, lambda d: text_of(d, "connection") == "connected", "the live socket")
        with open(FIXTURE) as f:
            config = f.read()
        wait_for(driver, lambda d: "small_scan.toml" in [o.text for o in Select(
            d.find_element(By.ID, "config-pick")).options], "the configuration folder's list")
        Select(driver.find_element(By.ID, "config-pick")).select_by_visible_text("small_scan.toml")
        wait_for(driver, lambda d: d.find_element(By.ID, "config-text").get_property("value") == config,
                 "the picked configuration's text")
        driver.find_element(By.ID, "btn-plan").click()
        wait_for(driver, lambda d: "points" in text_of(d, "plan"), "the plan")
        assert "60" in text_of(driver, "plan"), text_of(driver, "plan")

        driver.find_element(By.ID, "btn-start").click()
        wait_for(driver, lambda d: done_points(d)[0] >= 3, "progress")
        # The rig panel's force strip chart has the probes' forces in it.
        wait_for(driver, lambda d: int(d.find_element(By.ID, "force-chart").get_attribute("data-points")) >= 2,
                 "the tip force strip chart's points")
        assert re.match(r"\d+\.\d{3} N", text_of(driver, "rig-force")), text_of(driver, "rig-force")
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('live-map'); return i.complete && i.naturalWidth > 0;"),
            "the live map image")
        driver.save_screenshot(SCREENSHOT)

        driver.find_element(By.ID, "btn-pause").click()
        wait_for(driver, lambda d: text_of(d, "run-state") == "paused", "paused")
        # The badge may say paused as soon as the request is taken (the rig's polled state); the
        # session holds once the probe in progress is stored and its "pause" event is logged.
        wait_for(driver, lambda d: " pause:" in text_of(d, "events"), "the session's pause event")
        # Held from then on: what is stored stays as it was, and the page shows it so, however
        # often it is looked at.
        held = stored_samples(console)
        wait_for(driver, lambda d: done_points(d)[0] == held, "the page showing the held scan's samples")
        for look in range(20):
            assert stored_samples(console) == held, f"the scan kept probing while paused (look {look})"
            assert done_points(driver)[0] == held, f"the page shows progress while paused (look {look})"
        driver.find_element(By.ID, "btn-resume").click()
        wait_for(driver, lambda d: text_of(d, "run-state") == "running", "running again")
        wait_for(driver, lambda d: done_points(d)[0] > held + 1, "progress after resume")
        driver.find_element(By.ID, "btn-stop").click()
        wait_for(driver, lambda d: text_of(d, "run-state") == "interrupted", "interrupted")
        events = text_of(driver, "events")
        for kind in ("pause", "resume", "stop"):
            assert f" {kind}:" in events, events

        # The history lists it; its map and CSV download.
        driver.find_element(By.ID, "btn-refresh").click()
        row_selector = (By.CSS_SELECTOR, "#history-table tbody tr[data-id='1']")
        wait_for(driver, lambda d: "interrupted" in fresh_text(d, row_selector),
                 "the interrupted scan in the history")
        click_fresh(driver, row_selector)
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('detail-map'); return i.complete && i.naturalWidth > 0;"),
            "the scan's map in the history")
        assert not driver.find_element(By.ID, "btn-detail-resume").get_attribute("hidden")
        # Its probes fitted their curves (the default method): its modulus map can be switched to.
        wait_for(driver, lambda d: d.find_element(By.ID, "map-kind-modulus").is_enabled(),
                 "the modulus switch of a scan that fitted its curves")
        driver.find_element(By.ID, "dl-csv").click()
        csv = os.path.join(downloads, "scan_1.csv")
        deadline = time.time() + DEADLINE_S
        while not os.path.exists(csv) and time.time() < deadline:
            time.sleep(0.2)
        assert os.path.exists(csv), os.listdir(downloads)
        with open(csv) as f:
            lines = f.read().splitlines()
        assert lines[0].startswith("probe_order,ix,iy,x_mm"), lines[0]
        assert len(lines) - 1 == done_points(driver)[0] or len(lines) > 3, len(lines)
        with urllib.request.urlopen(console.url + "api/scans/1") as r:
            scan = json.load(r)
        assert scan["scan"]["status"] == "interrupted"
        assert scan["samples"] == len(lines) - 1, (scan["samples"], len(lines))
    finally:
        driver.quit()
        console.stop()


def compare_two_scans(folder, downloads):
    # Two scans by `palpate scan` (the second of a phantom twice as stiff), compared on the page.
    one_ball = os.path.join(os.path.dirname(FIXTURE), "test_one_ball.toml")
    with open(one_ball) as f:
        stiffer = f.read().replace("youngs_modulus_kpa = 90", "youngs_modulus_kpa = 180")
    stiffer_path = os.path.join(folder, "stiffer.toml")
    with open(stiffer_path, "w") as f:
        f.write(stiffer)
    for config in (one_ball, stiffer_path):
        subprocess.run([PALPATE, "scan", "--quiet", "--no-map", "--config", config,
                        "--db", os.path.join(folder, "console.db")], check=True, capture_output=True, timeout=120)
    console = Console(PALPATE, folder)
    driver = browser(downloads, window_size="1400,1300")
    try:
        driver.get(console.url)
        for scan_id in (1, 2):
            wait_for(driver, lambda d: d.find_elements(By.CSS_SELECTOR, f".compare-pick[data-id='{scan_id}']"),
                     f"scan {scan_id} in the history")
            click_fresh(driver, (By.CSS_SELECTOR, f".compare-pick[data-id='{scan_id}']"))
        wait_for(driver, lambda d: d.find_element(By.ID, "btn-compare").is_enabled(), "the compare button")
        driver.find_element(By.ID, "btn-compare").click()
        for which in ("compare-a", "compare-b"):
            wait_for(driver, lambda d: d.execute_script(
                f"const i = document.getElementById('{which}'); return i.complete && i.naturalWidth > 0;"),
                f"the {which} map image")
        with urllib.request.urlopen(console.url + "api/compare?a=1&b=2") as r:
            compared = json.load(r)
        range_element = driver.find_element(By.ID, "compare-range")
        lo, hi = float(range_element.get_attribute("data-min")), float(range_element.get_attribute("data-max"))
        assert (lo, hi) == (compared["common"]["value_min_n_per_mm"], compared["common"]["value_max_n_per_mm"])
        assert lo == min(compared["a"]["value_min_n_per_mm"], compared["b"]["value_min_n_per_mm"]), compared
        assert hi == max(compared["a"]["value_max_n_per_mm"], compared["b"]["value_max_n_per_mm"]), compared
        assert f"{lo:.3f} .. {hi:.3f} N/mm" in range_element.text, range_element.text
        for which in ("a", "b"):  # each image drawn at the common range
            src = driver.find_element(By.ID, "compare-" + which).get_attribute("src")
            assert src.endswith(compared[which]["map"]) and "min=" in src and "max=" in src, (src, compared)
    finally:
        driver.quit()
        console.stop()


def adaptive_live_view(folder, downloads):
    # An adaptive scan started from the page: the live view shows its probe order and its
    # posterior std image.
    configs = os.path.join(folder, "configs")
    os.makedirs(configs)
    shutil.copy(os.path.join(os.path.dirname(FIXTURE), "adaptive_small_phantom.toml"),
                os.path.join(configs, "adaptive.toml"))
    console = Console(PALPATE, folder, "--configs", configs)
    driver = browser(downloads, window_size="1400,1300")
    try:
        driver.get(console.url)
        wait_for(driver, lambda d: text_of(d, "connection") == "connected", "the live socket")
        wait_for(driver, lambda d: "adaptive.toml" in [o.text for o in Select(
            d.find_element(By.ID, "config-pick")).options], "the configuration folder's list")
        Select(driver.find_element(By.ID, "config-pick")).select_by_visible_text("adaptive.toml")
        wait_for(driver, lambda d: "strategy = \"adaptive\"" in d.find_element(By.ID, "config-text").get_property("value"),
                 "the picked configuration's text")
        driver.find_element(By.ID, "btn-start").click()
        wait_for(driver, lambda d: int(d.find_element(By.ID, "live-canvas").get_attribute("data-probes")) >= 10,
                 "the probed points in the live view")
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('live-std'); return i.complete && i.naturalWidth > 0;"),
            "the posterior std image")
        assert driver.find_element(By.ID, "live-std-figure").is_displayed()
        with urllib.request.urlopen(console.url + "api/scans/1/posterior") as r:
            posterior = json.load(r)
        assert len(posterior["probes"]) >= 10, len(posterior["probes"])
    finally:
        driver.quit()
        console.stop()


def continuous_scan_progress(folder, downloads):
    # A continuous scan started from the page: its progress counts lines and readings, and the
    # history shows its lines, readings and map.
    configs = os.path.join(folder, "configs")
    os.makedirs(configs)
    with open(os.path.join(os.path.dirname(FIXTURE), "test_one_ball.toml")) as f:
        config = f.read()
    for old, new in (('strategy = "raster"', 'strategy = "continuous"'),
                     ("origin_mm = [71, 18.5]", "origin_mm = [65, 16.5]"), ("size_mm = [10, 6]", "size_mm = [20, 12]")):
        assert old in config, old
        config = config.replace(old, new, 1)
    with open(os.path.join(configs, "continuous.toml"), "w") as f:
        f.write(config)
    console = Console(PALPATE, folder, "--configs", configs)
    driver = browser(downloads, window_size="1400,1300")
    try:
        driver.get(console.url)
        wait_for(driver, lambda d: text_of(d, "connection") == "connected", "the live socket")
        wait_for(driver, lambda d: "continuous.toml" in [o.text for o in Select(
            d.find_element(By.ID, "config-pick")).options], "the configuration folder's list")
        Select(driver.find_element(By.ID, "config-pick")).select_by_visible_text("continuous.toml")
        wait_for(driver, lambda d: "strategy = \"continuous\"" in d.find_element(By.ID, "config-text").get_property("value"),
                 "the picked configuration's text")
        driver.find_element(By.ID, "btn-start").click()
        progress = re.compile(r"^(\d+) / 11 lines, \d+\.\d\d lines/s, ETA .*, (\d+) readings$")
        wait_for(driver, lambda d: (m := progress.match(text_of(d, "progress-text"))) and m.group(1) == "11",
                 "the progress of all 11 lines")
        deadline = time.time() + DEADLINE_S
        while True:
            with urllib.request.urlopen(console.url + "api/scans/1") as r:
                scan = json.load(r)
            if (scan["scan"]["status"] == "complete" and scan["maps"]) or time.time() > deadline:
                break
            time.sleep(0.2)
        assert scan["scan"]["status"] == "complete", scan["scan"]
        shown = int(progress.match(text_of(driver, "progress-text")).group(2))
        assert shown == scan["readings"] > 0, (shown, scan["readings"])
        driver.find_element(By.ID, "btn-refresh").click()
        row_selector = (By.CSS_SELECTOR, "#history-table tbody tr[data-id='1']")
        wait_for(driver, lambda d: f"{scan['readings']} readings" in fresh_text(d, row_selector),
                 "the scan's readings in the history")
        click_fresh(driver, row_selector)
        wait_for(driver, lambda d: f"11 lines, {scan['readings']} readings" in text_of(d, "detail-title"),
                 "the scan's lines and readings in its detail")
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('detail-map'); return i.complete && i.naturalWidth > 0;"),
            "the continuous scan's map in the history")
    finally:
        driver.quit()
        console.stop()


def curve_view(folder, downloads):
    # A scan that fits its curves (by `palpate scan`, 3 x 2 points): clicking a point of its map
    # opens that point's force-indentation curve, and the switch shows its modulus map.
    with open(os.path.join(os.path.dirname(FIXTURE), "uniform_phantom.toml")) as f:
        config = f.read()
    assert "size_mm = [80, 25]" in config
    config_path = os.path.join(folder, "curves.toml")
    with open(config_path, "w") as f:
        f.write(config.replace("size_mm = [80, 25]", "size_mm = [2, 1]", 1))
    subprocess.run([PALPATE, "scan", "--quiet", "--no-map", "--config", config_path,
                    "--db", os.path.join(folder, "console.db")], check=True, capture_output=True, timeout=120)
    console = Console(PALPATE, folder)
    driver = browser(downloads, window_size="1400,1300")
    try:
        driver.get(console.url)
        row_selector = (By.CSS_SELECTOR, "#history-table tbody tr[data-id='1']")
        wait_for(driver, lambda d: "complete" in fresh_text(d, row_selector), "the curve scan in the history")
        click_fresh(driver, row_selector)
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('detail-map'); return i.complete && i.naturalWidth > 0;"),
            "the scan's map in the history")
        stiffness_src = driver.find_element(By.ID, "detail-map").get_attribute("src")
        assert "/api/scans/1/map.png" in stiffness_src, stiffness_src
        assert text_of(driver, "map-unit") == "colour bar in N/mm", text_of(driver, "map-unit")
        assert driver.find_element(By.ID, "map-kind-modulus").is_enabled()

        # A click a tenth of the map's height above its bottom edge, half way across: the grid
        # point (1, 0) at x 11, y 10 mm is the nearest.
        with urllib.request.urlopen(console.url + "api/scans/1") as r:
            area = json.load(r)["map_area"]
        x, y = driver.execute_script("""
            const [area, img] = [arguments[0], document.getElementById('detail-map')];
            img.scrollIntoView({block: 'center'});
            const r = img.getBoundingClientRect(), s = r.width / area.image_px[0];
            const [left, top, width, height] = area.map_px;
            return [r.left + (left + 0.5 * width) * s, r.top + (top + 0.9 * height) * s];""", area)
        actions = ActionBuilder(driver)
        actions.pointer_action.move_to_location(int(x), int(y)).click()
        actions.perform()
        wait_for(driver, lambda d: int(d.find_element(By.ID, "curve-plot").get_attribute("data-readings")) > 0,
                 "the clicked point's curve")
        with urllib.request.urlopen(console.url + "api/scans/1/curve?ix=1&iy=0") as r:
            curve = json.load(r)
        plotted = int(driver.find_element(By.ID, "curve-plot").get_attribute("data-readings"))
        assert plotted == len(curve["readings"]) > 10, (plotted, len(curve["readings"]))
        assert len(driver.find_elements(By.CSS_SELECTOR, "#curve-plot circle.reading")) == plotted
        assert "ix 1, iy 0" in text_of(driver, "curve-point"), text_of(driver, "curve-point")
        modulus_kpa = curve["sample"]["modulus_kpa"]
        assert text_of(driver, "curve-modulus") == f"{modulus_kpa:.1f} kPa", (text_of(driver, "curve-modulus"), modulus_kpa)
        assert "N/mm at 0.50 mm depth" in text_of(driver, "curve-stiffness"), text_of(driver, "curve-stiffness")
        assert "fitted to the curve" in text_of(driver, "curve-contact"), text_of(driver, "curve-contact")

        # The switch: the modulus map, its colour bar in kPa, and back.
        driver.find_element(By.ID, "map-kind-modulus").click()
        wait_for(driver, lambda d: "/api/scans/1/modulus.png" in d.find_element(By.ID, "detail-map").get_attribute("src"),
                 "the modulus map's source")
        wait_for(driver, lambda d: d.execute_script(
            "const i = document.getElementById('detail-map'); return i.complete && i.naturalWidth > 0;"),
            "the modulus map image")
        assert text_of(driver, "map-unit") == "colour bar in kPa", text_of(driver, "map-unit")
        assert driver.find_element(By.ID, "dl-png").get_attribute("href").endswith("/api/scans/1/modulus.png")
        driver.find_element(By.ID, "map-kind-stiffness").click()
        wait_for(driver, lambda d: d.find_element(By.ID, "detail-map").get_attribute("src") == stiffness_src,
                 "the stiffness map again")
        assert text_of(driver, "map-unit") == "colour bar in N/mm", text_of(driver, "map-unit")
    finally:
        driver.quit()
        console.stop()


def token_is_required(folder, downloads):
    env = {k: v for k, v in os.environ.items() if k != "PALPATE_TOKEN"}
    refused = subprocess.run([PALPATE, "serve", "--db", os.path.join(folder, "console.db"), "--listen", "0.0.0.0:0"],
                             env=env, capture_output=True, text=True, timeout=30)
    assert refused.returncode == 2, (refused.returncode, refused.stderr)
    assert "token" in refused.stderr, refused.stderr
    console = Console(PALPATE, folder, "--token", "bench-secret-0123456789")
    driver = browser(downloads, window_size="1400,1300")
    try:
        assert status_of(console.url) == 401
        assert status_of(console.url + "api/scans") == 401
        assert status_of(console.url + "api/scans", {"Authorization": "Bearer bench-secret-0123456789"}) == 200
        driver.get(console.url)
        assert "token" in driver.find_element(By.TAG_NAME, "body").text
        driver.get(console.url + "login?token=bench-secret-0123456789")
        wait_for(driver, lambda d: text_of(d, "connection") == "connected", "the page after login")
    finally:
        driver.quit()
        console.stop()


def main():
    def run(test, folder):
        downloads = os.path.join(folder, "downloads")
        os.makedirs(downloads)
        test(folder, downloads)

    return run_in_scratch_folders("palp_browser_", (run_scan_from_the_page, compare_two_scans, adaptive_live_view,
                                                    continuous_scan_progress, curve_view, token_is_required), run)


if __name__ == "__main__":
    sys.exit(main())
