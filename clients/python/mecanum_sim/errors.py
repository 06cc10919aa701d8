"""Exceptions of the client: the server's JSON errors, and failures to get one."""


class MecanumError(Exception):
    """Base of every exception this package raises."""


class ApiError(MecanumError):
    """The server refused or failed a request: its JSON error
    ``{"error": {"code", "message", "field"}}`` with the HTTP status.

    ``field`` names the offending field of the request (``"robot.m0"``,
    ``"torques.values[2]"``, ``"parameters[0]"``), or is None when the
    error is not about one field (a busy server, a missing job).
    ``retry_after`` is the server's Retry-After in seconds, when it sent one.
    """

    def __init__(self, status, code, message, field=None, retry_after=None, body=None):
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.retry_after = retry_after
        self.body = body
        where = f" (field {field})" if field else ""
        super().__init__(f"HTTP {status} {code}{where}: {message}")


class RetryBudgetExceeded(ApiError):
    """The server kept answering 503/429 and waiting longer would pass the
    client's ``max_wait``; carries the last refusal's status, code and message."""


class JobFailed(ApiError):
    """A sweep job ended ``failed`` (the job's own error, naming the field or
    the point) or ``cancelled``."""


class RequestTimeout(MecanumError, TimeoutError):
    """No complete reply within the client's ``timeout`` seconds."""


class TransportError(MecanumError, ConnectionError):
    """The server could not be reached, or its reply was not HTTP/JSON."""
