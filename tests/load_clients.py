"""Client sessions of the served app, in a process of their own (tests/test_load.py drives it).

    python tests/load_clients.py URL < commands

The first line on stdin is a JSON list of URL-argument dicts, one session each; each session opens ``URL`` with
them (a real websocket speaking Bokeh's protocol, as a browser does), and once all are open the process prints
``{"open_s": …}`` and presses Play in each. Every 0.5 s it prints ``{"t": …, "changes": […], "connected": […]}``
(``t`` on the system's monotonic clock, the same in every process; ``changes``: the frames, PATCH-DOC
messages, each session received) and reports to each session that its page is open, as the page does.
Commands on stdin: ``pause`` presses Pause in each session; ``close`` closes every session, prints
``{"closed": […]}`` (whose connection ended within 5 s) and exits.

A client is a `tornado.websocket` connection and `bokeh.protocol`'s message framing (`Receiver`): it pulls the
page's document as JSON, finds the models it needs by name and CSS class, sends what BokehJS sends (document
ready, button clicks, the heartbeat's change) and counts the server's frames without building models from them.
A browser applies them in a process of its own; here one process holds every session, so it reads them only.
In a process of their own the clients do not share the test's interpreter lock, and their end is the process's:
the server must clean up after any connection that drops, closed or not, as after a browser tab.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import sys
import threading
import time
from collections.abc import Iterator

#: the largest message a client accepts, bytes (a page's document is a few hundred kB)
MAX_MESSAGE = 64 * 2**20


def objects(node) -> Iterator[dict]:
    """Every serialized Bokeh model in a document's JSON (``{"type": "object", "id": …, "attributes": …}``)."""
    if isinstance(node, dict):
        if node.get("type") == "object" and "attributes" in node:
            yield node
        for v in node.values():
            yield from objects(v)
    elif isinstance(node, list):
        for v in node:
            yield from objects(v)


class Loop:
    """One asyncio event loop in a daemon thread, shared by the clients of this process."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        threading.Thread(target=self.loop.run_forever, daemon=True, name="clients").start()

    def run(self, coro, timeout: float | None = None):
        """Run ``coro`` on the loop from another thread and return its result."""
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    def soon(self, fn, *args) -> None:
        """Call ``fn(*args)`` on the loop's thread."""
        self.loop.call_soon_threadsafe(fn, *args)


class Client:
    """One app session over its own websocket; counts its frames and keeps the readout's latest text."""

    def __init__(self, loop: Loop, url: str, arguments: dict[str, str], timeout: float = 180.0):
        self.loop, self.changes, self.readout, self.sent = loop, 0, "", 0
        self.loop.run(self._open(url, arguments), timeout)

    async def _open(self, url: str, arguments: dict[str, str]) -> None:
        from bokeh.client.util import websocket_url_for_server_url
        from bokeh.protocol import Protocol
        from bokeh.protocol.receiver import Receiver
        from bokeh.util.strings import format_url_query_arguments
        from bokeh.util.token import generate_jwt_token, generate_session_id
        from tornado.httpclient import HTTPRequest
        from tornado.websocket import websocket_connect

        ws_url = format_url_query_arguments(websocket_url_for_server_url(url), arguments)  # the URL parameters
        token = generate_jwt_token(generate_session_id())
        self.ws = await websocket_connect(
            HTTPRequest(ws_url), subprotocols=["bokeh", token], max_message_size=MAX_MESSAGE
        )
        self.receiver = Receiver(Protocol())
        await self._expect("ACK")
        self._send("PULL-DOC-REQ", {})
        doc = (await self._expect("PULL-DOC-REPLY")).content["doc"]
        named = {o["attributes"].get("name"): o for o in objects(doc)}
        self.heartbeat = named["fs-heartbeat"]["id"]  # app/layout.py `page_heartbeat`
        self.buttons = {
            c: o["id"]
            for o in objects(doc)
            if o["name"].endswith("Button")
            for c in o["attributes"].get("css_classes", [])
            if c.startswith("fs-")
        }
        self.reader = asyncio.ensure_future(self._read())
        self._event("document_ready", {"type": "map"})  # what BokehJS sends once the page is shown

    async def _message(self):
        """The next whole message from the server, or None once the connection closed."""
        while (fragment := await self.ws.read_message()) is not None:
            if (msg := await self.receiver.consume(fragment)) is not None:
                return msg
        return None

    async def _expect(self, msgtype: str):
        while (msg := await self._message()) is not None:
            if msg.msgtype == msgtype:
                return msg
        raise ConnectionError(f"the connection closed before {msgtype}")

    async def _read(self) -> None:
        while (msg := await self._message()) is not None:
            if msg.msgtype == "PATCH-DOC":
                self.changes += 1
                for e in msg.content["events"]:
                    if e.get("attr") == "text" and "fs-time" in str(e.get("new")):
                        self.readout = e["new"]

    def _send(self, msgtype: str, content: dict) -> None:
        """Write one message (header, metadata, content frames) on the loop's thread, in one go."""
        self.sent += 1
        for part in ({"msgid": f"c{self.sent}", "msgtype": msgtype}, {}, content):
            self.ws.write_message(json.dumps(part))

    def _event(self, name: str, values: dict) -> None:
        data = {"type": "event", "name": name, "values": values}
        self._send("PATCH-DOC", {"events": [{"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": data}]})

    def _beat(self) -> None:
        change = {"kind": "ModelChanged", "model": {"id": self.heartbeat}, "attr": "tags", "new": [time.time()]}
        self._send("PATCH-DOC", {"events": [change]})

    @property
    def connected(self) -> bool:
        return not self.reader.done()

    def beat(self) -> None:
        """Report, as the page does every 2 s, that this client is open."""
        self.loop.soon(self._beat)

    def click(self, name: str) -> None:
        """Press the button whose CSS class is ``fs-<name>`` (a ``ButtonClick`` event, as BokehJS sends it)."""
        values = {"type": "map", "entries": [["model", {"id": self.buttons[f"fs-{name}"]}]]}
        self.loop.soon(self._event, "button_click", values)

    def close(self) -> None:
        self.loop.soon(self.ws.close)

    def wait_closed(self, timeout: float) -> bool:
        """Whether the connection ended within ``timeout`` seconds."""

        async def ended() -> bool:
            try:
                await asyncio.wait_for(asyncio.shield(self.reader), timeout)
            except asyncio.TimeoutError:
                return False
            return True

        return self.loop.run(ended())


def say(**record) -> None:
    print(json.dumps(record), flush=True)


def main() -> None:
    url = sys.argv[1]
    fibers = json.loads(sys.stdin.readline())
    loop = Loop()
    t0 = time.perf_counter()
    clients = [Client(loop, url, args) for args in fibers]
    say(open_s=time.perf_counter() - t0)
    for c in clients:
        c.click("play")

    def report() -> None:
        for k in itertools.count():
            if k % 4 == 0:  # every 2 s, as the page does
                for c in clients:
                    c.beat()
            say(t=time.monotonic(), changes=[c.changes for c in clients], connected=[c.connected for c in clients])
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
            say(closed=[c.wait_closed(max(0.0, deadline - time.monotonic())) for c in clients])
            break


if __name__ == "__main__":
    main()
