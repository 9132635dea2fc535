"""Headless Chromium check of an HTML page: screenshot, JavaScript errors, drawn pixels.

Drives the system's Chromium (Debian ``chromium`` + ``chromium-driver``) through selenium with the
driver given explicitly (nothing is downloaded), a fresh profile and no background networking, so a
page that needs the network to draw shows up as blank or as an error.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["BrowserUnavailable", "PageCheck", "find_browser", "check_page", "drawn_fraction", "verify_viewer"]

_BROWSERS = ("chromium", "chromium-browser", "google-chrome")
_DRIVERS = ("chromedriver",)
CHROME_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader",
)


class BrowserUnavailable(RuntimeError):
    """No Chromium / chromedriver pair or no selenium on this machine."""


@dataclass
class PageCheck:
    """Result of :func:`check_page`: the screenshot path, the SEVERE browser-log messages (JavaScript
    errors, failed loads), the page's ``document.body.dataset`` and the drawn fraction of the centre."""

    screenshot: Path
    errors: list[str] = field(default_factory=list)
    dataset: dict = field(default_factory=dict)
    centre_drawn_fraction: float = 0.0
    after: dict = field(default_factory=dict)


def find_browser() -> tuple[str, str]:
    """(browser, driver) executables on PATH; BrowserUnavailable naming what is missing.  HOPLIB_NO_BROWSER=1
    hides an installed browser (a run then behaves as on a machine without one)."""
    if os.environ.get("HOPLIB_NO_BROWSER", "") not in ("", "0"):
        raise BrowserUnavailable("HOPLIB_NO_BROWSER is set: the headless browser is hidden")
    b = next((shutil.which(n) for n in _BROWSERS if shutil.which(n)), None)
    d = next((shutil.which(n) for n in _DRIVERS if shutil.which(n)), None)
    if not b or not d:
        raise BrowserUnavailable(
            "no headless browser: install Debian's chromium and chromium-driver "
            f"(found browser={b or 'none'}, driver={d or 'none'})")
    try:
        import selenium  # noqa: F401
    except ImportError as exc:
        raise BrowserUnavailable("selenium is not installed (pip install selenium)") from exc
    return b, d


def drawn_fraction(png: str | os.PathLike, box: float = 0.5, background=(255, 255, 255),
                   tol: int = 24) -> float:
    """Fraction of the pixels of the central ``box`` (fraction of width and height) of the image
    ``png`` whose colour differs from ``background`` (RGB 0..255) by more than ``tol`` in any channel."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(png))
    rgb = img[..., :3] * 255.0 if img.dtype.kind == "f" else img[..., :3].astype(float)
    h, w = rgb.shape[:2]
    y0, y1 = int(h * (1 - box) / 2), int(h * (1 + box) / 2)
    x0, x1 = int(w * (1 - box) / 2), int(w * (1 + box) / 2)
    c = rgb[y0:y1, x0:x1]
    diff = np.abs(c - np.asarray(background, float)).max(axis=-1)
    return float(np.mean(diff > tol))


def check_page(html: str | os.PathLike, screenshot: str | os.PathLike, width: int = 1200, height: int = 800,
               ready_key: str = "hoplibReady", timeout_s: float = 60.0,
               after_ready_js: str | None = None) -> PageCheck:
    """Load ``html`` (a local file) headless, wait until ``document.body.dataset[ready_key]`` is '1'
    (or ``timeout_s`` s), save a ``width`` x ``height`` px PNG screenshot to ``screenshot``, and return
    the SEVERE browser-log entries, the page's dataset and :func:`drawn_fraction` of the screenshot.
    ``after_ready_js``, if given, then runs in the page; once the ready flag is '1' again the dataset
    is recorded in ``PageCheck.after`` (for checks of the page's controls)."""
    from selenium import webdriver
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.support.ui import WebDriverWait

    browser, driver_path = find_browser()
    page = Path(html).resolve()
    if not page.is_file():
        raise FileNotFoundError(f"page {str(html)!r} does not exist")
    out = Path(screenshot)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hoplib-chromium-") as profile:
        opts = webdriver.ChromeOptions()
        opts.binary_location = browser
        for f in CHROME_FLAGS:
            opts.add_argument(f)
        opts.add_argument(f"--user-data-dir={profile}")
        opts.add_argument(f"--window-size={int(width)},{int(height)}")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        drv = webdriver.Chrome(service=Service(executable_path=driver_path), options=opts)
        try:
            drv.get(page.as_uri())
            ready = f"return document.body.dataset.{ready_key} === '1'"
            dump = "return Object.assign({}, document.body.dataset)"
            try:
                WebDriverWait(drv, timeout_s).until(lambda d: d.execute_script(ready))
            except TimeoutException:
                pass  # reported below: no ready flag in the dataset
            dataset = dict(drv.execute_script(dump) or {})
            tmp = out.with_name(f".{out.name}.tmp.png")
            if not drv.save_screenshot(str(tmp)):
                raise RuntimeError(f"chromium could not take a screenshot of {page.name}")
            os.replace(tmp, out)
            after = {}
            if after_ready_js:
                drv.execute_script(after_ready_js)
                try:
                    WebDriverWait(drv, timeout_s).until(lambda d: d.execute_script(ready))
                except TimeoutException:
                    pass
                after = dict(drv.execute_script(dump) or {})
            errors = [e["message"] for e in drv.get_log("browser") if e.get("level") == "SEVERE"]
        finally:
            drv.quit()
    if dataset.get(ready_key) != "1":
        errors.append(f"page did not set document.body.dataset.{ready_key} within {timeout_s:g} s")
    return PageCheck(out, errors, dataset, drawn_fraction(out), after)


def verify_viewer(html: str | os.PathLike, screenshot: str | os.PathLike, expected_shown: int | None = None,
                  min_drawn_fraction: float = 0.05) -> PageCheck:
    """:func:`check_page` of a :mod:`hoplib.report.viewer` page, raising RuntimeError (and removing the
    screenshot) when the page logged an error, drew less than ``min_drawn_fraction`` of its centre, or
    shows a number of trajectories other than ``expected_shown``."""
    res = check_page(html, screenshot)
    problems = list(res.errors)
    if res.centre_drawn_fraction < min_drawn_fraction:
        problems.append(f"centre of the screenshot is blank ({100 * res.centre_drawn_fraction:.1f} % drawn, "
                        f"need {100 * min_drawn_fraction:.1f} %)")
    shown = res.dataset.get("hoplibShown")
    if expected_shown is not None and str(shown) != str(int(expected_shown)):
        problems.append(f"page shows {shown} trajectories, expected {int(expected_shown)}")
    if problems:
        Path(screenshot).unlink(missing_ok=True)
        raise RuntimeError(f"viewer check of {Path(html).name} failed: " + "; ".join(problems))
    return res
