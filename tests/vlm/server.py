"""A scriptable loopback server that speaks OpenAI Chat Completions and Anthropic Messages.

Each request is logged (arrival time, path, headers, JSON body). Scripted responses are served
first, in order; then every request gets a well-formed reply in the format of its path.
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass
class Scripted:
    status: int = 200
    body: Any = None  # dict -> JSON; str/bytes -> sent as is; None -> the default reply
    headers: dict[str, str] = field(default_factory=dict)
    delay: float = 0.0


@dataclass
class Arrival:
    time: float
    path: str
    headers: dict[str, str]
    body: Any


class LoopbackServer:
    """``with LoopbackServer() as server: server.url``; script with ``server.script(...)``."""

    def __init__(
        self,
        latency: float = 0.0,
        reply_text: str = '{"answer": "pencil", "confidence": 0.9, "reasoning": "ok"}',
        responder: Callable[[Any], str] | None = None,
    ) -> None:
        self.latency = latency
        self.reply_text = reply_text
        self.responder = responder
        self.queue: deque[Scripted] = deque()
        self.arrivals: list[Arrival] = []
        self.lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args: object) -> None:  # quiet
                pass

            def do_POST(self) -> None:
                length = int(self.headers.get("content-length", 0))
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except json.JSONDecodeError:
                    body = raw.decode(errors="replace")
                with server.lock:
                    server.arrivals.append(Arrival(time.time(), self.path, dict(self.headers), body))
                    scripted = server.queue.popleft() if server.queue else Scripted()
                time.sleep(scripted.delay or server.latency)
                payload = scripted.body if scripted.body is not None else server.default_reply(self.path, body)
                data = (
                    payload
                    if isinstance(payload, bytes)
                    else (payload.encode() if isinstance(payload, str) else json.dumps(payload).encode())
                )
                try:
                    self.send_response(scripted.status)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(data)))
                    for k, v in scripted.headers.items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):  # the client gave up (timeout)
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def default_reply(self, path: str, body: Any = None) -> dict[str, Any]:
        text = self.responder(body) if self.responder is not None else self.reply_text
        if path.endswith("/messages"):
            return {
                "type": "message",
                "content": [{"type": "text", "text": text}],
                "usage": {"input_tokens": 120, "output_tokens": 30},
            }
        return {
            "choices": [{"message": {"role": "assistant", "content": text}}],
            "usage": {"prompt_tokens": 120, "completion_tokens": 30},
        }

    def script(self, *responses: Scripted) -> None:
        with self.lock:
            self.queue.extend(responses)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def __enter__(self) -> LoopbackServer:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
