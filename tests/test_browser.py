"""The served app in a real browser: ``panel serve app/app.py`` driven by headless Chromium (Playwright).

Loads the page, checks that the plots render (Bokeh canvases with something drawn on them),
moves the N slider and sees the number of drawn beads change, presses Play and sees the
time advance, picks a preset and sees it move within a second (its replay), takes the time slider
back to its start (Play then goes on from the end), downloads the plots as PNG and the trajectory as
NetCDF, and saves the screenshot used by README and docs/app.md (docs/images/app.png).
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

playwright = pytest.importorskip("playwright.sync_api")
pytest.importorskip("panel")

from serving import (  # noqa: E402
    CANVASES,
    CHROMIUM,
    CHROMIUM_ARGS,
    FIND_TEXT,
    free_port,
    start_server,
    stop_server,
    text,
    wait_text,
)

SCREENSHOT = ROOT / "docs" / "images" / "app.png"


@pytest.fixture(scope="module")
def url(tmp_path_factory):
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM}")
    log = open(tmp_path_factory.mktemp("serve") / "panel.log", "w")
    port = free_port()
    proc = start_server(port, log=log)
    try:
        yield f"http://127.0.0.1:{port}/app"
    finally:
        stop_server(proc)
        log.close()


@pytest.fixture(scope="module")
def app_page(url):
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        context = browser.new_context(viewport={"width": 1600, "height": 1000}, accept_downloads=True)
        app_page = context.new_page()
        app_page.sent = []  # (when, frame) of every websocket message the page sends
        app_page.on("websocket", lambda ws: ws.on("framesent", lambda f: app_page.sent.append((time.time(), f))))
        # the first session pays for the numba kernels if their cache is cold
        app_page.goto(url, timeout=180_000)
        wait_text(app_page, ".fs-beads", "10", 180_000)
        yield app_page
        browser.close()


def canvases(app_page) -> list[dict]:
    return app_page.evaluate(CANVASES)


def sim_time(app_page) -> float:
    return float(text(app_page, ".fs-time") or "nan")


def test_plots_render(app_page):
    deadline = time.time() + 30
    while time.time() < deadline:
        drawn = [c for c in canvases(app_page) if c["drawn"]]
        if len(drawn) >= 6:
            break
        app_page.wait_for_timeout(500)
    assert len(drawn) >= 6, canvases(app_page)  # shape, channel, z_m, κ, Γ diagram, 1/τ
    assert text(app_page, ".fs-state") == "paused"
    readout = text(app_page, ".fs-readout") or ""
    assert "walls" in readout and not re.search(r"\bnan\b", readout, re.I)


def test_n_slider_changes_drawn_beads(app_page):
    handle = app_page.locator(".fs-n .noUi-handle").first
    handle.focus()
    app_page.keyboard.press("ArrowRight")
    app_page.keyboard.press("ArrowRight")
    wait_text(app_page, ".fs-beads", "12")
    handle.focus()
    app_page.keyboard.press("ArrowLeft")
    wait_text(app_page, ".fs-beads", "11")


def wait_until(predicate, timeout: float = 30.0, app_page=None) -> bool:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        app_page.wait_for_timeout(200)
    return False


def test_play_advances_time(app_page):
    t0 = sim_time(app_page)
    app_page.locator(".fs-play button").first.click()
    wait_text(app_page, ".fs-state", "playing")
    assert wait_until(lambda: sim_time(app_page) > t0 + 1, app_page=app_page), sim_time(app_page)
    t1 = sim_time(app_page)
    assert wait_until(lambda: sim_time(app_page) > t1, timeout=10, app_page=app_page)  # still moving
    # while playing the page sends the server its heartbeat (every 2 s) and a plot's new size when its tick labels
    # change, not its plots' ranges at every frame (75 messages in 4 s when it did)
    w0 = time.time()
    app_page.wait_for_timeout(4_000)
    sent = [f for t, f in app_page.sent if t > w0 and isinstance(f, str) and f.startswith('{"events"')]
    ranges = [f for f in sent if '"attr":"start"' in f or '"attr":"end"' in f]
    assert not ranges and len(sent) <= 10, (len(sent), ranges[:2])
    app_page.locator(".fs-pause button").first.click()
    wait_text(app_page, ".fs-state", "paused")


@pytest.mark.parametrize(
    "query, names",
    [
        ("z0=nan", ["z0"]),
        ("N=abc&A=-1&speed=inf", ["N", "A", "speed"]),
        ("z0=1e400&tilt=999&walls=maybe&side_by_side=2", ["z0", "tilt", "walls", "side_by_side"]),
        ("hydrodynamics=%3Cscript%3Ealert(1)%3C/script%3E&N=1e9", ["hydrodynamics", "N"]),
    ],
)
def test_bad_url_values_leave_a_working_page_naming_them(app_page, url, query, names):
    """Text for a number, NaN, inf, negative, huge, an unknown level, markup: a message per parameter, with its
    range, and the page works (the default fiber is drawn and plays)."""
    page = app_page.context.new_page()
    dialogs: list[str] = []
    page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
    try:
        page.goto(f"{url}?{query}", timeout=60_000)
        wait_text(page, ".fs-beads", "10", 60_000)
        for name in names:
            message = page.locator("p", has_text=f"URL parameter {name}:").first
            message.wait_for(timeout=10_000)
            assert re.search(r"allowed|is not (true or false|one of)", message.inner_text()), message.inner_text()
        assert "Traceback" not in page.content() and not dialogs  # markup is shown as text, never run
        page.locator(".fs-play button").first.click()
        assert wait_until(lambda: float(text(page, ".fs-time") or "0") > 1, app_page=page)
    finally:
        page.close()


#: JS: the page's clock once the readout's time is above 0 (the fiber moved), else false
MOVED = f"() => {{ const t = parseFloat(({FIND_TEXT})('.fs-time')); return t > 0 ? performance.now() : false; }}"


def click_to_motion_ms(page, label: str) -> float:
    """Pause and Reset (t = 0 shown), pick preset ``label``: milliseconds until the readout's time is above 0."""
    page.locator(".fs-pause button").first.click()
    wait_text(page, ".fs-state", "paused")
    page.locator(".fs-reset button").first.click()
    wait_text(page, ".fs-time", "0")
    t0 = page.evaluate("performance.now()")
    page.locator("select").first.select_option(label=label)
    return page.wait_for_function(MOVED, polling="raf", timeout=20_000).json_value() - t0


def test_preset_moves_within_a_second_and_screenshot(app_page):
    """A preset plays its shipped replay: from the choice in the menu to a time above 0 in the readout (sent with
    the first frame that moves) takes under 1.5 s, the target 1 s (the median of three picks: one slow frame of a loaded
    machine is not the app's); the time slider goes back, Play on from the end; then the screenshot."""
    picks = ["mode 2: flexible fiber gathers far from the wall", "mode 1: stiff fiber gathers near the wall",
             "escape: stiff fiber without walls"]  # fmt: skip
    delays = [click_to_motion_ms(app_page, label) for label in picks]
    print(f"\npreset click to motion: {', '.join(f'{d:.0f}' for d in delays)} ms")
    # the target is 1 s (docs/app.md gives the measured delays); 1.5 s leaves room for a loaded CI machine
    assert sorted(delays)[1] < 1500, f"the presets moved {delays} ms after the click"
    assert text(app_page, ".fs-state") == "playing"
    app_page.get_by_text("No walls, no plane for a stiff fiber").first.wait_for(timeout=5_000)
    assert wait_until(lambda: sim_time(app_page) > 1000, timeout=60, app_page=app_page)
    # a tap at the time slider's start takes the view back to its start and pauses; Play goes on from the end
    track = app_page.locator(".fs-scrub .noUi-base").first.bounding_box()
    end = float(app_page.locator(".fs-scrub .noUi-handle").first.get_attribute("aria-valuemax"))
    app_page.mouse.click(track["x"] + 1, track["y"] + track["height"] / 2)  # a tap at its start
    wait_text(app_page, ".fs-state", "paused")
    # within the first pixel of the track (the end grows with the run: a pixel is ~100 t0 by now)
    assert wait_until(lambda: sim_time(app_page) < 2 * end / track["width"], timeout=10, app_page=app_page), (
        f"tapped at the start of 0 … {end} ({track['width']:.0f} px), shows {sim_time(app_page)}"
    )
    app_page.locator(".fs-play button").first.click()
    assert wait_until(lambda: sim_time(app_page) >= 20000, timeout=20, app_page=app_page), sim_time(app_page)
    app_page.wait_for_timeout(3_000)
    # the twin's shape and channel views are shown, and drawn
    assert wait_until(lambda: len([c for c in canvases(app_page) if c["drawn"]]) >= 8, app_page=app_page)
    SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    app_page.screenshot(path=str(SCREENSHOT), full_page=True)
    assert SCREENSHOT.stat().st_size > 20_000
    app_page.locator(".fs-pause button").first.click()
    wait_text(app_page, ".fs-state", "paused")


def test_downloads(app_page, tmp_path):
    with app_page.expect_download(timeout=30_000) as dl:
        app_page.locator(".fs-png button").first.click()
    png = tmp_path / "plots.png"
    dl.value.save_as(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    with app_page.expect_download(timeout=60_000) as dl:
        app_page.locator(".fs-netcdf button, .fs-netcdf a").first.click()
    nc = tmp_path / "fiber.nc"
    dl.value.save_as(nc)
    assert nc.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"


DESIGNER_SCREENSHOT = ROOT / "docs" / "images" / "designer.png"


def test_designer_page(app_page):
    """The designer's tab: a fiber wider than the channel shows its message; the PDMS preset pair in glycerol
    gives the verdict, both planes in the table and the plots; saves docs/images/designer.png."""
    from fibersim.designer import PRESET_CHANNELS, PRESETS, design

    page = app_page
    page.get_by_text("sorting designer").first.click()
    width = page.locator(".fs-width input").first
    width.fill("8")  # µm: narrower than the 10 µm fibers
    width.press("Enter")
    page.locator(".fs-design button").first.click()
    page.get_by_text("is not narrower than the channel width").first.wait_for(timeout=20_000)
    assert "diameter = 1e-05 m" in page.locator(".fs-design-error p").first.inner_text()
    page.locator(".fs-channel select").first.select_option("glycerol-500um")
    t_end = page.locator(".fs-t-end input").first
    t_end.fill("0.5")  # s per start: 15 000 d/v_m, a few seconds of runs
    t_end.press("Enter")
    drawn_before = len([c for c in canvases(page) if c["drawn"]])
    page.locator(".fs-design button").first.click()
    page.get_by_text("Done in").first.wait_for(timeout=120_000)
    verdict = page.locator(".fs-verdict p").first.inner_text()
    assert "pdms-10um and pdms-long separate" in verdict, verdict
    assert page.locator(".fs-design-error").first.is_hidden()
    expected = design([PRESETS["pdms-10um"], PRESETS["pdms-10um"].with_length(202e-6, "pdms-long")],
                      PRESET_CHANNELS["glycerol-500um"], migrate=False)  # fmt: skip
    table = page.locator(".fs-design-table table").first.inner_text()
    assert "None" not in table and not re.search(r"\bnan\b", table, re.I), table  # missing values show as –
    for pop in expected.populations:
        assert pop.name in table and f"{pop.planes[0].z_c_um:.4g}" in table, (pop.name, table)
    # the channel with the planes and the migration curves: two more plots drawn
    assert wait_until(lambda: len([c for c in canvases(page) if c["drawn"]]) >= drawn_before + 2, app_page=page)
    page.wait_for_timeout(1_000)
    DESIGNER_SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(DESIGNER_SCREENSHOT), full_page=True)
    assert DESIGNER_SCREENSHOT.stat().st_size > 20_000
