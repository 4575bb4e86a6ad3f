"""Prompts for the planner LLM, built from a world's skill catalogue.

The system message states the planner's role, the control nodes and their
semantics, every available skill with its description, and the output
format with its rules.  The ``detailed`` variant adds the robot facts: the
catalogue's own facts and every skill's facts (deduplicated, in catalogue
order).  Nothing world-specific is written here; the role sentence names
the robot through ``robot`` (default: "a robot").

The user message is the task in plain language, with the environment image
attached.  No example of a solution tree for the task is ever included:
the only example in the format paragraph is a two-leaf fragment.  By
default (``example="skills"``) it is built from the catalogue's first
condition and first action, the paper's prompt, which the recorded answers
and the experiments replay; ``example="illustration"`` uses names that are no
skills of the catalogue, for models that copy the example verbatim (the
embedded 270M model did in most answers).

Messages are OpenAI-style dicts (``{"role": ..., "content": ...}``); the
image is an ``image_url`` part holding a base64 data URL.
"""

from __future__ import annotations

import base64
import hashlib
import re
from dataclasses import dataclass, field
from typing import Sequence

from .._errors import ConfigError, LlmgpbtError, Problem, UnknownNameError
from ..bt import SkillCatalogue, tokenize

__all__ = [
    "PROMPT_VARIANTS",
    "OUTPUT_FORMS",
    "Image",
    "Prompt",
    "build_prompt",
    "system_message",
    "feedback_message",
    "example_tokens",
    "EXAMPLE_KINDS",
    "prompt_signature",
]

PROMPT_VARIANTS = ("minimal", "detailed")
OUTPUT_FORMS = ("list", "compact")

_DEFAULT_ROBOT = "a robot"

_SEQUENCE = (
    "- Sequence, written s( child child ... ): ticks its children from left to right; it fails as soon as "
    "one child fails, is running while a child is running, and succeeds when all children succeed."
)
_FALLBACK = (
    "- Fallback, written f( child child ... ): ticks its children from left to right; it succeeds as soon as "
    "one child succeeds, is running while a child is running, and fails when all children fail."
)
_PARALLEL = (
    "- Parallel, written p<z>( child child ... ) with a number z (for example p2( ): ticks all its children "
    "at every tick; it succeeds when at least z children succeed and fails when that is no longer possible."
)


@dataclass(frozen=True)
class Image:
    """An image attached to the user message (raw bytes and MIME type)."""

    data: bytes = field(repr=False)
    mime: str = "image/png"

    @classmethod
    def from_bytes(cls, data: bytes) -> "Image":
        """Detect PNG / JPEG / GIF / WebP from the magic bytes."""
        if data.startswith(b"\x89PNG\r\n\x1a\n"):
            mime = "image/png"
        elif data.startswith(b"\xff\xd8\xff"):
            mime = "image/jpeg"
        elif data[:6] in (b"GIF87a", b"GIF89a"):
            mime = "image/gif"
        elif data[:4] == b"RIFF" and data[8:12] == b"WEBP":
            mime = "image/webp"
        else:
            raise ConfigError("the image is not a PNG, JPEG, GIF or WebP file")
        return cls(bytes(data), mime)

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.data).hexdigest()

    def data_url(self) -> str:
        return f"data:{self.mime};base64,{base64.b64encode(self.data).decode('ascii')}"


@dataclass(frozen=True)
class Prompt:
    """A planning prompt: system message, user task, optional image.

    ``examples`` are the token lists the system message shows (its format
    example): an answer that is exactly one of them is rejected.
    """

    system: str
    user: str
    image: Image | None = None
    variant: str = "minimal"
    form: str = "list"
    examples: tuple[tuple[str, ...], ...] = ()

    def messages(self) -> list[dict]:
        """The OpenAI-style chat messages (the image as a data-URL part)."""
        if self.image is None:
            user: object = self.user
        else:
            user = [
                {"type": "text", "text": self.user},
                {"type": "image_url", "image_url": {"url": self.image.data_url()}},
            ]
        return [{"role": "system", "content": self.system}, {"role": "user", "content": user}]


#: the kinds of format example: the catalogue's own first skills (the paper's prompt) or illustrative names
EXAMPLE_KINDS = ("skills", "illustration")
# Names of the illustration example: no skill of the catalogue, so that a model
# cannot answer with a copy of the example (the grammar of the local model
# forbids them; the validator rejects them with feedback).
_ILLUSTRATIONS = (("door_open?", "open_door"), ("light_on?", "switch_on"), ("box_full?", "fill_box"))

Example = tuple[str, str] | str | None


def _example_names(catalogue: SkillCatalogue, example: Example) -> tuple[tuple[str, str], bool] | None:
    """((condition, action) of the format example, whether they are skills), or None: no example to give."""
    if example is None or example == "skills":
        if not catalogue.conditions or not catalogue.actions:
            return None
        return (catalogue.conditions[0], catalogue.actions[0]), True
    if isinstance(example, str):
        if example != "illustration":
            raise UnknownNameError("prompt example", example, EXAMPLE_KINDS)
        return _illustration(catalogue), False
    for name in example:
        catalogue[name]  # unknown names raise, with a suggestion
    return (example[0], example[1]), True


def _illustration(catalogue: SkillCatalogue) -> tuple[str, str]:
    names = set(catalogue.names)
    for cond, act in _ILLUSTRATIONS:
        if cond not in names and act not in names:
            return cond, act
    return "condition_x?", "action_y"  # pragma: no cover - a catalogue holding every illustration


def _example(catalogue: SkillCatalogue, form: str, example: Example) -> str:
    """A two-leaf fallback fragment (not a solution of any task), with a note when its names are no skills."""
    found = _example_names(catalogue, example)
    if found is None:
        return ""
    (cond, act), real = found
    text = f"['f(', '{cond}', '{act}', ')']" if form == "list" else f"f( {cond} {act} )"
    if real:
        return f"For example, a fallback with a condition and an action is {text}."
    return (f"For example, for a robot with a condition {cond} and an action {act} (names for illustration only, "
            f"not skills of this robot), a fallback of the two is {text}.")


def _example_tokens(catalogue: SkillCatalogue, example: Example) -> tuple[tuple[str, ...], ...]:
    found = _example_names(catalogue, example)
    if found is None:
        return ()
    (cond, act), _ = found
    return (("f(", cond, act, ")"),)


def example_tokens(text: str) -> tuple[tuple[str, ...], ...]:
    """Every token list written in ``text`` as a bracketed list (``['f(', 'a?', 'b', ')']``).

    An answer that merely copies one of them is no plan (see
    :func:`llmgpbt.llm.check_answer`).  Compact trees are not looked for:
    in prose they cannot be told from words in brackets.
    """
    found = []
    for m in re.finditer(r"\[[^\[\]]*\]", text):
        try:
            tokens = tuple(tokenize(m.group(0)))
        except LlmgpbtError:
            continue
        if tokens and tokens not in found:
            found.append(tokens)
    return tuple(found)


_SKILL_LINE = re.compile(r"^- ([^\s:,]+): ", re.M)


def prompt_signature(system: str) -> tuple[str, tuple[str, ...]]:
    """(variant, skill names) of a system message written by :func:`system_message`.

    What answers depend on, whatever the wording of facts and format: the
    ``detailed`` variant is the one with a robot-facts paragraph.
    """
    variant = "detailed" if "\nRobot facts:" in system else "minimal"
    return variant, tuple(_SKILL_LINE.findall(system))


def _facts(catalogue: SkillCatalogue) -> list[str]:
    seen: set[str] = set()
    out: list[str] = []
    for fact in (*catalogue.facts, *(f for s in catalogue.skills for f in s.facts)):
        key = " ".join(fact.split()).lower()
        if key and key not in seen:
            seen.add(key)
            out.append(" ".join(fact.split()))
    return out


def _format_paragraph(catalogue: SkillCatalogue, form: str, parallel: bool, example: Example) -> str:
    opens = "'s(' opens a sequence, 'f(' opens a fallback"
    if parallel:
        opens += ", 'p2(' opens a parallel that needs 2 successes"
    if form == "list":
        text = (
            "Output format: write the tree as a Python list of strings in prefix order, where "
            f"{opens} and ')' closes the most recently opened control node."
        )
        what = "list"
    else:
        text = (
            "Output format: write the tree in prefix order on one line, tokens separated by spaces, where "
            f"{opens.replace(chr(39), '')} and ) closes the most recently opened control node."
        )
        what = "tree"
    example_text = _example(catalogue, form, example)
    if example_text:
        text += " " + example_text
    text += (
        " Rules: the tree has a single root; a condition must not be the last child of a control node; "
        "do not put a sequence directly inside a sequence or a fallback directly inside a fallback. "
        f"Answer with the {what} only."
    )
    return text


def system_message(
    catalogue: SkillCatalogue,
    variant: str = "minimal",
    *,
    robot: str | None = None,
    form: str = "list",
    parallel: bool = False,
    example: Example = None,
) -> str:
    """The planner's system message for ``catalogue``.

    ``robot`` completes "You are the task planner of ..." (e.g. "a mobile
    manipulator robot working in an office"); ``parallel`` documents the
    Parallel node too (the benchmark's worlds do not use it); ``example``
    chooses the format's two-leaf example: ``"skills"`` (default, also
    ``None``: the catalogue's first condition and first action, the paper's
    prompt), ``"illustration"`` (names that are no skills, so the example
    cannot be copied as an answer) or a (condition, action) pair.
    """
    if variant not in PROMPT_VARIANTS:
        raise UnknownNameError("prompt variant", variant, PROMPT_VARIANTS)
    if form not in OUTPUT_FORMS:
        raise UnknownNameError("output form", form, OUTPUT_FORMS)
    if not catalogue.actions:
        raise ConfigError("the skill catalogue has no action: no tree can be written")
    role = (
        f"You are the task planner of {robot or _DEFAULT_ROBOT}. "
        "You turn the user's task into a behavior tree (BT) that the robot executes."
    )
    controls = ["A behavior tree is ticked repeatedly from its root. Control nodes:", _SEQUENCE, _FALLBACK]
    if parallel:
        controls.append(_PARALLEL)
    controls.append("Both are reactive: every tick starts again from the first child." if not parallel else
                    "Sequence and fallback are reactive: every tick starts again from the first child.")
    skills = ["Leaf nodes are the robot's skills. You may use ONLY these names, exactly as written."]
    skills.append("Actions (take time, may fail):")
    skills += [f"- {s.name}: {s.description}" for s in catalogue.skills if s.kind == "action"]
    if catalogue.conditions:
        skills.append("Conditions (checked instantly, succeed or fail):")
        skills += [f"- {s.name}: {s.description}" for s in catalogue.skills if s.kind == "condition"]
    parts = [role, "\n".join(controls), "\n".join(skills)]
    if variant == "detailed":
        facts = _facts(catalogue)
        if facts:
            parts.append("Robot facts: " + " ".join(facts))
    parts.append(_format_paragraph(catalogue, form, parallel, example))
    return "\n\n".join(parts) + "\n"


def build_prompt(
    catalogue: SkillCatalogue,
    task: str,
    *,
    variant: str = "minimal",
    image: "Image | bytes | None" = None,
    robot: str | None = None,
    form: str = "list",
    parallel: bool = False,
    example: Example = None,
) -> Prompt:
    """The full prompt: system message from ``catalogue``, ``task`` as the user message, ``image`` attached."""
    if not task or not task.strip():
        raise ConfigError("the task is empty: describe what the robot should do")
    if isinstance(image, (bytes, bytearray)):
        image = Image.from_bytes(bytes(image))
    system = system_message(catalogue, variant, robot=robot, form=form, parallel=parallel, example=example)
    return Prompt(
        system=system,
        user=task.strip(),
        image=image,
        variant=variant,
        form=form,
        examples=_example_tokens(catalogue, example),
    )


def feedback_message(problems: Sequence[Problem], form: str = "list", *, limit: int = 20) -> str:
    """The follow-up user message listing why the last answer was rejected."""
    shown = list(problems)[:limit]
    lines = [f"Your answer was rejected: it has {len(problems)} problem(s)."]
    lines += [f"- {p}" for p in shown]
    if len(problems) > len(shown):
        lines.append(f"- ... and {len(problems) - len(shown)} more")
    what = "a Python list of strings" if form == "list" else "a tree in prefix order on one line"
    lines.append(
        f"Write the corrected tree again, for the same task, as {what}, using only the skills listed "
        "in the system message. Answer with the tree only, without any other text."
    )
    return "\n".join(lines)
