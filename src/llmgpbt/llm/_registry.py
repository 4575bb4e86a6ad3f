"""Providers by name: ``openai``, ``local``, ``replay`` (and ``auto``, which picks one of them)."""

from __future__ import annotations

import logging
import os
from typing import Any, Callable, Mapping, Sequence

from .._errors import ConfigError, UnknownNameError
from ._auto import choose_provider
from ._local import LocalProvider
from ._openai import OpenAIProvider
from ._replay import ReplayProvider

__all__ = ["register_provider", "make_provider", "provider_names", "DEFAULT_PROVIDER", "AUTO"]

log = logging.getLogger("llmgpbt.llm")

#: the name that chooses a provider from the environment (:func:`choose_provider`)
AUTO = "auto"
DEFAULT_PROVIDER = AUTO

_FACTORIES: dict[str, Callable[..., Any]] = {}


def register_provider(name: str, factory: Callable[..., Any]) -> None:
    """Register ``factory(**options) -> Provider`` under ``name``."""
    if name == AUTO:
        raise ConfigError(f"{AUTO!r} is reserved: it chooses among the registered providers")
    _FACTORIES[name] = factory


def provider_names() -> list[str]:
    """The registered providers (``auto`` is not one: it chooses one of them)."""
    return sorted(_FACTORIES)


def make_provider(name: str, **options: Any) -> Any:
    """Build a provider by name; options that are ``None`` are dropped.

    ``auto`` chooses with :func:`choose_provider` (logged at INFO level).
    Options a provider does not take raise :class:`ConfigError`.
    """
    opts = {k: v for k, v in options.items() if v is not None}
    if name == AUTO:
        choice = choose_provider(os.environ, api_key_env=opts.get("api_key_env", "OPENAI_API_KEY"))
        log.info("%s", choice.describe())
        name = choice.name
        if choice.base_url:
            opts.setdefault("base_url", choice.base_url)
            if choice.model:
                opts.setdefault("model", choice.model)
    if name not in _FACTORIES:
        raise UnknownNameError("LLM provider", name, [*_FACTORIES, AUTO])
    return _FACTORIES[name](**opts)


def _only(provider: str, options: Mapping[str, Any], allowed: Sequence[str]) -> None:
    extra = sorted(set(options) - set(allowed))
    if extra:
        raise ConfigError(f"provider {provider!r} does not take {', '.join(extra)} (it takes: {', '.join(allowed) or 'nothing'})")


def _openai_factory(**options: Any) -> OpenAIProvider:
    _only("openai", options, ("model", "base_url", "api_key_env", "timeout", "retry", "send_grammar", "client"))
    return OpenAIProvider(**options)


def _local_factory(**options: Any) -> LocalProvider:
    _only("local", options, ("model", "n_ctx", "n_threads", "prompt_style", "answer_cue", "truncation_retries",
                             "verbose"))
    return LocalProvider(options.pop("model", None), **options)


def _replay_factory(**options: Any) -> ReplayProvider:
    _only("replay", options, ("responses", "strict"))
    if "responses" not in options:
        raise ConfigError("the replay provider needs a recorded answers file (--responses FILE)")
    return ReplayProvider(options["responses"], strict=bool(options.get("strict", False)))


register_provider("openai", _openai_factory)
register_provider("local", _local_factory)
register_provider("replay", _replay_factory)
