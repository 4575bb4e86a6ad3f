"""LLM candidate trees: prompts, providers, reading trees from answers, validation loop, fitness filter.

Imports only :mod:`llmgpbt.bt`.  Providers answer a
:class:`GenerationRequest` (``provider.generate(request) -> list[str]``):
``openai`` (any OpenAI-compatible server), ``local`` (the embedded model,
:class:`LocalProvider`; the model loads on first use), ``replay``
(recorded answers); ``auto`` chooses one (:func:`choose_provider`).
:class:`CachedProvider` and :class:`RecordingProvider` wrap any of them.
:mod:`llmgpbt.llm.testing` holds test doubles.
"""

from .._errors import DeadlineExceeded
from ._auto import LOOPBACK_SERVERS, Choice, choose_provider, probe_models
from ._cache import CachedProvider, default_cache_dir
from ._extract import EXTRACTION_PROBLEM_KINDS, MAX_ANSWER_CHARS, Extraction, ExtractionError, extract_tree
from ._filter import (
    AnswerEvent,
    FilterResult,
    FilterStats,
    ScoredTree,
    Threshold,
    collect_trees,
    filter_trees,
    quantile,
)
from ._generate import (
    COPIED_EXAMPLE,
    Candidate,
    GenerationResult,
    GenerationStats,
    Sampling,
    check_answer,
    derive_seed,
    generate_trees,
)
from ._grammar import build_gbnf
from ._local import LocalProvider
from ._openai import DEFAULT_OPENAI_MODEL, OpenAIProvider, check_timeout, response_limit
from ._prompt import (
    OUTPUT_FORMS,
    PROMPT_VARIANTS,
    Image,
    Prompt,
    build_prompt,
    example_tokens,
    feedback_message,
    prompt_signature,
    system_message,
)
from ._registry import AUTO, DEFAULT_PROVIDER, make_provider, provider_names, register_provider
from ._replay import Recording, RecordingProvider, ReplayProvider, load_recording, prompt_differences
from ._request import GenerationRequest, Provider, default_llm_seconds, prompt_example, redact, request_key
from ._retry import RetryPolicy, parse_retry_after

__all__ = [
    "AUTO",
    "AnswerEvent",
    "COPIED_EXAMPLE",
    "CachedProvider",
    "Candidate",
    "Choice",
    "DEFAULT_OPENAI_MODEL",
    "DEFAULT_PROVIDER",
    "DeadlineExceeded",
    "EXTRACTION_PROBLEM_KINDS",
    "Extraction",
    "ExtractionError",
    "FilterResult",
    "FilterStats",
    "GenerationRequest",
    "GenerationResult",
    "GenerationStats",
    "Image",
    "LOOPBACK_SERVERS",
    "LocalProvider",
    "MAX_ANSWER_CHARS",
    "OUTPUT_FORMS",
    "OpenAIProvider",
    "PROMPT_VARIANTS",
    "Prompt",
    "Provider",
    "Recording",
    "RecordingProvider",
    "ReplayProvider",
    "RetryPolicy",
    "Sampling",
    "ScoredTree",
    "Threshold",
    "build_gbnf",
    "build_prompt",
    "check_answer",
    "check_timeout",
    "choose_provider",
    "collect_trees",
    "default_cache_dir",
    "default_llm_seconds",
    "prompt_example",
    "derive_seed",
    "example_tokens",
    "extract_tree",
    "feedback_message",
    "filter_trees",
    "generate_trees",
    "load_recording",
    "make_provider",
    "parse_retry_after",
    "probe_models",
    "prompt_differences",
    "prompt_signature",
    "provider_names",
    "quantile",
    "redact",
    "register_provider",
    "request_key",
    "response_limit",
    "system_message",
]
