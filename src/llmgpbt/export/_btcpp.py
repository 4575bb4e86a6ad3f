"""BehaviorTree.CPP v4 XML: export a tree (with a Groot2 ``TreeNodesModel``) and import it back.

Mapping (docs/export.md):

* ``Sequence`` -> ``<ReactiveSequence>``, ``Fallback`` -> ``<ReactiveFallback>``
  (the method's control nodes restart from the first child on every tick);
* ``Parallel(z, n children)`` -> ``<Parallel success_count="z" failure_count="n-z+1">``
  (FAILURE when more than n - z children fail);
* leaves by skill name: ``<localise/>`` (compact form, the default) or
  ``<Action ID="localise"/>`` / ``<Condition ID="..."/>`` (explicit form).

Skill names are mapped to BT.CPP IDs reversibly: a condition loses its
trailing ``?`` (``have_block?`` -> ``have_block``; it is a ``Condition`` in the
``TreeNodesModel`` and in the explicit form, which gives the ``?`` back on
import), and any character that is not a letter, digit or ``_`` (and a
leading digit, and a literal ``_x``) is written ``_xHHHH_`` (its code point),
so every ID is a valid XML element name.  The full skill name is also kept
in the instance ``name`` attribute, which Groot2 shows.

Import parses with :mod:`defusedxml` (entities, external references and
DTD tricks are refused) and reports unknown elements with their line and a
"did you mean".
"""

from __future__ import annotations

import re
from typing import Iterable, Sequence as Seq
from xml.etree.ElementTree import Element, SubElement, TreeBuilder, indent, tostring

from .._errors import ConfigError, LlmgpbtError, did_you_mean
from ..bt import Action, Condition, Fallback, Node, Parallel, Sequence, SkillCatalogue, parse, parse_tokens, walk

__all__ = [
    "BtcppXmlError",
    "btcpp_id",
    "skill_name_of",
    "to_btcpp_xml",
    "from_btcpp_xml",
    "read_btcpp_xml",
    "btcpp_nodes_model",
    "as_node",
]

BTCPP_FORMAT = "4"
_CONTROL_TAGS = ("ReactiveSequence", "ReactiveFallback", "Parallel")
_NON_REACTIVE = {"Sequence": "ReactiveSequence", "Fallback": "ReactiveFallback",
                 "SequenceWithMemory": "ReactiveSequence"}
_STRUCTURE_TAGS = ("root", "BehaviorTree", "TreeNodesModel", "SubTree", "Action", "Condition")
_PLAIN = re.compile(r"[A-Za-z0-9_]")


class BtcppXmlError(LlmgpbtError, ValueError):
    """A BehaviorTree.CPP XML text cannot be read as an llmgpbt tree.

    ``line`` is the 1-based line of the offending element when known,
    ``element`` its tag.
    """

    def __init__(self, message: str, line: int | None = None, element: str | None = None) -> None:
        self.line = line
        self.element = element
        where = f"line {line}: " if line else ""
        super().__init__(f"BehaviorTree.CPP XML: {where}{message}")


# -- names ------------------------------------------------------------------

def btcpp_id(name: str) -> str:
    """The BehaviorTree.CPP node ID of a skill name (reversible, see the module doc)."""
    base = name[:-1] if name.endswith("?") else name
    out = []
    for i, ch in enumerate(base):
        special = (not _PLAIN.fullmatch(ch)) or (i == 0 and ch.isdigit()) or (
            ch == "_" and base[i + 1:i + 2] == "x")
        out.append(f"_x{ord(ch):04X}_" if special else ch)
    return "".join(out) or "_x003F_"


_ESCAPE = re.compile(r"_x([0-9A-Fa-f]{4,6})_")


def skill_name_of(node_id: str, kind: str) -> str:
    """Inverse of :func:`btcpp_id`: ``kind`` is ``"condition"`` or ``"action"``."""
    base = "" if node_id == "_x003F_" else _ESCAPE.sub(lambda m: chr(int(m.group(1), 16)), node_id)
    return base + "?" if kind == "condition" else base


def as_node(tree: "Node | str | Seq[str]") -> Node:
    """A tree value from a value, a text (any :func:`llmgpbt.bt.parse` form) or a token list."""
    if isinstance(tree, (Action, Condition, Sequence, Fallback, Parallel)):
        return tree
    if isinstance(tree, str):
        return parse(tree)
    return parse_tokens(tuple(tree))


def _check_ids(names: Iterable[str]) -> dict[str, str]:
    ids: dict[str, str] = {}
    for n in names:
        i = btcpp_id(n)
        if ids.get(i, n) != n:
            raise ConfigError(
                f"skills {ids[i]!r} and {n!r} map to the same BehaviorTree.CPP ID {i!r}; rename one of them")
        ids[i] = n
    return ids


# -- export -------------------------------------------------------------------

def btcpp_nodes_model(skills: "SkillCatalogue | Iterable[str]") -> Element:
    """The ``<TreeNodesModel>`` element: one ``<Action>``/``<Condition>`` per skill, with its description."""
    model = Element("TreeNodesModel")
    if isinstance(skills, SkillCatalogue):
        entries = [(s.name, s.kind, s.description, s.facts) for s in skills]
    else:
        entries = [(n, "condition" if n.endswith("?") else "action", "", ()) for n in skills]
    _check_ids(e[0] for e in entries)
    for name, kind, description, facts in entries:
        el = SubElement(model, "Condition" if kind == "condition" else "Action", ID=btcpp_id(name))
        text = " ".join(x for x in (description, *facts) if x)
        if text:
            SubElement(el, "description").text = text
    return model


def to_btcpp_xml(tree: "Node | str | Seq[str]", catalogue: SkillCatalogue | None = None, *,
                 tree_id: str = "MainTree", explicit: bool = False, nodes_model: bool = True,
                 names: bool = True) -> str:
    """The tree as a BehaviorTree.CPP v4 XML document.

    ``catalogue`` (the world's skills) fills the ``TreeNodesModel`` with every
    skill and its description; without it the model lists the tree's leaves.
    ``explicit`` writes ``<Action ID=...>``/``<Condition ID=...>`` leaves
    (note: BehaviorTree.CPP 4.8 rejects explicit leaves directly under
    reactive control nodes, so the compact form is the default).  ``names``
    adds ``name="<skill name>"`` to leaves whose ID differs from the name.
    """
    node = as_node(tree)
    leaves = [n.name for n in walk(node) if isinstance(n, (Action, Condition))]
    if catalogue is not None:
        unknown = [n for n in leaves if n not in catalogue]
        if unknown:
            raise ConfigError(f"tree uses skills not in the catalogue: {', '.join(sorted(set(unknown)))}"
                              f"{catalogue.suggest(unknown[0])}")
        _check_ids(catalogue.names)
    _check_ids(dict.fromkeys(leaves))

    root = Element("root", BTCPP_format=BTCPP_FORMAT, main_tree_to_execute=tree_id)
    bt = SubElement(root, "BehaviorTree", ID=tree_id)

    def emit(parent: Element, n: Node) -> None:
        if isinstance(n, (Action, Condition)):
            nid = btcpp_id(n.name)
            if explicit:
                el = SubElement(parent, "Condition" if isinstance(n, Condition) else "Action", ID=nid)
            else:
                el = SubElement(parent, nid)
            if names and nid != n.name:
                el.set("name", n.name)
            return
        if isinstance(n, Sequence):
            el = SubElement(parent, "ReactiveSequence")
        elif isinstance(n, Fallback):
            el = SubElement(parent, "ReactiveFallback")
        else:
            k = len(n.children)
            el = SubElement(parent, "Parallel", success_count=str(n.threshold),
                            failure_count=str(max(1, k - n.threshold + 1)))
        for c in n.children:
            emit(el, c)

    emit(bt, node)
    if nodes_model:
        root.append(btcpp_nodes_model(catalogue if catalogue is not None else dict.fromkeys(leaves)))
    indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="unicode") + "\n"


# -- import -------------------------------------------------------------------

class _LineBuilder(TreeBuilder):
    def __init__(self) -> None:
        super().__init__()
        self.parser = None
        self.lines: dict[int, int] = {}

    def start(self, tag, attrs):  # type: ignore[override]
        el = super().start(tag, attrs)
        if self.parser is not None:
            self.lines[id(el)] = self.parser.parser.CurrentLineNumber
        return el


def _parse_xml(text: "str | bytes") -> tuple[Element, dict[int, int]]:
    import defusedxml
    from defusedxml.ElementTree import XMLParser
    from xml.etree.ElementTree import ParseError as XmlParseError

    builder = _LineBuilder()
    parser = XMLParser(target=builder, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    builder.parser = parser
    try:
        parser.feed(text)
        root = parser.close()
    except defusedxml.DTDForbidden as exc:
        raise BtcppXmlError(f"document type declarations are refused (<!DOCTYPE {exc.name}>): they can define "
                            "entities (entity bombs) and external references, and a behaviour tree file never "
                            "needs them") from None
    except defusedxml.EntitiesForbidden as exc:
        raise BtcppXmlError(f"entity declarations are refused (entity {exc.name!r}); "
                            "a behaviour tree file never needs them") from None
    except defusedxml.ExternalReferenceForbidden as exc:
        raise BtcppXmlError(f"external references are refused ({exc.sysid or exc.pubid!r})") from None
    except defusedxml.DefusedXmlException as exc:
        raise BtcppXmlError(f"refused unsafe XML: {exc}") from None
    except XmlParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else None
        raise BtcppXmlError(f"malformed XML: {exc}", line) from None
    return root, builder.lines


def read_btcpp_xml(text: "str | bytes", *, tree_id: str | None = None,
                   catalogue: SkillCatalogue | None = None) -> tuple[Node, SkillCatalogue | None]:
    """Read a BehaviorTree.CPP v4 XML document: ``(tree, catalogue from its TreeNodesModel or None)``.

    ``tree_id`` picks the ``<BehaviorTree>`` (default: ``main_tree_to_execute``,
    or the only tree).  ``catalogue`` (optional) names the known skills:
    leaves outside it are errors with a "did you mean".
    """
    root, lines = _parse_xml(text)

    def fail(msg: str, el: Element | None = None) -> BtcppXmlError:
        return BtcppXmlError(msg, lines.get(id(el)) if el is not None else None, el.tag if el is not None else None)

    if root.tag != "root":
        raise fail(f"the document element is <{root.tag}>, expected <root BTCPP_format=\"4\">", root)
    fmt = root.get("BTCPP_format")
    if fmt is not None and fmt != BTCPP_FORMAT:
        raise fail(f"BTCPP_format={fmt!r} is not supported; only version 4 files are read", root)

    trees: dict[str, Element] = {}
    model: dict[str, str] = {}  # id -> kind
    descriptions: dict[str, str] = {}
    for child in root:
        if child.tag == "BehaviorTree":
            tid = child.get("ID")
            if not tid:
                if "" in trees:
                    raise fail("several <BehaviorTree> elements without an ID", child)
                tid = ""
            trees[tid] = child
        elif child.tag == "TreeNodesModel":
            for m in child:
                if m.tag not in ("Action", "Condition"):
                    raise fail(f"<{m.tag}> in the TreeNodesModel: llmgpbt trees have only Action and Condition "
                               "leaves", m)
                mid = m.get("ID")
                if not mid:
                    raise fail(f"<{m.tag}> in the TreeNodesModel has no ID", m)
                model[mid] = m.tag.lower()
                d = m.find("description")
                descriptions[mid] = (d.text or "").strip() if d is not None else ""
        else:
            raise fail(f"unexpected <{child.tag}> under <root>{did_you_mean(child.tag, ('BehaviorTree', 'TreeNodesModel'))}",
                       child)
    if not trees:
        raise fail("no <BehaviorTree> element", root)
    wanted = tree_id or root.get("main_tree_to_execute")
    if wanted is None:
        if len(trees) > 1:
            raise fail(f"several trees ({', '.join(sorted(trees))}) and no main_tree_to_execute", root)
        wanted = next(iter(trees))
    if wanted not in trees:
        raise fail(f"main tree {wanted!r} not found{did_you_mean(wanted, trees)}; trees: {', '.join(sorted(trees))}",
                   root)

    if catalogue is not None:
        id_kinds = {btcpp_id(s.name): s.kind for s in catalogue}
    else:
        id_kinds = dict(model)
    known_tags = list(_CONTROL_TAGS) + ["Action", "Condition", "SubTree"] + list(id_kinds)

    def leaf(nid: str, kind: str | None, el: Element) -> Node:
        if kind is None:
            kind = id_kinds.get(nid)
        if kind is None:
            raise fail(f"unknown node <{el.tag}>{' ID=' + repr(nid) if el.tag in ('Action', 'Condition') else ''}: "
                       f"not a control node and not in the TreeNodesModel"
                       f"{did_you_mean(nid, known_tags)}", el)
        name = skill_name_of(nid, kind)
        if catalogue is not None and name not in catalogue:
            raise fail(f"skill {name!r} is not in the catalogue{catalogue.suggest(name)}", el)
        if id_kinds.get(nid, kind) != kind:
            raise fail(f"{nid!r} is a {id_kinds[nid]} in the TreeNodesModel but used as a {kind}", el)
        return Condition(name) if kind == "condition" else Action(name)

    def build(el: Element, stack: tuple[str, ...]) -> Node:
        tag = el.tag
        kids = list(el)
        if tag in ("Action", "Condition"):
            nid = el.get("ID")
            if not nid:
                raise fail(f"<{tag}> without an ID attribute", el)
            if kids:
                raise fail(f"<{tag} ID={nid!r}> is a leaf and cannot have children", el)
            return leaf(nid, tag.lower(), el)
        if tag == "SubTree":
            sid = el.get("ID")
            if not sid or sid not in trees:
                raise fail(f"<SubTree ID={sid!r}>: no such tree{did_you_mean(sid or '', trees)}", el)
            if sid in stack:
                raise fail(f"<SubTree ID={sid!r}> includes itself", el)
            return only_child(trees[sid], stack + (sid,))
        if tag in _NON_REACTIVE:
            raise fail(f"<{tag}> is BehaviorTree.CPP's non-reactive {tag.lower()}; llmgpbt trees are reactive "
                       f"(did you mean `{_NON_REACTIVE[tag]}`?)", el)
        if tag in _CONTROL_TAGS:
            if not kids:
                raise fail(f"<{tag}> has no children", el)
            children = tuple(build(k, stack) for k in kids)
            if tag == "ReactiveSequence":
                return Sequence(children)
            if tag == "ReactiveFallback":
                return Fallback(children)
            n = len(children)
            z = _int_attr(el, "success_count", n, fail)
            if z < 0:
                z = n
            f = _int_attr(el, "failure_count", 1, fail)
            if f < 0:
                f = n
            if not 1 <= z <= n:
                raise fail(f"<Parallel success_count={z}> must be between 1 and the number of children ({n})", el)
            if f != n - z + 1:
                raise fail(f"<Parallel success_count={z} failure_count={f}> with {n} children: llmgpbt's parallel "
                           f"fails when more than n - z children fail, i.e. failure_count must be {n - z + 1}", el)
            return Parallel(z, children)
        if kids:
            raise fail(f"unknown control node <{tag}>{did_you_mean(tag, _CONTROL_TAGS)}; supported: "
                       f"{', '.join(_CONTROL_TAGS)}", el)
        return leaf(tag, None, el)

    def only_child(bt: Element, stack: tuple[str, ...]) -> Node:
        kids = list(bt)
        if len(kids) != 1:
            raise fail(f"<BehaviorTree ID={bt.get('ID')!r}> must have exactly one root node, has {len(kids)}", bt)
        return build(kids[0], stack)

    node = only_child(trees[wanted], (wanted,))
    found: SkillCatalogue | None = None
    if model:
        from ..bt import Skill

        found = SkillCatalogue(tuple(Skill(skill_name_of(i, k), k, descriptions.get(i, "")) for i, k in model.items()))
    return node, found


def _int_attr(el: Element, name: str, default: int, fail) -> int:
    raw = el.get(name)
    if raw is None:
        return default
    try:
        return int(raw)
    except ValueError:
        raise fail(f"<{el.tag} {name}={raw!r}>: not an integer", el) from None


def from_btcpp_xml(text: "str | bytes", *, tree_id: str | None = None,
                   catalogue: SkillCatalogue | None = None) -> Node:
    """The tree of a BehaviorTree.CPP v4 XML document (see :func:`read_btcpp_xml`)."""
    return read_btcpp_xml(text, tree_id=tree_id, catalogue=catalogue)[0]

