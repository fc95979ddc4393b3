"""quatconv's public names: each resolves, is documented with an example, and is all that dir() shows."""

from __future__ import annotations

import importlib
import inspect
import re
import types
from pathlib import Path

import pytest

import quatconv
from tests.unit.test_doctests import MODULES

NAMES = [name for name in quatconv.__all__ if name != "__version__"]
API_PAGE = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def test_dir_is_all():
    assert dir(quatconv) == quatconv.__all__
    assert quatconv.__all__ == sorted(quatconv.__all__)
    assert len(set(quatconv.__all__)) == len(quatconv.__all__)


def test_version():
    assert isinstance(quatconv.__version__, str)


@pytest.mark.parametrize("name", NAMES)
def test_name_resolves(name):
    value = getattr(quatconv, name)
    # The lazy import gives the very object of the module the name comes from.
    module = quatconv._SUBMODULES.get(name) or quatconv._MODULE_OF[name]
    expected = importlib.import_module(module)
    assert value is (expected if isinstance(value, types.ModuleType) else getattr(expected, name))


@pytest.mark.parametrize("name", NAMES)
def test_documented_with_an_example(name):
    value = getattr(quatconv, name)
    doc = inspect.cleandoc(value.__doc__ or "")  # its own, not one inherited (inspect.getdoc would)
    assert doc, f"quatconv.{name} has no docstring"
    if isinstance(value, types.ModuleType):
        return
    assert inspect.isclass(value) or inspect.isfunction(value)
    assert "\nExamples\n--------\n" in doc, f"quatconv.{name}: no Examples section"
    assert ">>> " in doc.split("\nExamples\n--------\n", 1)[1], f"quatconv.{name}: no example in Examples"


@pytest.mark.parametrize("name", NAMES)
def test_examples_are_run(name):
    """The module that defines each name has its doctests run by test_doctests."""
    value = getattr(quatconv, name)
    module = value.__name__ if isinstance(value, types.ModuleType) else value.__module__
    assert module in MODULES


def test_unknown_name():
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        quatconv.nothing  # noqa: B018


def test_api_page_lists_the_names():
    """docs/api.md's table of public names holds each name of __all__ once, and nothing else."""
    text = API_PAGE.read_text()
    table = text[text.index("| group | names |") :].split("\n\n", 1)[0]  # the first table only
    rows = [line for line in table.splitlines() if line.startswith("| ")][1:]
    cells = [row.split("|")[2] for row in rows]  # | group | names |
    listed = [name.removeprefix("quatconv.") for cell in cells for name in re.findall(r"`([^`]+)`", cell)]
    assert sorted(listed) == NAMES
