"""What the client's tests share: a real mecanum-server on a free port, a
raw HTTP client that shares no code with the package (the reference the
client's results are checked against), and a tiny fake server for the
replies a real one gives only under load (503 + Retry-After, 429, 502 HTML)."""
import gzip
import http.server
import json
import os
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


class RealServer:
    """mecanum-server (MECANUM_SERVER) with --port 0: the port it bound is
    read from --port-file once it listens; ready when /healthz answers."""

    def __init__(self, *args):
        binary = os.environ.get("MECANUM_SERVER") or os.path.join(ROOT, "build", "server", "mecanum-server")
        self.dir = tempfile.TemporaryDirectory(prefix="pyclient-")
        port_file = os.path.join(self.dir.name, "port")
        self.log = open(os.path.join(self.dir.name, "server.log"), "w+")
        self.proc = subprocess.Popen(
            [binary, "--port", "0", "--bind", "127.0.0.1", "--port-file", port_file, "--quiet",
             "--static", os.path.join(ROOT, "static"), "--presets", os.path.join(ROOT, "presets"), *args],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30
        while True:  # the port file appears once the server listens
            if self.proc.poll() is not None:
                self.log.seek(0)
                raise RuntimeError(f"mecanum-server exited {self.proc.returncode}: {self.log.read()}")
            if time.monotonic() > deadline:
                raise RuntimeError("mecanum-server did not start within 30 s")
            try:
                with open(port_file) as f:
                    port = int(f.read().strip() or "0")
            except (OSError, ValueError):
                port = 0
            if port:
                self.url = f"http://127.0.0.1:{port}"
                if raw("GET", self.url + "/healthz")[0] == 200:
                    return
            time.sleep(0.02)

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)
        self.log.close()
        self.dir.cleanup()


def raw(method, url, body=None, headers=None):
    """(status, headers, parsed JSON or None): plain urllib, no client code."""
    data = json.dumps(body).encode() if body is not None else None
    hdrs = {"Content-Type": "application/json"} if body is not None else {}
    hdrs.update(headers or {})
    req = urllib.request.Request(url, data=data, headers=hdrs, method=method)
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            status, h, text = r.status, r.headers, r.read()
    except urllib.error.HTTPError as e:
        status, h, text = e.code, e.headers, e.read()
    except (urllib.error.URLError, ConnectionError):
        return 0, {}, None
    return status, h, json.loads(text) if text else None


class FakeServer:
    """Answers from a script of (status, headers, body bytes) replies, one
    per request (None: forward that one); when the script is used up,
    forwards every request to ``upstream``.
    ``seen`` records (method, path, headers) of every request."""

    def __init__(self, script, upstream=None):
        self.script, self.upstream, self.seen = list(script), upstream, []
        fake = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def _any(self):
                n = int(self.headers.get("Content-Length") or 0)
                body = self.rfile.read(n) if n else None
                fake.seen.append((self.command, self.path, dict(self.headers)))
                step = fake.script.pop(0) if fake.script else None
                if step is None:
                    step = fake._forward(self.command, self.path, body, self.headers)
                status, headers, out = step
                self.send_response(status)
                for k, v in headers.items():
                    self.send_header(k, v)
                self.send_header("Content-Length", str(len(out)))
                self.end_headers()
                self.wfile.write(out)

            do_GET = do_POST = do_DELETE = _any

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def _forward(self, method, path, body, headers):
        keep = {k: v for k, v in headers.items() if k.lower() in ("content-type", "accept", "prefer")}
        req = urllib.request.Request(self.upstream + path, data=body, headers=keep, method=method)
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                keep = {k: r.headers[k] for k in ("Content-Type", "Location", "Retry-After") if r.headers.get(k)}
                return r.status, keep, r.read()
        except urllib.error.HTTPError as e:
            return e.code, {"Content-Type": e.headers.get("Content-Type", "")}, e.read()

    def stop(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def json_error(status, code, message, retry_after=None, field=None):
    headers = {"Content-Type": "application/json"}
    if retry_after is not None:
        headers["Retry-After"] = str(retry_after)
    err = {"code": code, "message": message}
    if field:
        err["field"] = field
    return status, headers, json.dumps({"error": err}).encode()


def gzipped_json(obj):
    return 200, {"Content-Type": "application/json", "Content-Encoding": "gzip"}, gzip.compress(json.dumps(obj).encode())
