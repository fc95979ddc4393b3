"""OptiTrack Motive's CSV export as a registry format: recognised by its first line, `Format Version,...`;
its header rows are read by io/motive.py, where the layout is defined, into the one header of a wide
layout (a node per rigid body), with the Euler sequence and length unit they state."""

from __future__ import annotations

from quatconv.io import motive
from quatconv.io.csv.formats.base import Format, FormatRead, Peek, Request


class Motive(Format):
    name = "motive"
    own_header = True

    def recognises(self, peek: Peek) -> bool:
        return peek.line == 1 and peek.row is not None and peek.row.startswith(motive.MAGIC.decode())

    def prepare(self, request: Request) -> FormatRead:
        src = request.src
        refused = motive.not_an_export(src)
        if refused is not None:
            raise refused
        notes: list[tuple[str, str]] = []
        export, reading, lengths = motive.prepare(
            src, request.reading, request.length_unit, lambda code, message: notes.append((code, message))
        )
        return FormatRead(
            self.name,
            export.describe(),
            reading,
            request.time,
            data=export.source.data,
            lengths=lengths,
            notes=tuple(notes),
            standalone=True,
        )


FORMAT = Motive()
