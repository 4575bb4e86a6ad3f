"""Reading a behaviour tree out of free LLM text.

An answer may be the bare tree, the tree in a code fence, or the tree with
prose around it; the tree may be a Python/JSON token list
(``['f(', 'a?', 'b', ')']``), the compact form (``f( a? b )``) or the
functional form (``Fallback(a?, b)``).  Nothing is evaluated: candidates are
found with linear scans and read with the tokenizers of :mod:`llmgpbt.bt`.

:func:`extract_tree` returns an :class:`Extraction` (tokens, form, where the
tree was, the text around it) or raises :class:`ExtractionError` with
precise problems:

* ``no_tree`` - nothing that looks like a tree;
* ``syntax`` - something that starts like a tree cannot be read (offset in
  the answer);
* ``several_trees`` - more than one different tree;
* ``extra_text`` - prose around the tree (only with ``allow_prose=False``;
  a lone code fence is never extra text);
* ``too_long`` / ``too_deep`` - an answer beyond :data:`MAX_ANSWER_CHARS`
  characters, or control nodes nested deeper than :data:`MAX_DEPTH`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .._errors import ParseError, Problem, _ProblemsError
from ..bt import (
    COMPACT_START,
    COMPACT_TOKEN,
    FUNCTIONAL_START,
    LIST_START,
    text_form,
    tokenize,
    tokenize_compact,
    tokenize_functional,
    tokenize_list,
)

__all__ = ["Extraction", "ExtractionError", "extract_tree", "EXTRACTION_PROBLEM_KINDS", "MAX_ANSWER_CHARS"]

EXTRACTION_PROBLEM_KINDS = ("no_tree", "syntax", "several_trees", "extra_text", "too_long", "too_deep")
#: answers longer than this are rejected outright (no tree of a robot task is that long)
MAX_ANSWER_CHARS = 200_000
#: deepest nesting of control nodes accepted (deeper trees are no plan, and would exhaust the stack)
MAX_DEPTH = 100


class ExtractionError(ParseError):
    """No single behaviour tree could be read out of an LLM answer (``problems`` says why)."""

    def __init__(self, problems) -> None:
        _ProblemsError.__init__(self, problems, "cannot read a tree from the answer")


@dataclass(frozen=True)
class Extraction:
    """A tree found in an answer: its ``tokens``, text ``form``, span in the answer and the text around it."""

    tokens: tuple[str, ...]
    form: str  # "list" | "compact" | "functional"
    start: int
    end: int
    fenced: bool
    extra_text: str  # non-whitespace text outside the tree and its fence ('' if none)


_FENCE = re.compile(r"```[ \t]*([\w+.-]*)[ \t]*\n?(.*?)(?:```|\Z)", re.S)
# the core's token patterns and form detection (one definition of the text forms)
_LIST_START = LIST_START
_FUNC_START = FUNCTIONAL_START
_COMPACT_START = COMPACT_START
_COMPACT_TOKEN = COMPACT_TOKEN
_MAX_CANDIDATES = 50


def _problem(kind: str, message: str, index: int | None = None) -> Problem:
    return Problem(kind, message, index)


def _list_end(text: str, start: int) -> int:
    """End (exclusive) of the bracketed list opening at ``start``: quotes respected; -1 if never closed."""
    i = start + 1
    n = len(text)
    quote = ""
    while i < n:
        c = text[i]
        if quote:
            if c == quote or c == "\n":
                quote = ""
        elif c in "'\"":
            quote = c
        elif c == "]":
            return i + 1
        elif c == "[":
            pass  # nested: the list tokenizer reports it
        i += 1
    return -1


def _paren_end(text: str, open_at: int) -> int:
    """End (exclusive) of the parenthesised group opening at ``open_at``; -1 if never closed."""
    depth = 0
    for i in range(open_at, len(text)):
        c = text[i]
        if c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
            if depth == 0:
                return i + 1
    return -1


def _compact_end(text: str, start: int) -> int:
    """End of a compact-form tree starting at ``start`` (tokens until the root closes); -1 if cut off."""
    depth = 0
    pos = start
    while True:
        m = _COMPACT_TOKEN.match(text, pos)
        if not m:
            return -1
        pos = m.end()
        if m.group("open"):
            depth += 1
        elif m.group("close"):
            depth -= 1
            if depth == 0:
                return pos


@dataclass
class _Candidate:
    start: int
    end: int
    form: str
    tokens: tuple[str, ...] | None
    error: ParseError | None


def _too_deep() -> ParseError:
    return ParseError([_problem("too_deep", f"control nodes are nested deeper than {MAX_DEPTH} levels")])


def _checked(tokens: tuple[str, ...]) -> tuple[str, ...]:
    level = deepest = 0
    for t in tokens:
        if t == ")":
            level -= 1
        elif t.endswith("("):
            level += 1
            deepest = max(deepest, level)
    if deepest > MAX_DEPTH:
        raise _too_deep()
    return tokens


def _tokenize(body: str, form: str | None = None) -> tuple[str, ...]:
    """bt's tokenizers, with nesting bounded by the extractor's stricter :data:`MAX_DEPTH` (a ``too_deep`` problem)."""
    if form is None:
        form = _form_of(body)
    if form == "functional" and body.count("(") > MAX_DEPTH:
        depth = 0
        for c in body:
            depth += (c == "(") - (c == ")")
            if depth > MAX_DEPTH:
                raise _too_deep()
    if form == "list":
        return _checked(tokenize_list(body))
    if form == "functional":
        return _checked(tokenize_functional(body))
    return _checked(tokenize(body) if body.lstrip().startswith("[") else tokenize_compact(body))


def _read(form: str, body: str) -> tuple[str, ...]:
    return _tokenize(body, form)


def _shift(err: ParseError, offset: int) -> ParseError:
    """``err`` with character offsets of syntax problems moved by ``offset``."""
    probs = []
    for p in err.problems:
        if p.kind == "syntax" and p.index is not None:
            msg = re.sub(r"\(at character (\d+)\)", lambda m: f"(at character {int(m.group(1)) + offset})", p.message)
            probs.append(Problem(p.kind, msg, p.index + offset, p.token))
        else:
            probs.append(p)
    return ParseError(probs)


def _candidates(text: str) -> list[_Candidate]:
    found: list[_Candidate] = []
    taken: list[tuple[int, int]] = []

    def inside(pos: int) -> bool:
        return any(a <= pos < b for a, b in taken)

    def add(start: int, end: int, form: str) -> None:
        cut = end < 0
        stop = len(text) if cut else end
        body = text[start:stop]
        try:
            tokens = _read(form, body)
            err = None
        except ParseError as exc:
            tokens, err = None, _shift(exc, start)
        found.append(_Candidate(start, stop, form, tokens, err))
        taken.append((start, stop))

    for m in _LIST_START.finditer(text):
        if len(found) >= _MAX_CANDIDATES:
            break
        if not inside(m.start()):
            add(m.start(), _list_end(text, m.start()), "list")
    for m in _FUNC_START.finditer(text):
        if len(found) >= _MAX_CANDIDATES:
            break
        if not inside(m.start()):
            add(m.start(), _paren_end(text, m.end() - 1), "functional")
    scans = 0
    for m in _COMPACT_START.finditer(text):
        scans += 1
        if len(found) >= _MAX_CANDIDATES or scans > 4 * _MAX_CANDIDATES:
            break
        if not inside(m.start()):
            end = _compact_end(text, m.start())
            if end < 0 and _paren_end(text, m.end() - 1) > 0:
                continue  # parentheses in prose such as "f(x)" that are no tree
            add(m.start(), end, "compact")
    found.sort(key=lambda c: c.start)
    return found


def _fence_body(text: str) -> tuple[str, int, bool]:
    """(text inside the single code fence, its offset, True) when the answer is one fence; else (text, 0, False)."""
    stripped = text.strip()
    if not stripped.startswith("```"):
        return text, 0, False
    m = _FENCE.match(stripped)
    if not m or stripped[m.end():].strip():
        return text, 0, False
    lead = len(text) - len(text.lstrip())
    return m.group(2), lead + m.start(2), True


def _outside(text: str, start: int, end: int) -> str:
    rest = text[:start] + " " + text[end:]
    rest = re.sub(r"```[ \t]*[\w+.-]*", " ", rest)  # fence markers around the tree are not prose
    return " ".join(rest.split())


def extract_tree(text: object, *, allow_prose: bool = True) -> Extraction:
    """The one tree in ``text``; :class:`ExtractionError` if there is none, several, or (strict) prose around it."""
    if not isinstance(text, str):
        raise ExtractionError([_problem("no_tree", f"the answer is not text but {type(text).__name__}")])
    if len(text) > MAX_ANSWER_CHARS:
        raise ExtractionError([_problem("too_long", f"the answer has {len(text)} characters (more than {MAX_ANSWER_CHARS})")])
    if not text.strip():
        raise ExtractionError([_problem("no_tree", "the answer is empty: expected a behaviour tree")])

    body, offset, fenced = _fence_body(text)
    # 1. the whole answer (or the whole fence) is the tree
    if body.strip():
        try:
            tokens = _tokenize(body.strip())
        except ParseError as exc:
            if exc.problems and exc.problems[0].kind == "too_deep":
                raise ExtractionError(exc.problems) from None
            tokens = None
        if tokens is not None and _form_of(body) == "compact" and len(tokens) > 1 \
                and not _COMPACT_START.match(body.lstrip()):
            tokens = None  # plain words ("I cannot do that") are no compact tree
        if tokens is not None:
            lead = len(body) - len(body.lstrip())
            start = offset + lead
            end = offset + len(body.rstrip())
            return Extraction(tokens, _form_of(body), start, end, fenced, "")

    # 2. candidates inside prose
    cands = _candidates(text)
    good = [c for c in cands if c.tokens is not None]
    if not good:
        if cands:
            # the first thing that looked like a tree, with the tokenizer's precise problem
            raise ExtractionError(cands[0].error.problems if cands[0].error else [])
        raise ExtractionError([_problem(
            "no_tree",
            "no behaviour tree found in the answer: expected a list such as ['f(', ..., ')'] "
            "(or the compact form f( ... ) or the functional form Fallback(...))",
        )])
    distinct = {c.tokens for c in good}
    if len(distinct) > 1:
        where = ", ".join(f"character {c.start}" for c in good[:5])
        raise ExtractionError([_problem("several_trees", f"the answer holds {len(distinct)} different trees (at {where}): give exactly one", good[1].start)])
    best = good[0]
    fence = bool(re.search(r"```", text))
    extra = _outside(text, best.start, best.end)
    if extra and not allow_prose:
        snippet = extra if len(extra) <= 60 else extra[:57] + "..."
        raise ExtractionError([_problem(
            "extra_text",
            f"text around the tree ({snippet!r}): answer with the tree only",
            0 if best.start > 0 else best.end,
        )])
    return Extraction(best.tokens, best.form, best.start, best.end, fence, extra)


_form_of = text_form
