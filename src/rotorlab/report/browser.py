"""Check a written report in a real browser (headless Chromium driven by selenium).

Loads the page from disk and reports console errors, requests leaving the page (there must be
none: the report is self-contained), whether every figure was drawn (PNG decoded with a size,
plotly div holding an SVG with its traces) and which sections and chapters are present; saves
one screenshot per chapter (or per top-level section) and optionally the page printed to PDF.

Chromium and its driver come from the distribution (Debian: ``apt-get install chromium
chromium-driver``); :func:`find_chromium` returns ``None`` where they are missing so a test
can skip with the reason. selenium is in the ``test`` extra.

Examples
--------
>>> find_chromium() is None or len(find_chromium()) == 2
True
"""

from __future__ import annotations

import base64
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

_BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
_DRIVERS = ("chromedriver",)

_FIGURES_JS = """
const done = arguments[arguments.length - 1];
const figs = Array.from(document.querySelectorAll('figure.report-figure'));
Promise.all(figs.map(async (f) => {
  const r = await check(f);
  r.unlabelled = f.dataset.unlabelled || '';
  const cap = f.querySelector('figcaption');
  r.caption = cap ? cap.textContent.slice(0, 120) : '';
  return r;
})).then(done, (e) => done([{id: 'script', kind: 'error', ok: false, why: String(e)}]));
async function check(f) {
  const kind = f.dataset.kind;
  if (kind === 'png') {
    const img = f.querySelector('img');
    if (!img) return {id: f.id, kind, ok: false, why: 'no img'};
    try { await img.decode(); } catch (e) { return {id: f.id, kind, ok: false, why: String(e)}; }
    return {id: f.id, kind, ok: img.naturalWidth > 0 && img.naturalHeight > 0,
            why: img.naturalWidth + 'x' + img.naturalHeight};
  }
  const div = f.querySelector('.plotly-graph-div');
  const svg = div && div.querySelector('svg.main-svg');
  const traces = div ? div.querySelectorAll('g.trace, g.hm, .heatmaplayer image').length : 0;
  return {id: f.id, kind, ok: !!svg && traces > 0, why: (svg ? 'svg' : 'no svg') +
          ', ' + traces + ' traces'};
}
"""

_SECTIONS_JS = """
return Array.from(document.querySelectorAll('section.chapter, section.section')).map(
  (s) => ({id: s.id, kind: s.className, title: s.dataset.title || ''}));
"""

_REQUESTS_JS = """
return performance.getEntriesByType('resource').map((e) => e.name)
  .filter((n) => !n.startsWith('data:') && !n.startsWith('file:') && !n.startsWith('blob:'));
"""


def find_chromium() -> tuple[str, str] | None:
    """Return ``(browser, driver)`` executables, or ``None`` when either is missing.

    ``ROTORLAB_CHROMIUM`` and ``ROTORLAB_CHROMEDRIVER`` override the search of ``PATH``.
    """
    browser = os.environ.get("ROTORLAB_CHROMIUM") or next(
        (p for p in map(shutil.which, _BROWSERS) if p), None)
    driver = os.environ.get("ROTORLAB_CHROMEDRIVER") or next(
        (p for p in map(shutil.which, _DRIVERS) if p), None)
    if not browser or not driver:
        return None
    return browser, driver


@dataclass
class BrowserCheck:
    """What the browser saw (see :func:`check_report`)."""

    path: str
    console_errors: list[str] = field(default_factory=list)
    external_requests: list[str] = field(default_factory=list)
    figures: list[dict] = field(default_factory=list)
    sections: list[dict] = field(default_factory=list)
    screenshots: list[str] = field(default_factory=list)
    pdf: str | None = None
    pdf_pages: int = 0

    @property
    def chapters(self) -> list[dict]:
        """The ``section.chapter`` elements (id, title)."""
        return [s for s in self.sections if s["kind"] == "chapter"]

    def unlabelled(self) -> list[str]:
        """Figures with an axis lacking a label (``figure-3 (caption): axes 0: y``)."""
        return [f"{f['id']} ({f.get('caption', '')}): {f['unlabelled']}" for f in self.figures
                if f.get("unlabelled")]

    def problems(self) -> list[str]:
        """Everything wrong, one line each (empty: the page passed)."""
        out = [f"console error: {e}" for e in self.console_errors]
        out += [f"request leaving the page: {u}" for u in self.external_requests]
        out += [f"figure {f['id']} ({f['kind']}) not drawn: {f['why']}"
                for f in self.figures if not f["ok"]]
        return out


def _driver(width: int, height: int):
    found = find_chromium()
    if found is None:
        raise FileNotFoundError("no chromium and chromedriver on PATH (Debian: apt-get install "
                                "chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = found[0]
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", "--no-first-run", "--disable-extensions",
                "--disable-background-networking", f"--window-size={width},{height}"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    os.environ.setdefault("SE_OFFLINE", "true")  # never let selenium-manager fetch a driver
    return webdriver.Chrome(service=Service(executable_path=found[1]), options=opts)


def check_report(path: str | Path, screenshot_dir: str | Path | None = None, *,
                 prefix: str = "", pdf: bool = False, width: int = 1280, height: int = 1400,
                 timeout_s: float = 120.0) -> BrowserCheck:
    """Load ``path`` in headless Chromium and report what it saw.

    Parameters
    ----------
    path : path
        The report's HTML file.
    screenshot_dir : path, optional
        Where to write one PNG per chapter (per top-level section when the page has no
        chapters), named ``{prefix}{anchor}.png``, and ``{prefix}report.pdf`` if ``pdf``.
    prefix : str, optional
        File-name prefix of the screenshots.
    pdf : bool, optional
        Also print the page to PDF (A4) and count its pages.
    width, height : int, optional
        Window size (px).
    timeout_s : float, optional
        Page-load and script time limit (s).

    Returns
    -------
    BrowserCheck
    """
    path = Path(path).resolve()
    result = BrowserCheck(str(path))
    drv = _driver(width, height)
    try:
        drv.set_page_load_timeout(timeout_s)
        drv.set_script_timeout(timeout_s)
        drv.get(path.as_uri())
        result.figures = drv.execute_async_script(_FIGURES_JS)
        result.sections = drv.execute_script(_SECTIONS_JS)
        result.external_requests = drv.execute_script(_REQUESTS_JS)
        result.console_errors = [e["message"] for e in drv.get_log("browser")
                                 if e.get("level") == "SEVERE"]
        if screenshot_dir is not None:
            out = Path(screenshot_dir)
            out.mkdir(parents=True, exist_ok=True)
            shots = result.chapters or result.sections
            for s in shots:
                drv.execute_script("document.getElementById(arguments[0]).scrollIntoView();",
                                   s["id"])
                name = out / f"{prefix}{re.sub(r'[^A-Za-z0-9_.-]', '_', s['id'])}.png"
                drv.save_screenshot(str(name))
                result.screenshots.append(str(name))
            if pdf:
                from selenium.webdriver.common.print_page_options import PrintOptions

                opts = PrintOptions()
                opts.page_width, opts.page_height = 21.0, 29.7
                data = base64.b64decode(drv.print_page(opts))
                target = out / f"{prefix}report.pdf"
                target.write_bytes(data)
                result.pdf = str(target)
                result.pdf_pages = len(re.findall(rb"/Type\s*/Page[^s]", data))
    finally:
        drv.quit()
    return result
