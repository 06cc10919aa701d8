#!/usr/bin/env python3
"""The memory promise under slow clients (issue 12), loopback only.

Usage: bench/slow_clients.py BUILD_DIR/server/mecanum-server [SERVER FLAGS...]

Starts the server (default flags unless given) and, in one run:

  readers   8 clients POST a 100000-sample 3-model compare (t_end 2) and
            read the reply at READ_RATE (above --min-rate, so the server
            must keep them), from 127.0.0.1;
  uploads   once every reader has its reply's head, 300 clients send a
            1 MiB body (the default --max-body; a valid simulate request
            padded with spaces) at UPLOAD_RATE, 100 from each of
            127.0.0.2-4 (under the per-address cap);

and samples every 0.2 s the server's VmRSS (/proc/PID/status) and
/metrics' mecanum_budget_used_bytes until the uploads are all sent.  It
prints, side by side: the budget's limit and peak (the README's promise),
the largest budget used seen, the server's peak RSS (VmHWM) and its RSS
before the clients, and what the clients held (reply bytes, upload bytes),
plus the connections the server dropped by reason.

Bounded: 308 sockets, every wait has a deadline; the server is killed at
the end.  Prints; asserts nothing.
"""
import json
import re
import sys
import threading
import time
import urllib.request

from benchlib import connect, metrics, start_server, status_kb

READ_RATE = 80 * 1024      # bytes/s per reader (server's --min-rate: 50 KiB/s)
UPLOAD_RATE = 64 * 1024    # bytes/s per upload
UPLOAD_BYTES = 1 << 20     # the default --max-body
READERS, UPLOADS = 8, 300
TICK = 0.1

HEAVY = {"models": ["exact", "approximate", "approximate_nonholonomic"],
         "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]},
         "t_end": 2, "samples": 100000}
SMALL = b'{"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":1,"samples":11}'


class Reader:
    """A slow reader: the request, then READ_RATE bytes/s of the reply."""

    def __init__(self, port):
        body = json.dumps(HEAVY).encode()
        self.sock = connect(port, "127.0.0.1", timeout=None, rcvbuf=65536)
        self.sock.sendall(b"POST /api/v1/compare HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.sock.setblocking(False)
        self.head = b""
        self.status = None
        self.length = None
        self.got = 0
        self.closed = False

    def tick(self):
        if self.closed:
            return
        try:
            if self.length is None:
                self.head += self.sock.recv(4096)
                if b"\r\n\r\n" in self.head:
                    head, rest = self.head.split(b"\r\n\r\n", 1)
                    self.status = int(head.split()[1])
                    m = re.search(rb"content-length: *(\d+)", head, re.I)
                    self.length = int(m.group(1)) if m else 0
                    self.got = len(rest)
                    self.t0 = time.monotonic()
            else:
                due = int(READ_RATE * (time.monotonic() - self.t0)) - self.got  # by the clock
                if due > 0:
                    self.got += len(self.sock.recv(due) or b"")
        except BlockingIOError:
            pass
        except OSError:
            self.closed = True


class Upload:
    """A slow upload of UPLOAD_BYTES at UPLOAD_RATE."""

    def __init__(self, port, source):
        self.sock = connect(port, source, timeout=None)
        self.sock.sendall(b"POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          b"Content-Length: %d\r\n\r\n" % UPLOAD_BYTES)
        self.sock.setblocking(False)
        self.body = SMALL + b" " * (UPLOAD_BYTES - len(SMALL))
        self.sent = 0
        self.closed = False
        self.reply = b""
        self.t0 = time.monotonic()

    def status(self):
        """The reply's status once its status line is in (None before)."""
        try:
            self.reply += self.sock.recv(4096)
        except (BlockingIOError, OSError):
            pass
        m = re.match(rb"HTTP/1\.1 (\d+)", self.reply)
        return int(m.group(1)) if m else None

    def tick(self):
        if self.closed or self.sent >= UPLOAD_BYTES:
            return
        try:
            due = int(UPLOAD_RATE * (time.monotonic() - self.t0)) - self.sent  # by the clock, not per tick
            if due > 0:
                self.sent += self.sock.send(self.body[self.sent:self.sent + due])
        except BlockingIOError:
            pass
        except OSError:
            self.closed = True


def run(binary, flags):
    proc, port = start_server(binary, flags)
    pid = proc.pid
    time.sleep(0.3)
    rss_base = status_kb(pid, "VmRSS")
    peak = {"used": 0, "rss": 0}
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            try:
                peak["used"] = max(peak["used"], metrics(port).get("mecanum_budget_used_bytes", 0))
                peak["rss"] = max(peak["rss"], status_kb(pid, "VmRSS"))
            except OSError:
                pass
            stop.wait(0.2)

    sampler = threading.Thread(target=sample)
    sampler.start()
    t0 = time.monotonic()
    readers = [Reader(port) for _ in range(READERS)]
    uploads = []
    deadline = t0 + 300
    phase = "replies"
    while time.monotonic() < deadline:
        for r in readers:
            r.tick()
        for u in uploads:
            u.tick()
        if phase == "replies" and all(r.length is not None or r.closed for r in readers):
            t_replies = time.monotonic() - t0
            uploads = [Upload(port, f"127.0.0.{2 + i % 3}") for i in range(UPLOADS)]
            phase = "uploads"
        elif phase == "uploads" and all(u.sent >= UPLOAD_BYTES or u.closed for u in uploads):
            t_uploads = time.monotonic() - t0
            break
        time.sleep(TICK)
    # the uploads' replies (each decoded and answered, or refused): seen by
    # the sampler meanwhile
    upload_status = {}
    until = time.monotonic() + 60
    while time.monotonic() < until and len(upload_status) < len(uploads):
        for i, u in enumerate(uploads):
            if i not in upload_status and (st := u.status()) is not None:
                upload_status[i] = st
        for r in readers:
            r.tick()
        time.sleep(TICK)
    stop.set()
    sampler.join()
    m = metrics(port)
    hwm = status_kb(pid, "VmHWM")
    proc.kill()
    proc.wait()

    reply_bytes = sum(r.length or 0 for r in readers)
    mib = 1 << 20
    print(f"server flags: {' '.join(flags) or '(defaults)'}; {READERS} readers at {READ_RATE >> 10} KiB/s, "
          f"{UPLOADS} uploads of {UPLOAD_BYTES >> 10} KiB at {UPLOAD_RATE >> 10} KiB/s")
    print(f"replies' heads all in after {t_replies:.1f} s; uploads all sent after {t_uploads:.1f} s")
    print(f"{'figure':52} {'MiB':>10}")
    rows = [
        ("budget limit (--memory-budget; README: the bound)", m.get("mecanum_budget_limit_bytes", 0) / mib),
        ("budget peak reserved (mecanum_budget_peak_bytes)", m.get("mecanum_budget_peak_bytes", 0) / mib),
        ("budget used, largest sample", peak["used"] / mib),
        ("server RSS before the clients", rss_base / 1024),
        ("server RSS, largest sample", peak["rss"] / 1024),
        ("server peak RSS (VmHWM)", hwm / 1024),
        ("peak RSS above the start", (hwm - rss_base) / 1024),
        (f"{READERS} replies (Content-Length, sum)", reply_bytes / mib),
        (f"{UPLOADS} uploads (bytes sent, sum)", sum(u.sent for u in uploads) / mib),
    ]
    for name, v in rows:
        print(f"{name:52} {v:10.1f}")
    dropped = {k: v for k, v in m.items() if k.startswith("mecanum_connections_closed_total") and v}
    def counts(statuses):
        out = {}
        for st in statuses:
            out[st] = out.get(st, 0) + 1
        return ", ".join(f"{n} x {st}" for st, n in sorted(out.items(), key=lambda kv: str(kv[0])))
    print(f"reader replies: {counts(r.status for r in readers)}; upload replies: "
          f"{counts(upload_status.values())}, {len(uploads) - len(upload_status)} without a reply")
    print(f"readers still open: {sum(not r.closed for r in readers)} of {READERS}, reply bytes read "
          f"{sum(r.got for r in readers) / mib:.1f} MiB; uploads closed early: {sum(u.closed for u in uploads)}")
    print(f"connections closed by the server: {dropped or 'none'}")
    for s in [r.sock for r in readers] + [u.sock for u in uploads]:
        s.close()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    run(sys.argv[1], sys.argv[2:])
