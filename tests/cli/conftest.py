"""Fixtures of the CLI tests: the LLM tests' loopback OpenAI-compatible server and recorded answers.

They are defined once, in tests/llm/conftest.py; loading that file here (not
copying it) keeps one home for the fake server.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_llm_test_fixtures", Path(__file__).parents[1] / "llm" / "conftest.py")
_llm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_llm)

fake_openai = _llm.fake_openai
responses_dir = _llm.responses_dir
