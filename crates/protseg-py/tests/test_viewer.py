"""`protseg view` in a real headless browser (Debian's chromium, driven by selenium): the page
loads with no console error, draws the body, and the slider, the play button, the toggles and
the orbit camera each change the picture."""

import os
import time

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from conftest import first_frames

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("CHROMEDRIVER", "/usr/bin/chromedriver")


@pytest.fixture
def browser(tmp_path):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in [
        "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--window-size=1100,760", f"--user-data-dir={tmp_path / 'profile'}",
    ]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def picture(driver):
    return driver.execute_script("return document.getElementById('view').toDataURL();")


def drawn_pixels(driver):
    return driver.execute_script(
        """
        const c = document.getElementById('view');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) n++;
        return n;
        """
    )


def test_the_page_loads_draws_and_answers(tmp_path, cli, browser):
    frames = first_frames("walk", 8, tmp_path)
    run = tmp_path / "run"
    cli("segment", frames, "-o", run, "-q", "--model")
    page = tmp_path / "viewer.html"
    cli("view", run, "-o", page, "-q")
    browser.get(page.as_uri())
    assert browser.execute_script("return window.protsegViewer && window.protsegViewer.ready")
    assert browser.execute_script("return window.protsegViewer.frames") == 8
    assert drawn_pixels(browser) > 2000, "the body is drawn"
    legend = browser.find_element(By.ID, "legend").text
    assert "id 0" in legend and "points" in legend

    # The slider moves the body.
    first = picture(browser)
    slider = browser.find_element(By.ID, "slider")
    slider.send_keys(Keys.END)
    assert browser.execute_script("return window.protsegViewer.frame") == 7
    assert "frame 8 of 8" in browser.find_element(By.ID, "frame-label").text
    last = picture(browser)
    assert last != first

    # Each overlay changes the picture.
    for toggle in ["show-trajectories", "show-model", "show-ellipsoids", "show-skeleton"]:
        before = picture(browser)
        browser.find_element(By.ID, toggle).click()
        assert picture(browser) != before, toggle

    # Orbiting turns the body.
    before = picture(browser)
    canvas = browser.find_element(By.ID, "view")
    ActionChains(browser).move_to_element(canvas).click_and_hold().move_by_offset(120, 30).release().perform()
    assert picture(browser) != before

    # Play runs through the frames (seen at other frames than the last while it plays: a
    # fixed sleep could land on it again after a whole loop); pause stops.
    frame = lambda: browser.execute_script("return window.protsegViewer.frame")
    browser.find_element(By.ID, "play").click()
    seen = set()
    for _ in range(12):
        time.sleep(0.05)
        seen.add(frame())
    browser.find_element(By.ID, "play").click()
    assert seen - {7}, seen
    paused = frame()
    time.sleep(0.3)
    assert frame() == paused

    shot = os.environ.get("PROTSEG_VIEWER_SCREENSHOT")
    if shot:
        browser.execute_script("window.protsegViewer.setFrame(3)")
        browser.save_screenshot(shot)

    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == [], errors


def test_a_run_without_a_model_disables_its_toggles(tmp_path, cli, browser):
    frames = first_frames("clap", 3, tmp_path)
    run = tmp_path / "run"
    cli("segment", frames, "-o", run, "-q")
    page = tmp_path / "viewer.html"
    cli("view", run, "-o", page, "-q")
    browser.get(page.as_uri())
    assert browser.execute_script("return window.protsegViewer.ready")
    assert not browser.find_element(By.ID, "show-model").is_enabled()
    assert browser.find_element(By.ID, "show-trajectories").is_enabled()
    assert drawn_pixels(browser) > 500
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
