"""The one tree-file reader: bounded, chunked, clear errors."""

import os
import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from llmgpbt import ConfigError
from llmgpbt.bt import MAX_LINE_BYTES, TreeLine, read_tree_lines, read_tree_text


def write(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


def test_lines_comments_blanks_bom_crlf(tmp_path):
    p = write(tmp_path, "t.txt", b"\xef\xbb\xbff( a? b )\r\n# a comment\n\n   s( x y )  \n  # indented comment\nz")
    assert read_tree_lines(p) == (TreeLine(1, "f( a? b )"), TreeLine(4, "s( x y )"), TreeLine(6, "z"))


@pytest.mark.parametrize("data", [b"", b"\n\n", b"# only a comment\n", b"\xef\xbb\xbf", b"   \n\t\n"])
def test_a_file_without_a_tree_is_an_error(tmp_path, data):
    with pytest.raises(ConfigError, match="holds no tree"):
        read_tree_lines(write(tmp_path, "e.txt", data))


def test_not_utf8_names_the_line(tmp_path):
    with pytest.raises(ConfigError, match=r"e.txt:2: .*not UTF-8"):
        read_tree_lines(write(tmp_path, "e.txt", b"s( a )\n\xff\xfe\n"))


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        read_tree_lines(tmp_path / "missing.txt")
    with pytest.raises(ConfigError, match="folder"):
        read_tree_lines(tmp_path)
    with pytest.raises(ConfigError, match="folder"):
        read_tree_text(tmp_path)


def test_long_line_is_refused_with_its_number(tmp_path):
    p = write(tmp_path, "l.txt", b"s( a )\n" + b"a " * (MAX_LINE_BYTES // 2 + 10) + b"\n")
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match=r"l.txt:2: the line is longer than the limit"):
        read_tree_lines(p)
    assert time.monotonic() - t0 < 1


def test_dev_zero_fails_fast():
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match="longer than the limit"):
        read_tree_lines("/dev/zero")
    with pytest.raises(ConfigError, match="larger than the limit"):
        read_tree_text("/dev/zero")
    assert time.monotonic() - t0 < 2


def test_huge_file_fails_before_reading(tmp_path):
    p = tmp_path / "huge.txt"
    with open(p, "wb") as fh:
        fh.truncate(1 << 30)  # sparse: 1 GB without writing it
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match="1073741824 bytes: the limit is"):
        read_tree_lines(p)
    with pytest.raises(ConfigError, match="the limit is"):
        read_tree_text(p)
    assert time.monotonic() - t0 < 0.5


def test_read_tree_text(tmp_path):
    assert read_tree_text(write(tmp_path, "x.xml", b"\xef\xbb\xbf<root/>\n")) == "<root/>\n"
    with pytest.raises(ConfigError, match="is empty"):
        read_tree_text(write(tmp_path, "e.xml", b"  \n"))
    with pytest.raises(ConfigError, match="14 bytes: the limit is 10"):
        read_tree_text(write(tmp_path, "b.txt", b"s( a b c d e )"), max_bytes=10)


_NOT_IN_A_LINE = "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029\ufeff"  # line breaks of str.splitlines, and a BOM
_LINE = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters=_NOT_IN_A_LINE), max_size=30)


@given(st.lists(_LINE, min_size=1, max_size=20), st.booleans(), st.sampled_from([b"\n", b"\r\n"]))
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_lines_property(tmp_path, lines, bom, newline):
    data = (b"\xef\xbb\xbf" if bom else b"") + newline.join(s.encode() for s in lines)
    p = tmp_path / "p.txt"
    p.write_bytes(data)
    expected = tuple(TreeLine(i + 1, s.strip()) for i, s in enumerate(lines)
                     if s.strip() and not s.strip().startswith("#"))
    if expected:
        assert read_tree_lines(p) == expected
    else:
        with pytest.raises(ConfigError, match="holds no tree"):
            read_tree_lines(p)
