#!/usr/bin/env python3
"""A whole class at once (issue 12): admission and fairness, loopback only.

Usage: bench/classes.py BUILD_DIR/server/mecanum-server

Starts the server twice on an ephemeral port (default flags: workers = CPUs;
the second run adds --trusted-proxy 127.0.0.1 so X-Forwarded-For tells
loopback clients apart) and prints, side by side in one run:

  burst      100 clients each POST one 3-model compare (501 samples,
             t_end 4) at the same instant: statuses, p50 / p99 latency.
  heavy      idle latency of a light request (501-sample simulate, median
             of 10), one heavy request's service time alone (a 100000-sample
             compare), then a heavy client with 5 such compares in flight
             and 10 light clients: the light requests' median latency next
             to idle + one heavy service time.
  memory     one heavy compare alone: the bytes reserved from the budget
             (its cost from api/request_cost.h) next to the growth of the
             server's peak RSS.

Bounded: at most 100 client threads, every request times out after 120 s.
"""
import json
import os
import statistics
import sys
import threading
import time
import urllib.error
import urllib.request

from benchlib import metric, start_server

CLASS = {"models": ["exact", "approximate", "approximate_nonholonomic"],
         "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]},
         "t_end": 4, "samples": 501}
LIGHT = {"torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]},
         "t_end": 4, "samples": 501}
HEAVY = dict(CLASS, samples=100000)


def post(port, path, body, client=None):
    h = {"Content-Type": "application/json"}
    if client:
        h["X-Forwarded-For"] = client
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=json.dumps(body).encode(), headers=h)
    t = time.monotonic()
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            r.read()
            return r.status, time.monotonic() - t
    except urllib.error.HTTPError as e:
        e.read()
        return e.code, time.monotonic() - t
    except OSError:
        return -1, time.monotonic() - t


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))]


def burst(binary):
    srv, port = start_server(binary, [])
    res = [None] * 100
    go = threading.Event()

    def one(i):
        go.wait()
        res[i] = post(port, "/api/v1/compare", CLASS)
    th = [threading.Thread(target=one, args=(i,)) for i in range(100)]
    for t in th:
        t.start()
    go.set()
    for t in th:
        t.join()
    peak = metric(port, "mecanum_budget_peak_bytes")
    srv.terminate()
    srv.wait()
    codes = {}
    for c, _ in res:
        codes[c] = codes.get(c, 0) + 1
    lat = [s for c, s in res if c == 200]
    print(f"burst: 100 x 3-model compare (501 samples): statuses {codes}, "
          f"p50 {pct(lat, 0.5):.2f} s, p99 {pct(lat, 0.99):.2f} s, budget peak {peak / 1e6:.1f} MB")


def heavy(binary):
    srv, port = start_server(binary, ["--trusted-proxy", "127.0.0.1"])
    idle = statistics.median(post(port, "/api/v1/simulate", LIGHT, "10.0.1.1")[1] for _ in range(10))
    code, service = post(port, "/api/v1/compare", HEAVY, "10.0.0.9")
    heavy_res = [None] * 5

    def h(i):
        heavy_res[i] = post(port, "/api/v1/compare", HEAVY, "10.0.0.1")
    hth = [threading.Thread(target=h, args=(i,)) for i in range(5)]
    for t in hth:
        t.start()
    # the heavy client's five are in flight (running or waiting) before the class asks
    for _ in range(2000):
        if metric(port, "mecanum_queue_waiting_requests") + metric(port, "mecanum_workers_busy") >= 5:
            break
        time.sleep(0.01)
    light = [None] * 10

    def l(i):
        light[i] = post(port, "/api/v1/simulate", LIGHT, f"10.0.2.{i + 1}")
    lth = [threading.Thread(target=l, args=(i,)) for i in range(10)]
    for t in lth:
        t.start()
    for t in lth:
        t.join()
    for t in hth:
        t.join()
    srv.terminate()
    srv.wait()
    med = statistics.median(s for _, s in light)
    print(f"heavy: idle light {idle * 1e3:.0f} ms; one heavy alone {service:.2f} s ({code}); "
          f"light median with 5 heavy in flight {med:.2f} s (statuses {sorted(c for c, _ in light)}); "
          f"bound idle + one heavy = {idle + service:.2f} s; heavy statuses {[c for c, _ in heavy_res]}")


def vm(pid, key):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return -1


def memory(binary):
    """What one 100000-sample 3-model compare reserves against what it costs."""
    srv, port = start_server(binary, ["--workers", "1"])
    base = vm(srv.pid, "VmRSS")
    code, _ = post(port, "/api/v1/compare", HEAVY)
    peak = metric(port, "mecanum_budget_peak_bytes")
    hwm = vm(srv.pid, "VmHWM")
    srv.terminate()
    srv.wait()
    print(f"memory: one 3-model compare of 100000 samples ({code}): reserved {peak / 1e6:.1f} MB, "
          f"server RSS peak - idle RSS {(hwm - base) / 1e6:.1f} MB")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    print(f"# {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at start")
    memory(sys.argv[1])
    burst(sys.argv[1])
    heavy(sys.argv[1])
