"""The docstring examples of the I/O modules and the package run as written."""

from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize(
    "name",
    [
        "quatconv",
        "quatconv.csv_io",
        "quatconv.csv_fast",
        "quatconv.gltf_write",
        "quatconv.gltf_read",
        "quatconv.gltf_edit",
        "quatconv.meshes",
        "quatconv.pipeline",
        "quatconv.clip_ops",
        "quatconv.defaults",
        "quatconv.reduce",
        "quatconv.constant",
        "quatconv.batch",
        "quatconv.depfile",
    ],
)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
