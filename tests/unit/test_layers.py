"""The import contract of the layers (docs/architecture.md): dependencies point one way.

core imports nothing of io, convert or cli; io nothing of convert or cli; convert nothing of cli. The
shared modules at the top (errors, defaults, options, system) import no layer at all. Every import
counts, also those inside functions (the package imports lazily to start fast).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "quatconv"
ORDER = ["core", "io", "convert", "cli"]
SHARED = {"errors", "defaults", "options", "system"}


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _layer(module: str) -> str | None:
    """'core', 'io', 'convert', 'cli', 'shared' or None (the package root: __init__, __main__)."""
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "quatconv":
        return None
    if parts[1] in ORDER:
        return parts[1]
    return "shared" if parts[1] in SHARED else None


def _imports(path: Path) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import; the package imports absolutely"
            base = node.module or ""
            if base == "quatconv":  # from quatconv import core, errors, ...
                found += [(node.lineno, f"quatconv.{alias.name}") for alias in node.names]
            else:
                found.append((node.lineno, base))
    return found


def _allowed(importer: str, imported: str) -> bool:
    if imported == "shared" or importer is None:
        return True
    if importer == "shared":
        return False
    return ORDER.index(imported) <= ORDER.index(importer)


def test_every_module_belongs_to_a_layer():
    unplaced = [
        p.relative_to(PACKAGE).as_posix()
        for p in _modules()
        if _layer(".".join(("quatconv", *p.relative_to(PACKAGE).with_suffix("").parts))) is None
        and p.name not in ("__init__.py", "__main__.py")
    ]
    assert not unplaced, f"modules outside the layers: {unplaced}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_imports_point_down_the_layers(path):
    module = ".".join(("quatconv", *path.relative_to(PACKAGE).with_suffix("").parts))
    importer = _layer(module)
    wrong = [
        f"{path.relative_to(PACKAGE)}:{line}: {importer} imports {name} ({_layer(name)})"
        for line, name in _imports(path)
        if _layer(name) is not None and not _allowed(importer, _layer(name))
    ]
    assert not wrong, "\n".join(wrong)


def test_the_contract_catches_an_upward_import(tmp_path):
    # The checker itself: a core module importing the CLI is reported.
    fake = tmp_path / "bad.py"
    fake.write_text("def f():\n    from quatconv.cli.main import cli\n")
    names = [name for _, name in _imports(fake)]
    assert names == ["quatconv.cli.main"]
    assert not _allowed("core", _layer(names[0]))
    assert not _allowed("shared", "core")
    assert _allowed("cli", "core") and _allowed("io", "io")
