"""Fixtures of the LLM tests: a fake OpenAI-compatible server on loopback, recorded answers."""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest


class FakeOpenAI:
    """A chat-completions server on 127.0.0.1 that plays a script of behaviours.

    Each POST takes the next behaviour from ``script`` (the last one repeats
    when the script runs out):

    * ``("ok", [answers...])`` - 200 with one choice per answer
      (``n`` from the request caps nothing: the script decides);
    * ``("status", code)`` - an OpenAI-style error body with that status;
    * ``("slow", seconds, [answers...])`` - wait, then answer like ``ok``;
    * ``("raw", status, body_bytes)`` - exactly that body (malformed answers);
    * ``("drop",)`` - close the connection without an answer.

    ``requests`` holds (path, headers, parsed JSON body) of every request.
    """

    def __init__(self) -> None:
        self.script: list[tuple] = [("ok", ["['s(', 'localise', ')']"])]
        self.requests: list[tuple[str, dict, object]] = []
        self._lock = threading.Lock()
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args) -> None:  # keep test output clean
                pass

            def do_POST(self) -> None:  # noqa: N802 - http.server API
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw)
                except ValueError:
                    body = raw
                with fake._lock:
                    fake.requests.append((self.path, {k.lower(): v for k, v in self.headers.items()}, body))
                    step = fake.script.pop(0) if len(fake.script) > 1 else fake.script[0]
                if step[0] == "slow":
                    time.sleep(step[1])
                    step = ("ok", step[2])
                try:
                    self._play(step, body)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (timeout test)

            def _send(self, status: int, payload: bytes, ctype: str = "application/json") -> None:
                self.send_response(status)
                self.send_header("content-type", ctype)
                self.send_header("content-length", str(len(payload)))
                if status == 429:
                    self.send_header("retry-after", "0")
                self.end_headers()
                self.wfile.write(payload)

            def _play(self, step: tuple, body: object) -> None:
                kind = step[0]
                if kind == "ok":
                    model = body.get("model", "m") if isinstance(body, dict) else "m"
                    choices = [
                        {"index": i, "message": {"role": "assistant", "content": a}, "finish_reason": "stop",
                         "logprobs": None}
                        for i, a in enumerate(step[1])
                    ]
                    payload = {"id": "chatcmpl-1", "object": "chat.completion", "created": 0, "model": model,
                               "choices": choices,
                               "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2}}
                    self._send(200, json.dumps(payload).encode())
                elif kind == "status":
                    err = {"error": {"message": f"scripted error {step[1]}", "type": "scripted", "code": None}}
                    self._send(step[1], json.dumps(err).encode())
                elif kind == "raw":
                    self._send(step[1], step[2], "application/json")
                elif kind == "drop":
                    self.close_connection = True
                    self.connection.close()
                else:  # pragma: no cover
                    raise AssertionError(kind)

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
        self.thread.start()

    @property
    def base_url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{host}:{port}/v1"

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture
def fake_openai():
    server = FakeOpenAI()
    try:
        yield server
    finally:
        server.close()


@pytest.fixture
def responses_dir(shared_data: Path) -> Path:
    return shared_data / "llm-responses"
