"""Issue-12 XML import: deep nesting, SubTree blow-ups and cycles, foreign encodings, huge attributes, fuzz.

Each case is a :class:`BtcppXmlError` (or exit 2 on the command line) with a
clear message, in bounded time; nothing recurses past the limits.
"""

from __future__ import annotations

import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from llmgpbt.bt import MAX_DEPTH, MAX_NAME_CHARS, MAX_TOKENS, size
from llmgpbt.cli import main
from llmgpbt.export import BtcppXmlError, from_btcpp_xml, to_btcpp_xml

MODEL = '<TreeNodesModel><Action ID="up"/><Action ID="down"/><Condition ID="ok"/></TreeNodesModel>'


def doc(*trees: str, main_tree: str = "T0") -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4" main_tree_to_execute="{main_tree}">'
            + "".join(trees) + MODEL + "</root>")


def tree(tid: str, body: str) -> str:
    return f'<BehaviorTree ID="{tid}">{body}</BehaviorTree>'


def refused(text, match: str, limit: float = 2.0) -> BtcppXmlError:
    start = time.monotonic()
    with pytest.raises(BtcppXmlError, match=match) as info:
        from_btcpp_xml(text)
    assert time.monotonic() - start < limit
    assert len(str(info.value)) < 1000
    return info.value


def nested(levels: int) -> str:
    tags = ["ReactiveSequence" if i % 2 == 0 else "ReactiveFallback" for i in range(levels)]
    return "".join(f"<{t}>" for t in tags) + "<up/>" + "".join(f"</{t}>" for t in reversed(tags))


def test_deep_enough_is_read():
    node = from_btcpp_xml(doc(tree("T0", nested(MAX_DEPTH - 1))))
    assert size(node) == MAX_DEPTH


@pytest.mark.parametrize("levels", [MAX_DEPTH + 5, 495, 5000, 100_000])
def test_deep_nesting_is_refused(levels):
    refused(doc(tree("T0", nested(levels))), "nested deeper than the limit")


def fan_out(levels: int) -> str:
    trees = [tree(f"T{i}", f'<ReactiveSequence><SubTree ID="T{i + 1}"/><SubTree ID="T{i + 1}"/></ReactiveSequence>')
             for i in range(levels)]
    trees.append(tree(f"T{levels}", "<up/>"))
    return doc(*trees)


@pytest.mark.parametrize("levels", [20, 40])
def test_subtree_fan_out_fails_fast_naming_the_subtree(levels):
    text = fan_out(levels)
    if levels == 20:
        assert len(text) < 3000  # the 2.3 kB file of the report
    # 20 levels pass the token limit, 40 the SubTree nesting limit first: both name the SubTree
    err = refused(fan_out(levels), rf"(expands to more than {MAX_TOKENS} tokens|SubTrees are nested deeper).*"
                  if levels == 40 else rf"expands to more than {MAX_TOKENS} tokens", limit=1.0)
    assert "SubTree ID='T" in str(err)


def test_small_fan_out_expands():
    assert size(from_btcpp_xml(fan_out(5))) == 2**5 + (2**5 - 1)


@pytest.mark.parametrize("trees, match", [
    ([tree("T0", '<SubTree ID="T0"/>')], r"<SubTree ID='T0'> includes itself"),
    ([tree("T0", '<ReactiveSequence><up/><SubTree ID="A"/></ReactiveSequence>'),
      tree("A", '<ReactiveFallback><ok/><SubTree ID="B"/></ReactiveFallback>'),
      tree("B", '<SubTree ID="A"/>')], r"<SubTree ID='A'> includes itself \(through T0 -> A -> B -> A\)"),
])
def test_subtree_cycles(trees, match):
    refused(doc(*trees), match)


def test_long_subtree_chain():
    chain = [tree(f"T{i}", f'<SubTree ID="T{i + 1}"/>') for i in range(200)] + [tree("T200", "<up/>")]
    refused(doc(*chain), "SubTrees are nested deeper than the limit")


@pytest.mark.parametrize("encoding", ["UTF-7", "utf-16", "ISO-8859-1", "Shift_JIS", "x" * 5000])
def test_foreign_encoding_declarations_are_refused(encoding):
    text = f'<?xml version="1.0" encoding="{encoding}"?><root BTCPP_format="4">' + tree("M", "<up/>") + \
        MODEL + "</root>"
    err = refused(text, "only UTF-8")
    assert len(str(err)) < 300
    refused(text.encode("ascii"), "only UTF-8")


def test_bytes_must_be_utf8():
    refused(doc(tree("T0", "<up/>")).encode("utf-16"), "not UTF-8")
    assert from_btcpp_xml(b"\xef\xbb\xbf" + doc(tree("T0", "<up/>")).encode()) is not None


@pytest.mark.parametrize("megabytes", [1, 50])
def test_huge_attribute_is_never_printed_back(megabytes):
    name = "a" * (megabytes * 1_000_000)
    err = refused(doc(tree("T0", f'<Action ID="{name}"/>')), "limit", limit=5.0)
    assert name[:200] not in str(err)


def test_long_names_are_refused():
    name = "b" * (MAX_NAME_CHARS + 1)
    refused(doc(tree("T0", f'<ReactiveSequence><{name}/><up/></ReactiveSequence>')), "longer than the limit")
    refused(doc(tree("T0", "<up/>")).replace('<Condition ID="ok"/>', f'<Condition ID="{name}"/>'),
            "longer than the limit")


def test_cli_import_refusals(tmp_path, capsys):
    cases = {"deep.xml": doc(tree("T0", nested(495))), "fan.xml": fan_out(40),
             "utf7.xml": '<?xml version="1.0" encoding="UTF-7"?><root/>'}
    for name, text in cases.items():
        p = tmp_path / name
        p.write_text(text)
        start = time.monotonic()
        code = main(["import", str(p)])
        captured = capsys.readouterr()
        assert code == 2 and "Traceback" not in captured.err, captured.err
        assert time.monotonic() - start < 5


# -- fuzz -------------------------------------------------------------------------------

_PIECES = st.sampled_from([
    "<root>", "</root>", '<root BTCPP_format="4">', '<BehaviorTree ID="T0">', "</BehaviorTree>",
    '<BehaviorTree ID="A">', "<ReactiveSequence>", "</ReactiveSequence>", "<ReactiveFallback>",
    "</ReactiveFallback>", '<Parallel success_count="1" failure_count="2">', "</Parallel>", "<up/>", "<down/>",
    "<ok/>", '<SubTree ID="A"/>', '<SubTree ID="T0"/>', '<Action ID="up"/>', '<Condition ID="ok"/>', MODEL,
    "<Sequence>", "</Sequence>", "<!DOCTYPE x>", "&amp;", "&x;", "<?xml version='1.0' encoding='UTF-7'?>",
    "<", ">", "/", '"', "x" * 300, "\x00", "\ufeff", " ", "\n",
])


@given(st.lists(_PIECES, max_size=40).map("".join) | st.text(max_size=300))
@settings(max_examples=800, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_fuzz_the_importer(text):
    for data in (text, text.encode("utf-8", "surrogatepass")):
        try:
            from_btcpp_xml(data)
        except BtcppXmlError:
            pass


_TAGS = st.sampled_from(["ReactiveSequence", "ReactiveFallback", "Parallel", "Sequence", "Foo", "Action"])


@given(st.lists(_TAGS, min_size=100, max_size=3000), st.sampled_from(["<up/>", '<SubTree ID="T0"/>', "", "x" * 10**5]),
       st.integers(0, 300_000))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_fuzz_deep_and_huge(tags, inner, pad):
    body = "".join(f"<{t}>" for t in tags) + inner + "".join(f"</{t}>" for t in reversed(tags))
    text = doc(tree("T0", body)) + " " * pad
    start = time.monotonic()
    try:
        from_btcpp_xml(text)
    except BtcppXmlError as exc:
        assert len(str(exc)) < 1000
    assert time.monotonic() - start < 2


@given(st.integers(1, 40), st.integers(0, 2**32))
@settings(max_examples=100, deadline=None)
def test_fuzz_mutated_exports(n, seed):
    import random

    from llmgpbt.bt import random_tokens, split_leaves

    rng = random.Random(seed)
    tokens = random_tokens(min(n, 15), split_leaves(["up", "down", "ok?"]), rng, p_parallel=0.3)
    text = to_btcpp_xml(" ".join(tokens))
    assert from_btcpp_xml(text) is not None
    for _ in range(5):
        i = rng.randrange(len(text))
        j = min(len(text), i + rng.randrange(1, 30))
        mutated = text[:i] + text[j:i:-1] + text[j:]
        try:
            from_btcpp_xml(mutated)
        except BtcppXmlError:
            pass
