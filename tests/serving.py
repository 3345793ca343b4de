"""Helpers to serve the app and drive it in headless Chromium (the browser test and benchmarks/app_fps.py)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
]  # fmt: skip

#: JS: ``find(root, sel)``, the first element below ``root`` matching a CSS selector, searched through open shadow
#: roots (Bokeh's), or null
FIND = """function find(root, sel) {
  const e = root.querySelector(sel);
  if (e) return e;
  for (const el of root.querySelectorAll('*')) {
    if (el.shadowRoot) { const r = find(el.shadowRoot, sel); if (r) return r; }
  }
  return null;
}"""

#: JS: the text of the first element matching a CSS selector, searched through open shadow roots (Bokeh's)
FIND_TEXT = f"""(sel) => {{
  {FIND}
  const e = find(document, sel);
  return e ? e.textContent : null;
}}"""

#: JS: for every Bokeh canvas, its size and whether anything but the background was drawn on it
CANVASES = """() => {
  const out = [];
  function walk(root) {
    for (const el of root.querySelectorAll('*')) {
      if (el.shadowRoot) walk(el.shadowRoot);
      if (el.tagName === 'CANVAS' && el.width > 0 && el.height > 0) {
        let drawn = false;
        try {
          const d = el.getContext('2d').getImageData(0, 0, el.width, el.height).data;
          for (let i = 0; i < d.length; i += 4 * 97) {
            if (d[i + 3] > 0 && (d[i] < 200 || d[i + 1] < 200 || d[i + 2] < 200)) { drawn = true; break; }
          }
        } catch (e) { drawn = null; }
        out.push({w: el.width, h: el.height, drawn: drawn});
      }
    }
  }
  walk(document);
  return out;
}"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, log=None, timeout: float = 120.0) -> subprocess.Popen:
    """``panel serve app/app.py --port PORT --address 127.0.0.1``; returns once the port accepts connections."""
    panel = Path(sys.executable).with_name("panel")
    cmd = [str(panel)] if panel.exists() else [sys.executable, "-m", "panel"]
    cmd += ["serve", "app/app.py", "--port", str(port), "--address", "127.0.0.1"]
    # a session of its own: `stop_server` ends the server and what it started (the background precompile)
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=log or subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True
    )
    deadline = time.time() + timeout
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return proc
        except OSError:
            time.sleep(0.2)
    stop_server(proc)
    raise RuntimeError(f"panel serve did not listen within {timeout:.0f} s")


def stop_server(proc: subprocess.Popen) -> None:
    """End the server (SIGTERM, SIGKILL after 10 s) and every process of its session (the background precompile)."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # the server if it hung, and whatever it started
    except ProcessLookupError:
        pass
    proc.wait(timeout=10)


def text(page, selector: str) -> str | None:
    """Text of the first element matching ``selector`` anywhere in the page (shadow roots included)."""
    return page.evaluate(FIND_TEXT, selector)


def wait_text(page, selector: str, expected: str, timeout_ms: float = 20000) -> None:
    """Wait until the element's text equals ``expected``."""
    page.wait_for_function(
        f"([sel, want]) => ({FIND_TEXT})(sel) === want", arg=[selector, expected], timeout=timeout_ms
    )
