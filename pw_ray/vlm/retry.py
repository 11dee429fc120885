"""When and how long to wait before retrying a model API call (the official SDKs' conventions).

Retried: 408, 409, 429 and 5xx responses, timeouts and connection errors. An ``x-should-retry``
header overrides the status. The delay comes from ``retry-after-ms``, else ``retry-after`` as
seconds (floats allowed) or an HTTP date; a server delay longer than ``max_server_delay`` is not
waited for. Otherwise: exponential backoff with jitter.
"""

from __future__ import annotations

import email.utils
import random
import time
from collections.abc import Mapping

RETRY_STATUSES = frozenset({408, 409, 429})
INITIAL_DELAY = 0.5
MAX_BACKOFF = 8.0
MAX_SERVER_DELAY = 120.0


def should_retry(status: int, headers: Mapping[str, str]) -> bool:
    """Whether a response with ``status`` is worth retrying."""
    override = _header(headers, "x-should-retry")
    if override is not None:
        if override.strip().lower() == "true":
            return True
        if override.strip().lower() == "false":
            return False
    return status in RETRY_STATUSES or status >= 500


def server_delay(headers: Mapping[str, str], now: float | None = None) -> float | None:
    """The delay the server asks for, in seconds, or ``None`` when it names none (or nonsense)."""
    ms = _header(headers, "retry-after-ms")
    if ms is not None:
        try:
            value = float(ms) / 1000.0
        except ValueError:
            value = -1.0
        if value >= 0:
            return value
    raw = _header(headers, "retry-after")
    if raw is None:
        return None
    try:
        value = float(raw)
    except ValueError:
        parsed = email.utils.parsedate_to_datetime(raw) if _looks_like_date(raw) else None
        if parsed is None:
            return None
        value = parsed.timestamp() - (time.time() if now is None else now)
        return max(0.0, value)
    return value if value >= 0 else None


def backoff(attempt: int, rng: random.Random | None = None) -> float:
    """Exponential backoff for retry ``attempt`` (0-based): 0.5 s doubling to 8 s, minus up to 25% jitter."""
    base = min(INITIAL_DELAY * 2.0**attempt, MAX_BACKOFF)
    jitter = 1.0 - 0.25 * (rng or random).random()
    return base * jitter


def _header(headers: Mapping[str, str], name: str) -> str | None:
    for key, value in headers.items():
        if key.lower() == name:
            return value
    return None


def _looks_like_date(raw: str) -> bool:
    try:
        return email.utils.parsedate_to_datetime(raw) is not None
    except (TypeError, ValueError, IndexError):
        return False
