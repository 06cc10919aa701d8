#!/usr/bin/env python3
"""Many-address attacks (issue 23, defects 3 and 4), at full size, loopback.

Usage: bench/crowd.py SERVER_A [SERVER_B ...]   (e.g. main's build and yours)

For each binary, in one run, with default flags except as said:

  trickle  3000 sockets from 127.0.1.1-12 (250 each, under the 256 cap)
           send a simulate's headers (Content-Length 100000) and then one
           body byte per socket every 0.1 s, reconnecting when closed; a
           victim on 127.0.0.1 POSTs a 501-sample simulate TRIES times.
  uploads  --memory-budget 256 MiB; 600 sockets from 127.0.2.1-3 (200
           each) send 600 kB of a 1 MiB body and stop; once the server has
           read it all (at most 8 s: within the rate window, the uploads
           still held), the victim POSTs a 118-byte simulate TRIES times.
  neighbour  --workers 2; 127.0.3.1 sends 4 compares of three ~1.3 s
           models (t_end 90, 1 kHz sine torques); once both workers are
           busy, a student on 127.0.3.2 POSTs the 118-byte simulate TRIES
           times, one after another.

Prints per binary and scenario: the victim's tries served 200 (and within
1 s), its slowest and median seconds, and what the server's /metrics said
(connections evicted, budget used, the bodies' share).  Needs 3100 file
descriptors (raised to the hard limit).  Prints; asserts nothing.
"""
import multiprocessing
import os
import resource
import socket
import sys
import time
import urllib.request

from benchlib import connect, metrics, start_server

TRIES = 16
SIM_501 = (b'{"t_end":5,"samples":501,"torques":{"type":"constant",'
           b'"values":[0.05,0.25,-0.05,0.2]}}')
SMALL = b'{"torques":{"type":"constant","values":[0.05,0.25,-0.05,0.2]},"t_end":1,"samples":11,"model":"exact"}'


def victim(port, body, timeout=10):
    """One POST on a new connection from 127.0.0.1: (status or 0, seconds)."""
    t0 = time.monotonic()
    try:
        s = connect(port, "127.0.0.1", timeout)
        s.sendall(b"POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
                  b"Content-Type: application/json\r\nContent-Length: %d\r\n\r\n" % len(body) + body)
        data = b""
        while time.monotonic() - t0 < timeout:
            chunk = s.recv(1 << 16)
            if not chunk:
                break
            data += chunk
        s.close()
        status = int(data.split()[1]) if data.startswith(b"HTTP/1.") else 0
    except OSError:
        status = 0
    return status, time.monotonic() - t0


def summary(name, results, extra):
    ok = sum(1 for st, _ in results if st == 200)
    fast = sum(1 for st, t in results if st == 200 and t < 1.0)
    secs = sorted(t for _, t in results)
    codes = sorted({st for st, _ in results})
    print(f"  {name:9} served {ok}/{len(results)} ({fast} within 1 s), statuses {codes}, "
          f"median {secs[len(secs) // 2]:.3f} s, slowest {secs[-1]:.3f} s; {extra}", flush=True)


class Trickle:
    HEAD = (b"POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 100000\r\n\r\n{")

    def __init__(self, port, n, addresses):
        self.port, self.n, self.addresses = port, n, addresses
        self.socks = [None] * n
        self.reconnects = 0

    def open(self, i):
        try:
            s = connect(self.port, f"127.0.1.{1 + i % self.addresses}", 1)
            s.setblocking(False)
            s.send(self.HEAD)
            self.socks[i] = s
        except OSError:
            self.socks[i] = None

    def tick(self):
        for i, s in enumerate(self.socks):
            if s is not None:
                try:
                    if s.recv(1, socket.MSG_PEEK) == b"":
                        raise OSError("closed")
                except BlockingIOError:
                    try:
                        s.send(b" ")
                        continue
                    except OSError:
                        pass
                except OSError:
                    pass
                s.close()
            self.reconnects += 1
            self.open(i)

    def close(self):
        for s in self.socks:
            if s is not None:
                s.close()


def attack(port, stop, counts):
    """The attacker, in its own process: the victim's timings are not its GIL's."""
    t = Trickle(port, 3000, 12)
    for i in range(t.n):
        t.open(i)
    counts[0] = sum(1 for s in t.socks if s is not None)
    while not stop.is_set():
        t.tick()
        counts[1] = t.reconnects
        counts[2] += 1
        stop.wait(0.1)
    t.close()


def run_trickle(binary):
    proc, port = start_server(binary, [])
    stop = multiprocessing.Event()
    counts = multiprocessing.Array("l", 3)  # sockets opened, reconnects, ticks
    attacker = multiprocessing.Process(target=attack, args=(port, stop, counts))
    attacker.start()
    while counts[2] == 0 and attacker.is_alive():  # every socket opened, one round of trickle
        time.sleep(0.1)
    results = [victim(port, SIM_501) for _ in range(TRIES)]
    m = metrics(port)
    stop.set()
    attacker.join()
    proc.kill()
    proc.wait()
    evicted = m.get('mecanum_connections_closed_total{reason="evicted"}', -1)
    summary("trickle", results, f"{counts[0]} attacker sockets opened, {counts[1]} reconnects, evicted {evicted}")


def queues_empty(port, limit_s=8):  # under --rate-window (10 s): the uploads are still held
    until = time.monotonic() + limit_s
    while time.monotonic() < until:
        busy = 0
        with open("/proc/net/tcp") as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                lport, rport = int(fields[1].split(":")[1], 16), int(fields[2].split(":")[1], 16)
                tx, rx = (int(x, 16) for x in fields[4].split(":"))
                if port in (lport, rport):
                    busy += tx + rx
        if busy == 0:
            return True
        time.sleep(0.05)
    return False


def run_uploads(binary):
    proc, port = start_server(binary, ["--memory-budget", str(256 << 20)])
    part = b"{" + b" " * (600 * 1024 - 1)
    socks = []
    for i in range(600):
        try:
            s = connect(port, f"127.0.2.{1 + i % 3}")
            s.sendall(b"POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      b"Content-Length: %d\r\n\r\n" % (1 << 20) + part)
            socks.append(s)
        except OSError:
            pass
    read_all = queues_empty(port)
    m = metrics(port)
    results = [victim(port, SMALL) for _ in range(TRIES)]
    for s in socks:
        s.close()
    proc.kill()
    proc.wait()
    share = m.get("mecanum_upload_share_used_bytes")
    summary("uploads", results, f"{len(socks)} uploads sent, all read: {read_all}; budget used "
            f"{m.get('mecanum_budget_used_bytes', -1) >> 20} MiB, bodies' share "
            f"{'n/a' if share is None else share >> 20} MiB")


HEAVY = (b'{"models":["exact","approximate","approximate_nonholonomic"],"t_end":90,"samples":3,'
         b'"torques":{"type":"sine","amplitude":[0.1,0.1,0.1,0.1],"frequency":[1000,1000,1000,1000]}}')


def run_neighbour(binary):
    proc, port = start_server(binary, ["--workers", "2"])
    heavy = []
    for _ in range(4):
        s = connect(port, "127.0.3.1")
        s.sendall(b"POST /api/v1/compare HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  b"Content-Length: %d\r\n\r\n" % len(HEAVY) + HEAVY)
        heavy.append(s)
    until = time.monotonic() + 10
    while metrics(port).get("mecanum_workers_busy", 0) < 2 and time.monotonic() < until:
        time.sleep(0.02)
    results = []
    for _ in range(TRIES):
        t0 = time.monotonic()
        try:
            s = connect(port, "127.0.3.2", 60)
            s.sendall(b"POST /api/v1/simulate HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
                      b"Content-Type: application/json\r\nContent-Length: %d\r\n\r\n" % len(SMALL) + SMALL)
            data = b""
            while chunk := s.recv(1 << 16):
                data += chunk
            s.close()
            results.append((int(data.split()[1]) if data.startswith(b"HTTP/1.") else 0, time.monotonic() - t0))
        except OSError:
            results.append((0, time.monotonic() - t0))
    m = metrics(port)
    for s in heavy:
        s.close()
    proc.kill()
    proc.wait()
    summary("neighbour", results, f"preemptions {m.get('mecanum_pool_preemptions_total', 'n/a')}")


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    print(f"# {os.cpu_count()} cores; load {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}", flush=True)
    for binary in sys.argv[1:]:
        print(binary, flush=True)
        run_trickle(binary)
        run_uploads(binary)
        run_neighbour(binary)
    print(f"# load after {os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    main()
