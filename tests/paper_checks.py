"""Checks of an ``ionoheal paper`` report shared by the fast and the acceptance tests: every
number in report.md traced to the run's records, and the report opened in a real browser."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

# The paper's section, table, equation and figure numbers are the template's own words.
TEMPLATE_REFERENCE = re.compile(r"(Tables?|Eqs?\.|Figs?\.|§|ref\. \[)\s*\d+(\.\d+)*"
                                r"(\s*[–-]\s*\d+)?")
# A number standing alone: not part of a name (L0, test1, section_004, a hash 3fa2...).
NUMBER = re.compile(r"(?<![\w.])[+-]?\d+(?:\.\d+)?(?!\w|\.\d)")
CHROMIUM = Path("/usr/bin/chromium")
SECTIONS = ("The material model", "Table 3:", "Table 7:", "Table 8:", "Table 6:",
            "Taylor bar:", "Diagnosis of", "This run")


def report_numbers(text: str) -> list[str]:
    """The numbers of a report, as printed, the template's references left out; the
    figure links (paths) are not text."""
    text = re.sub(r"!\[[^\]]*\]\([^)]*\)", "", text)
    return NUMBER.findall(TEMPLATE_REFERENCE.sub("", text))


def _numbers_in(obj: object, found: list[float]) -> None:
    if isinstance(obj, bool) or obj is None:
        return
    if isinstance(obj, int | float):
        found.append(float(obj))
    elif isinstance(obj, str):
        found.extend(float(t) for t in NUMBER.findall(obj))
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _numbers_in(k, found)
            _numbers_in(v, found)
    elif isinstance(obj, list | tuple):
        for v in obj:
            _numbers_in(v, found)


def record_numbers(out: Path) -> list[float]:
    """Every number in the run's records: OUT/paper.json and OUT/<step>/step.json."""
    found: list[float] = []
    for path in [out / "paper.json", *sorted(out.glob("*/step.json"))]:
        _numbers_in(json.loads(path.read_text()), found)
    return found


def untraced(out: Path) -> list[str]:
    """The numbers of OUT/report.md that no record holds at the printed precision."""
    values = record_numbers(out)
    missing = []
    for token in report_numbers((out / "report.md").read_text()):
        decimals = len(token.split(".")[1]) if "." in token else 0
        target = float(token)
        tol = 0.5 * 10.0 ** -decimals * (1 + 1e-9)
        # a number printed to significant digits (%g) keeps its decimals; 0 decimals may
        # also be a rounded value: both are within half a unit of the last printed digit
        if not any(abs(v - target) <= tol for v in values):
            missing.append(token)
    return missing


def browser_check(report: Path, screenshot: Path) -> dict:
    """Open report.html in Debian's chromium through Playwright; the images that failed to
    load and the counts of images and tables. Skips with the reason when there is none."""
    sync = pytest.importorskip("playwright.sync_api", reason="playwright is not installed "
                               "(pip install -e '.[test]')")
    if not CHROMIUM.exists() and shutil.which("chromium") is None:
        pytest.skip("no browser: Debian's chromium (/usr/bin/chromium) is not installed; "
                    ".ci/run installs it")
    executable = str(CHROMIUM) if CHROMIUM.exists() else shutil.which("chromium")
    with sync.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update",
            "--disable-sync"])
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.goto(report.resolve().as_uri(), wait_until="load")
            state = page.evaluate("""() => ({
                images: document.images.length,
                broken: Array.from(document.images)
                    .filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt),
                tables: document.querySelectorAll('table').length,
                headings: Array.from(document.querySelectorAll('h2')).map(h => h.textContent),
            })""")
            page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return state
