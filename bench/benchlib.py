"""benchlib.py - what the Python benches share: starting a server on a free
port, reading /metrics, /proc figures and sockets from a chosen source
address (127.0.0.x stands for another client)."""

import os
import re
import socket
import subprocess
import tempfile
import time
import urllib.request


def start_server(binary, flags, static_dir=None):
    """Starts `binary` on a port of its own choosing; returns (process, port)."""
    port_file = tempfile.mktemp(prefix="mecanum-port-")
    extra = ["--static", static_dir] if static_dir else []
    proc = subprocess.Popen([binary, "--port", "0", "--port-file", port_file, "--quiet"] + extra + flags,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(400):
        if os.path.exists(port_file) and open(port_file).read().strip():
            port = int(open(port_file).read())
            os.unlink(port_file)
            return proc, port
        time.sleep(0.05)
    proc.kill()
    raise SystemExit("server did not start")


def _number(text):
    return int(text) if re.fullmatch(r"-?\d+", text) else float(text)


def metrics(port):
    """Every mecanum_* sample of /metrics, labels included in the name; {} if it cannot be read."""
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=10) as r:
            text = r.read().decode()
    except OSError:
        return {}
    return {m.group(1): _number(m.group(2)) for m in
            re.finditer(r"^(mecanum_\w+(?:\{[^}]*\})?) (\S+)$", text, re.M)}


def metric(port, name):
    """One sample of /metrics, -1 when it is missing or cannot be read."""
    return metrics(port).get(name, -1)


def status_kb(pid, key):
    """A /proc/PID/status figure in kB (VmRSS, VmHWM, ...), -1 when missing."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return -1


def connect(port, source, timeout=5, rcvbuf=None):
    """A socket to the server from `source` (an address of 127.0.0.0/8)."""
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(timeout)
    s.bind((source, 0))
    s.connect(("127.0.0.1", port))
    return s
