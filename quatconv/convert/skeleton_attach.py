"""BVH input with --model: the BVH's joints onto the model's nodes of the same names (--node-map for the
others), written by the CSV attach's edit of the model (sinks.AttachSink).

By default the model keeps its rest pose and takes the rotations: each joint's rotation channel becomes
its node's rotation channel (in place of the node's own rest rotation while the animation plays), every
node keeps its rest translation, and only a root's position channels are written, as its node's
translation channel: the BVH's OFFSET plus positions in metres, where the BVH puts the figure (the node's
parent's space, as the rotation is). Position channels of other joints are left out, and the read line
says so. With --bvh-offsets every node of a joint or End Site takes the BVH's OFFSET as its rest
translation and every position channel is written.

A joint that has channels and no node is an error naming it and --node-map, as a CSV node without one
is; End Sites (and joints without channels) carry no motion and need no node.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from quatconv.convert.report import Events, FilesRead, ReadNote
from quatconv.convert.sinks import AttachSink, nodes_by_name
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, UsageError, listed, quoted


@dataclass(frozen=True)
class AttachPlan:
    """Where each BVH node goes in the model: targets (BVH name -> model node index, every joint with
    channels and each End Site or joint without channels the model has a node for), how many joints
    --node-map placed, the joints whose position channels are left out (rotations only), and the nodes
    without channels the model has no node for."""

    targets: dict[str, int]
    mapped: int
    positions_left_out: list[str]
    no_node: list[str]
    turned_between: list[str] = field(default_factory=list)  # W-BVH-REST-TURN messages


def _joint_label(name: str, node_map: dict[str, str]) -> str:
    return f"{quoted(name)} (as {quoted(node_map[name])})" if name in node_map else quoted(name)


def plan_attach(
    model: str, doc: Any, skeleton: Any, clip: Clip, node_map: dict[str, str], bvh_offsets: bool
) -> AttachPlan:
    """Each BVH joint's and End Site's model node, by name or --node-map; UsageError for a --node-map that
    names no BVH joint or puts two on one node, InputDataError for joints with channels and no node (all
    of them, with the model's node names) and for a name on several nodes."""
    unknown = [name for name in node_map if name not in set(skeleton.names)]
    if unknown:
        raise UsageError(
            f"--node-map names {listed(unknown)}, which the BVH does not have (its joints and End Sites: "
            f"{listed(skeleton.names, quote=False)})",
            param="node_map",
        )
    animated = {t.node for t in clip.tracks}
    by_name = nodes_by_name(doc)
    targets: dict[str, int] = {}
    missing: list[str] = []
    no_node: list[str] = []
    for name in skeleton.names:
        matches = by_name.get(node_map.get(name, name), [])
        if len(matches) > 1:
            raise InputDataError(
                f"{model}: {len(matches)} nodes are named {quoted(node_map.get(name, name))} "
                f"(/nodes/{', /nodes/'.join(map(str, matches))}); rename one, or map BVH joint "
                f"{quoted(name)} to a unique name with --node-map"
            )
        if matches:
            targets[name] = matches[0]
        else:
            (missing if name in animated else no_node).append(name)
    if missing:
        names = listed(sorted(by_name), quote=False) or "(none named)"
        raise InputDataError(
            f"{model}: no node for BVH joint{'s' if len(missing) > 1 else ''} "
            f"{', '.join(_joint_label(n, node_map) for n in missing)}; name the model's node for each with "
            f"--node-map JOINT=NODE; the model's nodes: {names}"
        )
    shared = [n for n, count in Counter(targets.values()).items() if count > 1]
    if shared:
        on_it = [name for name, n in targets.items() if n == shared[0]]
        raise UsageError(
            f"--node-map puts BVH joints {listed(on_it)} on one node of the model (/nodes/{shared[0]}); "
            "each joint needs a node of its own",
            param="node_map",
        )
    turned = _check_hierarchy(model, doc, skeleton, targets)
    roots = {skeleton.names[j] for j in skeleton.roots()}
    left_out = (
        []
        if bvh_offsets
        else [t.node for t in clip.tracks if t.path == "translation" and t.node not in roots]
    )
    mapped = sum(name in node_map for name in targets)
    return AttachPlan(targets, mapped, left_out, no_node, turned)


def _turned(model: str, doc: Any, between: list[int], lower: str, upper: str) -> list[str]:
    """W-BVH-REST-TURN messages for the nodes between two joints' nodes that turn or scale: the model's
    rest pose keeps them, so every bone below is turned from the BVH's pose by that much."""
    from quatconv.convert.bvh_export import UNIT_SCALE_TOLERANCE, rest_transform
    from quatconv.core.rotations import angle_between

    found = []
    for node in between:
        rest = rest_transform(doc, node)
        degrees = float(angle_between(rest.rotation, [0.0, 0.0, 0.0, 1.0], degrees=True))
        scaled = float(abs(rest.scale - 1.0).max()) > UNIT_SCALE_TOLERANCE
        if degrees > REST_TURN_TOLERANCE_DEG or scaled:
            name = doc.items("nodes")[node].get("name")
            what = " and ".join(
                ([f"a rest rotation of {degrees:.3g} degrees"] if degrees > REST_TURN_TOLERANCE_DEG else [])
                + ([f"a scale of {rest.scale.tolist()}"] if scaled else [])
            )
            found.append(
                f"{model}: /nodes/{node}{f' ({quoted(name)})' if isinstance(name, str) else ''}, between the "
                f"nodes of {quoted(upper)} and {quoted(lower)}, has {what}, which the BVH's skeleton does not: "
                f"{quoted(lower)} and the bones below it move as the BVH's turned by it"
            )
    return found


REST_TURN_TOLERANCE_DEG = 1e-4
"""A node between two joints' nodes with a rest rotation under this (degrees) turns nothing: float32's
rounding of an identity."""


def _check_hierarchy(model: str, doc: Any, skeleton: Any, targets: dict[str, int]) -> list[str]:
    """Each placed joint's node must be below the node of its nearest placed BVH ancestor, with no other
    joint's node between: a BVH rotation is local to its parent joint, so on a node under another
    joint's node it would turn the wrong bones (a wrong animation, not a different rest pose). Nodes
    between that no joint is on are allowed (a model's extra bones); those that turn or scale are
    returned as W-BVH-REST-TURN messages. End Sites carry no motion."""
    from quatconv.io.gltf.document import node_tree

    parent = node_tree(doc)[0]
    joints = {name: node for name, node in targets.items() if not skeleton.leaves[skeleton.index(name)]}
    name_of = {node: name for name, node in joints.items()}
    wrong: list[str] = []
    turned: list[str] = []
    for name, node in joints.items():
        up = skeleton.parents[skeleton.index(name)]
        while up >= 0 and skeleton.names[up] not in joints:
            up = skeleton.parents[up]
        want = skeleton.names[up] if up >= 0 else None
        above, between = parent[node], []
        while above >= 0 and above not in name_of:
            between.append(above)
            above = parent[above]
        found = name_of.get(above)
        if found is not None and found == want:
            turned += _turned(model, doc, between, name, found)
        if found != want:
            under = f"the node of {quoted(found)}" if found else "no joint's node"
            in_bvh = f"in the BVH under {quoted(want)}" if want else "in the BVH a root"
            wrong.append(f"{quoted(name)} (/nodes/{node}) is under {under}, {in_bvh}")
    if wrong:
        more = f" (and {len(wrong) - 3} more)" if len(wrong) > 3 else ""
        raise InputDataError(
            f"{model}: the model's hierarchy is not the BVH's: {'; '.join(wrong[:3])}{more}; a BVH rotation "
            "is local to its parent joint, so it would turn the wrong bones: name the right nodes with "
            "--node-map JOINT=NODE"
        )
    return turned


def describe_attach(model: str, plan: AttachPlan, skeleton: Any, clip: Clip, bvh_offsets: bool) -> str:
    """What the read line says of the attach: the joints placed, whose rest pose, the root's positions,
    what is left out."""
    joints = sum(not skeleton.leaves[skeleton.index(name)] for name in plan.targets)
    how = f" ({plan.mapped} by --node-map)" if plan.mapped else ""
    said = f"; onto model {model}: {joints} joint{'s' if joints != 1 else ''} on its nodes of the same names{how}"
    if bvh_offsets:
        said += f", the BVH's OFFSETs as the rest translations of {len(plan.targets)} nodes"
    else:
        said += ", rotations only (the nodes keep the model's rest translations"
        positioned = [
            skeleton.names[j]
            for j in skeleton.roots()
            if (skeleton.names[j], "translation") in {(t.node, t.path) for t in clip.tracks}
        ]
        if positioned:
            said += f"; {listed(positioned)} take{'s' if len(positioned) == 1 else ''} the BVH's positions"
        said += ")"
    if plan.positions_left_out:
        said += f"; positions of {listed(plan.positions_left_out)} left out (--bvh-offsets writes them)"
    if plan.no_node:
        said += f"; no node for {listed(plan.no_node)} (no channels: nothing to write)"
    return said


class SkeletonAttachSink(AttachSink):
    """BVH input with --model: the clip onto the model's nodes (AttachPlan), the model's rest pose kept or,
    with --bvh-offsets, the BVH's OFFSETs as its nodes' rest translations."""

    plan: AttachPlan

    def note_read(self, clips: list[tuple[int, Clip]], events: Events) -> None:
        ((_, clip),) = clips
        model = self.options.gltf.model
        assert model is not None
        bvh_offsets = bool(self.options.gltf.get("bvh_offsets"))
        doc, animations = self.read_model(clip.key_count)
        events.emit(FilesRead((model,)))
        self.held_keys = sum(a.clip.key_count for a in animations)
        self.plan = plan_attach(
            model, doc, self.read.skeleton, clip, self.options.gltf.get("node_map"), bvh_offsets
        )
        note = describe_attach(model, self.plan, self.read.skeleton, clip, bvh_offsets)
        events.emit(ReadNote(note, clip.key_count))
        for message in self.plan.turned_between:
            events.warn("W-BVH-REST-TURN", message)

    def rest_of(self, doc: Any) -> Callable[[Track], Any]:
        model_rest = super().rest_of(doc)
        offsets = self._offsets()

        def rest_of(track: Track) -> Any:
            offset = offsets.get(track.target, {}).get(track.path)
            return model_rest(track) if offset is None else offset

        return rest_of

    def _offsets(self) -> dict[Any, dict[str, list[float]]]:
        """--bvh-offsets: each placed node's rest translation, the BVH's OFFSET (shaped, in metres)."""
        if not self.options.gltf.get("bvh_offsets"):
            return {}
        skeleton = self.read.skeleton
        return {
            node: {"translation": [float(v) for v in skeleton.rest_of(name)]}
            for name, node in self.plan.targets.items()
        }

    def _retarget(self, doc: Any, clip: Clip, source: Clip) -> tuple[Clip, Clip]:
        """Both clips on the planned nodes, without the positions left out; the rest translations the
        nodes take (--bvh-offsets) into node_values."""
        for node, values in self._offsets().items():
            self.node_values.setdefault(node, {}).update(values)
        left_out = set(self.plan.positions_left_out)
        names = doc.items("nodes")

        def placed(c: Clip) -> Clip:
            tracks = [
                Track.trusted(
                    names[self.plan.targets[t.node]]["name"],
                    t.path,
                    t.times,
                    t.values,
                    t.interpolation,
                    target=self.plan.targets[t.node],
                )
                for t in c.tracks
                if not (t.path == "translation" and t.node in left_out)
            ]
            return Clip(c.name, tracks)

        return placed(clip), placed(source)
