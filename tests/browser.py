"""A real headless Chromium (Debian's chromium + chromium-driver, driven by Selenium) for the viewer's tests.

Where Chromium is not installed the tests skip, except under CI (``CI`` set), where .ci/run installs it and
a missing browser is a failure, not a skip.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable

import cv2
import numpy as np
import pytest

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
WINDOW = (1000, 700)
SCENE_WIDTH = 560  # the 3-D canvas left of viser's control panel (which floats on the right)


def start_browser():
    if CHROMIUM is None or CHROMEDRIVER is None:
        message = "chromium and chromium-driver are not installed (apt install chromium chromium-driver)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    from selenium import webdriver

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", f"--window-size={WINDOW[0]},{WINDOW[1]}",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars"):  # fmt: skip
        options.add_argument(arg)  # WebGL in software: the machine has no GPU
    # No speculative connections: one Chromium opens and never uses would hold each viewer's stop for the
    # handshake timeout of viser's WebSocket server (6 s and more per viewer closed).
    options.add_experimental_option("prefs", {"net.network_prediction_options": 2})
    return webdriver.Chrome(options=options, service=webdriver.ChromeService(executable_path=CHROMEDRIVER))


def screenshot(driver) -> np.ndarray:
    """(H, W, 3) uint8 RGB of the whole window."""
    bgr = cv2.imdecode(np.frombuffer(driver.get_screenshot_as_png(), np.uint8), cv2.IMREAD_COLOR)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def scene(image: np.ndarray) -> np.ndarray:
    """The 3-D canvas's part of a screenshot, below the notifications, left of the panel."""
    return image[160:, :SCENE_WIDTH]


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    """The fraction of pixels that differ by more than 30 (of 255) in some channel."""
    return float((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > 30).mean())


def wait_for(driver, condition: Callable[[np.ndarray], bool], timeout_s: float = 30.0) -> np.ndarray:
    """Screenshots until ``condition(scene)`` holds; returns that scene (fails after ``timeout_s``: the page
    never drew what was expected)."""
    deadline = time.monotonic() + timeout_s
    while True:
        image = scene(screenshot(driver))
        if condition(image):
            return image
        if time.monotonic() > deadline:
            pytest.fail(f"the viewer did not draw the expected picture in {timeout_s:g} s")
        time.sleep(0.3)


def stable(driver, timeout_s: float = 30.0) -> np.ndarray:
    """The scene once two screenshots 0.5 s apart agree (the client has drawn what it was sent)."""
    last = scene(screenshot(driver))
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.5)
        now = scene(screenshot(driver))
        if changed_fraction(now, last) < 1e-4:
            return now
        last = now
    pytest.fail(f"the viewer's picture did not settle in {timeout_s:g} s")
