"""LLM providers behind one small interface, plus caching, recording and a registry.

A provider turns a :class:`GenerationRequest` (chat messages and sampling
parameters) into a list of ``n`` answer texts::

    provider.generate(request) -> list[str]

Built in:

* ``openai`` - the official ``openai`` SDK; any OpenAI-compatible server
  through ``base_url``; retries with exponential backoff and jitter.
* ``local`` (default) - the embedded llama.cpp model of
  :mod:`llmgpbt.llm._local`, imported only when used.
* ``replay`` - answers drawn from a recorded file (the format of the shared
  ``llm-responses/*.json``).

Wrappers: :class:`CachedProvider` (on-disk answers keyed by a hash of the
full request) and :class:`RecordingProvider` (writes a replay file).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import random
import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol, Sequence, runtime_checkable

from .._errors import ConfigError, ProviderError, UnknownNameError

__all__ = [
    "GenerationRequest",
    "Provider",
    "RetryPolicy",
    "OpenAIProvider",
    "LocalLLMProvider",
    "ReplayProvider",
    "Recording",
    "load_recording",
    "CachedProvider",
    "RecordingProvider",
    "request_key",
    "register_provider",
    "make_provider",
    "provider_names",
    "DEFAULT_PROVIDER",
    "DEFAULT_OPENAI_MODEL",
]

log = logging.getLogger("llmgpbt.llm")

DEFAULT_PROVIDER = "local"
DEFAULT_OPENAI_MODEL = "gpt-4o"
_DATA_URL = re.compile(r"^data:(?P<mime>[\w.+-]+/[\w.+-]+);base64,(?P<data>.*)$", re.S)


# ---------------------------------------------------------------------------
# request


@dataclass(frozen=True)
class GenerationRequest:
    """What to ask: OpenAI-style chat ``messages`` and the sampling parameters.

    ``seed=None`` asks for fresh randomness (such a request is never cached);
    ``grammar`` is a GBNF text for providers that support constrained
    sampling (``local``, a llama.cpp server), ignored by the others.
    """

    messages: tuple[dict, ...]
    n: int = 1
    temperature: float = 1.2
    top_p: float = 0.95
    seed: int | None = None
    max_tokens: int = 1024
    grammar: str | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "messages", tuple(self.messages))
        if not self.messages:
            raise ConfigError("a generation request needs at least one message")
        for m in self.messages:
            if not isinstance(m, Mapping) or "role" not in m or "content" not in m:
                raise ConfigError("each message is a mapping with 'role' and 'content'")
        if not isinstance(self.n, int) or self.n < 1:
            raise ConfigError(f"n must be a positive integer, not {self.n!r}")
        if not 0.0 <= float(self.temperature) <= 2.0:
            raise ConfigError(f"temperature must be between 0 and 2, not {self.temperature!r}")
        if not 0.0 < float(self.top_p) <= 1.0:
            raise ConfigError(f"top_p must be in (0, 1], not {self.top_p!r}")
        if not isinstance(self.max_tokens, int) or self.max_tokens < 1:
            raise ConfigError(f"max_tokens must be a positive integer, not {self.max_tokens!r}")

    @property
    def is_first_turn(self) -> bool:
        """True when no earlier answer is in the conversation (not a follow-up)."""
        return not any(m["role"] == "assistant" for m in self.messages)


def _canonical_content(content: Any) -> Any:
    """Message content with every data URL replaced by the hash of its bytes."""
    if isinstance(content, str):
        return content
    if isinstance(content, Mapping):
        out = {}
        for k, v in content.items():
            if k == "url" and isinstance(v, str):
                m = _DATA_URL.match(v)
                if m:
                    v = f"sha256:{hashlib.sha256(m.group('data').encode('ascii', 'replace')).hexdigest()}"
            out[k] = _canonical_content(v)
        return out
    if isinstance(content, (list, tuple)):
        return [_canonical_content(c) for c in content]
    return content


def canonical_messages(messages: Sequence[Mapping]) -> list[dict]:
    return [{"role": m["role"], "content": _canonical_content(m["content"])} for m in messages]


def message_text(content: Any) -> str:
    """The text parts of a message content."""
    if isinstance(content, str):
        return content
    if isinstance(content, (list, tuple)):
        return "\n".join(str(p.get("text", "")) for p in content if isinstance(p, Mapping) and p.get("type") == "text")
    return "" if content is None else str(content)


def request_key(request: GenerationRequest, identity: Mapping[str, Any]) -> str:
    """sha256 of the provider identity (name, model, server) and the full request.

    Images enter through the hash of their base64 payload, so the key is
    cheap to compute and a changed image changes the key.
    """
    payload = {
        "identity": dict(identity),
        "messages": canonical_messages(request.messages),
        "n": request.n,
        "temperature": float(request.temperature),
        "top_p": float(request.top_p),
        "seed": request.seed,
        "max_tokens": request.max_tokens,
        "grammar": hashlib.sha256(request.grammar.encode()).hexdigest() if request.grammar else None,
    }
    blob = json.dumps(payload, sort_keys=True, ensure_ascii=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


@runtime_checkable
class Provider(Protocol):
    """Anything that answers a :class:`GenerationRequest` with ``request.n`` texts."""

    name: str
    model: str

    def generate(self, request: GenerationRequest) -> list[str]: ...


def _identity(provider: Any) -> dict[str, Any]:
    ident = getattr(provider, "identity", None)
    if callable(ident):
        return dict(ident())
    return {"provider": getattr(provider, "name", type(provider).__name__), "model": getattr(provider, "model", "")}


def _check_count(provider: str, answers: Sequence[Any], n: int) -> list[str]:
    if not isinstance(answers, (list, tuple)) or len(answers) != n:
        got = len(answers) if isinstance(answers, (list, tuple)) else type(answers).__name__
        raise ProviderError(f"provider {provider!r} returned {got} answers, expected {n}")
    return [a if isinstance(a, str) else "" for a in answers]


# ---------------------------------------------------------------------------
# retries


@dataclass(frozen=True)
class RetryPolicy:
    """Exponential backoff with full jitter: the k-th wait is uniform in [0, min(cap, base * 2**k)].

    ``attempts`` counts every try (1 = no retry).  A server's ``Retry-After``
    (seconds) is honoured up to ``cap``.
    """

    attempts: int = 5
    base: float = 0.5
    cap: float = 30.0
    sleep: Callable[[float], None] = field(default=time.sleep, repr=False, compare=False)
    rng: random.Random = field(default_factory=random.Random, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.attempts < 1:
            raise ConfigError("retry attempts must be >= 1")

    def delay(self, retry: int, retry_after: float | None = None) -> float:
        if retry_after is not None and retry_after >= 0:
            return min(self.cap, retry_after)
        return self.rng.uniform(0.0, min(self.cap, self.base * (2**retry)))


# ---------------------------------------------------------------------------
# openai


class OpenAIProvider:
    """Chat completions through the official ``openai`` SDK.

    The key comes from the environment variable ``api_key_env``
    (``OPENAI_API_KEY`` by default) and is only handed to the SDK client: it
    is never logged, never part of a cache key, record or error message.
    With a ``base_url`` (Ollama, vLLM, LM Studio, llama.cpp server) and the
    default variable unset, no key is needed; a variable the user named
    explicitly must be set.  A request's ``grammar`` is sent as the
    llama.cpp ``grammar`` field only when ``send_grammar`` is true.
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
        self.timeout = float(timeout)
        self.retry = retry or RetryPolicy()
        self.send_grammar = send_grammar
        if timeout <= 0:
            raise ConfigError("the timeout must be positive")
        self._client = client if client is not None else self._make_client(explicit_env=api_key_env is not None)

    def __repr__(self) -> str:
        return f"OpenAIProvider(model={self.model!r}, base_url={self.base_url!r}, api_key_env={self.api_key_env!r})"

    def _make_client(self, explicit_env: bool) -> Any:
        try:
            import openai
        except ImportError as exc:
            raise ProviderError("the openai provider needs the 'openai' package: pip install 'openai>=1.40'") from exc
        key = os.environ.get(self.api_key_env, "").strip()
        if not key:
            if self.base_url is None or explicit_env:
                where = "" if self.base_url is None else f" (for {self.base_url})"
                raise ProviderError(
                    f"no API key: the environment variable {self.api_key_env} is not set{where}; "
                    f"export {self.api_key_env}=... or name another variable with --api-key-env"
                    + ("" if self.base_url else "; a local OpenAI-compatible server needs --base-url but no key")
                )
            key = "not-needed"  # OpenAI-compatible servers without authentication
        return openai.OpenAI(api_key=key, base_url=self.base_url, timeout=self.timeout, max_retries=0)

    def identity(self) -> dict[str, Any]:
        return {"provider": self.name, "model": self.model, "base_url": self.base_url}

    def generate(self, request: GenerationRequest) -> list[str]:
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

    def _create(self, request: GenerationRequest, n: int, seed: int | None) -> list[str]:
        import openai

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
        where = self.base_url or "api.openai.com"
        last = ""
        for attempt in range(self.retry.attempts):
            retry_after = None
            try:
                response = self._client.chat.completions.create(**kwargs)
                return _choices(response)
            except openai.AuthenticationError:
                raise ProviderError(
                    f"{where} rejected the API key from ${self.api_key_env} (HTTP 401)"
                ) from None
            except openai.PermissionDeniedError:
                raise ProviderError(f"{where}: permission denied for model {self.model!r} (HTTP 403)") from None
            except openai.NotFoundError as exc:
                raise ProviderError(f"{where}: not found (HTTP 404) - is the model {self.model!r} right? {_short(exc)}") from None
            except (openai.RateLimitError, openai.InternalServerError) as exc:
                last = f"HTTP {exc.status_code}"
                retry_after = _retry_after(exc)
            except openai.APIStatusError as exc:
                if exc.status_code in (408, 409) or exc.status_code >= 500:
                    last = f"HTTP {exc.status_code}"
                    retry_after = _retry_after(exc)
                else:
                    raise ProviderError(f"{where} refused the request (HTTP {exc.status_code}): {_short(exc)}") from None
            except openai.APITimeoutError:
                last = f"timeout after {self.timeout:g} s"
            except openai.APIConnectionError as exc:
                last = f"connection error ({type(exc.__cause__).__name__ if exc.__cause__ else 'no answer'})"
            except (openai.APIResponseValidationError, _Malformed, ValueError, TypeError, AttributeError) as exc:
                last = f"malformed answer ({_short(exc)})"
            if attempt + 1 < self.retry.attempts:
                wait = self.retry.delay(attempt, retry_after)
                log.warning("openai provider: %s from %s; retry %d/%d in %.2f s",
                            last, where, attempt + 1, self.retry.attempts - 1, wait)
                self.retry.sleep(wait)
        raise ProviderError(f"{where} failed {self.retry.attempts} time(s); last error: {last}")


class _Malformed(Exception):
    pass


def _short(exc: BaseException, limit: int = 200) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _retry_after(exc: Any) -> float | None:
    try:
        value = exc.response.headers.get("retry-after")
        return float(value) if value is not None else None
    except (AttributeError, TypeError, ValueError):
        return None


def _choices(response: Any) -> list[str]:
    choices = getattr(response, "choices", None)
    if not isinstance(choices, list) or not choices:
        raise _Malformed("no choices in the answer")
    out = []
    for c in choices:
        message = getattr(c, "message", None)
        if message is None:
            raise _Malformed("a choice without a message")
        content = getattr(message, "content", None)
        out.append(content if isinstance(content, str) else "")
    return out


# ---------------------------------------------------------------------------
# local


class LocalLLMProvider:
    """Adapter of the embedded :class:`llmgpbt.llm._local.LocalProvider` to the request interface.

    ``model`` is a GGUF path (default: the packaged model).  The module and
    the model are loaded on the first request only.
    """

    name = "local"

    def __init__(self, model: str | None = None, **options: Any) -> None:
        self.model_path = model
        self.model = model or "default"
        self._options = options
        self._impl: Any = None

    def identity(self) -> dict[str, Any]:
        return {"provider": self.name, "model": self.model,
                **{k: v for k, v in sorted(self._options.items()) if isinstance(v, (str, int, float, bool))}}

    def _provider(self) -> Any:
        if self._impl is None:
            try:
                from ._local import LocalProvider
            except ImportError as exc:  # pragma: no cover - the module is part of the package
                raise ProviderError(f"the local provider is not available: {exc}") from exc
            self._impl = LocalProvider(self.model_path, **self._options)
        return self._impl

    def generate(self, request: GenerationRequest) -> list[str]:
        answers = self._provider().generate(
            [dict(m) for m in request.messages],
            n=request.n,
            temperature=float(request.temperature),
            top_p=float(request.top_p),
            seed=request.seed,
            grammar=request.grammar,
            max_tokens=request.max_tokens,
        )
        return _check_count(self.name, answers, request.n)

    def close(self) -> None:
        if self._impl is not None and hasattr(self._impl, "close"):
            self._impl.close()


# ---------------------------------------------------------------------------
# recordings and replay


@dataclass(frozen=True)
class Recording:
    """A recorded set of answers (the shared ``llm-responses/*.json`` format).

    ``followups`` holds answers to follow-up conversations, each
    ``{"conversation": [{"role", "content"}...], "responses": [...]}`` where
    the conversation is every message after the system and first user
    message.
    """

    responses: tuple[str, ...]
    system: str | None = None
    user: str | None = None
    model: str = "recorded"
    meta: Mapping[str, Any] = field(default_factory=dict)
    followups: tuple[Mapping[str, Any], ...] = ()
    path: Path | None = None


def load_recording(path: "str | os.PathLike[str]") -> Recording:
    """Read a recorded-answers file; :class:`ProviderError` if it is missing or malformed."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ProviderError(f"recorded answers file not found: {p}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProviderError(f"cannot read recorded answers {p}: {exc}") from None
    if not isinstance(data, dict):
        raise ProviderError(f"{p}: expected a JSON object with a 'responses' list")
    responses = data.get("responses")
    if not isinstance(responses, list) or not responses or not all(isinstance(r, str) for r in responses):
        raise ProviderError(f"{p}: 'responses' must be a non-empty list of strings")
    followups = data.get("followups", [])
    if not isinstance(followups, list) or not all(
        isinstance(f, dict) and isinstance(f.get("conversation"), list) and isinstance(f.get("responses"), list)
        for f in followups
    ):
        raise ProviderError(f"{p}: 'followups' must be a list of {{conversation, responses}} objects")
    meta = {k: v for k, v in data.items() if k not in ("responses", "followups", "system", "user", "model")}
    return Recording(
        responses=tuple(responses),
        system=data.get("system") if isinstance(data.get("system"), str) else None,
        user=data.get("user") if isinstance(data.get("user"), str) else None,
        model=str(data.get("model") or "recorded"),
        meta=meta,
        followups=tuple(followups),
        path=p,
    )


def _conversation(messages: Sequence[Mapping]) -> list[dict]:
    return [{"role": m["role"], "content": message_text(m["content"])} for m in messages[2:]]


class ReplayProvider:
    """Answers drawn from a :class:`Recording`, reproducibly.

    The answers to a request are a sample without replacement from the
    recorded pool (whole shuffled passes when ``n`` exceeds it), drawn with a
    generator seeded by the request's seed and content: the same request
    gives the same answers, another seed another sample, ``seed=None`` a
    fresh one.  A follow-up request whose conversation was recorded gets the
    recorded follow-up answers; any other follow-up draws from the pool.
    A system or user message that differs from the recorded one is logged
    as a warning (``strict=True`` raises instead).
    """

    name = "replay"

    def __init__(self, recording: "Recording | str | os.PathLike[str]", *, strict: bool = False) -> None:
        self.recording = recording if isinstance(recording, Recording) else load_recording(recording)
        self.model = self.recording.model
        self.strict = strict
        self._warned = False

    def identity(self) -> dict[str, Any]:
        return {"provider": self.name, "model": self.model,
                "responses": hashlib.sha256(json.dumps(self.recording.responses).encode()).hexdigest()}

    def _check_prompt(self, request: GenerationRequest) -> None:
        rec = self.recording
        system = next((message_text(m["content"]) for m in request.messages if m["role"] == "system"), None)
        user = next((message_text(m["content"]) for m in request.messages if m["role"] == "user"), None)
        diffs = [what for what, mine, theirs in (("system", system, rec.system), ("user", user, rec.user))
                 if theirs is not None and mine is not None and mine.strip() != theirs.strip()]
        if diffs:
            which = " and ".join(diffs) + (" messages differ" if len(diffs) > 1 else " message differs")
            msg = f"replay: the request's {which} from the recorded one"
            if self.strict:
                raise ProviderError(msg)
            if not self._warned:
                log.warning("%s; the recorded answers are served anyway", msg)
                self._warned = True

    def generate(self, request: GenerationRequest) -> list[str]:
        self._check_prompt(request)
        pool: Sequence[str] = self.recording.responses
        if not request.is_first_turn:
            conv = _conversation(request.messages)
            for f in self.recording.followups:
                if f["conversation"] == conv and f["responses"]:
                    pool = f["responses"]
                    break
        if request.seed is None:
            rng: random.Random = random.Random(random.SystemRandom().getrandbits(64))
        else:
            rng = random.Random(request_key(request, {"provider": "replay"}))
        out: list[str] = []
        while len(out) < request.n:
            order = list(pool)
            rng.shuffle(order)
            out += order[: request.n - len(out)]
        return out


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


class RecordingProvider:
    """Passes requests to ``provider`` and writes every answer to a replay file.

    First-turn answers go to ``responses``; answers to follow-ups go to
    ``followups`` with their conversation.  ``meta`` (world, scenario,
    prompt variant, image path...) is written as top-level keys.  The file
    is rewritten after each request, so an interrupted run keeps what it
    got.  Only message texts are written (images by path in ``meta``).
    """

    def __init__(self, provider: Any, path: "str | os.PathLike[str]", meta: Mapping[str, Any] | None = None) -> None:
        self.provider = provider
        self.path = Path(path)
        self.name = getattr(provider, "name", "provider")
        self.model = getattr(provider, "model", "")
        self.meta = dict(meta or {})
        self._system: str | None = None
        self._user: str | None = None
        self._responses: list[str] = []
        self._followups: list[dict] = []
        self._sampling: dict[str, float] | None = None

    def identity(self) -> dict[str, Any]:
        return _identity(self.provider)

    def generate(self, request: GenerationRequest) -> list[str]:
        answers = self.provider.generate(request)
        if self._system is None:
            self._system = next((message_text(m["content"]) for m in request.messages if m["role"] == "system"), "")
            self._user = next((message_text(m["content"]) for m in request.messages if m["role"] == "user"), "")
            self._sampling = {"temperature": float(request.temperature), "top_p": float(request.top_p)}
        if request.is_first_turn:
            self._responses += list(answers)
        else:
            self._followups.append({"conversation": _conversation(request.messages), "responses": list(answers)})
        self._write()
        return answers

    def _write(self) -> None:
        data: dict[str, Any] = dict(self.meta)
        data.update({
            "model": f"{self.name}:{self.model}" if self.model else self.name,
            "requested_sampling": self._sampling,
            "system": self._system,
            "user": self._user,
            "responses": self._responses,
        })
        if self._followups:
            data["followups"] = self._followups
        _atomic_write(self.path, json.dumps(data, indent=1, ensure_ascii=False) + "\n")


# ---------------------------------------------------------------------------
# cache


def default_cache_dir() -> Path:
    """``$LLMGPBT_CACHE_DIR``, else ``$XDG_CACHE_HOME/llmgpbt/answers`` (``~/.cache/...``)."""
    env = os.environ.get("LLMGPBT_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "llmgpbt" / "answers"


class CachedProvider:
    """On-disk answer cache in front of ``provider``.

    The key is :func:`request_key` of the provider identity (name, model,
    server) and the full request; a hit returns the stored answers without
    calling the provider.  Requests with ``seed=None`` are not cached (they
    ask for fresh samples).  ``hits`` and ``misses`` count lookups.
    """

    def __init__(self, provider: Any, directory: "str | os.PathLike[str] | None" = None) -> None:
        self.provider = provider
        self.directory = Path(directory) if directory is not None else default_cache_dir()
        self.name = getattr(provider, "name", "provider")
        self.model = getattr(provider, "model", "")
        self.hits = 0
        self.misses = 0

    def identity(self) -> dict[str, Any]:
        return _identity(self.provider)

    def _path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.json"

    def generate(self, request: GenerationRequest) -> list[str]:
        if request.seed is None:
            return self.provider.generate(request)
        key = request_key(request, self.identity())
        path = self._path(key)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            answers = data["answers"]
            if data.get("key") == key and isinstance(answers, list) and len(answers) == request.n \
                    and all(isinstance(a, str) for a in answers):
                self.hits += 1
                return list(answers)
        except (OSError, ValueError, KeyError, TypeError):
            pass
        self.misses += 1
        answers = self.provider.generate(request)
        record = {"key": key, "provider": self.name, "model": self.model, "answers": list(answers)}
        try:
            _atomic_write(path, json.dumps(record, ensure_ascii=False))
        except OSError as exc:
            log.warning("answer cache: cannot write %s: %s", path, exc)
        return answers


# ---------------------------------------------------------------------------
# registry

_FACTORIES: dict[str, Callable[..., Any]] = {}


def register_provider(name: str, factory: Callable[..., Any]) -> None:
    """Register ``factory(**options) -> Provider`` under ``name``."""
    _FACTORIES[name] = factory


def provider_names() -> list[str]:
    return sorted(_FACTORIES)


def make_provider(name: str, **options: Any) -> Any:
    """Build a provider by name; options that are ``None`` are dropped.

    Options a provider does not take raise :class:`ConfigError`.
    """
    if name not in _FACTORIES:
        raise UnknownNameError("LLM provider", name, _FACTORIES)
    opts = {k: v for k, v in options.items() if v is not None}
    return _FACTORIES[name](**opts)


def _only(provider: str, options: Mapping[str, Any], allowed: Sequence[str]) -> None:
    extra = sorted(set(options) - set(allowed))
    if extra:
        raise ConfigError(f"provider {provider!r} does not take {', '.join(extra)} (it takes: {', '.join(allowed) or 'nothing'})")


def _openai_factory(**options: Any) -> OpenAIProvider:
    _only("openai", options, ("model", "base_url", "api_key_env", "timeout", "retry", "send_grammar", "client"))
    return OpenAIProvider(**options)


def _local_factory(**options: Any) -> LocalLLMProvider:
    _only("local", {k: v for k, v in options.items() if k not in _LOCAL_PASSTHROUGH}, ("model",))
    return LocalLLMProvider(**options)


_LOCAL_PASSTHROUGH = ("n_ctx", "n_threads", "prompt_style", "answer_cue", "truncation_retries", "verbose")


def _replay_factory(**options: Any) -> ReplayProvider:
    _only("replay", options, ("responses", "strict"))
    if "responses" not in options:
        raise ConfigError("the replay provider needs a recorded answers file (--responses FILE)")
    return ReplayProvider(options["responses"], strict=bool(options.get("strict", False)))


register_provider("openai", _openai_factory)
register_provider("local", _local_factory)
register_provider("replay", _replay_factory)
