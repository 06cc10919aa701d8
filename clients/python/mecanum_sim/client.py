"""The client: one object per server, one method per API call."""
import json
import random
import time
import urllib.parse

from . import transport
from .errors import JobFailed, MecanumError, RetryBudgetExceeded
from .progress import progress_for
from .results import Comparison, Run, SweepResult

_RETRY_STATUSES = (429, 503)


def _body(request, fields):
    body = dict(request or {})
    body.update(fields)
    return json.dumps(body, allow_nan=False).encode("utf-8")


class Client:
    """A mecanum-server at ``url`` (e.g. ``"http://localhost:8080"``).

    timeout: seconds one HTTP exchange may take (connect, and each wait
        for bytes of the reply); a simulation must finish within it.
    max_wait: seconds, in all, one call may spend waiting out refusals
        (503 busy/too_many_sweeps/queue_unavailable, 429): each wait is the
        server's Retry-After (1, 2, 4... s without one); a refusal whose
        Retry-After would pass this budget raises RetryBudgetExceeded at once.

    A Client holds no connection or state besides these settings: one may
    be shared by threads.
    """

    def __init__(self, url="http://localhost:8080", timeout=120.0, max_wait=60.0, sleep=time.sleep):
        self.url = url.rstrip("/")
        self.timeout = timeout
        self.max_wait = max_wait
        self._sleep = sleep

    def __repr__(self):
        return f"Client({self.url!r})"

    # --- the calls ---------------------------------------------------------

    def simulate(self, request=None, **fields):
        """POST /api/v1/simulate: one model.  ``request`` is the API's JSON
        request as a dict; keyword arguments add or replace its fields
        (``client.simulate(torques={...}, t_end=4)``).  Returns a Run."""
        return Run(self._call("POST", "/api/v1/simulate", _body(request, fields)).json())

    def compare(self, request=None, **fields):
        """POST /api/v1/compare: two or three models side by side and their
        divergence.  Returns a Comparison."""
        return Comparison(self._call("POST", "/api/v1/compare", _body(request, fields)).json())

    def sweep(self, request=None, job=None, wait=True, progress=True, poll=0.25, timeout=None, **fields):
        """POST /api/v1/sweep: a divergence map.

        job: True sends ``Prefer: respond-async`` (a job even when small);
        None lets the server choose (large sweeps become jobs).  A job is
        waited for with a progress display (``progress``: True, False or a
        callable given each status dict) and its result returned; with
        wait=False the Job itself is returned.  timeout (s) bounds the
        wait: TimeoutError, and the job goes on.  Interrupting the wait
        (Ctrl-C, a notebook's stop button) cancels the job on the server.
        Returns a SweepResult (or a Job)."""
        headers = {"Prefer": "respond-async"} if job else {}
        reply = self._call("POST", "/api/v1/sweep", _body(request, fields), headers, ok=(200, 202))
        if reply.status == 200:
            return SweepResult(reply.json())
        j = Job(self, reply.json()["id"], reply.header("Location"))
        return j.wait(progress=progress, poll=poll, timeout=timeout) if wait else j

    def job(self, job_id):
        """A sweep job by id (e.g. one submitted with wait=False earlier)."""
        return Job(self, job_id)

    def presets(self):
        """GET /api/v1/presets: the server's ready scenarios (list of dicts
        with id, title, description, request, claims)."""
        return self._call("GET", "/api/v1/presets").json()["presets"]

    def preset(self, preset_id):
        """One preset by id (``"figure4"``); its ``request`` is a compare request."""
        for p in self.presets():
            if p["id"] == preset_id:
                return p
        raise KeyError(f"no preset {preset_id!r} on {self.url}")

    def models(self):
        """GET /api/v1/models: the models' names, descriptions and equation numbers."""
        return self._call("GET", "/api/v1/models").json()

    def limits(self):
        """GET /api/v1/limits: this server's request, solver and sweep limits."""
        return self._call("GET", "/api/v1/limits").json()

    def queue(self):
        """GET /api/v1/queue: requests waiting and running, and the expected wait."""
        return self._call("GET", "/api/v1/queue").json()

    # --- one call, with the waits for a busy server -----------------------

    def _call(self, method, path, body=None, headers=None, ok=(200,)):
        hdrs = dict(headers or {})
        if body is not None:
            hdrs["Content-Type"] = "application/json"
        waited, attempt = 0.0, 0
        while True:  # ends: every refusal adds at least 0.1 s to waited, bounded by max_wait
            attempt += 1
            reply = transport.send(method, self.url + path, body, hdrs, self.timeout)
            if reply.status in ok:
                return reply
            if reply.status not in _RETRY_STATUSES:
                raise transport.error_of(reply)
            err = transport.error_of(reply, RetryBudgetExceeded)
            wait = err.retry_after if err.retry_after is not None else min(2.0 ** (attempt - 1), 16.0)
            wait = max(wait, 0.1)  # "Retry-After: 0" must not make a busy loop
            left = self.max_wait - waited
            if wait > left:
                raise err
            # a little later than asked, so that clients refused together do not return together
            wait = min(wait * (1 + 0.1 * random.random()), left)
            self._sleep(wait)
            waited += wait


class Job:
    """A sweep job on the server (``POST /api/v1/sweep`` answered 202)."""

    def __init__(self, client, job_id, location=None):
        self.client = client
        self.id = job_id
        self.location = location or f"/api/v1/jobs/{urllib.parse.quote(job_id)}"

    def __repr__(self):
        return f"<Job {self.id}>"

    def status(self):
        """GET /api/v1/jobs/{id}: status, progress, points, points_done, elapsed_s, ..."""
        return self.client._call("GET", self.location).json()

    def result(self):
        """GET /api/v1/jobs/{id}/result (raises ApiError 409 not_finished while it runs)."""
        return SweepResult(self.client._call("GET", self.location + "/result").json())

    def cancel(self):
        """DELETE /api/v1/jobs/{id}: stops a running job, forgets a finished one."""
        self.client._call("DELETE", self.location, ok=(200, 204))

    def wait(self, progress=True, poll=0.25, timeout=None):
        """Polls until the job ends (every ``poll`` s, growing to 2 s),
        showing progress; returns its SweepResult.  Raises JobFailed for a
        failed job (its error names the field or point) or a cancelled one,
        and TimeoutError after ``timeout`` s (the job keeps running)."""
        bar = progress_for(progress)
        start = time.monotonic()
        try:
            while True:
                info = self.status()
                bar.update(info)
                if info["status"] == "done":
                    return self.result()
                if info["status"] in ("failed", "cancelled"):
                    raise self._failure(info)
                if timeout is not None and time.monotonic() - start > timeout:
                    raise TimeoutError(f"job {self.id} still {info['status']} after {timeout} s")
                self.client._sleep(poll)
                poll = min(poll * 1.5, 2.0)
        except KeyboardInterrupt:
            try:
                self.cancel()
            except MecanumError:  # the interrupt is what the caller must see
                pass
            raise
        finally:
            bar.close()

    def _failure(self, info):
        e = info.get("error") or {}
        if info["status"] == "cancelled":
            return JobFailed(409, "cancelled", f"job {self.id} was cancelled", None, None, info)
        return JobFailed(422, e.get("code", "failed"), e.get("message", f"job {self.id} failed"),
                         e.get("field"), None, info)
