#!/usr/bin/python3
"""Another site's page against the operator console, in a real browser (headless Chromium
driven by Selenium): a page served from another port of 127.0.0.1 tries to start a scan with a
<form enctype="text/plain"> POST, a no-cors fetch and a cors fetch with the console's header,
and to open the live socket, against a console without a token and against one with a token
after the operator logged in (the cookie set: SameSite ignores ports). The API then says that
no scan started, and the socket never opened.

Usage: browser_cross_origin_test.py PALPATE CONFIG
"""
import functools
import http.server
import json
import os
import re
import sys
import threading
import urllib.error
import urllib.request

from browser_support import DEADLINE_S, Console, browser, run_in_scratch_folders, wait_for
from selenium.webdriver.common.by import By

PALPATE, CONFIG = sys.argv[1:3]
TOKEN = "cross-origin-test-token-0123456789"


class ForeignSite:
    """A plain static web server on another free port of 127.0.0.1, serving one folder."""

    def __init__(self, folder):
        handler = functools.partial(QuietHandler, directory=folder)
        self.folder = folder
        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/"
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def stop(self):
        self.server.shutdown()
        self.server.server_close()
        self.thread.join(timeout=DEADLINE_S)


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def api(console, method, path, body=None, headers=None):
    """(status, parsed JSON or text) of a request the console's own client would make."""
    all_headers = {"X-Palpate-Client": "cross-origin-test", "Authorization": f"Bearer {TOKEN}"}
    all_headers.update(headers or {})
    data = body.encode() if body is not None else None
    request = urllib.request.Request(console.url + path.lstrip("/"), data=data, method=method, headers=all_headers)
    try:
        with urllib.request.urlopen(request, timeout=DEADLINE_S) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


def assert_no_scan(console, after):
    status, scans = api(console, "GET", "/api/scans")
    assert status == 200, (status, scans)
    assert scans["scans"] == [] and scans["running_here"] is None, f"after {after}: a scan started: {scans}"


def form_fields(config):
    """A field name and value whose text/plain form encoding ("name=value\\r\\n") is the whole
    configuration: split at the '=' of its last `key = value` line."""
    lines = config.rstrip("\n").split("\n")
    last = max(i for i, line in enumerate(lines) if re.match(r"^\s*[A-Za-z_]\w*\s*=", line))
    head, value = lines[last].split("=", 1)
    name = "\n".join(lines[:last] + [head])
    return name, value + ("\n" + "\n".join(lines[last + 1:]) if last + 1 < len(lines) else "")


def attack_page(console_url, config):
    name, value = form_fields(config)
    return f"""<!doctype html>
<meta charset="utf-8"><title>a page of another site</title>
<form id="form" method="POST" enctype="text/plain" action="{console_url}api/scans"></form>
<script>
const target = {json.dumps(console_url)};
const config = {json.dumps(config)};
const input = document.createElement('input');
input.type = 'hidden';
input.name = {json.dumps(name)};
input.value = {json.dumps(value)};
document.getElementById('form').appendChild(input);
</script>
"""


def attack(driver, site, console, config):
    # The console's URL is known once it runs: the foreign page is written now.
    with open(os.path.join(site.folder, "attack.html"), "w") as out:
        out.write(attack_page(console.url, config))
    # The form's body is a configuration the console would run, sent as its own page sends it.
    status, plan = api(console, "POST", "/api/plan", config.replace("\n", "\r\n"),
                       {"Content-Type": "application/toml"})
    assert status == 200, (status, plan)

    driver.get(site.url + "attack.html")
    result = driver.execute_async_script("""
        const done = arguments[arguments.length - 1];
        fetch(target + 'api/scans', {method: 'POST', mode: 'no-cors', credentials: 'include', body: config})
          .then(r => done('answered ' + r.type), e => done('failed ' + e));""")
    assert result.startswith("answered") or result.startswith("failed"), result
    assert_no_scan(console, f"a no-cors fetch ({result})")

    result = driver.execute_async_script("""
        const done = arguments[arguments.length - 1];
        fetch(target + 'api/scans', {method: 'POST', credentials: 'include', body: config,
                                     headers: {'X-Palpate-Client': 'x', 'Content-Type': 'application/toml'}})
          .then(r => done('answered ' + r.status), e => done('failed ' + e));""")
    assert result.startswith("failed"), f"a cors fetch with the console's header was answered: {result}"
    assert_no_scan(console, "a cors fetch")

    result = driver.execute_async_script("""
        const done = arguments[arguments.length - 1];
        const ws = new WebSocket(target.replace('http:', 'ws:') + 'api/live');
        ws.onopen = () => { ws.close(); done('opened'); };
        ws.onclose = () => done('closed');""")
    assert result == "closed", f"another site's page opened the live socket: {result}"

    driver.execute_script("document.getElementById('form').submit();")
    wait_for(driver, lambda d: d.current_url.startswith(console.url) and
             d.find_element(By.TAG_NAME, "body").text.strip() != "", "the console's answer to the form")
    answer = driver.find_element(By.TAG_NAME, "body").text
    assert_no_scan(console, f"a text/plain form (answered {answer[:300]!r})")


def without_token(folder, site, config):
    console = Console(PALPATE, folder)
    driver = browser()
    try:
        attack(driver, site, console, config)
    finally:
        driver.quit()
        console.stop()


def with_token_after_login(folder, site, config):
    console = Console(PALPATE, folder, "--token", TOKEN)
    driver = browser()
    try:
        driver.get(console.url + "login?token=" + TOKEN)
        wait_for(driver, lambda d: d.find_element(By.ID, "connection").text == "connected", "the page after login")
        assert any(c["name"] == "palpate_token" for c in driver.get_cookies()), driver.get_cookies()
        attack(driver, site, console, config)
    finally:
        driver.quit()
        console.stop()


def main():
    with open(CONFIG) as f:
        config = f.read()

    def run(test, folder):
        pages = os.path.join(folder, "site")
        os.makedirs(pages)
        site = ForeignSite(pages)
        try:
            test(folder, site, config)
        finally:
            site.stop()

    return run_in_scratch_folders("palp_cross_origin_", (without_token, with_token_after_login), run)


if __name__ == "__main__":
    sys.exit(main())
