"""Secrets out of the server's logs: the bearer token, wherever a log line would carry it.

A WebSocket client may put the token in its URL (``?token=``: browsers cannot set headers on a WebSocket),
so uvicorn's access lines, the handshake headers ``websockets`` logs at debug level and an exception's text
can all hold it. Each record is cleaned as it is made (``logging.setLogRecordFactory``), which covers every
logger and every handler, uvicorn's included, even those configured after the app is built.
"""

from __future__ import annotations

import logging
import re
import threading
from collections.abc import Mapping
from urllib.parse import quote

REDACTED = "[redacted]"
SUBPROTOCOL = "handretarget.bearer"
"""The WebSocket subprotocol a client offers before its token (``[SUBPROTOCOL, token]``); only it is echoed."""

_PATTERNS = (
    re.compile(r"([?&;]token=)[^&;\s\"'#]*", re.IGNORECASE),  # ?token=… in a logged path or URL
    re.compile(r"(\bbearer\s+)(?!<token>)[^\s,\"']+", re.IGNORECASE),  # an Authorization header
    re.compile(rf"({re.escape(SUBPROTOCOL)}\s*,\s*)[^\s,\"']+", re.IGNORECASE),  # Sec-WebSocket-Protocol
)
_secrets: set[str] = set()  # the configured tokens, found wherever they stand
_lock = threading.Lock()
_installed = False


def redact(text: str) -> str:
    """``text`` without any token value: ``?token=`` values, bearer credentials and the known secrets."""
    for pattern in _PATTERNS:
        text = pattern.sub(rf"\g<1>{REDACTED}", text)
    for secret in _secrets:
        text = text.replace(secret, REDACTED)
    return text


def install(secret: str | None = None) -> None:
    """Clean every log record of this process from now on, ``secret`` included; calling again adds a secret."""
    global _installed
    with _lock:
        if secret:
            _secrets.update({secret, quote(secret, safe="")})
        if _installed:
            return
        make_record = logging.getLogRecordFactory()

        def factory(*args, **kwargs) -> logging.LogRecord:
            return _clean(make_record(*args, **kwargs))

        logging.setLogRecordFactory(factory)
        _installed = True


def _clean(record: logging.LogRecord) -> logging.LogRecord:
    record.msg = _value(record.msg)
    if isinstance(record.args, tuple):
        record.args = tuple(_value(a) for a in record.args)
    elif isinstance(record.args, Mapping):
        record.args = {k: _value(v) for k, v in record.args.items()}
    if record.exc_info and record.exc_info[1] is not None and not record.exc_text:
        text = logging.Formatter().formatException(record.exc_info)
        if _dirty(text):
            record.exc_text = redact(text)  # formatters use exc_text when it is set
    if record.stack_info:
        record.stack_info = redact(record.stack_info)
    return record


def _dirty(text: str) -> bool:
    return redact(text) != text


def _value(value):
    """``value``, or its cleaned text when its text holds a secret (so ``%s``, ``%r`` and ``%d`` still format)."""
    if value is None or isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, str):
        return redact(value)
    try:
        texts = (str(value), repr(value))
    except Exception:  # an object that cannot say what it is holds nothing we could redact
        return value
    return redact(texts[0]) if any(_dirty(t) for t in texts) else value
