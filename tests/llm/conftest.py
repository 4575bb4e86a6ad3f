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
    * ``("drop",)`` - close the connection without an answer;
    * ``("echo", status)`` - that status with the request's headers in the
      body (a server echoing ``Authorization``);
    * ``("headers", status, {name: value})`` - an error with extra headers
      (e.g. ``Retry-After``);
    * ``("trickle", where, interval)`` - one byte every ``interval`` seconds,
      in the ``"headers"`` or the ``"body"``, until the client hangs up;
    * ``("big", nbytes)`` - a 200 answer whose one choice has ``nbytes``
      characters, written in chunks.

    ``GET /v1/models`` lists ``models`` (``None``: 404).  ``requests``
    holds (path, headers, parsed JSON body) of every request.
    """

    def __init__(self) -> None:
        self.script: list[tuple] = [("ok", ["['s(', 'localise', ')']"])]
        self.requests: list[tuple[str, dict, object]] = []
        self.models: list[str] | None = ["fake-model", "other-model"]
        self._lock = threading.Lock()
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args) -> None:  # keep test output clean
                pass

            def do_GET(self) -> None:  # noqa: N802 - http.server API
                if self.path.rstrip("/") != "/v1/models" or fake.models is None:
                    self._send(404, b'{"error": {"message": "not found"}}')
                    return
                data = {"object": "list", "data": [{"id": m, "object": "model"} for m in fake.models]}
                self._send(200, json.dumps(data).encode())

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
                elif kind == "echo":
                    echoed = "\n".join(f"{k}: {v}" for k, v in self.headers.items())
                    err = {"error": {"message": f"bad request; you sent:\n{echoed}", "type": "echo"}}
                    self._send(step[1], json.dumps(err).encode())
                elif kind == "headers":
                    payload = json.dumps({"error": {"message": "slow down", "type": "scripted"}}).encode()
                    self.send_response(step[1])
                    for k, v in {"content-type": "application/json", "content-length": str(len(payload)),
                                 **step[2]}.items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(payload)
                elif kind == "trickle":
                    self._trickle(step[1], step[2])
                elif kind == "big":
                    self._big(step[1])
                else:  # pragma: no cover
                    raise AssertionError(kind)

            def _trickle(self, where: str, interval: float) -> None:
                self.close_connection = True
                if where == "body":
                    self.send_response(200)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", "100000")
                    self.end_headers()
                    self.wfile.flush()
                data = b"HTTP/1.1 200 OK\r\nx-slow: " if where == "headers" else b'{"choices": [' + b" " * 99000
                for i in range(len(data)):
                    self.wfile.write(data[i:i + 1])
                    self.wfile.flush()
                    time.sleep(interval)

            def _big(self, nbytes: int) -> None:
                head = b'{"id": "x", "object": "chat.completion", "created": 0, "model": "m", "choices": [' \
                       b'{"index": 0, "finish_reason": "stop", "message": {"role": "assistant", "content": "'
                tail = b'"}}]}'
                self.send_response(200)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(head) + nbytes + len(tail)))
                self.end_headers()
                self.wfile.write(head)
                chunk = b"x" * 65536
                left = nbytes
                while left > 0:
                    self.wfile.write(chunk[:left])
                    left -= len(chunk)
                self.wfile.write(tail)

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
