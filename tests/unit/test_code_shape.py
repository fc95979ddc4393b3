"""No function of the package is longer than a screen: 80 lines of code (its docstring not counted).

ruff's C901 (make lint) holds complexity to 15; this holds length, which C901 does not see."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "quatconv"
MAX_LINES = 80


def code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the def to the end, less the docstring's."""
    total = (node.end_lineno or node.lineno) - node.lineno + 1
    first = node.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        total -= (first.end_lineno or first.lineno) - first.lineno + 1
    return total


def test_no_function_is_longer_than_a_screen():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and code_lines(node) > MAX_LINES:
                long.append(
                    f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}: {code_lines(node)} lines"
                )
    assert not long, "split these into named steps:\n" + "\n".join(long)


def test_the_count_leaves_out_the_docstring():
    source = 'def f():\n    """Doc.\n\n    More.\n    """\n    a = 1\n    return a\n'
    (node,) = ast.parse(source).body
    assert code_lines(node) == 3  # the def line and two statements
