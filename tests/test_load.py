"""The app under load (docs/reliability.md §7): 8 concurrent sessions running simulations on this machine.

``panel serve app/app.py`` is started on a free port of 127.0.0.1 (one process), next to a small
probe app written by this test, served by the same process, that reports from inside the server:
the simulation threads (``fibersim-*``), the explorers and whether they are active, the running
periodic callbacks, and for each live Bokeh session its connections and its pending (lock-waiting)
callbacks. Eight client sessions (a real websocket each, speaking Bokeh's protocol
as a browser does; tests/load_clients.py, in a process of their own) open the app with
different fibers and press Play (a ``ButtonClick`` event on the Play button, as BokehJS sends it).
During the load another process times HTTP requests to the server, and the server's RSS is sampled.
Then the sessions close, their process ends, and the probe must see nothing left running.

Before the server starts, the levels the sessions use are compiled into numba's disk cache by
``python -m fibersim warm --hydro …`` (seconds with a warm cache; in a fresh clone, whose cache is empty,
this is where the compiling happens, with its own time limit): compiled in the served process under the
load instead, a level's first use took longer than the load lasts and the sessions drew no frames.

``FIBERSIM_LOAD_SECONDS`` changes the 20 s of load.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "app" / "app.py"
LOAD_S = float(os.environ.get("FIBERSIM_LOAD_SECONDS", "20"))
N_SESSIONS = 8
#: the sessions' fibers: N, hydrodynamics, side by side (two systems in one session)
FIBERS = [
    {"N": "10", "A": "0.2", "z0": "10"},
    {"N": "20", "A": "0.05", "z0": "8"},
    {"N": "5", "A": "1", "z0": "12"},
    {"N": "10", "A": "2", "z0": "6", "side_by_side": "true"},
    {"N": "30", "A": "0.5", "z0": "15"},
    {"N": "10", "A": "0.2", "z0": "10", "hydrodynamics": "rpy", "tilt": "5"},
    {"N": "15", "A": "0.1", "z0": "20", "side_by_side": "true"},
    {"N": "8", "A": "0.3", "z0": "4"},
]
#: the time limit on compiling the sessions' levels before the server starts (`warm_levels`)
WARM_TIMEOUT_S = 300.0

pytestmark = [
    pytest.mark.load,
    pytest.mark.timeout(600),  # the warm-up (WARM_TIMEOUT_S at most) and about a minute of serving
    pytest.mark.skipif(not APP.exists(), reason="app/app.py does not exist yet"),
]

PROBE = textwrap.dedent(
    """
    import collections, gc, json, sys, threading, time
    sys.path.insert(0, {root!r})
    from bokeh.io import curdoc
    from bokeh.models import Div
    from bokeh.server.session import ServerSession
    from panel.io.callbacks import PeriodicCallback

    if not hasattr(sys, "fibersim_probe_gc"):  # once per server: its full garbage collections, (monotonic start, s)
        # (what the callback uses is bound as defaults: Panel clears this module's globals when its session ends)
        def timed(phase, info, log=[], started={{}}, clock=time.monotonic):
            if info["generation"] == 2:
                if phase == "start":
                    started["t"] = clock()
                else:
                    log.append((started["t"], clock() - started["t"]))

        sys.fibersim_probe_gc = timed.__defaults__[0]
        gc.callbacks.append(timed)

    def snapshot():
        from app.explorer import Explorer
        if "gc" in curdoc().session_context.request.arguments:
            gc.collect()  # only after the load: a full collection pauses the event loop
        explorers, sessions, running = [], [], []
        for o in gc.get_objects():  # one pass, exact types: the walk holds the event loop (~0.1 s)
            t = type(o)
            if t is Explorer:
                explorers.append(o)
            elif t is ServerSession:
                if not o.destroyed and not any(getattr(r, "name", None) == "probe" for r in o.document.roots):
                    sessions.append(o)
            elif t is PeriodicCallback and o.running:
                running.append(o)
        return {{
            "threads": sorted(t.name for t in threading.enumerate() if t.name.startswith("fibersim")),
            "full_gc": list(sys.fibersim_probe_gc),  # Panel collects 5 s after a session is destroyed
            "explorers": len(explorers),
            "active": sum(bool(e.active) for e in explorers),
            # per explorer, to tell a session that stops drawing from a client that stops reading
            "explorer_state": sorted(
                [e.N, e.A, e.z0, e.hydrodynamics, bool(e.side_by_side), e.frames_drawn, bool(e.playing),
                 [bool(r.done) for r in e.runs], [round(r.time) for r in e.runs], [m[:120] for m in e._errors if m],
                 None if e._last_tick is None else round(time.perf_counter() - e._last_tick, 2)]
                for e in explorers
            ),
            # the explorers' frame callbacks (Panel's own process-wide timer, every 10 s, is in the names only)
            "callbacks": sum(1 for o in running if isinstance(getattr(o.callback, "__self__", None), Explorer)),
            "callback_names": sorted(
                getattr(o.callback, "__qualname__", repr(o.callback)) + "@" + str(o.period) for o in running
            ),
            "sessions": [
                [s.connection_count, s.expiration_blocked_count, int(s.milliseconds_since_last_unsubscribe)]
                for s in sessions
            ],
            "pending": [
                dict(collections.Counter(
                    type(cb).__name__ + ":" + getattr(getattr(cb, "callback", None), "__qualname__", "?")
                    for cb in s.document.session_callbacks
                ))
                for s in sessions
            ],
        }}

    curdoc().add_root(Div(text=json.dumps(snapshot()), name="probe"))
    """
)


#: GET ``url`` every 0.25 s for ``seconds``; print "start elapsed latency" (or "start elapsed error") per request,
#: ``start`` on the system's monotonic clock (the same in every process)
PINGER = textwrap.dedent(
    """
    import sys, time, urllib.request
    url, seconds = sys.argv[1], float(sys.argv[2])
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        start, t = time.monotonic(), time.perf_counter()
        try:
            with urllib.request.urlopen(url, timeout=30) as r:
                r.read()
            print(f"{start:.4f} {start - t0:.2f} {time.perf_counter() - t:.4f}", flush=True)
        except OSError:
            print(f"{start:.4f} {start - t0:.2f} error", flush=True)
        time.sleep(0.25)
    """
)


def warm_levels(levels: list[str], timeout: float = WARM_TIMEOUT_S) -> float:
    """Compile (or load from numba's cache) ``levels`` in a process of their own; return its seconds."""
    cmd = [sys.executable, "-m", "fibersim", "warm", "--hydro", *levels]
    t0 = time.perf_counter()
    try:
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"`{' '.join(cmd[1:])}` did not finish within {timeout:.0f} s")
    assert done.returncode == 0, f"`{' '.join(cmd[1:])}` failed:\n{done.stdout}{done.stderr}"
    return time.perf_counter() - t0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, tmp: Path):
        import psutil

        self.tmp = tmp
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        probe = tmp / "probe.py"
        probe.write_text(PROBE.format(root=str(ROOT)))
        self.log = open(tmp / "server.log", "w")  # noqa: SIM115
        cmd = [
            sys.executable, "-m", "panel", "serve", str(APP), str(probe), "--port", str(self.port),
            "--address", "127.0.0.1", "--num-procs", "1", "--allow-websocket-origin", f"127.0.0.1:{self.port}",
            "--check-unused-sessions", "1000", "--unused-session-lifetime", "2000",
        ]  # fmt: skip
        # the sessions' levels are compiled before the server starts (`warm_levels`); the background compiling of the
        # other levels (`app.runner.precompile_in_background`, tests/test_app.py) is left out of the measurement
        env = {**os.environ, "FIBERSIM_PRECOMPILE": "0"}
        self.proc = subprocess.Popen(
            cmd, cwd=ROOT, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True, env=env
        )
        self.ps = psutil.Process(self.proc.pid)
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, (tmp / "server.log").read_text()
            try:
                if self.get("/")[0] == 200:
                    return
            except OSError:
                pass
            time.sleep(0.5)
        raise RuntimeError("the server did not start")

    def get(self, path: str) -> tuple[int, float]:
        t0 = time.perf_counter()
        with urllib.request.urlopen(self.url + path, timeout=30) as r:
            r.read()
            return r.status, time.perf_counter() - t0

    def probe(self, collect: bool = False) -> dict:
        """The probe's snapshot; ``collect``: after a garbage collection in the server (not during the load)."""
        from bokeh.client import pull_session

        s = pull_session(url=self.url + "/probe", arguments={"gc": "1"} if collect else None)
        try:
            return json.loads(next(m.text for m in s.document.models if getattr(m, "name", None) == "probe"))
        finally:
            s.close()

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=20)
        self.log.close()


class Clients:
    """The sessions' clients, run by tests/load_clients.py in a process of its own; their latest counts."""

    def __init__(self, url: str, fibers: list[dict]):
        self.proc = subprocess.Popen(
            [sys.executable, str(ROOT / "tests" / "load_clients.py"), url],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1,
        )  # fmt: skip
        import psutil

        self.ps = psutil.Process(self.proc.pid)
        self.proc.stdin.write(json.dumps(fibers) + "\n")
        self.proc.stdin.flush()
        self.changes, self.connected, self.closed = [0] * len(fibers), [False] * len(fibers), None
        self.opened = threading.Event()
        self.open_s = None
        threading.Thread(target=self._read, daemon=True).start()
        if not self.opened.wait(timeout=240):
            raise RuntimeError("the client sessions did not open within 240 s")

    def _read(self) -> None:
        for line in self.proc.stdout:
            msg = json.loads(line)
            if "open_s" in msg:
                self.open_s = msg["open_s"]
                self.opened.set()
            elif "closed" in msg:
                self.closed = msg["closed"]
            else:
                self.changes, self.connected = msg["changes"], msg["connected"]
        self.opened.set()  # the process ended (a failed open shows as open_s None)

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def close(self, timeout: float = 30.0) -> bool:
        """Close the sessions and end the client process; whether it ended by itself within ``timeout``."""
        if self.proc.poll() is None:
            try:
                self.send("close")
                self.proc.wait(timeout=timeout)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(timeout=10)
                return False
        return self.proc.returncode == 0


@pytest.fixture(scope="module")
def load(tmp_path_factory):
    """Serve, open the sessions, play for LOAD_S seconds while measuring, close them; return the record."""
    pytest.importorskip("panel")
    pytest.importorskip("psutil")
    return measure(tmp_path_factory.mktemp("load"), FIBERS[:N_SESSIONS], LOAD_S)


def read_latencies(rec: dict, out: str) -> None:
    """Sort the pinger's lines (start, at, seconds) into ``rec``: the app's latencies, those the test delayed."""
    for line in out.splitlines():
        start, at, value = line.split()
        if value == "error":
            rec["latency"].append(float("inf"))
            rec.setdefault("http_errors", []).append(f"GET / failed at {at} s")
            continue
        # the probe's walk over every object in the server holds its event loop (0.1 s, about 1 s on a loaded
        # machine), and so does the full garbage collection Panel runs 5 s after the probe's session ends: a
        # request they delay is the test's own doing, kept apart from the app's latency
        end = float(start) + float(value)
        if any(float(start) < b and end > a for a, b in rec.get("probe_windows", []) + rec["full_gc"]):
            rec.setdefault("latency_probed", []).append((float(at), float(value)))
            continue
        rec["latency"].append(float(value))
        rec.setdefault("latency_at", []).append((float(at), float(value)))


def close_and_watch(rec: dict, server: Server, clients: Clients) -> None:
    """Pause the sessions, let the clients read what was sent, close them and watch the server until it is idle."""
    # Pause first, and close once the clients have read what was sent: on a quiet machine the server draws
    # faster than the clients in one process read
    clients.send("pause")
    t_pause, last, quiet_since = time.monotonic(), None, time.monotonic()
    while time.monotonic() - t_pause < 60 and time.monotonic() - quiet_since < 1.5:
        if (counts := list(clients.changes)) != last:
            last, quiet_since = counts, time.monotonic()
        time.sleep(0.25)
    rec["drain_s"] = time.monotonic() - t_pause
    rec["clients_exited"] = clients.close()
    rec["closed"] = clients.closed
    t_close = time.monotonic()
    after = []
    while time.monotonic() - t_close < 20:
        snap = server.probe(collect=True)
        after.append((time.monotonic() - t_close, snap))
        quiet = not snap["threads"] and snap["active"] == 0 and snap["callbacks"] == 0
        if quiet and not snap["sessions"] and snap["explorers"] == 0:
            break
        time.sleep(1.0)
    rec["after"] = after


def cpu_split(server: Server, clients: Clients) -> dict:
    """CPU seconds so far: the server's event loop (its main thread), its other threads (the runs), the clients'
    process; and, where Linux tells, the seconds the event loop waited for a core while it could run."""
    main = server.proc.pid
    threads = {t.id: t.user_time + t.system_time for t in server.ps.threads()}
    c = clients.ps.cpu_times()
    out = {"main": threads.get(main, 0.0), "others": sum(v for k, v in threads.items() if k != main),
           "clients": c.user + c.system}  # fmt: skip
    try:
        with open(f"/proc/{main}/task/{main}/schedstat") as f:
            out["main_waited"] = int(f.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        pass
    return out


def measure(tmp: Path, fibers: list[dict], seconds: float, probes: int = 3) -> dict:
    """Serve, open a session per fiber (URL arguments), play for ``seconds`` while measuring (``probes`` looks into
    the server at quarters of the load, each a session of its own), close them; the record (also used by
    benchmarks/app_classroom.py)."""
    import panel.models  # noqa: F401  (registers Panel's Bokeh models for the client side)

    LOAD_S = seconds
    levels = sorted({f.get("hydrodynamics", "fts") for f in fibers})
    rec: dict = {"latency": [], "rss": [], "cpu": [], "changes": [], "probes": [], "warm_s": warm_levels(levels)}
    server = Server(tmp)
    rec["log_tail"] = lambda: (server.tmp / "server.log").read_text(errors="replace")[-4000:]
    clients: Clients | None = None
    try:
        rec["baseline"] = server.probe()
        rec["rss0"] = server.ps.memory_info().rss
        clients = Clients(f"{server.url}/app", fibers)  # opens the sessions and presses Play in each
        assert clients.open_s is not None, (
            f"the client sessions did not open; the server's log ends:\n{rec['log_tail']()}"
        )
        rec["open_s"] = clients.open_s

        # HTTP latency is timed from a process of its own, as the clients run in theirs
        pinger = subprocess.Popen(
            [sys.executable, "-c", PINGER, server.url + "/", str(LOAD_S)], stdout=subprocess.PIPE, text=True
        )
        t0 = rec["t0"] = time.monotonic()
        while (elapsed := time.monotonic() - t0) < LOAD_S:
            rec["rss"].append((elapsed, server.ps.memory_info().rss))
            rec["cpu"].append((elapsed, cpu_split(server, clients)))
            rec["changes"].append((elapsed, list(clients.changes)))
            if len(rec["probes"]) < probes and elapsed > LOAD_S * (len(rec["probes"]) + 1) / 4:
                p0 = time.monotonic()
                rec["probes"].append((elapsed, server.probe()))
                rec.setdefault("probe_windows", []).append((p0, time.monotonic()))
            time.sleep(1.0)
        rec["probe_end"] = server.probe()  # the server's side of the last frames, before anything closes
        # full collections that Panel ran after a probe's session ended (it collects 5 s after a session is
        # destroyed, and the probe's is 2-3 s after its close): the test's own; the others are the app's
        windows = rec.get("probe_windows", [])
        gcs = [(a, a + s) for a, s in rec["probe_end"]["full_gc"] if a + s > t0]
        rec["full_gc"] = [(a, b) for a, b in gcs if any(w1 < a < w1 + 12.0 for _, w1 in windows)]
        rec["full_gc_app"] = [(a, b) for a, b in gcs if (a, b) not in rec["full_gc"]]
        out, _ = pinger.communicate(timeout=60)
        read_latencies(rec, out)
        rec["connected"] = list(clients.connected)

        close_and_watch(rec, server, clients)
        rec["cpu_after"] = server.ps.cpu_percent(interval=5.0)
        return rec
    finally:
        if clients is not None:
            clients.close(timeout=5.0)
        server.stop()
        lat = sorted(rec["latency"]) or [float("nan")]
        summary = {
            "warm_s": round(rec["warm_s"], 1),
            "open_s": rec.get("open_s"),
            "latency_s": {"n": len(lat), "median": lat[len(lat) // 2], "p90": lat[int(0.9 * (len(lat) - 1))],
                          "max": lat[-1]},
            "rss_MiB": [round(r / 2**20) for _, r in rec["rss"][:: max(1, len(rec["rss"]) // 6)]],
            "frames_per_s": [round(n / LOAD_S, 2) for n in (rec["changes"][-1][1] if rec["changes"] else [])],
            "slowest_at": sorted(rec.get("latency_at", []), key=lambda x: -x[1])[:5],
            "during_probes": rec.get("latency_probed", []),
            "full_gc_after_probes": [(round(a - rec["t0"], 2), round(b - a, 3)) for a, b in rec.get("full_gc", [])],
            "full_gc_app": [(round(a - rec["t0"], 2), round(b - a, 3)) for a, b in rec.get("full_gc_app", [])],
            "drain_s": rec.get("drain_s"),
            "clients_closed": rec.get("closed"),
            "probes_at": [round(t, 1) for t, _ in rec["probes"]],
            "probes": rec["probes"],
            "probe_end": rec.get("probe_end"),
            "after_close": rec.get("after", [])[-1:],
            "cpu_after": rec.get("cpu_after"),
        }  # fmt: skip
        rec["summary"] = summary
        print("\nload summary:", json.dumps(summary, default=str))


def test_every_session_runs_a_simulation(load):
    assert all(load["connected"]), "a session lost its connection during the load"
    mid = load["probes"][0][1]
    runs = sum(2 if f.get("side_by_side") else 1 for f in FIBERS[:N_SESSIONS])  # a thread per fiber
    assert len(mid["threads"]) == runs and mid["active"] == N_SESSIONS, mid
    # the server keeps drawing every session's frames through the second half of the load ...
    half = next(snap for t, snap in load["probes"] if t >= LOAD_S / 2)["explorer_state"]
    end = load["probe_end"]["explorer_state"]
    assert [e[:5] for e in half] == [e[:5] for e in end]
    idle = [e[:5] for e, f in zip(half, end, strict=True) if f[5] <= e[5]]
    assert not idle, (
        f"the server drew no frame for {idle} in the second half of the load; the explorers [N, A, z0, level, "
        f"side by side, frames drawn, playing, runs done, runs' times, errors, s since the last tick] "
        f"{half} -> {end}; the server's log ends:\n{load['log_tail']()}"
    )
    # ... and they keep reaching every client (the check above tells a session that stops drawing from a client
    # that stops reading), over the second half of the load
    t_end, last = load["changes"][-1]
    t_mid, before = next((t, c) for t, c in reversed(load["changes"]) if t < LOAD_S / 2)
    rates = sorted((b - a) / (t_end - t_mid) for a, b in zip(before, last, strict=True))
    assert rates[len(rates) // 2] >= 5.0, f"frames/s per client in the second half of the load: {rates}"
    stalled = [FIBERS[i] for i, (a, b) in enumerate(zip(before, last, strict=True)) if b <= a]
    assert not stalled, (
        f"no frame reached the clients of {stalled} in the last {t_end - t_mid:.0f} s; frames per client "
        f"{before} -> {last}; the server's explorers [N, A, z0, level, side by side, frames drawn, playing, "
        f"runs done, runs' times, errors, s since the last tick] at half time "
        f"{half} and at the end {end}; the server's log ends:\n{load['log_tail']()}"
    )


def test_the_server_answers_within_a_second_under_load(load):
    lat = sorted(load["latency"])
    assert len(lat) > LOAD_S, len(lat)
    assert not load.get("http_errors"), load.get("http_errors")
    probed = load.get("latency_probed", [])
    # requests are left apart only for the test's own probes and the collections after them (`measure`)
    assert len(load["full_gc"]) <= len(load["probes"]) + 1, load["full_gc"]
    # under 1 s but for one straggler (a shared 2-core machine), which must still come within 2 s
    assert len(lat) > 1 and lat[-2] < 1.0 and lat[-1] < 2.0, (
        f"slowest of {len(lat)} requests {lat[-2:]} s (median {lat[len(lat) // 2]:.3f} s); left apart: "
        f"{len(probed)} during the test's probes {probed}"
    )


def test_memory_stays_bounded(load):
    rss = load["rss"]
    settled = [r for t, r in rss if t >= LOAD_S / 3]
    growth = (settled[-1] - settled[0]) / 2**20
    peak = max(r for _, r in rss) / 2**20
    assert peak < 2048, f"peak RSS {peak:.0f} MiB"
    assert growth < 100, f"RSS grew by {growth:.0f} MiB over the last two thirds of the load"


def test_pending_callbacks_do_not_pile_up_during_the_load(load):
    blocked = [max((s[1] for s in snap["sessions"] if s[0] > 0), default=0) for _, snap in load["probes"]]
    assert max(blocked) < 20, f"pending locked callbacks per session over the load: {blocked}"


def test_nothing_is_left_running_after_the_sessions_close(load):
    # the client process closed its sessions and ended (a client that does not close is ended with its process:
    # what is asserted is the server's side, below)
    assert load["clients_exited"], load.get("closed")
    t, snap = load["after"][-1]
    assert snap["threads"] == [] and snap["active"] == 0 and snap["callbacks"] == 0, (t, snap)
    assert snap["sessions"] == [], snap
    # nothing of a closed session survives a garbage collection (a hook in HoloViews' option store or an entry
    # in Panel's link registry once kept every explorer, its plots and its document)
    assert snap["explorers"] == 0, (t, snap)
    # what still runs is Panel's own process-wide timer, if anything
    assert set(snap["callback_names"]) <= {"_state._cleanup_busy_counter@10000"}, snap["callback_names"]
    assert load["cpu_after"] < 15.0, f"the idle server still uses {load['cpu_after']:.0f} % CPU"
