"""The on-disk answer cache: answers keyed by a hash of the provider identity and the full request."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

from .._errors import ConfigError
from .._io import atomic_write
from ._request import GenerationRequest, cap_answers, identity_of, prompt_example, request_key

__all__ = ["CachedProvider", "default_cache_dir"]

log = logging.getLogger("llmgpbt.llm")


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
    ask for fresh samples).  Answers over the answer-size limit are stored
    cut (:func:`cap_answers`).  ``hits`` and ``misses`` count lookups; a
    cache that cannot be written is a warning, not an error.
    """

    def __init__(self, provider: Any, directory: "str | os.PathLike[str] | None" = None) -> None:
        self.provider = provider
        self.directory = Path(directory) if directory is not None else default_cache_dir()
        self.name = getattr(provider, "name", "provider")
        self.model = getattr(provider, "model", "")
        self.sequential = bool(getattr(provider, "sequential", False))
        self.default_seconds = getattr(provider, "default_seconds", None)
        self.prompt_example = prompt_example(provider)
        self.hits = 0
        self.misses = 0

    def identity(self) -> dict[str, Any]:
        return identity_of(self.provider)

    def _path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.json"

    def _lookup(self, path: Path, key: str, n: int) -> list[str] | None:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            answers = data["answers"]
            if data.get("key") == key and isinstance(answers, list) and len(answers) == n \
                    and all(isinstance(a, str) for a in answers):
                return list(answers)
        except (OSError, ValueError, KeyError, TypeError):
            pass
        return None

    def generate(self, request: GenerationRequest) -> list[str]:
        if request.seed is None:
            return self.provider.generate(request)
        key = request_key(request, self.identity())
        path = self._path(key)
        found = self._lookup(path, key, request.n)
        if found is not None:
            self.hits += 1
            return found
        self.misses += 1
        answers = self.provider.generate(request)
        record = {"key": key, "provider": self.name, "model": self.model,
                  "answers": cap_answers(answers, "answer cache")}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(path, json.dumps(record, ensure_ascii=False))
        except (OSError, ConfigError) as exc:
            log.warning("answer cache: cannot write %s: %s", path, exc)
        return answers
