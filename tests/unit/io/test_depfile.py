"""quatconv.io.depfile: make's escaping of paths and the rules of a depfile (convert --depfile runs in
tests/e2e/test_check_depfile.py)."""

from __future__ import annotations

import pytest

from quatconv.io.depfile import dependency_rules, escape_make_path


def test_make_escaping():
    assert escape_make_path("a b#c$d") == "a\\ b\\#c$$d"
    assert escape_make_path("dir\\ x") == "dir\\\\\\ x"  # a backslash before a space is doubled
    with pytest.raises(ValueError, match="line break"):
        escape_make_path("a\nb")
    with pytest.raises(ValueError, match="a colon"):
        escape_make_path("c:/anim.csv")
    with pytest.raises(ValueError, match="a percent sign"):
        escape_make_path("walk%1.glb")
    assert dependency_rules([("o.glb", ["i.csv"])]) == "o.glb: i.csv\n"
