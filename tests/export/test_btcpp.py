"""BehaviorTree.CPP v4 XML export/import: round trip, safety, clear errors."""

import pytest
from hypothesis import given, settings, strategies as st

from llmgpbt import ConfigError
from llmgpbt.bt import Action, Condition, Fallback, Parallel, Sequence, parse
from llmgpbt.export import BtcppXmlError, btcpp_id, from_btcpp_xml, read_btcpp_xml, skill_name_of, to_btcpp_xml
from llmgpbt.world import make_world

NAMES = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True) | st.sampled_from(["a-b", "x.y", "_x41", "9lives", "über"])


def _leaf():
    return st.builds(lambda n, c: Condition(n + "?") if c else Action(n), NAMES, st.booleans())


def _trees():
    def extend(children):
        kids = st.lists(children, min_size=1, max_size=4).map(tuple)
        return st.one_of(
            kids.map(Sequence), kids.map(Fallback),
            kids.flatmap(lambda k: st.integers(1, len(k)).map(lambda z: Parallel(z, k))))
    return st.recursive(_leaf(), extend, max_leaves=12)


def _consistent(tree) -> bool:
    from llmgpbt.bt import walk
    ids = {}
    for n in walk(tree):
        if isinstance(n, (Action, Condition)):
            if ids.setdefault(btcpp_id(n.name), n.name) != n.name:
                return False
    return True


@settings(max_examples=200, deadline=None)
@given(_trees(), st.booleans())
def test_round_trip_is_identity(tree, explicit):
    if not _consistent(tree):
        return
    assert from_btcpp_xml(to_btcpp_xml(tree, explicit=explicit)) == tree


@given(NAMES, st.sampled_from(["action", "condition"]))
def test_id_mapping_is_reversible(name, kind):
    full = name + "?" if kind == "condition" else name
    nid = btcpp_id(full)
    assert "?" not in nid
    assert skill_name_of(nid, kind) == full


def test_layout_and_nodes_model():
    world = make_world("office")
    xml = to_btcpp_xml("f( task_done? s( localise p1( up tuck ) ) )", world.catalogue)
    assert '<root BTCPP_format="4" main_tree_to_execute="MainTree">' in xml
    assert "<ReactiveFallback>" in xml and "<ReactiveSequence>" in xml
    assert '<Parallel success_count="1" failure_count="2">' in xml
    assert '<task_done name="task_done?" />' in xml
    assert '<Condition ID="have_block">' in xml and "<description>the robot is holding the cube.</description>" in xml
    node, cat = read_btcpp_xml(xml)
    assert node == parse("f( task_done? s( localise p1( up tuck ) ) )")
    assert cat is not None and set(cat.names) == set(world.catalogue.names)


def test_collision_is_refused():
    with pytest.raises(ConfigError, match="same BehaviorTree.CPP ID"):
        to_btcpp_xml(Sequence((Condition("x?"), Action("x"))))


DOC = '<root BTCPP_format="4"><BehaviorTree ID="M">{}</BehaviorTree>' \
      '<TreeNodesModel><Action ID="go"/><Condition ID="ok"/></TreeNodesModel></root>'


@pytest.mark.parametrize("body, match", [
    ("<ReactiveSequence><ok/><goo/></ReactiveSequence>", r"line 1: unknown node <goo>.*did you mean `go`"),
    ("<ReactiveSequense><ok/><go/></ReactiveSequense>", r"unknown control node <ReactiveSequense>.*did you mean `ReactiveSequence`"),
    ("<Sequence><ok/><go/></Sequence>", r"non-reactive.*did you mean `ReactiveSequence`"),
    ('<Parallel success_count="1" failure_count="1"><go/><go/></Parallel>', r"failure_count must be 2"),
    ('<Parallel success_count="x"><go/></Parallel>', r"not an integer"),
    ("<ReactiveFallback/>", r"has no children"),
    ('<Action ID="ok"/>', r"Condition in the TreeNodesModel|condition in the TreeNodesModel"),
])
def test_bad_trees_have_clear_errors(body, match):
    with pytest.raises(BtcppXmlError, match=match):
        from_btcpp_xml(DOC.format(body))


def test_error_line_numbers():
    xml = '<root BTCPP_format="4">\n<BehaviorTree ID="M">\n<ReactiveSequence>\n<ok/>\n<nope/>\n</ReactiveSequence>\n' \
          '</BehaviorTree>\n<TreeNodesModel><Action ID="go"/><Condition ID="ok"/></TreeNodesModel></root>'
    with pytest.raises(BtcppXmlError) as info:
        from_btcpp_xml(xml)
    assert info.value.line == 5 and info.value.element == "nope"


def test_catalogue_checks_skills():
    cat = make_world("office").catalogue
    xml = '<root BTCPP_format="4"><BehaviorTree ID="M"><Action ID="locallise"/></BehaviorTree></root>'
    with pytest.raises(BtcppXmlError, match="did you mean `localise`"):
        from_btcpp_xml(xml, catalogue=cat)


def test_subtrees_and_main_tree():
    xml = ('<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main"><ReactiveSequence>'
           '<Action ID="a"/><SubTree ID="Sub"/></ReactiveSequence></BehaviorTree>'
           '<BehaviorTree ID="Sub"><Condition ID="c"/></BehaviorTree></root>')
    assert from_btcpp_xml(xml) == Sequence((Action("a"), Condition("c?")))
    with pytest.raises(BtcppXmlError, match="not found"):
        from_btcpp_xml(xml, tree_id="Mian")


@pytest.mark.parametrize("text, match", [
    ("<root><BehaviorTree ID='M'><a></BehaviorTree></root>", "malformed XML"),
    ("", "malformed XML"),
    ("<?xml version='1.0'?>\n<!DOCTYPE r [<!ENTITY a 'aaaaaaaaaa'><!ENTITY b '&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;'>"
     "<!ENTITY c '&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;'>]>\n<root>&c;</root>", "DOCTYPE r.*entity bombs"),
    ("<?xml version='1.0'?>\n<!DOCTYPE r [<!ENTITY x SYSTEM 'file:///etc/passwd'>]>\n<root>&x;</root>",
     "refused"),
    ("<?xml version='1.0'?>\n<!DOCTYPE root SYSTEM 'http://example.invalid/bt.dtd'>\n<root/>", "external references"),
    ('<root BTCPP_format="3"><BehaviorTree ID="M"><a/></BehaviorTree></root>', "only version 4"),
    ('<root BTCPP_format="4"/>', "no <BehaviorTree>"),
])
def test_unsafe_or_malformed_xml_is_refused(text, match):
    with pytest.raises(BtcppXmlError, match=match):
        from_btcpp_xml(text)
