"""llmgpbt: behaviour trees for robot tasks from an LLM, refined by genetic programming."""

from ._errors import (
    ConfigError,
    LlmgpbtError,
    ParseError,
    Problem,
    ProviderError,
    TreeValidationError,
    UnknownNameError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "LlmgpbtError",
    "ParseError",
    "Problem",
    "ProviderError",
    "TreeValidationError",
    "UnknownNameError",
    "__version__",
]
