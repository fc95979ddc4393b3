"""make-style dependency files (`convert --depfile`): which files an output was made from.

The format is the one `gcc -MD -MP` writes, which make's `include` and Ninja's `depfile =` both read:
"target: dep1 dep2", then an empty rule per dependency beyond the first so that deleting one (a .bin the
glTF no longer names) makes make rebuild instead of stopping with "No rule to make target".
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence


def escape_make_path(path: str) -> str:
    r"""A path as make reads it in a rule: spaces as '\ ', '#' as '\#', '$' as '$$'.

    Backslashes right before a space or '#' are doubled (GNU make's rule, as gcc writes it).

    >>> escape_make_path("my anim/$walk#1.csv")
    'my\\ anim/$$walk\\#1.csv'
    """
    if "\n" in path or "\r" in path:
        raise ValueError(f"{path!r}: a path with a line break cannot be written in a make rule")
    # make has no escape for these in a rule: ':' ends the target list, and '%' in a target (every
    # dependency gets an empty rule of its own) makes a pattern rule; either stops the next make.
    for ch, what in ((":", "a colon"), ("%", "a percent sign")):
        if ch in path:
            raise ValueError(f"{path!r}: a path with {what} cannot be written in a make rule")
    out: list[str] = []
    backslashes = 0
    for ch in path:
        if ch == "\\":
            backslashes += 1
            continue
        if ch in " #":
            out.append("\\" * (2 * backslashes) + "\\" + ch)
        else:
            out.append("\\" * backslashes + ("$$" if ch == "$" else ch))
        backslashes = 0
    out.append("\\" * backslashes)
    return "".join(out)


def dependency_rules(rules: Sequence[tuple[str, Iterable[str]]], base: str | None = None) -> str:
    """The depfile text for [(target, dependencies)]: one rule each, then an empty rule per dependency.

    Dependencies are normalized (./a -> a) and listed once, in the order first read. Absolute paths
    below base (make's working folder) are written relative to it, as a Makefile names them: the
    readers resolve a glTF's buffers to absolute paths.

    >>> print(dependency_rules([("out.glb", ["in.gltf", "./in.bin", "in.bin"])]), end="")
    out.glb: in.gltf in.bin
    in.bin:
    """
    lines: list[str] = []
    extra: dict[str, None] = {}
    for target, deps in rules:
        unique = list(dict.fromkeys(_relative(os.path.normpath(d), base) for d in deps))
        lines.append(f"{escape_make_path(target)}: {' '.join(map(escape_make_path, unique))}".rstrip())
        extra.update(dict.fromkeys(unique[1:]))
    lines += [f"{escape_make_path(dep)}:" for dep in extra]
    return "".join(line + "\n" for line in lines)


def _relative(path: str, base: str | None) -> str:
    if base is None or not os.path.isabs(path):
        return path
    inside = os.path.relpath(path, base)
    return path if inside.startswith(os.pardir) else inside
