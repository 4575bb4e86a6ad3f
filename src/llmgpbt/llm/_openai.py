"""The ``openai`` provider: chat completions through the official SDK, any OpenAI-compatible server.

Guarantees of every request:

* the API key never leaves the SDK client: every error, log line and answer
  passes through :func:`redact` (a server echoing ``Authorization: Bearer
  <key>`` in an error body shows ``[REDACTED]``);
* each attempt has a wall-clock deadline of ``timeout`` seconds, enforced
  around the whole call (a watchdog), so a server trickling one byte a
  second cannot keep it alive; the SDK's own timeout only bounds each read;
* the answer body is read in chunks and refused past
  :func:`response_limit` bytes (bounded memory, nothing cached);
* 429 / 5xx / timeouts / connection errors are retried by the
  :class:`RetryPolicy`, honouring ``Retry-After`` (seconds or HTTP date,
  capped).
"""

from __future__ import annotations

import json
import logging
import math
import os
import threading
import time
from typing import Any, Callable

from .._errors import ConfigError, DeadlineExceeded, ProviderError
from ._extract import MAX_ANSWER_CHARS
from ._request import GenerationRequest, redact
from ._retry import RetryPolicy, parse_retry_after

__all__ = ["OpenAIProvider", "DEFAULT_OPENAI_MODEL", "response_limit", "check_timeout"]

log = logging.getLogger("llmgpbt.llm")

DEFAULT_OPENAI_MODEL = "gpt-4o"
# JSON escapes make a character at most 6 bytes (\uXXXX); the rest of a body is small
_BYTES_PER_CHAR = 6
_BODY_OVERHEAD = 64 * 1024


def response_limit(n: int) -> int:
    """Largest answer body read for ``n`` choices: each answer at most :data:`MAX_ANSWER_CHARS` characters."""
    return n * MAX_ANSWER_CHARS * _BYTES_PER_CHAR + _BODY_OVERHEAD


def check_timeout(timeout: Any) -> float:
    """``timeout`` as a float, or :class:`ConfigError` unless it is a finite number of seconds > 0."""
    try:
        value = float(timeout)
    except (TypeError, ValueError):
        raise ConfigError(f"the timeout must be a number of seconds, not {timeout!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"the timeout must be a finite number of seconds > 0, not {timeout!r}")
    return value


class _Retryable(Exception):
    """An attempt failed in a way worth another try; ``retry_after`` from the server if it said."""

    def __init__(self, what: str, retry_after: float | None = None) -> None:
        super().__init__(what)
        self.retry_after = retry_after


class OpenAIProvider:
    """Chat completions through the official ``openai`` SDK.

    The key comes from the environment variable ``api_key_env``
    (``OPENAI_API_KEY`` by default) and is only handed to the SDK client: it
    is never logged, never part of a cache key, record or error message.
    With a ``base_url`` (Ollama, vLLM, LM Studio, llama.cpp server) and the
    default variable unset, no key is needed; a variable the user named
    explicitly must be set.  A request's ``grammar`` is sent as the
    llama.cpp ``grammar`` field only when ``send_grammar`` is true.
    ``timeout`` (seconds, finite, > 0) is the wall-clock limit of each attempt.
    """

    name = "openai"

    def __init__(
        self,
        model: str | None = None,
        *,
        base_url: str | None = None,
        api_key_env: str | None = None,
        timeout: float = 60.0,
        retry: RetryPolicy | None = None,
        send_grammar: bool = False,
        client: Any = None,
    ) -> None:
        self.model = model or DEFAULT_OPENAI_MODEL
        self.base_url = base_url
        self.api_key_env = api_key_env or "OPENAI_API_KEY"
        self.timeout = check_timeout(timeout)
        self.retry = retry or RetryPolicy()
        self.send_grammar = send_grammar
        self._secrets: tuple[str, ...] = ()
        self._explicit_env = api_key_env is not None
        self._owns_client = client is None
        self._client = client if client is not None else self._make_client()

    def __repr__(self) -> str:
        return f"OpenAIProvider(model={self.model!r}, base_url={self.base_url!r}, api_key_env={self.api_key_env!r})"

    @property
    def where(self) -> str:
        return self.base_url or "api.openai.com"

    def _make_client(self) -> Any:
        try:
            import openai
        except ImportError as exc:
            raise ProviderError("the openai provider needs the 'openai' package: pip install 'openai>=1.40'") from exc
        key = os.environ.get(self.api_key_env, "").strip()
        if not key:
            if self.base_url is None or self._explicit_env:
                where = "" if self.base_url is None else f" (for {self.base_url})"
                raise ProviderError(
                    f"no API key: the environment variable {self.api_key_env} is not set{where}; "
                    f"export {self.api_key_env}=... or name another variable with --api-key-env"
                    + ("" if self.base_url else "; a local OpenAI-compatible server needs --base-url but no key")
                )
            key = "not-needed"  # OpenAI-compatible servers without authentication
        else:
            self._secrets = (key,)
        return openai.OpenAI(api_key=key, base_url=self.base_url, timeout=self.timeout, max_retries=0)

    def identity(self) -> dict[str, Any]:
        return {"provider": self.name, "model": self.model, "base_url": self.base_url}

    def _redact(self, text: str) -> str:
        return redact(text, self._secrets)

    def generate(self, request: GenerationRequest) -> list[str]:
        try:
            answers = self._generate(request)
        except ProviderError as exc:
            raise type(exc)(self._redact(str(exc))) from None
        return [self._redact(a) for a in answers]

    def _generate(self, request: GenerationRequest) -> list[str]:
        answers: list[str] = []
        call = 0
        while len(answers) < request.n:
            # servers that ignore ``n`` (Ollama, llama.cpp) return one choice: ask again
            seed = None if request.seed is None else request.seed + call
            answers += self._create(request, request.n - len(answers), seed)
            call += 1
            if call > 4 * request.n:
                raise ProviderError(f"the server returned no answers after {call} calls")
        return answers[: request.n]

    def _kwargs(self, request: GenerationRequest, n: int, seed: int | None) -> dict[str, Any]:
        kwargs: dict[str, Any] = {
            "model": self.model,
            "messages": [dict(m) for m in request.messages],
            "temperature": float(request.temperature),
            "top_p": float(request.top_p),
            "max_tokens": request.max_tokens,
        }
        if n > 1:
            kwargs["n"] = n
        if seed is not None:
            kwargs["seed"] = seed
        if request.grammar and self.send_grammar:
            kwargs["extra_body"] = {"grammar": request.grammar}
        return kwargs

    def _create(self, request: GenerationRequest, n: int, seed: int | None) -> list[str]:
        kwargs = self._kwargs(request, n, seed)
        last = ""
        for attempt in range(self.retry.attempts):
            if request.deadline is not None and time.monotonic() >= request.deadline:
                raise DeadlineExceeded(f"the LLM time limit passed before {self.where} answered")
            try:
                return self._attempt(kwargs, n, request.deadline)
            except _Retryable as exc:
                last = str(exc)
                retry_after = exc.retry_after
            if attempt + 1 < self.retry.attempts:
                wait = self.retry.delay(attempt, retry_after)
                if request.deadline is not None and time.monotonic() + wait >= request.deadline:
                    raise DeadlineExceeded(f"the LLM time limit passes before a retry of {self.where} ({last})")
                log.warning("openai provider: %s from %s; retry %d/%d in %.2f s",
                            self._redact(last), self.where, attempt + 1, self.retry.attempts - 1, wait)
                self.retry.sleep(wait)
        raise ProviderError(f"{self.where} failed {self.retry.attempts} time(s); last error: {last}")

    def _attempt(self, kwargs: dict[str, Any], n: int, caller_deadline: float | None) -> list[str]:
        """One try within the wall-clock deadline; errors sorted into final (ProviderError) and retryable."""
        import openai

        try:
            return self._within_deadline(lambda deadline: self._post(kwargs, n, deadline), caller_deadline)
        except openai.APIStatusError as exc:
            raise self._status_error(exc) from None
        except openai.APITimeoutError:
            raise _Retryable(f"timeout after {self.timeout:g} s") from None
        except openai.APIConnectionError as exc:
            raise _Retryable(
                f"connection error ({type(exc.__cause__).__name__ if exc.__cause__ else 'no answer'})") from None
        except (openai.APIResponseValidationError, ValueError, TypeError, AttributeError, KeyError) as exc:
            raise _Retryable(f"malformed answer ({self._short(exc)})") from None

    def _status_error(self, exc: Any) -> Exception:
        code = exc.status_code
        where = self.where
        if code == 401:
            return ProviderError(f"{where} rejected the API key from ${self.api_key_env} (HTTP 401)")
        if code == 403:
            return ProviderError(f"{where}: permission denied for model {self.model!r} (HTTP 403)")
        if code == 404:
            return ProviderError(f"{where}: not found (HTTP 404) - is the model {self.model!r} right? {self._short(exc)}")
        if code in (408, 409, 429) or code >= 500:
            headers = getattr(getattr(exc, "response", None), "headers", None) or {}
            return _Retryable(f"HTTP {code}", parse_retry_after(headers.get("retry-after")))
        return ProviderError(f"{where} refused the request (HTTP {code}): {self._short(exc)}")

    def _short(self, exc: BaseException, limit: int = 200) -> str:
        # redact before cutting, so that no prefix of the key survives the cut
        text = " ".join(self._redact(str(exc)).split())
        return text if len(text) <= limit else text[: limit - 3] + "..."

    def _within_deadline(self, call: Callable[[float], list[str]], caller_deadline: float | None) -> list[str]:
        """Run ``call(deadline)`` in a worker thread; past the deadline, give up on it and close its connection.

        The deadline is ``timeout`` from now, or the caller's if that is sooner
        (then passing it is :class:`DeadlineExceeded`, not worth a retry).
        """
        deadline = time.monotonic() + self.timeout
        cut_by_caller = caller_deadline is not None and caller_deadline < deadline
        if cut_by_caller:
            deadline = caller_deadline
        box: dict[str, Any] = {}

        def work() -> None:
            try:
                box["value"] = call(deadline)
            except BaseException as exc:  # handed to the caller's thread
                box["error"] = exc

        worker = threading.Thread(target=work, name="llmgpbt-openai-request", daemon=True)
        worker.start()
        worker.join(max(0.0, deadline - time.monotonic()) + 0.05)
        if worker.is_alive():
            self._drop_client()
            if cut_by_caller:
                raise DeadlineExceeded(f"the LLM time limit passed while {self.where} was answering")
            raise _Retryable(f"no complete answer within the deadline of {self.timeout:g} s")
        if "error" in box:
            raise box["error"]
        return box["value"]

    def _drop_client(self) -> None:
        """Close the client of an abandoned attempt (its socket closes, the worker ends); make a new one."""
        if not self._owns_client:
            return
        old = self._client
        self._client = self._make_client()
        try:
            old.close()
        except Exception:  # closing a client in use may complain; it is discarded either way
            pass

    def _post(self, kwargs: dict[str, Any], n: int, deadline: float) -> list[str]:
        limit = response_limit(n)
        body = bytearray()
        with self._client.chat.completions.with_streaming_response.create(**kwargs) as response:
            for chunk in response.iter_bytes():
                body += chunk
                if len(body) > limit:
                    raise ProviderError(f"{self.where}: the answer is larger than {limit} bytes "
                                        f"({n} answer(s) of at most {MAX_ANSWER_CHARS} characters); refused")
                if time.monotonic() > deadline:
                    raise _Retryable(f"no complete answer within {self.timeout:g} s (or the LLM time limit)")
        return _choices(json.loads(bytes(body)))


def _choices(data: Any) -> list[str]:
    choices = data.get("choices") if isinstance(data, dict) else None
    if not isinstance(choices, list) or not choices:
        raise ValueError("no choices in the answer")
    out = []
    for c in choices:
        message = c.get("message") if isinstance(c, dict) else None
        if not isinstance(message, dict):
            raise ValueError("a choice without a message")
        content = message.get("content")
        out.append(content if isinstance(content, str) else "")
    return out
