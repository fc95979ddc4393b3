"""The committed fixtures are exactly what fixtures/make_fixtures.py makes (they are made, not edited)."""

from __future__ import annotations

import importlib.util

from tests.paths import FIXTURES


def test_fixtures_match_their_generator():
    spec = importlib.util.spec_from_file_location("make_fixtures", FIXTURES / "make_fixtures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rendered = module.render()
    assert set(rendered) == {p.name for p in FIXTURES.iterdir() if p.suffix in (".csv", ".bvh")}
    for name, data in rendered.items():
        assert (FIXTURES / name).read_bytes() == data, (
            f"fixtures/{name} differs from make_fixtures.py's output"
        )
