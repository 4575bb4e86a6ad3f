"""LLM candidate trees: prompts, providers, reading trees from answers, validation loop, fitness filter.

Imports only :mod:`llmgpbt.bt`.  The embedded local model
(:class:`LocalProvider`) and its grammar (:func:`build_gbnf`) are imported
lazily, on first use.  :mod:`llmgpbt.llm.testing` holds test doubles.
"""

from ._extract import EXTRACTION_PROBLEM_KINDS, Extraction, ExtractionError, extract_tree
from ._filter import FilterResult, FilterStats, ScoredTree, Threshold, collect_trees, filter_trees, quantile
from ._generate import (
    Candidate,
    GenerationResult,
    GenerationStats,
    Sampling,
    check_answer,
    derive_seed,
    generate_trees,
)
from ._prompt import OUTPUT_FORMS, PROMPT_VARIANTS, Image, Prompt, build_prompt, feedback_message, system_message
from ._providers import (
    DEFAULT_OPENAI_MODEL,
    DEFAULT_PROVIDER,
    CachedProvider,
    GenerationRequest,
    LocalLLMProvider,
    OpenAIProvider,
    Provider,
    Recording,
    RecordingProvider,
    ReplayProvider,
    RetryPolicy,
    default_cache_dir,
    load_recording,
    make_provider,
    provider_names,
    register_provider,
    request_key,
)

__all__ = [
    "CachedProvider",
    "Candidate",
    "DEFAULT_OPENAI_MODEL",
    "DEFAULT_PROVIDER",
    "EXTRACTION_PROBLEM_KINDS",
    "Extraction",
    "ExtractionError",
    "FilterResult",
    "FilterStats",
    "GenerationRequest",
    "GenerationResult",
    "GenerationStats",
    "Image",
    "LocalLLMProvider",
    "LocalProvider",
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
    "collect_trees",
    "default_cache_dir",
    "derive_seed",
    "extract_tree",
    "feedback_message",
    "filter_trees",
    "generate_trees",
    "load_recording",
    "make_provider",
    "provider_names",
    "quantile",
    "register_provider",
    "request_key",
    "system_message",
]

_LAZY = {"LocalProvider": "._local", "build_gbnf": "._grammar"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
