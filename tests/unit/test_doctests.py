"""The docstring examples of the I/O modules and the package run as written."""

from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize(
    "name",
    [
        "quatconv",
        "quatconv.io.csv.reader",
        "quatconv.io.csv.fast",
        "quatconv.io.gltf.writer",
        "quatconv.io.gltf.reader",
        "quatconv.io.gltf.edit",
        "quatconv.io.gltf.meshes",
        "quatconv.convert.flow",
        "quatconv.core.clip_ops",
        "quatconv.defaults",
        "quatconv.core.reduce",
        "quatconv.core.static",
        "quatconv.cli.batch",
        "quatconv.cli.messages",
        "quatconv.io.depfile",
        "quatconv.system",
    ],
)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
