"""The request every provider answers, its cache key, and the rules shared by all providers.

A provider turns a :class:`GenerationRequest` (chat messages and sampling
parameters) into a list of ``request.n`` answer texts::

    provider.generate(request) -> list[str]
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

from .._errors import ConfigError, ProviderError
from ._extract import MAX_ANSWER_CHARS

__all__ = [
    "GenerationRequest",
    "Provider",
    "request_key",
    "canonical_messages",
    "message_text",
    "identity_of",
    "check_count",
    "default_llm_seconds",
    "prompt_example",
    "cap_answers",
    "redact",
    "REDACTED",
]

log = logging.getLogger("llmgpbt.llm")

REDACTED = "[REDACTED]"
_DATA_URL = re.compile(r"^data:(?P<mime>[\w.+-]+/[\w.+-]+);base64,(?P<data>.*)$", re.S)


@dataclass(frozen=True)
class GenerationRequest:
    """What to ask: OpenAI-style chat ``messages`` and the sampling parameters.

    ``seed=None`` asks for fresh randomness (such a request is never cached);
    ``grammar`` is a GBNF text for providers that support constrained
    sampling (``local``, a llama.cpp server), ignored by the others.
    ``deadline`` (a :func:`time.monotonic` time, or ``None``) is when the
    caller stops waiting: a provider that passes it raises
    :class:`DeadlineExceeded` rather than return incomplete answers.  It is
    not part of the request's identity (nor of its cache key).
    """

    messages: tuple[dict, ...]
    n: int = 1
    temperature: float = 1.2
    top_p: float = 0.95
    seed: int | None = None
    max_tokens: int = 1024
    grammar: str | None = field(default=None, repr=False)
    deadline: float | None = field(default=None, repr=False, compare=False)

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
    """The messages with images replaced by the hash of their bytes (for keys and records)."""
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


def identity_of(provider: Any) -> dict[str, Any]:
    """What distinguishes a provider's answers (name, model, server): part of the cache key."""
    ident = getattr(provider, "identity", None)
    if callable(ident):
        return dict(ident())
    return {"provider": getattr(provider, "name", type(provider).__name__), "model": getattr(provider, "model", "")}


def default_llm_seconds(provider: Any) -> float | None:
    """The time limit a provider suggests for the LLM phase (``None``: none); wrappers pass on their inner one's.

    The embedded model suggests 20 s (:attr:`LocalProvider.default_seconds`);
    remote and replayed answers come in batches and suggest none.
    """
    value = getattr(provider, "default_seconds", None)
    return float(value) if isinstance(value, (int, float)) and value > 0 else None


def prompt_example(provider: Any) -> str:
    """The kind of format example a provider's prompt should show (:data:`EXAMPLE_KINDS` of the prompt).

    ``"skills"`` (the paper's prompt) unless the provider asks for
    ``"illustration"`` through a ``prompt_example`` attribute, as the embedded
    model does: it copied an example made of real skills in most answers.
    Wrappers pass on their inner provider's.
    """
    value = getattr(provider, "prompt_example", "skills")
    return value if value in ("skills", "illustration") else "skills"


def check_count(provider: str, answers: Sequence[Any], n: int) -> list[str]:
    """``answers`` as ``n`` strings, or :class:`ProviderError` when the provider returned another count."""
    if not isinstance(answers, (list, tuple)) or len(answers) != n:
        got = len(answers) if isinstance(answers, (list, tuple)) else type(answers).__name__
        raise ProviderError(f"provider {provider!r} returned {got} answers, expected {n}")
    return [a if isinstance(a, str) else "" for a in answers]


def cap_answers(answers: Sequence[str], where: str) -> list[str]:
    """Answers cut to one character over :data:`MAX_ANSWER_CHARS` (kept that way in caches and records).

    The extractor rejects any answer over the limit as ``too_long``; the cut
    answer keeps that verdict while bounding what is stored.
    """
    out = []
    for a in answers:
        if len(a) > MAX_ANSWER_CHARS:
            log.warning("%s: an answer of %d characters was cut to %d (the limit of an answer is %d)",
                        where, len(a), MAX_ANSWER_CHARS + 1, MAX_ANSWER_CHARS)
            a = a[: MAX_ANSWER_CHARS + 1]
        out.append(a)
    return out


def redact(text: str, secrets: Sequence[str]) -> str:
    """``text`` with every occurrence of each secret (e.g. an API key) replaced by ``[REDACTED]``."""
    for s in secrets:
        if s and s in text:
            text = text.replace(s, REDACTED)
    return text
