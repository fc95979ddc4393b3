"""The docstring examples of the package, of every module that holds a public name, and of the I/O
modules run as written."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "quatconv",
    # Every module that holds a name of quatconv.__all__ (tests/unit/test_public_api.py checks the list).
    "quatconv.errors",
    "quatconv.core.model",
    "quatconv.core.rotations",
    "quatconv.core.interpolate",
    "quatconv.core.reduce",
    "quatconv.io.csv.reader",
    "quatconv.io.gltf.reader",
    "quatconv.io.gltf.writer",
    "quatconv.io.bvh.reader",
    "quatconv.convert.flow",
    "quatconv.convert.report",
    "quatconv.options",
    # Others with examples.
    "quatconv.io.csv.fast",
    "quatconv.io.gltf.uris",
    "quatconv.io.gltf.document",
    "quatconv.io.gltf.edit",
    "quatconv.io.gltf.meshes",
    "quatconv.core.clip_ops",
    "quatconv.defaults",
    "quatconv.core.static",
    "quatconv.cli.batch",
    "quatconv.convert.many",
    "quatconv.cli.messages",
    "quatconv.io.depfile",
    "quatconv.system",
    "quatconv.core.skeleton",
    "quatconv.io.gltf.figure",
    "quatconv.convert.sources",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
