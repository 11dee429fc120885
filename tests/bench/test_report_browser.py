"""The report in a real headless browser (Debian's chromium + chromedriver, via selenium).

``scripts/ensure-system-deps.sh`` installs the browser. In CI (``CI=true``) a missing browser is a
failure; elsewhere the test is skipped with the reason.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from pw_ray.bench import write_report

from .report_runs import synthetic_run

IN_CI = os.environ.get("CI", "").lower() in ("true", "1")


def _unavailable(reason: str) -> None:
    reason += " (scripts/ensure-system-deps.sh installs chromium and chromium-driver)"
    if IN_CI:
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _unavailable("selenium is not installed (pip install -e '.[test]')")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_path = shutil.which("chromedriver")
    if chromium is None or driver_path is None:
        _unavailable(f"no headless browser: chromium={chromium}, chromedriver={driver_path}")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium  # type: ignore[assignment]
    # --no-sandbox: CI containers run as root, where Chromium's sandbox cannot start
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1400,1000",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    driver.set_page_load_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


def _errors(driver: Any) -> list[str]:
    """Console errors since the last call: script errors and resources that failed to load."""
    return [entry["message"] for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


def _open(driver: Any, url: str) -> None:
    driver.get(url)
    assert driver.execute_script("return document.readyState") == "complete"


def _images_loaded(driver: Any) -> list[str]:
    """The images that failed to load (empty when all of them did)."""
    return list(
        driver.execute_script(
            "return Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
        )
    )


def test_the_error_collector_sees_a_script_error(browser: Any) -> None:
    _errors(browser)
    _open(browser, "data:text/html,<p>x</p><script>throw new Error('planted')</script>")
    assert any("planted" in e for e in _errors(browser))


def test_index_and_a_question_page_render_without_errors(browser: Any, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    paths = write_report(synthetic_run(tmp_path))
    _errors(browser)
    _open(browser, paths.html.resolve().as_uri())
    for table in ("table1", "table2", "paired", "variants", "failed", "questions"):
        rows = browser.find_elements(By.CSS_SELECTOR, f"table#{table} tbody tr")
        assert rows and all(r.is_displayed() for r in rows), table
    assert "[6.1%–79.2%]" in browser.find_element(By.ID, "table1").text
    plots = browser.find_elements(By.CSS_SELECTOR, "img.plot")
    assert len(plots) == 2 and all(p.size["width"] > 100 and p.size["height"] > 100 for p in plots)
    assert _images_loaded(browser) == []
    browser.save_screenshot(str(tmp_path / "index.png"))
    assert _errors(browser) == []

    browser.find_element(By.LINK_TEXT, "a1").click()
    assert browser.find_element(By.ID, "compare").is_displayed()
    tree = browser.find_element(By.CSS_SELECTOR, "svg.tree")
    assert tree.size["width"] > 100 and tree.size["height"] > 50
    assert len(tree.find_elements(By.CSS_SELECTOR, "g.node")) == 7
    assert len(tree.find_elements(By.CSS_SELECTOR, "path.edge")) == 6
    route = tree.find_elements(By.CSS_SELECTOR, "path.edge.route")
    assert len(route) == 2 and all(e.size["width"] > 0 for e in route)
    assert len(browser.find_elements(By.CSS_SELECTOR, ".cand img")) == 6
    assert _images_loaded(browser) == []
    assert _errors(browser) == []


def test_the_question_browser_pages_and_filters_a_large_run(browser: Any, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    from .report_runs import big_run

    paths = write_report(big_run(tmp_path / "big", 2_000))  # 286 questions: six pages
    _errors(browser)
    _open(browser, (paths.html.parent / "questions.html").resolve().as_uri())
    assert browser.execute_script("return document.getElementById('qlist').dataset.ready") == "1"
    rows = browser.find_elements(By.CSS_SELECTOR, "#qlist tbody tr")
    assert len(rows) == 50 and rows[0].text.startswith("q00000")
    assert "286 of 286 questions · page 1 of 6" in browser.find_element(By.ID, "count").text
    browser.find_element(By.ID, "next").click()
    assert browser.find_elements(By.CSS_SELECTOR, "#qlist tbody tr")[0].text.startswith("q00050")
    Select(browser.find_element(By.ID, "variant")).select_by_visible_text("Passive")
    Select(browser.find_element(By.ID, "verdict")).select_by_visible_text("failed")
    shown = browser.find_elements(By.CSS_SELECTOR, "#qlist tbody tr")
    assert [r.text.split()[0] for r in shown] == ["q00000", "q00097", "q00194"]  # every 97th row failed
    assert all(r.find_element(By.CSS_SELECTOR, "td:nth-child(4)").text == "failed" for r in shown)
    browser.find_element(By.ID, "text").send_keys("q0019")
    assert [r.text.split()[0] for r in browser.find_elements(By.CSS_SELECTOR, "#qlist tbody tr")] == ["q00194"]
    link = browser.find_element(By.CSS_SELECTOR, "#qlist tbody tr td a")
    link.click()
    assert browser.find_element(By.ID, "compare").is_displayed()
    assert _errors(browser) == []
