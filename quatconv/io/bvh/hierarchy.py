"""The HIERARCHY section of a BVH file -> its nodes, in file order, each error naming its line.

    HIERARCHY
    ROOT Hips                      a ROOT (several may follow one another), named by the rest of the line
    {
        OFFSET 0 0 0               three numbers: the translation from the parent, in the file's unit
        CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
        JOINT Chest                a JOINT inside a ROOT or JOINT, the same way
        { ... }
        End Site                   a leaf: an OFFSET and nothing else
        { OFFSET 0 5.2 0 }
    }
    MOTION

OFFSET and CHANNELS come once per node, in either order, before or after its children; CHANNELS gives
its count and then that many names, each channel at most once; a "{" may end the line that names the
node. The hierarchy ends at MOTION, with every brace closed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from quatconv.errors import InputDataError, quoted
from quatconv.io.bvh.model import CHANNEL_NAMES, CHANNELS, BvhNode, NodeKind
from quatconv.io.bvh.text import BvhSource, number

KEYWORDS = "ROOT, JOINT, End Site, OFFSET, CHANNELS, '{', '}' or MOTION"


@dataclass
class _Open:
    """A node being read: what it has said so far."""

    kind: NodeKind
    name: str | None
    parent: int
    line: int
    braced: bool = False
    offset: tuple[float, float, float] | None = None
    channels: tuple[str, ...] | None = None
    children: int = 0


@dataclass
class _Reader:
    src: BvhSource
    nodes: list[BvhNode | None] = field(default_factory=list)
    open: list[tuple[int, _Open]] = field(default_factory=list)  # (index in nodes, node), outermost first
    names: dict[str, int] = field(default_factory=dict)  # joint name -> its line

    def what(self, node: _Open) -> str:
        if node.name is None:
            parent = self.open[-2][1].name if len(self.open) > 1 else None
            return f"the End Site of joint {quoted(parent)}" if parent else "an End Site"
        return f"{'root' if node.kind == 'ROOT' else 'joint'} {quoted(node.name)}"

    def current(self, line: int, keyword: str) -> _Open:
        """The innermost open node, which a keyword belongs to; an error outside any node."""
        if not self.open:
            raise InputDataError(f"{self.src.at(line)}: {keyword} outside any ROOT {{ ... }}")
        node = self.open[-1][1]
        if not node.braced:
            raise InputDataError(
                f"{self.src.at(line)}: expected '{{' to open {self.what(node)} (line {node.line}), found {keyword}"
            )
        return node

    def start(self, line: int, kind: NodeKind, name: str | None, braced: bool) -> None:
        if kind == "ROOT" and self.open:
            raise InputDataError(
                f"{self.src.at(line)}: ROOT inside {self.what(self.current(line, 'ROOT'))} (line "
                f"{self.open[-1][1].line}): a '}}' is missing before it"
            )
        parent = -1
        if kind != "ROOT":
            container = self.current(line, "JOINT" if kind == "JOINT" else "End Site")
            if container.kind == "End Site":
                raise InputDataError(f"{self.src.at(line)}: an End Site has no children, found {kind}")
            container.children += 1
            parent = self.open[-1][0]
        if name is not None:
            if name in self.names:
                raise InputDataError(
                    f"{self.src.at(line)}: joint name {quoted(name)} is used twice (first at line "
                    f"{self.names[name]}); joint names must be unique"
                )
            self.names[name] = line
        self.nodes.append(None)  # filled in when the node closes
        self.open.append((len(self.nodes) - 1, _Open(kind, name, parent, line, braced)))

    def brace(self, line: int) -> None:
        if not self.open or self.open[-1][1].braced:
            raise InputDataError(f"{self.src.at(line)}: '{{' does not follow ROOT, JOINT or End Site")
        self.open[-1][1].braced = True

    def close(self, line: int) -> None:
        if not self.open:
            raise InputDataError(f"{self.src.at(line)}: unbalanced '}}': no ROOT, JOINT or End Site is open")
        index, node = self.open[-1]
        self.current(line, "'}'")
        if node.offset is None:
            raise InputDataError(f"{self.src.at(line)}: {self.what(node)} (line {node.line}) has no OFFSET")
        if node.channels is None and node.kind != "End Site":
            raise InputDataError(f"{self.src.at(line)}: {self.what(node)} (line {node.line}) has no CHANNELS")
        self.open.pop()
        self.nodes[index] = BvhNode(
            node.kind, node.name, node.parent, node.offset, node.channels or (), node.line
        )

    def offset(self, line: int, words: list[str]) -> None:
        node = self.current(line, "OFFSET")
        what = f"OFFSET of {self.what(node)}"
        if node.offset is not None:
            raise InputDataError(f"{self.src.at(line)}: a second {what}")
        if len(words) != 4:
            raise InputDataError(f"{self.src.at(line)}: {what}: expected 3 numbers, found {len(words) - 1}")
        x, y, z = (number(self.src, line, word, what) for word in words[1:])
        node.offset = (x, y, z)

    def channels(self, line: int, words: list[str]) -> None:
        node = self.current(line, "CHANNELS")
        what = f"CHANNELS of {self.what(node)}"
        if node.kind == "End Site":
            raise InputDataError(f"{self.src.at(line)}: an End Site has no CHANNELS")
        if node.channels is not None:
            raise InputDataError(f"{self.src.at(line)}: a second {what}")
        count = words[1] if len(words) > 1 else ""
        if not count.isdigit() or not count.isascii():
            raise InputDataError(
                f"{self.src.at(line)}: {what}: expected the channel count, found {quoted(count)}"
            )
        names = words[2:]
        if int(count) != len(names):
            raise InputDataError(
                f"{self.src.at(line)}: {what}: the count says {int(count)} channels, the line names {len(names)}"
            )
        seen = set()
        for name in names:
            if name.lower() not in CHANNELS:
                raise InputDataError(
                    f"{self.src.at(line)}: {what}: unknown channel {quoted(name)}; BVH channels are "
                    f"{', '.join(CHANNEL_NAMES)}"
                )
            if name.lower() in seen:
                raise InputDataError(f"{self.src.at(line)}: {what}: channel {quoted(name)} appears twice")
            seen.add(name.lower())
        node.channels = tuple(names)


def _named(src: BvhSource, line: int, words: list[str]) -> tuple[str, bool]:
    """The name after ROOT or JOINT (the rest of the line; a last word "{" opens the node)."""
    braced = len(words) > 1 and words[-1] == "{"
    name = " ".join(words[1 : len(words) - braced])
    if not name:
        raise InputDataError(f"{src.at(line)}: {words[0]} without a name")
    return name, braced


def _step(reader: _Reader, line: int, words: list[str]) -> None:
    """One line of the hierarchy."""
    keyword = words[0].upper()
    if keyword in ("ROOT", "JOINT"):
        name, braced = _named(reader.src, line, words)
        reader.start(line, "ROOT" if keyword == "ROOT" else "JOINT", name, braced)
    elif (
        keyword == "END" and len(words) in (2, 3) and words[1].upper() == "SITE" and words[2:] in ([], ["{"])
    ):
        reader.start(line, "End Site", None, len(words) == 3)
    elif all(word == "{" for word in words):
        for _ in words:
            reader.brace(line)
    elif all(word == "}" for word in words):
        for _ in words:
            reader.close(line)
    elif keyword == "OFFSET":
        reader.offset(line, words)
    elif keyword == "CHANNELS":
        reader.channels(line, words)
    else:
        raise InputDataError(f"{reader.src.at(line)}: expected {KEYWORDS}, found {quoted(' '.join(words))}")


def read_hierarchy(src: BvhSource) -> tuple[tuple[BvhNode, ...], int]:
    """The nodes of the HIERARCHY section, and the line of MOTION that ends it."""
    first = 1
    while (raw := src.line(first)) is not None and not raw.strip():
        first += 1
    if raw is None:
        raise InputDataError(f"{src.at(None)}: empty file; a BVH file starts with HIERARCHY")
    if [word.upper() for word in src.text(first).split()] != ["HIERARCHY"]:
        raise InputDataError(f"{src.at(first)}: expected HIERARCHY, found {quoted(src.text(first).strip())}")
    reader = _Reader(src)
    line = first + 1
    while (raw := src.line(line)) is not None:
        words = src.text(line).split() if raw.strip() else []
        if words and words[0].upper() == "MOTION":
            if len(words) > 1:
                raise InputDataError(f"{src.at(line)}: expected MOTION alone on its line")
            return _finished(reader, line), line
        if words:
            _step(reader, line, words)
        line += 1
    end = line - 1
    if reader.open:
        node = reader.open[-1][1]
        raise InputDataError(
            f"{src.at(end)}: the file ends inside the hierarchy: {reader.what(node)} (line {node.line}) "
            "is not closed (a truncated file?)"
        )
    raise InputDataError(f"{src.at(end)}: the file ends after the hierarchy: no MOTION section")


def _finished(reader: _Reader, line: int) -> tuple[BvhNode, ...]:
    """The nodes, once MOTION is reached with every node closed."""
    if reader.open:
        node = reader.open[-1][1]
        raise InputDataError(
            f"{reader.src.at(line)}: MOTION inside the hierarchy: {reader.what(node)} (line {node.line}) "
            "is not closed ('}' missing)"
        )
    if not reader.nodes:
        raise InputDataError(f"{reader.src.at(line)}: the hierarchy has no ROOT")
    return tuple(node for node in reader.nodes if node is not None)
