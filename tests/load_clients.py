"""Bokeh client sessions of the served app, in a process of their own (tests/test_load.py drives it).

    python tests/load_clients.py URL < commands

The first line on stdin is a JSON list of URL-argument dicts, one session each; each session opens ``URL`` with
them (a real websocket, the protocol a browser speaks), and once all are open the process prints
``{"open_s": …}`` and presses Play in each. Every 0.5 s it prints ``{"t": …, "changes": […], "connected": […]}``
(``t`` on the system's monotonic clock, the same in every process; ``changes``: the frames, PATCH-DOC
messages, each session received) and reports to each session that its page is open, as the page does.
Commands on stdin: ``pause`` presses Pause in each session; ``close`` closes every session, prints
``{"closed": […]}`` (whose connection ended within 5 s) and exits at once.

In a process of its own the clients' event loops do not share the test's interpreter lock, and their end is
the process's: a client whose close hangs cannot hold the test up, and the server must clean up after any
connection that drops, closed or not, as after a browser tab.
"""

from __future__ import annotations

import itertools
import json
import os
import sys
import threading
import time


class Client:
    """One app session over a websocket, its messages processed in its own thread."""

    def __init__(self, url: str, arguments: dict[str, str], apply: bool = False):
        from bokeh.client import pull_session
        from bokeh.events import DocumentReady
        from bokeh.models import Button

        self.session = pull_session(url=url, arguments=arguments)  # the app reads them as URL parameters
        self.changes = 0
        if not apply:
            # count the frames but do not apply them: decoding them into models in one Python process (several
            # sessions behind one interpreter lock) is slower than the server sends, and a client that does not
            # keep up stalls the server's websocket writes; a browser applies them in its own process
            self.session._handle_patch = self._changed
        # the page's report that it is open (app/layout.py `page_heartbeat`), sent as the page's JavaScript does
        self.heartbeat = next(m for m in self.session.document.models if m.name == "fs-heartbeat")
        self.buttons = {
            c: m
            for m in self.session.document.models
            if isinstance(m, Button)
            for c in (m.css_classes or [])
            if c.startswith("fs-")
        }
        # the session's IOLoop runs in this thread until the connection closes (bokeh's own test helper)
        self.thread = threading.Thread(target=self.session._loop_until_closed, daemon=True)
        self.thread.start()
        # what BokehJS sends once the page is shown: Panel starts the session's periodic callbacks on it
        self.session.document.callbacks.send_event(DocumentReady())

    def _changed(self, message) -> None:
        self.changes += 1

    def beat(self) -> None:
        """Report, as the page does every 2 s, that this client is open."""
        self.session._connection.io_loop.add_callback(lambda: setattr(self.heartbeat, "tags", [time.time()]))

    def click(self, name: str) -> None:
        from bokeh.events import ButtonClick

        self.session.document.callbacks.send_event(ButtonClick(self.buttons[f"fs-{name}"]))

    def close(self) -> None:
        self.session._connection.io_loop.add_callback(self.session.close)


def deep_stacks() -> None:
    """Let the clients' threads recurse deeply (call before making any `Client`).

    bokeh's client handles each message one call deeper than the last (ClientConnection._next awaits the state,
    which awaits _handle_messages, which awaits _next): at Python's default limits a session's message loop dies
    of a RecursionError after ~300 messages (20 s of frames), stops reading and cannot close."""
    sys.setrecursionlimit(1_000_000)
    threading.stack_size(1 << 30)  # address space, committed only as the stack grows


def say(**record) -> None:
    print(json.dumps(record), flush=True)


def main() -> None:
    import panel.models  # noqa: F401  (registers Panel's Bokeh models for the client side)

    deep_stacks()
    url = sys.argv[1]
    fibers = json.loads(sys.stdin.readline())
    t0 = time.perf_counter()
    clients = [Client(url, args) for args in fibers]
    say(open_s=time.perf_counter() - t0)
    for c in clients:
        c.click("play")

    def report() -> None:
        for k in itertools.count():
            if k % 4 == 0:  # every 2 s, as the page does
                for c in clients:
                    c.beat()
            say(
                t=time.monotonic(),
                changes=[c.changes for c in clients],
                connected=[c.session.connected for c in clients],
            )
            time.sleep(0.5)

    threading.Thread(target=report, daemon=True).start()
    for line in sys.stdin:
        if line.strip() == "pause":
            for c in clients:
                c.click("pause")
        elif line.strip() == "close":
            for c in clients:
                c.close()
            deadline = time.monotonic() + 5.0
            for c in clients:
                c.thread.join(timeout=max(0.0, deadline - time.monotonic()))
            say(closed=[not c.thread.is_alive() for c in clients])
            break
    os._exit(0)  # the clients' threads may still wait on a socket: the process's end closes them


if __name__ == "__main__":
    main()
