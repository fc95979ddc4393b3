"""core's error messages speak API, not CLI: no flag spellings, and every parameter they name is listed.

A library caller of `quatconv.core` never typed --sort; a core message names a parameter as code between
backticks (`sort=True`, `max_keys=N`) and lists it in the error's params, and the CLI says it as a flag
(cli/messages.py, tested in tests/unit/cli/test_messages.py). Docstrings and comments may mention flags.
"""

from __future__ import annotations

import ast
import builtins
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[3] / "quatconv" / "core"
FLAG = re.compile(r"--[a-z]")
MENTION = re.compile(r"`(\w+)(?:=[^`]*)?`")


@dataclass
class Raised:
    """One exception constructor call in core (or a raise of something else)."""

    where: str
    exception: str  # the class called, e.g. "TimeError"
    texts: list[str]  # its string literals; an f-string's replacement fields read as {}
    params: tuple[str, ...] | None  # the literal params=(...); () when computed (params=exc.params)


def _text(node: ast.AST) -> str | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr):
        return "".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)
    return None


def _texts(root: ast.AST) -> list[str]:
    """The string literals under root, an f-string as one (not also its parts)."""
    inner = {id(n) for f in ast.walk(root) if isinstance(f, ast.JoinedStr) for n in ast.walk(f) if n is not f}
    return [t for n in ast.walk(root) if id(n) not in inner and (t := _text(n)) is not None]


def _called(node: ast.AST) -> str:
    if not isinstance(node, ast.Call):
        return ""
    return node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")


def _params(call: ast.AST) -> tuple[str, ...] | None:
    for keyword in getattr(call, "keywords", ()):
        if keyword.arg == "params":
            try:
                return tuple(ast.literal_eval(keyword.value))
            except ValueError:  # computed: a re-wrap passes params=exc.params on
                return ()
    return None


def raised_in_core() -> list[Raised]:
    """Every call of a class named *Error, *Exception or *Warning, and every raise of anything else."""
    found = []
    for path in sorted(CORE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if _called(node).endswith(("Error", "Exception", "Warning")):
                root = node
            elif (
                isinstance(node, ast.Raise)
                and node.exc is not None
                and not _called(node.exc).endswith("Error")
            ):
                root = node.exc
            else:
                continue
            texts = _texts(root)
            where = f"{path.relative_to(CORE.parent).as_posix()}:{node.lineno}"
            found.append(Raised(where, _called(root), texts, _params(root)))
    return found


def test_the_scan_sees_core_errors():
    raised = raised_in_core()
    assert len(raised) > 50
    assert any(r.exception == "TimeError" and r.params == ("sort",) for r in raised)


def test_no_core_error_message_spells_a_cli_flag():
    flagged = [f"{r.where}: {t!r}" for r in raised_in_core() for t in r.texts if FLAG.search(t)]
    assert not flagged, "core errors name flags; say the parameter as `name=VALUE`:\n" + "\n".join(flagged)


def test_every_parameter_a_core_error_names_is_in_its_params():
    # An unlisted `name` would reach the CLI with its backticks, not as a flag. Python's own exceptions
    # (ValueError for a bad argument) have no params: the CLI checks its options before calling core.
    unlisted = [
        f"{r.where}: {r.exception} names `{name}`, params={r.params}"
        for r in raised_in_core()
        if not hasattr(builtins, r.exception)
        for t in r.texts
        for name in MENTION.findall(t)
        if name not in (r.params or ())
    ]
    assert not unlisted, "\n".join(unlisted)


def test_the_scan_catches_a_flag_and_an_unlisted_parameter(tmp_path, monkeypatch):
    (tmp_path / "core").mkdir()
    (tmp_path / "core" / "bad.py").write_text(
        "def f(n):\n"
        "    raise ValueError(f'{n} keys: raise it with ' '--max-keys N')\n"
        "def g():\n"
        "    raise InputDataError('pass `sort=True`', params=('duplicates',))\n"
    )
    monkeypatch.setattr(sys.modules[__name__], "CORE", tmp_path / "core")
    flag, unlisted = raised_in_core()
    assert (flag.where, flag.exception, flag.texts) == (
        "core/bad.py:2",
        "ValueError",
        ["{} keys: raise it with --max-keys N"],
    )
    assert (unlisted.exception, unlisted.params) == ("InputDataError", ("duplicates",))
    with pytest.raises(AssertionError, match=r"core/bad\.py:2"):
        test_no_core_error_message_spells_a_cli_flag()
    with pytest.raises(AssertionError, match=r"core/bad\.py:4: InputDataError names `sort`"):
        test_every_parameter_a_core_error_names_is_in_its_params()
