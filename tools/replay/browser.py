"""Debian's Chromium, headless, driven through WebDriver (chromium-driver + python3-selenium).

Used by tools/swarm_replay.py to render the replay page into video frames and PNGs, and by
tests/tooling/replay_test.py to use the page as a person would.
"""

import os
import shutil
import tempfile
import time
from pathlib import Path

CHROMIUM = os.environ.get("SWARM_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("SWARM_CHROMEDRIVER", "/usr/bin/chromedriver")

# As root and on a machine without a network, Chromium needs these; without the background
# networking flags it keeps trying to reach Google's hosts.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--hide-scrollbars", "--force-device-scale-factor=1",
         "--mute-audio", "--disable-extensions")


class BrowserError(Exception):
    """Chromium or chromedriver is missing or failed: exit status 3."""


class Browser:
    """A headless Chromium with a fresh profile; a context manager."""

    def __init__(self, width=1400, height=900):
        for path, pkg in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
            if not Path(path).is_file():
                raise BrowserError(f"{path} is missing (Debian package {pkg}; bash tools/setup.sh)")
        try:
            from selenium import webdriver
            from selenium.webdriver.chrome.service import Service
        except ImportError as e:
            raise BrowserError(f"python3-selenium is missing ({e}); bash tools/setup.sh") from e
        self.profile = tempfile.mkdtemp(prefix="swarm_replay_chromium_")
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for f in FLAGS:
            opts.add_argument(f)
        opts.add_argument(f"--user-data-dir={self.profile}")
        opts.add_argument(f"--window-size={width},{height}")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        try:
            self.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        except Exception as e:  # noqa: BLE001 - selenium raises many kinds
            shutil.rmtree(self.profile, ignore_errors=True)
            raise BrowserError(f"cannot start headless Chromium: {e}") from e
        self.driver.set_script_timeout(300)

    def open_page(self, path, fragment="", timeout_s=120):
        """Opens a page from the file system and waits until the replay is ready."""
        url = Path(path).resolve().as_uri() + (f"#{fragment}" if fragment else "")
        self.driver.get(url)
        deadline = time.monotonic() + timeout_s
        while True:
            st = self.driver.execute_script(
                "return [document.body && document.body.dataset.ready || '',"
                " document.body && document.body.dataset.error || '',"
                " document.readyState, typeof window.replay]")
            if st[0] == "1":
                return
            if st[1]:
                raise BrowserError(f"the page failed to load: {st[1]}")
            if st[2] == "complete" and st[3] == "undefined":
                raise BrowserError("the page's script did not run: "
                                   + "; ".join(self.console_errors()))
            if time.monotonic() > deadline:
                raise BrowserError(f"the page was not ready after {timeout_s} s")
            time.sleep(0.05)

    def console_errors(self):
        """Console messages of level SEVERE since the last call (uncaught errors among them)."""
        return [e["message"] for e in self.driver.get_log("browser") if e.get("level") == "SEVERE"]

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def close(self):
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
