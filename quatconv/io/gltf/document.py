"""GltfDocument: a glTF file's JSON exactly as parsed, its buffers' bytes, and where it came from.

The JSON stays verbatim, since an edit writes back everything it does not change: the document is a
facade that reads fields where they are needed rather than a model of the file. Every check here names
the input and the JSON pointer of the object at fault ("walk.glb: /accessors/3: ..."), so an error leads
straight to its place in the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeGuard, TypeVar

from quatconv.defaults import MAX_INPUT_SIZE
from quatconv.errors import InputDataError, quoted
from quatconv.io.atomic import staged_path
from quatconv.io.gltf.uris import sandboxed_path

_Key = TypeVar("_Key")


def is_integer(value: object) -> TypeGuard[int]:
    """value is a JSON integer: an int that is not a bool (JSON true and false parse as bool, an int).

    >>> is_integer(3), is_integer(True), is_integer(3.0)
    (True, False, False)
    """
    return isinstance(value, int) and not isinstance(value, bool)


def is_index(value: object, count: int) -> bool:
    """value is an index into a JSON array of count elements."""
    return is_integer(value) and 0 <= value < count


def is_key_of(value: object, table: Mapping[_Key, Any]) -> TypeGuard[_Key]:
    """value is a key of table; JSON arrays and objects (unhashable) never are, rather than a TypeError."""
    return isinstance(value, (str, int, float)) and not isinstance(value, bool) and value in table


@dataclass
class GltfDocument:
    """A parsed glTF file: its JSON, its buffers' bytes, and where it came from."""

    name: str
    json: dict[str, Any]
    buffers: list[bytes | memoryview]  # a GLB's BIN chunk is a view of the file's bytes, not a copy
    folder: Path | None
    binary: bool
    resources: list[Path] = field(default_factory=list)  # external files read (buffers; images on demand)
    max_input_size: int | None = MAX_INPUT_SIZE  # most bytes of each file it names (None: no limit)

    def at(self, pointer: str) -> str:
        """The prefix of a message about the object at pointer: "walk.glb: /nodes/2"."""
        return f"{self.name}: {pointer}"

    def items(self, key: str) -> list[Any]:
        """The top-level array key (empty if absent); anything but an array is a data error."""
        value = self.json.get(key, [])
        if not isinstance(value, list):
            raise InputDataError(self.at(f"/{key}") + f": expected an array, got {type(value).__name__}")
        return value

    def item(self, key: str, index: Any, pointer_from: str) -> dict[str, Any]:
        """The object /key/index that the field at pointer_from refers to: a bad index or a non-object
        there is a data error."""
        items = self.items(key)
        if not is_index(index, len(items)):
            raise InputDataError(
                f"{self.at(pointer_from)}: refers to {key} {quoted(index)}, but the file has {len(items)}"
            )
        item = items[index]
        if not isinstance(item, dict):
            raise InputDataError(f"{self.at(f'/{key}/{index}')}: expected an object")
        return item

    def integer(
        self,
        obj: dict[str, Any],
        key: str,
        pointer: str,
        *,
        minimum: int = 0,
        default: int | None = None,
    ) -> int:
        """The integer field key of the object at pointer, at least minimum (default when absent)."""
        value = obj.get(key, default)
        if value is None:
            raise InputDataError(f"{self.at(pointer)}: missing '{key}'")
        if not is_integer(value) or value < minimum:
            raise InputDataError(
                f"{self.at(pointer)}: '{key}' must be an integer >= {minimum}, got {quoted(value)}"
            )
        return value

    def resolve_uri(self, uri: str, pointer: str) -> Path:
        """The file a relative URI names, refused unless it stays inside the input's folder.

        Inside all_or_nothing() a file this run has written but not yet renamed into place is read from
        its temporary file: --verify of a .gltf reads the .bin written with it, not the one it replaces.
        """
        path = sandboxed_path(self.folder, uri, self.at(pointer))
        staged = staged_path(str(path))
        return path if staged == str(path) else Path(staged)

    def referenced_files(self) -> list[Path]:
        """Every file the document's buffers and images name, read or not: what a command that writes
        beside the input must not write over (a plot named like the model's texture)."""
        found: list[Path] = []
        for key in ("buffers", "images"):
            for index, item in enumerate(self.items(key)):
                uri = item.get("uri") if isinstance(item, dict) else None
                if not isinstance(uri, str) or uri.startswith("data:"):
                    continue
                try:
                    found.append(sandboxed_path(self.folder, uri, self.at(f"/{key}/{index}")))
                except InputDataError:
                    continue  # outside the folder or from a stream: never read, so never a target
        return found


def node_tree(doc: GltfDocument) -> tuple[list[int], list[list[int]], list[int]]:
    """(parent of each node, -1 for none; children of each node; the top nodes in order: the scene's,
    then any other node without a parent). A node with two parents, or in a cycle, is an error: the
    walks up and down the hierarchy need the trees glTF requires."""
    nodes = doc.items("nodes")
    parent = [-1] * len(nodes)
    children: list[list[int]] = [[] for _ in nodes]
    for index, node in enumerate(nodes):
        for child in node.get("children", []) if isinstance(node, dict) else []:
            if not (isinstance(child, int) and 0 <= child < len(nodes)):
                raise InputDataError(f"{doc.at(f'/nodes/{index}/children')}: {quoted(child)} is no node")
            if parent[child] != -1 or child == index:
                raise InputDataError(
                    f"{doc.at(f'/nodes/{index}/children')}: node {child} is already a child of node "
                    f"{parent[child] if child != index else index}; a glTF node has one parent at most"
                )
            parent[child] = index
            children[index].append(child)
    scenes = doc.items("scenes")
    scene = doc.json.get("scene", 0)
    listed_top = scenes[scene].get("nodes", []) if isinstance(scene, int) and 0 <= scene < len(scenes) else []
    top = list(
        dict.fromkeys(n for n in listed_top if isinstance(n, int) and 0 <= n < len(nodes) and parent[n] == -1)
    )
    seen = set(top)
    top += [n for n in range(len(nodes)) if parent[n] == -1 and n not in seen]
    reached, stack = 0, list(top)
    while stack:
        reached += 1
        stack += children[stack.pop()]
    if reached != len(nodes):
        on_loop = min(set(range(len(nodes))) - _below(top, children))
        raise InputDataError(
            f"{doc.at(f'/nodes/{on_loop}')}: the node is in a cycle of children; glTF nodes form trees"
        )
    return parent, children, top


def _below(top: list[int], children: list[list[int]]) -> set[int]:
    found, stack = set(top), list(top)
    while stack:
        for child in children[stack.pop()]:
            found.add(child)
            stack.append(child)
    return found
