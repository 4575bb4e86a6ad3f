"""Prompts for the planner LLM, built from a world's skill catalogue.

The system message states the planner's role, the control nodes and their
semantics, every available skill with its description, and the output
format with its rules.  The ``detailed`` variant adds the robot facts: the
catalogue's own facts and every skill's facts (deduplicated, in catalogue
order).  Nothing world-specific is written here; the role sentence names
the robot through ``robot`` (default: "a robot").

The user message is the task in plain language, with the environment image
attached.  No example of a solution tree for the task is ever included:
the only example in the format paragraph is a two-leaf fragment built from
the catalogue's first condition and first action.

Messages are OpenAI-style dicts (``{"role": ..., "content": ...}``); the
image is an ``image_url`` part holding a base64 data URL.
"""

from __future__ import annotations

import base64
import hashlib
from dataclasses import dataclass, field
from typing import Sequence

from .._errors import ConfigError, Problem, UnknownNameError
from ..bt import SkillCatalogue

__all__ = [
    "PROMPT_VARIANTS",
    "OUTPUT_FORMS",
    "Image",
    "Prompt",
    "build_prompt",
    "system_message",
    "feedback_message",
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
    """A planning prompt: system message, user task, optional image."""

    system: str
    user: str
    image: Image | None = None
    variant: str = "minimal"
    form: str = "list"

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


def _example(catalogue: SkillCatalogue, form: str, example: tuple[str, str] | None) -> str | None:
    """A two-leaf fallback fragment (not a solution of any task)."""
    if example is None:
        if not catalogue.conditions or not catalogue.actions:
            return None
        example = (catalogue.conditions[0], catalogue.actions[0])
    cond, act = example
    for name in example:
        catalogue[name]  # unknown names raise, with a suggestion
    if form == "list":
        return f"['f(', '{cond}', '{act}', ')']"
    return f"f( {cond} {act} )"


def _facts(catalogue: SkillCatalogue) -> list[str]:
    seen: set[str] = set()
    out: list[str] = []
    for fact in (*catalogue.facts, *(f for s in catalogue.skills for f in s.facts)):
        key = " ".join(fact.split()).lower()
        if key and key not in seen:
            seen.add(key)
            out.append(" ".join(fact.split()))
    return out


def _format_paragraph(catalogue: SkillCatalogue, form: str, parallel: bool, example: tuple[str, str] | None) -> str:
    opens = "'s(' opens a sequence, 'f(' opens a fallback"
    if parallel:
        opens += ", 'p2(' opens a parallel that needs 2 successes"
    example = _example(catalogue, form, example)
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
    if example:
        text += f" For example, a fallback with a condition and an action is {example}."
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
    example: tuple[str, str] | None = None,
) -> str:
    """The planner's system message for ``catalogue``.

    ``robot`` completes "You are the task planner of ..." (e.g. "a mobile
    manipulator robot working in an office"); ``parallel`` documents the
    Parallel node too (the benchmark's worlds do not use it); ``example``
    is the (condition, action) pair of the format's two-leaf example
    (default: the catalogue's first condition and first action).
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
    example: tuple[str, str] | None = None,
) -> Prompt:
    """The full prompt: system message from ``catalogue``, ``task`` as the user message, ``image`` attached."""
    if not task or not task.strip():
        raise ConfigError("the task is empty: describe what the robot should do")
    if isinstance(image, (bytes, bytearray)):
        image = Image.from_bytes(bytes(image))
    return Prompt(
        system=system_message(catalogue, variant, robot=robot, form=form, parallel=parallel, example=example),
        user=task.strip(),
        image=image,
        variant=variant,
        form=form,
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
