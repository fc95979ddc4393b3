"""The fast tiers start no process: no file under tests/unit or tests/cli, nor any tests/ module they
import, nor the fixture layer they run under (tests/conftest.py) imports what starts one or calls os to do
it, and none of them asks for the Node-backed fixtures by name. Read with ast; nothing is imported.

tests/conftest.py does start the validator and three.js (tests/validator.py, tests/consumer.py), but
only from the fixtures in CONFTEST_STARTERS, which a unit or cli test reaches only through
conftest.checks(): when Node is installed or QUATCONV_REQUIRE_NODE=1. tests/e2e is where processes belong.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

from tests.paths import TESTS

PROCESS_MODULES = {"subprocess", "multiprocessing", "pty", "pexpect", "concurrent.futures.process"}
PROCESS_NAMES = {"ProcessPoolExecutor", "create_subprocess_exec", "create_subprocess_shell"}
OS_STARTS = ("system", "popen", "fork", "forkpty", "spawn", "exec", "posix_spawn")
NODE_FIXTURES = {"validator", "three_player"}
# The conftest functions that may reach a module that starts a process: the two session fixtures that
# start Node, and the autouse check that asks for them once checks() has said so.
CONFTEST_STARTERS = {"validator", "three_player", "_validate_written_gltf"}
FAST_FILES = sorted((TESTS / "unit").rglob("*.py")) + sorted((TESTS / "cli").rglob("*.py"))
CONFTESTS = [TESTS / "conftest.py", *(p for p in FAST_FILES if p.name == "conftest.py")]


@functools.cache
def parse(path: Path) -> ast.Module:
    """The file's tree, parsed once for all the checks here (they read it and never change it)."""
    return ast.parse(path.read_text(), str(path))


def names_imported(node: ast.AST) -> list[str]:
    """The modules (and module.name for a from-import) an import statement names."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
        return [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
    return []


def statements(tree: ast.AST, top_level_only: bool) -> list[ast.AST]:
    return list(tree.body) if top_level_only else list(ast.walk(tree))


def module_file(name: str) -> Path | None:
    """The file of a tests.* module (tests.a.b: tests/a/b.py or tests/a/b/__init__.py), else None."""
    if name.split(".")[0] != "tests":
        return None
    base = TESTS.parent.joinpath(*name.split("."))
    return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.exists()), None)


def starts(tree: ast.AST, where: Path, top_level_only: bool = False) -> list[str]:
    """What in tree starts a process: an import of a process module or name, an os call that starts one."""
    found = []
    for node in statements(tree, top_level_only):
        for name in names_imported(node):
            parts = name.split(".")
            if (
                any(".".join(parts[: i + 1]) in PROCESS_MODULES for i in range(len(parts)))
                or parts[-1] in PROCESS_NAMES
                or (parts[0] == "os" and len(parts) > 1 and parts[-1].startswith(OS_STARTS))
            ):
                found.append(f"{where}:{node.lineno}: imports {name}")
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id == "os"
            and node.attr.startswith(OS_STARTS)
        ):
            found.append(f"{where}:{node.lineno}: calls os.{node.attr}")
    return found


def helpers_imported(tree: ast.AST, top_level_only: bool = False) -> set[Path]:
    """The files of the tests/ modules tree imports."""
    return {
        path
        for node in statements(tree, top_level_only)
        for name in names_imported(node)
        if (path := module_file(name)) is not None
    }


def closure(paths: set[Path]) -> set[Path]:
    """paths and every tests/ module they import, transitively."""
    seen: set[Path] = set()
    todo = list(paths)
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(helpers_imported(parse(path)))
    return seen


def starts_in(paths: set[Path]) -> list[str]:
    return [problem for path in sorted(closure(paths)) for problem in starts(parse(path), path)]


def node_fixtures_asked(tree: ast.AST, where: Path) -> list[str]:
    """Functions that take a Node fixture as a parameter, and getfixturevalue calls that ask for one."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            found += [
                f"{where}:{node.lineno}: {node.name} takes {arg.arg}"
                for arg in node.args.args + node.args.kwonlyargs
                if arg.arg in NODE_FIXTURES
            ]
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "getfixturevalue"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and node.args[0].value in NODE_FIXTURES
        ):
            found.append(f"{where}:{node.lineno}: getfixturevalue({node.args[0].value!r})")
    return found


def test_no_unit_or_cli_file_starts_a_process():
    names = {p.relative_to(TESTS).as_posix() for p in FAST_FILES}
    assert {"unit/core/test_rotations.py", "cli/test_convert.py", "cli/runner.py"} <= names
    assert starts_in(set(FAST_FILES)) == []


def test_no_unit_or_cli_file_asks_for_node():
    assert [found for path in FAST_FILES for found in node_fixtures_asked(parse(path), path)] == []


def test_the_fixture_layer_loads_nothing_that_starts_a_process():
    for conftest in CONFTESTS:
        tree = parse(conftest)
        assert starts(tree, conftest, top_level_only=True) == []
        assert starts_in(helpers_imported(tree, top_level_only=True)) == []


def test_the_root_conftest_starts_node_only_from_the_node_fixtures():
    path = TESTS / "conftest.py"
    tree = parse(path)
    starters = {
        function.name
        for function in ast.walk(tree)
        if isinstance(function, ast.FunctionDef)
        and (starts(function, path) or starts_in(helpers_imported(function)))
    }
    assert starters == CONFTEST_STARTERS
    # ... and no function there takes a Node fixture as a parameter: they are asked for after checks().
    assert [found for found in node_fixtures_asked(tree, path) if "takes" in found] == []


def test_the_check_sees_a_process():
    # The same probes on the e2e helpers: the empty lists above mean something.
    assert starts_in({TESTS / "processes.py"}) and starts_in({TESTS / "validator.py"})
    assert starts_in({TESTS / "e2e" / "test_batch.py"})  # through tests.processes
    e2e_conftest_use = parse(TESTS / "e2e" / "test_gltf_errors.py")
    assert node_fixtures_asked(e2e_conftest_use, TESTS / "e2e" / "test_gltf_errors.py")
    tree = parse(TESTS / "conftest.py")
    assert {
        f.name for f in ast.walk(tree) if isinstance(f, ast.FunctionDef) and starts_in(helpers_imported(f))
    } == (CONFTEST_STARTERS - {"_validate_written_gltf"}) | {"_validate_written_gltf"}
