"""Recorded answers: the replay provider and the recorder that writes replay files.

The file format is the one of the shared ``llm-responses/*.json``: a JSON
object with ``responses`` (first-turn answers), optional ``followups``,
``system`` / ``user`` (the recorded prompt), ``model``, and free metadata
(``world``, ``scenario``, ``prompt_variant``, ``image``...).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from .._errors import ProviderError
from .._io import atomic_write
from ._prompt import prompt_signature
from ._request import GenerationRequest, cap_answers, identity_of, message_text, prompt_example, request_key

__all__ = ["Recording", "load_recording", "ReplayProvider", "RecordingProvider"]

log = logging.getLogger("llmgpbt.llm")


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


def _first(messages: Sequence[Mapping], role: str) -> str | None:
    return next((message_text(m["content"]) for m in messages if m["role"] == role), None)


def _norm(text: str) -> str:
    return " ".join(text.split()).casefold()


def prompt_differences(recording: Recording, messages: Sequence[Mapping]) -> list[str]:
    """What differs between the recorded prompt and ``messages``, in what the answers depend on.

    The system messages are compared by their prompt variant (the
    recording's ``prompt_variant`` if it names one) and their skill names,
    not word by word: the wording of the facts or of the format example
    changes between versions without changing what was asked.  The user
    messages (the task) are compared with whitespace and case normalised.
    """
    diffs: list[str] = []
    system, user = _first(messages, "system"), _first(messages, "user")
    if recording.system is not None and system is not None:
        rec_variant, rec_skills = prompt_signature(recording.system)
        rec_variant = str(recording.meta.get("prompt_variant") or rec_variant)
        variant, skills = prompt_signature(system)
        if variant != rec_variant:
            diffs.append(f"the prompt variant (recorded: {rec_variant}, requested: {variant})")
        if set(skills) != set(rec_skills):
            extra, missing = sorted(set(skills) - set(rec_skills)), sorted(set(rec_skills) - set(skills))
            parts = ([f"not recorded: {', '.join(extra)}"] if extra else []) + \
                    ([f"recorded only: {', '.join(missing)}"] if missing else [])
            diffs.append(f"the skills ({'; '.join(parts)})")
    if recording.user is not None and user is not None and _norm(user) != _norm(recording.user):
        diffs.append(f"the task (recorded: {recording.user.strip()!r:.120})")
    return diffs


class ReplayProvider:
    """Answers drawn from a :class:`Recording`, reproducibly.

    The answers to a request are a sample without replacement from the
    recorded pool (whole shuffled passes when ``n`` exceeds it), drawn with a
    generator seeded by the request's seed and content: the same request
    gives the same answers, another seed another sample, ``seed=None`` a
    fresh one.  A follow-up request whose conversation was recorded gets the
    recorded follow-up answers; any other follow-up draws from the pool.
    A prompt that differs from the recorded one in what the answers depend
    on (:func:`prompt_differences`) is logged as a warning once
    (``strict=True`` raises instead).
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
        diffs = prompt_differences(self.recording, request.messages)
        if diffs:
            msg = f"replay: the request differs from the recording in {' and '.join(diffs)}"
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


class RecordingProvider:
    """Passes requests to ``provider`` and writes every answer to a replay file.

    First-turn answers go to ``responses``; answers to follow-ups go to
    ``followups`` with their conversation.  ``meta`` (world, scenario,
    prompt variant, image path...) is written as top-level keys.  The file
    is rewritten after each request, so an interrupted run keeps what it
    got.  Only message texts are written (images by path in ``meta``), and
    answers over the answer-size limit are cut (:func:`cap_answers`).
    """

    def __init__(self, provider: Any, path: "str | os.PathLike[str]", meta: Mapping[str, Any] | None = None) -> None:
        self.provider = provider
        self.path = Path(path)
        self.name = getattr(provider, "name", "provider")
        self.model = getattr(provider, "model", "")
        self.sequential = bool(getattr(provider, "sequential", False))
        self.default_seconds = getattr(provider, "default_seconds", None)
        self.prompt_example = prompt_example(provider)
        self.meta = dict(meta or {})
        self._system: str | None = None
        self._user: str | None = None
        self._responses: list[str] = []
        self._followups: list[dict] = []
        self._sampling: dict[str, float] | None = None

    def identity(self) -> dict[str, Any]:
        return identity_of(self.provider)

    def generate(self, request: GenerationRequest) -> list[str]:
        answers = self.provider.generate(request)
        kept = cap_answers(answers, f"recording {self.path}")
        if self._system is None:
            self._system = _first(request.messages, "system") or ""
            self._user = _first(request.messages, "user") or ""
            self._sampling = {"temperature": float(request.temperature), "top_p": float(request.top_p)}
        if request.is_first_turn:
            self._responses += kept
        else:
            self._followups.append({"conversation": _conversation(request.messages), "responses": kept})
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
        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(self.path, json.dumps(data, indent=1, ensure_ascii=False) + "\n")
