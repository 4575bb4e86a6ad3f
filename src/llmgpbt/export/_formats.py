"""Plain text forms for tools: JSON (nested objects) and Graphviz DOT (text only, no binary needed)."""

from __future__ import annotations

import json
from typing import Any, Sequence as Seq

from .._errors import ConfigError
from ..bt import MAX_DEPTH, MAX_TEXT_CHARS, Action, Condition, Fallback, Node, Parallel, Sequence, is_condition_name

__all__ = ["to_json_dict", "from_json_dict", "to_json", "from_json", "to_dot", "MAX_JSON_CHARS"]

#: characters of a tree's JSON text (JSON spells a tree about four times longer than the compact form)
MAX_JSON_CHARS = 4 * MAX_TEXT_CHARS


def to_json_dict(tree: "Node | str | Seq[str]") -> dict[str, Any]:
    """``{"type": "sequence"|"fallback"|"parallel"|"action"|"condition", ...}``."""
    from ._btcpp import as_node

    def d(n: Node) -> dict[str, Any]:
        if isinstance(n, Action):
            return {"type": "action", "name": n.name}
        if isinstance(n, Condition):
            return {"type": "condition", "name": n.name}
        out: dict[str, Any] = {"type": type(n).__name__.lower()}
        if isinstance(n, Parallel):
            out["threshold"] = n.threshold
        out["children"] = [d(c) for c in n.children]
        return out

    return d(as_node(tree))


def from_json_dict(data: Any, _path: str = "$", _depth: int = 1) -> Node:
    """A tree from its JSON object (:func:`to_json_dict`); errors name the JSON path."""
    if _depth > MAX_DEPTH:
        raise ConfigError(f"{_path[:60]}...: the tree is nested deeper than the limit of {MAX_DEPTH} levels")
    if not isinstance(data, dict) or "type" not in data:
        raise ConfigError(f"{_path}: expected an object with a 'type'")
    t = data["type"]
    if t in ("action", "condition"):
        name = data.get("name")
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{_path}: a {t} needs a 'name'")
        if (t == "condition") != is_condition_name(name):
            raise ConfigError(f"{_path}: {name!r}: condition names end with '?' and action names do not")
        return Condition(name) if t == "condition" else Action(name)
    if t not in ("sequence", "fallback", "parallel"):
        raise ConfigError(f"{_path}: unknown node type {t!r}; known: action, condition, sequence, fallback, parallel")
    kids = data.get("children")
    if not isinstance(kids, list) or not kids:
        raise ConfigError(f"{_path}: a {t} needs a non-empty 'children' list")
    children = tuple(from_json_dict(c, f"{_path}.children[{i}]", _depth + 1) for i, c in enumerate(kids))
    if t == "sequence":
        return Sequence(children)
    if t == "fallback":
        return Fallback(children)
    z = data.get("threshold")
    if not isinstance(z, int) or not 1 <= z <= len(children):
        raise ConfigError(f"{_path}: a parallel needs an integer 'threshold' between 1 and {len(children)}")
    return Parallel(z, children)


def to_json(tree: "Node | str | Seq[str]", indent: int | None = 2) -> str:
    return json.dumps(to_json_dict(tree), indent=indent) + "\n"


def from_json(text: str) -> Node:
    """A tree from JSON text (:func:`to_json`); at most ``MAX_JSON_CHARS`` characters, ``MAX_DEPTH`` levels."""
    if len(text) > MAX_JSON_CHARS:
        raise ConfigError(f"tree JSON has {len(text)} characters: the limit is {MAX_JSON_CHARS}")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"tree JSON: {exc}") from None
    except RecursionError:
        raise ConfigError(f"tree JSON is nested deeper than the limit of {MAX_DEPTH} levels") from None
    return from_json_dict(data)


def to_dot(tree: "Node | str | Seq[str]", name: str = "tree") -> str:
    """Graphviz DOT text; shapes as in BT papers (boxes for control nodes, ellipses for conditions)."""
    from ._btcpp import as_node

    lines = [f"digraph {json.dumps(name)} {{", "  node [fontname=\"Helvetica\"];", "  ordering=out;"]
    count = 0

    def emit(n: Node) -> str:
        nonlocal count
        me = f"n{count}"
        count += 1
        if isinstance(n, Action):
            lines.append(f"  {me} [label={json.dumps(n.name)}, shape=box, style=filled, fillcolor=\"#dff0d8\"];")
            return me
        if isinstance(n, Condition):
            lines.append(f"  {me} [label={json.dumps(n.name)}, shape=ellipse, style=filled, fillcolor=\"#fcf8e3\"];")
            return me
        label = "→" if isinstance(n, Sequence) else "?" if isinstance(n, Fallback) else f"⇉{n.threshold}"
        lines.append(f"  {me} [label={json.dumps(label)}, shape=square, style=filled, fillcolor=\"#d9edf7\"];")
        for c in n.children:
            lines.append(f"  {me} -> {emit(c)};")
        return me

    emit(as_node(tree))
    lines.append("}")
    return "\n".join(lines) + "\n"
