"""Where a conversion's clips go: a new glTF document (flat nodes for CSV, a skeleton for BVH), the input
document edited, a --model document with the clip attached (CSV or BVH), a CSV, or a BVH. Each sink writes atomically and emits Wrote; the glTF sinks also say
what --verify must find in the file (`expected`).

A sink gets (reduced, source) pairs: the clip to write and the clip before reduction, which
--drop-constant and --verify judge against.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

from quatconv.convert import stages
from quatconv.convert.report import Events, FilesRead, Wrote
from quatconv.convert.sources import SourceRead
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, UsageError, listed, quoted
from quatconv.options import ConvertOptions

Pair = tuple[int, Clip, Clip]  # (animation index, reduced clip, source clip)


class Sink:
    """Writes the clips; `expected` lists (animation index, source clip) for --verify."""

    def __init__(self, read: SourceRead, output: str, options: ConvertOptions):
        self.read = read
        self.output = output
        self.options = options
        self.expected: list[tuple[int, Clip]] = []
        self.node_values: dict[Any, dict[str, list[float]]] = {}
        self.held_keys = 0  # keys the output keeps beside the clips (a --model's), which --fps counts

    def check(self) -> None:
        """Checks of the source against this sink, before the read line is shown."""

    def note_read(self, clips: list[tuple[int, Clip]], events: Events) -> None:
        """What this sink adds to the read line (ReadNote), given the shaped clips, before it is shown."""

    def prepare(self) -> None:
        """Checks that need the source but no work, after the read line is shown."""

    def write(self, pairs: list[Pair], events: Events) -> None:
        raise NotImplementedError

    def _write_document(
        self,
        doc: dict[str, Any],
        blob: bytes | bytearray,
        extra: list[Any],
        keys_out: int,
        error: float,
        events: Events,
    ) -> None:
        from quatconv.io.gltf.writer import write_document

        kind, files = write_document(
            doc, blob, self.output, embed=self.options.gltf.get("embed"), extra_files=extra
        )
        events.emit(Wrote(kind, tuple(files), keys_out, error))


def choose_sink(read: SourceRead, output: str, options: ConvertOptions, csv_output: bool) -> Sink:
    """The sink for this source and output."""
    if _bvh_output(output, options):
        return BvhSink(read, output, options)
    if csv_output:
        return CsvSink(read, output, options)
    if read.kind == "gltf":
        return EditSink(read, output, options)
    if read.kind == "bvh" and options.gltf.model:
        from quatconv.convert.skeleton_attach import SkeletonAttachSink

        return SkeletonAttachSink(read, output, options)
    if read.kind == "bvh":
        return SkeletonSink(read, output, options)
    if options.gltf.model:
        return AttachSink(read, output, options)
    return NewDocumentSink(read, output, options)


class NewDocumentSink(Sink):
    """CSV input to a new glTF document: one node per CSV node, with a mesh on each."""

    def write(self, pairs: list[Pair], events: Events) -> None:
        from quatconv.convert.verify import REST_VALUES
        from quatconv.io.gltf.writer import build_document

        ((_, reduced, source),) = pairs
        mesh = _mesh(self.options, events, "triad")
        clip = stages.drop_constant(
            reduced,
            source,
            self.options,
            lambda t: REST_VALUES.get(t.path),
            lambda t: True,
            self.node_values,
            events,
        )
        kept = set(clip.nodes)
        for node in source.nodes:
            if node not in kept:
                self.node_values.setdefault(node, {})  # every channel dropped: the node stays
        self.expected = [(0, source)]
        doc, blob, error = build_document(
            clip,
            mesh=mesh,
            rotation_storage=self.options.gltf.get("rotation_storage"),
            node_values=self.node_values,
        )
        self._write_document(doc, blob, [], clip.key_count, error, events)


def _mesh(options: ConvertOptions, events: Events, default: str) -> Any:
    """What --mesh puts in a new document: "triad", "figure", None (none) or a mesh file's MeshData."""
    given = options.gltf.mesh or default
    named = {"triad": "triad", "figure": "figure", "none": None}
    if given.lower() in named:
        return named[given.lower()]
    from quatconv.io.gltf.meshes import load_mesh

    mesh = load_mesh(given, options.limits.get("max_input_size"))
    events.emit(FilesRead((given,)))
    return mesh


class SkeletonSink(Sink):
    """BVH input to a new glTF document: the joints as a node hierarchy with their rest translations, and
    (by default) a skinned stick figure that moves with them."""

    def write(self, pairs: list[Pair], events: Events) -> None:
        from quatconv.convert.verify import REST_VALUES
        from quatconv.io.gltf.skeleton import build_skeleton_document

        ((_, reduced, source),) = pairs
        skeleton = self.read.skeleton
        look = _mesh(self.options, events, "figure")

        def rest_of(track: Track) -> Any:
            if track.path == "translation":
                return [float(v) for v in skeleton.rest_of(track.node)]
            return REST_VALUES.get(track.path)

        clip = stages.drop_constant(
            reduced, source, self.options, rest_of, lambda t: True, self.node_values, events
        )
        self.expected = [(0, source)]
        doc, blob, error, undrawn = build_skeleton_document(
            clip,
            skeleton,
            look=look,
            rotation_storage=self.options.gltf.get("rotation_storage"),
            node_values=self.node_values,
        )
        for why in undrawn:
            events.warn(
                "I-NO-FIGURE", f"{self.read.name}: no figure for {why}; its joints are written without a mesh"
            )
        self._write_document(doc, blob, [], clip.key_count, error, events)


def _rest_of_node(doc: Any) -> Callable[[Track], Any]:
    """A track's node's static value in a source document (None when it cannot be told)."""
    from quatconv.convert.verify import REST_VALUES
    from quatconv.io.gltf.edit import decompose_matrix

    def rest_of(track: Track) -> Any:
        node = doc.items("nodes")[track.target]
        if "matrix" in node:
            try:
                return decompose_matrix(node["matrix"], doc.at(f"/nodes/{track.target}"))[track.path]
            except InputDataError:
                return None
        return node.get(track.path, REST_VALUES.get(track.path))

    return rest_of


class _AnimatedElsewhere:
    """Whether every animation of a document but one animates a node property ((target, path)): by
    counts, not by a pass over the animations for each track (a file may hold 20,000 animations)."""

    def __init__(self, animations: Any) -> None:
        self.animated = {a.index: {(t.target, t.path) for t in a.clip.tracks} for a in animations}
        self.count = Counter(key for keys in self.animated.values() for key in keys)

    def __call__(self, key: tuple[Any, str], index: int) -> bool:
        """Every animation other than the one at index animates key."""
        mine = self.animated.get(index)
        others = len(self.animated) - (mine is not None)
        return self.count[key] - (mine is not None and key in mine) == others


def _edit(
    sink: Sink,
    doc: Any,
    animations: Any,
    replacements: dict[int, Clip],
    additions: list[Clip],
    events: Events,
) -> None:
    from quatconv.io.gltf.edit import edit_document

    edited, blob, extra, error = edit_document(
        doc, animations, replacements, additions, sink.output,
        rotation_storage=sink.options.gltf.get("rotation_storage"), node_values=sink.node_values,
    )  # fmt: skip
    events.emit(FilesRead(tuple(map(str, doc.resources))))  # after the edit: it reads the images it embeds
    keys_out = sum(c.key_count for c in [*replacements.values(), *additions])
    sink._write_document(edited, blob, extra, keys_out, error, events)


class EditSink(Sink):
    """glTF input: the converted animations replace their originals; everything else passes through."""

    def write(self, pairs: list[Pair], events: Events) -> None:
        from quatconv.core.static import is_constant

        doc, animations = self.read.document, self.read.animations
        # A node property may take a dropped channel's value only if every other animation animates it (so
        # none of them sees the change) and no other animation wants to drop it too.
        animated_elsewhere = _AnimatedElsewhere(animations)
        constant = Counter((t.target, t.path) for _, clip, _ in pairs for t in clip.tracks if is_constant(t))
        rest_of = _rest_of_node(doc)
        replacements = {}
        for index, reduced, source in pairs:

            def may_set_static(t: Track, index: int = index) -> bool:
                key = (t.target, t.path)
                return constant[key] == 1 and animated_elsewhere(key, index)

            replacements[index] = stages.drop_constant(
                reduced, source, self.options, rest_of, may_set_static, self.node_values, events
            )
            self.expected.append((index, source))
        _edit(self, doc, animations, replacements, [], events)


class AttachSink(Sink):
    """CSV input with --model: the clip goes onto the model's nodes of the same names (or --node-map).
    BVH input with --model is skeleton_attach.SkeletonAttachSink, which places the tracks its own way."""

    model_read: Any = None  # (GltfDocument, its animations), once read

    def read_model(self, held_keys: int) -> tuple[Any, list[Any]]:
        """The model document and its animations, read once; --max-keys counts the clip's held_keys and
        the model's animations together."""
        from quatconv.io.gltf.reader import read_gltf_document

        if self.model_read is None:
            model = self.options.gltf.model
            assert model is not None
            self.model_read = read_gltf_document(
                model,
                max_keys=self.options.limits.get("max_keys"),
                max_input_size=self.options.limits.get("max_input_size"),
                held_keys=held_keys,
            )
        return self.model_read

    def rest_of(self, doc: Any) -> Callable[[Track], Any]:
        """A track's node's static value in the output, which --drop-constant compares with."""
        return _rest_of_node(doc)

    def write(self, pairs: list[Pair], events: Events) -> None:
        ((_, reduced, source),) = pairs
        model = self.options.gltf.model
        assert model is not None
        told = self.model_read is not None  # read (and said) before the read line
        doc, animations = self.read_model(source.key_count)
        attached, attached_source = self._retarget(doc, reduced, source)
        same_name = [
            a.index
            for a in animations
            if a.clip.name == reduced.name and doc.json["animations"][a.index].get("name") == reduced.name
        ]
        append = self.options.gltf.get("append")
        index = same_name[0] if same_name and not append else len(doc.items("animations"))
        animated_elsewhere = _AnimatedElsewhere(animations)
        attached = stages.drop_constant(
            attached,
            attached_source,
            self.options,
            self.rest_of(doc),
            lambda t: animated_elsewhere((t.target, t.path), index),
            self.node_values,
            events,
        )
        self.expected = [(index, attached_source)]
        if not told:
            events.emit(FilesRead((model,)))
        if same_name and not append:
            _edit(self, doc, animations, {index: attached}, [], events)
        else:
            _edit(self, doc, animations, {}, [attached], events)

    def _retarget(self, doc: Any, clip: Clip, source: Clip) -> tuple[Clip, Clip]:
        """Both clips with each track on the model node its name (or --node-map) names."""
        model, node_map = self.options.gltf.model, self.options.gltf.get("node_map")
        by_name = nodes_by_name(doc)
        names = listed(sorted(by_name), quote=False) or "(none named)"
        csv_nodes = clip.nodes
        known = set(csv_nodes)
        unknown_maps = [k for k in node_map if k not in known]
        if unknown_maps:
            raise UsageError(
                f"--node-map names {listed(unknown_maps, quote=False)}, which the CSV does not have "
                f"({listed(csv_nodes, quote=False)})"
            )
        tracks: list[Track] = []
        source_tracks: list[Track] = []
        for track, source_track in zip(clip.tracks, source.tracks, strict=True):
            wanted = node_map.get(track.node, track.node)
            matches = by_name.get(wanted, [])
            if not matches:
                raise InputDataError(
                    f"{model}: no node named {quoted(wanted)} (for CSV node {quoted(track.node)}); the model's nodes: {names}"
                )
            if len(matches) > 1:
                raise InputDataError(
                    f"{model}: {len(matches)} nodes are named {quoted(wanted)} (/nodes/{', /nodes/'.join(map(str, matches))}); "
                    "rename one, or map the CSV node to a unique name with --node-map"
                )
            for out, t in ((tracks, track), (source_tracks, source_track)):
                out.append(
                    Track.trusted(wanted, t.path, t.times, t.values, t.interpolation, target=matches[0])
                )
        return Clip(clip.name, tracks), Clip(clip.name, source_tracks)


def nodes_by_name(doc: Any) -> dict[str, list[int]]:
    """A document's node indices by node name (a name may be on several nodes)."""
    by_name: dict[str, list[int]] = {}
    for index, node in enumerate(doc.items("nodes")):
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            by_name.setdefault(node["name"], []).append(index)
    return by_name


def _refuse_pointer_motion(read: SourceRead, what: str) -> None:
    """BVH and CSV output hold the clip alone: a node moved through KHR_animation_pointer would stand
    still in them (glTF output keeps the channel as it is)."""
    from quatconv.io.gltf.reader import refuse_pointer_motion

    selected = {index for index, _ in read.clips}
    for animation in read.animations:
        if animation.index in selected:
            refuse_pointer_motion(read.document, animation, what, f"{what} would hold that node still")


def _bvh_output(output: str, options: ConvertOptions) -> bool:
    return (options.to or "").lower() == "bvh" or output.lower().endswith(".bvh")


class BvhSink(Sink):
    """glTF input to BVH: the animated node hierarchy as joints, a frame per step of the clip's rate
    (convert/bvh_export.py)."""

    def check(self) -> None:
        if self.read.kind != "gltf":
            raise UsageError(
                f"{self.read.name}: BVH output is written from a glTF node hierarchy; this input is "
                f"{self.read.kind.upper()} (convert it to .glb first)"
            )
        if not self.read.clips:
            raise InputDataError(f"{self.read.name}: the file has no animations to write as BVH")
        _refuse_pointer_motion(self.read, "BVH output")
        if len(self.read.clips) > 1:
            raise UsageError(
                f"{self.read.name}: a BVH holds one animation and {len(self.read.clips)} are selected "
                f"({listed((clip.name for _, clip in self.read.clips), quote=False)}); pick one with --animation NAME"
            )

    def write(self, pairs: list[Pair], events: Events) -> None:
        from quatconv.convert.bvh_export import bvh_from_gltf
        from quatconv.io.bvh.writer import write_bvh

        ((index, _, source),) = pairs  # every frame is written: the clip before reduction
        bvh = bvh_from_gltf(self.read.document, source, self.options, events, index)
        files = write_bvh(bvh, self.output)
        # A key per frame of each joint's rotation and of each joint's position, as the glTF counts them
        tracks = sum(
            1 + any(c.lower().endswith("position") for c in n.channels) for n in bvh.nodes if n.channels
        )
        events.emit(Wrote("bvh", tuple(files), bvh.frames * tracks))


class CsvSink(Sink):
    """CSV output: one clip, its rotations in the chosen representation and angle convention."""

    def check(self) -> None:
        if not self.read.clips:
            raise InputDataError(f"{self.read.name}: the file has no animations to export to CSV")
        if self.read.kind == "gltf":
            _refuse_pointer_motion(self.read, "CSV output")
        if self.read.kind == "gltf" and len(self.read.clips) > 1:
            raise UsageError(
                f"{self.read.name}: a CSV holds one animation and {len(self.read.clips)} are selected "
                f"({listed((clip.name for _, clip in self.read.clips), quote=False)}); pick one with --animation NAME"
            )

    def prepare(self) -> None:
        from quatconv.convert.csv_export import csv_angles

        # CSV output takes the input's angle convention unless told another one.
        self.angles = csv_angles(self.options.csv, self.read.euler, self.read.degrees)

    def write(self, pairs: list[Pair], events: Events) -> None:
        from quatconv.convert.csv_export import export_csv, rest_values

        ((_, reduced, _),) = pairs
        rest = None
        if self.read.kind == "gltf":
            events.emit(FilesRead(tuple(map(str, self.read.document.resources))))
            rest = rest_values(self.read.document, reduced)
        export_csv(reduced, self.output, self.options.csv, self.angles, self.read.name, events, rest)
