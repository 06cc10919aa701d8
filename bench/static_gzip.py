#!/usr/bin/env python3
"""/healthz's worst latency while Plotly (plotly-cartesian.min.js) is first fetched gzip'd.

Issue 23, defect 15: each static file version was gzip'd on libmicrohttpd's
thread at its first gzip'd request, so every other request waited for it.
For each server binary and each round, a fresh server (one worker) is
started; one client GETs /healthz back to back on a kept-alive connection
while another fetches Plotly with Accept-Encoding: gzip for the first
time.  Printed side by side: the plotly fetch's time and /healthz's worst
latency during it (and its median outside it).

Usage: bench/static_gzip.py BEFORE_BINARY AFTER_BINARY [STATIC_DIR] [ROUNDS]
STATIC_DIR must hold node_modules/ (npm ci in static/); default static/.
"""
import http.client
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time

PLOTLY = "/node_modules/plotly.js-cartesian-dist-min/plotly-cartesian.min.js?v=bench"


def start(binary, static_dir):
    port_file = tempfile.mktemp(prefix="static_gzip_port_")
    t0 = time.monotonic()
    proc = subprocess.Popen([binary, "--port", "0", "--port-file", port_file, "--quiet", "--workers", "1",
                             "--static", static_dir], stderr=subprocess.DEVNULL)
    while not (os.path.exists(port_file) and os.path.getsize(port_file) > 0):
        if proc.poll() is not None or time.monotonic() - t0 > 30:
            raise SystemExit(f"{binary} did not start")
        time.sleep(0.005)
    started = time.monotonic() - t0
    with open(port_file) as f:
        port = int(f.read().strip())
    os.unlink(port_file)
    return proc, port, started


def healthz_loop(port, stop, samples):
    c = http.client.HTTPConnection("127.0.0.1", port)
    while not stop.is_set():
        t = time.monotonic()
        c.request("GET", "/healthz")
        c.getresponse().read()
        samples.append((t, time.monotonic() - t))
    c.close()


def one_round(binary, static_dir):
    proc, port, started = start(binary, static_dir)
    stop, samples = threading.Event(), []
    th = threading.Thread(target=healthz_loop, args=(port, stop, samples))
    th.start()
    while len(samples) < 200:  # the loop runs
        time.sleep(0.001)
    c = http.client.HTTPConnection("127.0.0.1", port)
    a = time.monotonic()
    c.request("GET", PLOTLY, headers={"Accept-Encoding": "gzip"})
    r = c.getresponse()
    body = r.read()
    b = time.monotonic()
    gz = r.getheader("Content-Encoding") == "gzip"
    c.close()
    time.sleep(0.05)
    stop.set()
    th.join()
    proc.terminate()
    proc.wait()
    during = [d for t, d in samples if a - 0.001 <= t <= b] or [0]
    outside = [d for t, d in samples if t < a]
    return {"start_s": started, "fetch_s": b - a, "bytes": len(body), "gzip": gz,
            "worst_ms": 1e3 * max(during), "median_ms": 1e3 * statistics.median(outside)}


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    before, after = sys.argv[1], sys.argv[2]
    static_dir = sys.argv[3] if len(sys.argv) > 3 else "static"
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 5
    if not os.path.exists(os.path.join(static_dir, PLOTLY.split("?")[0].lstrip("/"))):
        raise SystemExit(f"no plotly-cartesian.min.js under {static_dir}/node_modules: run npm ci there")
    res = {"before": [], "after": []}
    for _ in range(rounds):
        for name, binary in (("before", before), ("after", after)):
            res[name].append(one_round(binary, static_dir))
    print(f"{'':34s}{'before':>14s}{'after':>14s}")
    rows = [("server start to listening, s", "start_s", "%.3f"),
            ("first gzip'd plotly fetch, s", "fetch_s", "%.3f"),
            ("/healthz worst during it, ms", "worst_ms", "%.1f"),
            ("/healthz median otherwise, ms", "median_ms", "%.2f")]
    for label, key, fmt in rows:
        cells = []
        for name in ("before", "after"):
            v = [r[key] for r in res[name]]
            cells.append(f"{fmt % statistics.median(v)} ({fmt % max(v)})".rjust(14) if key != "median_ms"
                         else (fmt % statistics.median(v)).rjust(14))
        print(f"{label:34s}{cells[0]}{cells[1]}")
    print(f"median (max) of {rounds} rounds; gzip'd: before {all(r['gzip'] for r in res['before'])}, "
          f"after {all(r['gzip'] for r in res['after'])}; {res['after'][0]['bytes']} bytes")


if __name__ == "__main__":
    main()
