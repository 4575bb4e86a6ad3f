"""Test doubles for the LLM layer (for unit tests only, never for real runs).

:class:`ScriptedProvider` answers requests from a script, records every
request it got, and can raise scripted errors.
"""

from __future__ import annotations

from typing import Callable, Iterable, Sequence, Union

from .._errors import ProviderError
from ._request import GenerationRequest

__all__ = ["ScriptedProvider"]

Script = Union[Iterable["str | BaseException"], Callable[[GenerationRequest], Sequence[str]]]


class ScriptedProvider:
    """Serves scripted answers in order (``request.n`` per request).

    ``script`` is an iterable of answers (an exception instance in it is
    raised when reached) or a function ``request -> answers``.  Running out
    of answers raises :class:`ProviderError`.  ``requests`` keeps every
    request received.  ``sequential=True`` makes it look like the embedded
    model (answers one after the other: callers ask for one per request).
    """

    name = "scripted"

    def __init__(self, script: Script, *, model: str = "script", sequential: bool = False) -> None:
        self.model = model
        self.sequential = sequential
        self.requests: list[GenerationRequest] = []
        if callable(script):
            self._fn: Callable[[GenerationRequest], Sequence[str]] | None = script
            self._items: list = []
        else:
            self._fn = None
            self._items = list(script)
        self._pos = 0

    def identity(self) -> dict:
        return {"provider": self.name, "model": self.model}

    @property
    def remaining(self) -> int:
        return len(self._items) - self._pos

    def generate(self, request: GenerationRequest) -> list[str]:
        self.requests.append(request)
        if self._fn is not None:
            return list(self._fn(request))
        out: list[str] = []
        for _ in range(request.n):
            if self._pos >= len(self._items):
                raise ProviderError(f"scripted provider: script exhausted after {self._pos} answers")
            item = self._items[self._pos]
            self._pos += 1
            if isinstance(item, BaseException):
                raise item
            out.append(item)
        return out
