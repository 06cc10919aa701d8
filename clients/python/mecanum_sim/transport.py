"""One HTTP exchange over urllib: JSON in, JSON (or bytes) out, gzip
understood, every status returned to the caller rather than raised."""
import email.utils
import gzip
import http.client
import json
import socket
import time
import urllib.error
import urllib.request

from .errors import ApiError, RequestTimeout, TransportError


class Reply:
    """status, headers (case-insensitive lookup via .header()) and the body bytes."""

    def __init__(self, status, headers, body):
        self.status = status
        self._headers = headers
        self.body = body

    def header(self, name):
        return self._headers.get(name)

    def json(self):
        try:
            return json.loads(self.body.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as e:
            raise TransportError(f"HTTP {self.status}: the reply is not JSON: {self.body[:200]!r}") from e


def send(method, url, body=None, headers=None, timeout=60.0):
    """Sends one request and returns a Reply, whatever its status.

    body: bytes or None.  Raises RequestTimeout when the server does not
    answer within timeout seconds (connecting, or between bytes of the
    reply), TransportError when it cannot be reached."""
    hdrs = {"Accept": "application/json", "Accept-Encoding": "gzip", "User-Agent": "mecanum-sim-python"}
    hdrs.update(headers or {})
    req = urllib.request.Request(url, data=body, headers=hdrs, method=method)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return _reply(r.status, r.headers, r.read())
    except urllib.error.HTTPError as e:  # a 4xx/5xx reply is an answer, not a failure
        with e:
            return _reply(e.code, e.headers, e.read())
    except (socket.timeout, TimeoutError) as e:
        raise RequestTimeout(f"{method} {url}: no reply within {timeout} s") from e
    except urllib.error.URLError as e:
        if isinstance(e.reason, (socket.timeout, TimeoutError)):
            raise RequestTimeout(f"{method} {url}: no reply within {timeout} s") from e
        raise TransportError(f"{method} {url}: {e.reason}") from e
    except (ConnectionError, OSError, http.client.HTTPException) as e:  # reset, cut short
        raise TransportError(f"{method} {url}: {e!r}") from e


def _reply(status, headers, data):
    if (headers.get("Content-Encoding") or "").lower() == "gzip":
        data = gzip.decompress(data)
    return Reply(status, headers, data)


def retry_after_seconds(value, now=None):
    """Retry-After as seconds (delay-seconds or an HTTP date), None if absent or unreadable."""
    if value is None:
        return None
    value = value.strip()
    if value.isdigit():
        return float(value)
    try:
        when = email.utils.parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    if when is None:
        return None
    now = time.time() if now is None else now
    return max(0.0, when.timestamp() - now)


def error_of(reply, cls=ApiError):
    """The server's JSON error as an exception; a reply of another form (a
    proxy's HTML page) becomes code 'http_<status>' with its first bytes."""
    ra = retry_after_seconds(reply.header("Retry-After"))
    try:
        e = json.loads(reply.body.decode("utf-8"))["error"]
        return cls(reply.status, e.get("code"), e.get("message"), e.get("field"), ra, reply.body)
    except (UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError):
        text = reply.body[:200].decode("utf-8", "replace").strip()
        return cls(reply.status, f"http_{reply.status}", text or "(empty body)", None, ra, reply.body)
