"""The one exception the client raises for anything the server (or the client's own check of a
desc against the server's schema) refuses."""
from __future__ import annotations

import json


class BodhiError(Exception):
    """The server's error shape, `{"error": {"code", "message", "field"}}`, as an exception.

    code         the server's stable code: "invalid_field", "unknown_scene", "unauthorized",
                 "too_large", "too_many_sessions", ... (protocol/PROTOCOL.md, "Errors")
    message      what was wrong, in the server's words
    field        the JSON path of the offending field ("camera.fov_deg"); "" for the whole request
    status       the HTTP status; None when the request never left this process (a desc the
                 schema refuses, a server that cannot be reached) or for a WebSocket error message
    retry_after  seconds from the Retry-After header (429, 503), else None
    seq          on a session, the `seq` of the message the server refused, else None
    """

    def __init__(self, code, message, field="", status=None, retry_after=None, seq=None,
                 headers=None):
        self.code = code
        self.message = message
        self.field = field or ""
        self.status = status
        self.retry_after = retry_after
        self.seq = seq
        self.headers = dict(headers or {})
        where = f" ({self.field})" if self.field else ""
        http = f"HTTP {status} " if status is not None else ""
        super().__init__(f"{http}{code}{where}: {message}")

    @classmethod
    def from_response(cls, status, headers, body):
        """An error answer (status >= 400). Bodies that are not the server's JSON shape (a proxy's
        HTML page, say) keep their status and the start of their text."""
        headers = {k.lower(): v for k, v in headers.items()}
        retry = headers.get("retry-after")
        try:
            retry = float(retry) if retry is not None else None
        except ValueError:
            retry = None
        try:
            err = json.loads(body)["error"]
            return cls(err.get("code", "unknown"), err.get("message", ""), err.get("field", ""),
                       status, retry, headers=headers)
        except (ValueError, KeyError, TypeError):
            text = body[:200].decode("utf-8", "replace") if isinstance(body, bytes) else str(body)
            return cls(f"http_{status}", text.strip(), "", status, retry, headers=headers)

    @classmethod
    def from_message(cls, msg):
        """A WebSocket `{"type": "error", "error": {...}, "seq"?: n}` text message."""
        err = msg.get("error", {})
        return cls(err.get("code", "unknown"), err.get("message", ""), err.get("field", ""),
                   seq=msg.get("seq"))
