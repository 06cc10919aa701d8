#!/usr/bin/env python3
"""One admission path (issue 23, item 1): two targets, two builds side by side.

Usage: bench/admission.py BEFORE_BINARY AFTER_BINARY [STATIC_DIR]

  static  1000 slow readers of the page's largest static file
          (node_modules/plotly.js-cartesian-dist-min/plotly-cartesian.min.js,
          1.5 MB; 0.5 MB gzip'd; section 18 of bench/README.md measured the
          full plotly.min.js, 4.8 MB, 1.5 MB gzip'd, before issue 25)
          from 127.0.0.1-4, 250 each (under the per-address cap),
          with Accept-Encoding: gzip as browsers send it, each reading
          READ_RATE bytes/s (far below the default --min-rate of 50 KiB/s),
          under --memory-budget 256 MiB --rate-window 2.  Prints the
          server's peak RSS (VmHWM) against the budget, the largest
          mecanum_budget_used_bytes seen, and how long after its reply's
          first byte the readers were dropped: the n-th drop counted on
          /metrics against the n-th first byte, median, 90th percentile and
          max (the rule: within one window, plus the watchdog's tick and
          this sampling's 0.2 s).
  sweep   a sweep job of 16 points over a 100000-sample compare base
          (exact vs approximate, t_end 2) with --workers 16 under
          --memory-budget 512 MiB: peak RSS and the largest budget used
          seen, against the budget, and the job's wall time.

Samples RSS (/proc/PID/status) and /metrics every 0.2 s.  Bounded: every
wait has a deadline; each server is killed at the end.  Prints; asserts
nothing.
"""
import json
import os
import select
import socket
import sys
import threading
import time
import urllib.request

from benchlib import metric, start_server, status_kb

READ_RATE = 64           # bytes/s per static reader
READERS_PER_ADDR, ADDRS = 250, 4
STATIC_FLAGS = ["--memory-budget", str(256 << 20), "--rate-window", "2", "--max-connections", "1100"]
SWEEP_FLAGS = ["--memory-budget", str(512 << 20), "--workers", "16"]
SWEEP = {"base": {"t_end": 2, "samples": 100000,
                  "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]}},
         "parameters": [{"path": "/robot/m0", "from": 2, "to": 5, "steps": 16}],
         "metric": "final_position"}


class Sampler(threading.Thread):
    """RSS, the budget gauge and the slow-download drops every 0.2 s until stopped."""

    def __init__(self, proc, port):
        super().__init__(daemon=True)
        self.proc, self.port = proc, port
        self.max_rss_kb = self.max_budget = self.dropped = 0
        self.drops = []  # (time, drops so far)
        self.halt = threading.Event()

    def run(self):
        while not self.halt.is_set():
            self.max_rss_kb = max(self.max_rss_kb, status_kb(self.proc.pid, "VmRSS"))
            self.max_budget = max(self.max_budget, metric(self.port, "mecanum_budget_used_bytes"))
            self.dropped = metric(self.port, 'mecanum_connections_closed_total{reason="slow_download"}')
            self.drops.append((time.monotonic(), self.dropped))
            self.halt.wait(0.2)


class Reader:
    """GET plotly gzip'd, then READ_RATE bytes/s of it."""

    def __init__(self, port, source, path):
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        self.sock.bind((source, 0))
        self.sock.connect(("127.0.0.1", port))
        self.sock.sendall(b"GET %s HTTP/1.1\r\nHost: x\r\nAccept-Encoding: gzip\r\n\r\n" % path.encode())
        self.sock.setblocking(False)
        self.first = None
        self.got = 0

    def tick(self, now):
        if self.first is None:
            return
        due = int(READ_RATE * (now - self.first)) - self.got
        if due <= 0:
            return
        try:
            self.got += len(self.sock.recv(due))
        except OSError:  # nothing yet, or reset
            pass


def run_static(binary, static_dir):
    proc, port = start_server(binary, STATIC_FLAGS, static_dir)
    base_kb = status_kb(proc.pid, "VmRSS")
    sampler = Sampler(proc, port)
    sampler.start()
    path = "/node_modules/plotly.js-cartesian-dist-min/plotly-cartesian.min.js?v=4.1.1"
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", headers={"Accept-Encoding": "gzip"})
    with urllib.request.urlopen(req, timeout=30) as r:  # raises unless 200 (a node_modules symlink out of the root: 404)
        gz_bytes = len(r.read())
        encoding = r.headers.get("Content-Encoding", "identity")
    readers = []
    for i in range(READERS_PER_ADDR):
        for a in range(ADDRS):
            try:
                readers.append(Reader(port, f"127.0.0.{a + 1}", path))
            except OSError:
                pass
    waiting = select.poll()  # one call for every reader still without its first byte
    by_fd = {r.sock.fileno(): r for r in readers}
    for fd in by_fd:
        waiting.register(fd, select.POLLIN)
    until = time.monotonic() + 40
    while time.monotonic() < until:
        now = time.monotonic()
        for fd, _ in waiting.poll(0):
            by_fd[fd].first = now
            waiting.unregister(fd)
        for r in readers:
            r.tick(now)
        served = sum(r.first is not None for r in readers)
        if served == len(readers) and sampler.dropped >= served:
            break
        time.sleep(0.05)
    sampler.halt.set()
    sampler.join()
    peak_kb = status_kb(proc.pid, "VmHWM")
    proc.kill()
    proc.wait()
    for r in readers:
        r.sock.close()
    firsts = sorted(r.first for r in readers if r.first is not None)
    served = len(firsts)
    # the n-th drop counted against the n-th first byte (the rule treats them
    # alike, so they go in the same order): how long after its reply began
    # each reader was dropped, at the 0.2 s resolution of the sampling
    lags, i = [], 0
    for t, n in sampler.drops:
        while i < min(n, served):
            lags.append(t - firsts[i])
            i += 1
    lags.sort()
    nan = float("nan")
    return {"reply": f"{gz_bytes} {encoding}", "readers": len(readers), "served": served,
            "dropped": sampler.dropped, "base_mb": base_kb / 1024, "peak_mb": peak_kb / 1024,
            "budget_mb": sampler.max_budget / 2 ** 20,
            "drop_median_s": lags[len(lags) // 2] if lags else nan,
            "drop_p90_s": lags[len(lags) * 9 // 10] if lags else nan, "drop_max_s": lags[-1] if lags else nan}


def run_sweep(binary):
    proc, port = start_server(binary, SWEEP_FLAGS)
    sampler = Sampler(proc, port)
    sampler.start()
    t0 = time.monotonic()
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/v1/sweep", data=json.dumps(SWEEP).encode(),
                                 headers={"Content-Type": "application/json", "Prefer": "respond-async"})
    with urllib.request.urlopen(req, timeout=30) as r:
        loc = r.headers["Location"]
    status = "?"
    while time.monotonic() < t0 + 600:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{loc}", timeout=30) as r:
            status = json.loads(r.read())["status"]
        if status not in ("queued", "running"):
            break
        time.sleep(0.2)
    took = time.monotonic() - t0
    sampler.halt.set()
    sampler.join()
    peak_kb = status_kb(proc.pid, "VmHWM")
    proc.kill()
    proc.wait()
    return {"status": status, "seconds": took, "peak_mb": peak_kb / 1024, "budget_mb": sampler.max_budget / 2 ** 20}


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    before, after = sys.argv[1], sys.argv[2]
    static_dir = sys.argv[3] if len(sys.argv) > 3 else os.path.join(os.path.dirname(__file__), "..", "static")
    print(f"# {os.cpu_count()} cores; load: {open('/proc/loadavg').read().strip()}")
    rows = {}
    for name, binary in (("before", before), ("after", after)):
        rows[name] = (run_static(binary, static_dir), run_sweep(binary))
    print("\n## 1000 slow readers (64 B/s) of plotly-cartesian.min.js, gzip, 4 addresses; --memory-budget 256 MiB --rate-window 2")
    keys = [("reply", "%s"), ("readers", "%d"), ("served", "%d"), ("dropped", "%d"), ("base_mb", "%.0f"), ("peak_mb", "%.0f"),
            ("budget_mb", "%.1f"), ("drop_median_s", "%.2f"), ("drop_p90_s", "%.2f"), ("drop_max_s", "%.2f")]
    print("%-16s %12s %12s" % ("", "before", "after"))
    for k, f in keys:
        print("%-16s %12s %12s" % (k, f % rows["before"][0][k], f % rows["after"][0][k]))
    print("\n## sweep job: 16 points of a 100000-sample compare, --workers 16 --memory-budget 512 MiB")
    print("%-16s %12s %12s" % ("", "before", "after"))
    for k, f in (("status", "%s"), ("seconds", "%.1f"), ("peak_mb", "%.0f"), ("budget_mb", "%.1f")):
        print("%-16s %12s %12s" % (k, f % rows["before"][1][k], f % rows["after"][1][k]))
    print(f"# load after: {open('/proc/loadavg').read().strip()}")


if __name__ == "__main__":
    main()
