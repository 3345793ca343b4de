"""The explorer in a real JupyterLab: ``jupyter lab`` on a free port, notebook 05 opened in headless Chromium.

Runs all cells from the Run menu, with every request that does not go to the local server blocked (the
explorer's JavaScript must be inlined), checks that the explorer fits the notebook's width, presses Play and
sees the readout's time advance and the beads move, and counts the frames the browser applies (the beads'
source changing) against the frames the kernel drew: every frame must reach the page, not only those
that also change the readout, at least `MIN_FPS` a second. Prints the frame rate (frames/s received by the
page, at N = 10).

`embed()` displays the explorer through jupyter_bokeh's ipywidget (``pn.extension(comms="ipywidgets")``);
measured here on 2 shared cores (load average 3.7-5.5): 18.7-22.1 frames/s through the ipywidget, 4.5 frames/s
with Panel's default notebook comm and ``pn.io.push_notebook`` each frame (the page echoes every frame back and
the kernel applies each echo again).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

pytestmark = [pytest.mark.browser, pytest.mark.timeout(420)]

playwright = pytest.importorskip("playwright.sync_api")
pytest.importorskip("panel")
pytest.importorskip("jupyterlab", reason="jupyterlab is not installed (environment.txt pins it)")

from serving import CHROMIUM, CHROMIUM_ARGS, FIND, FIND_TEXT, free_port  # noqa: E402

NOTEBOOK = ROOT / "notebooks" / "05_modes_and_gamma.ipynb"
VIEWPORT = {"width": 1280, "height": 900}
#: seconds of Play over which the frames are counted (after 2 s of warm-up)
MEASURE_S = 10.0
#: frames/s the page must at least receive at N = 10 (the target is 15; measured 18.7-22.1 through jupyter_bokeh's
#: ipywidget: this leaves room for a loaded machine, and fails with Panel's default comm, about 4.5 frames/s, or
#: where only the frames that change the readout reach the page, about 5 frames/s)
MIN_FPS = 10.0

#: JS helpers: ``explorer()``, the explorer's outermost element (climbing out of the shadow roots from its Play
#: button) or null; ``walk(root, f)``, f(el) for every element below ``root``, through open shadow roots
EXPLORER_JS = (
    FIND
    + """
function explorer() {
  let n = find(document, '.fs-play');
  if (!n) return null;
  while (n.getRootNode() !== document) n = n.getRootNode().host;
  return n;
}
function walk(root, f) {
  for (const el of root.querySelectorAll('*')) { if (el.shadowRoot) walk(el.shadowRoot, f); f(el); }
}
"""
)

#: JS: the explorer against the output area and the notebook around it: their left and right edges, and how far
#: anything inside reaches
GEOMETRY = (
    "() => {"
    + EXPLORER_JS
    + """
  const n = explorer();
  if (!n) return null;
  const out = n.closest('.jp-OutputArea-output'), notebook = n.closest('.jp-Notebook');
  let left = Infinity, right = -Infinity;
  walk(n.shadowRoot || n, el => {
    const r = el.getBoundingClientRect();
    if (r.width > 0 && r.height > 0) { left = Math.min(left, r.left); right = Math.max(right, r.right); }
  });
  const box = e => { const r = e.getBoundingClientRect(); return {left: r.left, right: r.right, scroll: e.scrollWidth,
                                                                  client: e.clientWidth}; };
  return {explorer: box(n), content: {left, right}, output: box(out), notebook: box(notebook)};
}"""
)

#: JS: the stylesheets the explorer's elements link (``<link>`` in its shadow roots) from outside the page's server
EXPLORER_LINKS = (
    "() => {"
    + EXPLORER_JS
    + """
  const n = explorer();
  if (!n) return null;
  const out = [];
  walk(n.shadowRoot || n, el => {
    const local = el.href && (el.href.startsWith(location.origin) || el.href.startsWith('data:'));
    if (el.tagName === 'LINK' && el.href && !local) out.push(el.href);
  });
  return [...new Set(out)];
}"""
)

#: JS: count, from now on, the changes of the beads' sources (a ColumnDataSource with columns x and z that is
#: not empty): each is one frame applied by Bokeh in the page
COUNT_FRAMES = """() => {
  const sources = [];
  for (const doc of window.Bokeh.documents) for (const m of doc.all_models) {
    if (m.type !== 'ColumnDataSource') continue;
    const keys = [...(m.data instanceof Map ? m.data.keys() : Object.keys(m.data))];
    if (keys.length === 2 && keys.includes('x') && keys.includes('z')) sources.push(m);
  }
  window.__frames = 0;
  const column = (m, k) => Array.from(m.data instanceof Map ? m.data.get(k) : m.data[k]);
  window.__beads = () => sources.map(m => [column(m, 'x'), column(m, 'z')]).filter(c => c[0].length > 0);
  for (const m of sources) m.properties.data.change.connect(() => { if (column(m, 'x').length) window.__frames++; });
  return sources.length;
}"""


def _text(page, selector: str) -> str | None:
    return page.evaluate(FIND_TEXT, selector)


def _number(page, selector: str) -> float:
    try:
        return float((_text(page, selector) or "nan").replace("–", "nan"))
    except ValueError:
        return float("nan")


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server over a temporary folder holding a copy of notebook 05; its URL, token and log."""
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM}")
    base = tmp_path_factory.mktemp("jupyterlab")
    root = base / "notebooks"
    root.mkdir()
    shutil.copy(NOTEBOOK, root / NOTEBOOK.name)
    env = dict(os.environ)
    for name, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_RUNTIME_DIR", "runtime"),
                      ("JUPYTER_DATA_DIR", "data"), ("IPYTHONDIR", "ipython")):  # fmt: skip
        env[name] = str(base / sub)
    env["JUPYTER_PLATFORM_DIRS"] = "1"
    port, token = free_port(), secrets.token_hex(16)
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", "--ip=127.0.0.1", f"--port={port}",
           "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
           "--LabApp.news_url=", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]  # fmt: skip
    log_path = base / "jupyterlab.log"
    log = open(log_path, "w")
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 120
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with {proc.returncode}:\n{log_path.read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2) as r:
                    json.load(r)
                break
            except (OSError, ValueError):
                if time.time() > deadline:
                    raise RuntimeError("jupyter lab did not answer within 120 s") from None
                time.sleep(0.3)
        yield {"url": url, "token": token, "log": log_path, "port": port}
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()


@pytest.fixture(scope="module")
def notebook(lab):
    """Notebook 05 open in Chromium with all its cells run (from the Run menu), only the local server reachable;
    the page and the requests that were blocked."""
    local = (f"http://127.0.0.1:{lab['port']}/", f"ws://127.0.0.1:{lab['port']}/", "data:", "blob:")
    blocked: list[str] = []

    def route(r):
        if r.request.url.startswith(local):
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        page = browser.new_page(viewport=VIEWPORT)
        page.route("**/*", route)
        page.goto(f"{lab['url']}/lab/tree/{NOTEBOOK.name}?token={lab['token']}", timeout=120_000)
        page.locator(".jp-Notebook .jp-Cell").first.wait_for(timeout=120_000)
        # the kernel started and connected (earlier, Run All asks which kernel to start)
        page.get_by_text("| Idle").first.wait_for(timeout=120_000)
        page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
        page.locator(".lm-Menu-item", has_text="Run All Cells").first.click()
        page.wait_for_timeout(1_000)
        if page.locator(".jp-Dialog").count():  # a kernel choice after all: the notebook's own
            page.locator(".jp-Dialog .jp-mod-accept").first.click()
        try:
            # the last cell displays the explorer: its readout counts the beads drawn
            page.wait_for_function(f"() => ({FIND_TEXT})('.fs-beads') === '10'", timeout=300_000, polling=500)
        except playwright.TimeoutError:
            page.screenshot(path=str(lab["log"].with_name("timeout.png")))
            raise AssertionError(
                f"the explorer did not render; blocked: {blocked[:10]}\n{lab['log'].read_text()[-3000:]}"
            ) from None
        yield page, blocked
        browser.close()


def test_explorer_renders_offline(notebook):
    page, blocked = notebook
    # no script from outside: Panel's and Bokeh's JavaScript are inlined
    scripts = [u for u in blocked if not u.split("?")[0].endswith(".css")]
    assert not scripts, f"the notebook asked for scripts outside the local server: {scripts}"
    # nor a stylesheet for the explorer (`embed` inlines Panel's CSS; the notebook's static HoloViews plots still
    # link four of Panel's stylesheets from its CDN, and render without them)
    links = page.evaluate(EXPLORER_LINKS)
    assert links == [], f"the explorer links stylesheets from outside: {links}"
    drawn = page.evaluate(
        "() => {"
        + FIND
        + """
      let n = find(document, '.fs-play'); while (n.getRootNode() !== document) n = n.getRootNode().host;
      let count = 0;
      (function walk(root) { for (const el of root.querySelectorAll('*')) { if (el.shadowRoot) walk(el.shadowRoot);
        if (el.tagName === 'CANVAS' && el.width > 0) {
          const d = el.getContext('2d').getImageData(0, 0, el.width, el.height).data;
          for (let i = 0; i < d.length; i += 4 * 97)
            if (d[i + 3] > 0 && (d[i] < 200 || d[i + 1] < 200)) { count++; break; }
        } } })(n.shadowRoot || n);
      return count; }"""
    )
    assert drawn >= 6, f"only {drawn} of the explorer's plots are drawn"  # shape, channel, z_m, κ, Γ, 1/τ
    assert _text(page, ".fs-state") == "paused"


@pytest.mark.parametrize("width", [1280, 1024])
def test_explorer_fits_the_notebook_width(notebook, width):
    """In a 1280 × 900 and a 1024 × 900 window with JupyterLab's file browser open: the explorer stays inside its
    output area, nothing scrolls sideways (where the cell is narrow the controls go above the plots), and it uses
    most of the width."""
    page, _ = notebook
    page.set_viewport_size({"width": width, "height": VIEWPORT["height"]})
    try:
        page.wait_for_timeout(1500)  # the layout settles
        g = page.evaluate(GEOMETRY)
    finally:
        page.set_viewport_size(VIEWPORT)
    assert g is not None
    out, content, nb = g["output"], g["content"], g["notebook"]
    assert out["left"] - 1 <= content["left"] and content["right"] <= out["right"] + 1, g
    assert out["scroll"] <= out["client"] + 1 and nb["scroll"] <= nb["client"] + 1, g  # no sideways scrolling
    assert g["explorer"]["right"] - g["explorer"]["left"] > 0.8 * (out["right"] - out["left"]), g  # uses the width


def test_play_moves_the_fiber_and_every_frame_reaches_the_page(notebook):
    page, blocked = notebook
    page.locator(".fs-play").first.scroll_into_view_if_needed()
    assert page.evaluate(COUNT_FRAMES) >= 1
    beads0 = page.evaluate("() => window.__beads()")
    t0 = _number(page, ".fs-time")
    page.locator(".fs-play button").first.click()
    page.wait_for_function(f"() => ({FIND_TEXT})('.fs-state') === 'playing'", timeout=30_000)
    page.wait_for_timeout(2_000)
    f0, d0, w0 = page.evaluate("() => window.__frames"), _number(page, ".fs-frames"), time.perf_counter()
    page.wait_for_timeout(MEASURE_S * 1000)
    f1, d1, w1 = page.evaluate("() => window.__frames"), _number(page, ".fs-frames"), time.perf_counter()
    t1, state = _number(page, ".fs-time"), _text(page, ".fs-state")
    beads1 = page.evaluate("() => window.__beads()")
    links = page.evaluate(EXPLORER_LINKS)  # the readout's updates too keep their stylesheets inlined
    page.locator(".fs-pause button").first.click()
    received, drawn = (f1 - f0) / (w1 - w0), (d1 - d0) / (w1 - w0)
    print(
        f"\nJupyterLab, N = 10: {received:.1f} frames/s received by the page, {drawn:.1f} frames/s drawn by the "
        f"kernel, simulated {((t1 - t0) / (w1 - w0 + 2)):.0f} t0/s; load average {os.getloadavg()[0]:.1f}"
    )
    assert state == "playing", f"the explorer stopped playing by itself (t = {t1}; nothing pressed but Play)"
    assert t1 > t0 + 100, (t0, t1)  # the readout's time advanced
    assert beads1 != beads0  # the fiber moved
    assert drawn > 0, (d0, d1)
    # every frame the kernel drew reached the page (a few may be merged when the page lags behind)
    assert received >= 0.7 * drawn, f"{received:.1f} frames/s reached the page of {drawn:.1f} drawn"
    assert received >= MIN_FPS, f"{received:.1f} frames/s reached the page (at least {MIN_FPS} wanted)"
    assert not [u for u in blocked if not u.split("?")[0].endswith(".css")]  # nor while playing
    assert links == [], f"while playing, the explorer links stylesheets from outside: {links}"
