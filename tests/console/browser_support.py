"""What the console's browser tests share: `palpate serve` as a child process, headless
Chromium driven by Selenium, waits on what the page shows (never on a stretch of time), and
running each test in a scratch folder of its own."""
import os
import re
import shutil
import subprocess
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.common.exceptions import StaleElementReferenceException
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

# The deadline of every wait on something the page or the API is to show: long enough for a
# loaded CI machine, reached only when it never comes.
DEADLINE_S = 60


class Console:
    """`palpate serve` on a free loopback port, stopped with SIGTERM; its database `db`, else a
    file in `folder`."""

    def __init__(self, palpate, folder, *args, db=None):
        self.process = subprocess.Popen(
            [palpate, "serve", "--db", db or os.path.join(folder, "console.db"), "--listen", "127.0.0.1:0", *args],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        match = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
        if not match:
            self.process.kill()
            raise AssertionError(f"no URL printed: {line!r} {self.process.stderr.read()}")
        self.url = match.group(1)

    def stop(self):
        self.process.terminate()
        code = self.process.wait(timeout=DEADLINE_S)
        assert code == 0, f"palpate serve exited {code}: {self.process.stderr.read()}"


def browser(downloads=None, window_size=None):
    """Headless Chromium; with `downloads`, files it downloads go there without asking."""
    options = webdriver.ChromeOptions()
    args = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
            "--disable-extensions"]
    if window_size:
        args.append(f"--window-size={window_size}")
    for arg in args:
        options.add_argument(arg)
    if downloads:
        options.add_experimental_option("prefs", {"download.default_directory": downloads,
                                                  "download.prompt_for_download": False})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    if downloads:
        driver.execute_cdp_cmd("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads})
    return driver


def wait_for(driver, condition, what, timeout=DEADLINE_S):
    """Polls `condition(driver)` until it is true (returned); fails naming `what` and showing the page."""
    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.2).until(condition)
    except Exception:
        raise AssertionError(f"timed out waiting for {what}; page says: "
                             f"{driver.find_element(By.TAG_NAME, 'body').text[:2000]}")


def click_fresh(driver, locator, attempts=10):
    """Clicks the element `locator` finds, finding it again if the page re-rendered it."""
    for _ in range(attempts):
        try:
            driver.find_element(*locator).click()
            return
        except StaleElementReferenceException:
            time.sleep(0.1)
    raise AssertionError(f"{locator} kept being re-rendered")


def run_in_scratch_folders(prefix, tests, run):
    """Runs each test through `run(test, folder)` in a fresh folder under one scratch folder,
    removed afterwards; prints each that passed."""
    work = tempfile.mkdtemp(prefix=prefix)
    try:
        for test in tests:
            folder = os.path.join(work, test.__name__)
            os.makedirs(folder)
            run(test, folder)
            print(f"{test.__name__}: passed")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0
