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
from ..bt import (
    MAX_DEPTH,
    MAX_NAME_CHARS,
    MAX_TOKENS,
    MAX_TREE_FILE_BYTES,
    Action,
    Condition,
    Fallback,
    Node,
    Parallel,
    Sequence,
    Skill,
    SkillCatalogue,
    check_tree_limits,
    is_condition_name,
    parse,
    parse_tokens,
    shorten,
    to_tokens,
    walk,
)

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
    base = name[:-1] if is_condition_name(name) else name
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
        check_tree_limits(to_tokens(tree))  # the exporters recurse over the tree: bounded depth first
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
        entries = [(n, "condition" if is_condition_name(n) else "action", "", ()) for n in skills]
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

#: bytes (or characters) of an XML document
MAX_XML_CHARS = MAX_TREE_FILE_BYTES
#: elements of a document: every node of every tree plus the model and structure elements
MAX_XML_ELEMENTS = 4 * MAX_TOKENS
#: the document's own nesting: the tree's levels plus <root> and <BehaviorTree>
MAX_XML_DEPTH = MAX_DEPTH + 2
#: SubTrees inside SubTrees (each level is a few stack frames of the reader)
MAX_SUBTREE_NESTING = 32
_ENCODINGS = ("utf-8", "utf8", "us-ascii", "ascii")
_DECLARED = re.compile(r"""\A\s*<\?xml[^>]*?\bencoding\s*=\s*["']([^"']*)["']""")


class _Refused(Exception):
    """Raised inside the parser's callbacks to stop at once; turned into a BtcppXmlError."""


class _LineBuilder(TreeBuilder):
    """Element tree builder that records line numbers and stops at the depth and size limits."""

    def __init__(self) -> None:
        super().__init__()
        self.parser = None
        self.lines: dict[int, int] = {}
        self.level = 0
        self.count = 0

    def _line(self) -> int | None:
        return self.parser.parser.CurrentLineNumber if self.parser is not None else None

    def start(self, tag, attrs):  # type: ignore[override]
        self.level += 1
        self.count += 1
        if self.level > MAX_XML_DEPTH:
            raise _Refused(f"elements are nested deeper than the limit of {MAX_XML_DEPTH} levels "
                           f"(a tree of at most {MAX_DEPTH} levels)", self._line())
        if self.count > MAX_XML_ELEMENTS:
            raise _Refused(f"the document has more than {MAX_XML_ELEMENTS} elements (the limit)", self._line())
        el = super().start(tag, attrs)
        line = self._line()
        if line is not None:
            self.lines[id(el)] = line
        return el

    def end(self, tag):  # type: ignore[override]
        self.level -= 1
        return super().end(tag)


def _as_text(text: "str | bytes") -> str:
    """The document as text: UTF-8 (or ASCII) only, within the size limit."""
    if len(text) > MAX_XML_CHARS:
        raise BtcppXmlError(f"the document has {len(text)} {'bytes' if isinstance(text, bytes) else 'characters'}: "
                            f"the limit is {MAX_XML_CHARS}")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise BtcppXmlError(f"the document is not UTF-8 (byte {exc.start})") from None
    text = text[1:] if text.startswith("\ufeff") else text
    m = _DECLARED.match(text)  # stops at the first `>`
    if m and m.group(1).lower() not in _ENCODINGS:
        raise BtcppXmlError(f"the document declares encoding={shorten(m.group(1))!r}: only UTF-8 (or ASCII) "
                            "behaviour tree files are read", 1)
    return text


def _parse_xml(text: "str | bytes") -> tuple[Element, dict[int, int]]:
    import defusedxml
    from defusedxml.ElementTree import XMLParser
    from xml.etree.ElementTree import ParseError as XmlParseError

    text = _as_text(text)
    builder = _LineBuilder()
    parser = XMLParser(target=builder, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    builder.parser = parser
    try:
        parser.feed(text)
        root = parser.close()
    except _Refused as exc:
        raise BtcppXmlError(*exc.args) from None
    except defusedxml.DTDForbidden as exc:
        raise BtcppXmlError(f"document type declarations are refused (<!DOCTYPE {shorten(str(exc.name))}>): they "
                            "can define entities (entity bombs) and external references, and a behaviour tree file "
                            "never needs them") from None
    except defusedxml.EntitiesForbidden as exc:
        raise BtcppXmlError(f"entity declarations are refused (entity {shorten(str(exc.name))!r}); "
                            "a behaviour tree file never needs them") from None
    except defusedxml.ExternalReferenceForbidden as exc:
        raise BtcppXmlError(f"external references are refused ({shorten(str(exc.sysid or exc.pubid))!r})") from None
    except defusedxml.DefusedXmlException as exc:
        raise BtcppXmlError(f"refused unsafe XML: {shorten(str(exc), 200)}") from None
    except XmlParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else None
        raise BtcppXmlError(f"malformed XML: {shorten(str(exc), 200)}", line) from None
    except ValueError as exc:  # expat refuses some encodings it cannot decode
        raise BtcppXmlError(f"cannot read the document: {shorten(str(exc), 200)}") from None
    return root, builder.lines


class _XmlReader:
    """Reads one parsed BT.CPP document into a tree: one method per element kind.

    SubTrees are expanded with the limits of a tree checked as the expansion
    goes (tokens and depth), so a SubTree that calls itself or fans out
    exponentially is refused at once, naming the SubTree.
    """

    def __init__(self, text: "str | bytes", catalogue: SkillCatalogue | None) -> None:
        self.root, self.lines = _parse_xml(text)
        self.catalogue = catalogue
        self.trees: dict[str, Element] = {}
        self.model: dict[str, str] = {}  # id -> kind
        self.descriptions: dict[str, str] = {}
        self.id_kinds: dict[str, str] = {}
        self.known_tags: list[str] = []
        self.tokens = 0  # tokens of the tree built so far (SubTrees expanded)

    def fail(self, msg: str, el: Element | None = None) -> BtcppXmlError:
        return BtcppXmlError(msg, self.lines.get(id(el)) if el is not None else None,
                             shorten(el.tag) if el is not None else None)

    # -- the document
    def read(self, tree_id: str | None) -> tuple[Node, SkillCatalogue | None]:
        self._check_root()
        for child in self.root:
            self._top_level(child)
        wanted = self._main_tree(tree_id)
        if self.catalogue is not None:
            self.id_kinds = {btcpp_id(s.name): s.kind for s in self.catalogue}
        else:
            self.id_kinds = dict(self.model)
        self.known_tags = list(_CONTROL_TAGS) + ["Action", "Condition", "SubTree"] + list(self.id_kinds)
        node = self._behavior_tree(self.trees[wanted], (wanted,), 1)
        return node, self._found_catalogue()

    def _check_root(self) -> None:
        root = self.root
        if root.tag != "root":
            raise self.fail(f"the document element is <{shorten(root.tag)}>, expected <root BTCPP_format=\"4\">", root)
        fmt = root.get("BTCPP_format")
        if fmt is not None and fmt != BTCPP_FORMAT:
            raise self.fail(f"BTCPP_format={shorten(fmt)!r} is not supported; only version 4 files are read", root)

    def _top_level(self, child: Element) -> None:
        if child.tag == "BehaviorTree":
            tid = child.get("ID") or ""
            if not tid and "" in self.trees:
                raise self.fail("several <BehaviorTree> elements without an ID", child)
            self.trees[tid] = child
        elif child.tag == "TreeNodesModel":
            for m in child:
                self._model_entry(m)
        else:
            raise self.fail(f"unexpected <{shorten(child.tag)}> under <root>"
                            f"{self._hint(child.tag, ('BehaviorTree', 'TreeNodesModel'))}", child)

    def _model_entry(self, m: Element) -> None:
        if m.tag not in ("Action", "Condition"):
            raise self.fail(f"<{shorten(m.tag)}> in the TreeNodesModel: llmgpbt trees have only Action and "
                            "Condition leaves", m)
        mid = m.get("ID")
        if not mid:
            raise self.fail(f"<{m.tag}> in the TreeNodesModel has no ID", m)
        self._check_name(mid, m)
        self.model[mid] = m.tag.lower()
        d = m.find("description")
        self.descriptions[mid] = (d.text or "").strip() if d is not None else ""

    def _main_tree(self, tree_id: str | None) -> str:
        trees = self.trees
        if not trees:
            raise self.fail("no <BehaviorTree> element", self.root)
        wanted = tree_id or self.root.get("main_tree_to_execute")
        if wanted is None:
            if len(trees) > 1:
                raise self.fail(f"several trees ({', '.join(sorted(trees))}) and no main_tree_to_execute", self.root)
            wanted = next(iter(trees))
        if wanted not in trees:
            raise self.fail(f"main tree {shorten(wanted)!r} not found{self._hint(wanted, trees)}; trees: "
                            f"{shorten(', '.join(sorted(trees)), 200)}", self.root)
        return wanted

    def _found_catalogue(self) -> SkillCatalogue | None:
        if not self.model:
            return None
        return SkillCatalogue(tuple(Skill(skill_name_of(i, k), k, self.descriptions.get(i, ""))
                                    for i, k in self.model.items()))

    # -- helpers
    @staticmethod
    def _hint(name: str, known) -> str:
        return did_you_mean(name, known) if len(name) <= MAX_NAME_CHARS else ""

    def _check_name(self, name: str, el: Element) -> None:
        if len(name) > MAX_NAME_CHARS:
            raise self.fail(f"node name {shorten(name)!r} is longer than the limit of {MAX_NAME_CHARS} characters", el)

    def _count(self, tokens: int, el: Element, stack: tuple[str, ...], level: int) -> None:
        self.tokens += tokens
        where = f" (expanding <SubTree ID={shorten(stack[-1])!r}>)" if len(stack) > 1 else ""
        if self.tokens > MAX_TOKENS:
            raise self.fail(f"the tree expands to more than {MAX_TOKENS} tokens (the limit){where}", el)
        if level > MAX_DEPTH:
            raise self.fail(f"the tree is nested deeper than the limit of {MAX_DEPTH} levels{where}", el)

    # -- elements
    def _behavior_tree(self, bt: Element, stack: tuple[str, ...], level: int) -> Node:
        kids = list(bt)
        if len(kids) != 1:
            raise self.fail(f"<BehaviorTree ID={shorten(bt.get('ID') or '')!r}> must have exactly one root node, "
                            f"has {len(kids)}", bt)
        return self._node(kids[0], stack, level)

    def _node(self, el: Element, stack: tuple[str, ...], level: int) -> Node:
        tag = el.tag
        if tag in ("Action", "Condition"):
            return self._explicit_leaf(el, stack, level)
        if tag == "SubTree":
            return self._subtree(el, stack, level)
        if tag in _NON_REACTIVE:
            raise self.fail(f"<{tag}> is BehaviorTree.CPP's non-reactive {tag.lower()}; llmgpbt trees are reactive "
                            f"(did you mean `{_NON_REACTIVE[tag]}`?)", el)
        if tag in _CONTROL_TAGS:
            return self._control(el, stack, level)
        if len(el):
            raise self.fail(f"unknown control node <{shorten(tag)}>{self._hint(tag, _CONTROL_TAGS)}; supported: "
                            f"{', '.join(_CONTROL_TAGS)}", el)
        self._count(1, el, stack, level)
        return self._leaf(tag, None, el)

    def _explicit_leaf(self, el: Element, stack: tuple[str, ...], level: int) -> Node:
        nid = el.get("ID")
        if not nid:
            raise self.fail(f"<{el.tag}> without an ID attribute", el)
        if len(el):
            raise self.fail(f"<{el.tag} ID={shorten(nid)!r}> is a leaf and cannot have children", el)
        self._count(1, el, stack, level)
        return self._leaf(nid, el.tag.lower(), el)

    def _subtree(self, el: Element, stack: tuple[str, ...], level: int) -> Node:
        sid = el.get("ID")
        if not sid or sid not in self.trees:
            raise self.fail(f"<SubTree ID={shorten(sid or '')!r}>: no such tree{self._hint(sid or '', self.trees)}",
                            el)
        if sid in stack:
            raise self.fail(f"<SubTree ID={shorten(sid)!r}> includes itself (through "
                            f"{shorten(' -> '.join(stack + (sid,)), 200)})", el)
        if len(stack) > MAX_SUBTREE_NESTING:
            raise self.fail(f"<SubTree ID={shorten(sid)!r}>: SubTrees are nested deeper than the limit of "
                            f"{MAX_SUBTREE_NESTING} levels", el)
        return self._behavior_tree(self.trees[sid], stack + (sid,), level)

    def _control(self, el: Element, stack: tuple[str, ...], level: int) -> Node:
        tag = el.tag
        if not len(el):
            raise self.fail(f"<{tag}> has no children", el)
        self._count(2, el, stack, level + 1)  # a control node and its `)`; its leaves are one level deeper
        children = tuple(self._node(k, stack, level + 1) for k in el)
        if tag == "ReactiveSequence":
            return Sequence(children)
        if tag == "ReactiveFallback":
            return Fallback(children)
        return self._parallel(el, children)

    def _parallel(self, el: Element, children: tuple[Node, ...]) -> Node:
        n = len(children)
        z = _int_attr(el, "success_count", n, self.fail)
        if z < 0:
            z = n
        f = _int_attr(el, "failure_count", 1, self.fail)
        if f < 0:
            f = n
        if not 1 <= z <= n:
            raise self.fail(f"<Parallel success_count={z}> must be between 1 and the number of children ({n})", el)
        if f != n - z + 1:
            raise self.fail(f"<Parallel success_count={z} failure_count={f}> with {n} children: llmgpbt's parallel "
                            f"fails when more than n - z children fail, i.e. failure_count must be {n - z + 1}", el)
        return Parallel(z, children)

    def _leaf(self, nid: str, kind: str | None, el: Element) -> Node:
        self._check_name(nid, el)
        if kind is None:
            kind = self.id_kinds.get(nid)
        if kind is None:
            id_part = f" ID={nid!r}" if el.tag in ("Action", "Condition") else ""
            raise self.fail(f"unknown node <{el.tag}>{id_part}: not a control node and not in the TreeNodesModel"
                            f"{self._hint(nid, self.known_tags)}", el)
        name = skill_name_of(nid, kind)
        if self.catalogue is not None and name not in self.catalogue:
            raise self.fail(f"skill {name!r} is not in the catalogue{self.catalogue.suggest(name)}", el)
        if self.id_kinds.get(nid, kind) != kind:
            raise self.fail(f"{nid!r} is a {self.id_kinds[nid]} in the TreeNodesModel but used as a {kind}", el)
        return Condition(name) if kind == "condition" else Action(name)


def read_btcpp_xml(text: "str | bytes", *, tree_id: str | None = None,
                   catalogue: SkillCatalogue | None = None) -> tuple[Node, SkillCatalogue | None]:
    """Read a BehaviorTree.CPP v4 XML document: ``(tree, catalogue from its TreeNodesModel or None)``.

    ``tree_id`` picks the ``<BehaviorTree>`` (default: ``main_tree_to_execute``,
    or the only tree).  ``catalogue`` (optional) names the known skills:
    leaves outside it are errors with a "did you mean".  The document is
    UTF-8 (or ASCII) within ``MAX_XML_CHARS``; the tree, SubTrees expanded,
    within the core's tree limits (tokens, depth, name length).
    """
    return _XmlReader(text, catalogue).read(tree_id)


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

