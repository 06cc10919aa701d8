#!/usr/bin/env python3
"""Warm memory, two server builds side by side (bench/warm.sh runs it).

For each build: start the server (--workers 2), then, one request at a
time on loopback, a Figure 4 simulate at 1001 and at 50001 samples and a
50 x 50 divergence map job (t_end 5, 201 samples, two models).  Per case:
the median end-to-end time, MB/s of the reply, and the server's minor page
faults per request (from /proc/PID/stat, the whole process: workers and
libmicrohttpd's thread).  Rounds alternate A, B, A, B so drift of a shared
machine falls on both.  Figures only, no assertions.

Usage: warm.py SERVER_A SERVER_B [label_a label_b]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

FIG4 = {"model": "exact", "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]}, "t_end": 10}
BASE = {"models": ["exact", "approximate"], "torques": {"type": "constant", "values": [0.05, 0.25, -0.05, 0.2]},
        "t_end": 5, "samples": 201}
MAP = {"base": BASE, "parameters": [{"path": "/torques/values/0", "from": -0.2, "to": 0.2, "steps": 50},
                                    {"path": "/torques/values/3", "from": -0.2, "to": 0.2, "steps": 50}]}


def minflt(pid):
    with open(f"/proc/{pid}/stat") as f:
        return int(f.read().rsplit(")", 1)[1].split()[7])  # field 10: minflt


def post(port, path, body, headers=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json", **(headers or {})})
    with urllib.request.urlopen(req, timeout=120) as r:
        return r.status, r.headers, r.read()


def simulate(port, pid, samples, n):
    body = dict(FIG4, samples=samples)
    post(port, "/api/v1/simulate", body)  # warm-up: the first request of a build is cold for both
    times, data = [], b""
    f0 = minflt(pid)
    for _ in range(n):
        t0 = time.perf_counter()
        _, _, data = post(port, "/api/v1/simulate", body)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), len(data), (minflt(pid) - f0) / n, data.split(b'"wall_time_s"')[0]


def sweep_map(port, pid):
    f0 = minflt(pid)
    t0 = time.perf_counter()
    _, headers, _ = post(port, "/api/v1/sweep", MAP, {"Prefer": "respond-async"})
    loc = headers["Location"]
    while True:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{loc}", timeout=30) as r:
            st = json.loads(r.read())
        if st["status"] not in ("queued", "running"):
            break
        time.sleep(0.05)
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{loc}/result", timeout=30) as r:
        data = r.read()
    return time.perf_counter() - t0, len(data), minflt(pid) - f0, data


def run(binary):
    tmp = tempfile.mkdtemp()
    port_file = os.path.join(tmp, "port")
    srv = subprocess.Popen([binary, "--port", "0", "--port-file", port_file, "--workers", "2", "--quiet"],
                           stderr=subprocess.DEVNULL)
    try:
        for _ in range(200):
            if os.path.exists(port_file) and os.path.getsize(port_file) > 0:
                break
            time.sleep(0.02)
        port = int(open(port_file).read())
        return {"simulate 1001": simulate(port, srv.pid, 1001, 40),
                "simulate 50001": simulate(port, srv.pid, 50001, 10),
                "map 50 x 50": sweep_map(port, srv.pid)}
    finally:
        srv.terminate()
        srv.wait()


def main():
    a, b = sys.argv[1], sys.argv[2]
    la, lb = (sys.argv[3], sys.argv[4]) if len(sys.argv) > 4 else ("A", "B")
    rounds = {la: [], lb: []}
    for _ in range(2):
        for label, binary in ((la, a), (lb, b)):
            rounds[label].append(run(binary))
    print(f"# {os.cpu_count()} cores; one request at a time; times are medians, faults per request;"
          f" two rounds each, A B A B")
    print(f"{'case':16} {'build':10} {'ms (r1/r2)':>18} {'MB/s':>8} {'faults/req (r1/r2)':>22}")
    for case in rounds[la][0]:
        for label in (la, lb):
            r = [x[case] for x in rounds[label]]
            ms = [1e3 * x[0] for x in r]
            mbs = r[0][1] / 1e6 / statistics.mean(x[0] for x in r)
            print(f"{case:16} {label:10} {ms[0]:8.2f}/{ms[1]:<8.2f} {mbs:8.1f} {r[0][2]:10.0f}/{r[1][2]:<10.0f}")
        ta = statistics.mean(x[case][0] for x in rounds[la])
        tb = statistics.mean(x[case][0] for x in rounds[lb])
        same = rounds[la][0][case][3] == rounds[lb][0][case][3]
        print(f"{case:16} {'speed-up':10} {ta / tb:8.2f}x   replies identical (but for wall times): {same}")


if __name__ == "__main__":
    main()
